//! The coefficient set as JSON (serde's derived form of
//! [`CoefficientSet`]; unknown fields are rejected).

use fertibond_predictor::{CoefficientSet, Predictor};

use super::ExportError;

/// Pretty-printed JSON of `set`.
pub fn to_string(set: &CoefficientSet) -> Result<String, ExportError> {
    Ok(serde_json::to_string_pretty(set)? + "\n")
}

/// Parses and validates a set (`origin` names it in errors).
pub fn from_str(text: &str, origin: &str) -> Result<CoefficientSet, ExportError> {
    let set: CoefficientSet = serde_json::from_str(text)?;
    Predictor::new(&set).map_err(|source| ExportError::Predictor {
        what: format!("coefficient set {origin}"),
        source,
    })?;
    Ok(set)
}
