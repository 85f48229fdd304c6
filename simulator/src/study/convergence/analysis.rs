//! The analysis of a study: paired changes per packing, their ensemble
//! statistics and the verdicts (the equations are in the module docs of
//! [`super`]).

use serde::Serialize;

use super::config::{Factor, StudyConfig};
use super::runs_csv::ConvergenceRun;
use crate::dem::CompressionConfig;

/// Confidence level of the ensemble interval.
pub const CONFIDENCE: f64 = 0.95;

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
        let values: Vec<f64> = changes.iter().map(|c| c.1).collect();
        let (mean, sd) = crate::stats::mean_sd(&values);
        let (sd, se, t, lo, hi) = match sd {
            Some(sd) => {
                let se = sd / nf.sqrt();
                let t =
                    crate::stats::t_quantile(0.5 + CONFIDENCE / 2.0, nf - 1.0).unwrap_or(f64::NAN);
                (sd, se, t, mean - t * se, mean + t * se)
            }
            None => (0.0, f64::NAN, f64::NAN, f64::NEG_INFINITY, f64::INFINITY),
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
    pub runs: Vec<ConvergenceRun>,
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
    /// Pairs the runs (plan order, as [`super::run_study`] returns them) and
    /// computes the ensembles and verdicts.
    pub fn analyse(study: &StudyConfig, runs: Vec<ConvergenceRun>) -> Self {
        let mut halvings = Vec::new();
        for f in [Factor::Dt, Factor::Speed] {
            for level in 1..study.levels(f) {
                halvings.push(halving(study, &runs, f, level));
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
    pub fn failed(&self) -> Vec<&ConvergenceRun> {
        self.runs.iter().filter(|r| r.error.is_some()).collect()
    }

    /// Runs whose Y2 is the load at the travel cap (no peak).
    pub fn runs_not_a_peak(&self) -> usize {
        self.runs
            .iter()
            .filter(|r| r.peak_reached == Some(false))
            .count()
    }

    /// The run time of all runs (s).
    pub fn cpu_seconds(&self) -> f64 {
        self.runs.iter().map(|r| r.wall_s).sum::<f64>()
    }
}

/// Halving `level` (level `level - 1` to `level`) of factor `f`: the pairs
/// on each seed, their ensembles and the verdict.
fn halving(study: &StudyConfig, runs: &[ConvergenceRun], f: Factor, level: usize) -> Halving {
    let find = |seed: u64, level: usize| {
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
    let div = |l: usize| (1u32 << l) as f64;
    let v0 = factor_value(&study.base, f);
    let (mut y2c, mut y1c, mut missing) = (Vec::new(), Vec::new(), Vec::new());
    for &seed in &study.seeds {
        let pair = (find(seed, level - 1), find(seed, level));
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
    Halving {
        factor: f,
        level,
        from: v0 / div(level - 1),
        to: v0 / div(level),
        threshold,
        verdict: y2.verdict(threshold),
        single_packing_met: !y2c.is_empty() && y2c.iter().all(|c| c.1.abs() <= threshold),
        y1: Ensemble::of(&y1c),
        y2,
        y2_changes: y2c,
        y1_changes: y1c,
        seeds_missing: missing,
    }
}
