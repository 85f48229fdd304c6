//! The float type the compiled chain runs in: `f32` on the firmware, `f64`
//! for the reference that the tests compare it with. One generic code path
//! serves both, so the reference checks precision, not a second algorithm.

use core::ops::{Add, Div, Mul, Neg, Sub};

/// A floating-point scalar (`f32` or `f64`) with the few `libm` functions
/// the chain needs, and the arithmetic traits `nalgebra`'s fixed-size
/// matrices need (the prediction intervals).
pub trait Real:
    Copy
    + nalgebra::Scalar
    + nalgebra::ClosedAddAssign
    + nalgebra::ClosedMulAssign
    + num_traits::Zero
    + num_traits::One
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
    /// +∞.
    const INFINITY: Self;
    /// From `f64` (rounding; out-of-range values become infinite).
    fn of(v: f64) -> Self;
    /// From `f32` (exact).
    fn of32(v: f32) -> Self;
    /// To `f64` (exact).
    fn f64(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Cube root.
    fn cbrt(self) -> Self;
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
    const INFINITY: Self = f32::INFINITY;
    #[inline]
    fn of(v: f64) -> Self {
        v as f32
    }
    #[inline]
    fn of32(v: f32) -> Self {
        v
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
    fn cbrt(self) -> Self {
        cbrt_f32(self)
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
    const INFINITY: Self = f64::INFINITY;
    #[inline]
    fn of(v: f64) -> Self {
        v
    }
    #[inline]
    fn of32(v: f32) -> Self {
        f64::from(v)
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
    fn cbrt(self) -> Self {
        libm::cbrt(self)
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

/// Cube root in pure `f32`: libm's `cbrtf` iterates in `f64`, which is
/// soft-float on the Cortex-M4F. An exponent-thirding bit seed (relative
/// error below 4 %) and four Newton steps `x ← x − (x³ − a)/(3x²)` (error
/// squares each step: 4e-2, 2e-3, 4e-6, 1e-11) reach `f32` rounding;
/// `tests` checks it against `f64` over 80 decades.
pub(crate) fn cbrt_f32(a: f32) -> f32 {
    if a == 0.0 || !a.is_finite() {
        return a;
    }
    let neg = a < 0.0;
    let m = if neg { -a } else { a };
    // Subnormals: scale by 2^24 (cube root 2^8) into the normal range.
    let (m, post) = if m < f32::MIN_POSITIVE {
        (m * 16_777_216.0, 1.0 / 256.0)
    } else {
        (m, 1.0)
    };
    let mut x = f32::from_bits(m.to_bits() / 3 + 709_921_077);
    for _ in 0..4 {
        x -= (x * x * x - m) / (3.0 * x * x);
    }
    let r = x * post;
    if neg {
        -r
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::cbrt_f32;

    #[test]
    fn cbrt_f32_matches_f64_to_rounding() {
        let mut worst = 0.0f64;
        let mut v = 1e-40f32;
        while v < 1e38 {
            for s in [v, -v] {
                let got = f64::from(cbrt_f32(s));
                let want = f64::from(s).cbrt();
                worst = worst.max(((got - want) / want).abs());
            }
            v *= 1.013;
        }
        assert!(
            worst < 2.0 * f64::from(f32::EPSILON),
            "worst relative error {worst:e}"
        );
        assert_eq!(cbrt_f32(0.0), 0.0);
        assert!(cbrt_f32(f32::NAN).is_nan());
        assert_eq!(cbrt_f32(f32::INFINITY), f32::INFINITY);
        assert_eq!(cbrt_f32(-27.0), -3.0);
    }
}
