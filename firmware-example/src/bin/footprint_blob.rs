//! Footprint probe: `footprint-chain` plus loading the coefficient set from
//! a blob in flash (`CoefficientSet::from_blob`: header, CRC-32, postcard
//! decoding, validation) and the 873-odd blob bytes themselves.
#![no_std]
#![no_main]

#[path = "../board.rs"]
mod board;

use core::hint::black_box;

use fertibond_predictor::{builtin, CoefficientSet, Predictor, SpreaderGeometry};
use panic_semihosting as _;
use spreader_firmware::demo::BLOBS;

#[cortex_m_rt::entry]
fn main() -> ! {
    let moisture_pct: f32 = black_box(12.0);
    let geometry = black_box(SpreaderGeometry {
        vane_entry_radius_m: 0.10,
        safety_factor: 1.5,
    });
    let set =
        CoefficientSet::from_blob(black_box(BLOBS.paper)).unwrap_or_else(|_| builtin::paper());
    let rpm = match Predictor::new(&set) {
        Ok(p) => p
            .predict(moisture_pct, &geometry)
            .map_or(-1.0, |x| x.disc_speed_limit_rpm),
        Err(_) => -1.0,
    };
    board::exit(black_box(rpm) > 0.0)
}
