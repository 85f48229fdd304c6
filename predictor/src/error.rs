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
        /// What the value is (an input or a coefficient-set field).
        what: &'static str,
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
    /// The target maximum load lies outside what the inverse rule can reach
    /// inside the design box.
    Infeasible {
        /// The requested maximum load, N.
        target: f64,
        /// The smallest load the rule reaches inside the box, N.
        reachable_min: f64,
        /// The largest load the rule reaches inside the box, N.
        reachable_max: f64,
    },
    /// A coefficient blob is malformed (see [`BlobError`]).
    Blob(BlobError),
    /// Bounds were asked of a coefficient set that carries no prediction
    /// intervals (a format-1 set, or a format-2 set without them). The
    /// string names the missing interval.
    NoUncertainty(&'static str),
}

/// Why a coefficient blob was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum BlobError {
    /// Fewer bytes than the fixed header and trailer need.
    Truncated {
        /// Bytes needed at least.
        needed: usize,
        /// Bytes given.
        got: usize,
    },
    /// The first four bytes are not the blob magic.
    BadMagic([u8; 4]),
    /// The header's format version is not the one this crate reads.
    UnsupportedVersion {
        /// Version found in the header.
        found: u16,
        /// Version this crate reads.
        supported: u16,
    },
    /// The header's payload length disagrees with the byte count.
    Length {
        /// Total bytes implied by the header.
        expected: usize,
        /// Bytes given.
        got: usize,
    },
    /// The CRC-32 over header and payload does not match the trailer.
    Crc {
        /// CRC-32 stored in the trailer.
        stored: u32,
        /// CRC-32 computed over the bytes.
        computed: u32,
    },
    /// The payload is not a valid postcard-encoded coefficient set (or has
    /// trailing bytes).
    Decode,
    /// The output buffer is too small for the encoded set.
    BufferTooSmall {
        /// Its capacity, bytes.
        capacity: usize,
    },
}

impl fmt::Display for BlobError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            BlobError::Truncated { needed, got } => {
                write!(f, "blob truncated: {got} bytes, at least {needed} needed")
            }
            BlobError::BadMagic(m) => write!(f, "bad blob magic {m:02x?}"),
            BlobError::UnsupportedVersion { found, supported } => {
                write!(
                    f,
                    "blob format version {found} is not supported (this build reads {supported})"
                )
            }
            BlobError::Length { expected, got } => {
                write!(
                    f,
                    "blob length {got} bytes disagrees with its header ({expected} bytes)"
                )
            }
            BlobError::Crc { stored, computed } => {
                write!(
                    f,
                    "blob CRC-32 mismatch: stored {stored:#010x}, computed {computed:#010x}"
                )
            }
            BlobError::Decode => write!(f, "blob payload does not decode as a coefficient set"),
            BlobError::BufferTooSmall { capacity } => {
                write!(
                    f,
                    "output buffer of {capacity} bytes is too small for the blob"
                )
            }
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NonFinite(what) => write!(f, "{what} is not finite"),
            Error::OutOfRange {
                what,
                value,
                min,
                max,
            } => {
                write!(f, "{what} = {} is outside its valid range ", Num(value))?;
                match (min == f64::MIN_POSITIVE, max == f64::MAX) {
                    (true, true) => write!(f, "(0, inf): it must be positive"),
                    (true, false) => write!(f, "(0, {}]", Num(max)),
                    (false, true) => write!(f, "[{}, inf)", Num(min)),
                    (false, false) => write!(f, "[{}, {}]", Num(min), Num(max)),
                }
            }
            Error::Capacity { what, capacity } => {
                write!(f, "too many {what}: capacity is {capacity}")
            }
            Error::Arity { expected, got } => {
                write!(f, "expected {expected} inputs, got {got}")
            }
            Error::InvalidModel(why) => write!(f, "invalid model: {why}"),
            Error::Infeasible {
                target,
                reachable_min,
                reachable_max,
            } => write!(
                f,
                "target maximum load {} N is outside the reachable range \
                 [{}, {}] N of the design box",
                Num(target),
                Num(reachable_min),
                Num(reachable_max)
            ),
            Error::Blob(e) => write!(f, "{e}"),
            Error::NoUncertainty(what) => {
                write!(
                    f,
                    "the coefficient set carries no {what} prediction interval"
                )
            }
        }
    }
}

impl core::error::Error for Error {}

/// A number as a person reads it: the coefficient sets store `f32`, so a
/// value is printed at `f32` precision (`7.4`, not `7.400000095367432`);
/// magnitudes beyond `f32` in exponent form.
struct Num(f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if v.is_finite() && (v == 0.0 || (1e-30..1e30).contains(&v.abs())) {
            write!(f, "{}", v as f32)
        } else {
            write!(f, "{v:e}")
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::Error;
    use std::string::ToString;

    #[test]
    fn out_of_range_names_the_value_at_the_precision_it_is_stored() {
        let e = Error::OutOfRange {
            what: "moisture",
            value: 25.0,
            min: f64::from(7.4_f32),
            max: f64::from(18.9_f32),
        };
        assert_eq!(
            e.to_string(),
            "moisture = 25 is outside its valid range [7.4, 18.9]"
        );
        let e = Error::OutOfRange {
            what: "pellet density",
            value: 0.0,
            min: f64::MIN_POSITIVE,
            max: f64::MAX,
        };
        assert_eq!(
            e.to_string(),
            "pellet density = 0 is outside its valid range (0, inf): it must be positive"
        );
        let e = Error::OutOfRange {
            what: "x",
            value: 1e300,
            min: -1.0,
            max: f64::MAX,
        };
        assert_eq!(
            e.to_string(),
            "x = 1e300 is outside its valid range [-1, inf)"
        );
    }
}
