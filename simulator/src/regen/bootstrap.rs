//! Stage 7, uncertainty of the calibrated parameters: a bootstrap over
//! packings, replicates and measured samples that reuses the runs already
//! made (0 extra DEM runs).
//!
//! Each of [`BOOTSTRAP_RESAMPLES`] resamples redoes stages 3-5 on
//! resampled data, from the same simulations:
//!
//! 1. **Packings.** The Box-Behnken surface is fitted to runs on one pellet
//!    (the design pellet), so another calibration pellet would shift it:
//!    `δ*` is drawn from the pool of packing deviations the chain measured,
//!    the centre points' deviations from their mean (5 packings) and each
//!    moisture's validation replicates' deviations from their mean (`n`
//!    packings per moisture), each scaled by `sqrt(n_g / (n_g − 1))` for the
//!    group mean it was taken from.
//! 2. **Surface fit.** Residual bootstrap of the full quadratic:
//!    `y*_i = ŷ_i + e*_i + δ*`, `e*` drawn from the residuals scaled by
//!    `sqrt(n / (n − p))`, refitted by least squares on the same coded
//!    design (`β* = (XᵀX)⁻¹ Xᵀ y*`).
//! 3. **The measurement.** Residual bootstrap of the moisture line: each
//!    measured sample becomes `ŷ(M_s) + e*`, `e*` drawn from the line's
//!    residuals scaled by `sqrt(n / (n − 2))` (the sample-to-sample and
//!    level-to-level scatter; it works as well with one sample per moisture,
//!    as `data/measured/` has), giving new mean loads per moisture (the
//!    inverse rule's targets) and a new least-squares line.
//! 4. **Parameters.** The predictor's inverse rule (same anchor as the set)
//!    on the resampled surface at each resampled target; a target outside
//!    the surface's reach is clamped into it (as in stage 5) and counted; a
//!    resample whose surface the rule refuses is counted and left out.
//!
//! The 95 % interval of each parameter at each moisture, and of the moisture
//! line's intercept and slope, are the 2.5 and 97.5 percentiles of the
//! resamples (Efron & Tibshirani, *An Introduction to the Bootstrap*, 1993,
//! ch. 13 and §9.5 for residual resampling). The resampling is seeded from
//! the regeneration's seed, so a rerun gives the same intervals.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::box_behnken::BoxBehnken;
use super::context::Ctx;
use super::error::RegenError;
use super::inverse::Inverse;
use super::result::ValidationRow;
pub use super::result::{BootstrapSummary, Interval, ParameterIntervals};
use crate::fit::FittedModel;
use crate::measured::{MeasuredSet, MoistureLevel};
use fertibond_predictor::{
    CodedQuadratic, CoefficientSet, ReferencePredictor, Term, TermCoefficient,
};

/// Bootstrap resamples per regeneration.
pub const BOOTSTRAP_RESAMPLES: usize = 1000;
/// The intervals' confidence level.
pub const BOOTSTRAP_LEVEL: f64 = 0.95;

/// Centred deviations of `g`, scaled by `sqrt(n / (n − 1))`.
fn deviations(g: &[f64], out: &mut Vec<f64>) {
    let n = g.len();
    if n < 2 {
        return;
    }
    let m = g.iter().sum::<f64>() / n as f64;
    let k = (n as f64 / (n as f64 - 1.0)).sqrt();
    out.extend(g.iter().map(|v| k * (v - m)));
}

/// The `q` quantile (linear interpolation between order statistics).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = q * (sorted.len() - 1) as f64;
    let (i, f) = (h.floor() as usize, h - h.floor());
    let a = sorted[i];
    let b = sorted[(i + 1).min(sorted.len() - 1)];
    a + f * (b - a)
}

fn interval(estimate: f64, mut v: Vec<f64>) -> Interval {
    v.retain(|x| x.is_finite());
    v.sort_by(f64::total_cmp);
    let a = (1.0 - BOOTSTRAP_LEVEL) / 2.0;
    Interval {
        estimate,
        lower: quantile(&v, a),
        upper: quantile(&v, 1.0 - a),
    }
}

/// Least-squares line `y = c0 + c1 m` of `(m, y)` points.
fn line(pts: &[(f64, f64)]) -> (f64, f64) {
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let c1 = sxy / sxx;
    (my - c1 * mx, c1)
}

/// Runs the bootstrap (stage `bootstrap`, no simulations).
pub(crate) fn run(
    ctx: &mut Ctx,
    measured: &MeasuredSet,
    levels: &[MoistureLevel],
    bbd: &BoxBehnken,
    inverse: &Inverse,
    validation: &[ValidationRow],
    moisture_line: (f64, f64),
) -> Result<Option<BootstrapSummary>, RegenError> {
    let seed = ctx.opts.seed;
    ctx.timed("bootstrap", |ctx| {
        if inverse.pred.is_none() {
            ctx.say("bootstrap: skipped (the predictor refused the set, so there is no inverse rule to resample)");
            return Ok(None);
        }
        Ok(Some(resample(
            seed,
            measured,
            levels,
            bbd,
            inverse,
            validation,
            moisture_line,
        )))
    })
}

/// The packing pool of step 1: the centre points' deviations, then each
/// moisture's validation replicates'; with the number of each.
fn packing_pool(model: &FittedModel, validation: &[ValidationRow]) -> (Vec<f64>, usize, usize) {
    let mut pool = Vec::new();
    let centre: Vec<f64> = model
        .coded_runs
        .iter()
        .zip(&model.observed)
        .filter(|(x, _)| x.iter().all(|v| v.abs() < 1e-9))
        .map(|(_, y)| *y)
        .collect();
    deviations(&centre, &mut pool);
    let n_centre = pool.len();
    for v in validation {
        let sims: Vec<f64> = v.simulated_n.iter().flatten().copied().collect();
        deviations(&sims, &mut pool);
    }
    let n_val = pool.len() - n_centre;
    (pool, n_centre, n_val)
}

/// Step 2's fixed parts: the least-squares operator `(XᵀX)⁻¹ Xᵀ` of the
/// coded design and the scaled residuals.
fn fit_operator(model: &FittedModel, terms: &[Term]) -> (DMatrix<f64>, Vec<f64>) {
    let (n, p) = (model.observed.len(), terms.len());
    let x = DMatrix::from_fn(n, p, |r, c| terms[c].basis(&model.coded_runs[r]));
    let c = DMatrix::from_row_slice(p, p, &model.xtx_inv);
    let op = &c * x.transpose();
    let scale = (n as f64 / (n - p).max(1) as f64).sqrt();
    let resid: Vec<f64> = model
        .observed
        .iter()
        .zip(&model.fitted)
        .map(|(y, f)| scale * (y - f))
        .collect();
    (op, resid)
}

/// Step 3's fixed parts: the measured samples at a level (the level's index
/// and the sample's moisture) and every sample's scaled residual about the
/// moisture line.
struct Measurement<'a> {
    levels: &'a [MoistureLevel],
    line: (f64, f64),
    samples: Vec<(usize, f64)>,
    line_resid: Vec<f64>,
}

impl<'a> Measurement<'a> {
    fn new(measured: &MeasuredSet, levels: &'a [MoistureLevel], line: (f64, f64)) -> Self {
        let (c0, c1) = line;
        let samples: Vec<(usize, f64)> = measured
            .samples
            .iter()
            .filter_map(|s| {
                levels
                    .iter()
                    .position(|l| (s.moisture_content_pct - l.moisture_content_pct).abs() < 1e-9)
                    .map(|j| (j, s.moisture_content_pct))
            })
            .collect();
        let ns = samples.len();
        let line_scale = (ns as f64 / (ns.saturating_sub(2)).max(1) as f64).sqrt();
        let line_resid: Vec<f64> = measured
            .samples
            .iter()
            .map(|s| line_scale * (s.max_load_n - (c0 + c1 * s.moisture_content_pct)))
            .collect();
        Measurement {
            levels,
            line,
            samples,
            line_resid,
        }
    }

    /// One resample of step 3: the resampled samples as (moisture, load)
    /// and the mean load per level (a level without samples keeps its
    /// measured mean).
    fn draw(&self, rng: &mut ChaCha8Rng) -> (Vec<(f64, f64)>, Vec<f64>) {
        let (c0, c1) = self.line;
        let mut pts = Vec::with_capacity(self.samples.len());
        let mut sums = vec![(0.0, 0usize); self.levels.len()];
        for (j, m) in &self.samples {
            let y = c0 + c1 * m + self.line_resid[rng.gen_range(0..self.line_resid.len())];
            pts.push((*m, y));
            sums[*j].0 += y;
            sums[*j].1 += 1;
        }
        let targets: Vec<f64> = sums
            .iter()
            .zip(self.levels)
            .map(|(&(s, k), l)| if k > 0 { s / k as f64 } else { l.mean_load_n })
            .collect();
        (pts, targets)
    }
}

/// The resampled parameters of step 4, per knot: A, B, D, E of every
/// resample, and how many targets were clamped.
struct KnotDraws {
    params: Vec<[Vec<f64>; 4]>,
    clamped: Vec<usize>,
}

impl KnotDraws {
    /// Solves every knot on the resampled predictor `pred` at the resampled
    /// `targets` (a knot without one keeps its target).
    fn add(
        &mut self,
        pred: &ReferencePredictor,
        set: &CoefficientSet,
        inverse: &Inverse,
        targets: &[f64],
    ) {
        for (j, k) in inverse.knots.iter().enumerate() {
            let t = targets.get(j).copied().unwrap_or(k.target_n);
            let (lo, hi) = pred.reachable_load_n();
            let tc = t.clamp(lo, hi);
            if tc != t {
                self.clamped[j] += 1;
            }
            if let Ok(x) = pred.parameters_for_load(tc) {
                for (q, f) in set.max_load.factors().iter().enumerate().take(4) {
                    self.params[j][q].push(f.coding.decode(x[q]));
                }
            }
        }
    }

    /// The intervals per knot.
    fn intervals(self, inverse: &Inverse) -> Vec<ParameterIntervals> {
        inverse
            .knots
            .iter()
            .zip(self.params)
            .zip(self.clamped)
            .map(|((k, ps), cl)| {
                let [a, b, d, e] = ps;
                ParameterIntervals {
                    moisture_content_pct: k.moisture_pct,
                    params: [
                        interval(k.params[0], a),
                        interval(k.params[1], b),
                        interval(k.params[2], d),
                        interval(k.params[3], e),
                    ],
                    clamped: cl,
                }
            })
            .collect()
    }
}

#[allow(clippy::too_many_arguments)]
fn resample(
    seed: u64,
    measured: &MeasuredSet,
    levels: &[MoistureLevel],
    bbd: &BoxBehnken,
    inverse: &Inverse,
    validation: &[ValidationRow],
    moisture_line: (f64, f64),
) -> BootstrapSummary {
    let model = &bbd.y2_full;
    let terms: Vec<_> = model.coefficients.iter().map(|c| c.term).collect();
    let n = model.observed.len();
    let (pool, n_centre, n_val) = packing_pool(model, validation);
    let (op, resid) = fit_operator(model, &terms);
    let meas = Measurement::new(measured, levels, moisture_line);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xB007_5742_0000_0018);
    let nk = inverse.knots.len();
    let mut draws = KnotDraws {
        params: (0..nk).map(|_| Default::default()).collect(),
        clamped: vec![0usize; nk],
    };
    let (mut c0s, mut c1s) = (Vec::new(), Vec::new());
    let mut refused = 0;
    let mut set = inverse.set.clone();
    for _ in 0..BOOTSTRAP_RESAMPLES {
        let delta = if pool.is_empty() {
            0.0
        } else {
            pool[rng.gen_range(0..pool.len())]
        };
        let ystar = DVector::from_iterator(
            n,
            model
                .fitted
                .iter()
                .map(|f| f + resid[rng.gen_range(0..n)] + delta),
        );
        let beta = &op * ystar;
        let (pts, targets) = meas.draw(&mut rng);
        if pts.len() >= 3 {
            let (a, b) = line(&pts);
            c0s.push(a);
            c1s.push(b);
        }
        let tc: Vec<TermCoefficient> = terms
            .iter()
            .zip(beta.iter())
            .map(|(t, v)| TermCoefficient {
                term: *t,
                value: *v,
            })
            .collect();
        let Ok(q) = CodedQuadratic::new(set.max_load.factors(), &tc) else {
            refused += 1;
            continue;
        };
        set.max_load = q;
        let Ok(pred) = ReferencePredictor::new(&set) else {
            refused += 1;
            continue;
        };
        draws.add(&pred, &set, inverse, &targets);
    }
    BootstrapSummary {
        resamples: BOOTSTRAP_RESAMPLES,
        refused,
        level: BOOTSTRAP_LEVEL,
        extra_dem_runs: 0,
        centre_point_deviations: n_centre,
        validation_replicate_deviations: n_val,
        measured_samples: measured.samples.len(),
        per_moisture: draws.intervals(inverse),
        moisture_intercept_n: interval(moisture_line.0, c0s),
        moisture_slope_n_per_pct: interval(moisture_line.1, c1s),
    }
}

#[cfg(test)]
mod tests {
    use super::{deviations, line, quantile};

    #[test]
    fn quantiles_deviations_and_the_line_are_the_textbook_ones() {
        let v: Vec<f64> = (0..=100).map(f64::from).collect();
        assert_eq!(quantile(&v, 0.025), 2.5);
        assert_eq!(quantile(&v, 0.975), 97.5);
        let mut d = Vec::new();
        deviations(&[1.0, 3.0], &mut d);
        assert_eq!(d, vec![-(2.0f64.sqrt()), 2.0f64.sqrt()]);
        let (c0, c1) = line(&[(0.0, 1.0), (1.0, 3.0), (2.0, 5.0)]);
        assert!((c0 - 1.0).abs() < 1e-12 && (c1 - 2.0).abs() < 1e-12);
    }
}
