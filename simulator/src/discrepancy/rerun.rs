//! The named effect put back into the simulation: the augmented model as
//! DEM configurations, its reruns, and the max-load gap measured from them.
//!
//! **The augmented model** of a model directory is its validation runs
//! (the cache's no-effect runs: one per packing seed on the cache's base
//! configuration, the model's moisture line carrying the moisture) with the
//! named effect's DEM input at each measured moisture `w_g`, the magnitude
//! `m(w_g)` of its fitted law ([`crate::effects::Mapping::apply_to_config`]
//! and [`crate::effects::run_with_mapping`]). Its prediction of the max
//! load at `w` is the baseline times the ratio of the runs' mean loads,
//!
//! `Y(w) = B(w) (L / L_ref) mean_s Y_s(m(w)) / mean_s Y_s(0)`,
//!
//! `s` over the validation packings.
//!
//! **The gap from the reruns.** With the data's max-load offset refitted
//! for each model (`c = mean_i ln(y_i / Y_i)`, the nuisance offset of the
//! diagnosis), the mean over moistures of `|mean_g(y / (Y e^c)) - 1|`:
//! before with the model's own runs (ratio 1), after with the reruns.
//!
//! **Exact reruns** ([`exact_specs`]) run every validation packing at every
//! measured moisture's magnitude. **Grid reruns** ([`grid_specs`]), for the
//! proof's hundreds of cases, run each mapping at the cache's magnitudes
//! and their midpoints on the validation packings (the cache's own runs
//! reused) and interpolate each packing's `ln Y` linearly in `m` between
//! them, like [`crate::discrepancy::synth`]: 1/6 apart on the default
//! cache, where the largest second derivative of a cached surface (1.3 x 2)
//! bounds the interpolation error by `2.6 (1/6)^2 / 8` = 0.9 %.

use std::collections::HashMap;

use crate::campaign::{FactorValue, RunSpec};
use crate::discrepancy::model::Model;
use crate::discrepancy::sensitivity::{Response, SensitivityRun};
use crate::effects::{Effect, Mapping};
use crate::measured::MeasuredSet;

/// The magnitude key of a run (thousandths).
fn key(m: f64) -> i64 {
    (m * 1000.0).round() as i64
}

/// The id of a rerun of `mapping` at magnitude `m` on packing `seed`.
pub fn rerun_id(mapping: Mapping, m: f64, seed: u64) -> String {
    format!("{}-m{:04}-s{seed}", mapping.name(), key(m))
}

/// The spec of the rerun of `mapping` at `m` on validation packing `seed`.
fn spec(model: &Model, mapping: Mapping, m: f64, seed: u64) -> RunSpec {
    RunSpec {
        id: rerun_id(mapping, m, seed),
        factors: vec![FactorValue {
            name: mapping.name(),
            coded: None,
            actual: m,
        }],
        config: model.cache.spec.base_config(seed),
    }
}

/// The grid of magnitudes of the grid reruns: the cache's magnitudes and
/// the midpoints between them and 0.
pub fn grid(model: &Model) -> Vec<f64> {
    let mut ms: Vec<f64> = model.cache.spec.magnitudes.clone();
    ms.push(0.0);
    ms.sort_by(|a, b| a.total_cmp(b));
    ms.dedup_by(|a, b| key(*a) == key(*b));
    let mut out: Vec<f64> = ms.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    out.extend(ms.iter().filter(|&&m| m > 0.0));
    out.sort_by(|a, b| a.total_cmp(b));
    out
}

/// Whether the cache holds the run of `mapping` at `m` on `seed`.
fn cached(model: &Model, mapping: Mapping, m: f64, seed: u64) -> Option<&SensitivityRun> {
    model
        .cache
        .runs
        .iter()
        .find(|r| r.mapping() == Some(mapping) && r.seed == seed && key(r.magnitude) == key(m))
}

/// The grid reruns of `mappings` the cache does not hold.
pub fn grid_specs(model: &Model, mappings: &[Mapping]) -> Vec<RunSpec> {
    let mut v = Vec::new();
    for &mp in mappings {
        for m in grid(model) {
            for &s in &model.cache.spec.seeds {
                if cached(model, mp, m, s).is_none() {
                    v.push(spec(model, mp, m, s));
                }
            }
        }
    }
    v
}

/// The exact reruns of the augmented model `e`: every validation packing
/// at the magnitude of each moisture of `moistures` where it is above 0
/// (one run per distinct magnitude).
pub fn exact_specs(model: &Model, e: &Effect, moistures: &[f64]) -> Vec<RunSpec> {
    let mut ms: Vec<f64> = moistures
        .iter()
        .map(|&w| e.law.magnitude(w))
        .filter(|&m| m > 0.0)
        .collect();
    ms.sort_by(|a, b| a.total_cmp(b));
    ms.dedup_by(|a, b| key(*a) == key(*b));
    let mut v = Vec::new();
    for m in ms {
        for &s in &model.cache.spec.seeds {
            v.push(spec(model, e.mapping(), m, s));
        }
    }
    v
}

/// DEM runs of the validation packings by (mapping name, magnitude key,
/// seed): the cache's and those of a rerun campaign.
#[derive(Debug, Clone, Default)]
pub struct Reruns {
    runs: HashMap<(String, i64, u64), SensitivityRun>,
}

impl Reruns {
    /// The cache's runs of `model` and the finished runs `campaign` (by
    /// their specs).
    pub fn new(model: &Model, campaign: &[(RunSpec, SensitivityRun)]) -> Self {
        let mut runs = HashMap::new();
        for r in &model.cache.runs {
            let name = r
                .mapping()
                .map(|m| m.name())
                .unwrap_or_else(|| "none".into());
            runs.insert((name, key(r.magnitude), r.seed), r.clone());
        }
        for (s, r) in campaign {
            if let Some((mp, m)) = s.effect() {
                runs.insert((mp.name(), key(m), s.config.pellet.seed), r.clone());
            }
        }
        Reruns { runs }
    }

    fn get(&self, name: &str, m: f64, seed: u64) -> Option<&SensitivityRun> {
        if key(m) == 0 {
            return self.runs.get(&("none".to_string(), 0, seed));
        }
        self.runs.get(&(name.to_string(), key(m), seed))
    }

    /// `ln Y` of response `r` of `mapping` at `m` on packing `seed`,
    /// interpolated linearly in `m` between the runs held (the last segment
    /// extended beyond the largest).
    pub fn log_response(&self, mapping: Mapping, m: f64, seed: u64, r: Response) -> Option<f64> {
        let name = mapping.name();
        if let Some(x) = self.get(&name, m, seed) {
            return x.get(r).map(f64::ln);
        }
        let mut pts: Vec<(f64, f64)> = self
            .runs
            .iter()
            .filter(|((n, _, s), _)| *s == seed && (*n == name))
            .filter_map(|((_, k, _), x)| Some((*k as f64 / 1000.0, x.get(r)?.ln())))
            .collect();
        pts.push((0.0, self.get("none", 0.0, seed)?.get(r)?.ln()));
        super::interp::piecewise_linear(&mut pts, m)
    }

    /// The augmented model's ratio `mean_s Y_s(m) / mean_s Y_s(0)` of the
    /// max load over the validation packings `seeds`.
    pub fn ratio(&self, mapping: Mapping, m: f64, seeds: &[u64]) -> Option<f64> {
        let (mut a, mut b) = (0.0, 0.0);
        for &s in seeds {
            a += self.log_response(mapping, m, s, Response::MaxLoad)?.exp();
            b += self.get("none", 0.0, s)?.get(Response::MaxLoad)?;
        }
        (b > 0.0).then(|| a / b)
    }
}

/// The max-load gap of `data` against the model's baseline times
/// `ratio(w)` (1 where `None`), the offset refitted (the module docs).
pub fn max_load_gap(data: &MeasuredSet, model: &Model, ratio: &dyn Fn(f64) -> f64) -> f64 {
    let pts: Vec<(usize, f64)> = {
        let groups = data.groups();
        let mut v = Vec::new();
        for (g, (_, idx)) in groups.iter().enumerate() {
            for &i in idx {
                let s = &data.samples[i];
                let w = s.moisture_content_pct;
                if let Some(p) = model.baseline(Response::MaxLoad, w, s.length_mm) {
                    v.push((g, (s.max_load_n / (p * ratio(w))).ln()));
                }
            }
        }
        v
    };
    if pts.is_empty() {
        return f64::NAN;
    }
    let c = pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64;
    let ng = pts.iter().map(|p| p.0).max().unwrap_or(0) + 1;
    let mut sum = vec![(0.0, 0usize); ng];
    for (g, l) in &pts {
        sum[*g].0 += (l - c).exp();
        sum[*g].1 += 1;
    }
    let errs: Vec<f64> = sum
        .iter()
        .filter(|x| x.1 > 0)
        .map(|x| (x.0 / x.1 as f64 - 1.0).abs())
        .collect();
    errs.iter().sum::<f64>() / errs.len() as f64
}

/// The max-load gap before and after from the reruns `runs` of the
/// augmented model `e`.
pub fn rerun_gap(data: &MeasuredSet, model: &Model, e: &Effect, runs: &Reruns) -> (f64, f64) {
    let seeds = &model.cache.spec.seeds;
    let before = max_load_gap(data, model, &|_| 1.0);
    let after = max_load_gap(data, model, &|w| {
        runs.ratio(e.mapping(), e.law.magnitude(w), seeds)
            .unwrap_or(f64::NAN)
    });
    (before, after)
}

/// One moisture of the augmented DEM model: the effect's DEM input there.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AugmentedPoint {
    /// Moisture (%).
    pub moisture_pct: f64,
    /// The effect's magnitude from its fitted law.
    pub magnitude: f64,
    /// The mapping.
    pub mapping: String,
    /// The DEM configuration of the first validation packing with the
    /// mapping's configuration part applied (bond stiffness, strength,
    /// damping; [`Mapping::apply_to_config`]).
    pub config: crate::dem::CompressionConfig,
    /// What the configuration cannot say: the cohesion energy density
    /// (J/m^3), the fraction of bonds removed at formation, the swelling
    /// strain applied after bond formation.
    pub prepared_test: serde_json::Value,
}

/// The augmented DEM model of `e` at the moistures `moistures`.
pub fn augmented_points(
    model: &Model,
    e: &Effect,
    moistures: &[f64],
) -> Result<Vec<AugmentedPoint>, crate::effects::EffectError> {
    use crate::effects::{EffectKind, COHESION_K_MAX_J_PER_M3, PRE_DAMAGE_MAX, SWELLING_MAX};
    let seed = model.cache.spec.seeds.first().copied().unwrap_or(1);
    moistures
        .iter()
        .map(|&w| {
            let m = e.law.magnitude(w);
            let mut config = model.cache.spec.base_config(seed);
            e.mapping().apply_to_config(m, &mut config)?;
            let prepared_test = match e.kind {
                EffectKind::Cohesion => {
                    serde_json::json!({ "cohesion_j_per_m3": COHESION_K_MAX_J_PER_M3 * m })
                }
                EffectKind::PreDamage => {
                    serde_json::json!({ "bonds_removed_fraction": PRE_DAMAGE_MAX * m })
                }
                EffectKind::Swelling => {
                    serde_json::json!({ "swelling_strain": SWELLING_MAX * m })
                }
                _ => serde_json::json!({}),
            };
            Ok(AugmentedPoint {
                moisture_pct: w,
                magnitude: m,
                mapping: e.mapping().name(),
                config,
                prepared_test,
            })
        })
        .collect()
}

/// The outcome of the exact reruns of a diagnosis.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RerunReport {
    /// The augmented model's mapping.
    pub mapping: String,
    /// DEM runs made for it (and their summed run time, s).
    pub runs: (usize, f64),
    /// Max-load gap before, from the model's own runs (fraction).
    pub gap_before: f64,
    /// After, from the reruns.
    pub gap_after: f64,
    /// After, the surrogate's estimate (the diagnosis's `gap_after`).
    pub surrogate_gap_after: f64,
    /// Per measured moisture: moisture (%), magnitude, the rerun ratio of
    /// the max load to the model's runs, the surrogate's ratio.
    pub per_moisture: Vec<(f64, f64, f64, f64)>,
}

/// Plans and runs the exact reruns of the augmented model `e` of a
/// diagnosis of `data` against `model` in the campaign directory `dir`
/// (resumable), and measures the max-load gap from them.
pub fn run_exact(
    dir: &std::path::Path,
    data: &MeasuredSet,
    model: &Model,
    e: &Effect,
    surrogate_gap_after: f64,
    threads: usize,
) -> Result<RerunReport, crate::discrepancy::DiscrepancyError> {
    let ws: Vec<f64> = data.groups().iter().map(|g| g.0).collect();
    let specs = exact_specs(model, e, &ws);
    let mut pairs = Vec::new();
    let mut cost = (0, 0.0);
    if !specs.is_empty() {
        let c = crate::campaign::plan_with(dir, "rerun", e, &specs, true)?;
        c.run_pending(threads, false)?;
        let (got, failed) = crate::discrepancy::proof::collect(&c)?;
        if let Some((id, why)) = failed.first() {
            return Err(crate::discrepancy::DiscrepancyError::Format {
                path: c.dir.display().to_string(),
                why: format!("{} reruns failed (first: {id}: {why})", failed.len()),
            });
        }
        cost = (got.len(), got.values().map(|r| r.wall_time_s).sum());
        pairs = specs
            .iter()
            .filter_map(|s| Some((s.clone(), got.get(&s.id)?.clone())))
            .collect();
    }
    let runs = Reruns::new(model, &pairs);
    let (gap_before, gap_after) = rerun_gap(data, model, e, &runs);
    let seeds = &model.cache.spec.seeds;
    let per_moisture = ws
        .iter()
        .map(|&w| {
            let m = e.law.magnitude(w);
            (
                w,
                m,
                runs.ratio(e.mapping(), m, seeds).unwrap_or(f64::NAN),
                model
                    .effect_log_ratio(e, Response::MaxLoad, w)
                    .unwrap_or(0.0)
                    .exp(),
            )
        })
        .collect();
    Ok(RerunReport {
        mapping: e.mapping().name(),
        runs: cost,
        gap_before,
        gap_after,
        surrogate_gap_after,
        per_moisture,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discrepancy::sensitivity::{SensitivityCache, SensitivitySpec};

    #[test]
    fn the_grid_halves_the_cache_steps() {
        let spec = SensitivitySpec::default();
        let model = Model {
            dir: std::path::PathBuf::from("."),
            file: crate::discrepancy::model::baseline_from_cache(
                &SensitivityCache::from_runs(spec.clone(), Vec::new(), 0.0),
                "sensitivity.json",
            ),
            cache: SensitivityCache::from_runs(spec, Vec::new(), 0.0),
        };
        let g = grid(&model);
        let want = [1.0 / 6.0, 1.0 / 3.0, 0.5, 2.0 / 3.0, 5.0 / 6.0, 1.0];
        assert_eq!(g.len(), want.len(), "{g:?}");
        for (a, b) in g.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{g:?}");
        }
    }
}
