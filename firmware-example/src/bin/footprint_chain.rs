//! Footprint probe: the baseline shell plus the built-in coefficient set,
//! `Predictor::new` and one controller evaluation: a full `predict`
//! (moisture → load → inverse → parameters → Y1 → Hertz → disc limit, in
//! the default inverse mode) and the conservative disc limit (at the lower
//! prediction bound of the load), what a controller step runs.
//!
//! The evaluation sits in its own function, `evaluate`, so that
//! scripts/footprint.sh can also size the code reachable from one call
//! (what a firmware that received a compiled predictor would need).
#![no_std]
#![no_main]

#[path = "../board.rs"]
mod board;

use core::hint::black_box;

use fertibond_predictor::{builtin, Confidence, Predictor, SpreaderGeometry};
use panic_semihosting as _;

/// One evaluation of the chain: moisture → disc limit, and the
/// conservative limit.
#[inline(never)]
fn evaluate(p: &Predictor, moisture_pct: f32, geometry: &SpreaderGeometry) -> f32 {
    let c = black_box(Confidence::P95);
    match (
        p.predict(moisture_pct, geometry),
        p.conservative_disc_limit_rpm(moisture_pct, geometry, c),
    ) {
        (Ok(x), Ok(lower)) => x.disc_speed_limit_rpm + lower,
        _ => -1.0,
    }
}

#[cortex_m_rt::entry]
fn main() -> ! {
    let moisture_pct: f32 = black_box(12.0);
    let geometry = black_box(SpreaderGeometry {
        vane_entry_radius_m: 0.10,
        safety_factor: 1.5,
    });
    let rpm = match Predictor::new(&builtin::paper()) {
        Ok(p) => evaluate(&p, moisture_pct, &geometry),
        Err(_) => -1.0,
    };
    board::exit(black_box(rpm) > 0.0)
}
