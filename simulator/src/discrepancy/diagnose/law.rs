//! The residuals of a data set and the fit of a candidate's moisture law
//! to them, on moisture-level sums (sufficient statistics).

use crate::discrepancy::model::Model;
use crate::discrepancy::sensitivity::{Response, Surface, NR};
use crate::effects::MoistureLaw;
use crate::measured::MeasuredSet;

/// The residuals of a data set against a model.
pub(super) struct Residuals {
    /// One per sample, level by level (a level's samples are consecutive).
    pub obs: Vec<Obs>,
    /// The moisture of each level (%, to 0.01 %).
    pub gw: Vec<f64>,
    /// The number of samples of each level.
    pub sizes: Vec<usize>,
    /// `0..obs.len()`.
    pub all: Vec<usize>,
    /// The sums over all samples.
    pub st: Stats,
}

impl Residuals {
    /// `r = ln(y / Y)` per sample and response (where both exist).
    pub fn new(data: &MeasuredSet, model: &Model) -> Self {
        let grp = data.groups();
        let gw: Vec<f64> = grp.iter().map(|g| g.0).collect();
        let mut obs: Vec<Obs> = Vec::new();
        for (gi, (_, idx)) in grp.iter().enumerate() {
            for &i in idx {
                let s = &data.samples[i];
                let mut r = [None; NR];
                for resp in Response::ALL {
                    if let (Some(y), Some(p)) = (
                        resp.of(s),
                        model.predict(resp, s.moisture_content_pct, s.length_mm),
                    ) {
                        r[resp.index()] = Some(((y / p).ln(), p, y));
                    }
                }
                obs.push(Obs {
                    group: gi,
                    w: s.moisture_content_pct,
                    len: s.length_mm,
                    speed: s.loading_speed_mm_per_min,
                    r,
                });
            }
        }
        let all: Vec<usize> = (0..obs.len()).collect();
        let st = stats(&obs, &all, gw.len(), &gw);
        Residuals {
            sizes: grp.iter().map(|g| g.1.len()).collect(),
            obs,
            gw,
            all,
            st,
        }
    }

    /// The largest moisture (%).
    pub fn wmax(&self) -> f64 {
        self.gw.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
    }

    /// The sums over the samples `idx`.
    pub fn stats_of(&self, idx: &[usize]) -> Stats {
        stats(&self.obs, idx, self.gw.len(), &self.gw)
    }
}

/// One sample's residuals.
pub(super) struct Obs {
    /// Its moisture level (index into [`Residuals::gw`]).
    pub group: usize,
    /// Moisture (%).
    pub w: f64,
    /// Length (mm), if measured.
    pub len: Option<f64>,
    /// Loading speed (mm/min), if given.
    pub speed: Option<f64>,
    /// Per response: (log residual, baseline prediction, measured).
    pub r: [Option<(f64, f64, f64)>; NR],
}

/// Group-level sums for fitting: per group, per response (n, sum r).
#[derive(Clone)]
pub(super) struct Stats {
    /// Moisture of each level (%).
    pub w: Vec<f64>,
    /// Count per level and response.
    pub n: Vec<[f64; NR]>,
    /// Sum of the log residuals.
    pub s: Vec<[f64; NR]>,
    /// Sum of their squares.
    pub ss: Vec<[f64; NR]>,
}

/// The sums over the samples `idx` of `obs` (levels `gw`).
pub(super) fn stats(obs: &[Obs], idx: &[usize], groups: usize, gw: &[f64]) -> Stats {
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

/// One effect's surface per response.
pub(super) type Surfaces = [Option<Surface>; NR];

/// `chi^2 = sum (r - l)^2 / sigma^2` of the law `law` through the surfaces.
pub(super) fn chi2_of(st: &Stats, sur: &Surfaces, sig: &[f64; NR], law: &MoistureLaw) -> f64 {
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
pub(super) fn fit_law(st: &Stats, sur: &Surfaces, sig: &[f64; NR]) -> (MoistureLaw, f64) {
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

/// The `q` quantile of `v` (sorted in place), linearly interpolated.
pub(super) fn pct(v: &mut [f64], q: f64) -> f64 {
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
