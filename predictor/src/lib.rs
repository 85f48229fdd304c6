//! # fertibond-predictor
//!
//! A `no_std`, allocation-free crate that evaluates fertibond's fitted models
//! inside fertilizer-spreader firmware: moisture content to maximum crushing
//! load, and the Hertz-Mindlin-with-Bonding parameters (A, B, D, E) to the
//! maximum load Y2 and the displacement at peak Y1.
//!
//! The central exchange type is [`CodedQuadratic`]: a response surface in
//! *coded* units (each factor mapped to `[-1, +1]` over its design range) with
//! its [`FactorCoding`]. The simulator's fit engine emits exactly this type, so
//! the coefficients a host fit produces are the ones the firmware evaluates.
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod coding;
mod error;
mod quadratic;

pub use coding::{CodedFactor, FactorCoding, FactorName, MAX_FACTORS};
pub use error::Error;
pub use quadratic::{CodedQuadratic, Term, TermCoefficient, MAX_TERMS};
