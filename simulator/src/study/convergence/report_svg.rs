//! `convergence.svg`: the paired Y2 change of every packing per halving,
//! and each halving's ensemble mean and 95 % interval, on [`crate::plot`].

use super::analysis::StudyResult;
use crate::plot::{Chart, RefLine, Series};

impl StudyResult {
    /// `convergence.svg`: paired Y2 change per seed per halving (markers,
    /// offset slightly in x per halving); right of the packings, each
    /// halving's mean (tick) and 95 % interval (bar); the threshold lines.
    pub fn svg(&self) -> String {
        let nh = self.halvings.len().max(1) as f64;
        let seeds: Vec<u64> = {
            let mut v: Vec<u64> = self.runs.iter().map(|r| r.seed).collect();
            v.dedup();
            v
        };
        let x_of = |seed: u64| seeds.iter().position(|&s| s == seed).unwrap_or(0) as f64 + 1.0;
        let mut chart = Chart::new(
            "Paired change of the peak load per halving",
            "packing (seed order); right: ensemble mean and 95 % CI",
            "Y2 change (%)",
        );
        for (k, h) in self.halvings.iter().enumerate() {
            let off = (k as f64 - (nh - 1.0) / 2.0) * 0.12;
            let pts = h
                .y2_changes
                .iter()
                .map(|&(s, c)| (x_of(s) + off, 100.0 * c))
                .collect();
            chart = chart.with(Series::markers(&h.label(), pts).with_colour(k));
        }
        let x_ens = seeds.len() as f64 + 1.5;
        for (k, h) in self.halvings.iter().enumerate() {
            let x = x_ens + (k as f64 - (nh - 1.0) / 2.0) * 0.3;
            let (m, lo, hi) = (100.0 * h.y2.mean, 100.0 * h.y2.ci_low, 100.0 * h.y2.ci_high);
            if !(lo.is_finite() && hi.is_finite() && m.is_finite()) {
                continue;
            }
            let (c, w) = (0.06, 0.1);
            chart = chart.with(
                Series::line(
                    &format!(
                        "{}: mean {:+.2} %, 95 % CI [{:+.2}, {:+.2}] %",
                        h.label(),
                        m,
                        lo,
                        hi
                    ),
                    vec![
                        (x - c, lo),
                        (x + c, lo),
                        (x, lo),
                        (x, m),
                        (x - w, m),
                        (x + w, m),
                        (x, m),
                        (x, hi),
                        (x - c, hi),
                        (x + c, hi),
                    ],
                )
                .with_colour(k),
            );
        }
        let mut thresholds: Vec<f64> = self.halvings.iter().map(|h| h.threshold).collect();
        thresholds.sort_by(f64::total_cmp);
        thresholds.dedup();
        for t in thresholds {
            let p = 100.0 * t;
            chart = chart
                .with_ref(RefLine::Horizontal(p, format!("+{p} %")))
                .with_ref(RefLine::Horizontal(-p, format!("-{p} %")));
        }
        chart.render()
    }
}
