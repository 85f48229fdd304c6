//! The fit's JSON report: the stable schema that scripts and the other
//! parts of fertibond read. `SCHEMA.md` beside this file documents every key.

use std::collections::BTreeMap;

use serde::Serialize;

use super::anova::{AnovaRow, Coefficient};
use super::error::FitError;
use super::model::{FittedModel, NamedCoding};
use super::reduce::Removed;
use super::terms::term_name;

/// The schema identifier written under `schema`.
pub const SCHEMA_ID: &str = "fertibond.fit/1";

/// One row of the coefficient table: the fitted model's [`Coefficient`]
/// (term name, estimate, standard error, t, p, VIF).
pub type CoefficientRow = Coefficient;

/// A factor as written in the report (also readable back as a coding file).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FactorEntry {
    /// Factor name.
    pub name: String,
    /// The CSV column it was read from.
    pub column: String,
    /// Actual value at coded 0.
    pub center: f64,
    /// Actual units per coded unit.
    pub half_range: f64,
}

/// The whole report (see `SCHEMA.md`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport {
    /// Always [`SCHEMA_ID`].
    pub schema: &'static str,
    /// The input file.
    pub source: String,
    /// The response column.
    pub response: String,
    /// The factors and their coding.
    pub factors: Vec<FactorEntry>,
    /// The model's terms in canonical order.
    pub terms: Vec<String>,
    /// Coded-unit coefficients by term name.
    pub coefficients_coded: BTreeMap<String, f64>,
    /// Actual-unit coefficients by term name (the expanded equation).
    pub coefficients_actual: BTreeMap<String, f64>,
    /// Coefficient inference, canonical order.
    pub coefficient_table: Vec<CoefficientRow>,
    /// ANOVA rows.
    pub anova: Vec<AnovaRow>,
    /// R².
    pub r2: f64,
    /// Adjusted R².
    pub adj_r2: f64,
    /// Predicted R² (null when a run has leverage 1).
    pub pred_r2: Option<f64>,
    /// Adequate precision (null for a perfect fit).
    pub adeq_precision: Option<f64>,
    /// CV % (null when the mean response is 0).
    pub cv_percent: Option<f64>,
    /// Residual standard deviation.
    pub std_dev: f64,
    /// Mean response.
    pub mean: f64,
    /// PRESS.
    pub press: Option<f64>,
    /// Runs.
    pub runs: usize,
    /// Terms dropped by backward elimination, in order (empty if none).
    pub removed: Vec<Removed>,
    /// The predictor's `CodedQuadratic`, or null when the model cannot be
    /// one (more than 7 factors, or a factor name over 16 bytes).
    pub coded_model: Option<fertibond_predictor::CodedQuadratic>,
}

impl FitReport {
    /// Builds the report of `model` (with the terms `removed` by a reduction).
    pub fn new(model: &FittedModel, removed: &[Removed]) -> Self {
        let names = model.factor_names();
        Self {
            schema: SCHEMA_ID,
            source: model.source.display().to_string(),
            response: model.response.clone(),
            factors: model
                .factors
                .iter()
                .map(|f| FactorEntry {
                    name: f.name.clone(),
                    column: f.column.clone(),
                    center: f.coding.center,
                    half_range: f.coding.half_range,
                })
                .collect(),
            terms: model.coefficients.iter().map(|c| c.name.clone()).collect(),
            coefficients_coded: model
                .coefficients
                .iter()
                .map(|c| (c.name.clone(), c.estimate))
                .collect(),
            coefficients_actual: model
                .actual_coefficients()
                .into_iter()
                .map(|(t, v)| (term_name(t, &names), v))
                .collect(),
            coefficient_table: model.coefficients.clone(),
            anova: model.anova.clone(),
            r2: model.stats.r2,
            adj_r2: model.stats.adj_r2,
            pred_r2: model.stats.pred_r2,
            adeq_precision: model.stats.adeq_precision,
            cv_percent: model.stats.cv_percent,
            std_dev: model.stats.std_dev,
            mean: model.stats.mean,
            press: model.stats.press,
            runs: model.stats.runs,
            removed: removed.to_vec(),
            coded_model: model.to_coded_quadratic().ok(),
        }
    }

    /// The report as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
    }
}

/// Reads a coding file: JSON, either a list of `{name, center, half_range}`
/// or a fit report (its `factors` are used; other keys are ignored).
pub fn read_coding_file(path: &std::path::Path) -> Result<Vec<NamedCoding>, FitError> {
    let text = std::fs::read_to_string(path).map_err(|source| FitError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let bad = |m: String| FitError::InvalidCoding(format!("{}: {m}", path.display()));
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let list = match &v {
        serde_json::Value::Array(_) => v.clone(),
        serde_json::Value::Object(o) => o
            .get("factors")
            .cloned()
            .ok_or_else(|| bad("expected a list of factors or an object with `factors`".into()))?,
        _ => {
            return Err(bad(
                "expected a list of factors or an object with `factors`".into(),
            ))
        }
    };
    let arr = list
        .as_array()
        .ok_or_else(|| bad("`factors` must be a list".into()))?;
    let mut out = Vec::with_capacity(arr.len());
    for (i, f) in arr.iter().enumerate() {
        let get = |k: &str| f.get(k);
        let name = get("name")
            .and_then(|n| n.as_str())
            .ok_or_else(|| bad(format!("factor {} has no string `name`", i + 1)))?;
        let num = |k: &str| -> Result<f64, FitError> {
            get(k)
                .and_then(|n| n.as_f64())
                .ok_or_else(|| bad(format!("factor `{name}` has no numeric `{k}`")))
        };
        out.push(NamedCoding {
            name: name.to_string(),
            center: num("center")?,
            half_range: num("half_range")?,
        });
    }
    Ok(out)
}
