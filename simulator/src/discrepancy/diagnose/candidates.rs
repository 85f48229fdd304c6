//! The candidates: every mapping of every effect in the cache fitted
//! ([`super::fit`]) and scored against the offsets-only baseline, the
//! measurement that would separate tied candidates, and the bootstrap of
//! the winner's parameters.
//!
//! **Evidence** of a mapping `v`: `E_v = -2 ln L_N + 2 ln L_v - 2 ln n`
//! (BIC's penalty for the law's two parameters, `n` the residuals scored);
//! of an effect `e` with `V_e` mappings in the cache: `E_e = max_v E_v -
//! 2 ln V_e` (the choice among its mappings, a uniform prior over them).
//! The slope alternative: `E_s = Q_N - Q_s - K ln n`, `K` the responses
//! with a slope. All on the `2 ln` (likelihood-ratio) scale of Kass &
//! Raftery (1995).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::fit::{self, Fit, Grid, Means};
use super::law::{pct, Residuals};
use super::structure::Noise;
use super::types::{Interval, Options, Parameters};
use crate::discrepancy::model::Model;
use crate::discrepancy::sensitivity::{Response, Surface, NR};
use crate::effects::{Effect, EffectKind, Mapping};
use crate::measured::MeasuredSet;

/// The mappings a diagnosis scores, with their surfaces.
pub(super) struct Scorer {
    /// Every mapping of the cache with its surfaces.
    pub mappings: Vec<(Mapping, [Option<Surface>; NR])>,
    /// The residuals scored (BIC's `n`).
    pub n: f64,
}

/// One scored mapping.
#[derive(Debug, Clone)]
pub(super) struct Scored {
    /// The mapping.
    pub mapping: Mapping,
    /// Its fit.
    pub fit: Fit,
    /// Its evidence `E_v`.
    pub evidence: f64,
}

/// One effect: its best mapping (index into [`Scores::all`]) and `E_e`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Ranked {
    /// The effect.
    pub kind: EffectKind,
    /// Index of its best mapping in [`Scores::all`].
    pub best: usize,
    /// Its evidence `E_e`.
    pub evidence: f64,
}

/// The scores of one data set.
#[derive(Debug, Clone)]
pub(super) struct Scores {
    /// The offsets-only fit.
    pub none: Fit,
    /// Every mapping, in the scorer's order.
    pub all: Vec<Scored>,
    /// The effects, best evidence first.
    pub ranked: Vec<Ranked>,
    /// The slope alternative: its evidence, quadratic form and slopes.
    pub slope: (f64, f64, [f64; NR]),
}

impl Scores {
    /// The best effect's evidence (`-inf` without candidates).
    pub fn best(&self) -> f64 {
        self.ranked
            .first()
            .map(|r| r.evidence)
            .unwrap_or(f64::NEG_INFINITY)
    }

    /// The evidence of effect `kind` (`-inf` if not scored).
    pub fn of(&self, kind: EffectKind) -> f64 {
        self.ranked
            .iter()
            .find(|r| r.kind == kind)
            .map(|r| r.evidence)
            .unwrap_or(f64::NEG_INFINITY)
    }

    /// The effect's best mapping's scored entry.
    pub fn scored(&self, r: &Ranked) -> &Scored {
        &self.all[r.best]
    }
}

impl Scorer {
    /// The scorer of every mapping in the model's cache; `n` residuals.
    pub fn new(model: &Model, n: f64) -> Self {
        let mappings = model
            .cache
            .mappings()
            .into_iter()
            .filter_map(|m| Some((m, model.cache.mapping_surfaces(m)?.surfaces)))
            .collect();
        Scorer {
            mappings,
            n: n.max(1.0),
        }
    }

    /// How many mappings effect `kind` has.
    fn count(&self, kind: EffectKind) -> usize {
        self.mappings.iter().filter(|m| m.0.kind == kind).count()
    }

    /// Scores the mappings of `only` (every effect if empty) on `means`.
    pub fn score(&self, means: &Means, grid: Grid, only: &[EffectKind]) -> Scores {
        let none = fit::offsets(means);
        let l_none = none.total();
        let pen = 2.0 * self.n.ln();
        let all: Vec<Scored> = self
            .mappings
            .iter()
            .filter(|(m, _)| only.is_empty() || only.contains(&m.kind))
            .map(|(m, sur)| {
                let f = fit::fit(means, sur, grid);
                Scored {
                    mapping: *m,
                    evidence: l_none - f.total() - pen,
                    fit: f,
                }
            })
            .collect();
        let mut ranked: Vec<Ranked> = Vec::new();
        for (i, s) in all.iter().enumerate() {
            let e = s.evidence - 2.0 * (self.count(s.mapping.kind).max(1) as f64).ln();
            match ranked.iter_mut().find(|r| r.kind == s.mapping.kind) {
                Some(r) if e > r.evidence => {
                    r.best = i;
                    r.evidence = e;
                }
                Some(_) => {}
                None => ranked.push(Ranked {
                    kind: s.mapping.kind,
                    best: i,
                    evidence: e,
                }),
            }
        }
        ranked.sort_by(|a, b| b.evidence.total_cmp(&a.evidence));
        let (q_slope, slopes) = fit::slope(means);
        let k = (0..NR).filter(|&k| means.used(k)).count() as f64;
        let slope = (none.q() - q_slope - k * self.n.ln(), q_slope, slopes);
        Scores {
            none,
            all,
            ranked,
            slope,
        }
    }

    /// The surfaces of mapping `m`.
    pub fn surfaces(&self, m: Mapping) -> [Option<Surface>; NR] {
        self.mappings
            .iter()
            .find(|x| x.0 == m)
            .map(|x| x.1)
            .unwrap_or([None; NR])
    }
}

/// The group means of `res` restricted to the samples `idx` with the noise
/// `noise` (weights `n / sigma^2`; 0 where the noise is unknown).
pub(super) fn means_of(res: &Residuals, idx: &[usize], noise: &Noise) -> Means {
    let st = res.stats_of(idx);
    let mut r = vec![[0.0; NR]; res.gw.len()];
    let mut wt = vec![[0.0; NR]; res.gw.len()];
    for g in 0..res.gw.len() {
        for k in 0..NR {
            let n = st.n[g][k];
            if n > 0.0 && noise.sig[k] > 0.0 {
                r[g][k] = st.s[g][k] / n;
                wt[g][k] = n / (noise.sig[k] * noise.sig[k]);
            }
        }
    }
    Means {
        w: res.gw.clone(),
        r,
        wt,
    }
}

/// The largest difference over the levels `gw` between the fitted log
/// predictions of response `r` of any two of the scored mappings `tied`.
fn spread(tied: &[&Scored], sc: &Scorer, gw: &[f64], r: Response) -> f64 {
    let k = r.index();
    let mut d = 0.0_f64;
    for a in tied {
        for b in tied {
            let (sa, sb) = (sc.surfaces(a.mapping)[k], sc.surfaces(b.mapping)[k]);
            if sa.is_none() || sb.is_none() {
                continue;
            }
            let x: f64 = gw
                .iter()
                .map(|&w| {
                    let pa = fit::predict(&a.fit.parts[k], sa.as_ref(), a.fit.law.magnitude(w));
                    let pb = fit::predict(&b.fit.parts[k], sb.as_ref(), b.fit.law.magnitude(w));
                    (pa - pb).abs()
                })
                .fold(0.0, f64::max);
            d = d.max(x);
        }
    }
    d
}

/// The measurement that would best separate tied candidates: the missing
/// response on which their fitted predictions differ most, else more data
/// or the curve.
pub(super) fn separating_measurement(
    tied: &[&Scored],
    sc: &Scorer,
    gw: &[f64],
    data: &MeasuredSet,
) -> String {
    let has = |r: Response| data.samples.iter().any(|s| r.of(s).is_some());
    let mut scores: Vec<(Response, f64)> = Response::ALL
        .iter()
        .map(|&r| (r, spread(tied, sc, gw, r)))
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
        _ if has(Response::PostPeakRatio) => {
            let (r, d) = scores[0];
            format!(
                "more replicates or more moistures above the change point: every measured response, the curve's included, is fitted alike by the tied candidates (largest difference {:.1} %, in {})",
                100.0 * d,
                r.column()
            )
        }
        _ => "the post-peak curve (curve_csv): the measured responses do not separate them"
            .to_string(),
    }
}

/// The bootstrap of the named effect's parameters: samples resampled with
/// replacement within each moisture level, the mapping's law refitted each
/// time.
pub(super) fn bootstrap(
    e: &Effect,
    res: &Residuals,
    noise: &Noise,
    sc: &Scorer,
    opt: &Options,
) -> Parameters {
    let sur = sc.surfaces(e.mapping());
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
        let l = fit::fit(&means_of(res, &idx, noise), &sur, fit::COARSE).law;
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
