//! "Measured" data with a hidden effect (`fertibond synth`).
//!
//! The truth is the model directory's baseline ([`super::model`]) times the
//! effect's response, with the paper's kind of scatter:
//!
//! - moistures 7.4, 10.7, 12.4, 13.9, 15.3, 17.0 and 18.9 % (Table 9's five
//!   and two more), `replicates` samples each (default 8);
//! - pellet length uniform in 6-15 mm, entering through the model's length
//!   law;
//! - packing: each sample takes one of the campaign's packing seeds at
//!   random and carries that seed's DEM responses: its no-effect deviation
//!   from the seed mean and, with the effect on, its own DEM response at the
//!   effect's magnitude, interpolated piecewise-linearly (in the log) between
//!   the campaign's magnitudes. So the data come from the DEM runs
//!   themselves, not from the fitted surfaces that `diagnose` scores with;
//! - measurement noise: log-normal, 3 % on the load, 5 % on the
//!   displacement, 6 % on the stiffness (choices, typical of a universal
//!   testing machine on small pellets).
//!
//! The effect's law is threshold-linear with `threshold` drawn uniformly in
//! 11.5-15.5 % from the seed and its rate set so the magnitude reaches
//! `strength` at 18.9 %. The file holds only measurement columns.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::campaign::{Response, SensitivityCache};
use super::model::Model;
use super::DiscrepancyError;
use crate::effects::{Effect, EffectKind, MoistureLaw};

/// Moistures of a synthetic data set (% w.b.).
pub const MOISTURES: [f64; 7] = [7.4, 10.7, 12.4, 13.9, 15.3, 17.0, 18.9];
/// Measurement noise, log-normal sd for max load, displacement, stiffness (-).
pub const MEASUREMENT_SD: [f64; 3] = [0.03, 0.05, 0.06];

/// What to synthesise.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthSpec {
    /// The hidden effect (`None`: no effect).
    pub effect: Option<EffectKind>,
    /// Magnitude at 18.9 % (-, in [0, 1]).
    pub strength: f64,
    /// Scatter seed.
    pub seed: u64,
    /// Samples per moisture.
    pub replicates: usize,
}

/// One synthetic sample.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthRow {
    /// Moisture (%).
    pub moisture_pct: f64,
    /// Length (mm).
    pub length_mm: f64,
    /// Max load (N), displacement (mm), stiffness (N/mm).
    pub y: [Option<f64>; 3],
}

/// The hidden truth (for tests and the confusion matrix; never written to
/// the data file).
#[derive(Debug, Clone, PartialEq)]
pub struct SynthTruth {
    /// The effect and law, if any.
    pub effect: Option<Effect>,
}

/// Per-seed log ratio `ln(Y(m)/Y(0))` of the DEM runs, interpolated in `m`.
fn dem_log_ratio(
    cache: &SensitivityCache,
    e: EffectKind,
    seed: u64,
    r: Response,
    m: f64,
) -> Option<f64> {
    let base = cache
        .runs
        .iter()
        .find(|x| x.effect.is_none() && x.seed == seed)?
        .get(r)?;
    let mut pts: Vec<(f64, f64)> = vec![(0.0, 0.0)];
    for x in cache
        .runs
        .iter()
        .filter(|x| x.effect == Some(e) && x.seed == seed)
    {
        pts.push((x.magnitude, (x.get(r)? / base).ln()));
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    if pts.len() < 2 {
        return None;
    }
    for w in pts.windows(2) {
        if m <= w[1].0 {
            let t = (m - w[0].0) / (w[1].0 - w[0].0).max(1e-12);
            return Some(w[0].1 + t * (w[1].1 - w[0].1));
        }
    }
    // beyond the last magnitude: extrapolate the last segment
    let (a, b) = (pts[pts.len() - 2], pts[pts.len() - 1]);
    Some(b.1 + (m - b.0) * (b.1 - a.1) / (b.0 - a.0).max(1e-12))
}

/// Generates a data set. Returns the rows and the hidden truth.
pub fn generate(
    model: &Model,
    spec: &SynthSpec,
) -> Result<(Vec<SynthRow>, SynthTruth), DiscrepancyError> {
    if !(spec.strength.is_finite() && (0.0..=1.0).contains(&spec.strength)) {
        return Err(DiscrepancyError::Invalid {
            name: "strength",
            value: spec.strength.to_string(),
            why: "must lie in [0, 1]".into(),
        });
    }
    if spec.replicates < 2 {
        return Err(DiscrepancyError::Invalid {
            name: "replicates",
            value: spec.replicates.to_string(),
            why: "need at least 2 per moisture (the noise level comes from them)".into(),
        });
    }
    let cache = &model.cache;
    if cache.spec.seeds.is_empty() {
        return Err(DiscrepancyError::Format {
            path: model.dir.display().to_string(),
            why: "the sensitivity cache has no packing seeds".into(),
        });
    }
    let mut rng =
        ChaCha8Rng::seed_from_u64(spec.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ 0x51_7e);
    let threshold = rng.gen_range(11.5..15.5);
    let wmax = MOISTURES[MOISTURES.len() - 1];
    let effect = spec.effect.map(|kind| Effect {
        kind,
        law: MoistureLaw {
            threshold_pct: threshold,
            rate_per_pct: spec.strength / (wmax - threshold),
        },
    });
    if let Some(e) = &effect {
        if cache.surfaces(e.kind).is_none() {
            return Err(DiscrepancyError::Invalid {
                name: "effect",
                value: e.kind.to_string(),
                why: "not in the sensitivity cache".into(),
            });
        }
    }
    // per-seed no-effect deviation from the seed mean (log)
    let seed_dev = |seed: u64, r: Response| -> f64 {
        let mean = cache.baseline_mean[r.index()];
        let run = cache
            .runs
            .iter()
            .find(|x| x.effect.is_none() && x.seed == seed);
        match (mean, run.and_then(|x| x.get(r))) {
            (Some(m), Some(v)) => (v / m).ln(),
            _ => 0.0,
        }
    };
    let mut rows = Vec::new();
    for &w in &MOISTURES {
        for _ in 0..spec.replicates {
            let length = rng.gen_range(6.0..15.0);
            let seed = cache.spec.seeds[rng.gen_range(0..cache.spec.seeds.len())];
            let mut y = [None; 3];
            for r in Response::ALL {
                let Some(b) = model.baseline(r, w, Some(length)) else {
                    continue;
                };
                let mut l = b.ln() + seed_dev(seed, r);
                if let Some(e) = &effect {
                    let m = e.law.magnitude(w);
                    let d = dem_log_ratio(cache, e.kind, seed, r, m)
                        .or_else(|| model.effect_log_ratio(e, r, w));
                    match d {
                        Some(d) => l += d,
                        None => continue,
                    }
                }
                let n = Normal::new(0.0, MEASUREMENT_SD[r.index()]).map_err(|e| {
                    DiscrepancyError::Invalid {
                        name: "measurement sd",
                        value: MEASUREMENT_SD[r.index()].to_string(),
                        why: e.to_string(),
                    }
                })?;
                l += n.sample(&mut rng);
                y[r.index()] = Some(l.exp());
            }
            rows.push(SynthRow {
                moisture_pct: w,
                length_mm: length,
                y,
            });
        }
    }
    Ok((rows, SynthTruth { effect }))
}

/// The rows as measured-data CSV (no column names the effect).
pub fn to_csv(rows: &[SynthRow]) -> String {
    let mut s = String::from(
        "sample_id,moisture_content_pct,length_mm,max_load_N,displacement_at_max_mm,initial_stiffness_N_per_mm\n",
    );
    let f = |v: Option<f64>| v.map(|x| format!("{x:.4}")).unwrap_or_default();
    for (i, r) in rows.iter().enumerate() {
        s.push_str(&format!(
            "S{:03},{:.2},{:.3},{},{},{}\n",
            i + 1,
            r.moisture_pct,
            r.length_mm,
            f(r.y[0]),
            f(r.y[1]),
            f(r.y[2])
        ));
    }
    s
}
