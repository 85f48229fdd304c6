//! Ensemble convergence study of the compression test: time step and plate
//! speed, decided over packings (seeds) with paired runs.
//!
//! On one packing the peak of a brittle fracture cascade moves by a couple
//! of per cent, with either sign, under any small perturbation (a smaller
//! step, a slower plate): which bond breaks first changes, and with it the
//! cascade. A single-packing comparison therefore mixes the discretisation
//! error with that noise. This study runs, for every packing seed `s`, the
//! base configuration and its halvings, and pairs them on the same packing:
//!
//! - time step: fraction `F -> F/2 (-> F/4)` of the critical time (or the
//!   fixed `time.timestep_s` halved, when one is set);
//! - plate speed: `V -> V/2 (-> V/4)`.
//!
//! For halving `k` (level `k-1` to level `k`) of factor `x` the paired
//! relative change on seed `s` is
//!
//! ```text
//! d_s = Y(s, k) / Y(s, k-1) - 1
//! ```
//!
//! for the peak load Y2 (and the same for Y1, the travel at the peak). Over
//! the `n` seeds whose both runs succeeded: mean `m`, sample standard
//! deviation `sd` (divisor `n - 1`), standard error `se = sd / sqrt(n)`,
//! and the two-sided 95 % Student-t interval `m +- t(0.975, n-1) se`
//! (quantile from `statrs`).
//!
//! **Verdict** against a threshold `T` (issue #3: 1 % for the time step,
//! 2 % for the speed; applied to Y2): *met* when the whole interval lies in
//! `(-T, T)`, *not met* when the whole interval lies outside `[-T, T]`
//! (the change is shown to exceed `T`), *undecided* otherwise (more seeds
//! narrow the interval; a mean outside `[-T, T]` with an interval that
//! reaches inside is undecided, not a failure shown). The largest single-packing
//! `|d_s|` is reported too (the single-packing criterion): it is the wrong
//! test for a brittle cascade, since it grows with the number of packings
//! tried even when the mean change is zero.
//!
//! Every run is an independent [`CompressionTest`] with one thread inside;
//! the runs go in parallel over a pool. A failed run is kept (seed, factor,
//! level and error) and its pairs are left out of the ensemble, and named.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::compression::{CompressionConfig, CompressionTest, StopReason};
use super::pellet::Packing;
use crate::plot::{Chart, RefLine, Series};

/// Confidence level of the ensemble interval.
pub const CONFIDENCE: f64 = 0.95;

/// Most halvings per factor (levels 2 or 3: one or two halvings).
pub const MAX_LEVELS: usize = 3;

/// Errors of the convergence study.
#[derive(Debug, thiserror::Error)]
pub enum ConvergenceError {
    /// A setting is outside its allowed range.
    #[error("invalid `{key}`{}: {limit}", if value.is_empty() { String::new() } else { format!(" = {value}") })]
    InvalidParameter {
        /// The setting's name (flag or key).
        key: String,
        /// The offending value, as text (empty: not shown).
        value: String,
        /// The limit it breaks.
        limit: String,
    },
    /// The thread pool could not be built.
    #[error("cannot build a pool of {threads} threads: {why}")]
    Pool {
        /// Requested threads.
        threads: usize,
        /// The pool's error.
        why: String,
    },
    /// A `runs.csv` given back to the analysis is not one this study wrote.
    #[error("runs file, line {line}: {msg}")]
    RunsFile {
        /// 1-based line (0: the file as a whole).
        line: usize,
        /// What is wrong.
        msg: String,
    },
    /// Writing an output failed.
    #[error("cannot write {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

fn invalid(key: &str, value: impl std::fmt::Display, limit: &str) -> ConvergenceError {
    ConvergenceError::InvalidParameter {
        key: key.into(),
        value: value.to_string(),
        limit: limit.into(),
    }
}

/// The factor a run varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Factor {
    /// The time step.
    Dt,
    /// The top-plate speed.
    Speed,
}

impl Factor {
    /// Its name in outputs (`dt`, `speed`).
    pub fn name(self) -> &'static str {
        match self {
            Factor::Dt => "dt",
            Factor::Speed => "speed",
        }
    }
}

/// Parses a seed list: numbers and inclusive ranges, comma separated
/// (`1-16`, `1,3,5`, `1-4,9`). Refuses empty lists, reversed ranges and
/// repeated seeds.
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, ConvergenceError> {
    let mut seeds = Vec::new();
    for part in text.split(',').map(str::trim) {
        let num = |s: &str| {
            s.trim().parse::<u64>().map_err(|_| {
                invalid(
                    "seeds",
                    text,
                    "must be numbers or ranges A-B (non-negative integers), comma separated",
                )
            })
        };
        if let Some((a, b)) = part.split_once('-') {
            let (a, b) = (num(a)?, num(b)?);
            if b < a {
                return Err(invalid("seeds", text, "a range A-B needs A <= B"));
            }
            if b - a >= 100_000 {
                return Err(invalid("seeds", text, "at most 100000 seeds"));
            }
            seeds.extend(a..=b);
        } else {
            seeds.push(num(part)?);
        }
    }
    let mut sorted = seeds.clone();
    sorted.sort_unstable();
    if sorted.windows(2).any(|w| w[0] == w[1]) {
        return Err(invalid("seeds", text, "each seed at most once"));
    }
    Ok(seeds)
}

/// What to study.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyConfig {
    /// The base run; its `pellet.seed` is replaced by each seed.
    pub base: CompressionConfig,
    /// Packing seeds (at least 2, distinct).
    pub seeds: Vec<u64>,
    /// Time-step levels: 0 (not studied), 2 (F, F/2) or 3 (F, F/2, F/4).
    pub dt_levels: usize,
    /// Speed levels: 0 (not studied), 2 (V, V/2) or 3 (V, V/2, V/4).
    pub speed_levels: usize,
    /// Verdict threshold of the time-step study (fraction; issue #3: 0.01).
    pub dt_threshold: f64,
    /// Verdict threshold of the speed study (fraction; issue #3: 0.02).
    pub speed_threshold: f64,
}

impl StudyConfig {
    /// Both factors at `levels`, the issue's thresholds.
    pub fn new(base: CompressionConfig, seeds: Vec<u64>, levels: usize) -> Self {
        Self {
            base,
            seeds,
            dt_levels: levels,
            speed_levels: levels,
            dt_threshold: 0.01,
            speed_threshold: 0.02,
        }
    }

    /// Checks every setting; errors name the key and the limit.
    pub fn validate(&self) -> Result<(), ConvergenceError> {
        if self.seeds.len() < 2 {
            let list: Vec<String> = self.seeds.iter().map(u64::to_string).collect();
            return Err(invalid(
                "seeds",
                if list.is_empty() {
                    "(none)".to_string()
                } else {
                    list.join(",")
                },
                &format!(
                    "need at least 2 packings for a confidence interval ({} given)",
                    self.seeds.len()
                ),
            ));
        }
        let mut s = self.seeds.clone();
        s.sort_unstable();
        if s.windows(2).any(|w| w[0] == w[1]) {
            return Err(invalid(
                "seeds",
                format!("{:?}", self.seeds),
                "each seed at most once",
            ));
        }
        for (key, l) in [
            ("dt_levels", self.dt_levels),
            ("speed_levels", self.speed_levels),
        ] {
            if l != 0 && !(2..=MAX_LEVELS).contains(&l) {
                return Err(invalid(key, l, "must be 0 (not studied), 2 or 3"));
            }
        }
        if self.dt_levels == 0 && self.speed_levels == 0 {
            return Err(invalid(
                "study",
                "no factor (dt_levels and speed_levels are both 0)",
                "study dt, speed or both, with 2 or 3 levels",
            ));
        }
        for (key, t) in [
            ("dt_threshold", self.dt_threshold),
            ("speed_threshold", self.speed_threshold),
        ] {
            if !(t.is_finite() && t > 0.0 && t < 1.0) {
                return Err(invalid(
                    key,
                    t,
                    "must lie in (0, 1) (a fraction: 0.01 is 1 %)",
                ));
            }
        }
        if self.base.pellet.packing != Packing::Random {
            return Err(invalid(
                "pellet.packing",
                format!("{:?}", self.base.pellet.packing),
                "must be random: the seeds are the packings of the ensemble",
            ));
        }
        self.base
            .validate()
            .map_err(|e| invalid("base configuration", "", &e.to_string()))?;
        Ok(())
    }

    fn levels(&self, f: Factor) -> usize {
        match f {
            Factor::Dt => self.dt_levels,
            Factor::Speed => self.speed_levels,
        }
    }

    /// The threshold of a factor (fraction).
    pub fn threshold(&self, f: Factor) -> f64 {
        match f {
            Factor::Dt => self.dt_threshold,
            Factor::Speed => self.speed_threshold,
        }
    }

    /// Every run of the study, in output order: per seed the base run, then
    /// the time-step halvings, then the speed halvings.
    pub fn plan(&self) -> Result<Vec<RunSpec>, ConvergenceError> {
        self.validate()?;
        let mut out = Vec::new();
        for &seed in &self.seeds {
            let mut base = self.base.clone();
            base.pellet.seed = seed;
            base.threads = 1;
            base.vtk_every_mm = None;
            out.push(RunSpec {
                seed,
                factor: None,
                level: 0,
                config: base.clone(),
            });
            for f in [Factor::Dt, Factor::Speed] {
                for level in 1..self.levels(f) {
                    let mut c = base.clone();
                    let div = (1u32 << level) as f64;
                    match f {
                        Factor::Dt => match c.time.timestep_s {
                            Some(dt) => c.time.timestep_s = Some(dt / div),
                            None => c.time.timestep_fraction /= div,
                        },
                        Factor::Speed => c.loading.plate_speed_mm_per_s /= div,
                    }
                    out.push(RunSpec {
                        seed,
                        factor: Some(f),
                        level,
                        config: c,
                    });
                }
            }
        }
        Ok(out)
    }
}

/// One run of the study.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Packing seed.
    pub seed: u64,
    /// The factor halved (`None`: the base run, level 0 of both).
    pub factor: Option<Factor>,
    /// Halvings applied (0: base).
    pub level: usize,
    /// The run's configuration.
    pub config: CompressionConfig,
}

/// The outcome of one run (failed runs included).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRecord {
    /// Packing seed.
    pub seed: u64,
    /// `base`, `dt` or `speed`.
    pub study: &'static str,
    /// Halvings applied (0: base).
    pub level: usize,
    /// Time step used (s); `None` if the run could not start.
    pub dt_s: Option<f64>,
    /// Time-step fraction of the configuration (-).
    pub timestep_fraction: f64,
    /// Plate speed (mm/s).
    pub speed_mm_per_s: f64,
    /// Peak load Y2 (N).
    pub y2_n: Option<f64>,
    /// Travel at the peak Y1 (mm).
    pub y1_mm: Option<f64>,
    /// Whether Y2 is a peak (fracture or load drop), not the load at the cap.
    pub peak_reached: Option<bool>,
    /// Steps taken.
    pub steps: Option<u64>,
    /// Why the run stopped (`failed` for a run that errored).
    pub stop: String,
    /// Wall time (s).
    pub wall_s: f64,
    /// The error of a failed run.
    pub error: Option<String>,
}

fn stop_name(s: StopReason) -> &'static str {
    match s {
        StopReason::LoadDropped => "load_dropped",
        StopReason::Fractured => "fractured",
        StopReason::MaxTravel => "max_travel",
    }
}

/// The header line of `runs.csv` (with its newline).
pub const RUNS_CSV_HEADER: &str = "seed,study,level,dt_s,timestep_fraction,speed_mm_per_s,y2_n,y1_mm,peak_reached,steps,stop,wall_s,error\n";

impl RunRecord {
    /// This record as one `runs.csv` line (with its newline).
    pub fn csv_row(&self) -> String {
        let opt = |v: Option<f64>, p: usize| v.map_or(String::new(), |v| format!("{v:.p$e}"));
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{:.2},{}\n",
            self.seed,
            self.study,
            self.level,
            opt(self.dt_s, 6),
            self.timestep_fraction,
            self.speed_mm_per_s,
            self.y2_n.map_or(String::new(), |v| format!("{v}")),
            self.y1_mm.map_or(String::new(), |v| format!("{v}")),
            self.peak_reached.map_or(String::new(), |v| v.to_string()),
            self.steps.map_or(String::new(), |v| v.to_string()),
            self.stop,
            self.wall_s,
            self.error
                .as_deref()
                .map_or(String::new(), |e| format!("\"{}\"", e.replace('"', "'"))),
        )
    }
}

/// Runs one spec; errors become a failed record.
pub fn run_one(spec: &RunSpec) -> RunRecord {
    let t0 = std::time::Instant::now();
    let mut rec = RunRecord {
        seed: spec.seed,
        study: spec.factor.map_or("base", Factor::name),
        level: spec.level,
        dt_s: None,
        timestep_fraction: spec.config.time.timestep_fraction,
        speed_mm_per_s: spec.config.loading.plate_speed_mm_per_s,
        y2_n: None,
        y1_mm: None,
        peak_reached: None,
        steps: None,
        stop: "failed".into(),
        wall_s: 0.0,
        error: None,
    };
    match CompressionTest::new(spec.config.clone()).and_then(|t| {
        let dt = t.dt();
        t.run(&mut ()).map(|r| (dt, r))
    }) {
        Ok((dt, r)) => {
            rec.dt_s = Some(dt);
            rec.y2_n = Some(r.peak_load_n);
            rec.y1_mm = Some(r.displacement_at_peak_mm);
            rec.peak_reached = Some(r.peak_reached);
            rec.steps = Some(r.steps);
            rec.stop = stop_name(r.stop_reason).into();
        }
        Err(e) => rec.error = Some(e.to_string()),
    }
    rec.wall_s = t0.elapsed().as_secs_f64();
    rec
}

/// Runs every spec on a pool of `threads` threads (0: rayon's default),
/// calling `done` after each run; the records come back in plan order.
pub fn run_all(
    specs: &[RunSpec],
    threads: usize,
    done: &(dyn Fn(&RunRecord) + Sync),
) -> Result<Vec<RunRecord>, ConvergenceError> {
    let work = |s: &RunSpec| {
        let r = run_one(s);
        done(&r);
        r
    };
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| ConvergenceError::Pool {
                threads,
                why: e.to_string(),
            })?;
        Ok(pool.install(|| specs.par_iter().map(work).collect()))
    }
    #[cfg(not(feature = "parallel"))]
    {
        let _ = threads;
        Ok(specs.iter().map(work).collect())
    }
}

/// The columns of `runs.csv`, in the order [`RUNS_CSV_HEADER`] writes them.
const RUNS_CSV_COLUMNS: [&str; 13] = [
    "seed",
    "study",
    "level",
    "dt_s",
    "timestep_fraction",
    "speed_mm_per_s",
    "y2_n",
    "y1_mm",
    "peak_reached",
    "steps",
    "stop",
    "wall_s",
    "error",
];

/// Parses a `runs.csv` written by [`StudyResult::runs_csv`], whatever
/// study it came from (no check against a plan). Columns are found by their
/// header names (any order; extra columns are ignored; each of
/// [`RUNS_CSV_HEADER`]'s columns must appear once). Numbers must be finite;
/// a time step, time-step fraction or plate speed must be > 0, and so must a
/// peak load `y2_n` where one is given.
pub fn parse_runs_csv(text: &str) -> Result<Vec<RunRecord>, ConvergenceError> {
    let bad = |line: usize, msg: String| ConvergenceError::RunsFile { line, msg };
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let header = rd.headers().map_err(|e| bad(1, e.to_string()))?.clone();
    let names: Vec<&str> = header
        .iter()
        .map(|h| h.trim().trim_start_matches('\u{feff}'))
        .collect();
    let mut col = [0usize; 13];
    for (slot, want) in col.iter_mut().zip(RUNS_CSV_COLUMNS) {
        let mut at = names.iter().enumerate().filter(|(_, n)| **n == want);
        *slot = match (at.next(), at.next()) {
            (Some((i, _)), None) => i,
            (None, _) => {
                return Err(bad(
                    1,
                    format!(
                        "missing column `{want}` (header: {}; expected: {})",
                        names.join(","),
                        RUNS_CSV_COLUMNS.join(",")
                    ),
                ))
            }
            (Some(_), Some(_)) => return Err(bad(1, format!("column `{want}` appears twice"))),
        };
    }
    let [c_seed, c_study, c_level, c_dt, c_frac, c_speed, c_y2, c_y1, c_peak, c_steps, c_stop, c_wall, c_error] =
        col;
    let mut out = Vec::new();
    let lines = crate::csv_lines::LineIndex::new(text.as_bytes(), None);
    for (k, row) in rd.records().enumerate() {
        let pos = match &row {
            Ok(r) => r.position(),
            Err(e) => e.position(),
        };
        let line = pos.map_or(k + 2, |p| lines.line(p) as usize);
        let row = row.map_err(|e| bad(line, crate::csv_lines::error_message(&e)))?;
        let field = |i: usize| row.get(i).unwrap_or("").trim();
        fn num<T: std::str::FromStr>(
            s: &str,
            name: &str,
            line: usize,
        ) -> Result<Option<T>, ConvergenceError> {
            if s.is_empty() {
                return Ok(None);
            }
            s.parse().map(Some).map_err(|_| ConvergenceError::RunsFile {
                line,
                msg: format!("`{name}` = {s:?} is not a number"),
            })
        }
        // A real number: finite, and > 0 where `positive`.
        let real =
            |i: usize, name: &str, positive: bool| -> Result<Option<f64>, ConvergenceError> {
                let v: Option<f64> = num(field(i), name, line)?;
                match v {
                    Some(x) if !x.is_finite() => Err(bad(
                        line,
                        format!("`{name}` = {:?} is not finite", field(i)),
                    )),
                    Some(x) if positive && x <= 0.0 => {
                        Err(bad(line, format!("`{name}` = {:?} must be > 0", field(i))))
                    }
                    v => Ok(v),
                }
            };
        let need =
            |v: Option<f64>, name: &str| v.ok_or_else(|| bad(line, format!("`{name}` is empty")));
        let study_name = match field(c_study) {
            "base" => "base",
            "dt" => "dt",
            "speed" => "speed",
            other => return Err(bad(line, format!("`study` = {other:?}: base, dt or speed"))),
        };
        let peak_reached = match field(c_peak) {
            "" => None,
            "true" => Some(true),
            "false" => Some(false),
            other => return Err(bad(line, format!("`peak_reached` = {other:?}"))),
        };
        out.push(RunRecord {
            seed: num(field(c_seed), "seed", line)?
                .ok_or_else(|| bad(line, "`seed` is empty".into()))?,
            study: study_name,
            level: num(field(c_level), "level", line)?
                .ok_or_else(|| bad(line, "`level` is empty".into()))?,
            dt_s: real(c_dt, "dt_s", true)?,
            timestep_fraction: need(
                real(c_frac, "timestep_fraction", true)?,
                "timestep_fraction",
            )?,
            speed_mm_per_s: need(real(c_speed, "speed_mm_per_s", true)?, "speed_mm_per_s")?,
            y2_n: real(c_y2, "y2_n", true)?,
            y1_mm: real(c_y1, "y1_mm", false)?,
            peak_reached,
            steps: num(field(c_steps), "steps", line)?,
            stop: field(c_stop).to_string(),
            wall_s: real(c_wall, "wall_s", false)?.unwrap_or(0.0),
            error: Some(field(c_error).to_string()).filter(|e| !e.is_empty()),
        });
    }
    Ok(out)
}

/// Splits a plan into the runs that `done` (the records of earlier
/// studies, e.g. [`parse_runs_csv`] of their `runs.csv`) already holds and
/// those still to run. A record is reused for a spec when it has the
/// spec's seed, study and level, the same time-step fraction and plate
/// speed, and when a time step was fixed (`time.timestep_s`), the same step
/// (to the 7 digits `runs.csv` keeps);
/// failed records are never reused (they run again). The records carry no
/// other setting: the caller must give files of the same base configuration
/// (the CLI says so). Returns, in plan order, `Some(record)` for a reused
/// run and `None` for one to run.
pub fn reuse_runs(specs: &[RunSpec], done: &[RunRecord]) -> Vec<Option<RunRecord>> {
    specs
        .iter()
        .map(|sp| {
            let name = sp.factor.map_or("base", Factor::name);
            done.iter()
                .find(|r| {
                    r.seed == sp.seed
                        && r.study == name
                        && r.level == sp.level
                        && r.error.is_none()
                        && r.y2_n.is_some()
                        && r.timestep_fraction == sp.config.time.timestep_fraction
                        && r.speed_mm_per_s == sp.config.loading.plate_speed_mm_per_s
                        && sp
                            .config
                            .time
                            .timestep_s
                            .is_none_or(|dt| r.dt_s.is_some_and(|d| (d / dt - 1.0).abs() < 1e-6))
                })
                .cloned()
        })
        .collect()
}

/// The verdict of a criterion on an ensemble.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The whole interval lies within +-threshold.
    Met,
    /// The whole interval lies outside +-threshold.
    NotMet,
    /// Neither: the interval straddles a threshold.
    Undecided,
}

impl Verdict {
    /// As text (`met`, `not met`, `undecided`).
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Met => "met",
            Verdict::NotMet => "not met",
            Verdict::Undecided => "undecided",
        }
    }
}

/// Ensemble statistics of paired relative changes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ensemble {
    /// Number of pairs.
    pub n: usize,
    /// Mean change (fraction).
    pub mean: f64,
    /// Sample standard deviation (fraction; 0 for n < 2).
    pub sd: f64,
    /// Standard error of the mean (fraction).
    pub se: f64,
    /// Student-t quantile used (`NaN` for n < 2).
    pub t_quantile: f64,
    /// Lower end of the 95 % interval (fraction; -inf for n < 2).
    pub ci_low: f64,
    /// Upper end (fraction; +inf for n < 2).
    pub ci_high: f64,
    /// Largest single-packing |change| (fraction).
    pub max_abs: f64,
    /// The seed it occurs on.
    pub max_abs_seed: Option<u64>,
}

impl Ensemble {
    /// Statistics of `(seed, change)` pairs (changes as fractions).
    pub fn of(changes: &[(u64, f64)]) -> Self {
        let n = changes.len();
        let nf = n as f64;
        let mean = if n == 0 {
            f64::NAN
        } else {
            changes.iter().map(|c| c.1).sum::<f64>() / nf
        };
        let (sd, se, t, lo, hi) = if n < 2 {
            (0.0, f64::NAN, f64::NAN, f64::NEG_INFINITY, f64::INFINITY)
        } else {
            let var = changes.iter().map(|c| (c.1 - mean).powi(2)).sum::<f64>() / (nf - 1.0);
            let sd = var.sqrt();
            let se = sd / nf.sqrt();
            let t = crate::stats::t_quantile(0.5 + CONFIDENCE / 2.0, nf - 1.0).unwrap_or(f64::NAN);
            (sd, se, t, mean - t * se, mean + t * se)
        };
        let mut max_abs = 0.0;
        let mut max_abs_seed = None;
        for &(s, c) in changes {
            if max_abs_seed.is_none() || c.abs() > max_abs {
                max_abs = c.abs();
                max_abs_seed = Some(s);
            }
        }
        Self {
            n,
            mean,
            sd,
            se,
            t_quantile: t,
            ci_low: lo,
            ci_high: hi,
            max_abs,
            max_abs_seed,
        }
    }

    /// The verdict against `threshold` (fraction, > 0). Without pairs (the
    /// mean is not a number) it is undecided.
    pub fn verdict(&self, threshold: f64) -> Verdict {
        if self.mean.is_nan() {
            Verdict::Undecided
        } else if self.ci_low > threshold || self.ci_high < -threshold {
            Verdict::NotMet
        } else if self.ci_low > -threshold && self.ci_high < threshold {
            Verdict::Met
        } else {
            Verdict::Undecided
        }
    }
}

impl Ensemble {
    /// About how many packings would make the interval fit within
    /// `+-threshold` if the mean and sd stayed as observed:
    /// `n = (1.96 sd / (threshold - |mean|))^2` (normal quantile; the t
    /// quantile is close to it at such n), at least the packings used.
    /// `None` when the mean is not inside the threshold (no n suffices) or
    /// there is no spread estimate.
    pub fn packings_for_met(&self, threshold: f64) -> Option<f64> {
        let room = threshold - self.mean.abs();
        (self.n >= 2 && room > 0.0 && self.sd.is_finite())
            .then(|| (1.96 * self.sd / room).powi(2).ceil().max(self.n as f64))
    }
}

/// One halving of one factor over the ensemble.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Halving {
    /// The factor.
    pub factor: Factor,
    /// From level `level - 1` to `level`.
    pub level: usize,
    /// The factor's value before (time-step fraction or mm/s; a fixed step in s).
    pub from: f64,
    /// ... and after.
    pub to: f64,
    /// Threshold (fraction).
    pub threshold: f64,
    /// Paired changes of Y2 per seed (fraction).
    pub y2_changes: Vec<(u64, f64)>,
    /// Paired changes of Y1 per seed (fraction).
    pub y1_changes: Vec<(u64, f64)>,
    /// Ensemble of the Y2 changes.
    pub y2: Ensemble,
    /// Ensemble of the Y1 changes (no criterion; reported).
    pub y1: Ensemble,
    /// The verdict on Y2.
    pub verdict: Verdict,
    /// Whether every single packing's |Y2 change| is within the threshold.
    pub single_packing_met: bool,
    /// Seeds left out because a run of the pair failed.
    pub seeds_missing: Vec<u64>,
}

impl Halving {
    /// How many packings' |Y2 change| is within the threshold.
    pub fn packings_within(&self) -> usize {
        self.y2_changes
            .iter()
            .filter(|c| c.1.abs() <= self.threshold)
            .count()
    }

    /// Short label, e.g. `dt 0.05 -> 0.025`.
    pub fn label(&self) -> String {
        format!("{} {} -> {}", self.factor.name(), self.from, self.to)
    }
}

/// The whole study's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyResult {
    /// Every run, in plan order.
    pub runs: Vec<RunRecord>,
    /// Every halving, dt first.
    pub halvings: Vec<Halving>,
}

fn factor_value(c: &CompressionConfig, f: Factor) -> f64 {
    match f {
        Factor::Dt => c.time.timestep_s.unwrap_or(c.time.timestep_fraction),
        Factor::Speed => c.loading.plate_speed_mm_per_s,
    }
}

impl StudyResult {
    /// Pairs the records (plan order, as [`run_all`] returns them) and
    /// computes the ensembles and verdicts.
    pub fn analyse(study: &StudyConfig, runs: Vec<RunRecord>) -> Self {
        let find = |seed: u64, f: Factor, level: usize| {
            runs.iter().find(|r| {
                r.seed == seed
                    && r.level == level
                    && (if level == 0 {
                        r.study == "base"
                    } else {
                        r.study == f.name()
                    })
            })
        };
        let mut halvings = Vec::new();
        for f in [Factor::Dt, Factor::Speed] {
            for level in 1..study.levels(f) {
                let div = |l: usize| (1u32 << l) as f64;
                let v0 = factor_value(&study.base, f);
                let (mut y2c, mut y1c, mut missing) = (Vec::new(), Vec::new(), Vec::new());
                for &seed in &study.seeds {
                    let pair = (find(seed, f, level - 1), find(seed, f, level));
                    match pair {
                        (Some(a), Some(b)) => match (a.y2_n, b.y2_n, a.y1_mm, b.y1_mm) {
                            (Some(a2), Some(b2), Some(a1), Some(b1)) => {
                                y2c.push((seed, b2 / a2 - 1.0));
                                y1c.push((seed, b1 / a1 - 1.0));
                            }
                            _ => missing.push(seed),
                        },
                        _ => missing.push(seed),
                    }
                }
                let y2 = Ensemble::of(&y2c);
                let threshold = study.threshold(f);
                halvings.push(Halving {
                    factor: f,
                    level,
                    from: v0 / div(level - 1),
                    to: v0 / div(level),
                    threshold,
                    verdict: y2.verdict(threshold),
                    single_packing_met: !y2c.is_empty()
                        && y2c.iter().all(|c| c.1.abs() <= threshold),
                    y1: Ensemble::of(&y1c),
                    y2,
                    y2_changes: y2c,
                    y1_changes: y1c,
                    seeds_missing: missing,
                });
            }
        }
        Self { runs, halvings }
    }

    /// Mean and sd of the base runs' Y2 (N) over the packings, as an
    /// [`Ensemble`] of (seed, Y2).
    pub fn base_spread(&self) -> Ensemble {
        let y: Vec<(u64, f64)> = self
            .runs
            .iter()
            .filter(|r| r.study == "base")
            .filter_map(|r| r.y2_n.map(|y| (r.seed, y)))
            .collect();
        Ensemble::of(&y)
    }

    /// The failed runs.
    pub fn failed(&self) -> Vec<&RunRecord> {
        self.runs.iter().filter(|r| r.error.is_some()).collect()
    }

    /// `runs.csv`: one row per run.
    pub fn runs_csv(&self) -> String {
        let mut s = String::from(RUNS_CSV_HEADER);
        for r in &self.runs {
            s.push_str(&r.csv_row());
        }
        s
    }

    /// Reads the records back from a `runs.csv` written by
    /// [`StudyResult::runs_csv`] (to redo the analysis without rerunning),
    /// and checks that it holds exactly one record for each run of
    /// `study`'s plan (extra rows are refused too).
    pub fn read_runs_csv(
        study: &StudyConfig,
        text: &str,
    ) -> Result<Vec<RunRecord>, ConvergenceError> {
        let out = parse_runs_csv(text)?;
        let bad = |line: usize, msg: String| ConvergenceError::RunsFile { line, msg };
        let specs = study.plan()?;
        for sp in &specs {
            let name = sp.factor.map_or("base", Factor::name);
            let n = out
                .iter()
                .filter(|r| r.seed == sp.seed && r.study == name && r.level == sp.level)
                .count();
            if n != 1 {
                return Err(bad(
                    0,
                    format!(
                        "{n} rows for seed {} {name} level {}, the study plans one",
                        sp.seed, sp.level
                    ),
                ));
            }
        }
        if out.len() != specs.len() {
            return Err(bad(
                0,
                format!("{} rows, the study plans {} runs", out.len(), specs.len()),
            ));
        }
        Ok(out)
    }

    /// `summary.json`: the ensembles and verdicts (and the failed runs).
    pub fn summary_json(&self, study: &StudyConfig) -> serde_json::Value {
        let pct = |v: f64| {
            if v.is_finite() {
                serde_json::json!(100.0 * v)
            } else {
                serde_json::Value::Null
            }
        };
        let ens = |e: &Ensemble| {
            serde_json::json!({
                "n": e.n,
                "mean_pct": pct(e.mean),
                "sd_pct": pct(e.sd),
                "se_pct": pct(e.se),
                "t_quantile": if e.t_quantile.is_finite() { serde_json::json!(e.t_quantile) } else { serde_json::Value::Null },
                "ci95_pct": [pct(e.ci_low), pct(e.ci_high)],
                "max_abs_pct": pct(e.max_abs),
                "max_abs_seed": e.max_abs_seed,
            })
        };
        let halvings: Vec<_> = self
            .halvings
            .iter()
            .map(|h| {
                serde_json::json!({
                    "factor": h.factor.name(),
                    "level": h.level,
                    "from": h.from,
                    "to": h.to,
                    "threshold_pct": 100.0 * h.threshold,
                    "verdict": h.verdict.text(),
                    "single_packing_met": h.single_packing_met,
                    "packings_for_met": h.y2.packings_for_met(h.threshold),
                    "packings_within_threshold": h.packings_within(),
                    "y2": ens(&h.y2),
                    "y1": ens(&h.y1),
                    "y2_changes_pct": h.y2_changes.iter().map(|c| serde_json::json!({"seed": c.0, "change_pct": 100.0 * c.1})).collect::<Vec<_>>(),
                    "y1_changes_pct": h.y1_changes.iter().map(|c| serde_json::json!({"seed": c.0, "change_pct": 100.0 * c.1})).collect::<Vec<_>>(),
                    "seeds_missing": h.seeds_missing,
                })
            })
            .collect();
        let failed: Vec<_> = self
            .failed()
            .iter()
            .map(|r| serde_json::json!({"seed": r.seed, "study": r.study, "level": r.level, "error": r.error}))
            .collect();
        let base = &study.base;
        serde_json::json!({
            "confidence": CONFIDENCE,
            "seeds": study.seeds,
            "base": {
                "timestep_fraction": base.time.timestep_fraction,
                "timestep_s": base.time.timestep_s,
                "plate_speed_mm_per_s": base.loading.plate_speed_mm_per_s,
                "max_travel_mm": base.loading.max_travel_mm,
            },
            "base_y2_n": {
                "n": self.base_spread().n,
                "mean": self.base_spread().mean,
                "sd": self.base_spread().sd,
            },
            "runs": self.runs.len(),
            "runs_not_a_peak": self.runs.iter().filter(|r| r.peak_reached == Some(false)).count(),
            "cpu_seconds": self.runs.iter().map(|r| r.wall_s).sum::<f64>(),
            "halvings": halvings,
            "failed_runs": failed,
        })
    }

    /// `report.md`: the tables in words.
    pub fn report_md(&self, study: &StudyConfig) -> String {
        let mut s = String::new();
        let b = &study.base;
        let _ = writeln!(
            s,
            "# Convergence study (paired, {} packings)\n",
            study.seeds.len()
        );
        let _ = writeln!(
            s,
            "Base: time step {} of the critical time{}, plate speed {} mm/s, max travel {} mm. \
             Seeds: {:?}. Paired change `d = Y(halved) / Y(before) - 1` per packing; \
             {:.0} % Student-t interval over packings. Verdict on Y2: met when the whole \
             interval lies within +-threshold, not met when the whole interval lies \
             outside, undecided otherwise.\n",
            b.time.timestep_fraction,
            b.time
                .timestep_s
                .map_or(String::new(), |v| format!(" (fixed step {v:e} s)")),
            b.loading.plate_speed_mm_per_s,
            b.loading.max_travel_mm,
            study.seeds,
            100.0 * CONFIDENCE
        );
        let _ = writeln!(
            s,
            "| halving | n | mean dY2 | sd | se | 95 % CI | threshold | verdict | max single |dY2| (seed) | mean dY1 (95 % CI) |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
        for h in &self.halvings {
            let e = &h.y2;
            let _ = writeln!(
                s,
                "| {} | {} | {:+.2} % | {:.2} % | {:.2} % | [{:+.2}, {:+.2}] % | +-{} % | **{}** | {:.2} % ({}) | {:+.2} % [{:+.2}, {:+.2}] |",
                h.label(),
                e.n,
                100.0 * e.mean,
                100.0 * e.sd,
                100.0 * e.se,
                100.0 * e.ci_low,
                100.0 * e.ci_high,
                100.0 * h.threshold,
                h.verdict.text(),
                100.0 * e.max_abs,
                e.max_abs_seed.map_or("-".into(), |v| v.to_string()),
                100.0 * h.y1.mean,
                100.0 * h.y1.ci_low,
                100.0 * h.y1.ci_high,
            );
        }
        let _ = writeln!(
            s,
            "\nPackings for a *met* verdict if the mean and sd stayed as observed \
             (`n = (1.96 sd / (threshold - |mean|))^2`):"
        );
        for h in &self.halvings {
            let need = if h.verdict == Verdict::Met {
                format!("met with the {} packings run", h.y2.n)
            } else {
                h.y2.packings_for_met(h.threshold).map_or(
                    "none suffices (the mean is not inside the threshold)".to_string(),
                    |n| format!("about {n:.0}"),
                )
            };
            let _ = writeln!(s, "- {}: {need}", h.label());
        }
        let _ = writeln!(
            s,
            "\nSingle-packing criterion (every |dY2| within the threshold):"
        );
        for h in &self.halvings {
            let _ = writeln!(
                s,
                "- {}: {} (largest {:.2} % on seed {}; {} of {} packings within +-{} %)",
                h.label(),
                if h.single_packing_met {
                    "met"
                } else {
                    "not met"
                },
                100.0 * h.y2.max_abs,
                h.y2.max_abs_seed.map_or("-".into(), |v| v.to_string()),
                h.packings_within(),
                h.y2.n,
                100.0 * h.threshold
            );
        }
        let spread = self.base_spread();
        let _ = writeln!(
            s,
            "\nBase Y2 over the packings (seed-to-seed spread, for scale): mean {:.2} N, sd {:.2} N ({:.2} %), n = {}.",
            spread.mean,
            spread.sd,
            100.0 * spread.sd / spread.mean,
            spread.n
        );
        let _ = writeln!(s, "\n## Per packing: Y2 (N), Y1 (mm) and paired changes\n");
        let mut head = String::from("| seed | Y2 base | Y1 base |");
        let mut rule = String::from("|---|---|---|");
        for h in &self.halvings {
            let _ = write!(head, " dY2 {} | dY1 |", h.label());
            rule.push_str("---|---|");
        }
        let _ = writeln!(s, "{head}\n{rule}");
        for &seed in &study.seeds {
            let base = self
                .runs
                .iter()
                .find(|r| r.seed == seed && r.study == "base");
            let f = |v: Option<f64>, p: usize| v.map_or("-".to_string(), |v| format!("{v:.p$}"));
            let _ = write!(
                s,
                "| {seed} | {} | {} |",
                f(base.and_then(|r| r.y2_n), 2),
                f(base.and_then(|r| r.y1_mm), 4)
            );
            for h in &self.halvings {
                let c2 = h
                    .y2_changes
                    .iter()
                    .find(|c| c.0 == seed)
                    .map(|c| 100.0 * c.1);
                let c1 = h
                    .y1_changes
                    .iter()
                    .find(|c| c.0 == seed)
                    .map(|c| 100.0 * c.1);
                let _ = write!(s, " {} | {} |", f(c2, 2), f(c1, 2));
            }
            s.push('\n');
        }
        let failed = self.failed();
        if !failed.is_empty() {
            let _ = writeln!(s, "\n## Failed runs (left out of the pairs)\n");
            for r in failed {
                let _ = writeln!(
                    s,
                    "- seed {} {} level {}: {}",
                    r.seed,
                    r.study,
                    r.level,
                    r.error.as_deref().unwrap_or("?")
                );
            }
        }
        let not_peak = self
            .runs
            .iter()
            .filter(|r| r.peak_reached == Some(false))
            .count();
        let _ = writeln!(
            s,
            "\n{} runs, {} whose Y2 is the load at the travel cap (no peak), {:.0} s of run time in all.",
            self.runs.len(),
            not_peak,
            self.runs.iter().map(|r| r.wall_s).sum::<f64>()
        );
        s
    }

    /// `convergence.svg`: paired Y2 change per seed per halving (markers,
    /// offset slightly in x per halving); right of the packings, each
    /// halving's mean (tick) and 95 % interval (bar); the threshold lines.
    pub fn svg(&self) -> String {
        let nh = self.halvings.len().max(1) as f64;
        let seeds: Vec<u64> = {
            let mut v: Vec<u64> = self.runs.iter().map(|r| r.seed).collect();
            v.dedup();
            v
        };
        let x_of = |seed: u64| seeds.iter().position(|&s| s == seed).unwrap_or(0) as f64 + 1.0;
        let mut chart = Chart::new(
            "Paired change of the peak load per halving",
            "packing (seed order); right: ensemble mean and 95 % CI",
            "Y2 change (%)",
        );
        for (k, h) in self.halvings.iter().enumerate() {
            let off = (k as f64 - (nh - 1.0) / 2.0) * 0.12;
            let pts = h
                .y2_changes
                .iter()
                .map(|&(s, c)| (x_of(s) + off, 100.0 * c))
                .collect();
            chart = chart.with(Series::markers(&h.label(), pts).with_colour(k));
        }
        let x_ens = seeds.len() as f64 + 1.5;
        for (k, h) in self.halvings.iter().enumerate() {
            let x = x_ens + (k as f64 - (nh - 1.0) / 2.0) * 0.3;
            let (m, lo, hi) = (100.0 * h.y2.mean, 100.0 * h.y2.ci_low, 100.0 * h.y2.ci_high);
            if !(lo.is_finite() && hi.is_finite() && m.is_finite()) {
                continue;
            }
            let (c, w) = (0.06, 0.1);
            chart = chart.with(
                Series::line(
                    &format!(
                        "{}: mean {:+.2} %, 95 % CI [{:+.2}, {:+.2}] %",
                        h.label(),
                        m,
                        lo,
                        hi
                    ),
                    vec![
                        (x - c, lo),
                        (x + c, lo),
                        (x, lo),
                        (x, m),
                        (x - w, m),
                        (x + w, m),
                        (x, m),
                        (x, hi),
                        (x - c, hi),
                        (x + c, hi),
                    ],
                )
                .with_colour(k),
            );
        }
        let mut thresholds: Vec<f64> = self.halvings.iter().map(|h| h.threshold).collect();
        thresholds.sort_by(f64::total_cmp);
        thresholds.dedup();
        for t in thresholds {
            let p = 100.0 * t;
            chart = chart
                .with_ref(RefLine::Horizontal(p, format!("+{p} %")))
                .with_ref(RefLine::Horizontal(-p, format!("-{p} %")));
        }
        chart.render()
    }

    /// Writes runs.csv, summary.json, report.md and convergence.svg in `dir`.
    pub fn write(&self, study: &StudyConfig, dir: &Path) -> Result<(), ConvergenceError> {
        let io = |path: PathBuf| move |source| ConvergenceError::Io { path, source };
        std::fs::create_dir_all(dir).map_err(io(dir.to_path_buf()))?;
        let p = dir.join("runs.csv");
        std::fs::write(&p, self.runs_csv()).map_err(io(p.clone()))?;
        let p = dir.join("summary.json");
        let text = serde_json::to_string_pretty(&self.summary_json(study))
            .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
        std::fs::write(&p, text + "\n").map_err(io(p.clone()))?;
        let p = dir.join("report.md");
        std::fs::write(&p, self.report_md(study)).map_err(io(p.clone()))?;
        let p = dir.join("convergence.svg");
        crate::plot::save(&p, &self.svg()).map_err(io(p.clone()))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RUNS: &str = "seed,study,level,dt_s,timestep_fraction,speed_mm_per_s,y2_n,y1_mm,peak_reached,steps,stop,wall_s,error
1,base,0,3.618991e-7,0.05,50,24.5,0.75,true,2763,fractured,1.09,
1,dt,1,1.809496e-7,0.025,50,,,,,failed,0.99,\"it broke\"
";

    /// `RUNS` with its columns in another order (and one extra column).
    fn reordered() -> String {
        let order = [12, 7, 6, 0, 1, 2, 3, 4, 5, 8, 9, 10, 11];
        let mut out = String::from("note,");
        for (k, line) in RUNS.lines().enumerate() {
            let mut rd = csv::ReaderBuilder::new()
                .has_headers(false)
                .from_reader(line.as_bytes());
            let rec = rd.records().next().unwrap().unwrap();
            let fields: Vec<String> = order
                .iter()
                .map(|&i| {
                    let f = rec.get(i).unwrap();
                    if f.contains(' ') {
                        format!("\"{f}\"")
                    } else {
                        f.to_string()
                    }
                })
                .collect();
            if k > 0 {
                out.push_str("x,");
            }
            out.push_str(&fields.join(","));
            out.push('\n');
        }
        out
    }

    fn refusal(text: &str) -> (usize, String) {
        match parse_runs_csv(text) {
            Err(ConvergenceError::RunsFile { line, msg }) => (line, msg),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn runs_csv_columns_are_read_by_name() {
        let a = parse_runs_csv(RUNS).unwrap();
        assert_eq!(a[0].y2_n, Some(24.5));
        assert_eq!(a[0].y1_mm, Some(0.75));
        assert_eq!(a[1].error.as_deref(), Some("it broke"));
        let text = reordered();
        assert!(text.starts_with("note,error,y1_mm,y2_n,seed"), "{text}");
        assert_eq!(parse_runs_csv(&text).unwrap(), a);
        // Swapped names are swapped values, not ignored.
        let swapped = RUNS.replacen("y2_n,y1_mm", "y1_mm,y2_n", 1);
        let s = parse_runs_csv(&swapped).unwrap();
        assert_eq!((s[0].y2_n, s[0].y1_mm), (Some(0.75), Some(24.5)));
    }

    #[test]
    fn runs_csv_refuses_missing_columns_and_bad_loads() {
        let (line, msg) = refusal(&RUNS.replacen("y2_n", "peak_n", 1));
        assert_eq!(line, 1);
        assert!(msg.contains("missing column `y2_n`"), "{msg}");
        let (line, msg) = refusal(&RUNS.replacen("y1_mm", "y2_n", 1));
        assert_eq!(line, 1);
        assert!(msg.contains("`y2_n` appears twice"), "{msg}");
        for (bad, why) in [
            ("NaN", "not finite"),
            ("inf", "not finite"),
            ("-5", "must be > 0"),
            ("0", "must be > 0"),
            ("-0", "must be > 0"),
        ] {
            let text = RUNS.replacen(",24.5,", &format!(",{bad},"), 1);
            let (line, msg) = refusal(&text);
            assert_eq!(line, 2, "{bad}");
            assert!(msg.contains("`y2_n`") && msg.contains(why), "{bad}: {msg}");
        }
        let (line, msg) = refusal(&RUNS.replacen(",50,,", ",NaN,,", 1));
        assert_eq!(line, 3);
        assert!(msg.contains("`speed_mm_per_s`"), "{msg}");
    }

    #[test]
    fn study_errors_show_what_was_given() {
        let mut c = StudyConfig::new(CompressionConfig::default(), vec![0], 2);
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("`seeds` = 0:") && e.contains("(1 given)"), "{e}");
        c.seeds = vec![1, 2];
        c.dt_levels = 0;
        c.speed_levels = 0;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("both 0"), "{e}");
        c.dt_levels = 2;
        c.base.pellet.sphere_radius_mm = 0.0;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.starts_with("invalid `base configuration`: "), "{e}");
        assert!(e.contains("sphere_radius_mm"), "{e}");
    }
}
