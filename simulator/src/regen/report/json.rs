//! `DIR/regeneration.json`: every number of the report, the whole
//! [`Regeneration`] as pretty-printed JSON, written atomically.

use std::path::Path;

use crate::campaign;
use crate::regen::error::RegenError;
use crate::regen::result::Regeneration;

/// Writes `out/regeneration.json`.
pub(crate) fn write(out: &Path, g: &Regeneration) -> Result<(), RegenError> {
    let json_path = out.join("regeneration.json");
    let text = serde_json::to_string_pretty(g).map_err(|e| RegenError::Io {
        path: json_path.clone(),
        source: std::io::Error::other(e),
    })?;
    campaign::store::atomic_write(&json_path, text.as_bytes())?;
    Ok(())
}
