//! The fit engine's error type. Every variant names the bad value and where
//! it came from (file, line, column) when it came from a file.

use std::path::PathBuf;

/// Everything that can go wrong while reading a run table, fitting a model,
/// reducing it or solving it for a target.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// The file could not be opened or read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The CSV itself is malformed (unequal row lengths, bad UTF-8, ...).
    #[error("{path}:{line}: malformed CSV: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the malformed row (0 if unknown).
        line: u64,
        /// What the CSV reader said.
        message: String,
    },
    /// A requested factor or response has no matching column.
    #[error("{path}: no column for {role} `{name}` (expected a column named `{name}` or starting with `{name}_`); columns are: {available}")]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// `factor` or `response`.
        role: &'static str,
        /// The requested name.
        name: String,
        /// The header, comma separated.
        available: String,
    },
    /// A requested name matches more than one column by prefix.
    #[error("{path}: {role} `{name}` is ambiguous: it matches columns {matches}")]
    AmbiguousColumn {
        /// The file.
        path: PathBuf,
        /// `factor` or `response`.
        role: &'static str,
        /// The requested name.
        name: String,
        /// The matching columns, comma separated.
        matches: String,
    },
    /// The same column was requested twice (e.g. factor `A` given twice, or a
    /// factor that is also the response).
    #[error(
        "column `{column}` is requested twice (as {first} and as {second}){}",
        if second.starts_with("the response") {
            ": the response cannot also be a factor"
        } else {
            ""
        }
    )]
    DuplicateColumn {
        /// The column.
        column: String,
        /// The first request, with its role (``factor `A` ``).
        first: String,
        /// The second request, with its role (``factor `A` `` or
        /// ``the response `Y` ``).
        second: String,
    },
    /// A cell is not a number.
    #[error("{path}:{line}: column `{column}`: `{value}` is not a number")]
    NonNumeric {
        /// The file.
        path: PathBuf,
        /// The 1-based line.
        line: u64,
        /// The column name.
        column: String,
        /// The cell as written.
        value: String,
    },
    /// A cell is NaN or infinite.
    #[error("{path}:{line}: column `{column}`: `{value}` is not finite")]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// The 1-based line.
        line: u64,
        /// The column name.
        column: String,
        /// The cell as written.
        value: String,
    },
    /// A factor value lies outside the declared coding's range.
    #[error("{path}:{line}: column `{column}`: {value} is outside the declared coding of factor `{factor}`: coded {coded:.4} (allowed |coded| <= {limit}, i.e. [{low}, {high}] in actual units)")]
    OutsideCoding {
        /// The file (or `<memory>`).
        path: PathBuf,
        /// The 1-based line (0 for in-memory data).
        line: u64,
        /// The column name.
        column: String,
        /// The factor.
        factor: String,
        /// The actual value.
        value: f64,
        /// Its coded value.
        coded: f64,
        /// The largest allowed |coded| value.
        limit: f64,
        /// Actual value at coded `-limit`.
        low: f64,
        /// Actual value at coded `+limit`.
        high: f64,
    },
    /// A factor takes a single value in the data, so its coding (and any
    /// term in it) is undefined.
    #[error("{path}: factor `{factor}` (column `{column}`) is constant ({value}) over all runs: its coding is undefined")]
    ConstantFactor {
        /// The file.
        path: PathBuf,
        /// The factor.
        factor: String,
        /// The column.
        column: String,
        /// Its only value.
        value: f64,
    },
    /// The response takes one value over all runs: nothing to fit.
    #[error("{path}: response `{column}` is constant ({value}) over all {runs} runs: there is no variation to model")]
    ConstantResponse {
        /// The file.
        path: PathBuf,
        /// The response column.
        column: String,
        /// Its only value.
        value: f64,
        /// The number of runs.
        runs: usize,
    },
    /// Fewer runs than the model needs (at least one residual degree of
    /// freedom is required for an ANOVA).
    #[error("{path}: {runs} runs cannot support a model with {terms} terms: at least {needed} runs are needed (one residual degree of freedom)")]
    TooFewRuns {
        /// The file.
        path: PathBuf,
        /// Runs available.
        runs: usize,
        /// Terms in the model (intercept included).
        terms: usize,
        /// Runs needed.
        needed: usize,
    },
    /// A model term is a linear combination of earlier terms in this design
    /// (aliased): the model is rank deficient.
    #[error("{path}: term `{term}` is aliased with earlier terms in this design (relative pivot {pivot:.3e} < {tolerance:.0e}): the design cannot estimate it; drop the term or augment the design")]
    Aliased {
        /// The file.
        path: PathBuf,
        /// The aliased term's name.
        term: String,
        /// `|R_jj|` of the QR factorisation relative to the column's norm.
        pivot: f64,
        /// The rank tolerance.
        tolerance: f64,
    },
    /// The model specification is invalid (no factors, too many factors,
    /// a term naming an unknown factor, a duplicate term, ...).
    #[error("invalid model: {0}")]
    InvalidModel(String),
    /// A setting is invalid (the string says which and why).
    #[error("invalid setting: {0}")]
    InvalidSetting(String),
    /// The declared coding does not match the factors.
    #[error("invalid coding: {0}")]
    InvalidCoding(String),
    /// The fitted model does not fit the predictor's exchange type.
    #[error("cannot express the fit as a predictor CodedQuadratic: {0}")]
    Predictor(fertibond_predictor::Error),
    /// The target solver found no setting inside the box.
    #[error(
        "target {} is not reached inside the design box: the closest value found is {} at coded {at:?}",
        readable(*.target),
        readable(*.closest)
    )]
    TargetUnreachable {
        /// The requested response value.
        target: f64,
        /// The nearest response value found.
        closest: f64,
        /// Where (coded units).
        at: Vec<f64>,
    },
}

/// `v` as `{}` prints it, but in scientific notation where that would write
/// a very large or very small magnitude digit by digit (1e300, not 301
/// digits).
pub(crate) fn readable(v: f64) -> String {
    let a = v.abs();
    if a >= 1e15 || (a != 0.0 && a < 1e-9) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl From<fertibond_predictor::Error> for FitError {
    fn from(e: fertibond_predictor::Error) -> Self {
        FitError::Predictor(e)
    }
}
