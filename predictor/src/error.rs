//! The predictor's error type: small, `Copy`, and carrying the offending value.

use core::fmt;

/// Everything that can go wrong in the predictor. Every variant is `Copy` and
/// carries enough context to name the bad value without allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// An input or coefficient was NaN or infinite. The string names it.
    NonFinite(&'static str),
    /// A value lies outside its validity range `[min, max]`.
    OutOfRange {
        /// The offending value.
        value: f64,
        /// The smallest allowed value.
        min: f64,
        /// The largest allowed value.
        max: f64,
    },
    /// A fixed-capacity list (factors or terms) is full.
    Capacity {
        /// What ran out of room.
        what: &'static str,
        /// The capacity.
        capacity: usize,
    },
    /// The number of inputs does not match the number of factors.
    Arity {
        /// Inputs expected (the model's factor count).
        expected: usize,
        /// Inputs given.
        got: usize,
    },
    /// A term refers to a factor index that the model does not have, or a
    /// structural rule of the model is broken. The string says which.
    InvalidModel(&'static str),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NonFinite(what) => write!(f, "{what} is not finite"),
            Error::OutOfRange { value, min, max } => {
                write!(f, "value {value} is outside its valid range [{min}, {max}]")
            }
            Error::Capacity { what, capacity } => {
                write!(f, "too many {what}: capacity is {capacity}")
            }
            Error::Arity { expected, got } => {
                write!(f, "expected {expected} inputs, got {got}")
            }
            Error::InvalidModel(why) => write!(f, "invalid model: {why}"),
        }
    }
}

impl core::error::Error for Error {}
