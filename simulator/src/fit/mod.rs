//! Response surfaces by least squares on coded units, with Design-Expert's
//! ANOVA.
//!
//! # Model
//!
//! Each factor is coded `x = (a − center) / half_range` (by default the
//! observed minimum and maximum map to −1 and +1). The model is a term list
//! over coded factors ([`ModelKind`]):
//!
//! ```text
//! y = b0 + Σ b_i x_i + Σ_{i<j} b_ij x_i x_j + Σ b_ii x_i² + ε
//! ```
//!
//! fitted by ordinary least squares through a Householder QR factorisation of
//! the model matrix (never the normal equations); an aliased (rank-deficient)
//! term is refused by name.
//!
//! # ANOVA (as Design-Expert prints it)
//!
//! With `n` runs, `p` terms (intercept included), `SSE = Σ e_i²`,
//! `SST = Σ (y_i − ȳ)²` and `MSE = SSE / (n − p)`:
//!
//! - term `j`: Type III (partial) `SS_j = b_j² / c_jj`, `c = (XᵀX)⁻¹`, 1 df,
//!   `F = SS_j / MSE`, `p = P(F(1, n − p) > F)`;
//! - model: `SST − SSE` on `p − 1` df; residual: `SSE` on `n − p` df;
//! - pure error: `Σ (y − ȳ_group)²` over groups of runs with identical coded
//!   settings, `Σ (n_g − 1)` df; lack of fit: `SSE − SS_pe` on the rest, with
//!   `F = MS_lof / MS_pe`;
//! - `R² = 1 − SSE/SST`, `adj R² = 1 − (SSE/(n − p)) / (SST/(n − 1))`,
//!   `pred R² = 1 − PRESS/SST` with `PRESS = Σ (e_i / (1 − h_ii))²` from the
//!   hat-matrix diagonal;
//! - adequate precision (Stat-Ease): `(max ŷ − min ŷ) / sqrt(V̄)` over the
//!   design points, `V̄ = (1/n) Σ V(ŷ_i) = p MSE / n` (since `Σ h_ii = p`).
//!   It reproduces the paper's 14.6141 for Table 7's Y1 to all printed digits;
//! - `CV % = 100 sqrt(MSE) / ȳ`; coefficient standard errors
//!   `sqrt(MSE c_jj)`, `t = b_j / se_j` on `n − p` df.
//!
//! Actual-unit equations expand each coded term through the coding
//! ([`FittedModel::actual_coefficients`]).
//!
//! Sources: Montgomery, *Design and Analysis of Experiments* (ch. 10-11);
//! Myers, Montgomery & Anderson-Cook, *Response Surface Methodology*;
//! Stat-Ease, Design-Expert help ("ANOVA output", "Fit statistics").
//!
//! # Layout
//!
//! [`FitSettings`] holds the checked settings, the QR solve is the fit's
//! running state, and [`FittedModel`] is the result. [`fit_csv`] is the
//! one-call entry point that returns the predictor's [`CodedQuadratic`].
//! [`reduce`] does backward elimination, [`solve_target`] the target solver.
//! The reports, one home per format: [`FitReport`] the JSON schema
//! (`report.rs`, documented in `SCHEMA.md` beside this file),
//! [`anova_text`] the Design-Expert-style text (`text.rs`) and [`plots`] the
//! diagnostic figures. [`RunData`] reads a run table (`table.rs`).
//!
//! [`CodedQuadratic`]: fertibond_predictor::CodedQuadratic

mod anova;
mod error;
mod model;
mod ols;
pub mod plots;
mod reduce;
mod report;
mod solve;
mod table;
mod terms;
mod text;

pub use anova::{f_test_p, AnovaRow, Coefficient, FitStatistics};
pub use error::FitError;
pub use model::{Coding, Factor, FitSettings, FittedModel, NamedCoding};
pub use reduce::{reduce, Removed};
pub use report::{read_coding_file, CoefficientRow, FactorEntry, FitReport, SCHEMA_ID};
pub use solve::{
    box_extremes, solve_target, TargetOptions, TargetSolution, EXACT_EXTREMES_MAX_FACTORS,
};
pub use table::RunData;
pub use terms::{is_parent, parse_term, sort_canonical, term_name, ModelKind};
pub use text::{anova_text, removed_text, target_text};

/// Fits `model` to the CSV run table at `path` (factor columns matched by
/// exact name or by `NAME_` prefix, e.g. factor "A" matches column
/// "A_N_per_m3"; response "Y2" matches "Y2_load_N"), with coding inferred
/// from each factor's min and max, and returns the coded model in the
/// predictor's exchange type.
///
/// The exchange type holds at most 7 factors with names of at most 16
/// bytes; for larger screening fits use [`fit_csv_full`], which has no such
/// limit.
pub fn fit_csv(
    path: &std::path::Path,
    response: &str,
    factors: &[&str],
    model: ModelKind,
) -> Result<fertibond_predictor::CodedQuadratic, FitError> {
    fit_csv_full(path, response, factors, &FitSettings::new(model))?.to_coded_quadratic()
}

/// Like [`fit_csv`], with full settings, returning the whole fitted model
/// (ANOVA, statistics, diagnostics).
pub fn fit_csv_full(
    path: &std::path::Path,
    response: &str,
    factors: &[&str],
    settings: &FitSettings,
) -> Result<FittedModel, FitError> {
    let data = RunData::read_csv(path, response, factors)?;
    settings.fit(&data)
}
