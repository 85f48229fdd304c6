//! Coding between actual and coded factor units.
//!
//! A factor with design range `[lo, hi]` has `center = (lo + hi) / 2` and
//! `half_range = (hi - lo) / 2`; then `coded = (actual - center) / half_range`
//! and `actual = center + coded * half_range`. Coded units are what keep the
//! response surface well conditioned: actual-unit stiffness coefficients span
//! 1e-21 to 1e2 and lose all precision in `f32`.

use serde::{Deserialize, Serialize};

use crate::Error;

/// The most factors a [`crate::CodedQuadratic`] can hold.
pub const MAX_FACTORS: usize = 7;

/// A factor's name, fixed capacity (16 bytes of UTF-8).
pub type FactorName = heapless::String<16>;

/// The linear map between a factor's actual and coded units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FactorCoding {
    /// The actual value at coded 0 (the factor's own unit, e.g. N/m³ or mm).
    pub center: f64,
    /// Actual units per coded unit: half the design range. Must be > 0.
    pub half_range: f64,
}

impl FactorCoding {
    /// A coding with the given centre and half range; rejects non-finite
    /// values and a half range that is not strictly positive.
    pub fn new(center: f64, half_range: f64) -> Result<Self, Error> {
        if !center.is_finite() {
            return Err(Error::NonFinite("factor centre"));
        }
        if !half_range.is_finite() {
            return Err(Error::NonFinite("factor half range"));
        }
        if half_range <= 0.0 {
            return Err(Error::OutOfRange {
                what: "factor half range",
                value: half_range,
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
            });
        }
        Ok(Self { center, half_range })
    }

    /// The coding whose `[-1, +1]` spans `[low, high]` (requires `low < high`).
    pub fn from_range(low: f64, high: f64) -> Result<Self, Error> {
        Self::new(0.5 * (low + high), 0.5 * (high - low))
    }

    /// Actual to coded units.
    #[inline]
    pub fn code(&self, actual: f64) -> f64 {
        (actual - self.center) / self.half_range
    }

    /// Coded to actual units.
    #[inline]
    pub fn decode(&self, coded: f64) -> f64 {
        self.center + coded * self.half_range
    }

    /// The actual value at coded -1.
    pub fn low(&self) -> f64 {
        self.decode(-1.0)
    }

    /// The actual value at coded +1.
    pub fn high(&self) -> f64 {
        self.decode(1.0)
    }
}

/// A named factor with its coding.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CodedFactor {
    /// The factor's name (e.g. `A`).
    pub name: FactorName,
    /// Its actual-to-coded map.
    pub coding: FactorCoding,
}

impl CodedFactor {
    /// A factor from parts known to be valid (generated built-in modules):
    /// a name longer than 16 bytes is cut at the capacity.
    pub(crate) fn from_trusted(name: &str, center: f64, half_range: f64) -> Self {
        let mut n = FactorName::new();
        for c in name.chars() {
            if n.push(c).is_err() {
                break;
            }
        }
        Self {
            name: n,
            coding: FactorCoding { center, half_range },
        }
    }

    /// A factor named `name` (at most 16 bytes) with `coding`.
    pub fn new(name: &str, coding: FactorCoding) -> Result<Self, Error> {
        let mut n = FactorName::new();
        n.push_str(name).map_err(|_| Error::Capacity {
            what: "bytes in a factor name",
            capacity: 16,
        })?;
        Ok(Self { name: n, coding })
    }
}
