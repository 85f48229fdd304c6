//! The report's SVG figures (drawn with [`crate::plot`] and
//! [`crate::fit::plots`]): `fig_pareto_screening_y2.svg` (Pareto chart of
//! the screening's |t|), `bbd_y2_reduced_*.svg` (residual diagnostics of the
//! reduced Box-Behnken model), `fig_moisture.svg` (maximum load vs moisture
//! with its line and the paper's Eq. 12, paper Fig. 10),
//! `fig_validation.svg` (simulated vs measured with the stated 95 % band,
//! paper Fig. 11), `fig_parameter_intervals.svg` (the bootstrap's 95 %
//! intervals of A, B, D, E per moisture, relative to the estimates) and
//! `fig_curves.svg` (force-displacement curves of the
//! chosen ascent step and the first validation replicate per moisture, read
//! from the campaigns).

use std::path::{Path, PathBuf};

use crate::campaign;
use crate::fit;
use crate::plot::{Chart, RefLine, Series};
use crate::regen::error::{io_err, RegenError};
use crate::regen::result::{Models, Regeneration};

/// Writes every figure into `out`; returns the residual diagnostics'
/// files.
pub(crate) fn write(out: &Path, g: &Regeneration, m: &Models) -> Result<Vec<PathBuf>, RegenError> {
    save(
        out,
        "fig_pareto_screening_y2.svg",
        &fit::plots::pareto(&m.pb_y2, g.screening.alpha),
    )?;
    let written =
        fit::plots::write_all(&m.bbd_y2_reduced, out, "bbd_y2_reduced").map_err(io_err(out))?;
    save(out, "fig_moisture.svg", &moisture(g))?;
    save(out, "fig_validation.svg", &validation(g))?;
    save(out, "fig_curves.svg", &curves(out, g))?;
    if g.parameter_intervals.is_some() {
        save(out, "fig_parameter_intervals.svg", &intervals(g))?;
    }
    Ok(written)
}

/// Saves `svg` as `dir/name`.
fn save(dir: &Path, name: &str, svg: &str) -> Result<(), RegenError> {
    let p = dir.join(name);
    crate::plot::save(&p, svg).map_err(|source| RegenError::Io { path: p, source })
}

/// Maximum load vs moisture: the measured means, our line, Eq. 12.
fn moisture(g: &Regeneration) -> String {
    let (c0, c1) = g.moisture_line;
    let pts: Vec<(f64, f64)> = g
        .validation
        .iter()
        .map(|v| (v.moisture_content_pct, v.measured_n))
        .collect();
    let (mlo, mhi) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let chart = Chart::new(
        "Maximum load vs moisture",
        "moisture content (%)",
        "maximum load (N)",
    )
    .with(Series::markers("measured (mean per moisture)", pts))
    .with(Series::line(
        &format!("fit Y = {c1:.3} M + {c0:.2}"),
        vec![(mlo, c0 + c1 * mlo), (mhi, c0 + c1 * mhi)],
    ))
    .with(Series::line(
        "paper Eq. 12",
        vec![(mlo, 116.193 - 2.9 * mlo), (mhi, 116.193 - 2.9 * mhi)],
    ));
    chart.render()
}

/// Simulated vs measured maximum load, with the stated 95 % band.
fn validation(g: &Regeneration) -> String {
    let mut chart = Chart::new(
        "Simulated vs measured maximum load",
        "measured (N)",
        "simulated (N)",
    )
    .with_ref(RefLine::Diagonal)
    .with(Series::markers(
        "simulated mean",
        g.validation
            .iter()
            .map(|v| (v.measured_n, v.simulated_mean_n))
            .collect(),
    ));
    let mut sorted: Vec<_> = g
        .validation
        .iter()
        .filter(|v| v.stated_u95_n.is_some())
        .collect();
    sorted.sort_by(|a, b| a.measured_n.total_cmp(&b.measured_n));
    if !sorted.is_empty() {
        chart = chart
            .with(Series::line(
                "mean + U (95 %)",
                sorted
                    .iter()
                    .map(|v| {
                        (
                            v.measured_n,
                            v.simulated_mean_n + v.stated_u95_n.unwrap_or(0.0),
                        )
                    })
                    .collect(),
            ))
            .with(Series::line(
                "mean - U (95 %)",
                sorted
                    .iter()
                    .map(|v| {
                        (
                            v.measured_n,
                            v.simulated_mean_n - v.stated_u95_n.unwrap_or(0.0),
                        )
                    })
                    .collect(),
            ));
    }
    chart.render()
}

/// The bootstrap intervals of A, B, D, E per moisture, each as its ends'
/// ratio to the estimate (one scale for four units).
fn intervals(g: &Regeneration) -> String {
    let mut chart = Chart::new(
        "95 % bootstrap intervals of the parameters",
        "moisture content (%)",
        "interval end / estimate (-)",
    );
    let Some(b) = &g.parameter_intervals else {
        return chart.render();
    };
    for (q, name) in ["A", "B", "D", "E"].iter().enumerate() {
        for (end, label) in [(0, "lower"), (1, "upper")] {
            let pts = b
                .per_moisture
                .iter()
                .filter(|r| r.params[q].estimate != 0.0)
                .map(|r| {
                    let v = &r.params[q];
                    let x = if end == 0 { v.lower } else { v.upper };
                    (r.moisture_content_pct, x / v.estimate)
                })
                .collect();
            chart = chart.with(Series::line(&format!("{name} {label}"), pts));
        }
    }
    chart.render()
}

/// The force-displacement curves of the chosen ascent step and the first
/// validation replicate of each moisture.
fn curves(out: &Path, g: &Regeneration) -> String {
    let mut chart = Chart::new(
        "Force-displacement curves",
        "plate travel (mm)",
        "top-plate load (N)",
    );
    let chosen = format!("sa-{:02}", g.ascent.chosen);
    let sa_stage = g
        .ascent
        .steps
        .iter()
        .find(|s| s.k == g.ascent.chosen)
        .map_or_else(|| "steepest-centre".to_string(), |s| s.campaign.clone());
    let mut curves: Vec<(String, String)> = vec![(sa_stage, chosen)];
    for j in 0..g.validation.len() {
        curves.push(("validation".into(), format!("val-{:02}-r1", j + 1)));
    }
    for (stage, id) in &curves {
        if let Ok(pts) = campaign::read_curve(&out.join("campaigns").join(stage), id) {
            chart = chart.with(Series::line(id, pts));
        }
    }
    chart.render()
}
