//! The thin hardware edge shared by the firmware binaries (target only):
//! semihosting output and exit, the SysTick instruction counter and the stack
//! painter. Everything that can run on the host lives in the library.
//!
//! Panics go to `panic-semihosting` (feature `exit`): the message is printed
//! and QEMU exits with a non-zero status, so a panic can never pass for a
//! successful run. HardFaults end the same way (see [`hard_fault`]).

#![allow(dead_code)] // each binary uses a different part of the board

use core::fmt;

use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::{exception, ExceptionFrame};
use cortex_m_semihosting::{debug, hio};

/// Semihosting stdout as a [`fmt::Write`]; writes are dropped if the host
/// refuses the stream (there is nowhere else to report it).
pub struct Out(Option<hio::HostStream>);

impl Out {
    /// Opens semihosting stdout.
    pub fn open() -> Self {
        Out(hio::hstdout().ok())
    }
}

impl fmt::Write for Out {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        match &mut self.0 {
            Some(stream) => stream.write_str(s),
            None => Err(fmt::Error),
        }
    }
}

/// Ends the QEMU run: status 0 if `success`, 1 otherwise.
pub fn exit(success: bool) -> ! {
    debug::exit(if success {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    // Only reached when semihosting is off (real hardware): stop here.
    loop {
        cortex_m::asm::bkpt();
    }
}

/// A HardFault (bad memory access, undefined instruction, ...) prints the
/// stacked frame and exits QEMU with status 1 instead of hanging.
#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    hard_fault(frame)
}

fn hard_fault(frame: &ExceptionFrame) -> ! {
    use core::fmt::Write;
    let mut out = Out::open();
    let _ = writeln!(out, "HARDFAULT {frame:?}");
    exit(false)
}

/// Counts executed instructions with SysTick under QEMU's `-icount shift=N`.
///
/// With `-icount`, QEMU's virtual clock advances exactly `2^N` ns per
/// executed instruction, and SysTick (core clock, 25 MHz on mps2-an386)
/// ticks on that clock, so SysTick ticks per instruction are a constant
/// (6.4 at shift = 8). DWT's cycle counter reads 0 in QEMU, hence SysTick.
/// The constant is calibrated at start-up against `cortex_m::asm::delay`,
/// whose loop is two instructions (`subs`, `bne`) per iteration, so the
/// figures do not rely on the clock frequency. Without `-icount` the ticks
/// follow host time and [`InstructionCounter::deterministic`] says so.
pub struct InstructionCounter {
    /// SysTick ticks per executed instruction.
    ticks_per_instruction: f32,
    /// Ticks of an empty measurement (the two SysTick reads themselves).
    overhead_ticks: u32,
    deterministic: bool,
}

/// Iterations of the calibration loop (two instructions each).
const CALIBRATION_ITERATIONS: u32 = 20_000;

impl InstructionCounter {
    /// Starts SysTick free-running on the core clock and calibrates it.
    pub fn start(mut syst: SYST) -> Self {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(0x00FF_FFFF);
        syst.clear_current();
        syst.enable_counter();
        // Keep SYST alive (it is a zero-sized token; reads go through
        // `SYST::get_current`, which needs no ownership).
        core::mem::forget(syst);
        let mut c = Self {
            ticks_per_instruction: 1.0,
            overhead_ticks: 0,
            deterministic: false,
        };
        let e1 = c.ticks(|| ());
        let e2 = c.ticks(|| ());
        c.overhead_ticks = e1.min(e2);
        let run = |n: u32| c.ticks(|| cortex_m::asm::delay(core::hint::black_box(n)));
        let short = run(CALIBRATION_ITERATIONS);
        let long = run(2 * CALIBRATION_ITERATIONS);
        let long_again = run(2 * CALIBRATION_ITERATIONS);
        c.ticks_per_instruction = long.saturating_sub(short) as f32 / (2 * CALIBRATION_ITERATIONS) as f32;
        // Deterministic if a repeated measurement agrees to within a tick
        // per 1000 instructions and the ratio is sane.
        c.deterministic = long.abs_diff(long_again) <= 40 && c.ticks_per_instruction > 0.01;
        c
    }

    /// SysTick ticks spent in `f` (at most 2^24 - 1; longer work wraps).
    #[inline(always)]
    fn ticks<R>(&self, f: impl FnOnce() -> R) -> u32 {
        let a = SYST::get_current();
        core::sync::atomic::compiler_fence(core::sync::atomic::Ordering::SeqCst);
        let r = f();
        core::hint::black_box(r);
        core::sync::atomic::compiler_fence(core::sync::atomic::Ordering::SeqCst);
        let b = SYST::get_current();
        a.wrapping_sub(b) & 0x00FF_FFFF
    }

    /// Instructions executed by `f`, less the measurement's own overhead,
    /// and `f`'s result. Keep `f` `#[inline(never)]` and feed it
    /// `black_box`ed inputs so the compiler cannot move work out of the
    /// window.
    pub fn instructions<R>(&self, f: impl FnOnce() -> R) -> (f32, R) {
        let mut out = None;
        let t = self.ticks(|| {
            out = Some(f());
        });
        let n = t.saturating_sub(self.overhead_ticks) as f32 / self.ticks_per_instruction;
        match out {
            Some(r) => (n, r),
            None => exit(false),
        }
    }

    /// SysTick ticks per instruction found by the calibration.
    pub fn ticks_per_instruction(&self) -> f32 {
        self.ticks_per_instruction
    }

    /// Whether the counts are deterministic (QEMU ran with `-icount`).
    pub fn deterministic(&self) -> bool {
        self.deterministic
    }
}

/// The word painted into free stack.
const PAINT: u32 = 0xA5C3_5A3C;
/// Bytes left unpainted below the painter's own stack pointer.
const PAINT_MARGIN: usize = 64;

extern "C" {
    /// The lowest address the stack may grow to (cortex-m-rt's `link.x`:
    /// the end of `.bss`/`.uninit`).
    static _stack_end: u32;
}

/// Measures worst-case stack use by painting: fill the free stack with a
/// pattern, run the work, and find the lowest word that changed.
pub struct StackProbe {
    bottom: usize,
    top: usize,
}

impl StackProbe {
    /// Paints every free stack word from the stack's lowest address up to a
    /// little below the current stack pointer.
    #[inline(never)]
    pub fn paint() -> Self {
        let sp = cortex_m::register::msp::read() as usize;
        // `_stack_end` is a linker symbol; only its address is taken.
        let bottom = core::ptr::addr_of!(_stack_end) as usize;
        let top = (sp - PAINT_MARGIN) & !3;
        let mut a = bottom;
        while a < top {
            // SAFETY: [bottom, top) is RAM between the end of the statics
            // and (below) the live stack, so no live object is overwritten.
            unsafe { core::ptr::write_volatile(a as *mut u32, PAINT) };
            a += 4;
        }
        Self { bottom, top }
    }

    /// Bytes of stack used below `caller_sp` (the stack pointer of the frame
    /// that ran the work) since [`StackProbe::paint`]; `None` if the work
    /// reached the bottom of the stack (an overflow).
    #[inline(never)]
    pub fn used_below(&self, caller_sp: usize) -> Option<usize> {
        let mut a = self.bottom;
        while a < self.top {
            // SAFETY: as in `paint`, the range is ours and word-aligned.
            if unsafe { core::ptr::read_volatile(a as *const u32) } != PAINT {
                break;
            }
            a += 4;
        }
        if a == self.bottom {
            None
        } else {
            Some(caller_sp.saturating_sub(a))
        }
    }

    /// The current stack pointer.
    #[inline(always)]
    pub fn sp() -> usize {
        cortex_m::register::msp::read() as usize
    }
}
