//! The target solver: factor settings inside the design box at which the
//! fitted model predicts a target response.
//!
//! A target level set usually holds infinitely many points. The rule used
//! here picks one deterministically: the point of the level set
//! `ŷ(x) = target` inside the box `|x_i| <= limit` (coded units) that is
//! closest to the design centre (Euclidean norm in coded units), i.e. the
//! smallest coded departure from the centre of the design that reaches the
//! target. It solves
//!
//! ```text
//! min ‖x‖²  subject to  ŷ(x) = target,  −limit <= x_i <= limit
//! ```
//!
//! by a damped minimum-norm Newton iteration from the centre: at `x_k` the
//! constraint is linearised, `g·z = target − ŷ(x_k) + g·x_k` with
//! `g = ∇ŷ(x_k)`, and `z` is the least-norm point of that hyperplane in the
//! box, `z_i = clip(λ g_i, −limit, limit)` with `λ` found by bisection. The
//! step `x_{k+1} = x_k + ω (z − x_k)` halves `ω` until `|ŷ − target|` does
//! not grow. A fixed point is a KKT point of the problem. The iteration is
//! local: on a strongly curved surface another, farther branch of the level
//! set may be closer; the answer is deterministic and always satisfies the
//! target to `tolerance`, or the solver reports the closest value it found.
//!
//! When no start reaches the target, the closest value reported is the
//! model's extreme over the box on the target's side ([`box_extremes`]):
//! the maximum for a target above the surface, the minimum below it. The
//! Newton iteration cannot be trusted for this: its step acceptance asks
//! for a decrease of `|ŷ − target|` relative to `|target − ŷ|`, which for a
//! far target exceeds the surface's whole range, so it stalls wherever it
//! happens to be. The extremes are found exactly instead: a quadratic
//! model's extreme over a box lies on some face (each coordinate at `−limit`,
//! `+limit` or free) at the stationary point of the model restricted to that
//! face, and there are `3^k` faces.

use fertibond_predictor::Term;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::error::FitError;
use super::model::FittedModel;

/// Up to this many factors [`box_extremes`] enumerates the box's `3^k` faces
/// (59 049 for 10); above it, a local ascent from several starts is used.
pub const EXACT_EXTREMES_MAX_FACTORS: usize = 10;

/// The model's minimum and maximum over the coded box `|x_i| <= limit`:
/// `((x_min, ŷ_min), (x_max, ŷ_max))`. Exact for up to
/// [`EXACT_EXTREMES_MAX_FACTORS`] factors (see the module docs); for more, a
/// local search that may miss a farther extreme.
pub fn box_extremes(model: &FittedModel, limit: f64) -> ((Vec<f64>, f64), (Vec<f64>, f64)) {
    let k = model.factors.len();
    // ŷ = c0 + b·x + xᵀ Q x with Q symmetric.
    let mut b = vec![0.0; k];
    let mut q = DMatrix::<f64>::zeros(k, k);
    for c in &model.coefficients {
        match c.term {
            Term::Intercept => {}
            Term::Linear(i) => b[i as usize] += c.estimate,
            Term::Interaction(i, j) => {
                q[(i as usize, j as usize)] += 0.5 * c.estimate;
                q[(j as usize, i as usize)] += 0.5 * c.estimate;
            }
            Term::Square(i) => q[(i as usize, i as usize)] += c.estimate,
        }
    }
    let mut lo = (vec![0.0; k], model.predict_coded(&vec![0.0; k]));
    let mut hi = lo.clone();
    let mut consider = |x: Vec<f64>| {
        let y = model.predict_coded(&x);
        if !y.is_finite() {
            return;
        }
        if y < lo.1 {
            lo = (x.clone(), y);
        }
        if y > hi.1 {
            hi = (x, y);
        }
    };
    if q.iter().all(|v| *v == 0.0) {
        // First order: each coordinate at the bound its coefficient points to.
        consider(b.iter().map(|v| -limit * sign_or_zero(*v)).collect());
        consider(b.iter().map(|v| limit * sign_or_zero(*v)).collect());
    } else if k <= EXACT_EXTREMES_MAX_FACTORS {
        let faces = 3usize.pow(k as u32);
        for face in 0..faces {
            // Per coordinate: 0 free, 1 at −limit, 2 at +limit.
            let mut x = vec![0.0; k];
            let mut free = Vec::new();
            let mut f = face;
            for (i, xi) in x.iter_mut().enumerate() {
                match f % 3 {
                    0 => free.push(i),
                    1 => *xi = -limit,
                    _ => *xi = limit,
                }
                f /= 3;
            }
            if !free.is_empty() {
                // Stationary on the face: 2 Q_FF x_F = −(b_F + 2 Q_FC x_C).
                let n = free.len();
                let a = DMatrix::from_fn(n, n, |r, c| 2.0 * q[(free[r], free[c])]);
                let rhs = DVector::from_fn(n, |r, _| {
                    let i = free[r];
                    -(b[i] + 2.0 * (0..k).map(|j| q[(i, j)] * x[j]).sum::<f64>())
                });
                // A singular face holds its extremes on its boundary, which
                // other faces cover.
                let Some(sol) = a.lu().solve(&rhs) else {
                    continue;
                };
                if sol
                    .iter()
                    .any(|v| !v.is_finite() || v.abs() > limit * (1.0 + 1e-12))
                {
                    continue;
                }
                for (r, &i) in free.iter().enumerate() {
                    x[i] = sol[r].clamp(-limit, limit);
                }
            }
            consider(x);
        }
    } else {
        // Many factors: ascend (descend) toward a value beyond the surface's
        // range, which keeps the iteration's step acceptance well scaled.
        let bound: f64 = model
            .coefficients
            .iter()
            .map(|c| c.estimate.abs() * limit.max(limit * limit).max(1.0))
            .sum::<f64>()
            + 1.0;
        let opts = TargetOptions {
            limit,
            ..TargetOptions::default()
        };
        for start in starts(k, limit) {
            for goal in [-bound, bound] {
                let (x, _) = iterate(model, goal, start.clone(), &opts, 0.0);
                consider(x);
            }
        }
    }
    (lo, hi)
}

fn sign_or_zero(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The solver's starts: the centre, then ±limit/2 on each axis in factor
/// order.
fn starts(k: usize, limit: f64) -> Vec<Vec<f64>> {
    let mut starts = vec![vec![0.0; k]];
    for i in 0..k {
        for sign in [-0.5, 0.5] {
            let mut p = vec![0.0; k];
            p[i] = sign * limit;
            starts.push(p);
        }
    }
    starts
}

/// The solver's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetOptions {
    /// Box half-width in coded units (default: 1, the design's ±1 range).
    pub limit: f64,
    /// Absolute tolerance on `|ŷ − target|`, in the response's unit; 0 (the
    /// default) means `1e-9 (1 + |target|)`.
    pub tolerance: f64,
    /// Iteration cap (default 200).
    pub max_iterations: usize,
}

impl Default for TargetOptions {
    fn default() -> Self {
        Self {
            limit: 1.0,
            tolerance: 0.0,
            max_iterations: 200,
        }
    }
}

/// A solution of the target problem.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetSolution {
    /// The factor settings, coded units.
    pub coded: Vec<f64>,
    /// The factor settings, actual units.
    pub actual: Vec<f64>,
    /// The model's prediction there.
    pub predicted: f64,
    /// The coded distance from the design centre.
    pub distance: f64,
    /// Iterations used, summed over all starts.
    pub iterations: usize,
}

fn min_norm_in_box(g: &[f64], s: f64, limit: f64) -> Vec<f64> {
    let phi = |l: f64| -> f64 { g.iter().map(|gi| gi * (l * gi).clamp(-limit, limit)).sum() };
    let reach: f64 = g.iter().map(|gi| gi.abs() * limit).sum();
    if s >= reach {
        return g
            .iter()
            .map(|gi| limit * gi.signum() * (gi.abs() > 0.0) as u8 as f64)
            .collect();
    }
    if s <= -reach {
        return g
            .iter()
            .map(|gi| -limit * gi.signum() * (gi.abs() > 0.0) as u8 as f64)
            .collect();
    }
    let gmin = g
        .iter()
        .filter(|v| v.abs() > 0.0)
        .map(|v| v.abs())
        .fold(f64::INFINITY, f64::min);
    let mut hi = 2.0 * limit / gmin.max(f64::MIN_POSITIVE);
    let mut lo = -hi;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if phi(mid) < s {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let l = 0.5 * (lo + hi);
    g.iter().map(|gi| (l * gi).clamp(-limit, limit)).collect()
}

/// One damped minimum-norm Newton run from `start`; returns the end point
/// and the iterations used.
fn iterate(
    model: &FittedModel,
    target: f64,
    start: Vec<f64>,
    opts: &TargetOptions,
    tol: f64,
) -> (Vec<f64>, usize) {
    let mut x = start;
    let mut res = target - model.predict_coded(&x);
    let mut it = 0;
    while it < opts.max_iterations {
        it += 1;
        let mut g = model.gradient_coded(&x);
        if g.iter().all(|v| *v == 0.0) {
            // A stationary start: nudge deterministically off it.
            x.iter_mut().for_each(|v| *v += 1e-3 * opts.limit);
            g = model.gradient_coded(&x);
            if g.iter().all(|v| *v == 0.0) {
                break;
            }
            res = target - model.predict_coded(&x);
        }
        let s = res + g.iter().zip(&x).map(|(a, b)| a * b).sum::<f64>();
        let z = min_norm_in_box(&g, s, opts.limit);
        let mut w = 1.0;
        let mut moved = false;
        for _ in 0..40 {
            let xn: Vec<f64> = x.iter().zip(&z).map(|(a, b)| a + w * (b - a)).collect();
            let rn = target - model.predict_coded(&xn);
            if rn.abs() <= res.abs() * (1.0 - 1e-4 * w) || rn.abs() <= tol {
                let step: f64 = xn
                    .iter()
                    .zip(&x)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt();
                x = xn;
                res = rn;
                moved = step > 1e-13;
                break;
            }
            w *= 0.5;
        }
        if !moved {
            // Converged on the level set, or no descent possible.
            break;
        }
    }
    (x, it)
}

/// Finds the setting closest to the design centre, inside the box, at which
/// `model` predicts `target` (see the module docs for the rule).
pub fn solve_target(
    model: &FittedModel,
    target: f64,
    opts: &TargetOptions,
) -> Result<TargetSolution, FitError> {
    if !target.is_finite() {
        return Err(FitError::InvalidSetting(format!(
            "target {target} is not finite"
        )));
    }
    if !(opts.limit.is_finite() && opts.limit > 0.0) {
        return Err(FitError::InvalidSetting(format!(
            "box half-width {} must be finite and > 0",
            opts.limit
        )));
    }
    let tol = if opts.tolerance > 0.0 {
        opts.tolerance
    } else {
        1e-9 * (1.0 + target.abs())
    };
    let k = model.factors.len();
    let accept = tol.max(1e-7 * (1.0 + target.abs()));
    let mut best: Option<(Vec<f64>, usize, f64)> = None;
    let mut closest: Option<(Vec<f64>, f64)> = None;
    let mut iterations = 0;
    for start in starts(k, opts.limit) {
        let (x, it) = iterate(model, target, start, opts, tol);
        iterations += it;
        let miss = (model.predict_coded(&x) - target).abs();
        if closest.as_ref().is_none_or(|(_, m)| miss < *m) {
            closest = Some((x.clone(), miss));
        }
        if miss <= accept {
            let d = x.iter().map(|v| v * v).sum::<f64>().sqrt();
            // Strictly nearer wins, so the earliest start wins ties.
            if best.as_ref().is_none_or(|(_, _, bd)| d < *bd - 1e-12) {
                best = Some((x, it, d));
            }
        }
    }
    let Some((x, _, _)) = best else {
        let (lo, hi) = box_extremes(model, opts.limit);
        let (at, _) = if target > hi.1 {
            hi
        } else if target < lo.1 {
            lo
        } else {
            // Inside the surface's range, but no start reached it: the
            // nearest value the iteration found.
            closest.unwrap_or((vec![0.0; k], f64::INFINITY))
        };
        return Err(FitError::TargetUnreachable {
            target,
            closest: model.predict_coded(&at),
            at,
        });
    };
    let it = iterations;
    let predicted = model.predict_coded(&x);
    let actual = x
        .iter()
        .zip(&model.factors)
        .map(|(c, f)| f.coding.decode(*c))
        .collect();
    let distance = x.iter().map(|v| v * v).sum::<f64>().sqrt();
    Ok(TargetSolution {
        coded: x,
        actual,
        predicted,
        distance,
        iterations: it,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::{FitSettings, ModelKind, RunData};

    /// A quadratic model fitted exactly to `f` on a 3² grid plus the centre.
    fn model_of(f: impl Fn(f64, f64) -> f64) -> FittedModel {
        let mut xs = Vec::new();
        for a in [-1.0, 0.0, 1.0] {
            for b in [-1.0, 0.0, 1.0] {
                xs.push(vec![a, b]);
            }
        }
        xs.push(vec![0.0, 0.0]);
        let ys = xs.iter().map(|x| f(x[0], x[1])).collect();
        let d = RunData::from_rows(&["A", "B"], "Y", xs, ys).unwrap();
        FitSettings::new(ModelKind::Quadratic).fit(&d).unwrap()
    }

    /// The model's min and max on a fine grid over the unit box.
    fn grid_extremes(m: &FittedModel) -> (f64, f64) {
        let n = 400;
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for i in 0..=n {
            for j in 0..=n {
                let x = [
                    -1.0 + 2.0 * i as f64 / n as f64,
                    -1.0 + 2.0 * j as f64 / n as f64,
                ];
                let y = m.predict_coded(&x);
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
        (lo, hi)
    }

    fn closest(m: &FittedModel, target: f64) -> (f64, Vec<f64>) {
        match solve_target(m, target, &TargetOptions::default()) {
            Err(FitError::TargetUnreachable { closest, at, .. }) => (closest, at),
            other => panic!("{target}: {other:?}"),
        }
    }

    #[test]
    fn far_targets_report_the_extreme_on_their_side() {
        // A saddle-ish surface with its max at a vertex, and a cap with its
        // max inside the box.
        let saddle = model_of(|a, b| 80.0 + 6.0 * a - 4.0 * b + 0.5 * a * a - 3.0 * a * b);
        let cap = model_of(|a, b| 5.0 - (a - 0.3).powi(2) - 2.0 * (b + 0.2).powi(2));
        for m in [&saddle, &cap] {
            let (lo, hi) = grid_extremes(m);
            for target in [1e3, 3e5, 1e6, 1e20, 1e300, f64::MAX] {
                let (c, at) = closest(m, target);
                assert!(
                    c >= hi - 1e-9 && c <= hi + 1e-3,
                    "{target}: {c} vs max {hi}"
                );
                assert!(at.iter().all(|v| v.abs() <= 1.0), "{at:?}");
                let (c, _) = closest(m, -target);
                assert!(
                    c <= lo + 1e-9 && c >= lo - 1e-3,
                    "{}: {c} vs min {lo}",
                    -target
                );
            }
        }
        let (c, at) = closest(&cap, 1e300);
        assert!(
            (c - 5.0).abs() < 1e-9 && (at[0] - 0.3).abs() < 1e-9,
            "{c} {at:?}"
        );
        assert!((at[1] + 0.2).abs() < 1e-9, "{at:?}");
        let (c, at) = closest(&saddle, 1e6);
        assert_eq!(at, vec![1.0, -1.0]);
        assert!((c - (80.0 + 6.0 + 4.0 + 0.5 + 3.0)).abs() < 1e-9, "{c}");
    }

    #[test]
    fn huge_targets_are_printed_in_scientific_notation() {
        let m = model_of(|a, b| 80.0 + 6.0 * a - 4.0 * b);
        let e = solve_target(&m, 1e300, &TargetOptions::default()).unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with("target 1e300 is not reached"), "{text}");
        assert!(text.contains("at coded [1.0, -1.0]"), "{text}");
        assert!(!text.contains("1000000000000"), "{text}");
    }
}
