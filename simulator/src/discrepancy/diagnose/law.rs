//! The residuals of a data set and their moisture-level sums (sufficient
//! statistics).

use crate::discrepancy::model::Model;
use crate::discrepancy::sensitivity::{Response, NR};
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
        let st = stats(&obs, &all, gw.len());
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
        stats(&self.obs, idx, self.gw.len())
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
    /// Count per level and response.
    pub n: Vec<[f64; NR]>,
    /// Sum of the log residuals.
    pub s: Vec<[f64; NR]>,
    /// Sum of their squares.
    pub ss: Vec<[f64; NR]>,
}

/// The sums over the samples `idx` of `obs` (levels `gw`).
pub(super) fn stats(obs: &[Obs], idx: &[usize], groups: usize) -> Stats {
    let mut st = Stats {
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
