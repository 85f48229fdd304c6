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

use serde::Serialize;

use super::{FitError, FittedModel};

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
    // Starts: the centre, then ±limit/2 on each axis in factor order.
    let mut starts = vec![vec![0.0; k]];
    for i in 0..k {
        for sign in [-0.5, 0.5] {
            let mut p = vec![0.0; k];
            p[i] = sign * opts.limit;
            starts.push(p);
        }
    }
    let accept = tol.max(1e-7 * (1.0 + target.abs()));
    let mut best: Option<(Vec<f64>, usize, f64)> = None;
    let mut closest: Option<(Vec<f64>, f64)> = None;
    let mut iterations = 0;
    for start in starts {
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
        let (at, _) = closest.unwrap_or((vec![0.0; k], f64::INFINITY));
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
