//! Footprint probe: `footprint-chain` plus loading a coefficient blob from
//! flash the way the controller does (`Predictor::from_blob_into`: header,
//! CRC-32, postcard decoding in place, validation, compilation) and the
//! 873-odd blob bytes themselves.
#![no_std]
#![no_main]

#[path = "../board.rs"]
mod board;

use core::hint::black_box;

use fertibond_predictor::{builtin, Predictor, SpreaderGeometry};
use panic_semihosting as _;
use spreader_firmware::demo::BLOBS;

#[cortex_m_rt::entry]
fn main() -> ! {
    let moisture_pct: f32 = black_box(12.0);
    let geometry = black_box(SpreaderGeometry {
        vane_entry_radius_m: 0.10,
        safety_factor: 1.5,
    });
    let mut scratch = builtin::paper();
    let loaded = Predictor::from_blob_into(black_box(BLOBS.paper), &mut scratch);
    let fallback = Predictor::new(&builtin::paper());
    let rpm = match loaded.or(fallback) {
        Ok(p) => p
            .predict(moisture_pct, &geometry)
            .map_or(-1.0, |x| x.disc_speed_limit_rpm),
        Err(_) => -1.0,
    };
    board::exit(black_box(rpm) > 0.0)
}
