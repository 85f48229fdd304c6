//! The float type the compiled chain runs in: `f32` on the firmware, `f64`
//! for the reference that the tests compare it with. One generic code path
//! serves both, so the reference checks precision, not a second algorithm.

use core::ops::{Add, Div, Mul, Neg, Sub};

/// A floating-point scalar (`f32` or `f64`) with the few `libm` functions
/// the chain needs.
pub trait Real:
    Copy
    + PartialOrd
    + Default
    + core::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// From `f64` (rounding; out-of-range values become infinite).
    fn of(v: f64) -> Self;
    /// To `f64` (exact).
    fn f64(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// `self^e`.
    fn powf(self, e: Self) -> Self;
    /// Neither NaN nor infinite.
    fn finite(self) -> bool;
    /// The smaller of two (the non-NaN one if either is NaN).
    fn min_of(self, o: Self) -> Self;
    /// The larger of two (the non-NaN one if either is NaN).
    fn max_of(self, o: Self) -> Self;
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    #[inline]
    fn of(v: f64) -> Self {
        v as f32
    }
    #[inline]
    fn f64(self) -> f64 {
        f64::from(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        libm::sqrtf(self)
    }
    #[inline]
    fn powf(self, e: Self) -> Self {
        libm::powf(self, e)
    }
    #[inline]
    fn finite(self) -> bool {
        self.is_finite()
    }
    #[inline]
    fn min_of(self, o: Self) -> Self {
        libm::fminf(self, o)
    }
    #[inline]
    fn max_of(self, o: Self) -> Self {
        libm::fmaxf(self, o)
    }
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    #[inline]
    fn of(v: f64) -> Self {
        v
    }
    #[inline]
    fn f64(self) -> f64 {
        self
    }
    #[inline]
    fn sqrt(self) -> Self {
        libm::sqrt(self)
    }
    #[inline]
    fn powf(self, e: Self) -> Self {
        libm::pow(self, e)
    }
    #[inline]
    fn finite(self) -> bool {
        self.is_finite()
    }
    #[inline]
    fn min_of(self, o: Self) -> Self {
        libm::fmin(self, o)
    }
    #[inline]
    fn max_of(self, o: Self) -> Self {
        libm::fmax(self, o)
    }
}

/// `lo <= v <= hi` clamp that maps NaN to `lo`.
#[inline]
pub(crate) fn clamp<T: Real>(v: T, lo: T, hi: T) -> T {
    if v >= lo {
        v.min_of(hi)
    } else {
        lo
    }
}
