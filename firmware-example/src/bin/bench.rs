//! The benchmark figures of the firmware, measured on the Cortex-M4F under
//! QEMU. Run it with instruction counting on:
//!
//! ```text
//! cd firmware-example && cargo build --release
//! qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
//!   -semihosting-config enable=on,target=native -icount shift=8 \
//!   -kernel target/thumbv7em-none-eabihf/release/bench
//! ```
//!
//! (`bash scripts/firmware.sh --figures` does that and adds the sizes.)
//!
//! - **Instructions** of one full evaluation (moisture → load → bonding
//!   parameters, inverse solve included → Y1 → Hertz speed → disc limit:
//!   `Predictor::predict`), at every moisture of the demo sweep, in both
//!   inverse modes, of the prediction bounds (`predict_bounds`) and the
//!   conservative disc limit, and of one controller step (monitor +
//!   predict), on the predicted load and on its lower bound. Counted
//!   with SysTick under `-icount` (see `board::InstructionCounter`); each
//!   figure includes a few dozen instructions of call, argument and result
//!   handling, so it is an upper bound (`scripts/trace_count.sh` gives the
//!   exact count of every `predict` call from an instruction trace).
//! - **Stack**, worst case by painting (see `board::StackProbe`), of the
//!   same calls and of a blob update.
//!
//! Each figure prints as `FIGURE <name> <value> <unit>`. The run exits with
//! status 1 if a measurement is impossible (no `-icount`, a stack overflow)
//! but not because a figure misses its target: the figures are reported,
//! `scripts/firmware.sh` compares them with the targets.
#![no_std]
#![no_main]

#[path = "../board.rs"]
mod board;

use core::fmt::Write;
use core::hint::black_box;

use board::{InstructionCounter, Out, StackProbe};
use cortex_m_rt::entry;
use fertibond_predictor::{
    builtin, Bounds, CoefficientSet, Confidence, Error, InverseMode, Prediction, Predictor,
    SpreaderGeometry,
};
use panic_semihosting as _;
use spreader_firmware::control::{Controller, ControllerConfig, LimitBasis, Status};
use spreader_firmware::demo::{BLOBS, SWEEP_PCT};

#[inline(never)]
fn predict(p: &Predictor, m: f32, g: &SpreaderGeometry) -> Result<Prediction, Error> {
    p.predict(m, g)
}

#[inline(never)]
fn predict_bounds(
    p: &Predictor,
    m: f32,
    g: &SpreaderGeometry,
    c: Confidence,
) -> Result<(Prediction, Bounds), Error> {
    p.predict_bounds(m, g, c)
}

#[inline(never)]
fn conservative(p: &Predictor, m: f32, g: &SpreaderGeometry, c: Confidence) -> Result<f32, Error> {
    p.conservative_disc_limit_rpm(m, g, c)
}

#[inline(never)]
fn step(c: &mut Controller, m: f32) -> Status {
    c.evaluate(m)
}

#[inline(never)]
fn load_blob(bytes: &[u8]) -> Result<Predictor, Error> {
    CoefficientSet::from_blob(bytes).and_then(|s| Predictor::new(&s))
}

#[inline(never)]
fn update(c: &mut Controller, bytes: &[u8], scratch: &mut CoefficientSet) -> bool {
    c.load_coefficients(bytes, scratch).is_ok()
}

#[inline(never)]
fn load_blob_into(bytes: &[u8], scratch: &mut CoefficientSet) -> Result<Predictor, Error> {
    Predictor::from_blob_into(bytes, scratch)
}

#[inline(never)]
fn compile_blob(p: &mut Predictor, bytes: &[u8], scratch: &mut CoefficientSet) -> bool {
    p.compile_blob_into(bytes, scratch).is_ok()
}

#[inline(never)]
fn compile(p: &mut Predictor, set: &CoefficientSet) -> bool {
    p.compile_into(set).is_ok()
}

#[inline(never)]
fn paper_into(scratch: &mut CoefficientSet) -> u16 {
    builtin::paper_into(scratch);
    scratch.format_version
}

#[inline(never)]
fn start(c: &mut Controller, scratch: &mut CoefficientSet) -> bool {
    c.init_builtin(ControllerConfig::default(), scratch).is_ok()
}

/// A known stack consumer for the painter's self-check: a 1 KiB frame.
#[inline(never)]
fn burn_1k(seed: u8) -> u8 {
    let mut buf = [0u8; 1024];
    for (i, b) in buf.iter_mut().enumerate() {
        *b = seed.wrapping_add(i as u8);
    }
    black_box(&mut buf);
    buf.iter().fold(0, |a, b| a ^ b)
}

/// Worst-case stack of `f`, bytes, by painting.
#[inline(never)]
fn stack_of<R>(f: impl FnOnce() -> R) -> Option<usize> {
    let probe = StackProbe::paint();
    let sp = StackProbe::sp();
    black_box(f());
    probe.used_below(sp)
}

struct Range {
    min: f32,
    max: f32,
}

impl Range {
    fn new() -> Self {
        Self {
            min: f32::INFINITY,
            max: 0.0,
        }
    }
    fn add(&mut self, v: f32) {
        self.min = self.min.min(v);
        self.max = self.max.max(v);
    }
}

/// A stage's outcome: `Ok(false)` when a measurement was impossible (the
/// stage has said why).
type Stage = Result<bool, core::fmt::Error>;

fn run(out: &mut Out) -> Stage {
    let cp = match cortex_m::Peripherals::take() {
        Some(cp) => cp,
        None => return Ok(false),
    };
    let counter = InstructionCounter::start(cp.SYST);
    if !self_checks(out, &counter)? {
        return Ok(false);
    }
    let geometry = ControllerConfig::default().geometry;
    let set = builtin::paper();
    let predictor = match Predictor::new(&set) {
        Ok(p) => p,
        Err(e) => {
            writeln!(out, "BENCH FAILED: built-in set: {e}")?;
            return Ok(false);
        }
    };
    drop(set);
    if !sweep(out, &counter, &predictor, &geometry)? {
        return Ok(false);
    }
    bounds(out, &counter, &predictor, &geometry)?;
    let mut c = Controller::unloaded();
    let mut scratch = CoefficientSet::empty();
    if !controller_steps(out, &counter, &mut c, &mut scratch)? {
        return Ok(false);
    }
    if !blob_paths(out, &counter, &predictor, &mut c, &mut scratch)? {
        return Ok(false);
    }
    writeln!(
        out,
        "INFO size_of_predictor={} size_of_controller={} size_of_coefficient_set={}",
        core::mem::size_of::<Predictor>(),
        core::mem::size_of::<Controller>(),
        core::mem::size_of::<CoefficientSet>()
    )?;
    writeln!(out, "BENCH OK")?;
    Ok(true)
}

/// The instruction counter runs under `-icount`, and the stack painter
/// measures a 1 KiB frame as at least 1 KiB and not much more.
fn self_checks(out: &mut Out, counter: &InstructionCounter) -> Stage {
    writeln!(
        out,
        "INFO systick_ticks_per_instruction={} deterministic={}",
        counter.ticks_per_instruction(),
        counter.deterministic()
    )?;
    if !counter.deterministic() {
        writeln!(
            out,
            "BENCH FAILED: instruction counts need QEMU's -icount (e.g. -icount shift=8)"
        )?;
        return Ok(false);
    }
    match stack_of(|| burn_1k(black_box(7))) {
        Some(s) if (1024..=1024 + 128).contains(&s) => {
            writeln!(out, "INFO stack_probe_selfcheck_1KiB_frame={s} bytes")?
        }
        other => {
            writeln!(
                out,
                "BENCH FAILED: stack painter measured {other:?} bytes for a 1 KiB frame"
            )?;
            return Ok(false);
        }
    }
    Ok(true)
}

/// One full evaluation at mid-range, measured twice at the same call site
/// (the count must repeat), and the sweep: feasible evaluations (inverse
/// solved) and the early-out `Infeasible` ones, separately, in both
/// inverse modes.
fn sweep(
    out: &mut Out,
    counter: &InstructionCounter,
    predictor: &Predictor,
    geometry: &SpreaderGeometry,
) -> Stage {
    let table = predictor.clone().with_mode(InverseMode::Table9).ok();

    let mut counts = [0.0f32; 2];
    for n in counts.iter_mut() {
        *n = counter
            .instructions(|| predict(black_box(predictor), black_box(12.0), black_box(geometry)))
            .0;
    }
    writeln!(
        out,
        "FIGURE instructions_predict_12pct {:.0} instructions",
        counts[0]
    )?;
    // SysTick resolves 1/6.4 instruction: compare whole instructions.
    writeln!(
        out,
        "INFO repeat_identical={}",
        (counts[0] - counts[1]).abs() < 0.5
    )?;

    let mut feasible = Range::new();
    let mut infeasible = Range::new();
    let mut table_range = Range::new();
    let mut worst_stack = 0usize;
    for m in SWEEP_PCT {
        let (n, r) = counter
            .instructions(|| predict(black_box(predictor), black_box(m), black_box(geometry)));
        match r {
            Ok(_) => feasible.add(n),
            Err(_) => infeasible.add(n),
        }
        writeln!(
            out,
            "INFO moisture_pct={m} instructions={n:.0} ok={}",
            r.is_ok()
        )?;
        match stack_of(|| predict(black_box(predictor), black_box(m), black_box(geometry))) {
            Some(s) => worst_stack = worst_stack.max(s),
            None => {
                writeln!(out, "BENCH FAILED: stack overflow in predict")?;
                return Ok(false);
            }
        }
        if let Some(t) = &table {
            let (n, _) =
                counter.instructions(|| predict(black_box(t), black_box(m), black_box(geometry)));
            table_range.add(n);
            if let Some(s) = stack_of(|| predict(black_box(t), black_box(m), black_box(geometry))) {
                worst_stack = worst_stack.max(s);
            }
        }
    }
    writeln!(
        out,
        "FIGURE instructions_predict_max {:.0} instructions",
        feasible.max
    )?;
    writeln!(
        out,
        "FIGURE instructions_predict_min {:.0} instructions",
        feasible.min
    )?;
    writeln!(
        out,
        "FIGURE instructions_predict_infeasible_max {:.0} instructions",
        infeasible.max
    )?;
    if table.is_some() {
        writeln!(
            out,
            "FIGURE instructions_predict_table9_max {:.0} instructions",
            table_range.max
        )?;
    }
    writeln!(out, "FIGURE stack_predict_max {worst_stack} bytes")?;
    Ok(true)
}

/// The prediction bounds (the whole chain plus both intervals) and the
/// conservative disc limit alone (the moisture line's interval), worst over
/// the sweep's feasible moistures, at the highest level.
fn bounds(
    out: &mut Out,
    counter: &InstructionCounter,
    predictor: &Predictor,
    geometry: &SpreaderGeometry,
) -> Result<(), core::fmt::Error> {
    let conf = Confidence::P999;
    let mut bounds_max = 0.0f32;
    let mut lower_max = 0.0f32;
    let mut bounds_stack = 0usize;
    for m in SWEEP_PCT {
        let (n, r) = counter.instructions(|| {
            predict_bounds(
                black_box(predictor),
                black_box(m),
                black_box(geometry),
                black_box(conf),
            )
        });
        if r.is_ok() {
            bounds_max = bounds_max.max(n);
        }
        let (n, _) = counter.instructions(|| {
            conservative(
                black_box(predictor),
                black_box(m),
                black_box(geometry),
                black_box(conf),
            )
        });
        lower_max = lower_max.max(n);
        if let Some(s) = stack_of(|| {
            predict_bounds(
                black_box(predictor),
                black_box(m),
                black_box(geometry),
                black_box(conf),
            )
            .is_ok()
        }) {
            bounds_stack = bounds_stack.max(s);
        }
    }
    writeln!(
        out,
        "FIGURE instructions_predict_bounds_max {:.0} instructions",
        bounds_max
    )?;
    writeln!(
        out,
        "FIGURE instructions_conservative_limit_max {:.0} instructions",
        lower_max
    )?;
    writeln!(out, "FIGURE stack_predict_bounds_max {bounds_stack} bytes")?;
    Ok(())
}

/// Start-up in place (the firmware's path: the built-in set written into
/// the scratch, compiled into the controller's storage), the controller's
/// steps over the sweep on the predicted load and on its lower bound, and
/// a restart on the default configuration.
fn controller_steps(
    out: &mut Out,
    counter: &InstructionCounter,
    c: &mut Controller,
    scratch: &mut CoefficientSet,
) -> Stage {
    match stack_of(|| start(black_box(&mut *c), black_box(&mut *scratch))) {
        Some(s) if c.fallback_rpm() > 0.0 => {
            writeln!(out, "FIGURE stack_controller_start {s} bytes")?
        }
        Some(_) => {
            writeln!(out, "BENCH FAILED: controller start-up failed")?;
            return Ok(false);
        }
        None => {
            writeln!(
                out,
                "BENCH FAILED: stack overflow in the controller start-up"
            )?;
            return Ok(false);
        }
    }
    let mut step_max = 0.0f32;
    let mut step_stack = 0usize;
    for (k, m) in SWEEP_PCT.iter().enumerate() {
        let (n, st) = counter.instructions(|| step(black_box(&mut *c), black_box(*m)));
        // The first readings only warm up the monitor (no prediction).
        if k >= 3 && st.prediction.is_some() {
            step_max = step_max.max(n);
        }
        if let Some(s) = stack_of(|| step(black_box(&mut *c), black_box(*m))) {
            step_stack = step_stack.max(s);
        }
    }
    writeln!(
        out,
        "FIGURE instructions_controller_step_max {:.0} instructions",
        step_max
    )?;
    writeln!(out, "FIGURE stack_controller_step_max {step_stack} bytes")?;

    // The same steps on the lower load bound (the conservative limit), by
    // the same controller reconfigured (a second one would not fit the
    // stack beside the by-value paths measured below).
    let lower_config = ControllerConfig {
        limit_basis: LimitBasis::LowerBound(Confidence::P95),
        ..ControllerConfig::default()
    };
    let lc = &mut *c;
    if lc.init_builtin(lower_config, scratch).is_err() {
        writeln!(out, "BENCH FAILED: conservative controller start-up failed")?;
        return Ok(false);
    }
    let mut lower_step_max = 0.0f32;
    let mut lower_step_stack = 0usize;
    for (k, m) in SWEEP_PCT.iter().enumerate() {
        let (n, st) = counter.instructions(|| step(black_box(lc), black_box(*m)));
        if k >= 3 && st.prediction.is_some() {
            lower_step_max = lower_step_max.max(n);
        }
        if let Some(s) = stack_of(|| step(black_box(lc), black_box(*m))) {
            lower_step_stack = lower_step_stack.max(s);
        }
    }
    writeln!(
        out,
        "FIGURE instructions_controller_step_lower_bound_max {:.0} instructions",
        lower_step_max
    )?;
    writeln!(
        out,
        "FIGURE stack_controller_step_lower_bound_max {lower_step_stack} bytes"
    )?;
    if c.init_builtin(ControllerConfig::default(), scratch)
        .is_err()
    {
        writeln!(out, "BENCH FAILED: controller restart failed")?;
        return Ok(false);
    }
    Ok(true)
}

/// A blob load: decode in place, CRC, validate, compile in place (the path
/// the controller takes), the by-value paths for comparison, and a blob
/// update of the controller `c`.
fn blob_paths(
    out: &mut Out,
    counter: &InstructionCounter,
    predictor: &Predictor,
    c: &mut Controller,
    scratch: &mut CoefficientSet,
) -> Stage {
    let mut work = Predictor::unloaded();
    let (n, ok) = counter.instructions(|| {
        compile_blob(
            black_box(&mut work),
            black_box(BLOBS.paper),
            black_box(&mut *scratch),
        )
    });
    if !ok || work != *predictor {
        writeln!(
            out,
            "BENCH FAILED: the paper blob did not compile to the built-in predictor"
        )?;
        return Ok(false);
    }
    writeln!(out, "FIGURE instructions_blob_load {:.0} instructions", n)?;
    let (n, _) =
        counter.instructions(|| load_blob_into(black_box(BLOBS.paper), black_box(&mut *scratch)));
    writeln!(out, "INFO instructions_blob_load_from_blob_into={n:.0}")?;
    let (n, _) = counter.instructions(|| load_blob(black_box(BLOBS.paper)));
    writeln!(out, "INFO instructions_blob_load_by_value={n:.0}")?;
    writeln!(out, "INFO blob_bytes={}", BLOBS.paper.len())?;
    if let Some(s) = stack_of(|| {
        compile_blob(
            black_box(&mut work),
            black_box(BLOBS.paper),
            black_box(&mut *scratch),
        )
    }) {
        writeln!(out, "FIGURE stack_predictor_compile_blob_into {s} bytes")?;
    }
    if let Some(s) =
        stack_of(|| load_blob_into(black_box(BLOBS.paper), black_box(&mut *scratch)).is_ok())
    {
        writeln!(out, "INFO stack_predictor_from_blob_into={s} bytes")?;
    }
    if let Some(s) = stack_of(|| CoefficientSet::from_blob(black_box(BLOBS.paper)).is_ok()) {
        writeln!(out, "INFO stack_from_blob_by_value={s} bytes")?;
    }
    if let Some(s) = stack_of(|| paper_into(black_box(&mut *scratch))) {
        writeln!(out, "FIGURE stack_builtin_paper_into {s} bytes")?;
    }
    if let Some(s) = stack_of(|| compile(black_box(&mut work), black_box(&*scratch))) {
        writeln!(out, "FIGURE stack_predictor_compile_into {s} bytes")?;
    }
    let set = builtin::paper();
    if let Some(s) = stack_of(|| Predictor::new(black_box(&set)).is_ok()) {
        writeln!(out, "INFO stack_predictor_new_by_value={s} bytes")?;
    }
    drop(set);
    if let Some(s) = stack_of(|| black_box(builtin::paper()).format_version) {
        writeln!(out, "INFO stack_builtin_paper_by_value={s} bytes")?;
    }
    if let Some(s) =
        stack_of(|| Controller::with_builtin(black_box(ControllerConfig::default())).is_ok())
    {
        writeln!(out, "INFO stack_controller_with_builtin_by_value={s} bytes")?;
    }
    match stack_of(|| {
        update(
            black_box(&mut *c),
            black_box(BLOBS.paper),
            black_box(&mut *scratch),
        )
    }) {
        Some(s) => writeln!(out, "FIGURE stack_blob_update {s} bytes")?,
        None => {
            writeln!(out, "BENCH FAILED: stack overflow in the blob update")?;
            return Ok(false);
        }
    }
    Ok(true)
}

#[entry]
fn main() -> ! {
    let mut out = Out::open();
    let ok = matches!(run(&mut out), Ok(true));
    board::exit(ok)
}
