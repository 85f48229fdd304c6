//! Paths of steepest ascent (or descent) from a first-order model.
//!
//! Textbook path (Montgomery §11.2): with first-order coded coefficients
//! `b_i`, pick a base factor `j` (by default the one with the largest
//! `|b_j|`) and its coded step `Δx_j`; every factor then moves
//! `Δx_i = (b_i / |b_j|) Δx_j` per step (descent: the opposite sign), so the
//! path follows the gradient. Point `k` of the path is `x_k = x_0 + k Δx`
//! from the start `x_0` (the design centre by default).
//!
//! Chosen-step path (the paper's Table 6): a start point and a step per
//! factor, both in actual units; point `k` is `a_k = a_0 + k Δa`.
//!
//! Both paths are returned in coded and actual units.
//!
//! Step toward a target ([`step_to_target`]): along the textbook direction
//! `u_i = b_i / |b_j|` a base step `s` moves the first-order model's
//! prediction by
//!
//! ```text
//! Δŷ = Σ_i b_i Δx_i = ± s Σ_i b_i² / |b_j| = ± s G,      G = |b|² / |b_j|
//! ```
//!
//! per step. For a path that starts at a response `y_0` (measured or
//! simulated there) and whose model prediction, shifted through `y_0`,
//! reaches the target `y_T` in `n` steps:
//!
//! ```text
//! s = |y_T - y_0| / (n G),     ascent if y_T > y_0, descent otherwise
//! ```
//!
//! capped at `s_max` coded units (a nearly flat model would otherwise ask
//! for an unbounded step). The prediction along the path is then
//! `ŷ_k = y_0 ± k s G`.

use fertibond_predictor::FactorCoding;

use super::DesignError;

/// A path in coded and actual units; point 0 is the start.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Coded settings per point.
    pub coded: Vec<Vec<f64>>,
    /// Actual settings per point.
    pub actual: Vec<Vec<f64>>,
    /// The coded step per factor.
    pub step_coded: Vec<f64>,
    /// The actual step per factor.
    pub step_actual: Vec<f64>,
}

fn check_steps(steps: usize) -> Result<(), DesignError> {
    if steps > super::MAX_PATH_STEPS {
        return Err(DesignError::Mismatch(format!(
            "{steps} steps: at most {}",
            super::MAX_PATH_STEPS
        )));
    }
    Ok(())
}

/// The path `x_k = x_0 + k Δx`, refused where a step or a point (coded or
/// actual) is not finite. Point 0 is the start itself (`0 · Δx` is not
/// evaluated, so the start stays exact).
fn build(
    codings: &[FactorCoding],
    start_coded: &[f64],
    step_coded: Vec<f64>,
    steps: usize,
) -> Result<Path, DesignError> {
    let coded: Vec<Vec<f64>> = (0..=steps)
        .map(|k| {
            start_coded
                .iter()
                .zip(&step_coded)
                .map(|(s, d)| if k == 0 { *s } else { s + k as f64 * d })
                .collect()
        })
        .collect();
    let actual: Vec<Vec<f64>> = coded
        .iter()
        .map(|p| p.iter().zip(codings).map(|(x, c)| c.decode(*x)).collect())
        .collect();
    let step_actual: Vec<f64> = step_coded
        .iter()
        .zip(codings)
        .map(|(d, c)| d * c.half_range)
        .collect();
    for (i, (d, a)) in step_coded.iter().zip(&step_actual).enumerate() {
        if !(d.is_finite() && a.is_finite()) {
            return Err(DesignError::PathNotFinite {
                factor: i + 1,
                step: 1,
                coded: *d,
                actual: *a,
            });
        }
    }
    for (k, (c, a)) in coded.iter().zip(&actual).enumerate() {
        for (i, (c, a)) in c.iter().zip(a).enumerate() {
            if !(c.is_finite() && a.is_finite()) {
                return Err(DesignError::PathNotFinite {
                    factor: i + 1,
                    step: k,
                    coded: *c,
                    actual: *a,
                });
            }
        }
    }
    Ok(Path {
        coded,
        actual,
        step_coded,
        step_actual,
    })
}

/// The textbook path: `coefficients` are the first-order coded coefficients
/// (one per factor, in the order of `codings`); `base` the base factor (None:
/// largest |coefficient|); `base_step` its coded step (> 0); `start` the
/// coded start (None: the centre); `ascent` false for descent.
pub fn textbook(
    coefficients: &[f64],
    codings: &[FactorCoding],
    base: Option<usize>,
    base_step: f64,
    start: Option<&[f64]>,
    steps: usize,
    ascent: bool,
) -> Result<Path, DesignError> {
    check_steps(steps)?;
    let k = coefficients.len();
    if k == 0 || codings.len() != k {
        return Err(DesignError::Mismatch(format!(
            "{k} coefficients for {} factor codings",
            codings.len()
        )));
    }
    if coefficients.iter().any(|b| !b.is_finite()) {
        return Err(DesignError::Mismatch("a coefficient is not finite".into()));
    }
    if !(base_step.is_finite() && base_step > 0.0) {
        return Err(DesignError::Mismatch(format!(
            "base step {base_step} must be finite and > 0"
        )));
    }
    let bj = base_coefficient(coefficients, base)?;
    let sign = if ascent { 1.0 } else { -1.0 };
    let step: Vec<f64> = coefficients
        .iter()
        .map(|b| sign * b / bj * base_step)
        .collect();
    let zero = vec![0.0; k];
    let start = start.unwrap_or(&zero);
    if start.len() != k || start.iter().any(|v| !v.is_finite()) {
        return Err(DesignError::Mismatch(
            "start point must hold one finite value per factor".into(),
        ));
    }
    build(codings, start, step, steps)
}

/// The base step of a path that the first-order model predicts reaches the
/// target in a given number of steps (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetStep {
    /// The base factor's coded step `s` (>= 0; 0 when `y_0` is the target).
    pub base_step: f64,
    /// Ascent (`y_T > y_0`) or descent.
    pub ascent: bool,
    /// `G = |b|² / |b_j|`: the model's change of response per coded unit of
    /// base step along the path.
    pub gain_per_unit: f64,
    /// Whether `s` was capped at `s_max` (then the predicted path needs more
    /// than `n` steps).
    pub capped: bool,
}

impl TargetStep {
    /// The model's prediction at step `k`, shifted through `y_0`.
    pub fn predicted(&self, y0: f64, k: usize) -> f64 {
        let sign = if self.ascent { 1.0 } else { -1.0 };
        y0 + sign * k as f64 * self.base_step * self.gain_per_unit
    }
}

/// The step rule toward a target: `coefficients` the first-order coded
/// coefficients (zero for factors held at their centre), `base` the base
/// factor (None: largest |coefficient|), `y0` the response at the start,
/// `target` the target response, `n` the number of steps in which the
/// model's path should reach it, `max_base_step` the cap `s_max` (coded).
pub fn step_to_target(
    coefficients: &[f64],
    base: Option<usize>,
    y0: f64,
    target: f64,
    n: usize,
    max_base_step: f64,
) -> Result<TargetStep, DesignError> {
    if coefficients.is_empty() || coefficients.iter().any(|b| !b.is_finite()) {
        return Err(DesignError::Mismatch(
            "the coefficients must be finite, at least one".into(),
        ));
    }
    if !(y0.is_finite() && target.is_finite()) {
        return Err(DesignError::Mismatch(format!(
            "start response {y0} and target {target} must be finite"
        )));
    }
    if n == 0 {
        return Err(DesignError::Mismatch(
            "the number of steps to the target must be at least 1".into(),
        ));
    }
    if !(max_base_step.is_finite() && max_base_step > 0.0) {
        return Err(DesignError::Mismatch(format!(
            "the largest base step {max_base_step} must be finite and > 0"
        )));
    }
    let bj = base_coefficient(coefficients, base)?;
    let gain: f64 = coefficients.iter().map(|b| b * b).sum::<f64>() / bj;
    let gap = target - y0;
    let want = gap.abs() / (n as f64 * gain);
    Ok(TargetStep {
        base_step: want.min(max_base_step),
        ascent: gap > 0.0,
        gain_per_unit: gain,
        capped: want > max_base_step,
    })
}

/// The chosen-step path: `start` and `step` in actual units, one value per
/// factor.
pub fn chosen_steps(
    start: &[f64],
    step: &[f64],
    codings: &[FactorCoding],
    steps: usize,
) -> Result<Path, DesignError> {
    check_steps(steps)?;
    let k = codings.len();
    if start.len() != k || step.len() != k {
        return Err(DesignError::Mismatch(format!(
            "start ({}) and step ({}) must hold one value per factor ({k})",
            start.len(),
            step.len()
        )));
    }
    if start.iter().chain(step).any(|v| !v.is_finite()) {
        return Err(DesignError::Mismatch(
            "start and step must be finite".into(),
        ));
    }
    if step.iter().all(|d| *d == 0.0) {
        return Err(DesignError::Mismatch(
            "every step is 0: the path would repeat its start".into(),
        ));
    }
    let s: Vec<f64> = start.iter().zip(codings).map(|(a, c)| c.code(*a)).collect();
    let d: Vec<f64> = step
        .iter()
        .zip(codings)
        .map(|(a, c)| a / c.half_range)
        .collect();
    build(codings, &s, d, steps)
}

/// |b| of a path's base factor: `base` when given (checked against the
/// number of coefficients), else the factor with the largest |b|; it must
/// not be 0.
fn base_coefficient(coefficients: &[f64], base: Option<usize>) -> Result<f64, DesignError> {
    let k = coefficients.len();
    let j = match base {
        Some(j) if j < k => j,
        Some(j) => {
            return Err(DesignError::Mismatch(format!(
                "base factor {j} out of range (0..{k})"
            )))
        }
        None => (0..k)
            .max_by(|&a, &b| coefficients[a].abs().total_cmp(&coefficients[b].abs()))
            .unwrap_or(0),
    };
    let bj = coefficients[j].abs();
    if bj == 0.0 {
        return Err(DesignError::Mismatch(
            "the base factor's coefficient is 0: no direction".into(),
        ));
    }
    Ok(bj)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textbook_path_follows_the_gradient() {
        let c = [
            FactorCoding::from_range(0.0, 2.0).unwrap(),
            FactorCoding::from_range(10.0, 20.0).unwrap(),
        ];
        let p = textbook(&[2.0, -1.0], &c, None, 1.0, None, 3, true).unwrap();
        assert_eq!(p.step_coded, vec![1.0, -0.5]);
        assert_eq!(p.coded[3], vec![3.0, -1.5]);
        assert_eq!(p.actual[1], vec![2.0, 12.5]);
        let d = textbook(&[2.0, -1.0], &c, Some(1), 0.5, None, 1, false).unwrap();
        assert_eq!(d.step_coded, vec![-1.0, 0.5]);
    }

    #[test]
    fn paths_that_overflow_or_stand_still_are_refused() {
        let c = [
            FactorCoding::from_range(1.0, 2.0).unwrap(),
            FactorCoding::from_range(1.0, 2.0).unwrap(),
        ];
        // 1e308 / half_range 0.5 overflows the coded step.
        let e = chosen_steps(&[1.0, 1.0], &[1e308, 1.0], &c, 3).unwrap_err();
        assert!(
            matches!(e, DesignError::PathNotFinite { factor: 1, .. }),
            "{e}"
        );
        // A finite step whose later points overflow.
        let e = chosen_steps(&[1.0, 1.0], &[1e307, 1.0], &c, 10).unwrap_err();
        assert!(
            matches!(e, DesignError::PathNotFinite { step: 9, .. }),
            "{e}"
        );
        let e = textbook(&[2.0, -1.0], &c, None, 1e308, None, 3, true).unwrap_err();
        assert!(matches!(e, DesignError::PathNotFinite { .. }), "{e}");
        assert!(chosen_steps(&[1.0, 1.0], &[0.0, 0.0], &c, 3).is_err());
        // The start row is the start itself.
        let p = chosen_steps(&[1.0, 1.0], &[1e300, 1.0], &c, 0).unwrap();
        assert_eq!(p.actual[0], vec![1.0, 1.0]);
        assert_eq!(p.coded[0], vec![-1.0, -1.0]);
    }

    #[test]
    fn step_to_target_reaches_the_target_in_n_steps() {
        // b = (3, -4): G = 25/4 per coded unit of the base factor (|b_j| = 4).
        let b = [3.0, -4.0];
        let t = step_to_target(&b, None, 10.0, 30.0, 4, 1.0).unwrap();
        assert!(t.ascent && !t.capped);
        assert!((t.gain_per_unit - 6.25).abs() < 1e-12);
        assert!((t.base_step - 20.0 / (4.0 * 6.25)).abs() < 1e-12);
        assert!((t.predicted(10.0, 4) - 30.0).abs() < 1e-12);
        // The path built from it: the model's change over 4 steps is the gap.
        let c = [
            FactorCoding::from_range(0.0, 2.0).unwrap(),
            FactorCoding::from_range(10.0, 20.0).unwrap(),
        ];
        let p = textbook(&b, &c, None, t.base_step, None, 4, t.ascent).unwrap();
        let dy: f64 = p.coded[4].iter().zip(&b).map(|(x, b)| x * b).sum();
        assert!((dy - 20.0).abs() < 1e-12, "{dy}");
        // Descent when the start overshoots; the cap applies.
        let d = step_to_target(&b, None, 30.0, 10.0, 2, 0.5).unwrap();
        assert!(!d.ascent && d.capped);
        assert_eq!(d.base_step, 0.5);
        assert!((d.predicted(30.0, 1) - (30.0 - 0.5 * 6.25)).abs() < 1e-12);
        // Start at the target: no step.
        assert_eq!(
            step_to_target(&b, None, 5.0, 5.0, 3, 1.0)
                .unwrap()
                .base_step,
            0.0
        );
        assert!(step_to_target(&[0.0, 0.0], None, 0.0, 1.0, 3, 1.0).is_err());
        assert!(step_to_target(&b, None, 0.0, f64::NAN, 3, 1.0).is_err());
        assert!(step_to_target(&b, None, 0.0, 1.0, 0, 1.0).is_err());
    }
}
