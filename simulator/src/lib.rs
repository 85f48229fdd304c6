//! # fertibond
//!
//! The host crate of fertibond: a bonded-particle DEM engine (Hertz-Mindlin
//! with Bonding) for columnar organic-fertilizer pellets, the design-of-
//! experiments / response-surface / ANOVA engine that reproduces the paper's
//! Design-Expert analysis, and the calibration chain between them.
//!
//! - [`doe`]: Plackett-Burman, Box-Behnken and central-composite designs,
//!   factor coding, steepest ascent.
//! - [`fit`]: least squares on coded units, Design-Expert-style ANOVA,
//!   reduction, the target solver and diagnostic plots.
//! - [`dem`]: the bonded-particle engine and the uniaxial compression test
//!   (physics only).
//! - [`study`]: work above the engine: the convergence study, the
//!   throughput bench, the LAMMPS peer's driver, a run's files and figures.
//! - [`paper`]: the paper's own EDEM runs (Tables 4, 6, 7) as data.
//! - [`plot`]: SVG/PNG figures (Pareto, residual diagnostics, curves).
//! - [`export`]: the predictor's coefficient set, blob and generated module.
//! - [`effects`]: the effect library (cohesion, bond softening/weakening,
//!   pre-damage, swelling, rate) and its moisture laws.
//! - [`discrepancy`]: the discrepancy workflow (`fertibond diagnose`,
//!   `fertibond synth`).
//! - [`campaign`]: resumable, parallel campaigns of simulations on disk.
//! - [`measured`]: the measured-data reader (compression tests, curves,
//!   material), used by `regenerate`, `diagnose` and `synth`.
//! - [`csv_lines`]: the line a CSV record starts on, for every reader's
//!   errors (LF, CRLF and CR files alike).
//! - [`regen`]: `fertibond regenerate`, the calibration chain end to end.
//! - [`error_chain`]: an error and its causes as one line of text.
//! - [`stats`]: sample moments and Student's t, shared by every study.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod campaign;
pub mod csv_lines;
pub mod dem;
pub mod discrepancy;
pub mod doe;
pub mod effects;
pub mod error_chain;
pub mod export;
pub mod fit;
pub mod measured;
pub mod paper;
pub mod plot;
pub mod regen;
pub mod stats;
pub mod study;
