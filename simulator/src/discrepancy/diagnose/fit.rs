//! The fits on moisture-group means: the nuisance baseline (per-response
//! offsets), a candidate effect's moisture law with its surface's own
//! uncertainty, and the per-response moisture slope.
//!
//! **Data.** Per moisture level `g` and response `k`: the mean log residual
//! `rbar_gk` of `n_gk` samples, with weight `W_gk = n_gk / sigma_k^2`. The
//! within-level scatter is common to every model and cancels from every
//! comparison, so the group means are sufficient.
//!
//! **Nuisance baseline (offsets).** `rbar_gk = c_k + e`: one free offset per
//! response (another batch, machine or packing ensemble moves every
//! response by a constant factor). `Q_N = sum_k sum_g W_gk (rbar_gk -
//! cbar_k)^2`, `cbar_k` the weighted mean.
//!
//! **Candidate.** `rbar_gk = c_k + x_g^T (b_k + d_k) + e`, `x_g = (m_g, m_g^2)`,
//! `m_g = m(w_g)` the threshold-linear law (threshold `w0` at or above the
//! driest level, so the effect is zero there and anything constant is an
//! offset), `b_k` the cached surface and `d_k ~ N(0, C_k)` its error, `C_k`
//! the surface's covariance ([`crate::discrepancy::sensitivity::Surface::cov`]):
//! the surface was fitted to a few packings, the data come from others.
//! With `c_k` profiled (flat prior) and `d_k` integrated out, with `z_g =
//! rbar_gk - x_g^T b_k` and `~` the `W`-weighted centring,
//!
//! `-2 ln L_k = Q_k + ln det(I + C_k M_k)`, `Q_k = z~^T W z~ - v^T d_k`,
//! `d_k = C_k (M_k C_k + I)^-1 v`, `M_k = X~^T W X~`, `v = X~^T W z~`,
//!
//! the generalised least-squares form of the marginal model (`Q_k =
//! z~^T (W^-1 + X~ C_k X~^T)^-1 z~`) and its Occam factor (matrix
//! determinant lemma); `d_k` is the posterior mean of the surface's error.
//! A response without a surface contributes `Q_N`'s term. The law is
//! fitted by a grid over `w0` and the wettest magnitude, refined by golden
//! section in each.
//!
//! **Slope.** `rbar_gk = c_k + s_k (w_g - wbar_k) + e` per response: the
//! baseline's moisture law wrong by a linear term.

use crate::discrepancy::sensitivity::{Surface, NR};
use crate::effects::MoistureLaw;

/// The moisture-group means of the residuals and their weights.
#[derive(Debug, Clone)]
pub(super) struct Means {
    /// Moisture of each level (%).
    pub w: Vec<f64>,
    /// Mean log residual per level and response.
    pub r: Vec<[f64; NR]>,
    /// Weight `n / sigma^2` per level and response (0: not used).
    pub wt: Vec<[f64; NR]>,
}

impl Means {
    /// The driest and the wettest level (%).
    pub fn range(&self) -> (f64, f64) {
        (
            self.w.iter().cloned().fold(f64::INFINITY, f64::min),
            self.w.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        )
    }

    /// The responses with a weight at two levels or more.
    pub fn used(&self, k: usize) -> bool {
        self.wt.iter().filter(|w| w[k] > 0.0).count() >= 2
    }

    /// Degrees of freedom of the offsets-only fit: `sum_k (G_k - 1)`.
    pub fn df_offsets(&self) -> f64 {
        (0..NR)
            .filter(|&k| self.used(k))
            .map(|k| (self.wt.iter().filter(|w| w[k] > 0.0).count() - 1) as f64)
            .sum()
    }
}

/// One response's part of a fit.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct ResponseFit {
    /// The offset `c_k` (log).
    pub c: f64,
    /// The surface's fitted error `d_k`.
    pub d: [f64; 2],
    /// The quadratic form `Q_k`.
    pub q: f64,
    /// The Occam term `ln det(I + C_k M_k)`.
    pub logdet: f64,
}

/// A fit: its law and its parts.
#[derive(Debug, Clone)]
pub(super) struct Fit {
    /// The law (threshold 0, rate 0 for the offsets-only fit).
    pub law: MoistureLaw,
    /// Per response.
    pub parts: [ResponseFit; NR],
}

impl Fit {
    /// `-2 ln L` up to a constant: `sum_k (Q_k + ln det)`.
    pub fn total(&self) -> f64 {
        self.parts.iter().map(|p| p.q + p.logdet).sum()
    }
    /// The quadratic forms alone (the lack of fit).
    pub fn q(&self) -> f64 {
        self.parts.iter().map(|p| p.q).sum()
    }
}

/// The law with threshold `w0` whose magnitude at `wmax` is `mwet`.
pub(super) fn law_of(w0: f64, mwet: f64, wmax: f64) -> MoistureLaw {
    MoistureLaw {
        threshold_pct: w0,
        rate_per_pct: mwet / (wmax - w0).max(1e-6),
    }
}

/// The fitted log prediction `c_k + x^T (b_k + d_k)` of response `k` at
/// magnitude `m`.
pub(super) fn predict(part: &ResponseFit, s: Option<&Surface>, m: f64) -> f64 {
    part.c
        + s.map(|s| (s.b1 + part.d[0]) * m + (s.b2 + part.d[1]) * m * m)
            .unwrap_or(0.0)
}

/// The fit of the surfaces `sur` with the law `law` (the module docs).
pub(super) fn eval(means: &Means, sur: &[Option<Surface>; NR], law: &MoistureLaw) -> Fit {
    let mut parts = [ResponseFit::default(); NR];
    let ms: Vec<f64> = means.w.iter().map(|&w| law.magnitude(w)).collect();
    for (k, part) in parts.iter_mut().enumerate() {
        if !means.used(k) {
            continue;
        }
        let s = sur[k].as_ref();
        // weighted sums of 1, z, x1, x2 and their products
        let (mut s0, mut sz, mut s1, mut s2) = (0.0, 0.0, 0.0, 0.0);
        let (mut szz, mut sz1, mut sz2, mut s11, mut s12, mut s22) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for (g, &m) in ms.iter().enumerate() {
            let wt = means.wt[g][k];
            if wt <= 0.0 {
                continue;
            }
            let (x1, x2) = if s.is_some() { (m, m * m) } else { (0.0, 0.0) };
            let z = means.r[g][k] - s.map(|s| s.eval(m)).unwrap_or(0.0);
            s0 += wt;
            sz += wt * z;
            s1 += wt * x1;
            s2 += wt * x2;
            szz += wt * z * z;
            sz1 += wt * z * x1;
            sz2 += wt * z * x2;
            s11 += wt * x1 * x1;
            s12 += wt * x1 * x2;
            s22 += wt * x2 * x2;
        }
        let zz = szz - sz * sz / s0;
        let mm = [s11 - s1 * s1 / s0, s12 - s1 * s2 / s0, s22 - s2 * s2 / s0];
        let v = [sz1 - sz * s1 / s0, sz2 - sz * s2 / s0];
        let c = s
            .and_then(|s| s.cov)
            .unwrap_or([0.0; 3])
            .map(|x| x * dev_knob("FB_DEV_COV", 1.0));
        // A = M C + I (2 x 2), u = A^-1 v, d = C u
        let a = [
            [
                mm[0] * c[0] + mm[1] * c[1] + 1.0,
                mm[0] * c[1] + mm[1] * c[2],
            ],
            [
                mm[1] * c[0] + mm[2] * c[1],
                mm[1] * c[1] + mm[2] * c[2] + 1.0,
            ],
        ];
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        let d = if det > 1e-300 {
            let u = [
                (a[1][1] * v[0] - a[0][1] * v[1]) / det,
                (a[0][0] * v[1] - a[1][0] * v[0]) / det,
            ];
            [c[0] * u[0] + c[1] * u[1], c[1] * u[0] + c[2] * u[1]]
        } else {
            [0.0; 2]
        };
        *part = ResponseFit {
            c: (sz - s1 * d[0] - s2 * d[1]) / s0,
            d,
            q: (zz - v[0] * d[0] - v[1] * d[1]).max(0.0),
            logdet: det.max(1e-300).ln() * dev_knob("FB_DEV_OCCAM", 1.0),
        };
    }
    Fit { law: *law, parts }
}

/// DEV ONLY (removed before commit): a tuning knob from the environment.
pub(super) fn dev_knob(name: &str, default: f64) -> f64 {
    static COV: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
    static OCC: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
    let cell = if name == "FB_DEV_COV" { &COV } else { &OCC };
    *cell.get_or_init(|| {
        std::env::var(name)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    })
}

/// The offsets-only fit.
pub(super) fn offsets(means: &Means) -> Fit {
    let law = MoistureLaw {
        threshold_pct: 0.0,
        rate_per_pct: 0.0,
    };
    eval(means, &[None; NR], &law)
}

/// The grid of a law fit: steps in the threshold (%) and in the wettest
/// magnitude.
#[derive(Debug, Clone, Copy)]
pub(super) struct Grid {
    /// Threshold step (%).
    pub w0_step: f64,
    /// Wettest-magnitude step.
    pub m_step: f64,
}

/// The fine grid of the diagnosis (0.1 %, 0.025).
pub(super) const FINE: Grid = Grid {
    w0_step: 0.1,
    m_step: 0.025,
};
/// The coarse grid of the decision's resamples (0.3 %, 0.05).
pub(super) const COARSE: Grid = Grid {
    w0_step: 0.3,
    m_step: 0.05,
};

fn golden(lo: f64, hi: f64, f: &dyn Fn(f64) -> f64) -> (f64, f64) {
    let gr = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (lo, hi);
    for _ in 0..24 {
        let c = b - gr * (b - a);
        let d = a + gr * (b - a);
        if f(c) < f(d) {
            b = d;
        } else {
            a = c;
        }
    }
    let x = 0.5 * (a + b);
    (x, f(x))
}

/// Fits the law of the surfaces `sur`: the grid `grid` over the threshold
/// in `[w_min, w_max)` and the wettest magnitude in `(0, 1]`, then golden
/// section in the magnitude, the threshold and the magnitude again.
pub(super) fn fit(means: &Means, sur: &[Option<Surface>; NR], grid: Grid) -> Fit {
    let (wmin, wmax) = means.range();
    let f = |w0: f64, mw: f64| eval(means, sur, &law_of(w0, mw, wmax)).total();
    let mut best = (wmin, grid.m_step, f(wmin, grid.m_step));
    let steps = (1.0 / grid.m_step).round() as usize;
    let mut w0 = wmin;
    while w0 < wmax - 0.05 {
        for j in 1..=steps {
            let mw = j as f64 * grid.m_step;
            let v = f(w0, mw);
            if v < best.2 {
                best = (w0, mw, v);
            }
        }
        w0 += grid.w0_step;
    }
    let (w0, mw) = (best.0, best.1);
    let (mw, _) = golden(
        (mw - grid.m_step).max(1e-4),
        (mw + grid.m_step).min(1.0),
        &|m| f(w0, m),
    );
    let (w0, _) = golden(
        (w0 - grid.w0_step).max(wmin),
        (w0 + grid.w0_step).min(wmax - 0.05),
        &|t| f(t, mw),
    );
    let (mw, v) = golden(
        (mw - grid.m_step).max(1e-4),
        (mw + grid.m_step).min(1.0),
        &|m| f(w0, m),
    );
    let law = if v < best.2 {
        law_of(w0, mw, wmax)
    } else {
        law_of(best.0, best.1, wmax)
    };
    eval(means, sur, &law)
}

/// The per-response slope fit: `Q_k` of `rbar_gk = c_k + s_k (w_g - wbar)`
/// and the slopes `s_k` (log per %).
pub(super) fn slope(means: &Means) -> (f64, [f64; NR]) {
    let mut q = 0.0;
    let mut slopes = [0.0; NR];
    for (k, sl) in slopes.iter_mut().enumerate() {
        if !means.used(k) {
            continue;
        }
        let (mut s0, mut sw, mut sr, mut sww, mut swr, mut srr) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for g in 0..means.w.len() {
            let wt = means.wt[g][k];
            if wt <= 0.0 {
                continue;
            }
            let (w, r) = (means.w[g], means.r[g][k]);
            s0 += wt;
            sw += wt * w;
            sr += wt * r;
            sww += wt * w * w;
            swr += wt * w * r;
            srr += wt * r * r;
        }
        let (vww, vwr, vrr) = (sww - sw * sw / s0, swr - sw * sr / s0, srr - sr * sr / s0);
        *sl = if vww > 0.0 { vwr / vww } else { 0.0 };
        q += (vrr - *sl * vwr).max(0.0);
    }
    (q, slopes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn surface(b1: f64, b2: f64, cov: Option<[f64; 3]>) -> Surface {
        Surface {
            b1,
            b2,
            residual_sd: 0.0,
            points: 9,
            cov,
        }
    }

    /// Exact data of a surface with an offset: the fit recovers the law,
    /// the offset and a zero quadratic form, without or with a surface
    /// error term.
    #[test]
    fn a_candidate_fit_recovers_law_and_offset_on_exact_data() {
        let w = vec![7.4, 10.7, 12.4, 13.9, 15.3, 17.0, 18.9];
        let truth = law_of(12.0, 0.8, 18.9);
        for cov in [None, Some([1e-4, 0.0, 1e-4])] {
            let s = surface(-0.7, -0.3, cov);
            let mut sur = [None; NR];
            sur[0] = Some(s);
            let r: Vec<[f64; NR]> = w
                .iter()
                .map(|&x| {
                    let mut v = [0.0; NR];
                    v[0] = 0.05 + s.eval(truth.magnitude(x));
                    v
                })
                .collect();
            let mut wt = vec![[0.0; NR]; w.len()];
            for x in &mut wt {
                x[0] = 20.0 / 0.03f64.powi(2);
            }
            let means = Means {
                w: w.clone(),
                r,
                wt,
            };
            let f = fit(&means, &sur, FINE);
            // exact without the surface error; with it, the Occam term
            // pulls the law by a hair
            let tol = if cov.is_some() { 1e-3 } else { 1e-6 };
            assert!(f.q() < tol, "{:?}", f.parts[0]);
            assert!((f.parts[0].c - 0.05).abs() < 1e-4, "{:?}", f.parts[0]);
            assert!((f.law.magnitude(18.9) - 0.8).abs() < 1e-3, "{:?}", f.law);
            assert!((f.law.threshold_pct - 12.0).abs() < 0.05, "{:?}", f.law);
            // the offsets-only fit leaves the law's structure
            assert!(offsets(&means).q() > 1e3);
        }
    }

    /// The marginal form equals the generalised least-squares quadratic
    /// form with the covariance `W^-1 + X C X^T` (checked numerically).
    #[test]
    fn the_surface_error_term_is_the_gls_form() {
        let w = vec![8.0, 11.0, 14.0, 17.0];
        let r = [0.02, -0.01, 0.05, -0.08];
        let cov = [0.002, -0.001, 0.003];
        let s = surface(0.1, -0.2, Some(cov));
        let law = law_of(8.0, 1.0, 17.0);
        let means = Means {
            w: w.clone(),
            r: r.iter()
                .map(|&x| {
                    let mut v = [0.0; NR];
                    v[0] = x;
                    v
                })
                .collect(),
            wt: w
                .iter()
                .map(|_| {
                    let mut v = [0.0; NR];
                    v[0] = 400.0;
                    v
                })
                .collect(),
        };
        let mut sur = [None; NR];
        sur[0] = Some(s);
        let got = eval(&means, &sur, &law).parts[0].q;
        // GLS with the offset profiled: V = W^-1 I + X C X^T, then
        // q = z^T (V^-1 - V^-1 1 (1^T V^-1 1)^-1 1^T V^-1) z
        let n = w.len();
        let x: Vec<[f64; 2]> = w
            .iter()
            .map(|&v| {
                let m = law.magnitude(v);
                [m, m * m]
            })
            .collect();
        let z: Vec<f64> = (0..n).map(|g| r[g] - s.eval(law.magnitude(w[g]))).collect();
        let mut v = nalgebra::DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                let xi = x[i];
                let xj = x[j];
                v[(i, j)] = xi[0] * (cov[0] * xj[0] + cov[1] * xj[1])
                    + xi[1] * (cov[1] * xj[0] + cov[2] * xj[1]);
            }
            v[(i, i)] += 1.0 / 400.0;
        }
        let vi = v.try_inverse().unwrap();
        let one = nalgebra::DVector::<f64>::from_element(n, 1.0);
        let zv = nalgebra::DVector::<f64>::from_vec(z);
        let a = (one.transpose() * &vi * &one)[(0, 0)];
        let b = (one.transpose() * &vi * &zv)[(0, 0)];
        let want = (zv.transpose() * &vi * &zv)[(0, 0)] - b * b / a;
        assert!((got - want).abs() < 1e-9 * want.max(1.0), "{got} vs {want}");
    }
}
