//! The thin hardware edge shared by the firmware binaries (target only):
//! semihosting output and exit, the SysTick instruction counter and the stack
//! painter. Everything that can run on the host lives in the library.
//!
//! Panics go to `panic-semihosting` (feature `exit`): the message is printed
//! and QEMU exits with a non-zero status, so a panic can never pass for a
//! successful run. HardFaults print the stacked frame and exit the same way
//! (see [`hard_fault`]). The `panic-check` and `hardfault-check` binaries
//! prove both in every `scripts/firmware.sh` run.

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

/// The calibration loop, at one address: `delay`'s `.p2align` padding
/// (0 to 3 `nop`s) differs between inlined copies, which would bias the
/// difference of two calls by a few instructions.
#[inline(never)]
fn spin(n: u32) {
    cortex_m::asm::delay(n);
}

/// SysTick ticks spent in `f` (at most 2^24 - 1; longer work wraps). One
/// function, never inlined, behind a `dyn` call: every measurement runs the
/// same window code, so its overhead is one constant whatever the
/// optimiser does to the callers (unrolling, inlining).
#[inline(never)]
fn window(f: &mut dyn FnMut()) -> u32 {
    let a = SYST::get_current();
    core::sync::atomic::compiler_fence(core::sync::atomic::Ordering::SeqCst);
    f();
    core::sync::atomic::compiler_fence(core::sync::atomic::Ordering::SeqCst);
    let b = SYST::get_current();
    a.wrapping_sub(b) & 0x00FF_FFFF
}

/// Runs per measurement; the minimum is kept (SysTick quantizes a window to
/// whole ticks, 1/6.4 instruction at shift = 8).
pub const REPEATS: u32 = 5;

/// Iterations of the calibration loop (two instructions each).
const CALIBRATION_ITERATIONS: u32 = 2_000;

impl InstructionCounter {
    /// Starts SysTick free-running on the core clock and calibrates it.
    pub fn start(mut syst: SYST) -> Self {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(0x00FF_FFFF);
        syst.clear_current();
        syst.enable_counter();
        // The counter keeps running when the `SYST` token goes out of scope;
        // reads go through `SYST::get_current`, which needs no token.
        let mut c = Self {
            ticks_per_instruction: 1.0,
            overhead_ticks: 0,
            deterministic: false,
        };
        c.overhead_ticks = c.min_ticks(|| ());
        // Both lengths at one call site, so the window overhead cancels.
        let mut spread = [(0u32, 0u32); 2];
        for (s, n) in spread
            .iter_mut()
            .zip([CALIBRATION_ITERATIONS, 2 * CALIBRATION_ITERATIONS])
        {
            *s = c.spread_ticks(|| spin(core::hint::black_box(n)));
        }
        let [(short, _), (long, long_max)] = spread;
        c.ticks_per_instruction =
            long.saturating_sub(short) as f32 / (2 * CALIBRATION_ITERATIONS) as f32;
        // Deterministic if repeated runs agree to within two ticks (a third
        // of an instruction at shift = 8) and the ratio is the one of some
        // shift: 25 MHz × 2^N ns = 0.025 × 2^N ticks per instruction.
        let ratio_ok = (0..=10).any(|n| {
            let expected = 0.025 * (1u32 << n) as f32;
            (c.ticks_per_instruction / expected - 1.0).abs() < 0.01
        });
        c.deterministic = long_max - long <= 2 && ratio_ok;
        c
    }

    /// The fewest and the most ticks over [`REPEATS`] runs of `f`.
    fn spread_ticks<R>(&self, mut f: impl FnMut() -> R) -> (u32, u32) {
        let (mut lo, mut hi) = (u32::MAX, 0);
        for _ in 0..REPEATS {
            let t = window(&mut || {
                core::hint::black_box(f());
            });
            lo = lo.min(t);
            hi = hi.max(t);
        }
        (lo, hi)
    }

    /// The fewest ticks over [`REPEATS`] runs of `f`.
    fn min_ticks<R>(&self, f: impl FnMut() -> R) -> u32 {
        self.spread_ticks(f).0
    }

    /// Instructions executed by one call of `f` (the fewest over
    /// [`REPEATS`] calls), less the measurement's own overhead, and the
    /// result of the last call. Keep `f` `#[inline(never)]` and feed it
    /// `black_box`ed inputs so the compiler cannot move work out of the
    /// window.
    pub fn instructions<R>(&self, mut f: impl FnMut() -> R) -> (f32, R) {
        let mut out = None;
        let t = self.min_ticks(|| {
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
