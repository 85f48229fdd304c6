//! # fertibond-predictor
//!
//! A `no_std`, allocation-free, panic-free crate that evaluates fertibond's
//! fitted models inside fertilizer-spreader firmware:
//!
//! 1. **moisture → maximum load**: linear, `Y = c0 + c1 (M - M_c)/M_h` (the
//!    paper's Eq. 12 form, refitted to the measured loads), valid on the
//!    moisture range of the data (paper: 7.4-18.9 %); a square term `c2 x²`
//!    is allowed too (the discrepancy workflow's augmented model, whose
//!    moisture effect bends the line);
//! 2. **bonding parameters → Y2 (maximum load) and Y1 (displacement at
//!    peak)**: coded quadratic response surfaces in A, B, D, E ([`CodedQuadratic`],
//!    the type the simulator's fit engine emits), fitted to Table 7, with C
//!    fixed at 20 MPa; valid in the design box (coded `[-1, +1]⁴`);
//! 3. **load → bonding parameters**: the clamped-gradient minimum-distance
//!    rule ([`InverseMode::MinimumDistance`], math below) or PCHIP
//!    interpolation of Table 9
//!    ([`InverseMode::Table9`]);
//! 4. **spreader guidance**: the Hertz impact speed at which a pellet reaches
//!    its crushing load on a steel vane, and the disc-speed limit;
//! 5. **prediction bounds** ([`PredictorOf::predict_bounds`]): two-sided
//!    prediction intervals of a new pellet's crushing load at a moisture
//!    (hence a conservative disc limit, [`PredictorOf::conservative_disc_limit_rpm`])
//!    and of the Y2 a DEM run at the returned parameters gives, at one of
//!    eight [`Confidence`] levels, from the `(XᵀX)⁻¹`, residual mean square
//!    and degrees of freedom the set stores (format 2; math in
//!    [`uncertainty`], the on-device t quantile in [`student`]).
//!
//! All models live in one versioned [`CoefficientSet`], stored in flash as a
//! CRC-checked blob ([`CoefficientSet::from_blob`], [`CoefficientSet::to_blob`]).
//! [`Predictor::new`] compiles a set to dense `f32` in coded units (actual-unit
//! coefficients span 1e-21 to 1e2 and would lose everything in `f32`);
//! [`ReferencePredictor`] runs the same code in `f64`.
//!
//! ## The inverse rule
//!
//! Four unknowns and one equation: we return the point where a fixed path
//! through the box meets the level set `Y2 = target`. The path leaves the
//! anchor `x0` (default: the design centre) along `±∇Y2(x0)`, freezes each
//! coordinate that reaches a face, and re-aims along the projected gradient
//! wherever the ascent rate would drop below a quarter of its segment-start
//! value, so Y2 is strictly monotone along it: the answer is unique, inside
//! the box and continuous in moisture. For a linear surface it is exactly
//! `clamp(x0 + λ ∇Y2(x0))`, the point of smallest coded distance from `x0` on
//! the level set inside the box; for the quadratic it is the first-order
//! version of that rule. On each straight segment Y2 is a quadratic in the
//! path parameter, solved in closed form. Unreachable targets give
//! [`Error::Infeasible`]; [`Predictor::predict_saturating`] clamps them and
//! says so.
//!
//! ## Dependencies and numerics
//!
//! `libm` (square root), `heapless` (fixed-capacity lists), `serde` without
//! default features and `postcard` (the blob), and `nalgebra` without std
//! for the intervals' fixed-size `bᵀ C b` (the inverse itself needs no
//! linear solve). The set is compiled in the predictor's
//! own float type: on the Cortex-M4F everything is hardware `f32`; the cube
//! root is a pure-`f32` Newton iteration because libm's `cbrtf` works in
//! soft `f64` there.
//!
//! ## No panics
//!
//! Outside tests the crate denies `clippy::indexing_slicing`,
//! `clippy::unwrap_used`, `clippy::expect_used`, `clippy::panic`,
//! `clippy::unreachable`, `clippy::todo` and `clippy::unimplemented`, and
//! integer arithmetic on untrusted sizes uses checked/saturating forms.
//! `tests/tests/predictor_no_panic.rs` links the firmware surface for
//! thumbv7em with LTO and fails if any `core::panicking` symbol survives;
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
pub mod student;
mod surface;
pub mod uncertainty;

pub use blob::{crc32, BLOB_HEADER_LEN, BLOB_MAGIC, BLOB_TRAILER_LEN, MAX_BLOB_LEN};
pub use coding::{CodedFactor, FactorCoding, FactorName, MAX_FACTORS};
pub use error::{BlobError, Error};
pub use inverse::MAX_SEGMENTS;
pub use predictor::{
    Bounds, BoundsOf, Prediction, PredictionOf, Predictor, PredictorOf, ReferencePredictor,
    Saturation, SpreaderGeometry,
};
pub use quadratic::{CodedQuadratic, Term, TermCoefficient, MAX_TERMS};
pub use real::Real;
pub use set::{
    CoefficientSet, GeometryLimits, InverseMode, InverseSettings, ParameterKnot, PelletProperties,
    Range, VaneMaterial, FORMAT_VERSION, MAX_KNOTS, N_PARAMS, OLDEST_FORMAT_VERSION,
};
pub use student::{Confidence, N_CONFIDENCE};
pub use uncertainty::{ModelUncertainty, PredictionUncertainty, Triangle, MAX_COVARIANCE};
