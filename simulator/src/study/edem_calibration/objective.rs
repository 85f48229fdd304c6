//! The calibration's score (module docs of [`super`]): the fitted plate
//! gap and the mean errors at the fit points.

use serde::Serialize;

use crate::study::edem_parity::Parity;

/// The widest plate gap tried (mm).
pub const MAX_GAP_MM: f64 = 1.5;
/// The gap grid's step (mm).
pub const GAP_STEP_MM: f64 = 0.01;

/// A candidate's score at the fit points.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Score {
    /// The fitted plate gap (mm).
    pub gap_mm: f64,
    /// Mean `|e_Y2|` (%).
    pub y2_mean_abs_error_pct: f64,
    /// Mean `|e_Y1|` with the gap (%).
    pub y1_mean_abs_error_pct: f64,
    /// Their sum, the score (%; lower is better; infinite without points).
    pub total: f64,
    /// Points scored.
    pub points: usize,
}

/// The score of a candidate's parity study.
pub fn score(p: &Parity) -> Score {
    let pts: Vec<(f64, f64, f64, f64)> = p
        .points
        .iter()
        .filter_map(|r| Some((r.y2_n?, r.y2_edem_n, r.y1_mm?, r.y1_edem_mm)))
        .collect();
    if pts.is_empty() {
        return Score {
            gap_mm: 0.0,
            y2_mean_abs_error_pct: f64::INFINITY,
            y1_mean_abs_error_pct: f64::INFINITY,
            total: f64::INFINITY,
            points: 0,
        };
    }
    let n = pts.len() as f64;
    let y1_err = |g: f64| {
        pts.iter()
            .map(|p| ((p.2 + g) / p.3 - 1.0).abs())
            .sum::<f64>()
            / n
    };
    let steps = (MAX_GAP_MM / GAP_STEP_MM).round() as usize;
    let gap_mm = (0..=steps)
        .map(|k| k as f64 * GAP_STEP_MM)
        .min_by(|a, b| y1_err(*a).total_cmp(&y1_err(*b)))
        .unwrap_or(0.0);
    let y2 = 100.0 * pts.iter().map(|p| (p.0 / p.1 - 1.0).abs()).sum::<f64>() / n;
    let y1 = 100.0 * y1_err(gap_mm);
    Score {
        gap_mm: (gap_mm * 100.0).round() / 100.0,
        y2_mean_abs_error_pct: y2,
        y1_mean_abs_error_pct: y1,
        total: y2 + y1,
        points: pts.len(),
    }
}
