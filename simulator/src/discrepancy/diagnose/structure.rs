//! The noise level and the structure of the residuals: where model and
//! data disagree beyond noise, and the change point.

#![allow(clippy::needless_range_loop)] // k indexes parallel [_; NR] arrays

use statrs::distribution::{ChiSquared, ContinuousCDF, FisherSnedecor};

use super::law::{Obs, Residuals};
use super::types::{Disagreement, StructureTest, STRUCTURE_ALPHA};
use crate::discrepancy::sensitivity::{Response, NR};

/// The noise level per response.
pub(super) struct Noise {
    /// The log sd (0: unknown).
    pub sig: [f64; NR],
    /// Its degrees of freedom (0: given, not estimated).
    pub dfw: [f64; NR],
    /// Per response column, the level where known (for the report).
    pub per_response: Vec<(String, Option<f64>)>,
}

impl Noise {
    /// The pooled within-moisture standard deviation of the residuals, on
    /// `sum (n_g - 1)` degrees of freedom (at least 2), else `noise_cv`
    /// where the response is measured.
    pub fn estimate(res: &Residuals, noise_cv: Option<f64>) -> Self {
        let st = &res.st;
        let mut sig = [0.0; NR];
        let mut dfw = [0.0; NR];
        let mut per_response = Vec::new();
        for resp in Response::ALL {
            let k = resp.index();
            let (mut ssw, mut df) = (0.0, 0.0);
            for g in 0..res.gw.len() {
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
            } else if let (true, Some(cv)) = (present, noise_cv) {
                sig[k] = cv;
            }
            per_response.push((
                resp.column().to_string(),
                (present && sig[k] > 0.0).then_some(sig[k]),
            ));
        }
        Noise {
            sig,
            dfw,
            per_response,
        }
    }

    /// Whether the noise of the max load (and so of a claim) is known.
    pub fn known(&self) -> bool {
        self.sig.iter().any(|s| *s > 0.0) && self.sig[0] > 0.0
    }
}

/// The structure tests of every response with a known noise level.
fn tests(res: &Residuals, noise: &Noise) -> Vec<StructureTest> {
    let (st, sig, dfw) = (&res.st, &noise.sig, &noise.dfw);
    let mut tests = Vec::new();
    for resp in Response::ALL {
        let k = resp.index();
        if sig[k] <= 0.0 {
            continue;
        }
        // along moisture: the group means against their common weighted
        // mean (the offset is a nuisance, not structure)
        let g_used: Vec<usize> = (0..res.gw.len()).filter(|&g| st.n[g][k] > 0.0).collect();
        let ntot: f64 = g_used.iter().map(|&g| st.n[g][k]).sum();
        let grand = g_used.iter().map(|&g| st.s[g][k]).sum::<f64>() / ntot.max(1.0);
        let x2: f64 = g_used
            .iter()
            .map(|&g| st.n[g][k] * (st.s[g][k] / st.n[g][k] - grand).powi(2))
            .sum::<f64>()
            / (sig[k] * sig[k]);
        let gcount = (g_used.len() as f64 - 1.0).max(1.0);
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
            if let Some(t) = slope_test(res, noise, k, cov) {
                tests.push(StructureTest {
                    covariate: name.into(),
                    response: resp.column().into(),
                    region: resp.region().into(),
                    statistic: t.0,
                    p_value: t.1,
                });
            }
        }
    }
    tests
}

/// The t test `(t, p)` of the slope of response `k`'s residuals on the
/// covariate `cov` after the moisture-group means are removed (none with
/// 3 or fewer points, under 3 degrees of freedom or no spread).
fn slope_test(
    res: &Residuals,
    noise: &Noise,
    k: usize,
    cov: &dyn Fn(&Obs) -> Option<f64>,
) -> Option<(f64, f64)> {
    let st = &res.st;
    let pts: Vec<(f64, f64)> = res
        .obs
        .iter()
        .filter_map(|o| {
            let (r, _, _) = o.r[k]?;
            let l = cov(o)?;
            Some((l, r - st.s[o.group][k] / st.n[o.group][k]))
        })
        .collect();
    if !(pts.len() > 3 && noise.dfw[k] >= 3.0) {
        return None;
    }
    let lm = pts.iter().map(|p| p.0).sum::<f64>() / pts.len() as f64;
    let sxx: f64 = pts.iter().map(|p| (p.0 - lm).powi(2)).sum();
    (sxx > 1e-9).then_some(())?;
    let b = pts.iter().map(|p| (p.0 - lm) * p.1).sum::<f64>() / sxx;
    let t = b / (noise.sig[k] / sxx.sqrt());
    let p = crate::stats::t_two_sided_p(t, noise.dfw[k] - 1.0).unwrap_or(f64::NAN);
    Some((t, p))
}

/// The test with the smallest finite p-value (the first of equals).
pub(super) fn most_structured(tests: &[StructureTest]) -> Option<&StructureTest> {
    tests
        .iter()
        .filter(|t| t.p_value.is_finite())
        .min_by(|a, b| a.p_value.total_cmp(&b.p_value))
}

/// The hinge `rbar_g = a + c max(0, w_g - w_0)` fitted to response `k`'s
/// group means `(w, rbar, n)` (weighted least squares over `w_0` on a
/// 0.05 % grid from the driest level, `a` the offset): `(w_0, c, sse,
/// a)`, with 3 or more levels.
fn hinge(means: &[(f64, f64, f64)]) -> Option<(f64, f64, f64, f64)> {
    let mut hinge: Option<(f64, f64, f64, f64)> = None;
    if means.len() < 3 {
        return None;
    }
    let wlo = means[0].0;
    let whi = means[means.len() - 1].0;
    let mut w0 = wlo;
    while w0 < whi {
        let (mut s0, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &(w, r, n) in means {
            let x = (w - w0).max(0.0);
            s0 += n;
            sx += n * x;
            sy += n * r;
            sxx += n * x * x;
            sxy += n * x * r;
        }
        let vxx = sxx - sx * sx / s0;
        if vxx > 0.0 {
            let c = (sxy - sx * sy / s0) / vxx;
            let a = (sy - c * sx) / s0;
            let sse: f64 = means
                .iter()
                .map(|&(w, r, n)| n * (r - a - c * (w - w0).max(0.0)).powi(2))
                .sum();
            if hinge.is_none_or(|h| sse < h.2) {
                hinge = Some((w0, c, sse, a));
            }
        }
        w0 += 0.05;
    }
    hinge
}

/// Where and how much the residuals disagree: every structure test, the
/// most significant one against the family-wise level (Bonferroni), and
/// the change point of its response.
pub(super) fn disagreement(res: &Residuals, noise: &Noise) -> Disagreement {
    let tests = tests(res, noise);
    let ntests = tests.len().max(1) as f64;
    let most = most_structured(&tests);
    let structured = most.is_some_and(|t| t.p_value < STRUCTURE_ALPHA / ntests);
    let kk = most
        .and_then(|t| Response::ALL.iter().find(|r| r.column() == t.response))
        .map(|r| r.index())
        .unwrap_or(0);
    let st = &res.st;
    let means: Vec<(f64, f64, f64)> = (0..res.gw.len())
        .filter(|&g| st.n[g][kk] > 0.0)
        .map(|g| (res.gw[g], st.s[g][kk] / st.n[g][kk], st.n[g][kk]))
        .collect();
    let hinge = hinge(&means);
    Disagreement {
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
        size: match (means.last(), hinge) {
            (Some(m), Some(h)) => (m.1 - h.3).exp() - 1.0,
            (Some(m), None) => m.1.exp() - 1.0,
            _ => 0.0,
        },
        slope_per_pct: hinge.map(|h| h.1),
        note: None,
        tests,
    }
}

/// For an effect named on the pooled evidence while no single test reaches
/// the family-wise level: the leading test's covariate, and a note saying
/// why the two decisions differ.
pub(super) fn explain_named(d: &mut Disagreement) {
    if d.structured {
        return;
    }
    let ntests = d.tests.len().max(1) as f64;
    let Some(t) = most_structured(&d.tests) else {
        return;
    };
    let (covariate, note) = (
        t.covariate.clone(),
        format!(
            "no single structure test reaches the family-wise level (smallest p = {:.2e} \
             for {} along {}, against {:.1e} = {STRUCTURE_ALPHA} / {} tests); the \
             evidence pools every response and clears its threshold",
            t.p_value,
            t.response,
            t.covariate,
            STRUCTURE_ALPHA / ntests,
            ntests
        ),
    );
    d.covariate = covariate;
    d.note = Some(note);
}
