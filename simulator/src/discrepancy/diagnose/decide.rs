//! The decision: the leading candidate judged against what misfit alone
//! produces, the lack of fit, the share of the gap explained.
//!
//! **Lack of fit** (against the replicate noise). A model's quadratic form
//! `Q` on `df` degrees of freedom (`sum_k (G_k - 1)` for the offsets, two
//! fewer for a candidate) is referred to `F(df, df_w)`, `df_w` the smallest
//! within-level degrees of freedom of the responses (`chi^2(df)` when the
//! noise is given). Approximate for a candidate: only its replicate part
//! scales with the estimated noise. The residuals are *structured* when the
//! offsets-only fit fails at [`STRUCTURE_ALPHA`].
//!
//! **Rival tests** (parametric bootstrap; Cox 1962, Williams 1970): each
//! rival `R` of the leader `L` (the offsets-only baseline, and the other
//! effects whose evidence reaches [`EVIDENCE_THRESHOLD`], at most
//! [`MAX_RIVALS`]) is taken as the truth, with the misfit the data show
//! beyond their best explanation: data sets of group means are drawn from
//! `R`'s fit, `rbar* = fit_R + e`, `e ~ N(0, phi_k / W)`, `phi_k = max(1,
//! Q_Lk / df_k)` the leader's lack of fit per response (`df_k = G_k - 1 -
//! 2 / K`; the quasi-likelihood's dispersion, estimated from the best
//! model, Burnham & Anderson 2002, section 6.2), and scored again (the
//! coarse grid; the observed statistic on the same grid). The statistic is `T = E_L - E_R`, for the baseline the
//! best effect's evidence (the leader was chosen as the best). `p =
//! (1 + #{T* >= T}) / (B + 1)`; `R` is rejected when `p <` [`RIVAL_ALPHA`].
//!
//! **The answer**, in order:
//!
//! 1. the best evidence under [`EVIDENCE_THRESHOLD`], or the baseline not
//!    rejected: `none` if unstructured, else `unexplained`;
//! 2. the slope alternative ahead of the leader: `unexplained` (a linear
//!    trend that no effect's pattern explains better);
//! 3. the leader failing its lack of fit at [`STRUCTURE_ALPHA`] while its
//!    share of the systematic structure, `(Q_N - Q_L) / (Q_N - df_N)`, is
//!    under [`SHARE_MIN`]: `unexplained` (before the rivals: when the best
//!    candidate does not explain the structure, a tie between it and
//!    another is no answer either);
//! 4. a rival effect not rejected: `undetermined`;
//! 5. the leader leaving the max-load gap larger than the baseline (both
//!    with their offsets; the systematic, noise-corrected gap, so that two
//!    models at the noise floor of the moisture means are not told apart
//!    by noise): `unexplained`;
//! 6. otherwise the leader is named (a failed lack of fit is reported).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use statrs::distribution::{ChiSquared, ContinuousCDF, FisherSnedecor};

use super::candidates::{Ranked, Scorer, Scores};
use super::fit::{self, Fit, Means};
use super::structure::Noise;
use super::types::{
    LackOfFit, Options, RivalTest, EVIDENCE_THRESHOLD, MAX_RIVALS, RIVAL_ALPHA, SHARE_MIN,
    STRUCTURE_ALPHA,
};
use crate::discrepancy::sensitivity::{Surface, NR};
use crate::effects::EffectKind;

/// The decision's outcome.
#[derive(Debug, Clone)]
pub(super) struct Decision {
    /// A library name, `none`, `undetermined` or `unexplained`.
    pub effect: String,
    /// Why.
    pub reason: String,
    /// The effect the augmented model carries (the named effect; for
    /// `undetermined` or `unexplained`, the leader): its [`Ranked`].
    pub carried: Option<Ranked>,
    /// Tied effects (for `undetermined`), the leader first.
    pub tied: Vec<EffectKind>,
    /// The rival tests.
    pub rivals: Vec<RivalTest>,
    /// Lack of fit of the baseline and of the leader.
    pub lack_of_fit: Vec<LackOfFit>,
}

/// The share of the systematic structure a fit with quadratic form `q`
/// explains: `(Q_N - q) / (Q_N - df_N)`, clipped to [0, 1] (0 when the
/// baseline leaves no more than noise).
pub(super) fn share(means: &Means, none: &Fit, q: f64) -> f64 {
    let sys = none.q() - means.df_offsets();
    if sys <= 0.0 {
        0.0
    } else {
        ((none.q() - q) / sys).clamp(0.0, 1.0)
    }
}

/// The lack-of-fit test of a fit with quadratic form `q` and `params` law
/// parameters (see the module docs).
pub(super) fn lack_of_fit(
    name: &str,
    means: &Means,
    noise: &Noise,
    q: f64,
    params: f64,
) -> LackOfFit {
    let df = (means.df_offsets() - params).max(1.0);
    let dfw = (0..NR)
        .filter(|&k| means.used(k) && noise.dfw[k] > 0.0)
        .map(|k| noise.dfw[k])
        .fold(f64::INFINITY, f64::min);
    let stat = q / df;
    let p = if !stat.is_finite() {
        f64::NAN
    } else if dfw.is_finite() && dfw >= 2.0 {
        FisherSnedecor::new(df, dfw)
            .map(|d| 1.0 - d.cdf(stat))
            .unwrap_or(f64::NAN)
    } else {
        ChiSquared::new(df)
            .map(|d| 1.0 - d.cdf(q))
            .unwrap_or(f64::NAN)
    };
    LackOfFit {
        model: name.to_string(),
        statistic: stat,
        df,
        p_value: p,
    }
}

/// The misfit the fit `f` (with `params` law parameters) leaves per
/// response: `phi_k = max(1, Q_k / df_k)`, `df_k = G_k - 1 - params / K`.
fn misfit(means: &Means, f: &Fit, params: f64) -> [f64; NR] {
    let kused = (0..NR).filter(|&k| means.used(k)).count().max(1) as f64;
    let mut phi = [1.0; NR];
    for (k, p) in phi.iter_mut().enumerate() {
        let g = means.wt.iter().filter(|w| w[k] > 0.0).count() as f64;
        let df = (g - 1.0 - params / kused).max(1.0);
        *p = (f.parts[k].q / df).max(1.0);
    }
    phi
}

/// A data set of group means drawn from the fitted predictions `pred`
/// with the noise of the weights inflated by `phi`.
fn draw(means: &Means, pred: &[[f64; NR]], phi: &[f64; NR], rng: &mut ChaCha8Rng) -> Means {
    let mut m = means.clone();
    for ((r, wt), p) in m.r.iter_mut().zip(&m.wt).zip(pred) {
        for k in 0..NR {
            if wt[k] > 0.0 {
                let z: f64 = StandardNormal.sample(rng);
                r[k] = p[k] + (phi[k] / wt[k]).sqrt() * z;
            }
        }
    }
    m
}

/// The fitted log predictions of `f` (surfaces `sur`) at every level.
fn predictions(means: &Means, f: &Fit, sur: &[Option<Surface>; NR]) -> Vec<[f64; NR]> {
    means
        .w
        .iter()
        .map(|&w| {
            let m = f.law.magnitude(w);
            let mut p = [0.0; NR];
            for (k, x) in p.iter_mut().enumerate() {
                *x = fit::predict(&f.parts[k], sur[k].as_ref(), m);
            }
            p
        })
        .collect()
}

/// The rival test of `rival` (`None`: the baseline) against the leader,
/// with the misfit `phi` (the leader's).
fn rival_test(
    sc: &Scorer,
    means: &Means,
    coarse: &Scores,
    (leader, phi): (EffectKind, &[f64; NR]),
    rival: Option<EffectKind>,
    opt: &Options,
) -> RivalTest {
    let mut rng = ChaCha8Rng::seed_from_u64(opt.seed ^ 0x7e57 ^ rival.map_or(99, |r| r as u64));
    let b = opt.decision_resamples.max(1);
    let (t_obs, f, sur) = match rival {
        None => (coarse.best(), coarse.none.clone(), [None; NR]),
        Some(r) => {
            let rr = coarse.ranked.iter().find(|x| x.kind == r);
            let s = rr.map(|x| coarse.scored(x));
            (
                coarse.of(leader) - coarse.of(r),
                s.map(|s| s.fit.clone()).unwrap_or(coarse.none.clone()),
                s.map(|s| sc.surfaces(s.mapping)).unwrap_or([None; NR]),
            )
        }
    };
    let pred = predictions(means, &f, &sur);
    let mut exceed = 0usize;
    for _ in 0..b {
        let sim = draw(means, &pred, phi, &mut rng);
        let t = match rival {
            None => sc.score(&sim, fit::COARSE, &[]).best(),
            Some(r) => {
                let s = sc.score(&sim, fit::COARSE, &[leader, r]);
                s.of(leader) - s.of(r)
            }
        };
        if t >= t_obs {
            exceed += 1;
        }
    }
    RivalTest {
        rival: rival.map_or("none".to_string(), |r| r.name().to_string()),
        statistic: t_obs,
        p_value: (1 + exceed) as f64 / (b + 1) as f64,
        resamples: b,
    }
}

/// The answer (see the module docs). `gap_worse(r)`: whether the effect
/// `r` leaves the max-load gap larger than the baseline does.
pub(super) fn decide(
    sc: &Scorer,
    means: &Means,
    scores: &Scores,
    noise: &Noise,
    opt: &Options,
    gap_worse: &dyn Fn(&Ranked) -> bool,
) -> Decision {
    let lof_none = lack_of_fit("none", means, noise, scores.none.q(), 0.0);
    let structured = lof_none.p_value < STRUCTURE_ALPHA;
    let mut d = Decision {
        effect: "none".into(),
        reason: String::new(),
        carried: None,
        tied: Vec::new(),
        rivals: Vec::new(),
        lack_of_fit: vec![lof_none],
    };
    let quiet = if structured { "unexplained" } else { "none" };
    if !noise.known() {
        d.reason = "noise level unknown: no replicates at any moisture and no --noise-cv; no claim is made".into();
        return d;
    }
    let Some(&lead) = scores.ranked.first() else {
        d.effect = quiet.into();
        d.reason = "no candidate in the sensitivity cache".into();
        return d;
    };
    let ls = scores.scored(&lead);
    d.carried = Some(lead);
    let lof = lack_of_fit(&ls.mapping.name(), means, noise, ls.fit.q(), 2.0);
    let lof_p = lof.p_value;
    d.lack_of_fit.push(lof);
    if lead.evidence < EVIDENCE_THRESHOLD {
        d.effect = quiet.into();
        d.reason = format!(
            "best evidence {:.1} ({}) < threshold {EVIDENCE_THRESHOLD}{}",
            lead.evidence,
            lead.kind,
            if structured {
                "; the residuals are structured beyond the replicate noise (lack of fit of the offsets), but no candidate explains it"
            } else {
                ""
            }
        );
        d.carried = None;
        return d;
    }
    let coarse = sc.score(means, fit::COARSE, &[]);
    let phi = coarse
        .ranked
        .iter()
        .find(|r| r.kind == lead.kind)
        .map(|r| misfit(means, &coarse.scored(r).fit, 2.0))
        .unwrap_or([1.0; NR]);
    let t_none = rival_test(sc, means, &coarse, (lead.kind, &phi), None, opt);
    let none_kept = t_none.p_value >= RIVAL_ALPHA;
    d.rivals.push(t_none.clone());
    if none_kept {
        d.effect = quiet.into();
        d.reason = format!(
            "the best evidence ({:.1}, {}) is within what the baseline's misfit alone produces (parametric bootstrap p = {:.3} >= {RIVAL_ALPHA})",
            lead.evidence, lead.kind, t_none.p_value
        );
        return d;
    }
    if scores.slope.0 > lead.evidence {
        d.effect = "unexplained".into();
        d.reason = format!(
            "a linear moisture trend per response explains the residuals better (evidence {:.1}) than the best effect ({}, {:.1}): no library effect's pattern",
            scores.slope.0, lead.kind, lead.evidence
        );
        return d;
    }
    let sh = share(means, &scores.none, ls.fit.q());
    if lof_p < STRUCTURE_ALPHA && sh < SHARE_MIN {
        d.effect = "unexplained".into();
        d.reason = format!(
            "the best candidate {} ({}) explains {:.0} % of the systematic structure (< {:.0} %) and leaves a lack of fit (p = {lof_p:.1e})",
            lead.kind,
            ls.mapping.describe(),
            100.0 * sh,
            100.0 * SHARE_MIN
        );
        return d;
    }
    let rivals: Vec<EffectKind> = scores
        .ranked
        .iter()
        .skip(1)
        .filter(|r| r.evidence >= EVIDENCE_THRESHOLD)
        .take(MAX_RIVALS)
        .map(|r| r.kind)
        .collect();
    for r in rivals {
        let t = rival_test(sc, means, &coarse, (lead.kind, &phi), Some(r), opt);
        if t.p_value >= RIVAL_ALPHA {
            d.tied.push(r);
        }
        d.rivals.push(t);
    }
    if !d.tied.is_empty() {
        d.tied.insert(0, lead.kind);
        d.effect = "undetermined".into();
        d.reason = format!(
            "{} cannot be told from {}: data drawn from the rival's fit, with its misfit, give the leader's advantage (p >= {RIVAL_ALPHA})",
            lead.kind,
            d.tied[1..]
                .iter()
                .map(|k| k.name())
                .collect::<Vec<_>>()
                .join(", ")
        );
        return d;
    }
    if gap_worse(&lead) {
        d.effect = "unexplained".into();
        d.reason = format!(
            "the best candidate {} leaves the systematic max-load gap larger than the baseline: not named",
            lead.kind
        );
        return d;
    }
    d.effect = lead.kind.name().into();
    d.reason = format!(
        "evidence {:.1} >= {EVIDENCE_THRESHOLD}; the baseline and every rival rejected by the parametric bootstrap (p < {RIVAL_ALPHA}); {} ({}) explains {:.0} % of the systematic structure{}",
        lead.evidence,
        ls.mapping.name(),
        ls.mapping.describe(),
        100.0 * sh,
        if lof_p < STRUCTURE_ALPHA {
            format!("; it leaves a lack of fit (p = {lof_p:.1e})")
        } else {
            String::new()
        }
    );
    d
}
