//! The demo that the firmware runs under QEMU and the host reference runs on
//! the host, printing the same lines, so `scripts/firmware.sh` can compare
//! the two number by number. It also checks the controller's behaviour as it
//! goes and returns the first broken expectation as an error, so the firmware
//! exits non-zero when the logic misbehaves on the target.
//!
//! Output lines (one `key=value` per field, floats in shortest round-trip
//! exponent form, printed by [`crate::decimal`] with a small stack):
//!
//! - `PRED set=... mode=... moisture_pct=... max_load_N=... A_N_per_m3=...
//!   B_N_per_m3=... C_Pa=... D_Pa=... E_mm=... displacement_at_peak_mm=...
//!   surface_load_N=... impact_speed_limit_m_per_s=... disc_speed_limit_rpm=...`
//!   or, when the chain fails, `PRED ... moisture_pct=... error=<kind> ...`;
//! - `BOUNDS set=... mode=... confidence=... moisture_pct=... max_load_lower_N=...
//!   max_load_upper_N=... disc_speed_limit_lower_rpm=... disc_speed_limit_upper_rpm=...
//!   surface_load_lower_N=... surface_load_upper_N=...` (the prediction
//!   bounds) or `BOUNDS ... error=<kind> ...`;
//! - `CTRL step=... reading_pct=... limit_rpm=... fault=<kind> clamped=0|1
//!   source=builtin|blob basis=predicted|lower-<confidence>`;
//! - `BLOB case=... result=accepted|rejected:<kind> source=...`.

use core::fmt::{self, Write};

use fertibond_predictor::{
    builtin, BlobError, CoefficientSet, Confidence, Error, InverseMode, Prediction, PredictionOf,
    Predictor, ReferencePredictor, SpreaderGeometry,
};

use crate::control::{
    Controller, ControllerConfig, ControllerError, DiscDrive, Fault, LimitBasis, SetSource, Status,
};
use crate::decimal::{Sci32, Sci64};
use crate::sensor::{ScriptedSensor, SensorFault};

/// Moistures of the sweep, % (the paper's range 7.4 to 18.9 %, ends
/// included, and the Table-9 moistures).
pub const SWEEP_PCT: [f32; 16] = [
    7.4, 8.0, 9.0, 10.0, 10.3, 11.0, 12.0, 13.0, 13.6, 14.0, 15.0, 16.0, 17.0, 18.0, 18.5, 18.9,
];

/// The blobs the demo feeds the controller (see `build.rs`).
#[derive(Debug, Clone, Copy)]
pub struct Blobs<'a> {
    /// The built-in paper set as a blob.
    pub paper: &'a [u8],
    /// A valid field calibration (10 % denser pellet).
    pub field: &'a [u8],
    /// A well-formed blob with an impossible moisture range.
    pub invalid: &'a [u8],
    /// The paper set in blob format 1 (no prediction intervals).
    pub paper_format1: &'a [u8],
}

/// The blobs compiled into this binary from `$OUT_DIR`.
pub const BLOBS: Blobs<'static> = Blobs {
    paper: include_bytes!(concat!(env!("OUT_DIR"), "/paper.blob")),
    field: include_bytes!(concat!(env!("OUT_DIR"), "/field.blob")),
    invalid: include_bytes!(concat!(env!("OUT_DIR"), "/invalid.blob")),
    paper_format1: include_bytes!(concat!(env!("OUT_DIR"), "/paper-format1.blob")),
};

/// The largest blob the demo copies to corrupt it, bytes.
pub const COPY_CAPACITY: usize = 4096;

/// Why the demo stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DemoError {
    /// Writing the output failed.
    Output,
    /// The controller could not be built.
    Controller(ControllerError),
    /// A check of the controller's behaviour failed; the string says which.
    Check(&'static str),
}

impl From<fmt::Error> for DemoError {
    fn from(_: fmt::Error) -> Self {
        DemoError::Output
    }
}

impl fmt::Display for DemoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DemoError::Output => write!(f, "writing the demo output failed"),
            DemoError::Controller(e) => write!(f, "{e}"),
            DemoError::Check(what) => write!(f, "check failed: {what}"),
        }
    }
}

fn check(ok: bool, what: &'static str) -> Result<(), DemoError> {
    if ok {
        Ok(())
    } else {
        Err(DemoError::Check(what))
    }
}

/// `PRED` fields of one prediction.
struct PredictionFields<'a>(&'a Prediction);

impl fmt::Display for PredictionFields<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.0;
        write!(
            f,
            "max_load_N={} A_N_per_m3={} B_N_per_m3={} C_Pa={} D_Pa={} E_mm={} \
             displacement_at_peak_mm={} surface_load_N={} impact_speed_limit_m_per_s={} \
             disc_speed_limit_rpm={}",
            Sci32(p.max_load_n),
            Sci32(p.a_n_per_m3),
            Sci32(p.b_n_per_m3),
            Sci32(p.c_pa),
            Sci32(p.d_pa),
            Sci32(p.e_mm),
            Sci32(p.displacement_at_peak_mm),
            Sci32(p.surface_load_n),
            Sci32(p.impact_speed_limit_m_per_s),
            Sci32(p.disc_speed_limit_rpm)
        )
    }
}

/// `error=` fields of a predictor error (numbers as separate fields so they
/// are compared with the numeric tolerance).
struct ErrorFields(Error);

impl fmt::Display for ErrorFields {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Error::NonFinite(what) => write!(f, "error=non-finite what={}", Token(what)),
            Error::OutOfRange {
                value, min, max, ..
            } => {
                write!(
                    f,
                    "error=out-of-range value={} min={} max={}",
                    Sci64(value),
                    Sci64(min),
                    Sci64(max)
                )
            }
            Error::Infeasible {
                target,
                reachable_min,
                reachable_max,
            } => write!(
                f,
                "error=infeasible target_N={} reachable_min_N={} reachable_max_N={}",
                Sci64(target),
                Sci64(reachable_min),
                Sci64(reachable_max)
            ),
            Error::Blob(b) => write!(f, "error=blob-{}", blob_kind(b)),
            Error::InvalidModel(why) => write!(f, "error=invalid-model why={}", Token(why)),
            Error::NoUncertainty(what) => write!(f, "error=no-uncertainty what={}", Token(what)),
            Error::Capacity { .. } => write!(f, "error=capacity"),
            Error::Arity { .. } => write!(f, "error=arity"),
            _ => write!(f, "error=other"),
        }
    }
}

/// A text printed as one whitespace-free token (spaces become `_`).
struct Token<'a>(&'a str);

impl fmt::Display for Token<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in self.0.chars() {
            f.write_char(if c.is_whitespace() { '_' } else { c })?;
        }
        Ok(())
    }
}

fn blob_kind(b: BlobError) -> &'static str {
    match b {
        BlobError::Truncated { .. } => "truncated",
        BlobError::BadMagic(_) => "magic",
        BlobError::UnsupportedVersion { .. } => "version",
        BlobError::Length { .. } => "length",
        BlobError::Crc { .. } => "crc",
        BlobError::Decode => "decode",
        _ => "other",
    }
}

fn fault_kind(f: &Option<Fault>) -> &'static str {
    match f {
        None => "none",
        Some(Fault::Sensor(SensorFault::NonFinite)) => "non-finite",
        Some(Fault::Sensor(SensorFault::OutOfRange { .. })) => "out-of-range",
        Some(Fault::Sensor(SensorFault::Stuck { .. })) => "stuck",
        Some(Fault::Recovering { .. }) => "recovering",
        Some(Fault::Model(_)) => "model",
    }
}

fn source_name(s: SetSource) -> &'static str {
    match s {
        SetSource::Builtin => "builtin",
        SetSource::Blob => "blob",
    }
}

fn mode_name(m: InverseMode) -> &'static str {
    match m {
        InverseMode::MinimumDistance => "min-distance",
        InverseMode::Table9 => "table9",
    }
}

/// Prints one `PRED` line for `moisture_pct`.
pub fn print_prediction(
    out: &mut impl Write,
    set: &str,
    predictor: &Predictor,
    geometry: &SpreaderGeometry,
    moisture_pct: f32,
) -> fmt::Result {
    write!(
        out,
        "PRED set={set} mode={} moisture_pct={} ",
        mode_name(predictor.mode()),
        Sci32(moisture_pct)
    )?;
    match predictor.predict(moisture_pct, geometry) {
        Ok(p) => writeln!(out, "{}", PredictionFields(&p)),
        Err(e) => writeln!(out, "{}", ErrorFields(e)),
    }
}

/// The confidence of the demo's `BOUNDS` lines and conservative control.
pub const DEMO_CONFIDENCE: Confidence = Confidence::P95;

/// Prints one `BOUNDS` line for `moisture_pct` at `confidence`.
pub fn print_bounds(
    out: &mut impl Write,
    set: &str,
    predictor: &Predictor,
    geometry: &SpreaderGeometry,
    moisture_pct: f32,
    confidence: Confidence,
) -> fmt::Result {
    write!(
        out,
        "BOUNDS set={set} mode={} confidence={} moisture_pct={} ",
        mode_name(predictor.mode()),
        Sci64(confidence.level()),
        Sci32(moisture_pct)
    )?;
    match predictor.predict_bounds(moisture_pct, geometry, confidence) {
        Ok((_, b)) => writeln!(
            out,
            "max_load_lower_N={} max_load_upper_N={} disc_speed_limit_lower_rpm={} \
             disc_speed_limit_upper_rpm={} surface_load_lower_N={} surface_load_upper_N={}",
            Sci32(b.max_load_lower_n),
            Sci32(b.max_load_upper_n),
            Sci32(b.disc_speed_limit_lower_rpm),
            Sci32(b.disc_speed_limit_upper_rpm),
            Sci32(b.surface_load_lower_n),
            Sci32(b.surface_load_upper_n)
        ),
        Err(e) => writeln!(out, "{}", ErrorFields(e)),
    }
}

/// Prints the sweep over [`SWEEP_PCT`] in every inverse mode the predictor
/// supports. `work` is storage for the Table-9 copy of `predictor` (its
/// contents afterwards are unspecified).
pub fn sweep(
    out: &mut impl Write,
    set: &str,
    predictor: &Predictor,
    work: &mut Predictor,
    geometry: &SpreaderGeometry,
) -> fmt::Result {
    for m in SWEEP_PCT {
        print_prediction(out, set, predictor, geometry, m)?;
    }
    for m in SWEEP_PCT {
        print_bounds(out, set, predictor, geometry, m, DEMO_CONFIDENCE)?;
    }
    // A copy in place: `clone_from` may build a 1.9 KB temporary.
    work.copy_from(predictor);
    if work.set_mode(InverseMode::Table9).is_ok() {
        for m in SWEEP_PCT {
            print_prediction(out, set, work, geometry, m)?;
        }
    }
    Ok(())
}

/// A drive that remembers its last command.
#[derive(Debug, Default)]
struct Drive {
    rpm: Option<f32>,
}

impl DiscDrive for Drive {
    fn set_speed_limit_rpm(&mut self, rpm: f32) {
        self.rpm = Some(rpm);
    }
}

/// Readings in [`scenario`].
pub const SCENARIO_LEN: usize = 62;

/// The sensor script: power-up, a noisy ramp across the range (into the
/// wet end the inverse cannot reach), NaN, infinities, readings outside the
/// range, a frozen sensor, and recovery after each fault.
pub fn scenario() -> [f32; SCENARIO_LEN] {
    let mut s = [0.0f32; SCENARIO_LEN];
    let mut k = 0;
    let mut push = |x: f32| {
        if let Some(slot) = s.get_mut(k) {
            *slot = x;
        }
        k += 1;
    };
    // Power-up (3 readings to trust the sensor) and a noisy ramp 8 → 18.9 %.
    for i in 0..24 {
        let noise = 0.02 * ((i % 5) as f32 - 2.0);
        push((8.0 + 0.47 * i as f32 + noise).min(18.9));
    }
    push(f32::NAN);
    for x in [12.0, 12.03, 11.98, 12.01] {
        push(x);
    }
    push(25.0);
    push(-3.0);
    push(f32::INFINITY);
    for x in [9.5, 9.52, 9.49, 9.51] {
        push(x);
    }
    // Frozen at 14.2 % for 20 samples (the default stuck window), then alive.
    for _ in 0..20 {
        push(14.2);
    }
    for x in [14.5, 14.48, 14.52, 14.51, 14.49, 14.5] {
        push(x);
    }
    s
}

fn print_status(out: &mut impl Write, k: usize, st: &Status, c: &Controller) -> fmt::Result {
    write!(
        out,
        "CTRL step={k} reading_pct={} limit_rpm={} fault={} clamped={} source={} basis=",
        Sci32(st.reading_pct),
        Sci32(st.disc_speed_limit_rpm),
        fault_kind(&st.fault),
        u8::from(st.parameters_clamped),
        source_name(c.source())
    )?;
    match c.limit_basis() {
        LimitBasis::Predicted => writeln!(out, "predicted"),
        LimitBasis::LowerBound(conf) => writeln!(out, "lower-{}", Sci64(conf.level())),
    }
}

/// Runs the control loop over [`scenario`] and checks the fault handling.
// Its own frame: inlined, its locals would add to every other step's.
#[inline(never)]
fn control_loop(out: &mut impl Write, c: &mut Controller) -> Result<(), DemoError> {
    let script = scenario();
    let mut sensor = ScriptedSensor::new(&script);
    let mut drive = Drive::default();
    let fallback = c.fallback_rpm();
    let (lo, hi) = c.predictor().moisture_range_pct();
    let geometry = ControllerConfig::default().geometry;
    let infeasible =
        |p: &Predictor, m: f32| matches!(p.predict(m, &geometry), Err(Error::Infeasible { .. }));
    // The paper set cannot reach the wet end's loads (about 18.1 to 18.9 %); a set
    // that can would simply never clamp.
    let expect_clamped = script.iter().any(|&m| infeasible(c.predictor(), m));
    let mut saw = [false; 5]; // non-finite, out-of-range, stuck, recovering, clamped
    for k in 0..script.len() {
        let st = c.step(&mut sensor, &mut drive);
        print_status(out, k, &st, c)?;
        check(
            drive.rpm == Some(st.disc_speed_limit_rpm),
            "the drive got the status's command",
        )?;
        check(
            st.disc_speed_limit_rpm > 0.0 && st.disc_speed_limit_rpm.is_finite(),
            "command is positive",
        )?;
        match st.fault {
            Some(f) => {
                check(
                    st.disc_speed_limit_rpm == fallback,
                    "a fault commands the fallback speed",
                )?;
                check(st.prediction.is_none(), "no prediction while faulted")?;
                let r = st.reading_pct;
                match f {
                    Fault::Sensor(SensorFault::NonFinite) => {
                        check(!r.is_finite(), "non-finite fault only for NaN/inf")?;
                        saw[0] = true;
                    }
                    Fault::Sensor(SensorFault::OutOfRange { .. }) => {
                        check(
                            r < lo || r > hi,
                            "out-of-range fault only outside the range",
                        )?;
                        saw[1] = true;
                    }
                    Fault::Sensor(SensorFault::Stuck { .. }) => saw[2] = true,
                    Fault::Recovering { .. } => saw[3] = true,
                    Fault::Model(_) => {
                        return Err(DemoError::Check("no model fault on a trusted reading"))
                    }
                }
            }
            None => {
                check(
                    st.reading_pct.is_finite() && st.reading_pct >= lo && st.reading_pct <= hi,
                    "trusted reading in range",
                )?;
                check(
                    st.disc_speed_limit_rpm >= fallback,
                    "the fallback is the smallest limit",
                )?;
                check(
                    st.parameters_clamped == infeasible(c.predictor(), st.reading_pct),
                    "parameters are clamped exactly where the inverse is infeasible",
                )?;
                saw[4] |= st.parameters_clamped;
            }
        }
    }
    check(
        saw == [true, true, true, true, expect_clamped],
        "the scenario exercised every fault (and the clamped wet end where the set has one)",
    )
}

/// Runs the controller on the lower load bound ([`LimitBasis::LowerBound`]
/// at [`DEMO_CONFIDENCE`]) over the sweep and checks that it commands the
/// conservative limit, below the predicted one and above its fallback; then
/// restores the default configuration.
// Its own frame: inlined, its locals would add to every other step's.
#[inline(never)]
fn conservative_loop(
    out: &mut impl Write,
    c: &mut Controller,
    scratch: &mut CoefficientSet,
) -> Result<(), DemoError> {
    let config = ControllerConfig {
        limit_basis: LimitBasis::LowerBound(DEMO_CONFIDENCE),
        ..ControllerConfig::default()
    };
    c.init_builtin(config, scratch)
        .map_err(DemoError::Controller)?;
    writeln!(
        out,
        "INFO conservative confidence={} fallback_rpm={}",
        Sci64(DEMO_CONFIDENCE.level()),
        Sci32(c.fallback_rpm())
    )?;
    let g = config.geometry;
    let warm_up = [12.0f32; 3];
    for (k, m) in warm_up.iter().chain(SWEEP_PCT.iter()).enumerate() {
        let st = c.evaluate(*m);
        print_status(out, k, &st, c)?;
        if k < warm_up.len() {
            continue;
        }
        check(
            !st.fault_flag(),
            "a trusted reading in range is not a fault",
        )?;
        let want = c
            .predictor()
            .conservative_disc_limit_rpm(*m, &g, DEMO_CONFIDENCE)
            .map_err(|e| DemoError::Controller(ControllerError::Coefficients(e)))?;
        check(
            st.disc_speed_limit_rpm == want,
            "the controller commands the conservative limit",
        )?;
        let point = st.prediction.map_or(0.0, |p| p.disc_speed_limit_rpm);
        check(
            want < point,
            "the conservative limit lies below the predicted one",
        )?;
        check(
            c.fallback_rpm() <= want,
            "the conservative fallback is the smallest conservative limit",
        )?;
    }
    c.init_builtin(ControllerConfig::default(), scratch)
        .map_err(DemoError::Controller)
}

/// Copies `blob` into `buf` and corrupts the copy with `corrupt`.
fn corrupted<'b>(
    buf: &'b mut [u8; COPY_CAPACITY],
    blob: &[u8],
    corrupt: impl FnOnce(&mut [u8]),
) -> Result<&'b [u8], DemoError> {
    let dst = buf
        .get_mut(..blob.len())
        .ok_or(DemoError::Check("blob fits the copy buffer"))?;
    dst.copy_from_slice(blob);
    corrupt(dst);
    Ok(dst)
}

fn try_blob(
    out: &mut impl Write,
    c: &mut Controller,
    scratch: &mut CoefficientSet,
    case: &str,
    blob: &[u8],
    expect_accept: bool,
) -> Result<(), DemoError> {
    let before = c.source();
    let probe = c
        .predictor()
        .predict(12.0, &ControllerConfig::default().geometry);
    let result = c.load_coefficients(blob, scratch);
    write!(out, "BLOB case={case} result=")?;
    match &result {
        Ok(()) => writeln!(out, "accepted source={}", source_name(c.source()))?,
        Err(ControllerError::Coefficients(e)) => writeln!(
            out,
            "rejected {} source={}",
            ErrorFields(*e),
            source_name(c.source())
        )?,
        Err(_) => writeln!(
            out,
            "rejected error=controller source={}",
            source_name(c.source())
        )?,
    }
    if expect_accept {
        check(result.is_ok(), "a valid blob is accepted")?;
        check(
            c.source() == SetSource::Blob,
            "an accepted blob becomes the active set",
        )?;
    } else {
        check(result.is_err(), "a corrupted blob is rejected")?;
        check(c.source() == before, "a rejected blob keeps the active set")?;
        let after = c
            .predictor()
            .predict(12.0, &ControllerConfig::default().geometry);
        check(
            after == probe,
            "a rejected blob leaves predictions unchanged",
        )?;
    }
    Ok(())
}

/// Feeds the controller corrupted blobs (each must be rejected, the
/// built-in set kept), then valid ones.
// Its own frame: inlined, its locals would add to every other step's.
#[inline(never)]
fn blob_updates(
    out: &mut impl Write,
    c: &mut Controller,
    scratch: &mut CoefficientSet,
    work: &mut Predictor,
    buf: &mut [u8; COPY_CAPACITY],
    blobs: &Blobs<'_>,
) -> Result<(), DemoError> {
    let geometry = ControllerConfig::default().geometry;
    let n = blobs.paper.len();
    check(n > 20, "the paper blob has a payload")?;

    let flipped = corrupted(buf, blobs.paper, |b| {
        if let Some(x) = b.get_mut(n / 2) {
            *x ^= 0x10; // one bit of the payload
        }
    })?;
    try_blob(out, c, scratch, "bit-flip", flipped, false)?;
    let magic = corrupted(buf, blobs.paper, |b| {
        if let Some(x) = b.first_mut() {
            *x = b'X';
        }
    })?;
    try_blob(out, c, scratch, "bad-magic", magic, false)?;
    let version = corrupted(buf, blobs.paper, |b| {
        if let Some(x) = b.get_mut(4) {
            *x = x.wrapping_add(1);
        }
    })?;
    try_blob(out, c, scratch, "bad-version", version, false)?;
    let truncated = blobs.paper.get(..n - 7).unwrap_or(&[]);
    try_blob(out, c, scratch, "truncated", truncated, false)?;
    try_blob(out, c, scratch, "empty", &[], false)?;
    try_blob(out, c, scratch, "impossible-range", blobs.invalid, false)?;
    check(
        c.source() == SetSource::Builtin,
        "still on the built-in set",
    )?;

    try_blob(out, c, scratch, "paper", blobs.paper, true)?;
    sweep(out, "blob-paper", c.predictor(), work, &geometry)?;
    try_blob(out, c, scratch, "field", blobs.field, true)?;
    sweep(out, "blob-field", c.predictor(), work, &geometry)?;
    // Blob format 1 still reads: the same predictions, no bounds.
    try_blob(out, c, scratch, "paper-format1", blobs.paper_format1, true)?;
    print_prediction(out, "blob-paper-format1", c.predictor(), &geometry, 12.0)?;
    print_bounds(
        out,
        "blob-paper-format1",
        c.predictor(),
        &geometry,
        12.0,
        DEMO_CONFIDENCE,
    )?;
    check(
        matches!(
            c.predictor()
                .predict_bounds(12.0, &geometry, DEMO_CONFIDENCE),
            Err(Error::NoUncertainty(_))
        ),
        "a format-1 set carries no bounds",
    )?;
    Ok(())
}

/// Largest relative difference allowed between the firmware's `f32` chain
/// and the `f64` reference (issue 4's numerics requirement).
pub const F32_VS_F64_RTOL: f64 = 1e-4;

/// Largest relative difference, over every output, between an `f32` and an
/// `f64` prediction.
fn worst_relative(p: &Prediction, r: &PredictionOf<f64>) -> f64 {
    let pairs = [
        (p.max_load_n, r.max_load_n),
        (p.a_n_per_m3, r.a_n_per_m3),
        (p.b_n_per_m3, r.b_n_per_m3),
        (p.c_pa, r.c_pa),
        (p.d_pa, r.d_pa),
        (p.e_mm, r.e_mm),
        (p.displacement_at_peak_mm, r.displacement_at_peak_mm),
        (p.surface_load_n, r.surface_load_n),
        (p.impact_speed_limit_m_per_s, r.impact_speed_limit_m_per_s),
        (p.disc_speed_limit_rpm, r.disc_speed_limit_rpm),
    ];
    pairs.iter().fold(0.0, |w, &(a, b)| {
        let d = (f64::from(a) - b).abs() / b.abs().max(f64::MIN_POSITIVE);
        if d > w || d.is_nan() {
            d
        } else {
            w
        }
    })
}

/// Runs the `f64` reference chain (soft-float on the M4F) beside the `f32`
/// one over the sweep, in both modes, and checks them within
/// [`F32_VS_F64_RTOL`]: the numerics requirement, on the target itself.
// Its own frame: inlined, its locals would add to every other step's.
#[inline(never)]
fn f32_against_f64(
    out: &mut impl Write,
    f32_chain: &Predictor,
    storage: &mut Scratch,
    geometry: &SpreaderGeometry,
) -> Result<(), DemoError> {
    builtin::paper_into(&mut storage.set);
    let Scratch {
        work: p32,
        reference: p64,
        set,
        ..
    } = storage;
    p64.compile_into(set)
        .map_err(|e| DemoError::Controller(ControllerError::Coefficients(e)))?;
    p32.copy_from(f32_chain);
    let modes = [InverseMode::MinimumDistance, InverseMode::Table9];
    let mut worst = 0.0f64;
    let mut compared = 0u32;
    for mode in modes {
        if p32.set_mode(mode).is_err() || p64.set_mode(mode).is_err() {
            continue;
        }
        for m in SWEEP_PCT {
            match (
                p32.predict(m, geometry),
                p64.predict(f64::from(m), geometry),
            ) {
                (Ok(a), Ok(b)) => {
                    worst = worst.max(worst_relative(&a, &b));
                    compared += 1;
                }
                // Both must agree on feasibility too.
                (Err(_), Err(_)) => {}
                _ => return Err(DemoError::Check("f32 and f64 chains agree on feasibility")),
            }
        }
    }
    writeln!(
        out,
        "INFO f32_vs_f64 predictions={compared} worst_relative_difference={} tolerance={}",
        Sci64(worst),
        Sci64(F32_VS_F64_RTOL)
    )?;
    check(
        compared >= SWEEP_PCT.len() as u32,
        "the f64 reference was compared",
    )?;
    check(
        worst <= F32_VS_F64_RTOL,
        "f32 chain within 1e-4 of the f64 reference",
    )
}

/// Storage the demo works in, besides the controller (about 13 KB: keep it
/// in a `static` on the target; [`Scratch::new`] is a `const fn`).
#[derive(Debug)]
pub struct Scratch {
    /// What blob updates decode into and the built-in set is written into
    /// (see [`Controller::load_coefficients`]).
    pub set: CoefficientSet,
    /// The `f32` predictor in another inverse mode (sweeps, the `f64`
    /// comparison).
    pub work: Predictor,
    /// The `f64` reference chain.
    pub reference: ReferencePredictor,
    /// The copy of a blob that the demo corrupts.
    pub blob_copy: [u8; COPY_CAPACITY],
}

impl Scratch {
    /// Empty storage (every part is a placeholder until the demo fills it).
    pub const fn new() -> Self {
        Self {
            set: CoefficientSet::empty(),
            work: Predictor::unloaded(),
            reference: ReferencePredictor::unloaded(),
            blob_copy: [0; COPY_CAPACITY],
        }
    }
}

impl Default for Scratch {
    fn default() -> Self {
        Self::new()
    }
}

/// The whole demo: the sweep on the built-in set, the `f32` chain against
/// the `f64` reference, the control loop, the blob updates. Prints as it
/// goes; returns the first failed check.
///
/// Works in place: `controller` is (re)initialised with the built-in set
/// ([`Controller::init_builtin`]; any controller will do, e.g.
/// [`Controller::unloaded`]) and `scratch` holds every large temporary, so
/// the demo's own stack stays small.
pub fn run(
    out: &mut impl Write,
    blobs: &Blobs<'_>,
    controller: &mut Controller,
    scratch: &mut Scratch,
) -> Result<(), DemoError> {
    let config = ControllerConfig::default();
    let c = controller;
    c.init_builtin(config, &mut scratch.set)
        .map_err(DemoError::Controller)?;
    writeln!(
        out,
        "INFO geometry vane_entry_radius_m={} safety_factor={} fallback_rpm={}",
        Sci32(config.geometry.vane_entry_radius_m),
        Sci32(config.geometry.safety_factor),
        Sci32(c.fallback_rpm())
    )?;
    sweep(
        out,
        "builtin",
        c.predictor(),
        &mut scratch.work,
        &config.geometry,
    )?;
    f32_against_f64(out, c.predictor(), scratch, &config.geometry)?;
    control_loop(out, c)?;
    conservative_loop(out, c, &mut scratch.set)?;
    let Scratch {
        set,
        work,
        blob_copy,
        ..
    } = scratch;
    blob_updates(out, c, set, work, blob_copy, blobs)?;
    Ok(())
}

#[cfg(test)]
mod tests;
