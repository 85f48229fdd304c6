//! The regeneration's coefficient files: stage 8, export, writes the
//! regenerated set (name `regenerated`) as JSON, blob and generated Rust
//! module under `DIR/coefficients/`; [`write_model_tables`] writes the
//! tables its surfaces are fitted from under `DIR/model/` (called by stage
//! 5, where the set is built).

use std::path::Path;

use fertibond_predictor::CoefficientSet;

use super::bootstrap::BootstrapSummary;
use super::context::{factors_of, Ctx};
use super::error::{io_err, RegenError};
use crate::campaign::{self, RunRecord, RunSpec};
use crate::export;
use crate::measured::MeasuredSet;

/// Writes the coefficient files of `set` (stage `export`; without blob and
/// module when the predictor `refused` it; the JSON with the bootstrap's
/// `intervals`) and returns their paths.
pub(crate) fn run(
    ctx: &mut Ctx,
    set: &CoefficientSet,
    refused: bool,
    intervals: Option<&BootstrapSummary>,
) -> Result<Vec<String>, RegenError> {
    let dir = ctx.opts.out.join("coefficients");
    ctx.timed("export", |_| export_set(&dir, set, refused, intervals))
}

/// Writes the tables the regenerated surfaces and line are fitted from:
/// `dir/bbd_runs.csv` (the Box-Behnken runs that gave both responses, in
/// Table 7's columns) and `dir/measured.csv` (the measured samples).
pub(crate) fn write_model_tables(
    dir: &Path,
    bbd: &[(RunSpec, RunRecord)],
    measured: &MeasuredSet,
) -> Result<(), RegenError> {
    let mut t7 = String::from("run,A_N_per_m3,B_N_per_m3,D_Pa,E_mm,Y1_displacement_mm,Y2_load_N\n");
    let mut k = 0;
    for (s, r) in bbd {
        if let (Some(y1), Some(y2)) = (r.y1(), r.y2()) {
            k += 1;
            let f = factors_of(s);
            t7.push_str(&format!(
                "{k},{},{},{},{},{y1},{y2}\n",
                f[0], f[1], f[3], f[4]
            ));
        }
    }
    let bbd_path = dir.join("bbd_runs.csv");
    std::fs::write(&bbd_path, t7).map_err(io_err(&bbd_path))?;
    let mut ms = String::from("sample_id,moisture_content_pct,max_load_N\n");
    for s in &measured.samples {
        ms.push_str(&format!(
            "{},{},{}\n",
            s.sample_id.replace(',', ";"),
            s.moisture_content_pct,
            s.max_load_n
        ));
    }
    let m_path = dir.join("measured.csv");
    std::fs::write(&m_path, ms).map_err(io_err(&m_path))
}

/// Writes `dir/regenerated.json` (with `calibration_intervals`) and,
/// unless the predictor `refused` the set, `regenerated.blob` and
/// `regenerated.rs`; returns the files written.
fn export_set(
    dir: &Path,
    set: &CoefficientSet,
    refused: bool,
    intervals: Option<&BootstrapSummary>,
) -> Result<Vec<String>, RegenError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let extra = match intervals {
        Some(i) => Some(serde_json::to_value(i).map_err(export::ExportError::from)?),
        None => None,
    };
    let json = export::json::to_string_with_intervals(set, extra)?;
    // A set the predictor refuses gets no blob and no Rust module (it must
    // not pass for a usable built-in set); stale ones are removed.
    let blob = if refused {
        None
    } else {
        Some(export::blob::to_bytes(set)?)
    };
    let provenance = vec![
        "Regenerate: cargo run --release -p fertibond -- regenerate --quick --out DIR".to_string(),
        "(DIR/coefficients/regenerated.rs). Sources: fertibond's own DEM campaigns (Plackett-Burman,".into(),
        "steepest ascent, Box-Behnken) and the measured loads; see DIR/report.md.".into(),
    ];
    let rust = export::rust::module(set, "REGENERATED", &provenance);
    let mut out = Vec::new();
    for (name, bytes) in [
        ("regenerated.json", Some(json.into_bytes())),
        ("regenerated.blob", blob),
        ("regenerated.rs", (!refused).then(|| rust.into_bytes())),
    ] {
        let Some(bytes) = bytes else {
            let _ = std::fs::remove_file(dir.join(name));
            continue;
        };
        let p = dir.join(name);
        campaign::store::atomic_write(&p, &bytes)?;
        out.push(p.display().to_string());
    }
    Ok(out)
}
