//! Proves the panic path: this firmware panics on purpose, and
//! `scripts/firmware.sh` requires QEMU to exit promptly with a non-zero
//! status and the panic message (panic-semihosting with its `exit` feature),
//! not to hang or to exit 0.
#![no_std]
#![no_main]

#[path = "../board.rs"]
mod board;

use panic_semihosting as _;

#[cortex_m_rt::entry]
fn main() -> ! {
    let readings: [f32; 2] = [12.0, 13.0];
    // An index the compiler cannot see through: a bounds-check panic.
    let i = core::hint::black_box(7usize);
    let x = readings[i];
    board::exit(x > 0.0)
}
