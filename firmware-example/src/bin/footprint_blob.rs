//! Footprint probe: `footprint-chain` plus loading a coefficient blob from
//! flash the way the controller does (`Predictor::from_blob_into`: header,
//! CRC-32, postcard decoding in place, validation, compilation) and the
//! 873-odd blob bytes themselves.
#![no_std]
#![no_main]

#[path = "../board.rs"]
mod board;

use core::hint::black_box;

use fertibond_predictor::{builtin, CoefficientSet, Confidence, Predictor, SpreaderGeometry};
use panic_semihosting as _;
use spreader_firmware::demo::BLOBS;

#[cortex_m_rt::entry]
fn main() -> ! {
    let moisture_pct: f32 = black_box(12.0);
    let geometry = black_box(SpreaderGeometry {
        vane_entry_radius_m: 0.10,
        safety_factor: 1.5,
    });
    // The in-place paths the controller uses: the built-in set written
    // into the scratch and compiled in place, then a blob decoded into the
    // scratch and compiled into a candidate.
    let mut scratch = CoefficientSet::empty();
    let mut active = Predictor::unloaded();
    let mut candidate = Predictor::unloaded();
    builtin::paper_into(&mut scratch);
    let builtin_ok = active.compile_into(&scratch).is_ok();
    if candidate
        .compile_blob_into(black_box(BLOBS.paper), &mut scratch)
        .is_ok()
    {
        core::mem::swap(&mut active, &mut candidate);
    }
    let rpm = if builtin_ok {
        let c = black_box(Confidence::P95);
        match (
            active.predict(moisture_pct, &geometry),
            active.conservative_disc_limit_rpm(moisture_pct, &geometry, c),
        ) {
            (Ok(x), Ok(lower)) => x.disc_speed_limit_rpm + lower,
            _ => -1.0,
        }
    } else {
        -1.0
    };
    board::exit(black_box(rpm) > 0.0)
}
