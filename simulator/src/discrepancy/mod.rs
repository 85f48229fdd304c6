//! The discrepancy workflow: find where simulation and measurement disagree,
//! name the missing effect, add it to the model, show the gap shrink.
//!
//! See `docs/DISCREPANCY.md` for the workflow, the statistics and the
//! thresholds' rationale.
//!
//! - [`campaign`]: the per-effect sensitivity campaign and its cache.
//! - [`measured`]: the measured-data reader (format in `data/README.md`).
//! - [`model`]: the model directory (`--model DIR`): baseline responses,
//!   the optional effect with its fitted law, the sensitivity cache.
//! - [`synth`]: "measured" data with a hidden effect.
//! - [`diagnose`]: residuals, structure tests, candidate fitting, scoring,
//!   bootstrap, identifiability, the before/after gap and report.

use std::path::Path;

pub mod campaign;
pub mod confusion;
pub mod diagnose;
pub mod measured;
pub mod model;
pub mod report;
pub mod synth;

/// Errors of the discrepancy workflow.
#[derive(Debug, thiserror::Error)]
pub enum DiscrepancyError {
    /// File I/O.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// JSON (de)serialisation.
    #[error("{path}: {source}")]
    Json {
        /// The file.
        path: String,
        /// The error.
        source: serde_json::Error,
    },
    /// A file whose content is wrong.
    #[error("{path}: {why}")]
    Format {
        /// The file.
        path: String,
        /// What is wrong.
        why: String,
    },
    /// A bad row of a measured-data file.
    #[error("{path}, line {line}: {why}")]
    Row {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        why: String,
    },
    /// A bad argument.
    #[error("`{name}` = {value}: {why}")]
    Invalid {
        /// The argument.
        name: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        why: String,
    },
    /// The effect library.
    #[error(transparent)]
    Effect(#[from] crate::effects::EffectError),
    /// Predictor / export.
    #[error("regenerating the predictor coefficients: {0}")]
    Export(String),
}

impl DiscrepancyError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        DiscrepancyError::Io {
            path: path.display().to_string(),
            source,
        }
    }
}

/// Writes a file atomically: a temporary file beside it, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), DiscrepancyError> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| DiscrepancyError::io(dir, e))?;
        }
    }
    let tmp = path.with_extension("tmp~");
    std::fs::write(&tmp, bytes).map_err(|e| DiscrepancyError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| DiscrepancyError::io(path, e))
}
