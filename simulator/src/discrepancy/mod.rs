//! The discrepancy workflow: find where simulation and measurement disagree,
//! name the missing effect, add it to the model, show the gap shrink.
//!
//! See `docs/DISCREPANCY.md` for the workflow, the statistics and the
//! thresholds' rationale.
//!
//! - [`sensitivity`]: the per-effect sensitivity campaign (run through
//!   [`crate::campaign`]) and its cache of response surfaces.
//! - [`model`]: the model directory (`--model DIR`): baseline responses,
//!   the optional effect with its fitted law, the sensitivity cache.
//! - [`synth`]: "measured" data with a hidden effect.
//! - [`diagnose`]: residuals, noise, structure tests, candidate fitting and
//!   scoring, decision, bootstrap, the before/after gap.
//! - [`report`]: the report directory (`--out DIR`: markdown, residual
//!   plot, JSON, the augmented model) and the console summary.
//! - [`confusion`]: the confusion matrix over synthetic data (in-sample:
//!   `synth` samples the cache's own runs).
//! - [`proof`]: the independent proof, data sets made from fresh DEM runs
//!   on packings outside the cache.
//!
//! The measured data are read by [`crate::measured`], the reader that
//! `fertibond regenerate` uses too.

use std::path::Path;

pub mod confusion;
pub mod diagnose;
mod interp;
pub mod model;
pub mod proof;
pub mod report;
pub mod rerun;
pub mod sensitivity;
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
    /// A sample of a measured-data file that the model cannot diagnose.
    #[error("{path}, line {line}: {why}")]
    Row {
        /// The file.
        path: String,
        /// 1-based line number.
        line: u64,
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
    /// A report directory that would be written over the model being read.
    #[error(
        "--out {out} overlaps the --model directory {model}: the report and the augmented model \
         would be written over the model being read; choose another --out"
    )]
    OutOverlapsModel {
        /// The report directory.
        out: String,
        /// The model directory.
        model: String,
    },
    /// The effect library.
    #[error(transparent)]
    Effect(#[from] crate::effects::EffectError),
    /// Measured data.
    #[error(transparent)]
    Measured(#[from] crate::measured::MeasuredError),
    /// The sensitivity campaign's directory.
    #[error(transparent)]
    Campaign(#[from] crate::campaign::CampaignError),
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

/// Writes a file atomically ([`crate::campaign::store::atomic_write`]:
/// temporary file, fsync, rename), creating its directory.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), DiscrepancyError> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| DiscrepancyError::io(dir, e))?;
        }
    }
    Ok(crate::campaign::store::atomic_write(path, bytes)?)
}
