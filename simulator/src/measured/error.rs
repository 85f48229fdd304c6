//! The measured-data error, and the functions every reader builds it with.

use std::path::{Path, PathBuf};

/// An error reading measured data. Each names the file, and the line and
/// column (or key) where there is one.
#[derive(Debug, thiserror::Error)]
pub enum MeasuredError {
    /// The file cannot be read.
    #[error("cannot read {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A value, row, column or key is wrong.
    #[error("{}{}: {message}", path.display(), place(*line, field))]
    Field {
        /// The file.
        path: PathBuf,
        /// 1-based line (0: the whole file, or a key of a TOML file).
        line: u64,
        /// The column, or the key of a TOML file.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The TOML of a material file is malformed (toml's message gives the
    /// line, the column and the key).
    #[error("{}: {message}", path.display())]
    Toml {
        /// The file.
        path: PathBuf,
        /// toml's message.
        message: String,
    },
}

/// `, line N, column `C``, or `, `KEY`` for line 0 (an error about the
/// whole file or a TOML key), or only the line for an empty name.
fn place(line: u64, field: &str) -> String {
    match (line, field.is_empty()) {
        (0, true) => String::new(),
        (0, false) => format!(", `{field}`"),
        (l, true) => format!(", line {l}"),
        (l, false) => format!(", line {l}, column `{field}`"),
    }
}

/// A [`MeasuredError::Field`].
pub(crate) fn field_error(
    path: &Path,
    line: u64,
    field: &str,
    message: impl Into<String>,
) -> MeasuredError {
    MeasuredError::Field {
        path: path.to_path_buf(),
        line,
        field: field.to_string(),
        message: message.into(),
    }
}

/// Reads a file as UTF-8 text, naming it in the error.
pub(crate) fn read_text(path: &Path) -> Result<String, MeasuredError> {
    std::fs::read_to_string(path).map_err(|source| MeasuredError::Io {
        path: path.to_path_buf(),
        source,
    })
}
