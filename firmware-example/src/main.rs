//! The spreader-controller firmware for QEMU's mps2-an386 (Cortex-M4F).
//!
//! Thin on purpose: it wires semihosting output to the library's demo
//! ([`spreader_firmware::demo::run`]: the prediction sweep, the control loop
//! with its sensor faults, and the coefficient-blob updates), prints
//! `FIRMWARE OK` and exits QEMU with status 0, or prints the failed check
//! and exits with status 1. A panic or HardFault also exits with status 1,
//! and so does a demo that used up the whole stack (found by painting).
//!
//! ```text
//! cd firmware-example && cargo run --release
//! ```
#![no_std]
#![no_main]

mod board;

use core::fmt::Write;

use cortex_m_rt::entry;
use fertibond_predictor::{builtin, CoefficientSet};
use panic_semihosting as _;
use spreader_firmware::demo;

#[entry]
fn main() -> ! {
    // Paint the free stack first: the demo's worst case is printed at the end.
    let probe = board::StackProbe::paint();
    let sp = board::StackProbe::sp();
    let mut out = board::Out::open();
    // The blob-update scratch set (3.3 KB) lives in a static, not on the
    // stack; `singleton!` hands out its one `&'static mut`.
    let Some(scratch) = cortex_m::singleton!(: CoefficientSet = builtin::paper()) else {
        let _ = writeln!(out, "FIRMWARE FAILED: scratch set taken twice");
        board::exit(false)
    };
    let result = demo::run(&mut out, &demo::BLOBS, scratch);
    let stack = probe.used_below(sp);
    let ok = match result {
        Ok(()) => {
            let _ = writeln!(out, "INFO demo_stack_max_bytes={stack:?}");
            writeln!(out, "FIRMWARE OK").is_ok()
        }
        Err(e) => {
            let _ = writeln!(out, "FIRMWARE FAILED: {e}");
            false
        }
    };
    board::exit(ok && stack.is_some())
}
