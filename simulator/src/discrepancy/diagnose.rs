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

#![allow(clippy::needless_range_loop)] // k indexes parallel [_; NR] arrays

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF, FisherSnedecor};

use super::campaign::{Response, Surface, NR};
use super::measured::Measured;
use super::model::Model;
use super::DiscrepancyError;
use crate::effects::{Effect, EffectKind, MoistureLaw};

/// Evidence to name a candidate (2 ln scale).
pub const EVIDENCE_THRESHOLD: f64 = 10.0;
/// Margin over the runner-up to name it alone (2 ln scale).
pub const TIE_MARGIN: f64 = 6.0;
/// Family-wise level of the structure tests.
pub const STRUCTURE_ALPHA: f64 = 0.01;

/// Options of a diagnosis.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Cross-validation folds (default 5).
    pub folds: usize,
    /// Bootstrap resamples (default 200).
    pub bootstrap: usize,
    /// Seed of folds and bootstrap (default 1).
    pub seed: u64,
    /// Relative noise level for data without replicates (-).
    pub noise_cv: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            folds: 5,
            bootstrap: 200,
            seed: 1,
            noise_cv: None,
        }
    }
}

/// One structure test.
#[derive(Debug, Clone, Serialize)]
pub struct StructureTest {
    /// `moisture` or `length`.
    pub covariate: String,
    /// The response's column.
    pub response: String,
    /// The curve region.
    pub region: String,
    /// Test statistic.
    pub statistic: f64,
    /// p-value.
    pub p_value: f64,
}

/// Where and how much they disagree.
#[derive(Debug, Clone, Serialize)]
pub struct Disagreement {
    /// Whether the residuals are structured beyond noise.
    pub structured: bool,
    /// The covariate of the most significant test (`none` if unstructured).
    pub covariate: String,
    /// Its curve region.
    pub region: String,
    /// Its response column.
    pub response: String,
    /// The change point (% moisture): disagreement grows above it.
    pub change_point_pct: Option<f64>,
    /// Size: the mean relative residual at the wettest moisture (fraction).
    pub size: f64,
    /// The hinge slope (relative residual per % above the change point).
    pub slope_per_pct: Option<f64>,
    /// All tests.
    pub tests: Vec<StructureTest>,
    /// Set when an effect is named although no single structure test
    /// reaches the family-wise level: the two decisions are separate tests
    /// (the evidence pools every response), and this says so.
    pub note: Option<String>,
}

/// One candidate's fit and score.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    /// Effect name.
    pub effect: String,
    /// Fitted law on all data.
    pub law: MoistureLaw,
    /// Magnitude at the wettest moisture of the data.
    pub wettest_magnitude: f64,
    /// In-sample chi^2.
    pub chi2: f64,
    /// Held-out chi^2 (cross-validated).
    pub cv_chi2: f64,
    /// Parameters (2).
    pub parameters: usize,
    /// Score: `cv_chi2 + k ln n`.
    pub score: f64,
    /// Evidence against none: `score_none - score`.
    pub evidence: f64,
}

/// The gap between model and data. As in the paper (Figure 11), the
/// relative error is that of the mean at each measured moisture,
/// `|mean_i(y_i / Y_i) - 1|` (the ratio absorbs each sample's length),
/// averaged over the moistures.
#[derive(Debug, Clone, Serialize, Default)]
pub struct Gap {
    /// Mean over moistures of the relative error of the mean max load (fraction).
    pub mean_relative_error: f64,
    /// Mean over samples of `|y / Y - 1|` of the max load (fraction; includes the scatter).
    pub per_sample_mean_relative_error: f64,
    /// RMSE of the max load (N).
    pub rmse_n: f64,
    /// Mean relative error (of the moisture means) per response column (fraction).
    pub per_region: Vec<(String, f64)>,
    /// Systematic (noise-corrected) relative error per response column
    /// (fraction): `sqrt(max(0, mean_g[(m_g - 1)^2 - s_g^2 / n_g]))` over the
    /// moistures with at least two samples, `m_g` the mean of `y / Y`, `s_g`
    /// its sample sd. `(m_g - 1)^2` overstates the model's own error by the
    /// mean's variance `s_g^2 / n_g` on average; this removes it, so a model
    /// that is right on average scores about 0 rather than the noise floor.
    pub systematic_per_region: Vec<(String, f64)>,
    /// Mean relative error of the max load per moisture (%, fraction).
    pub per_moisture: Vec<(f64, f64)>,
    /// Noise floor of [`Gap::mean_relative_error`] (fraction): what a model
    /// that is right on average scores from the scatter of the moisture
    /// means alone, `mean_g[sqrt(2 / pi) s_g / sqrt(n_g)]` (the mean of
    /// `|N(0, s^2 / n)|`) over the moistures with at least two samples;
    /// `None` without replicates.
    pub noise_floor: Option<f64>,
}

/// A gap before that is under this many noise floors is not a gap the data
/// can show closing (see [`Diagnosis::gap_note`]).
pub const GAP_FLOORS: f64 = 2.0;

/// A 95 % interval.
#[derive(Debug, Clone, Serialize)]
pub struct Interval {
    /// Point estimate.
    pub estimate: f64,
    /// 2.5 percentile.
    pub lo: f64,
    /// 97.5 percentile.
    pub hi: f64,
}

/// The winner's parameters with bootstrap intervals.
#[derive(Debug, Clone, Serialize)]
pub struct Parameters {
    /// Threshold w0 (%).
    pub threshold_pct: Interval,
    /// Rate (1/%).
    pub rate_per_pct: Interval,
    /// Magnitude at the wettest moisture (-).
    pub wettest_magnitude: Interval,
    /// Bootstrap resamples used.
    pub resamples: usize,
}

/// The diagnosis.
#[derive(Debug, Clone, Serialize)]
pub struct Diagnosis {
    /// A library name, `none` or `undetermined`.
    pub effect: String,
    /// Tied candidates (for `undetermined`).
    pub tied: Vec<String>,
    /// The measurement that would separate the tied candidates.
    pub separating_measurement: Option<String>,
    /// Why (one line).
    pub reason: String,
    /// Best evidence, thresholds.
    pub evidence: serde_json::Value,
    /// Ranked candidates.
    pub candidates: Vec<Candidate>,
    /// The named effect's parameters.
    pub parameters: Option<Parameters>,
    /// Noise level per response (log sd), `null` if unknown.
    pub noise: Vec<(String, Option<f64>)>,
    /// Where they disagree.
    pub disagreement: Disagreement,
    /// Gap of the current model.
    pub gap_before: Gap,
    /// Gap of the augmented model (the named effect, or for `undetermined`
    /// the best tied candidate; equal to before for `none`).
    pub gap_after: Gap,
    /// Set when an effect is named but the max-load gap before is under
    /// [`GAP_FLOORS`] times its noise floor: the data then show no max-load
    /// gap to close, and the note names the response whose gap did close.
    pub gap_note: Option<String>,
    /// The effect the augmented model carries.
    #[serde(skip)]
    pub augmented: Option<Effect>,
    /// Per-sample residuals before/after of the max load (moisture, before, after).
    #[serde(skip)]
    pub residual_points: Vec<(f64, f64, f64)>,
}

struct Obs {
    group: usize,
    w: f64,
    len: Option<f64>,
    speed: Option<f64>,
    // per response: (log residual, baseline prediction, measured)
    r: [Option<(f64, f64, f64)>; NR],
}

/// Group-level sums for fitting: per group, per response (n, sum r).
#[derive(Clone)]
struct Stats {
    w: Vec<f64>,
    n: Vec<[f64; NR]>,
    s: Vec<[f64; NR]>,
    ss: Vec<[f64; NR]>,
}

fn stats(obs: &[Obs], idx: &[usize], groups: usize, gw: &[f64]) -> Stats {
    let mut st = Stats {
        w: gw.to_vec(),
        n: vec![[0.0; NR]; groups],
        s: vec![[0.0; NR]; groups],
        ss: vec![[0.0; NR]; groups],
    };
    for &i in idx {
        let o = &obs[i];
        for k in 0..NR {
            if let Some((r, _, _)) = o.r[k] {
                st.n[o.group][k] += 1.0;
                st.s[o.group][k] += r;
                st.ss[o.group][k] += r * r;
            }
        }
    }
    st
}

type Surfaces = [Option<Surface>; NR];

fn chi2_of(st: &Stats, sur: &Surfaces, sig: &[f64; NR], law: &MoistureLaw) -> f64 {
    let mut c = 0.0;
    for g in 0..st.w.len() {
        let m = law.magnitude(st.w[g]);
        for k in 0..NR {
            if st.n[g][k] == 0.0 || sig[k] <= 0.0 {
                continue;
            }
            let l = sur[k].map(|s| s.eval(m)).unwrap_or(0.0);
            // sum (r - l)^2 = ss - 2 l s + n l^2
            c += (st.ss[g][k] - 2.0 * l * st.s[g][k] + st.n[g][k] * l * l) / (sig[k] * sig[k]);
        }
    }
    c
}

fn law_of(w0: f64, mwet: f64, wmax: f64) -> MoistureLaw {
    MoistureLaw {
        threshold_pct: w0,
        rate_per_pct: mwet / (wmax - w0).max(1e-6),
    }
}

/// Fits (w0, wettest magnitude) by grid + golden section.
fn fit_law(st: &Stats, sur: &Surfaces, sig: &[f64; NR]) -> (MoistureLaw, f64) {
    let wmin = st.w.iter().cloned().fold(f64::INFINITY, f64::min);
    let wmax = st.w.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let mut best = (
        law_of(wmin, 0.0, wmax),
        chi2_of(st, sur, sig, &law_of(wmin, 0.0, wmax)),
    );
    let mut w0 = wmin - 3.0;
    while w0 < wmax - 0.05 {
        for j in 1..=40 {
            let law = law_of(w0, j as f64 * 0.025, wmax);
            let c = chi2_of(st, sur, sig, &law);
            if c < best.1 {
                best = (law, c);
            }
        }
        w0 += 0.1;
    }
    // golden refinement of the wettest magnitude at the best w0
    let w0 = best.0.threshold_pct;
    let mw = best.0.rate_per_pct * (wmax - w0);
    let (mut a, mut b) = ((mw - 0.025).max(0.0), (mw + 0.025).min(1.0));
    let gr = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..30 {
        let c = b - gr * (b - a);
        let d = a + gr * (b - a);
        if chi2_of(st, sur, sig, &law_of(w0, c, wmax)) < chi2_of(st, sur, sig, &law_of(w0, d, wmax))
        {
            b = d;
        } else {
            a = c;
        }
    }
    let law = law_of(w0, 0.5 * (a + b), wmax);
    let c = chi2_of(st, sur, sig, &law);
    if c < best.1 {
        (law, c)
    } else {
        best
    }
}

fn pct(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    if v.is_empty() {
        return f64::NAN;
    }
    let x = q * (v.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    if i + 1 < v.len() {
        v[i] * (1.0 - f) + v[i + 1] * f
    } else {
        v[i]
    }
}

fn gap(obs: &[Obs], groups: &[f64], adj: &dyn Fn(&Obs, usize) -> f64) -> Gap {
    let mut g = Gap::default();
    // per group and response: (sum of y/p, count)
    let mut ratio = vec![[(0.0, 0usize); NR]; groups.len()];
    let mut ratio2 = vec![[0.0; NR]; groups.len()];
    let (mut se, mut abs_sum, mut n0) = (0.0, 0.0, 0usize);
    for o in obs {
        for k in 0..NR {
            if let Some((_, pred, y)) = o.r[k] {
                let p = pred * adj(o, k).exp();
                ratio[o.group][k].0 += y / p;
                ratio[o.group][k].1 += 1;
                ratio2[o.group][k] += (y / p).powi(2);
                if k == 0 {
                    se += (y - p).powi(2);
                    abs_sum += (y / p - 1.0).abs();
                    n0 += 1;
                }
            }
        }
    }
    // per moisture with at least two samples: the mean m of y / Y and the
    // variance of that mean, s^2 / n
    let moments = |k: usize| -> Vec<(f64, f64)> {
        ratio
            .iter()
            .zip(&ratio2)
            .filter(|(r, _)| r[k].1 > 1)
            .map(|(r, r2)| {
                let n = r[k].1 as f64;
                let m = r[k].0 / n;
                (m, ((r2[k] - n * m * m) / (n - 1.0)).max(0.0) / n)
            })
            .collect()
    };
    let mean = |e: Vec<f64>| (!e.is_empty()).then(|| e.iter().sum::<f64>() / e.len() as f64);
    let systematic = |k: usize| -> Option<f64> {
        mean(
            moments(k)
                .into_iter()
                .map(|(m, v)| (m - 1.0).powi(2) - v)
                .collect(),
        )
        .map(|e| e.max(0.0).sqrt())
    };
    let mean_err = |k: usize| -> Option<f64> {
        mean(
            ratio
                .iter()
                .filter(|r| r[k].1 > 0)
                .map(|r| (r[k].0 / r[k].1 as f64 - 1.0).abs())
                .collect(),
        )
    };
    g.mean_relative_error = mean_err(0).unwrap_or(f64::NAN);
    g.noise_floor = mean(
        moments(0)
            .into_iter()
            .map(|(_, v)| (2.0 / std::f64::consts::PI * v).sqrt())
            .collect(),
    );
    g.per_sample_mean_relative_error = abs_sum / n0.max(1) as f64;
    g.rmse_n = (se / n0.max(1) as f64).sqrt();
    for r in Response::ALL {
        if let Some(e) = mean_err(r.index()) {
            g.per_region.push((r.column().to_string(), e));
        }
        if let Some(e) = systematic(r.index()) {
            g.systematic_per_region.push((r.column().to_string(), e));
        }
    }
    for (gi, r) in ratio.iter().enumerate() {
        if r[0].1 > 0 {
            g.per_moisture
                .push((groups[gi], (r[0].0 / r[0].1 as f64 - 1.0).abs()));
        }
    }
    g
}

/// Fewest moisture levels a diagnosis accepts: a threshold-linear moisture
/// law has two parameters, so with fewer levels any offset fits exactly and
/// no moisture effect can be told from a constant one.
pub const MIN_MOISTURE_LEVELS: usize = 3;

/// Checks that `data` can be diagnosed against `model` (call it before
/// [`diagnose`]): at least [`MIN_MOISTURE_LEVELS`] moisture levels, and a
/// positive, finite baseline max load at every sample (a model's linear
/// moisture law turns negative far outside the moistures it was fitted
/// to). Errors name the file, line and values.
pub fn check_inputs(data: &Measured, model: &Model) -> Result<(), DiscrepancyError> {
    let groups = data.groups();
    if groups.len() < MIN_MOISTURE_LEVELS {
        let levels: Vec<String> = groups.iter().map(|g| format!("{} %", g.0)).collect();
        return Err(DiscrepancyError::Format {
            path: data.origin.clone(),
            why: format!(
                "{} moisture level(s) ({}): fitting a moisture law needs at least {MIN_MOISTURE_LEVELS}",
                groups.len(),
                levels.join(", ")
            ),
        });
    }
    for s in &data.samples {
        let p = model.predict(Response::MaxLoad, s.moisture_pct, s.length_mm);
        if !p.is_some_and(|p| p.is_finite() && p > 0.0) {
            return Err(DiscrepancyError::Row {
                path: data.origin.clone(),
                line: s.line,
                why: format!(
                    "the model `{}` predicts no positive max load at moisture {} %{} (predicted: {}): the moisture lies outside the range its laws hold for",
                    model.dir.display(),
                    s.moisture_pct,
                    s.length_mm.map(|l| format!(", length {l} mm")).unwrap_or_default(),
                    p.map(|p| format!("{p:.3} N")).unwrap_or_else(|| "none".into())
                ),
            });
        }
    }
    Ok(())
}

/// Runs the diagnosis of `data` against `model` (after [`check_inputs`]).
pub fn diagnose(data: &Measured, model: &Model, opt: &Options) -> Diagnosis {
    let grp = data.groups();
    let gw: Vec<f64> = grp.iter().map(|g| g.0).collect();
    let mut obs: Vec<Obs> = Vec::new();
    for (gi, (_, idx)) in grp.iter().enumerate() {
        for &i in idx {
            let s = &data.samples[i];
            let mut r = [None; NR];
            for resp in Response::ALL {
                if let (Some(y), Some(p)) = (
                    s.y[resp.index()],
                    model.predict(resp, s.moisture_pct, s.length_mm),
                ) {
                    r[resp.index()] = Some(((y / p).ln(), p, y));
                }
            }
            obs.push(Obs {
                group: gi,
                w: s.moisture_pct,
                len: s.length_mm,
                speed: s.speed_mm_per_min,
                r,
            });
        }
    }
    let all: Vec<usize> = (0..obs.len()).collect();
    let st = stats(&obs, &all, gw.len(), &gw);
    // noise
    let mut sig = [0.0; NR];
    let mut dfw = [0.0; NR];
    let mut noise = Vec::new();
    for resp in Response::ALL {
        let k = resp.index();
        let (mut ssw, mut df) = (0.0, 0.0);
        for g in 0..gw.len() {
            let n = st.n[g][k];
            if n > 1.0 {
                ssw += st.ss[g][k] - st.s[g][k] * st.s[g][k] / n;
                df += n - 1.0;
            }
        }
        let present = st.n.iter().any(|n| n[k] > 0.0);
        if df >= 2.0 {
            sig[k] = (ssw / df).max(0.0).sqrt().max(1e-6);
            dfw[k] = df;
        } else if let (true, Some(cv)) = (present, opt.noise_cv) {
            sig[k] = cv;
        }
        noise.push((
            resp.column().to_string(),
            (present && sig[k] > 0.0).then_some(sig[k]),
        ));
    }
    // structure tests
    let mut tests = Vec::new();
    for resp in Response::ALL {
        let k = resp.index();
        if sig[k] <= 0.0 {
            continue;
        }
        let g_used: Vec<usize> = (0..gw.len()).filter(|&g| st.n[g][k] > 0.0).collect();
        let x2: f64 = g_used
            .iter()
            .map(|&g| st.s[g][k] * st.s[g][k] / st.n[g][k])
            .sum::<f64>()
            / (sig[k] * sig[k]);
        let gcount = g_used.len() as f64;
        let p = if !x2.is_finite() {
            // statrs panics on a non-finite argument
            f64::NAN
        } else if dfw[k] >= 2.0 {
            FisherSnedecor::new(gcount, dfw[k])
                .map(|d| 1.0 - d.cdf(x2 / gcount))
                .unwrap_or(f64::NAN)
        } else {
            ChiSquared::new(gcount)
                .map(|d| 1.0 - d.cdf(x2))
                .unwrap_or(f64::NAN)
        };
        tests.push(StructureTest {
            covariate: "moisture".into(),
            response: resp.column().into(),
            region: resp.region().into(),
            statistic: x2 / gcount,
            p_value: p,
        });
        // length and loading speed (log), within moisture groups
        for (name, cov) in [
            ("length", &(|o: &Obs| o.len) as &dyn Fn(&Obs) -> Option<f64>),
            ("loading speed", &|o: &Obs| o.speed.map(f64::ln)),
        ] {
            let pts: Vec<(f64, f64)> = obs
                .iter()
                .filter_map(|o| {
                    let (r, _, _) = o.r[k]?;
                    let l = cov(o)?;
                    Some((l, r - st.s[o.group][k] / st.n[o.group][k]))
                })
                .collect();
            if pts.len() > 3 && dfw[k] >= 3.0 {
                let lm = pts.iter().map(|p| p.0).sum::<f64>() / pts.len() as f64;
                let sxx: f64 = pts.iter().map(|p| (p.0 - lm).powi(2)).sum();
                if sxx > 1e-9 {
                    let b = pts.iter().map(|p| (p.0 - lm) * p.1).sum::<f64>() / sxx;
                    let t = b / (sig[k] / sxx.sqrt());
                    let p = crate::stats::t_two_sided_p(t, dfw[k] - 1.0).unwrap_or(f64::NAN);
                    tests.push(StructureTest {
                        covariate: name.into(),
                        response: resp.column().into(),
                        region: resp.region().into(),
                        statistic: t,
                        p_value: p,
                    });
                }
            }
        }
    }
    let ntests = tests.len().max(1) as f64;
    let most = tests
        .iter()
        .filter(|t| t.p_value.is_finite())
        .min_by(|a, b| a.p_value.total_cmp(&b.p_value))
        .cloned();
    let most = most.as_ref();
    let structured = most.is_some_and(|t| t.p_value < STRUCTURE_ALPHA / ntests);
    // change point on the most structured response (moisture hinge)
    let kk = most
        .and_then(|t| Response::ALL.iter().find(|r| r.column() == t.response))
        .map(|r| r.index())
        .unwrap_or(0);
    let means: Vec<(f64, f64, f64)> = (0..gw.len())
        .filter(|&g| st.n[g][kk] > 0.0)
        .map(|g| (gw[g], st.s[g][kk] / st.n[g][kk], st.n[g][kk]))
        .collect();
    let mut hinge: Option<(f64, f64, f64)> = None; // (w0, c, sse)
    if means.len() >= 3 {
        let wlo = means[0].0;
        let whi = means[means.len() - 1].0;
        let mut w0 = wlo - 1.0;
        while w0 < whi {
            let (mut sxy, mut sxx) = (0.0, 0.0);
            for &(w, r, n) in &means {
                let x = (w - w0).max(0.0);
                sxy += n * x * r;
                sxx += n * x * x;
            }
            if sxx > 0.0 {
                let c = sxy / sxx;
                let sse: f64 = means
                    .iter()
                    .map(|&(w, r, n)| n * (r - c * (w - w0).max(0.0)).powi(2))
                    .sum();
                if hinge.is_none_or(|h| sse < h.2) {
                    hinge = Some((w0, c, sse));
                }
            }
            w0 += 0.05;
        }
    }
    let size = means.last().map(|m| m.1.exp() - 1.0).unwrap_or(0.0);
    let mut disagreement = Disagreement {
        structured,
        covariate: if structured {
            most.map(|t| t.covariate.clone()).unwrap_or_default()
        } else {
            "none".into()
        },
        // (no structure test could run: no replicates and no --noise-cv)
        region: most.map_or_else(|| "none".into(), |t| t.region.clone()),
        response: most.map_or_else(|| "none".into(), |t| t.response.clone()),
        change_point_pct: hinge.map(|h| h.0),
        size,
        slope_per_pct: hinge.map(|h| h.1),
        tests,
        note: None,
    };
    // candidates
    let noise_known = sig.iter().zip(&st.n[0]).any(|(s, _)| *s > 0.0) && sig[0] > 0.0;
    let nres: f64 = (0..NR)
        .filter(|&k| sig[k] > 0.0)
        .map(|k| st.n.iter().map(|n| n[k]).sum::<f64>())
        .sum();
    let folds = opt.folds.clamp(2, obs.len().max(2));
    let mut order: Vec<usize> = all.clone();
    {
        use rand::seq::SliceRandom;
        let mut rng = ChaCha8Rng::seed_from_u64(opt.seed);
        order.shuffle(&mut rng);
    }
    let fold_of: Vec<usize> = {
        let mut f = vec![0; obs.len()];
        for (pos, &i) in order.iter().enumerate() {
            f[i] = pos % folds;
        }
        f
    };
    let none_law = MoistureLaw {
        threshold_pct: 0.0,
        rate_per_pct: 0.0,
    };
    let zero: Surfaces = [None; NR];
    let score_none = chi2_of(&st, &zero, &sig, &none_law);
    let mut cands: Vec<(EffectKind, Candidate)> = Vec::new();
    let wmax = gw.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if noise_known {
        for e in EffectKind::ALL {
            let Some(sur) = model.cache.surfaces(e).map(|s| s.surfaces) else {
                continue;
            };
            let (law, chi2) = fit_law(&st, &sur, &sig);
            let mut cv = 0.0;
            for f in 0..folds {
                let train: Vec<usize> = all.iter().cloned().filter(|&i| fold_of[i] != f).collect();
                let test: Vec<usize> = all.iter().cloned().filter(|&i| fold_of[i] == f).collect();
                let (l, _) = fit_law(&stats(&obs, &train, gw.len(), &gw), &sur, &sig);
                cv += chi2_of(&stats(&obs, &test, gw.len(), &gw), &sur, &sig, &l);
            }
            let score = cv + 2.0 * nres.max(1.0).ln();
            cands.push((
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
    cands.sort_by(|a, b| b.1.evidence.total_cmp(&a.1.evidence));
    let best = cands
        .first()
        .map(|c| c.1.evidence)
        .unwrap_or(f64::NEG_INFINITY);
    let tied: Vec<&(EffectKind, Candidate)> = cands
        .iter()
        .filter(|c| c.1.evidence >= EVIDENCE_THRESHOLD && best - c.1.evidence < TIE_MARGIN)
        .collect();
    let (effect, reason, augmented) = if !noise_known {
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
        let (k, c) = &cands[0];
        (
            k.name().to_string(),
            format!(
                "evidence {:.1} >= {EVIDENCE_THRESHOLD}, ahead of the runner-up by {:.1} >= {TIE_MARGIN}",
                c.evidence,
                c.evidence - cands.get(1).map(|x| x.1.evidence).unwrap_or(0.0)
            ),
            Some(Effect { kind: *k, law: c.law }),
        )
    };
    if augmented.is_some() && !disagreement.structured {
        // named on the pooled evidence while no single test reaches the
        // family-wise level: give the leading test's covariate, and say why
        if let Some(t) = most {
            disagreement.covariate = t.covariate.clone();
            disagreement.note = Some(format!(
                "no single structure test reaches the family-wise level (smallest p = {:.2e} \
                 for {} along {}, against {:.1e} = {STRUCTURE_ALPHA} / {} tests); the \
                 cross-validated evidence pools every response and clears its threshold",
                t.p_value,
                t.response,
                t.covariate,
                STRUCTURE_ALPHA / ntests,
                ntests
            ));
        }
    }
    // separating measurement for ties
    let separating = (tied.len() > 1).then(|| {
        let mut scores: Vec<(Response, f64)> = Response::ALL
            .iter()
            .map(|&r| {
                let mut d = 0.0_f64;
                for a in &tied {
                    for b in &tied {
                        let sa = model
                            .cache
                            .surfaces(a.0)
                            .and_then(|s| s.surfaces[r.index()]);
                        let sb = model
                            .cache
                            .surfaces(b.0)
                            .and_then(|s| s.surfaces[r.index()]);
                        if let (Some(sa), Some(sb)) = (sa, sb) {
                            let x: f64 = gw
                                .iter()
                                .map(|&w| {
                                    (sa.eval(a.1.law.magnitude(w)) - sb.eval(b.1.law.magnitude(w)))
                                        .abs()
                                })
                                .fold(0.0, f64::max);
                            d = d.max(x);
                        }
                    }
                }
                (r, d)
            })
            .collect();
        scores.sort_by(|a, b| b.1.total_cmp(&a.1));
        let missing: Vec<&(Response, f64)> = scores.iter().filter(|(r, _)| !data.has(*r)).collect();
        match missing.first() {
            Some((r, d)) if *d > 0.02 => format!(
                "{} ({}): the tied candidates' fitted predictions differ by up to {:.0} % there",
                r.column(),
                r.region(),
                d * 100.0
            ),
            _ if data.has(Response::PostPeakRatio) => "more replicates or more moistures above the change point: every measured response, the curve's included, is fitted alike by the tied candidates"
                .to_string(),
            _ => "the post-peak curve (curve_csv): the measured responses do not separate them"
                .to_string(),
        }
    });
    // bootstrap
    let parameters = match (&augmented, effect.as_str()) {
        (Some(e), name) if name != "undetermined" => {
            let sur = model
                .cache
                .surfaces(e.kind)
                .map(|s| s.surfaces)
                .unwrap_or(zero);
            let mut rng = ChaCha8Rng::seed_from_u64(opt.seed ^ 0xb007);
            let (mut t, mut r, mut m) = (Vec::new(), Vec::new(), Vec::new());
            for _ in 0..opt.bootstrap {
                let mut idx = Vec::with_capacity(obs.len());
                // obs are stored group by group, so a group's samples are
                // the positions start..start + n
                let mut start = 0;
                for (_, members) in &grp {
                    let n = members.len();
                    for _ in 0..n {
                        idx.push(start + rng.gen_range(0..n));
                    }
                    start += n;
                }
                let (l, _) = fit_law(&stats(&obs, &idx, gw.len(), &gw), &sur, &sig);
                t.push(l.threshold_pct);
                r.push(l.rate_per_pct);
                m.push(l.magnitude(wmax));
            }
            let iv = |est: f64, v: &mut Vec<f64>| Interval {
                estimate: est,
                lo: pct(v, 0.025),
                hi: pct(v, 0.975),
            };
            Some(Parameters {
                threshold_pct: iv(e.law.threshold_pct, &mut t),
                rate_per_pct: iv(e.law.rate_per_pct, &mut r),
                wettest_magnitude: iv(e.law.magnitude(wmax), &mut m),
                resamples: opt.bootstrap,
            })
        }
        _ => None,
    };
    let gap_before = gap(&obs, &gw, &|_, _| 0.0);
    let adj = |o: &Obs, k: usize| -> f64 {
        match &augmented {
            Some(e) => model
                .cache
                .surfaces(e.kind)
                .and_then(|s| s.surfaces[k])
                .map(|s| s.eval(e.law.magnitude(o.w)))
                .unwrap_or(0.0),
            None => 0.0,
        }
    };
    let gap_after = gap(&obs, &gw, &adj);
    let gap_note = match (&augmented, gap_before.noise_floor) {
        (Some(_), Some(floor)) if gap_before.mean_relative_error < GAP_FLOORS * floor => {
            let region = gap_before
                .systematic_per_region
                .iter()
                .zip(&gap_after.systematic_per_region)
                .max_by(|a, b| (a.0 .1 - a.1 .1).total_cmp(&(b.0 .1 - b.1 .1)));
            let closed = match region {
                Some(((r, b), (_, a))) if b > a => format!(
                    "; the largest reduction is in `{r}`, systematic (noise-corrected) gap {:.2} % -> {:.2} %",
                    100.0 * b,
                    100.0 * a
                ),
                _ => String::new(),
            };
            Some(format!(
                "the max-load gap before ({:.2} %) is under {GAP_FLOORS} times the noise floor of the \
                 moisture means ({:.2} %): the data show no max-load gap to close, so its halving \
                 is not evidence either way{closed}",
                100.0 * gap_before.mean_relative_error,
                100.0 * floor
            ))
        }
        _ => None,
    };
    let residual_points = obs
        .iter()
        .filter_map(|o| {
            let (_, p, y) = o.r[0]?;
            Some((o.w, y / p - 1.0, y / (p * adj(o, 0).exp()) - 1.0))
        })
        .collect();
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
            "score_none": score_none,
            "residuals": nres,
        }),
        candidates: cands.into_iter().map(|c| c.1).collect(),
        parameters,
        noise,
        disagreement,
        gap_before,
        gap_after,
        gap_note,
        augmented,
        residual_points,
    }
}
