//! The spreader-controller firmware for QEMU's mps2-an386 (Cortex-M4F).
//!
//! Thin on purpose: it wires semihosting output to the library's demo
//! ([`spreader_firmware::demo::run`]: the prediction sweep, the control loop
//! with its sensor faults, and the coefficient-blob updates), prints
//! `FIRMWARE OK` and exits QEMU with status 0, or prints the failed check
//! and exits with status 1. A panic or HardFault also exits with status 1.
//!
//! ```text
//! cd firmware-example && cargo run --release
//! ```
#![no_std]
#![no_main]

mod board;

use core::fmt::Write;

use cortex_m_rt::entry;
use panic_semihosting as _;
use spreader_firmware::demo;

#[entry]
fn main() -> ! {
    let mut out = board::Out::open();
    let ok = match demo::run(&mut out, &demo::BLOBS) {
        Ok(()) => writeln!(out, "FIRMWARE OK").is_ok(),
        Err(e) => {
            let _ = writeln!(out, "FIRMWARE FAILED: {e}");
            false
        }
    };
    board::exit(ok)
}
