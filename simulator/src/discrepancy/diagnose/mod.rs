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
//! **Structure.** Along moisture: the group means against their common
//! (weighted) mean, the offset, `F = sum_g n_g (rbar_g - rbar)^2 / ((G - 1)
//! sigma^2)`, referred to F(G - 1, df) (chi^2(G - 1) when sigma is given). Along length: the slope of `r` on `L` after the
//! moisture-group means are removed, a t test; the same along the log of
//! the loading speed when the file gives speeds that vary within a
//! moisture (the sensitivity campaign runs one speed, so no candidate
//! effect is scored along it: a speed structure is reported, not
//! explained). Structured when a p-value
//! is below 0.01 / (number of tests) (Bonferroni). The change point is the
//! hinge `rbar_g = a + c max(0, w_g - w_0)` fitted to the most structured
//! response's group means (least squares over `w_0` on a 0.05 % grid).
//!
//! **Nuisance baseline.** Before any effect is scored, one offset per
//! response is fitted (another batch, testing machine or packing ensemble
//! shifts every response by a constant factor). An effect's law is zero at
//! the driest level: a magnitude that does not change inside the measured
//! range is an offset, not an effect. A linear moisture trend per response
//! is scored as an alternative (`candidates.rs`); where it beats every
//! effect, no effect is named.
//!
//! **Candidates.** Each mapping of each effect (`bond_weakening` on C and
//! D, on C alone, on D alone; ...) predicts `r_ik = c_k + l_e,k(m(w_i))`
//! through its cached surface, with the surface's own uncertainty
//! integrated out (it was fitted to other packings), and the
//! threshold-linear law `m(w) = min(1, max(0, rate (w - w_0)))`, `w_0` at or
//! above the driest level. Fitted on the moisture-group means (`fit.rs`);
//! evidence = the log-likelihood ratio against the offsets (2 ln scale)
//! less BIC's penalty for the law's two parameters and the choice among the
//! effect's mappings.
//!
//! **Decision** (`decide.rs`). The leader is judged against what misfit
//! alone produces: a parametric bootstrap from the baseline's fit and from
//! each rival's fit, each with the lack of fit it leaves. The answer is a
//! library name, `none`, `undetermined` (with the measurement that would
//! separate the tied effects) or `unexplained` (structure the best
//! candidate does not explain: its lack of fit fails against the replicate
//! noise and it explains under [`SHARE_MIN`] of the systematic structure,
//! or it leaves the max-load gap larger). The thresholds are fixed
//! constants ([`EVIDENCE_THRESHOLD`], [`RIVAL_ALPHA`], [`STRUCTURE_ALPHA`],
//! [`SHARE_MIN`]).
//!
//! **Uncertainty.** Bootstrap: samples resampled with replacement within
//! each moisture group (`bootstrap` times), the winner refitted; the 2.5 and
//! 97.5 percentiles of its parameters are reported.
//!
//! **Gap.** With each model's fitted offsets: the baseline's (before) and
//! the augmented model's, the named effect through the plain cached
//! surface at its fitted law (after) (`gap.rs`).

use super::model::Model;
use super::sensitivity::{Response, NR};
use super::DiscrepancyError;
use crate::measured::MeasuredSet;

mod candidates;
mod decide;
mod fit;
mod gap;
mod law;
mod structure;
mod types;

use candidates::{means_of, Ranked, Scorer, Scores};
use law::{Obs, Residuals};
use structure::Noise;
pub use types::{
    Candidate, Diagnosis, Disagreement, Gap, Interval, LackOfFit, Offset, Options, Parameters,
    RivalTest, StructureTest, EVIDENCE_THRESHOLD, GAP_FLOORS, MAX_RIVALS, RIVAL_ALPHA, SHARE_MIN,
    STRUCTURE_ALPHA,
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

/// The log adjustment `c_k + l_k(m(w))` of the plain surfaces `sur` at the
/// law of `f`, with the offsets refitted for them (what the augmented
/// model predicts, with its offsets).
fn plain_offsets(
    means: &fit::Means,
    sur: &[Option<crate::discrepancy::sensitivity::Surface>; NR],
    law: &crate::effects::MoistureLaw,
) -> [f64; NR] {
    let plain = sur.map(|s| {
        s.map(|mut s| {
            s.cov = None;
            s
        })
    });
    let f = fit::eval(means, &plain, law);
    f.parts.map(|p| p.c)
}

/// Runs the diagnosis of `data` against `model` (after [`check_inputs`]):
/// residuals, noise, structure, offsets, candidates, decision,
/// uncertainty, gap.
pub fn diagnose(data: &MeasuredSet, model: &Model, opt: &Options) -> Diagnosis {
    let res = Residuals::new(data, model);
    let noise = Noise::estimate(&res, opt.noise_cv);
    let mut disagreement = structure::disagreement(&res, &noise);
    let n_res: f64 = (0..NR)
        .filter(|&k| noise.sig[k] > 0.0)
        .map(|k| res.st.n.iter().map(|n| n[k]).sum::<f64>())
        .sum();
    let sc = Scorer::new(model, n_res);
    let means = means_of(&res, &res.all, &noise);
    let scores = if noise.known() {
        sc.score(&means, fit::FINE, &[])
    } else {
        Scores {
            none: fit::offsets(&means),
            all: Vec::new(),
            ranked: Vec::new(),
            slope: (f64::NEG_INFINITY, 0.0, [0.0; NR]),
        }
    };
    let base_off = scores.none.parts.map(|p| p.c);
    let gap_before = gap::gap(&res.obs, &res.gw, &|_, k| base_off[k]);
    // the augmented model of an effect: plain surfaces at its law, offsets refitted
    let augmented_of = |r: &Ranked| -> (crate::effects::Effect, [f64; NR]) {
        let s = scores.scored(r);
        let sur = sc.surfaces(s.mapping);
        (
            crate::effects::Effect {
                kind: s.mapping.kind,
                inputs: s.mapping.inputs,
                law: s.fit.law,
            },
            plain_offsets(&means, &sur, &s.fit.law),
        )
    };
    let adj_of = |e: &crate::effects::Effect, off: [f64; NR]| {
        let sur = sc.surfaces(e.mapping());
        let law = e.law;
        move |o: &Obs, k: usize| -> f64 {
            off[k] + sur[k].map(|s| s.eval(law.magnitude(o.w))).unwrap_or(0.0)
        }
    };
    let gap_with = |r: &Ranked| {
        let (e, off) = augmented_of(r);
        gap::gap(&res.obs, &res.gw, &adj_of(&e, off))
    };
    let gap_worse = |r: &Ranked| gap::worse(&gap_before, &gap_with(r));
    let dec = decide::decide(&sc, &means, &scores, &noise, opt, &gap_worse);
    let named = dec.effect != "none" && dec.effect != "undetermined" && dec.effect != "unexplained";
    let aug = dec.carried.as_ref().map(augmented_of);
    if named {
        structure::explain_named(&mut disagreement);
    }
    let tied_scored: Vec<&candidates::Scored> = dec
        .tied
        .iter()
        .filter_map(|k| scores.ranked.iter().find(|r| r.kind == *k))
        .map(|r| scores.scored(r))
        .collect();
    let separating = (tied_scored.len() > 1)
        .then(|| candidates::separating_measurement(&tied_scored, &sc, &res.gw, data));
    let parameters = aug
        .as_ref()
        .filter(|_| named)
        .map(|(e, _)| candidates::bootstrap(e, &res, &noise, &sc, opt));
    let (gap_after, residual_points) = match &aug {
        Some((e, off)) => {
            let adj = adj_of(e, *off);
            let g = gap::gap(&res.obs, &res.gw, &adj);
            (g, residual_points(&res, &|_| base_off[0], &|o| adj(o, 0)))
        }
        None => (
            gap_before.clone(),
            residual_points(&res, &|_| base_off[0], &|_| base_off[0]),
        ),
    };
    let gap_note = gap::note(named, &gap_before, &gap_after);
    let candidates: Vec<Candidate> = scores
        .ranked
        .iter()
        .map(|r| {
            let s = scores.scored(r);
            let g = gap_with(r).mean_relative_error;
            Candidate {
                effect: r.kind.name().into(),
                mapping: s.mapping.name(),
                inputs: s.mapping.describe().into(),
                law: s.fit.law,
                wettest_magnitude: s.fit.law.magnitude(res.wmax()),
                q: s.fit.q(),
                minus_2_ln_l: s.fit.total(),
                parameters: 2,
                evidence: r.evidence,
                share_explained: decide::share(&means, &scores.none, s.fit.q()),
                max_load_gap_share: 1.0 - g / gap_before.mean_relative_error.max(1e-12),
            }
        })
        .collect();
    let offsets = Response::ALL
        .iter()
        .filter(|r| means.used(r.index()))
        .map(|r| {
            let k = r.index();
            let sw: f64 = means.wt.iter().map(|w| w[k]).sum();
            Offset {
                response: r.column().into(),
                estimate: base_off[k].exp() - 1.0,
                log_se: 1.0 / sw.max(1e-300).sqrt(),
            }
        })
        .collect();
    let best = scores.best();
    Diagnosis {
        effect: dec.effect.clone(),
        mapping: aug
            .as_ref()
            .filter(|_| named)
            .map(|(e, _)| e.mapping().name()),
        tied: dec.tied.iter().map(|k| k.name().to_string()).collect(),
        separating_measurement: separating,
        reason: dec.reason.clone(),
        evidence: serde_json::json!({
            "score": if best.is_finite() { Some(best) } else { None },
            "threshold": EVIDENCE_THRESHOLD,
            "rival_alpha": RIVAL_ALPHA,
            "scale": "2 ln likelihood ratio (Kass & Raftery 1995) against the offsets-only baseline, BIC penalty 2 ln n for the law and 2 ln V for the choice among an effect's V mappings",
            "minus_2_ln_l_none": scores.none.total(),
            "residuals": n_res,
        }),
        offsets,
        lack_of_fit: dec.lack_of_fit.clone(),
        rival_tests: dec.rivals.clone(),
        slope_evidence: scores.slope.0,
        candidates,
        parameters,
        noise: noise.per_response,
        disagreement,
        gap_before,
        gap_after,
        gap_note,
        augmented: aug.as_ref().map(|(e, _)| *e),
        augmented_offsets: aug.map(|(_, o)| o).unwrap_or([0.0; NR]),
        residual_points,
    }
}

/// The max-load residual points `(moisture, before, after)` (relative,
/// each against its model with its offset: `y / (Y exp(adj)) - 1`).
fn residual_points(
    res: &Residuals,
    before: &dyn Fn(&Obs) -> f64,
    after: &dyn Fn(&Obs) -> f64,
) -> Vec<(f64, f64, f64)> {
    res.obs
        .iter()
        .filter_map(|o| {
            let (_, p, y) = o.r[0]?;
            Some((
                o.w,
                y / (p * before(o).exp()) - 1.0,
                y / (p * after(o).exp()) - 1.0,
            ))
        })
        .collect()
}
