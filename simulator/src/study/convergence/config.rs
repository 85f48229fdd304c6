//! What a convergence study runs: its settings, their checks and its plan
//! (one campaign spec per packing seed and level).

use serde::Serialize;

use super::error::{invalid, ConvergenceError};
use crate::campaign::{FactorValue, RunSpec};
use crate::dem::{CompressionConfig, Packing};

/// Most halvings per factor (levels 2 or 3: one or two halvings).
pub const MAX_LEVELS: usize = 3;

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

/// The name of a run's study in outputs: `base` for the base run (no
/// factor halved), else the factor's name.
pub fn study_name(factor: Option<Factor>) -> &'static str {
    factor.map_or("base", Factor::name)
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
    if has_repeats(&seeds) {
        return Err(invalid("seeds", text, "each seed at most once"));
    }
    Ok(seeds)
}

fn has_repeats(seeds: &[u64]) -> bool {
    let mut sorted = seeds.to_vec();
    sorted.sort_unstable();
    sorted.windows(2).any(|w| w[0] == w[1])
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

/// One planned run of the study: which packing, factor and level it is
/// (what the analysis pairs on), and the campaign spec that runs it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedRun {
    /// Packing seed.
    pub seed: u64,
    /// The factor halved (`None`: the base run, level 0 of both).
    pub factor: Option<Factor>,
    /// Halvings applied (0: base).
    pub level: usize,
    /// The run as the campaign runs it (id `seed-S-STUDY[-LEVEL]`).
    pub spec: RunSpec,
}

impl PlannedRun {
    /// `base`, `dt` or `speed`.
    pub fn study(&self) -> &'static str {
        study_name(self.factor)
    }
}

impl StudyConfig {
    /// Both factors at `levels`, the thresholds.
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
        self.validate_seeds()?;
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

    fn validate_seeds(&self) -> Result<(), ConvergenceError> {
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
        if has_repeats(&self.seeds) {
            return Err(invalid(
                "seeds",
                format!("{:?}", self.seeds),
                "each seed at most once",
            ));
        }
        Ok(())
    }

    /// The levels of a factor (0: not studied).
    pub fn levels(&self, f: Factor) -> usize {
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
    /// the time-step halvings, then the speed halvings. Each run is serial
    /// inside and writes no VTK frames.
    pub fn plan(&self) -> Result<Vec<PlannedRun>, ConvergenceError> {
        self.validate()?;
        let mut out = Vec::new();
        for &seed in &self.seeds {
            let mut base = self.base.clone();
            base.pellet.seed = seed;
            base.threads = 1;
            base.vtk_every_mm = None;
            out.push(planned(seed, None, 0, base.clone()));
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
                    out.push(planned(seed, Some(f), level, c));
                }
            }
        }
        Ok(out)
    }
}

/// The planned run of `seed`, `factor`, `level` with `config`; its
/// campaign spec records the time step (fraction, or the fixed step) and
/// the plate speed as its factors.
fn planned(
    seed: u64,
    factor: Option<Factor>,
    level: usize,
    config: CompressionConfig,
) -> PlannedRun {
    let study = study_name(factor);
    let id = if level == 0 {
        format!("seed-{seed}-{study}")
    } else {
        format!("seed-{seed}-{study}-{level}")
    };
    let actual = |name: &str, actual: f64| FactorValue {
        name: name.into(),
        coded: None,
        actual,
    };
    let step = match config.time.timestep_s {
        Some(dt) => actual("timestep_s", dt),
        None => actual("timestep_fraction", config.time.timestep_fraction),
    };
    let factors = vec![
        step,
        actual("plate_speed_mm_per_s", config.loading.plate_speed_mm_per_s),
    ];
    PlannedRun {
        seed,
        factor,
        level,
        spec: RunSpec {
            id,
            factors,
            config,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
