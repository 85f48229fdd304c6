//! The calibration's files: `calibration.csv` (one row per candidate),
//! `best.toml` (the calibrated construction), `summary.json` and
//! `report.md`.

use std::path::Path;

use super::{Calibration, CalibrationError};
use crate::campaign::store::atomic_write;

/// Writes every file into `out`.
pub(super) fn write(out: &Path, cal: &Calibration) -> Result<(), CalibrationError> {
    let put = |name: &str, text: String| {
        let path = out.join(name);
        atomic_write(&path, text.as_bytes()).map_err(|e| CalibrationError::Io {
            path: path.clone(),
            source: std::io::Error::other(crate::error_chain::error_chain(&e)),
        })
    };
    put("calibration.csv", csv(cal))?;
    let toml = toml::to_string(&cal.best)
        .map_err(|e| CalibrationError::Options(format!("the best construction as TOML: {e}")))?;
    put(
        "best.toml",
        format!(
            "# The construction calibrated by `fertibond edem-calibrate` (report.md beside this file)\n{toml}"
        ),
    )?;
    let json =
        serde_json::to_string_pretty(cal).map_err(|e| CalibrationError::Options(e.to_string()))?;
    put("summary.json", json)?;
    put("report.md", markdown(cal))?;
    Ok(())
}

fn csv(cal: &Calibration) -> String {
    let keys: Vec<String> = cal
        .ranked
        .first()
        .map(|(c, _)| c.settings.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    let mut s = format!(
        "rank,candidate,{}gap_mm,Y2_mean_abs_error_pct,Y1_mean_abs_error_pct,score,points\n",
        keys.iter().map(|k| format!("{k},")).collect::<String>()
    );
    for (i, (c, sc)) in cal.ranked.iter().enumerate() {
        s.push_str(&format!(
            "{},{},{}{},{:.3},{:.3},{:.3},{}\n",
            i + 1,
            c.name,
            c.settings
                .iter()
                .map(|(_, v)| format!("{v},"))
                .collect::<String>(),
            sc.gap_mm,
            sc.y2_mean_abs_error_pct,
            sc.y1_mean_abs_error_pct,
            sc.total,
            sc.points
        ));
    }
    s
}

fn markdown(cal: &Calibration) -> String {
    let mut s = String::from("# EDEM construction calibration\n\nEach candidate ran at every EDEM point of the fit tables; the plate gap is fitted to Y1 without new runs; score = mean |Y2 error| + mean |Y1 error| (%). `calibration.csv` has every row.\n\n| rank | candidate | gap (mm) | mean abs. Y2 error | mean abs. Y1 error | score |\n| --- | --- | --- | --- | --- | --- |\n");
    for (i, (c, sc)) in cal.ranked.iter().enumerate() {
        s.push_str(&format!(
            "| {} | `{}` | {:.2} | {:.1} % | {:.1} % | {:.1} |\n",
            i + 1,
            c.name,
            sc.gap_mm,
            sc.y2_mean_abs_error_pct,
            sc.y1_mean_abs_error_pct,
            sc.total
        ));
    }
    s.push_str("\n## The best candidate at the fit tables\n\n");
    s.push_str(&tables(&cal.fit));
    if let Some(h) = &cal.holdout {
        s.push_str("\n## The best construction at the hold-out tables (its gap set; not seen by the fit)\n\n");
        s.push_str(&tables(h));
        s.push_str("\nThe hold-out's per-point table and plots: `holdout/report.md`.\n");
    }
    s
}

fn tables(p: &crate::study::edem_parity::Parity) -> String {
    let mut s = String::from("| table | points | mean abs. Y2 error | largest (point) | mean abs. Y1 error | largest |\n| --- | --- | --- | --- | --- | --- |\n");
    for t in &p.tables {
        s.push_str(&format!(
            "| {} | {} | {:.1} % | {:.1} % ({}) | {:.1} % | {:.1} % |\n",
            t.label(),
            t.points,
            t.mean_abs_y2_error_pct,
            t.max_abs_y2_error_pct,
            t.worst_y2,
            t.mean_abs_y1_error_pct,
            t.max_abs_y1_error_pct
        ));
    }
    s
}
