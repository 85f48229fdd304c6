//! The diagnosis: residuals, structure, candidates, evidence, uncertainty,
//! the augmented model and the gap before and after.
//!
//! **Residuals.** For sample `i` and response `k` (max load, displacement at
//! max, initial stiffness; whichever the file has and the model predicts),
//! `r_ik = ln(y_ik / Y_k(w_i, L_i))` against the current model.
//!
//! **Noise.** `sigma_k` is the pooled within-moisture standard deviation of
//! `r_ik` (replicates at one moisture differ only by scatter), with
//! `sum (n_g - 1)` degrees of freedom; without replicates it must be given
//! (`noise_cv`), otherwise nothing is claimed.
//!
//! **Structure.** Along moisture: the group means against zero,
//! `F = sum_g n_g rbar_g^2 / (G sigma^2)`, referred to F(G, df) (chi^2(G)
//! when sigma is given). Along length: the slope of `r` on `L` after the
//! moisture-group means are removed, a t test; the same along the log of
//! the loading speed when the file gives speeds that vary within a
//! moisture (the sensitivity campaign runs one speed, so no candidate
//! effect is scored along it: a speed structure is reported, not
//! explained). Structured when a p-value
//! is below 0.01 / (number of tests) (Bonferroni). The change point is the
//! hinge `rbar_g = c max(0, w_g - w_0)` fitted to the most structured
//! response's group means (least squares over `w_0` on a 0.05 % grid).
//!
//! **Candidates.** Each effect `e` predicts `r_ik = l_e,k(m(w_i))` through its
//! cached surface and the threshold-linear law `m(w) = min(1, max(0,
//! rate (w - w_0)))` (two parameters). Fitted by weighted least squares
//! (`chi^2 = sum (r - l)^2 / sigma_k^2`) over a grid in `w_0` (0.1 %) and in
//! the wettest magnitude (0.025), refined by golden-section search.
//!
//! **Score.** Held-out: 5-fold cross-validation over samples (deterministic
//! folds); the score is the held-out chi^2 plus `k ln n` (BIC's penalty,
//! `k` parameters, `n` residuals). The no-effect model has `k = 0`. The
//! evidence of `e` is `score_none - score_e`, on the `2 ln` (likelihood
//! ratio) scale of Kass & Raftery (1995).
//!
//! **Decision.** A candidate is named only when its evidence is at least
//! 10 ("very strong", Kass & Raftery) and it beats every other candidate by
//! at least 6 ("strong"); candidates with evidence >= 10 within 6 of the
//! best are *tied*: the answer is `undetermined`, with the measurement that
//! best separates the tied candidates' fitted predictions. Otherwise
//! `none`. These thresholds are the published scale's, fixed before any
//! test was run.
//!
//! **Uncertainty.** Bootstrap: samples resampled with replacement within
//! each moisture group (`bootstrap` times), the winner refitted; the 2.5 and
//! 97.5 percentiles of its parameters are reported.

use super::model::Model;
use super::sensitivity::Response;
use super::DiscrepancyError;
use crate::measured::MeasuredSet;

mod candidates;
mod gap;
mod law;
mod structure;
mod types;

use law::{Obs, Residuals};
use structure::Noise;
pub use types::{
    Candidate, Diagnosis, Disagreement, Gap, Interval, Options, Parameters, StructureTest,
    EVIDENCE_THRESHOLD, GAP_FLOORS, STRUCTURE_ALPHA, TIE_MARGIN,
};

/// Fewest moisture levels a diagnosis accepts: a threshold-linear moisture
/// law has two parameters, so with fewer levels any offset fits exactly and
/// no moisture effect can be told from a constant one.
pub const MIN_MOISTURE_LEVELS: usize = 3;

/// What needs [`MIN_MOISTURE_LEVELS`] (in the error of a file with fewer).
pub const LEVELS_PURPOSE: &str = "fitting a moisture law";

/// Checks that `data` can be diagnosed against `model` (call it before
/// [`diagnose`]): at least [`MIN_MOISTURE_LEVELS`] moisture levels, and a
/// positive, finite baseline max load at every sample (a model's linear
/// moisture law turns negative far outside the moistures it was fitted
/// to). Errors name the file, line and values.
pub fn check_inputs(data: &MeasuredSet, model: &Model) -> Result<(), DiscrepancyError> {
    data.require_levels(MIN_MOISTURE_LEVELS, LEVELS_PURPOSE)?;
    for s in &data.samples {
        let p = model.predict(Response::MaxLoad, s.moisture_content_pct, s.length_mm);
        if !p.is_some_and(|p| p.is_finite() && p > 0.0) {
            return Err(DiscrepancyError::Row {
                path: data.path.display().to_string(),
                line: s.line,
                why: format!(
                    "the model `{}` predicts no positive max load at moisture {} %{} (predicted: {}): the moisture lies outside the range its laws hold for",
                    model.dir.display(),
                    s.moisture_content_pct,
                    s.length_mm.map(|l| format!(", length {l} mm")).unwrap_or_default(),
                    p.map(|p| format!("{p:.3} N")).unwrap_or_else(|| "none".into())
                ),
            });
        }
    }
    Ok(())
}

/// Runs the diagnosis of `data` against `model` (after [`check_inputs`]):
/// residuals, noise, structure, candidates, decision, uncertainty, gap.
pub fn diagnose(data: &MeasuredSet, model: &Model, opt: &Options) -> Diagnosis {
    let res = Residuals::new(data, model);
    let noise = Noise::estimate(&res, opt.noise_cv);
    let mut disagreement = structure::disagreement(&res, &noise);
    let scores = candidates::score(&res, &noise, model, opt);
    let (effect, reason, augmented) = candidates::decide(&scores, noise.known());
    if augmented.is_some() {
        structure::explain_named(&mut disagreement);
    }
    let tied = scores.tied();
    let separating =
        (tied.len() > 1).then(|| candidates::separating_measurement(&tied, model, &res.gw, data));
    let parameters = augmented
        .as_ref()
        .filter(|_| effect != "undetermined")
        .map(|e| candidates::bootstrap(e, &res, &noise, model, opt));
    let adj = |o: &Obs, k: usize| -> f64 {
        augmented
            .as_ref()
            .and_then(|e| {
                let s = model.cache.surfaces(e.kind)?.surfaces[k]?;
                Some(s.eval(e.law.magnitude(o.w)))
            })
            .unwrap_or(0.0)
    };
    let gap_before = gap::gap(&res.obs, &res.gw, &|_, _| 0.0);
    let gap_after = gap::gap(&res.obs, &res.gw, &adj);
    let gap_note = gap::note(augmented.is_some(), &gap_before, &gap_after);
    let residual_points = res
        .obs
        .iter()
        .filter_map(|o| {
            let (_, p, y) = o.r[0]?;
            Some((o.w, y / p - 1.0, y / (p * adj(o, 0).exp()) - 1.0))
        })
        .collect();
    let best = scores.best();
    Diagnosis {
        effect,
        tied: if tied.len() > 1 {
            tied.iter().map(|c| c.1.effect.clone()).collect()
        } else {
            Vec::new()
        },
        separating_measurement: separating,
        reason,
        evidence: serde_json::json!({
            "score": if best.is_finite() { Some(best) } else { None },
            "threshold": EVIDENCE_THRESHOLD,
            "tie_margin": TIE_MARGIN,
            "scale": "2 ln likelihood ratio (Kass & Raftery 1995): held-out chi^2 of none minus that of the candidate, BIC penalty k ln n",
            "score_none": scores.score_none,
            "residuals": scores.residuals,
        }),
        candidates: scores.ranked.into_iter().map(|c| c.1).collect(),
        parameters,
        noise: noise.per_response,
        disagreement,
        gap_before,
        gap_after,
        gap_note,
        augmented,
        residual_points,
    }
}
