//! # fertibond-predictor
//!
//! A `no_std`, allocation-free, panic-free crate that evaluates fertibond's
//! fitted models inside fertilizer-spreader firmware:
//!
//! 1. **moisture → maximum load**: linear, `Y = c0 + c1 (M - M_c)/M_h` (the
//!    paper's Eq. 12 form, refitted to the measured loads), valid on the
//!    moisture range of the data (paper: 7.4-18.9 %);
//! 2. **bonding parameters → Y2 (maximum load) and Y1 (displacement at
//!    peak)**: coded quadratic response surfaces in A, B, D, E ([`CodedQuadratic`],
//!    the type the simulator's fit engine emits), fitted to Table 7, with C
//!    fixed at 20 MPa; valid in the design box (coded `[-1, +1]⁴`);
//! 3. **load → bonding parameters**: the clamped-gradient minimum-distance
//!    rule (module `inverse`, math in [`InverseMode::MinimumDistance`]'s
//!    module docs below) or PCHIP interpolation of Table 9
//!    ([`InverseMode::Table9`]);
//! 4. **spreader guidance**: the Hertz impact speed at which a pellet reaches
//!    its crushing load on a steel vane, and the disc-speed limit.
//!
//! All models live in one versioned [`CoefficientSet`], stored in flash as a
//! CRC-checked blob ([`CoefficientSet::from_blob`], [`CoefficientSet::to_blob`]).
//! [`Predictor::new`] compiles a set to dense `f32` in coded units (actual-unit
//! coefficients span 1e-21 to 1e2 and would lose everything in `f32`);
//! [`ReferencePredictor`] runs the same code in `f64`.
//!
//! ## The inverse rule
//!
//! Four unknowns and one equation: we return the point of the path
//! `x(λ) = clamp(x0 + λ ∇Y2(x0), -1, 1)` where `Y2(x(λ)) = target` (`x0`: the
//! anchor, default the design centre). For a linear surface this is exactly
//! the point of smallest coded distance from `x0` on the level set inside the
//! box; for the quadratic it is the first-order version of that rule. Between
//! clamping breakpoints `Y2` is a quadratic in λ, solved in closed form; the
//! set is rejected unless `Y2` is strictly monotone along the path, which
//! makes the result unique and continuous in moisture. Unreachable targets
//! give [`Error::Infeasible`]; [`Predictor::predict_saturating`] clamps them
//! and says so.
//!
//! ## No panics
//!
//! Outside tests the crate denies `clippy::indexing_slicing`,
//! `clippy::unwrap_used`, `clippy::expect_used`, `clippy::panic`,
//! `clippy::unreachable`, `clippy::todo` and `clippy::unimplemented`, and
//! integer arithmetic on untrusted sizes uses checked/saturating forms;
//! proptests in `tests/tests/predictor_*.rs` feed every public function
//! arbitrary `f32`s and bytes.
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
#![cfg_attr(
    not(test),
    deny(
        clippy::indexing_slicing,
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented
    )
)]

mod blob;
pub mod builtin;
mod coding;
mod error;
mod hertz;
mod inverse;
mod pchip;
mod predictor;
mod quadratic;
mod real;
mod set;
mod surface;

pub use blob::{crc32, BLOB_HEADER_LEN, BLOB_MAGIC, BLOB_TRAILER_LEN, MAX_BLOB_LEN};
pub use coding::{CodedFactor, FactorCoding, FactorName, MAX_FACTORS};
pub use error::{BlobError, Error};
pub use predictor::{
    Prediction, PredictionOf, Predictor, PredictorOf, ReferencePredictor, Saturation,
    SpreaderGeometry,
};
pub use quadratic::{CodedQuadratic, Term, TermCoefficient, MAX_TERMS};
pub use real::Real;
pub use set::{
    CoefficientSet, GeometryLimits, InverseMode, InverseSettings, ParameterKnot, PelletProperties,
    Range, VaneMaterial, FORMAT_VERSION, MAX_KNOTS, N_PARAMS,
};
