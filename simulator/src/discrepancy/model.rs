//! The model directory (`--model DIR`).
//!
//! A model directory holds:
//!
//! - `model.json` ([`ModelFile`]): the current model's prediction of each
//!   response at a moisture `w` (% w.b.) and pellet length `L` (mm),
//!
//!   `Y_k(w, L) = (a_k + b_k w) (L / L_ref)^(p_k) exp(l_e,k(m(w)))`,
//!
//!   with the baseline line `a_k + b_k w` at the reference length `L_ref`,
//!   a length exponent `p_k` (1 for the maximum load and the stiffness, whose
//!   load path across a side-lying cylinder scales with its length; 0 for
//!   the displacement), and, in an augmented model, an effect `e` with its
//!   moisture law `m(w)` and its cached response surface `l_e,k`
//!   ([`super::campaign`]);
//! - the sensitivity cache `sensitivity.json` (path in `model.json`,
//!   relative to the directory);
//! - optionally a predictor coefficient set (path in `model.json`) whose
//!   `moisture_load` is regenerated from the augmented model.
//!
//! `fertibond synth --build-cache DIR` writes a model directory whose
//! baseline is the coarse DEM pellet at the Box-Behnken centre, with the
//! paper's moisture slope (Eq. 12, -2.9 N per %, relative to its value at
//! 12.4 %) on the maximum load. `data/discrepancy/paper-model/` is the
//! paper's own model: Eq. 12, `Y = -2.9 M + 116.193`, for the maximum load
//! only.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::campaign::{Response, SensitivityCache};
use super::DiscrepancyError;
use crate::effects::Effect;

/// A baseline line `a + b w` at the reference length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Line {
    /// Intercept a (the response's unit).
    pub intercept: f64,
    /// Slope b per % moisture (the response's unit per %).
    pub slope_per_pct: f64,
}

/// `model.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Format version (1).
    pub format_version: u32,
    /// A name for reports.
    pub name: String,
    /// Reference pellet length L_ref (mm).
    pub reference_length_mm: f64,
    /// Length exponents p_k for max load, displacement, stiffness (-).
    pub length_exponents: [f64; 3],
    /// Baseline lines for max load (N), displacement at max (mm), initial
    /// stiffness (N/mm); `null` where the model does not predict it.
    pub baseline: [Option<Line>; 3],
    /// The effect and its fitted law (`null`: the baseline model).
    pub effect: Option<Effect>,
    /// The sensitivity cache, relative to the directory.
    pub sensitivity: String,
    /// A predictor coefficient set to regenerate, relative to the directory.
    pub coefficients: Option<String>,
}

/// A loaded model directory.
#[derive(Debug, Clone)]
pub struct Model {
    /// Its directory.
    pub dir: PathBuf,
    /// `model.json`.
    pub file: ModelFile,
    /// The sensitivity cache.
    pub cache: SensitivityCache,
}

impl Model {
    /// Loads `DIR/model.json` and its cache.
    pub fn load(dir: &Path) -> Result<Self, DiscrepancyError> {
        let p = dir.join("model.json");
        let text = std::fs::read_to_string(&p).map_err(|e| DiscrepancyError::io(&p, e))?;
        let file: ModelFile = serde_json::from_str(&text).map_err(|e| DiscrepancyError::Json {
            path: p.display().to_string(),
            source: e,
        })?;
        let bad = |why: String| DiscrepancyError::Format {
            path: p.display().to_string(),
            why,
        };
        if file.format_version != 1 {
            return Err(bad(format!(
                "format_version {} (expected 1)",
                file.format_version
            )));
        }
        if !(file.reference_length_mm.is_finite() && file.reference_length_mm > 0.0) {
            return Err(bad(format!(
                "reference_length_mm = {} must be > 0",
                file.reference_length_mm
            )));
        }
        if file.baseline[0].is_none() {
            return Err(bad("baseline[0] (max load) is required".into()));
        }
        if let Some(e) = &file.effect {
            e.law.validate()?;
        }
        let cache = SensitivityCache::read(&dir.join(&file.sensitivity))?;
        Ok(Model {
            dir: dir.to_path_buf(),
            file,
            cache,
        })
    }

    /// The baseline prediction of response `r` (no effect), if the model has one.
    pub fn baseline(&self, r: Response, w_pct: f64, length_mm: Option<f64>) -> Option<f64> {
        let l = self.file.baseline[r.index()]?;
        let y = l.intercept + l.slope_per_pct * w_pct;
        let ratio =
            length_mm.unwrap_or(self.file.reference_length_mm) / self.file.reference_length_mm;
        let y = y * ratio.powf(self.file.length_exponents[r.index()]);
        (y.is_finite() && y > 0.0).then_some(y)
    }

    /// `ln(Y/Y_baseline)` of an effect at moisture `w` (0 if no surface).
    pub fn effect_log_ratio(&self, e: &Effect, r: Response, w_pct: f64) -> Option<f64> {
        let s = self.cache.surfaces(e.kind)?.surfaces[r.index()]?;
        Some(s.eval(e.law.magnitude(w_pct)))
    }

    /// The full prediction (with the model's effect, if any).
    pub fn predict(&self, r: Response, w_pct: f64, length_mm: Option<f64>) -> Option<f64> {
        let b = self.baseline(r, w_pct, length_mm)?;
        match &self.file.effect {
            Some(e) => Some(b * self.effect_log_ratio(e, r, w_pct).unwrap_or(0.0).exp()),
            None => Some(b),
        }
    }

    /// Writes `model.json` (atomic).
    pub fn write_file(file: &ModelFile, dir: &Path) -> Result<(), DiscrepancyError> {
        let p = dir.join("model.json");
        let text = serde_json::to_string_pretty(file).map_err(|e| DiscrepancyError::Json {
            path: p.display().to_string(),
            source: e,
        })?;
        super::write_atomic(&p, text.as_bytes())
    }
}

/// The paper's moisture slope relative to its load at 12.4 % (Eq. 12:
/// `-2.9 / (116.193 - 2.9 * 12.4)`, 1/%).
pub fn paper_relative_slope() -> f64 {
    -2.9 / (116.193 - 2.9 * 12.4)
}

/// The baseline model of a freshly built cache: the DEM no-effect means at
/// 12.4 %, the paper's relative moisture slope on the maximum load, flat
/// displacement and stiffness.
pub fn baseline_from_cache(cache: &SensitivityCache, sensitivity: &str) -> ModelFile {
    let beta = paper_relative_slope();
    let mut baseline = [None; 3];
    for r in Response::ALL {
        if let Some(y0) = cache.baseline_mean[r.index()] {
            baseline[r.index()] = Some(if r == Response::MaxLoad {
                Line {
                    intercept: y0 * (1.0 - beta * 12.4),
                    slope_per_pct: y0 * beta,
                }
            } else {
                Line {
                    intercept: y0,
                    slope_per_pct: 0.0,
                }
            });
        }
    }
    ModelFile {
        format_version: 1,
        name: "coarse DEM baseline (Box-Behnken centre, paper's Eq. 12 moisture slope)".into(),
        reference_length_mm: cache.spec.length_mm,
        length_exponents: [1.0, 0.0, 1.0],
        baseline,
        effect: None,
        sensitivity: sensitivity.into(),
        coefficients: None,
    }
}
