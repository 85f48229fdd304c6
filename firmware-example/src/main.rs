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

use core::cell::RefCell;
use core::fmt::Write;

use cortex_m::interrupt::Mutex;

use cortex_m_rt::entry;
use panic_semihosting as _;
use spreader_firmware::control::Controller;
use spreader_firmware::demo;

static CONTROLLER: Mutex<RefCell<Controller>> = Mutex::new(RefCell::new(Controller::unloaded()));
static SCRATCH: Mutex<RefCell<demo::Scratch>> = Mutex::new(RefCell::new(demo::Scratch::new()));

/// The demo in a frame of its own, below the stack pointer `main` measures
/// from: inlined into `main`, its locals would sit above that pointer and
/// escape the painted figure.
#[inline(never)]
fn run_demo(
    out: &mut board::Out,
    controller: &mut Controller,
    scratch: &mut demo::Scratch,
) -> Result<(), demo::DemoError> {
    demo::run(out, &demo::BLOBS, controller, scratch)
}

#[entry]
fn main() -> ! {
    // Paint the free stack first: the demo's worst case is printed at the end.
    let probe = board::StackProbe::paint();
    let sp = board::StackProbe::sp();
    let mut out = board::Out::open();
    // The controller (3.8 KB) and the demo's scratch storage (13 KB) live in
    // statics initialised by `const fn`s (copied from flash at reset, never
    // built on the stack). The demo runs inside one critical section, which
    // hands out their `&mut`s.
    let result = cortex_m::interrupt::free(|cs| {
        let mut controller = CONTROLLER.borrow(cs).borrow_mut();
        let mut scratch = SCRATCH.borrow(cs).borrow_mut();
        run_demo(&mut out, &mut controller, &mut scratch)
    });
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
