//! The proof's data sets, made from its DEM runs.
//!
//! A data set hides `hidden` with the law `law` at strength `s` (the
//! magnitude at the wettest moisture), at noise level `q`. Its scatter comes
//! from its own seed ([`DataSet::seed`]): the law's location, the offsets,
//! the packing of each sample and the noise. Sample `i` at moisture `w`,
//! response `k`:
//!
//! `ln y_ik = ln Y_k(p_i, m(w)) + ln(B_k(w) / Ybar_k) + ln(1 + o_k) + q sd_k z_ik`,
//!
//! - `p_i` a packing drawn uniformly from the set's pool (the design's
//!   effect packings; for a no-effect set, `none_pool` of all its
//!   packings), its pellet at the packing's length;
//! - `Y_k(p, m)` that packing's DEM response to the hidden effect at
//!   magnitude `m`, interpolated linearly in `m` (in `ln Y`) between its
//!   runs at 0 and the design's magnitudes (beyond the largest, the last
//!   segment extended);
//! - `B_k(w) / Ybar_k` the model's baseline at `w` (reference length) over
//!   the cache's no-effect mean: the model's own moisture law, so that
//!   without an effect the data differ from the model only by packings,
//!   lengths, offsets and noise;
//! - `o_k` the set's offset, uniform in `[-O_k, O_k]` (another machine or
//!   batch);
//! - `z_ik` standard normal, `sd_k` [`ProofDesign::noise_sd`].
//!
//! The two curve ratios are capped at 1 (the format's bound). The file
//! holds only measurement columns, as `synth` writes them.

use std::collections::HashMap;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

use super::design::{Hidden, LawKind, ProofDesign};
use crate::discrepancy::model::Model;
use crate::discrepancy::sensitivity::{Response, SensitivityRun, NR};
use crate::discrepancy::synth::SynthRow;

/// One data set of the proof.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DataSet {
    /// What it hides.
    pub hidden: Hidden,
    /// Its law (`None` for a no-effect set).
    pub law: Option<LawKind>,
    /// Its strength (0 for a no-effect set).
    pub strength: f64,
    /// Its noise level.
    pub noise: f64,
    /// Its number within its cell.
    pub index: u64,
}

impl DataSet {
    /// Every data set of a design, no-effect sets first.
    pub fn all(d: &ProofDesign) -> Vec<DataSet> {
        let mut v = Vec::new();
        for &noise in &d.noise_levels {
            for index in 0..d.none_sets {
                v.push(DataSet {
                    hidden: Hidden::None,
                    law: None,
                    strength: 0.0,
                    noise,
                    index,
                });
            }
        }
        for h in d.hidden_effects() {
            for &law in &d.laws {
                for &strength in &d.strengths {
                    for &noise in &d.noise_levels {
                        for index in 0..d.sets_per_cell {
                            v.push(DataSet {
                                hidden: h,
                                law: Some(law),
                                strength,
                                noise,
                                index,
                            });
                        }
                    }
                }
            }
        }
        v
    }

    /// The set's scatter seed: FNV-1a of its cell and number, mixed with
    /// the design's data seed.
    pub fn seed(&self, data_seed: u64) -> u64 {
        let key = format!(
            "{}|{}|{}|{}|{}",
            self.hidden.label(),
            self.law.map(|l| l.name()).unwrap_or("-"),
            self.strength,
            self.noise,
            self.index
        );
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in key.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        h ^ data_seed.wrapping_mul(0x9e37_79b9_7f4a_7c15)
    }
}

/// The runs of a proof by id ([`ProofDesign::run_id`]).
pub type Runs = HashMap<String, SensitivityRun>;

/// `ln Y_k(p, m)` of packing `seed` under `hidden`, interpolated in `m`.
fn response(
    runs: &Runs,
    d: &ProofDesign,
    hidden: &Hidden,
    seed: u64,
    k: Response,
    m: f64,
) -> Option<f64> {
    let base = runs
        .get(&ProofDesign::run_id(&Hidden::None, 0.0, seed))?
        .get(k)?;
    let mut pts = vec![(0.0, base.ln())];
    if *hidden != Hidden::None && m > 0.0 {
        for &mj in &d.magnitudes {
            if let Some(y) = runs
                .get(&ProofDesign::run_id(hidden, mj, seed))
                .and_then(|r| r.get(k))
            {
                pts.push((mj, y.ln()));
            }
        }
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    if m <= 0.0 || pts.len() < 2 {
        return (m <= 0.0).then_some(pts[0].1);
    }
    crate::discrepancy::interp::piecewise_linear(&mut pts, m)
}

/// The rows of data set `set` (see the module docs), with the law's drawn
/// location and the offsets (fractions) for the record. Samples are drawn
/// from the packings whose runs give the max load under the hidden effect
/// (the no-effect run, and for an effect at least one of its magnitudes:
/// a failed DEM run leaves its packing out); `None` when no packing does.
pub fn generate(
    d: &ProofDesign,
    runs: &Runs,
    model: &Model,
    set: &DataSet,
) -> Option<(Vec<SynthRow>, Option<f64>, [f64; NR])> {
    let mut rng = ChaCha8Rng::seed_from_u64(set.seed(d.data_seed));
    let location = set.law.map(|l| {
        let (lo, hi) = l.location_range();
        rng.gen_range(lo..hi)
    });
    let mut offsets = [0.0; NR];
    for (o, &lim) in offsets.iter_mut().zip(&d.offsets) {
        *o = if lim > 0.0 {
            rng.gen_range(-lim..lim)
        } else {
            0.0
        };
    }
    let pool: Vec<u64> = match set.hidden {
        Hidden::None => {
            let mut all: Vec<u64> = d.packings.iter().chain(&d.none_packings).copied().collect();
            all.shuffle(&mut rng);
            all.truncate(d.none_pool.max(1));
            all
        }
        _ => d.packings.clone(),
    };
    let m_probe = if set.hidden == Hidden::None { 0.0 } else { 1.0 };
    let pool: Vec<u64> = pool
        .into_iter()
        .filter(|&p| response(runs, d, &set.hidden, p, Response::MaxLoad, m_probe).is_some())
        .collect();
    if pool.is_empty() {
        return None;
    }
    let range = (
        d.moistures.iter().cloned().fold(f64::INFINITY, f64::min),
        d.moistures
            .iter()
            .cloned()
            .fold(f64::NEG_INFINITY, f64::max),
    );
    let cache = &model.cache;
    let mut rows = Vec::new();
    for &w in &d.moistures {
        let m = match (set.law, location) {
            (Some(l), Some(t)) => l.magnitude(w, set.strength, t, range),
            _ => 0.0,
        };
        for _ in 0..d.replicates {
            let p = pool[rng.gen_range(0..pool.len())];
            let mut y = [None; NR];
            for r in Response::ALL {
                let k = r.index();
                let z: f64 = StandardNormal.sample(&mut rng);
                let factor = model
                    .baseline(r, w, None)
                    .zip(cache.baseline_mean[k])
                    .map(|(b, mean)| b / mean);
                let (Some(l), Some(f)) = (response(runs, d, &set.hidden, p, r, m), factor) else {
                    continue;
                };
                let v = (l + f.ln() + offsets[k].ln_1p() + set.noise * d.noise_sd[k] * z).exp();
                y[k] = Some(if r.from_curve() { v.min(1.0) } else { v });
            }
            rows.push(SynthRow {
                moisture_pct: w,
                length_mm: d.length_of(p),
                y,
                curve: Vec::new(),
            });
        }
    }
    Some((rows, location, offsets))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discrepancy::proof::design::OutOfLibrary;
    use crate::discrepancy::sensitivity::{SensitivityCache, SensitivitySpec};

    fn run(seed: u64, m: f64, load: f64) -> SensitivityRun {
        SensitivityRun {
            effect: None,
            inputs: Default::default(),
            magnitude: m,
            seed,
            max_load_n: load,
            displacement_at_max_mm: 1.0,
            initial_stiffness_n_per_mm: Some(100.0),
            wall_time_s: 1.0,
            curve: Vec::new(),
            pre_peak_work_ratio: None,
            post_peak_ratio: None,
        }
    }

    /// A packing whose effect runs all failed gives no samples of that
    /// effect; with no packing left the set is not made.
    #[test]
    fn packings_without_effect_runs_are_left_out() {
        let cache = SensitivityCache::from_runs(SensitivitySpec::default(), Vec::new(), 0.0);
        let model = Model {
            dir: std::path::PathBuf::from("."),
            file: crate::discrepancy::model::baseline_from_cache(&cache, "sensitivity.json"),
            cache,
        };
        let d = ProofDesign::full(5001, 2, 1);
        assert_ne!(d.length_of(5001), d.length_of(5002));
        let hidden = Hidden::OutOfLibrary(OutOfLibrary::Friction);
        let set = DataSet {
            hidden,
            law: Some(LawKind::ALL[0]),
            strength: 1.0,
            noise: 1.0,
            index: 0,
        };
        let mut runs = Runs::new();
        for s in [5001, 5002] {
            runs.insert(
                ProofDesign::run_id(&Hidden::None, 0.0, s),
                run(s, 0.0, 100.0),
            );
        }
        assert!(
            generate(&d, &runs, &model, &set).is_none(),
            "no effect run at all"
        );
        runs.insert(
            ProofDesign::run_id(&hidden, 1.0, 5002),
            run(5002, 1.0, 80.0),
        );
        let (rows, _, _) = generate(&d, &runs, &model, &set).expect("packing 5002 has one");
        assert!(!rows.is_empty());
        assert!(rows.iter().all(|r| r.length_mm == d.length_of(5002)));
    }
}
