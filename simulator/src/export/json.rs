//! The coefficient set as JSON (serde's derived form of
//! [`CoefficientSet`]; unknown fields are rejected). A format-1 file, which
//! has no `uncertainty` key, reads as a set without prediction intervals.

use fertibond_predictor::{CoefficientSet, Predictor};

use super::ExportError;

/// Pretty-printed JSON of `set`.
pub fn to_string(set: &CoefficientSet) -> Result<String, ExportError> {
    Ok(serde_json::to_string_pretty(set)? + "\n")
}

/// Parses and validates a set (`origin` names it in errors).
pub fn from_str(text: &str, origin: &str) -> Result<CoefficientSet, ExportError> {
    let mut value: serde_json::Value = serde_json::from_str(text)?;
    if let Some(obj) = value.as_object_mut() {
        if !obj.contains_key("uncertainty") {
            obj.insert(
                "uncertainty".into(),
                serde_json::to_value(fertibond_predictor::PredictionUncertainty::none())?,
            );
        }
    }
    let set: CoefficientSet = serde_json::from_value(value)?;
    Predictor::new(&set).map_err(|source| ExportError::Predictor {
        what: format!("coefficient set {origin}"),
        source,
    })?;
    Ok(set)
}
