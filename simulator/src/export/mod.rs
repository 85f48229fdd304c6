//! The predictor's coefficient set: regenerating it from `data/`, and
//! writing it as a blob, as JSON and as a generated Rust module.
//!
//! One file per output format, as in hyperfine's `export/`:
//!
//! - [`regenerate`]: builds the [`CoefficientSet`] from the data tables with
//!   the fit engine ([`crate::fit::fit_csv`]): Y2 and Y1 as full coded
//!   quadratics in A, B, D, E fitted to Table 7 (`table7_bbd_runs.csv`, C
//!   fixed at 20 MPa), the moisture-to-maximum-load line (the paper's Eq. 12
//!   form) fitted to `measured/table9_max_load.csv`, the Table-9 knots from
//!   `paper-simulation/table9_solver_parameters.csv`, the pellet of
//!   `measured/table1_intrinsic.csv` and the paper's steel;
//! - [`blob`]: the CRC-checked postcard blob the firmware reads from flash;
//! - [`json`]: the same set as JSON (for people and for `fertibond predict
//!   --set FILE.json`);
//! - [`edem`]: the bonding parameters per moisture and the contact
//!   coefficients in EDEM's field names and units (CSV);
//! - [`rust`]: the const module compiled into the predictor
//!   (`predictor/src/builtin/paper.rs`). Floats are written in Rust's
//!   shortest round-trip form, so the compiled set equals the regenerated
//!   one bit for bit.
//!
//! [`CoefficientSet`]: fertibond_predictor::CoefficientSet

pub mod blob;
pub mod edem;
pub mod json;
pub mod regenerate;
pub mod rust;

use std::path::PathBuf;

pub use regenerate::{paper_set, PaperSources};

/// Everything that can go wrong while exporting.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A data file could not be read.
    #[error("cannot read {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A CSV file is malformed.
    #[error("{path}, line {line}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line number (0 if unknown).
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// The fit engine refused a table.
    #[error("fitting {what} from {path}")]
    Fit {
        /// Which model.
        what: &'static str,
        /// The table.
        path: PathBuf,
        /// The cause.
        source: Box<crate::fit::FitError>,
    },
    /// The predictor rejected the assembled set or a blob.
    #[error("{what}")]
    Predictor {
        /// Where it happened.
        what: String,
        /// The cause.
        source: fertibond_predictor::Error,
    },
    /// JSON (de)serialization failed.
    #[error("JSON")]
    Json(#[from] serde_json::Error),
}
