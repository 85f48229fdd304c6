//! The coefficient blob (layout in `fertibond_predictor`'s `blob` module).

use fertibond_predictor::{CoefficientSet, MAX_BLOB_LEN};

use super::ExportError;

/// Encodes `set` as a blob.
pub fn to_bytes(set: &CoefficientSet) -> Result<Vec<u8>, ExportError> {
    let mut buf = vec![0u8; MAX_BLOB_LEN];
    let n = set
        .to_blob(&mut buf)
        .map_err(|source| ExportError::Predictor {
            what: "encoding the blob".into(),
            source,
        })?;
    buf.truncate(n);
    Ok(buf)
}

/// Decodes and checks a blob (`origin` names it in errors).
pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<CoefficientSet, ExportError> {
    CoefficientSet::from_blob(bytes).map_err(|source| ExportError::Predictor {
        what: format!("blob {origin}"),
        source,
    })
}
