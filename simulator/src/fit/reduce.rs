//! Backward elimination to a reduced model by p value.
//!
//! Rule: fit; among the non-intercept terms whose p value exceeds
//! `alpha_out` (and, with `hierarchy`, that no remaining higher-order term
//! contains: `A` stays while `A*B` or `A^2` does), drop the one with the
//! largest p (a tie goes to the later term in canonical order); refit; stop
//! when no term qualifies. This is Design-Expert's "backward" selection with
//! "alpha out"; the hierarchy option keeps the model hierarchical.

use serde::Serialize;

use super::error::FitError;
use super::model::{FitSettings, FittedModel};
use super::table::RunData;
use super::terms::is_parent;

/// A term dropped by [`reduce`], with its p value when it was dropped.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Removed {
    /// The term's name.
    pub term: String,
    /// Its p value in the model it was dropped from.
    pub p: f64,
}

/// Backward elimination: returns the reduced model and the dropped terms in
/// the order they were dropped. `alpha_out` must lie in (0, 1).
pub fn reduce(
    settings: &FitSettings,
    data: &RunData,
    alpha_out: f64,
    hierarchy: bool,
) -> Result<(FittedModel, Vec<Removed>), FitError> {
    if !(alpha_out > 0.0 && alpha_out < 1.0) {
        return Err(FitError::InvalidSetting(format!(
            "alpha out {alpha_out} must lie in (0, 1)"
        )));
    }
    let mut model = settings.fit(data)?;
    let mut removed = Vec::new();
    loop {
        let terms = model.terms();
        let mut worst: Option<(usize, f64)> = None;
        for (j, c) in model.coefficients.iter().enumerate() {
            if c.term == fertibond_predictor::Term::Intercept {
                continue;
            }
            let Some(p) = c.p else { continue };
            if p <= alpha_out {
                continue;
            }
            if hierarchy && terms.iter().any(|&o| is_parent(c.term, o)) {
                continue;
            }
            if worst.is_none_or(|(_, wp)| p >= wp) {
                worst = Some((j, p));
            }
        }
        let Some((j, p)) = worst else { break };
        removed.push(Removed {
            term: model.coefficients[j].name.clone(),
            p,
        });
        let mut keep = terms;
        keep.remove(j);
        model = settings.fit_with_terms(data, keep)?;
    }
    Ok((model, removed))
}
