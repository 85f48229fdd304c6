//! Errors of the convergence study.

use std::path::PathBuf;

use crate::campaign::CampaignError;

/// Errors of the convergence study.
#[derive(Debug, thiserror::Error)]
pub enum ConvergenceError {
    /// A setting is outside its allowed range.
    #[error("invalid `{key}`{}: {limit}", if value.is_empty() { String::new() } else { format!(" = {value}") })]
    InvalidParameter {
        /// The setting's name (flag or key).
        key: String,
        /// The offending value, as text (empty: not shown).
        value: String,
        /// The limit it breaks.
        limit: String,
    },
    /// The campaign that runs the study failed (planning, running or
    /// collecting its runs).
    #[error("the study's campaign")]
    Campaign(#[from] CampaignError),
    /// A `runs.csv` given back to the analysis is not one this study wrote.
    #[error("runs file, line {line}: {msg}")]
    RunsFile {
        /// 1-based line (0: the file as a whole).
        line: usize,
        /// What is wrong.
        msg: String,
    },
    /// Writing an output failed.
    #[error("cannot write {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

/// An [`ConvergenceError::InvalidParameter`] of `key` = `value`.
pub(super) fn invalid(key: &str, value: impl std::fmt::Display, limit: &str) -> ConvergenceError {
    ConvergenceError::InvalidParameter {
        key: key.into(),
        value: value.to_string(),
        limit: limit.into(),
    }
}
