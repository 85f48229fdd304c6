//! The candidates: each effect's law fitted and scored by cross-validation,
//! the decision, the measurement that would separate tied candidates, and
//! the bootstrap of the winner's parameters.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::law::{chi2_of, fit_law, pct, Residuals, Surfaces};
use super::structure::Noise;
use super::types::{Candidate, Interval, Options, Parameters, EVIDENCE_THRESHOLD, TIE_MARGIN};
use crate::discrepancy::model::Model;
use crate::discrepancy::sensitivity::{Response, NR};
use crate::effects::{Effect, EffectKind, MoistureLaw};
use crate::measured::MeasuredSet;

/// The scored candidates, best evidence first.
pub(super) struct Scores {
    /// Each effect of the cache with its candidate.
    pub ranked: Vec<(EffectKind, Candidate)>,
    /// The no-effect model's score (its chi^2).
    pub score_none: f64,
    /// The number of residuals scored.
    pub residuals: f64,
}

impl Scores {
    /// The best evidence (`-inf` without candidates).
    pub fn best(&self) -> f64 {
        self.ranked
            .first()
            .map(|c| c.1.evidence)
            .unwrap_or(f64::NEG_INFINITY)
    }

    /// The candidates with evidence at least [`EVIDENCE_THRESHOLD`] within
    /// [`TIE_MARGIN`] of the best.
    pub fn tied(&self) -> Vec<&(EffectKind, Candidate)> {
        let best = self.best();
        self.ranked
            .iter()
            .filter(|c| c.1.evidence >= EVIDENCE_THRESHOLD && best - c.1.evidence < TIE_MARGIN)
            .collect()
    }
}

/// The deterministic cross-validation fold of each sample.
fn folds(res: &Residuals, opt: &Options) -> (usize, Vec<usize>) {
    use rand::seq::SliceRandom;
    let folds = opt.folds.clamp(2, res.obs.len().max(2));
    let mut order: Vec<usize> = res.all.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(opt.seed);
    order.shuffle(&mut rng);
    let mut f = vec![0; res.obs.len()];
    for (pos, &i) in order.iter().enumerate() {
        f[i] = pos % folds;
    }
    (folds, f)
}

/// Fits and scores every effect of the model's cache (none when the noise
/// is unknown): score = held-out chi^2 + `2 ln n`, evidence = score(none)
/// - score.
pub(super) fn score(res: &Residuals, noise: &Noise, model: &Model, opt: &Options) -> Scores {
    let sig = &noise.sig;
    let residuals: f64 = (0..NR)
        .filter(|&k| sig[k] > 0.0)
        .map(|k| res.st.n.iter().map(|n| n[k]).sum::<f64>())
        .sum();
    let (nfolds, fold_of) = folds(res, opt);
    let none_law = MoistureLaw {
        threshold_pct: 0.0,
        rate_per_pct: 0.0,
    };
    let score_none = chi2_of(&res.st, &[None; NR], sig, &none_law);
    let wmax = res.wmax();
    let mut ranked: Vec<(EffectKind, Candidate)> = Vec::new();
    if noise.known() {
        for e in EffectKind::ALL {
            let Some(sur) = model.cache.surfaces(e).map(|s| s.surfaces) else {
                continue;
            };
            let (law, chi2) = fit_law(&res.st, &sur, sig);
            let mut cv = 0.0;
            for f in 0..nfolds {
                let part = |test: bool| -> Vec<usize> {
                    res.all
                        .iter()
                        .cloned()
                        .filter(|&i| (fold_of[i] == f) == test)
                        .collect()
                };
                let (l, _) = fit_law(&res.stats_of(&part(false)), &sur, sig);
                cv += chi2_of(&res.stats_of(&part(true)), &sur, sig, &l);
            }
            let score = cv + 2.0 * residuals.max(1.0).ln();
            ranked.push((
                e,
                Candidate {
                    effect: e.name().into(),
                    law,
                    wettest_magnitude: law.magnitude(wmax),
                    chi2,
                    cv_chi2: cv,
                    parameters: 2,
                    score,
                    evidence: score_none - score,
                },
            ));
        }
    }
    ranked.sort_by(|a, b| b.1.evidence.total_cmp(&a.1.evidence));
    Scores {
        ranked,
        score_none,
        residuals,
    }
}

/// The answer: the effect's name, `none` or `undetermined`, why, and the
/// effect the augmented model carries (for `undetermined`, the best tied
/// candidate).
pub(super) fn decide(s: &Scores, noise_known: bool) -> (String, String, Option<Effect>) {
    let best = s.best();
    let tied = s.tied();
    if !noise_known {
        (
            "none".to_string(),
            "noise level unknown: no replicates at any moisture and no --noise-cv; no claim is made".to_string(),
            None,
        )
    } else if best < EVIDENCE_THRESHOLD {
        (
            "none".to_string(),
            format!(
                "no missing effect found: best evidence {:.1} < threshold {EVIDENCE_THRESHOLD}",
                best.max(-1e9)
            ),
            None,
        )
    } else if tied.len() > 1 {
        (
            "undetermined".to_string(),
            format!(
                "{} candidates within {TIE_MARGIN} of the best evidence {:.1}",
                tied.len(),
                best
            ),
            Some(Effect {
                kind: tied[0].0,
                law: tied[0].1.law,
            }),
        )
    } else {
        let (k, c) = &s.ranked[0];
        (
            k.name().to_string(),
            format!(
                "evidence {:.1} >= {EVIDENCE_THRESHOLD}, ahead of the runner-up by {:.1} >= {TIE_MARGIN}",
                c.evidence,
                c.evidence - s.ranked.get(1).map(|x| x.1.evidence).unwrap_or(0.0)
            ),
            Some(Effect { kind: *k, law: c.law }),
        )
    }
}

/// The largest difference over the levels `gw` between the fitted
/// predictions of response `r` of any two tied candidates.
fn spread(tied: &[&(EffectKind, Candidate)], model: &Model, gw: &[f64], r: Response) -> f64 {
    let surface = |e: EffectKind| model.cache.surfaces(e).and_then(|s| s.surfaces[r.index()]);
    let mut d = 0.0_f64;
    for a in tied {
        for b in tied {
            if let (Some(sa), Some(sb)) = (surface(a.0), surface(b.0)) {
                let x: f64 = gw
                    .iter()
                    .map(|&w| (sa.eval(a.1.law.magnitude(w)) - sb.eval(b.1.law.magnitude(w))).abs())
                    .fold(0.0, f64::max);
                d = d.max(x);
            }
        }
    }
    d
}

/// The measurement that would best separate tied candidates: the missing
/// response on which their fitted predictions differ most, else more data
/// or the curve.
pub(super) fn separating_measurement(
    tied: &[&(EffectKind, Candidate)],
    model: &Model,
    gw: &[f64],
    data: &MeasuredSet,
) -> String {
    let has = |r: Response| data.samples.iter().any(|s| r.of(s).is_some());
    let mut scores: Vec<(Response, f64)> = Response::ALL
        .iter()
        .map(|&r| (r, spread(tied, model, gw, r)))
        .collect();
    scores.sort_by(|a, b| b.1.total_cmp(&a.1));
    let missing: Vec<&(Response, f64)> = scores.iter().filter(|(r, _)| !has(*r)).collect();
    match missing.first() {
        Some((r, d)) if *d > 0.02 => format!(
            "{} ({}): the tied candidates' fitted predictions differ by up to {:.0} % there",
            r.column(),
            r.region(),
            d * 100.0
        ),
        _ if has(Response::PostPeakRatio) => "more replicates or more moistures above the change point: every measured response, the curve's included, is fitted alike by the tied candidates"
            .to_string(),
        _ => "the post-peak curve (curve_csv): the measured responses do not separate them"
            .to_string(),
    }
}

/// The bootstrap of the named effect's parameters: samples resampled with
/// replacement within each moisture level, the law refitted each time.
pub(super) fn bootstrap(
    e: &Effect,
    res: &Residuals,
    noise: &Noise,
    model: &Model,
    opt: &Options,
) -> Parameters {
    let zero: Surfaces = [None; NR];
    let sur = model
        .cache
        .surfaces(e.kind)
        .map(|s| s.surfaces)
        .unwrap_or(zero);
    let wmax = res.wmax();
    let mut rng = ChaCha8Rng::seed_from_u64(opt.seed ^ 0xb007);
    let (mut t, mut r, mut m) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..opt.bootstrap {
        let mut idx = Vec::with_capacity(res.obs.len());
        // obs are stored level by level, so a level's samples are the
        // positions start..start + n
        let mut start = 0;
        for &n in &res.sizes {
            for _ in 0..n {
                idx.push(start + rng.gen_range(0..n));
            }
            start += n;
        }
        let (l, _) = fit_law(&res.stats_of(&idx), &sur, &noise.sig);
        t.push(l.threshold_pct);
        r.push(l.rate_per_pct);
        m.push(l.magnitude(wmax));
    }
    let iv = |est: f64, v: &mut Vec<f64>| Interval {
        estimate: est,
        lo: pct(v, 0.025),
        hi: pct(v, 0.975),
    };
    Parameters {
        threshold_pct: iv(e.law.threshold_pct, &mut t),
        rate_per_pct: iv(e.law.rate_per_pct, &mut r),
        wettest_magnitude: iv(e.law.magnitude(wmax), &mut m),
        resamples: opt.bootstrap,
    }
}
