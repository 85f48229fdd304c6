//! The coefficient set as JSON (serde's derived form of
//! [`CoefficientSet`]; unknown fields are rejected). A format-1 file, which
//! has no `uncertainty` key, reads as a set without prediction intervals.
//! A regeneration's file also holds the bootstrap intervals of its
//! parameters under [`INTERVALS_KEY`], which reading skips.

use fertibond_predictor::{CoefficientSet, Predictor};

use super::ExportError;

/// The top-level key of a coefficient JSON file that holds the
/// regeneration's bootstrap intervals of the calibrated parameters
/// ([`crate::regen::bootstrap::BootstrapSummary`]); not part of the set
/// (the predictor never sees it), skipped by [`from_str`].
pub const INTERVALS_KEY: &str = "calibration_intervals";

/// Pretty-printed JSON of `set`.
pub fn to_string(set: &CoefficientSet) -> Result<String, ExportError> {
    Ok(serde_json::to_string_pretty(set)? + "\n")
}

/// [`to_string`] with the calibration intervals under [`INTERVALS_KEY`]
/// (none: the plain set).
pub fn to_string_with_intervals(
    set: &CoefficientSet,
    intervals: Option<serde_json::Value>,
) -> Result<String, ExportError> {
    let Some(iv) = intervals else {
        return to_string(set);
    };
    let mut v = serde_json::to_value(set)?;
    if let Some(obj) = v.as_object_mut() {
        obj.insert(INTERVALS_KEY.into(), iv);
    }
    Ok(serde_json::to_string_pretty(&v)? + "\n")
}

/// Parses a set without the predictor's checks (a format-1 file without
/// intervals, [`INTERVALS_KEY`] skipped).
pub fn set_from_str_unchecked(text: &str) -> Result<CoefficientSet, ExportError> {
    let mut value: serde_json::Value = serde_json::from_str(text)?;
    if let Some(obj) = value.as_object_mut() {
        obj.remove(INTERVALS_KEY);
        if !obj.contains_key("uncertainty") {
            obj.insert(
                "uncertainty".into(),
                serde_json::to_value(fertibond_predictor::PredictionUncertainty::none())?,
            );
        }
    }
    Ok(serde_json::from_value(value)?)
}

/// Parses and validates a set (`origin` names it in errors).
pub fn from_str(text: &str, origin: &str) -> Result<CoefficientSet, ExportError> {
    let set = set_from_str_unchecked(text)?;
    Predictor::new(&set).map_err(|source| ExportError::Predictor {
        what: format!("coefficient set {origin}"),
        source,
    })?;
    Ok(set)
}
