//! Errors of the DEM engine.

use std::path::PathBuf;

/// Everything that can go wrong in building or running a DEM simulation.
#[derive(Debug, thiserror::Error)]
pub enum DemError {
    /// A parameter is outside its allowed range.
    #[error("invalid parameter `{key}` = {value}: {limit}")]
    InvalidParameter {
        /// The parameter's name (config key).
        key: String,
        /// The offending value, as text.
        value: String,
        /// The limit it breaks.
        limit: String,
    },
    /// The requested time step is too large for stability.
    #[error("time step {dt_s:e} s is too large: it must be at most {max_fraction} of the critical time {critical_s:e} s ({limited_by}), i.e. <= {max_s:e} s")]
    TimestepTooLarge {
        /// Requested step (s).
        dt_s: f64,
        /// Critical time (s).
        critical_s: f64,
        /// Largest allowed fraction of it.
        max_fraction: f64,
        /// Largest allowed step (s).
        max_s: f64,
        /// Which estimate is limiting.
        limited_by: &'static str,
    },
    /// The simulation diverged.
    #[error("simulation diverged at step {step} (t = {time_s:e} s): {cause}")]
    Diverged {
        /// Step number.
        step: u64,
        /// Simulated time (s).
        time_s: f64,
        /// What was detected.
        cause: String,
    },
    /// The pellet geometry cannot hold a sphere, or packing failed.
    #[error("packing failed: {0}")]
    Packing(String),
    /// A LAMMPS data file could not be read.
    #[error("{}{}: {msg}", path.display(), if *line == 0 { String::new() } else { format!(": line {line}") })]
    DataFile {
        /// The file.
        path: PathBuf,
        /// 1-based line number (0: whole file).
        line: usize,
        /// What is wrong.
        msg: String,
    },
    /// I/O error with the path involved.
    #[error("cannot read or write {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl DemError {
    pub(crate) fn invalid(key: &str, value: impl std::fmt::Display, limit: &str) -> Self {
        DemError::InvalidParameter {
            key: key.to_string(),
            value: value.to_string(),
            limit: limit.to_string(),
        }
    }
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        DemError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Checks that `v` is finite and strictly positive.
pub(crate) fn positive(key: &str, v: f64) -> Result<(), DemError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(DemError::invalid(key, v, "must be finite and > 0"))
    }
}

/// Checks that `v` is finite and >= 0.
pub(crate) fn non_negative(key: &str, v: f64) -> Result<(), DemError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(DemError::invalid(key, v, "must be finite and >= 0"))
    }
}
