//! Regenerating the `paper` coefficient set from the tables under `data/`.
//!
//! | model | source | fit |
//! | --- | --- | --- |
//! | Y2 maximum load (N) | `paper-simulation/table7_bbd_runs.csv` | full quadratic in coded A, B, D, E |
//! | Y1 displacement at peak (mm) | same | full quadratic in coded A, B, D, E |
//! | maximum load (N) vs moisture (%) | `measured/table9_max_load.csv` | straight line (Eq. 12 form) |
//! | Table-9 knots | `paper-simulation/table9_solver_parameters.csv` | none: copied |
//! | pellet E, ν, ρ | `measured/table1_intrinsic.csv` | none: copied |
//! | prediction intervals | the Y2 and moisture-line fits above | `(XᵀX)⁻¹`, MSE and ν of each fit |
//!
//! The surfaces are the *full* second-order models (15 terms), not the
//! paper's reduced Eq. 11: the predictor needs Y2 where the data put it, and
//! the full model's residual mean square is what Table 8 reports. Codings are
//! the fit engine's default (each factor's observed min and max map to ∓1),
//! which for the Box-Behnken design is exactly its design box.
//!
//! Constants not in any table, with their source in the paper (p. 50-51):
//! pellet diameter 6 mm and length 10 mm, steel shear modulus 7.9e4 MPa and
//! Poisson's ratio 0.3, and C fixed at 2.0e7 Pa for the Box-Behnken runs.

use std::path::{Path, PathBuf};

use fertibond_predictor::{
    CoefficientSet, FactorName, GeometryLimits, InverseMode, InverseSettings, ParameterKnot,
    PelletProperties, PredictionUncertainty, Predictor, Range, VaneMaterial, FORMAT_VERSION,
};

use super::ExportError;
use crate::fit::{fit_csv_full, FitSettings, FittedModel, ModelKind};

/// Pellet diameter, m (paper p. 50 and Conclusion 1: 6 mm).
pub const PELLET_DIAMETER_M: f64 = 6e-3;
/// Pellet length, m (paper p. 50 and Conclusion 1: 10 mm).
pub const PELLET_LENGTH_M: f64 = 10e-3;
/// Steel shear modulus, Pa (paper p. 51: 7.9e4 MPa).
pub const STEEL_SHEAR_MODULUS_PA: f64 = 7.9e10;
/// Steel Poisson's ratio, - (paper p. 51).
pub const STEEL_POISSON_RATIO: f64 = 0.3;
/// The critical normal stress C held fixed in Table 7, Pa.
pub const FIXED_C_PA: f64 = 2.0e7;
/// Accepted vane entry radii, m.
pub const ENTRY_RADIUS_RANGE_M: (f64, f64) = (0.01, 1.0);
/// Accepted safety factors on the impact speed, -.
pub const SAFETY_FACTOR_RANGE: (f64, f64) = (1.0, 10.0);

/// Where each table of the `paper` set comes from.
#[derive(Debug, Clone)]
pub struct PaperSources {
    /// The Box-Behnken runs (Table 7).
    pub bbd_runs: PathBuf,
    /// The measured maximum loads per moisture (Table 9, measured column).
    pub max_load: PathBuf,
    /// The paper's solver output (Table 9).
    pub table9: PathBuf,
    /// The pellet's intrinsic properties (Table 1).
    pub intrinsic: PathBuf,
}

impl PaperSources {
    /// The standard layout under `data_dir`.
    pub fn in_dir(data_dir: &Path) -> Self {
        Self {
            bbd_runs: data_dir.join("paper-simulation/table7_bbd_runs.csv"),
            max_load: data_dir.join("measured/table9_max_load.csv"),
            table9: data_dir.join("paper-simulation/table9_solver_parameters.csv"),
            intrinsic: data_dir.join("measured/table1_intrinsic.csv"),
        }
    }
}

#[derive(Debug, serde::Deserialize)]
#[allow(non_snake_case)]
struct Table9Row {
    moisture_content_pct: f64,
    #[allow(dead_code)]
    max_load_N: f64,
    A_N_per_m3: f64,
    B_N_per_m3: f64,
    D_Pa: f64,
    E_mm: f64,
}

#[derive(Debug, serde::Deserialize)]
struct MeasuredRow {
    moisture_content_pct: f64,
}

#[derive(Debug, serde::Deserialize)]
#[allow(non_snake_case)]
struct IntrinsicRow {
    #[allow(dead_code)]
    material: String,
    poisson_ratio: f64,
    #[allow(dead_code)]
    elastic_modulus_MPa: f64,
    elastic_modulus_Pa: f64,
    density_kg_per_m3: f64,
}

fn read_rows<T: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<T>, ExportError> {
    let text = std::fs::read(path).map_err(|source| ExportError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_slice());
    let lines = crate::csv_lines::LineIndex::new(&text, None);
    let mut rows = Vec::new();
    for r in rdr.deserialize() {
        let row: T = r.map_err(|e| ExportError::Csv {
            path: path.to_path_buf(),
            line: lines.error_line(&e),
            message: crate::csv_lines::error_message(&e),
        })?;
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(ExportError::Csv {
            path: path.to_path_buf(),
            line: 1,
            message: "no data rows".into(),
        });
    }
    Ok(rows)
}

fn fit(
    what: &'static str,
    path: &Path,
    response: &str,
    factors: &[&str],
    kind: ModelKind,
) -> Result<FittedModel, ExportError> {
    fit_csv_full(path, response, factors, &FitSettings::new(kind)).map_err(|source| {
        ExportError::Fit {
            what,
            path: path.to_path_buf(),
            source: Box::new(source),
        }
    })
}

/// The fit as the predictor's coded quadratic and its interval data.
fn exchange(
    what: &'static str,
    path: &Path,
    m: &FittedModel,
) -> Result<
    (
        fertibond_predictor::CodedQuadratic,
        fertibond_predictor::ModelUncertainty,
    ),
    ExportError,
> {
    let err = |source| ExportError::Fit {
        what,
        path: path.to_path_buf(),
        source: Box::new(source),
    };
    Ok((
        m.to_coded_quadratic().map_err(err)?,
        m.to_model_uncertainty().map_err(err)?,
    ))
}

/// Regenerates the `paper` set from the tables under `data_dir`.
pub fn paper_set(data_dir: &Path) -> Result<CoefficientSet, ExportError> {
    from_sources(&PaperSources::in_dir(data_dir), "paper")
}

/// Regenerates a set named `name` from `src`.
pub fn from_sources(src: &PaperSources, name: &str) -> Result<CoefficientSet, ExportError> {
    let abde = ["A", "B", "D", "E"];
    let y2 = "Y2 (maximum load)";
    let (max_load, max_load_u) = exchange(
        y2,
        &src.bbd_runs,
        &fit(y2, &src.bbd_runs, "Y2", &abde, ModelKind::Quadratic)?,
    )?;
    let y1 = "Y1 (displacement at peak)";
    let (displacement, _) = exchange(
        y1,
        &src.bbd_runs,
        &fit(y1, &src.bbd_runs, "Y1", &abde, ModelKind::Quadratic)?,
    )?;
    let ml = "maximum load vs moisture";
    let (moisture_load, moisture_u) = exchange(
        ml,
        &src.max_load,
        &fit(
            ml,
            &src.max_load,
            "max_load",
            &["moisture"],
            ModelKind::Linear,
        )?,
    )?;
    // The validity range is the span of the measured moistures, read as
    // printed (not recomputed from the coding, which can round by an ulp).
    let measured = read_rows::<MeasuredRow>(&src.max_load)?;
    let m_min = measured
        .iter()
        .map(|r| r.moisture_content_pct)
        .fold(f64::INFINITY, f64::min);
    let m_max = measured
        .iter()
        .map(|r| r.moisture_content_pct)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut table = heapless::Vec::new();
    for (i, r) in read_rows::<Table9Row>(&src.table9)?.into_iter().enumerate() {
        table
            .push(ParameterKnot {
                moisture_pct: r.moisture_content_pct,
                params: [r.A_N_per_m3, r.B_N_per_m3, r.D_Pa, r.E_mm],
            })
            .map_err(|_| ExportError::Csv {
                path: src.table9.clone(),
                line: i as u64 + 2,
                message: format!("more than {} knots", fertibond_predictor::MAX_KNOTS),
            })?;
    }
    let intrinsic = read_rows::<IntrinsicRow>(&src.intrinsic)?;
    let pellet_row = intrinsic.first().ok_or_else(|| ExportError::Csv {
        path: src.intrinsic.clone(),
        line: 1,
        message: "no data rows".into(),
    })?;
    let mut set_name = FactorName::new();
    set_name
        .push_str(name)
        .map_err(|_| ExportError::Predictor {
            what: format!("set name {name:?}"),
            source: fertibond_predictor::Error::Capacity {
                what: "bytes in a set name",
                capacity: 16,
            },
        })?;
    let set = CoefficientSet {
        format_version: FORMAT_VERSION,
        name: set_name,
        moisture_range_pct: Range {
            min: m_min,
            max: m_max,
        },
        moisture_load,
        max_load,
        displacement,
        fixed_c_pa: FIXED_C_PA,
        inverse: InverseSettings {
            anchor_coded: [0.0; 4],
            default_mode: InverseMode::MinimumDistance,
        },
        table,
        pellet: PelletProperties {
            diameter_m: PELLET_DIAMETER_M,
            length_m: PELLET_LENGTH_M,
            density_kg_per_m3: pellet_row.density_kg_per_m3,
            youngs_modulus_pa: pellet_row.elastic_modulus_Pa,
            poisson_ratio: pellet_row.poisson_ratio,
        },
        vane: VaneMaterial {
            shear_modulus_pa: STEEL_SHEAR_MODULUS_PA,
            poisson_ratio: STEEL_POISSON_RATIO,
        },
        geometry_limits: GeometryLimits {
            entry_radius_m: Range {
                min: ENTRY_RADIUS_RANGE_M.0,
                max: ENTRY_RADIUS_RANGE_M.1,
            },
            safety_factor: Range {
                min: SAFETY_FACTOR_RANGE.0,
                max: SAFETY_FACTOR_RANGE.1,
            },
        },
        uncertainty: PredictionUncertainty {
            moisture_load: moisture_u,
            max_load: max_load_u,
        },
    };
    Predictor::new(&set).map_err(|source| ExportError::Predictor {
        what: format!("the regenerated {name} set"),
        source,
    })?;
    Ok(set)
}
