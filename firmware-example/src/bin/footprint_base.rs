//! Footprint probe, baseline: the firmware shell (runtime, semihosting exit,
//! fault handler) with an opaque input and output but no predictor. The
//! predictor's flash and RAM are `footprint-chain` (or `footprint-blob`)
//! minus this (see scripts/footprint.sh).
#![no_std]
#![no_main]

#[path = "../board.rs"]
mod board;

use core::hint::black_box;

use panic_semihosting as _;

#[cortex_m_rt::entry]
fn main() -> ! {
    let moisture_pct: f32 = black_box(12.0);
    let rpm = black_box(moisture_pct * 2.0);
    board::exit(rpm > 0.0)
}
