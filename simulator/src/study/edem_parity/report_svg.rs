//! The parity plots: ours against EDEM's, one marker series per table, and
//! the line `y = x`.

use super::Parity;
use crate::plot::{Chart, RefLine, Series};

/// `(file name, SVG)` of the Y2 and Y1 parity plots.
pub(super) fn render(p: &Parity) -> Vec<(&'static str, String)> {
    let mut y2 = Chart::new(
        &format!("Maximum load: ours ({}) vs EDEM", p.construction),
        "EDEM Y2 (N)",
        "ours Y2 (N)",
    )
    .with_ref(RefLine::Diagonal);
    let mut y1 = Chart::new(
        &format!(
            "Displacement at maximum load: ours ({}) vs EDEM",
            p.construction
        ),
        "EDEM Y1 (mm)",
        "ours Y1 (mm)",
    )
    .with_ref(RefLine::Diagonal);
    for (k, t) in [4u8, 6, 7].iter().enumerate() {
        let pts: Vec<_> = p.points.iter().filter(|r| r.table == *t).collect();
        if pts.is_empty() {
            continue;
        }
        let s2 = pts
            .iter()
            .filter_map(|r| Some((r.y2_edem_n, r.y2_n?)))
            .collect();
        let s1 = pts
            .iter()
            .filter_map(|r| Some((r.y1_edem_mm, r.y1_mm?)))
            .collect();
        y2 = y2.with(Series::markers(&format!("Table {t}"), s2).with_colour(k));
        y1 = y1.with(Series::markers(&format!("Table {t}"), s1).with_colour(k));
    }
    vec![
        ("parity_y2.svg", y2.render()),
        ("parity_y1.svg", y1.render()),
    ]
}
