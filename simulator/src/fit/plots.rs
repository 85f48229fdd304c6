//! The fit's diagnostic figures, as SVG, built on [`crate::plot`]:
//!
//! - Pareto chart of standardised effects: `|t_j|` per non-intercept term,
//!   largest first, negative effects highlighted, with the two-sided
//!   critical `t(α/2, n − p)` line (α = 0.05 by default) and the Bonferroni
//!   limit `t(α/(2m), n − p)` for `m` effects;
//! - normal probability plot: externally studentised residuals (see
//!   [`FittedModel::externally_studentized_residuals`]), sorted, against the
//!   standard normal quantiles of Blom's plotting positions
//!   `(i − 3/8) / (n + 1/4)`;
//! - externally studentised residuals against predicted values, with ±3
//!   limits;
//! - predicted against actual, with the line `y = x`.

use std::path::{Path, PathBuf};

use statrs::distribution::{ContinuousCDF, Normal};

use super::model::FittedModel;
use crate::plot::{save, BarChart, Chart, RefLine, Series};

/// Pareto chart of `|t|` with the critical line at significance `alpha`.
pub fn pareto(model: &FittedModel, alpha: f64) -> String {
    let mut rows: Vec<(String, f64)> = model
        .coefficients
        .iter()
        .filter(|c| c.term != fertibond_predictor::Term::Intercept)
        .filter_map(|c| c.t.map(|t| (c.name.clone(), t)))
        .collect();
    rows.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
    let mut ch = BarChart::new(
        &format!("Pareto chart of standardised effects: {}", model.response),
        "|t| (red: negative effect)",
    );
    for (name, t) in &rows {
        ch = ch.bar(name, t.abs(), *t < 0.0);
    }
    if let Some(tc) = model.t_critical(alpha) {
        ch = ch.with_ref(tc, &format!("t crit {tc:.3} (alpha {alpha})"));
    }
    if rows.len() > 1 {
        if let Some(tb) = model.t_critical(alpha / rows.len() as f64) {
            ch = ch.with_ref(tb, &format!("Bonferroni {tb:.3}"));
        }
    }
    ch.render()
}

/// Sorted studentised residuals paired with normal quantiles (Blom).
pub fn normal_scores(model: &FittedModel) -> Vec<(f64, f64)> {
    let mut r: Vec<f64> = model
        .studentized_residuals()
        .into_iter()
        .flatten()
        .collect();
    r.sort_by(f64::total_cmp);
    let n = r.len() as f64;
    let Ok(z) = Normal::new(0.0, 1.0) else {
        return Vec::new();
    };
    r.iter()
        .enumerate()
        .map(|(i, v)| (*v, z.inverse_cdf((i as f64 + 1.0 - 0.375) / (n + 0.25))))
        .collect()
}

/// Normal probability plot of the studentised residuals.
pub fn normal_probability(model: &FittedModel) -> String {
    Chart::new(
        &format!("Normal plot of residuals: {}", model.response),
        "externally studentised residual",
        "normal quantile",
    )
    .with(Series::markers("runs", normal_scores(model)))
    .with(Series::line(
        "reference y = x",
        vec![(-3.0, -3.0), (3.0, 3.0)],
    ))
    .render()
}

/// Studentised residuals against predicted values.
pub fn residuals_vs_predicted(model: &FittedModel) -> String {
    let pts = model
        .fitted
        .iter()
        .zip(model.externally_studentized_residuals())
        .filter_map(|(f, r)| r.map(|r| (*f, r)))
        .collect();
    Chart::new(
        &format!("Residuals vs predicted: {}", model.response),
        "predicted",
        "externally studentised residual",
    )
    .with(Series::markers("runs", pts))
    .with_ref(RefLine::Horizontal(3.0, "+3".into()))
    .with_ref(RefLine::Horizontal(-3.0, "-3".into()))
    .with_ref(RefLine::Horizontal(0.0, String::new()))
    .render()
}

/// Predicted against actual, with `y = x`.
pub fn predicted_vs_actual(model: &FittedModel) -> String {
    let pts = model
        .observed
        .iter()
        .copied()
        .zip(model.fitted.iter().copied())
        .collect();
    Chart::new(
        &format!("Predicted vs actual: {}", model.response),
        "actual",
        "predicted",
    )
    .with(Series::markers("runs", pts))
    .with_ref(RefLine::Diagonal)
    .render()
}

/// Writes the four figures into `dir` as `<stem>_pareto.svg`,
/// `<stem>_normal.svg`, `<stem>_residuals.svg` and
/// `<stem>_predicted_vs_actual.svg`, returning their paths.
pub fn write_all(model: &FittedModel, dir: &Path, stem: &str) -> std::io::Result<Vec<PathBuf>> {
    let figs = [
        ("pareto", pareto(model, 0.05)),
        ("normal", normal_probability(model)),
        ("residuals", residuals_vs_predicted(model)),
        ("predicted_vs_actual", predicted_vs_actual(model)),
    ];
    let mut out = Vec::with_capacity(figs.len());
    for (name, svg) in figs {
        let p = dir.join(format!("{stem}_{name}.svg"));
        save(&p, &svg)?;
        out.push(p);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::{FitSettings, ModelKind, RunData};

    fn model() -> FittedModel {
        let x: Vec<Vec<f64>> = (0..12)
            .map(|i| vec![(i % 3) as f64 - 1.0, ((i / 3) % 4) as f64 - 1.5])
            .collect();
        let y = x
            .iter()
            .enumerate()
            .map(|(i, p)| 3.0 + 2.0 * p[0] - 0.5 * p[1] + 0.1 * ((i * 7) % 5) as f64)
            .collect();
        let d = RunData::from_rows(&["A", "B"], "Y", x, y).unwrap();
        FitSettings::new(ModelKind::Linear).fit(&d).unwrap()
    }

    #[test]
    fn normal_scores_are_sorted_with_symmetric_quantiles() {
        let s = normal_scores(&model());
        assert_eq!(s.len(), 12);
        assert!(s.windows(2).all(|w| w[0].0 <= w[1].0 && w[0].1 < w[1].1));
        assert!(
            (s[0].1 + s[11].1).abs() < 1e-12,
            "Blom positions are symmetric"
        );
    }

    #[test]
    fn pareto_shows_effects_by_size_and_the_t_limit() {
        let m = model();
        let svg = pareto(&m, 0.05);
        // t(0.025, 9) = 2.262 (tables).
        assert!(svg.contains("t crit 2.262"), "{svg}");
        let a = svg.find(">A<").unwrap();
        let b = svg.find(">B<").unwrap();
        assert!(a < b, "A (larger |t|) is drawn first");
        for f in [
            normal_probability(&m),
            residuals_vs_predicted(&m),
            predicted_vs_actual(&m),
        ] {
            assert!(f.starts_with("<svg") && f.ends_with("</svg>\n"));
        }
    }
}
