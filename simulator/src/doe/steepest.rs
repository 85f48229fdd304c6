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

fn build(
    codings: &[FactorCoding],
    start_coded: &[f64],
    step_coded: Vec<f64>,
    steps: usize,
) -> Path {
    let coded: Vec<Vec<f64>> = (0..=steps)
        .map(|k| {
            start_coded
                .iter()
                .zip(&step_coded)
                .map(|(s, d)| s + k as f64 * d)
                .collect()
        })
        .collect();
    let actual = coded
        .iter()
        .map(|p| p.iter().zip(codings).map(|(x, c)| c.decode(*x)).collect())
        .collect();
    let step_actual = step_coded
        .iter()
        .zip(codings)
        .map(|(d, c)| d * c.half_range)
        .collect();
    Path {
        coded,
        actual,
        step_coded,
        step_actual,
    }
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
    Ok(build(codings, start, step, steps))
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
    let s: Vec<f64> = start.iter().zip(codings).map(|(a, c)| c.code(*a)).collect();
    let d: Vec<f64> = step
        .iter()
        .zip(codings)
        .map(|(a, c)| a / c.half_range)
        .collect();
    Ok(build(codings, &s, d, steps))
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
}
