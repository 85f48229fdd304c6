//! Figures of one compression run (`fertibond simulate` writes them beside
//! `curve.csv`): SVG charts built on [`crate::plot`], from the recorded
//! curve rows alone, so they show exactly what the CSV holds.
//!
//! - [`load_svg`]: the top- and bottom-plate loads against the top plate's
//!   travel, the peak (Y1, Y2) marked, and the initial-stiffness secant
//!   (the line through its two rows, slope `k`) drawn from zero load to the
//!   peak load when the run has one;
//! - [`bonds_svg`]: broken bonds against travel (where the damage starts
//!   and how it cascades), with the peak's travel marked;
//! - [`energy_svg`]: the energy account against travel (plate work, bond
//!   and contact elastic energy, kinetic, dissipated), the picture of the
//!   balance `W = E_bond + E_contact + E_kin + E_diss (+ released)` of the
//!   integrator's account.
//!
//! Non-finite values are skipped by the charts, so a figure never fails.

use crate::dem::{CompressionResult, CurveRow};
use crate::plot::{Chart, RefLine, Series};

/// Load-displacement chart of `r` (SVG).
pub fn load_svg(r: &CompressionResult) -> String {
    let top: Vec<(f64, f64)> = r
        .curve
        .iter()
        .map(|c| (c.displacement_mm, c.load_top_n))
        .collect();
    let bottom: Vec<(f64, f64)> = r
        .curve
        .iter()
        .map(|c| (c.displacement_mm, c.load_bottom_n))
        .collect();
    let peak_name = if r.peak_reached {
        format!(
            "peak: Y2 = {:.1} N at Y1 = {:.3} mm",
            r.peak_load_n, r.displacement_at_peak_mm
        )
    } else {
        format!(
            "largest load up to the travel cap (no peak): {:.1} N",
            r.peak_load_n
        )
    };
    let mut chart = Chart::new(
        "Compression test: load against plate travel",
        "top plate travel (mm)",
        "load (N)",
    )
    .with(Series::line("top plate", top).with_colour(0))
    .with(Series::line("bottom plate", bottom).with_colour(2))
    .with(
        Series::markers(&peak_name, vec![(r.displacement_at_peak_mm, r.peak_load_n)])
            .with_colour(1),
    );
    if let (Some(k), Some([a, b])) = (r.initial_stiffness_n_per_mm, r.stiffness_secant()) {
        // the secant through its two rows, drawn from zero load to the peak
        if k > 0.0 && k.is_finite() {
            let at = |f: f64| (a.0 + (f - a.1) / k, f);
            chart = chart.with(
                Series::line(
                    &format!(
                        "initial stiffness {k:.1} N/mm (secant {:.0}-{:.0} N)",
                        a.1, b.1
                    ),
                    vec![at(0.0), at(r.peak_load_n)],
                )
                .with_colour(3),
            );
        }
    }
    chart.render()
}

/// Broken bonds against travel (SVG).
pub fn bonds_svg(r: &CompressionResult) -> String {
    let broken: Vec<(f64, f64)> = r
        .curve
        .iter()
        .map(|c| (c.displacement_mm, c.broken_bonds as f64))
        .collect();
    let mut chart = Chart::new(
        "Bond breakage against plate travel",
        "top plate travel (mm)",
        "broken bonds",
    )
    .with(Series::line("broken bonds", broken).with_colour(1));
    if r.peak_reached {
        chart = chart.with_ref(RefLine::Vertical(r.displacement_at_peak_mm, "Y1".into()));
    }
    if let Some(x) = r.first_break_mm {
        chart = chart.with_ref(RefLine::Vertical(x, "first break".into()));
    }
    chart.render()
}

/// The energy account against travel (SVG).
pub fn energy_svg(r: &CompressionResult) -> String {
    type Field = fn(&CurveRow) -> f64;
    let fields: [(&str, Field); 5] = [
        ("plate work", |c| c.wall_work_j),
        ("bond elastic", |c| c.bond_elastic_j),
        ("contact elastic", |c| c.contact_elastic_j),
        ("kinetic", |c| c.kinetic_j),
        ("dissipated", |c| c.dissipated_j),
    ];
    let mut chart = Chart::new(
        "Energy account against plate travel",
        "top plate travel (mm)",
        "energy (mJ)",
    );
    for (k, (name, f)) in fields.iter().enumerate() {
        let pts = r
            .curve
            .iter()
            .map(|c| (c.displacement_mm, 1e3 * f(c)))
            .collect();
        chart = chart.with(Series::line(name, pts).with_colour(k));
    }
    chart.render()
}
