//! `fertibond predict` and `fertibond export`.
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context};
use fertibond::export;
use fertibond_predictor::{
    builtin, Bounds, CoefficientSet, Confidence, InverseMode, Prediction, Predictor, Saturation,
    SpreaderGeometry,
};

/// Arguments of `fertibond predict`.
#[derive(Debug, clap::Args)]
pub struct PredictArgs {
    /// Moisture content, % (wet basis).
    #[arg(long, allow_hyphen_values = true)]
    moisture: f32,
    /// Coefficient set: a built-in name (`paper`, `simulation`) or a path to
    /// a blob (`.bin`/`.blob`) or JSON (`.json`) file written by `fertibond export`.
    #[arg(long, default_value = "paper")]
    set: String,
    /// How parameters are chosen: `minimum-distance` (exact on the Y2 level
    /// set) or `table9` (PCHIP through the paper's Table 9).
    #[arg(long, value_enum, default_value_t = ModeArg::MinimumDistance)]
    mode: ModeArg,
    /// Vane entry radius, m.
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
    entry_radius_m: f32,
    /// Safety factor on the impact speed.
    #[arg(long, default_value_t = 1.5, allow_hyphen_values = true)]
    safety_factor: f32,
    /// Clamp out-of-range or unreachable inputs (and report it) instead of failing.
    #[arg(long)]
    saturate: bool,
    /// Print JSON instead of `key = value` lines.
    #[arg(long)]
    json: bool,
    /// Confidence of the prediction bounds (two-sided): 0.8, 0.9, 0.95,
    /// 0.98, 0.99, 0.995, 0.998 or 0.999. Bounds are printed when the set
    /// carries prediction intervals (format 2).
    #[arg(long, default_value_t = 0.95)]
    confidence: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, clap::ValueEnum)]
enum ExportFormat {
    Blob,
    Edem,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum ModeArg {
    MinimumDistance,
    Table9,
}

/// Arguments of `fertibond export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// What to write: `blob` (the predictor's blob and JSON, and with
    /// `--rust` its generated module, regenerated from `--data`) or `edem`
    /// (the set's bonding parameters per moisture and Table 2's contact
    /// coefficients in EDEM's field names and units, as CSV).
    #[arg(long, value_enum, default_value_t = ExportFormat::Blob)]
    format: ExportFormat,
    /// Which set: for `blob`, the set to regenerate (`paper`; the
    /// `simulation` set comes from `fertibond regenerate`); for `edem`, a
    /// built-in name (`paper`, `simulation`) or a blob or JSON file.
    #[arg(long, default_value = "paper")]
    set: String,
    /// `edem`: the CSV to write (default: `<out-dir>/<set>_edem.csv`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// `edem`: the material file (Tables 1 and 2, `data/material/README.md`;
    /// default: the tables under `--data`).
    #[arg(long)]
    material: Option<PathBuf>,
    /// `edem`: the bonded spheres' radius, mm, to add Bonding V2's Bonded
    /// Disk Scale (bonded disk radius / sphere radius).
    #[arg(long)]
    sphere_radius_mm: Option<f64>,
    /// The data directory.
    #[arg(long, default_value = "data")]
    data: PathBuf,
    /// Directory for `<set>.blob` and `<set>.json`.
    #[arg(long, default_value = "data/coefficients")]
    out_dir: PathBuf,
    /// Also write the generated Rust module here (the committed one is
    /// `predictor/src/builtin/paper.rs`).
    #[arg(long)]
    rust: Option<PathBuf>,
}

/// The validated run configuration of `fertibond predict`.
struct PredictConfig {
    set_label: String,
    set: CoefficientSet,
    mode: InverseMode,
    moisture_pct: f32,
    geometry: SpreaderGeometry,
    saturate: bool,
    json: bool,
    confidence: Confidence,
}

fn load_set(spec: &str) -> anyhow::Result<CoefficientSet> {
    if let Some(s) = builtin::by_name(spec) {
        return Ok(s);
    }
    let path = Path::new(spec);
    if !path.exists() {
        bail!("--set {spec:?} is neither a built-in set (paper, simulation) nor an existing file");
    }
    let bytes = std::fs::read(path)
        .with_context(|| format!("reading coefficient set {}", path.display()))?;
    let origin = path.display().to_string();
    let set = if path.extension().is_some_and(|e| e == "json") {
        let text = String::from_utf8(bytes).with_context(|| format!("{origin} is not UTF-8"))?;
        export::json::from_str(&text, &origin)
            .with_context(|| format!("reading coefficient set {origin}"))?
    } else {
        export::blob::from_bytes(&bytes, &origin)?
    };
    Ok(set)
}

impl PredictConfig {
    fn from_args(a: PredictArgs) -> anyhow::Result<Self> {
        Ok(Self {
            set: load_set(&a.set)?,
            set_label: a.set,
            mode: match a.mode {
                ModeArg::MinimumDistance => InverseMode::MinimumDistance,
                ModeArg::Table9 => InverseMode::Table9,
            },
            moisture_pct: a.moisture,
            geometry: SpreaderGeometry {
                vane_entry_radius_m: a.entry_radius_m,
                safety_factor: a.safety_factor,
            },
            saturate: a.saturate,
            json: a.json,
            confidence: Confidence::from_level(a.confidence).with_context(|| {
                format!(
                    "--confidence {}: must be one of {}",
                    a.confidence,
                    Confidence::ALL
                        .iter()
                        .map(|c| c.level().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })?,
        })
    }
}

fn fields(p: &Prediction) -> [(&'static str, f32); 10] {
    [
        ("max_load_N", p.max_load_n),
        ("A_N_per_m3", p.a_n_per_m3),
        ("B_N_per_m3", p.b_n_per_m3),
        ("C_Pa", p.c_pa),
        ("D_Pa", p.d_pa),
        ("E_mm", p.e_mm),
        ("displacement_at_peak_mm", p.displacement_at_peak_mm),
        ("surface_load_N", p.surface_load_n),
        ("impact_speed_limit_m_per_s", p.impact_speed_limit_m_per_s),
        ("disc_speed_limit_rpm", p.disc_speed_limit_rpm),
    ]
}

fn bound_fields(b: &Bounds) -> [(&'static str, f32); 6] {
    [
        ("max_load_lower_N", b.max_load_lower_n),
        ("max_load_upper_N", b.max_load_upper_n),
        ("disc_speed_limit_lower_rpm", b.disc_speed_limit_lower_rpm),
        ("disc_speed_limit_upper_rpm", b.disc_speed_limit_upper_rpm),
        ("surface_load_lower_N", b.surface_load_lower_n),
        ("surface_load_upper_N", b.surface_load_upper_n),
    ]
}

/// A number as JSON through its `f32` value (the firmware's shortest
/// round-trip digits); NaN and infinities, which JSON lacks, as `null`.
fn json_f32(v: f32) -> anyhow::Result<serde_json::Value> {
    if !v.is_finite() {
        return Ok(serde_json::Value::Null);
    }
    Ok(serde_json::from_str(&serde_json::to_string(&v)?)?)
}

fn saturation_names(s: &Saturation) -> Vec<&'static str> {
    let mut v = Vec::new();
    if s.moisture_non_finite {
        v.push("moisture_non_finite");
    }
    if s.moisture_clamped {
        v.push("moisture_clamped");
    }
    if s.target_clamped {
        v.push("target_clamped");
    }
    if s.geometry_clamped {
        v.push("geometry_clamped");
    }
    v
}

pub fn run(a: PredictArgs) -> anyhow::Result<ExitCode> {
    let cfg = PredictConfig::from_args(a)?;
    let predictor = Predictor::new(&cfg.set)
        .and_then(|p| p.with_mode(cfg.mode))
        .with_context(|| format!("compiling coefficient set {:?}", cfg.set_label))?;
    let (prediction, sat) = if cfg.saturate {
        predictor.predict_saturating(cfg.moisture_pct, &cfg.geometry)
    } else {
        let r = predictor.predict(cfg.moisture_pct, &cfg.geometry);
        let hint = match (&r, cfg.mode) {
            (Err(fertibond_predictor::Error::Infeasible { .. }), InverseMode::MinimumDistance) => {
                " (the moisture-to-load line asks for a load that no bonding parameters inside the Box-Behnken box give: data/PAPER_ERRATA.md, \"Moisture model and inverse\", item 5; `--mode table9` interpolates the paper's own Table 9 parameters instead)"
            }
            _ => "",
        };
        let p = r.with_context(|| {
            format!(
                "predicting at moisture {} % (entry radius {} m, safety factor {}) with set {:?}{hint}; --saturate clamps instead",
                cfg.moisture_pct, cfg.geometry.vane_entry_radius_m, cfg.geometry.safety_factor, cfg.set_label
            )
        })?;
        (p, Saturation::default())
    };
    let mode = match cfg.mode {
        InverseMode::MinimumDistance => "minimum-distance",
        InverseMode::Table9 => "table9",
    };
    // Bounds where the set carries intervals and the moisture is in range
    // (a saturated prediction has none: its moisture was clamped or
    // replaced).
    let bounds = if predictor.has_bounds().0 && !sat.moisture_clamped && !sat.moisture_non_finite {
        match predictor.predict_bounds(cfg.moisture_pct, &cfg.geometry, cfg.confidence) {
            Ok((_, b)) => Some(b),
            Err(fertibond_predictor::Error::Infeasible { .. }) => None,
            Err(e) => return Err(e).context("prediction bounds"),
        }
    } else {
        None
    };
    let sat_names = saturation_names(&sat);
    if cfg.json {
        // Serialized through f32 fields so each number prints in f32's
        // shortest round-trip form (the firmware's numbers, digit for digit).
        let mut obj = serde_json::Map::new();
        obj.insert("set".into(), cfg.set.name.as_str().into());
        obj.insert("mode".into(), mode.into());
        let nums = [
            ("moisture_pct", cfg.moisture_pct),
            ("entry_radius_m", cfg.geometry.vane_entry_radius_m),
            ("safety_factor", cfg.geometry.safety_factor),
        ];
        for (k, v) in nums.into_iter().chain(fields(&prediction)) {
            let text = serde_json::to_string(&v)?;
            obj.insert(k.into(), serde_json::from_str::<serde_json::Value>(&text)?);
        }
        obj.insert("saturated".into(), serde_json::json!(sat_names));
        match &bounds {
            Some(b) => {
                let mut bo = serde_json::Map::new();
                bo.insert("confidence".into(), serde_json::json!(b.confidence.level()));
                for (k, v) in bound_fields(b) {
                    bo.insert(k.into(), json_f32(v)?);
                }
                obj.insert("bounds".into(), serde_json::Value::Object(bo));
            }
            None => {
                obj.insert("bounds".into(), serde_json::Value::Null);
            }
        }
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::Value::Object(obj))?
        );
    } else {
        println!("set = {}", cfg.set.name.as_str());
        println!("mode = {mode}");
        println!("moisture_pct = {}", cfg.moisture_pct);
        println!("entry_radius_m = {}", cfg.geometry.vane_entry_radius_m);
        println!("safety_factor = {}", cfg.geometry.safety_factor);
        for (k, v) in fields(&prediction) {
            println!("{k} = {v}");
        }
        println!(
            "saturated = {}",
            if sat_names.is_empty() {
                "none".to_string()
            } else {
                sat_names.join(",")
            }
        );
        match &bounds {
            Some(b) => {
                println!("confidence = {}", b.confidence.level());
                for (k, v) in bound_fields(b) {
                    println!("{k} = {v}");
                }
            }
            None => println!("bounds = none (the set carries no prediction intervals, or the prediction was saturated or infeasible)"),
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `fertibond export --format edem`.
fn export_edem(a: &ExportArgs) -> anyhow::Result<ExitCode> {
    use fertibond::measured::MaterialFile;
    let set = load_set(&a.set)?;
    let (material, origin) = match &a.material {
        Some(p) => (MaterialFile::read(p)?, p.clone()),
        None => (
            MaterialFile::from_data_dir(&a.data)?,
            a.data.join("measured/table2_contact_ranges.csv"),
        ),
    };
    let contact = material.choice(&origin)?;
    let text = export::edem::sheet(&set, &material, &contact, a.sphere_radius_mm)
        .with_context(|| format!("the EDEM sheet of set {:?}", a.set))?;
    let label = Path::new(&a.set)
        .file_stem()
        .map_or_else(|| a.set.clone(), |s| s.to_string_lossy().into_owned());
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| a.out_dir.join(format!("{label}_edem.csv")));
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(&out, text).with_context(|| format!("writing {}", out.display()))?;
    println!("wrote {} ({} knots)", out.display(), set.table.len());
    Ok(ExitCode::SUCCESS)
}

pub fn export(a: ExportArgs) -> anyhow::Result<ExitCode> {
    if a.format == ExportFormat::Edem {
        return export_edem(&a);
    }
    let set = match a.set.as_str() {
        "paper" => export::paper_set(&a.data).with_context(|| format!("regenerating the paper set from {}", a.data.display()))?,
        "simulation" => bail!("the `simulation` set is regenerated from fertibond's own DEM campaigns by `fertibond regenerate --quick --out DIR` (DIR/coefficients/regenerated.{{json,blob,rs}}), not by `export`"),
        other => bail!("unknown set {other:?}: expected `paper`"),
    };
    std::fs::create_dir_all(&a.out_dir)
        .with_context(|| format!("creating {}", a.out_dir.display()))?;
    let blob = export::blob::to_bytes(&set)?;
    let blob_path = a.out_dir.join(format!("{}.blob", a.set));
    std::fs::write(&blob_path, &blob)
        .with_context(|| format!("writing {}", blob_path.display()))?;
    let json_path = a.out_dir.join(format!("{}.json", a.set));
    std::fs::write(&json_path, export::json::to_string(&set)?)
        .with_context(|| format!("writing {}", json_path.display()))?;
    println!("wrote {} ({} bytes)", blob_path.display(), blob.len());
    println!("wrote {}", json_path.display());
    if let Some(rust) = a.rust {
        let text = export::rust::module(
            &set,
            &a.set.to_uppercase(),
            &export::rust::provenance(&a.set),
        );
        std::fs::write(&rust, text).with_context(|| format!("writing {}", rust.display()))?;
        println!("wrote {}", rust.display());
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::super::Opts;

    fn run(args: &[&str]) -> anyhow::Result<std::process::ExitCode> {
        let mut v = vec!["fertibond"];
        v.extend_from_slice(args);
        super::super::run(Opts::try_parse_from(v)?)
    }

    #[test]
    fn predict_succeeds_in_range_and_fails_out_of_range_unless_saturating() {
        assert!(run(&["predict", "--moisture", "12.4"]).is_ok());
        assert!(run(&[
            "predict",
            "--moisture",
            "12.4",
            "--json",
            "--mode",
            "table9"
        ])
        .is_ok());
        let e = run(&["predict", "--moisture", "18.9"]).expect_err("infeasible target");
        assert!(format!("{e:#}").contains("reachable range"), "{e:#}");
        assert!(run(&["predict", "--moisture", "18.9", "--saturate"]).is_ok());
        let e = run(&["predict", "--moisture", "25"]).expect_err("out of range");
        assert!(
            format!("{e:#}").contains("outside its valid range"),
            "{e:#}"
        );
        assert!(run(&["predict", "--moisture", "NaN"]).is_err());
        assert!(run(&["predict", "--moisture", "NaN", "--saturate"]).is_ok());
        assert!(run(&["predict", "--moisture", "12", "--entry-radius-m", "-1"]).is_err());
        assert!(run(&[
            "predict",
            "--moisture",
            "12",
            "--confidence",
            "0.99",
            "--json"
        ])
        .is_ok());
        let e = run(&["predict", "--moisture", "12", "--confidence", "0.97"]).expect_err("level");
        assert!(format!("{e:#}").contains("0.95"), "{e:#}");
    }

    #[test]
    fn predict_reads_sets_from_files_and_rejects_unknown_ones() {
        let e =
            run(&["predict", "--moisture", "12", "--set", "no-such-set"]).expect_err("unknown set");
        assert!(format!("{e:#}").contains("no-such-set"));
        assert!(run(&["predict", "--moisture", "12", "--set", "simulation"]).is_ok());
        assert!(run(&["export", "--set", "simulation"]).is_err());
        let dir = tempfile::tempdir().expect("tempdir");
        let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data");
        let out = dir.path().to_str().expect("utf-8 path");
        let data = data.to_str().expect("utf-8 path");
        assert!(run(&["export", "--data", data, "--out-dir", out]).is_ok());
        for f in ["paper.blob", "paper.json"] {
            let p = dir.path().join(f);
            assert!(run(&[
                "predict",
                "--moisture",
                "12",
                "--set",
                p.to_str().expect("utf-8")
            ])
            .is_ok());
        }
        let sheet = dir.path().join("paper_edem.csv");
        assert!(run(&[
            "export",
            "--format",
            "edem",
            "--data",
            data,
            "--out",
            sheet.to_str().expect("utf-8"),
            "--sphere-radius-mm",
            "0.5"
        ])
        .is_ok());
        assert!(std::fs::read_to_string(&sheet)
            .expect("sheet")
            .contains("Bonded Disk Scale"));
        assert!(run(&["export", "--format", "edem", "--sphere-radius-mm", "-1"]).is_err());
        let bad = dir.path().join("bad.blob");
        std::fs::write(&bad, b"FBCS not a blob").expect("write");
        let e = run(&[
            "predict",
            "--moisture",
            "12",
            "--set",
            bad.to_str().expect("utf-8"),
        ])
        .expect_err("corrupt");
        assert!(format!("{e:#}").contains("bad.blob"), "{e:#}");
    }
}
