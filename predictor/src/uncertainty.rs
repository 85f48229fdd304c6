//! Prediction intervals: what the coefficient set stores for them, and the
//! compiled form the predictor evaluates (in `f32` on the target, with
//! `nalgebra`'s fixed-size matrices).
//!
//! For a least-squares model `y = b(x)ᵀ β + ε` with `p` terms fitted to `n`
//! runs (residual mean square `MSE` on `ν = n − p` degrees of freedom, and
//! `C = (XᵀX)⁻¹` of its model matrix in coded units), the two-sided
//! **prediction interval** of a new observation at `x0` at confidence `c` is
//!
//! ```text
//! ŷ(x0) ± t_{(1+c)/2, ν} · sqrt(MSE · (1 + b(x0)ᵀ C b(x0)))
//! ```
//!
//! (Montgomery, *Design and Analysis of Experiments*, §10.6; statsmodels'
//! `get_prediction(...).summary_frame()["obs_ci_lower"/"obs_ci_upper"]`).
//! This is the interval we implement, not the confidence interval of the
//! mean response (`sqrt(MSE · b ᵀ C b)` without the 1): the spreader must
//! protect the next pellet, whose crushing load scatters about the line by
//! the residual spread as well as by the line's own uncertainty, and a DEM
//! run at the returned parameters scatters the same way about the surface.
//!
//! Two models carry one each ([`PredictionUncertainty`]): the moisture line
//! (bounds on the crushing load at a moisture, hence on the disc limit) and
//! the Y2 surface (bounds on the load a DEM run at the returned bonding
//! parameters gives). `C` is stored as the upper triangle, row by row, of
//! the matrix over the model's **canonical quadratic basis**
//! `[1, x_0..x_{k−1}, x_i x_j (i<j, row by row), x_0²..x_{k−1}²]`
//! ([`canonical_index`]; 3 terms for the moisture line's one factor, 15 for
//! the surface's four), a term the model lacks having a zero row and
//! column: the host does that bookkeeping, and the device only unpacks the
//! triangle into a dense `nalgebra` matrix. `t` is
//! [`crate::student::t_quantile`]; `t · sqrt(MSE)` is computed once per
//! level when the set is compiled.

use nalgebra::SMatrix;
use serde::{Deserialize, Serialize};

use crate::real::Real;
use crate::student::{t_quantile, Confidence, N_CONFIDENCE};
use crate::{Error, Term};

/// The most entries of a stored `(XᵀX)⁻¹` triangle: a full quadratic in
/// [`crate::N_PARAMS`] factors has 15 terms, so 15 · 16 / 2.
pub const MAX_COVARIANCE: usize = 120;

/// What a prediction interval of one fitted model needs.
///
/// All zero and empty means "no interval" (what a set of format version 1
/// holds).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelUncertainty {
    /// Residual degrees of freedom `ν = n − p` (0: no interval).
    pub df_residual: u32,
    /// Residual mean square, in the response's unit squared.
    pub mse: f64,
    /// `(XᵀX)⁻¹` in coded units over the canonical basis of the model's `k`
    /// factors (`n = 1 + 2k + k(k−1)/2` terms, see [`canonical_index`]):
    /// the upper triangle, row by row (`c00, c01, …, c0,n−1, c11, …`),
    /// `n (n + 1) / 2` entries, zero rows and columns for the terms the model
    /// lacks. Stored in `f32`, the
    /// precision the firmware evaluates in (unlike the set's other numbers):
    /// it halves the 120-entry triangle in the blob, in RAM and on the
    /// decoder's stack, and the interval moves by under 1e-7 relative.
    pub xtx_inv: Triangle,
}

/// The stored `(XᵀX)⁻¹` triangle: a fixed-capacity list of `f32` (derefs to
/// `heapless::Vec`) that decodes **in place**. heapless's own `Vec` decodes
/// into a temporary that is then moved, which would put its 484 bytes on
/// the blob decoder's stack.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Triangle(pub heapless::Vec<f32, MAX_COVARIANCE>);

impl core::ops::Deref for Triangle {
    type Target = heapless::Vec<f32, MAX_COVARIANCE>;
    fn deref(&self) -> &Self::Target {
        &self.0
    }
}

impl core::ops::DerefMut for Triangle {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.0
    }
}

impl Serialize for Triangle {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Triangle {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let mut t = Triangle::default();
        Self::deserialize_in_place(d, &mut t)?;
        Ok(t)
    }

    fn deserialize_in_place<D: serde::Deserializer<'de>>(
        d: D,
        place: &mut Self,
    ) -> Result<(), D::Error> {
        struct InPlace<'a>(&'a mut heapless::Vec<f32, MAX_COVARIANCE>);
        impl<'de> serde::de::Visitor<'de> for InPlace<'_> {
            type Value = ();
            fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str("at most 120 numbers")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
                self.0.clear();
                while let Some(v) = seq.next_element::<f32>()? {
                    self.0.push(v).map_err(|_| {
                        serde::de::Error::invalid_length(MAX_COVARIANCE + 1, &"at most 120")
                    })?;
                }
                Ok(())
            }
        }
        d.deserialize_seq(InPlace(&mut place.0))
    }
}

impl ModelUncertainty {
    /// No interval.
    pub const fn none() -> Self {
        Self {
            df_residual: 0,
            mse: 0.0,
            xtx_inv: Triangle(heapless::Vec::new()),
        }
    }

    /// Whether this holds an interval.
    pub fn is_present(&self) -> bool {
        self.df_residual > 0 || !self.xtx_inv.is_empty()
    }
}

/// The intervals a set carries: the moisture line's and the Y2 surface's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PredictionUncertainty {
    /// Of [`crate::CoefficientSet::moisture_load`].
    pub moisture_load: ModelUncertainty,
    /// Of [`crate::CoefficientSet::max_load`] (Y2).
    pub max_load: ModelUncertainty,
}

impl PredictionUncertainty {
    /// No intervals.
    pub const fn none() -> Self {
        Self {
            moisture_load: ModelUncertainty::none(),
            max_load: ModelUncertainty::none(),
        }
    }

    /// Whether either interval is present.
    pub fn is_present(&self) -> bool {
        self.moisture_load.is_present() || self.max_load.is_present()
    }
}

impl Default for PredictionUncertainty {
    fn default() -> Self {
        Self::none()
    }
}

/// The postcard encoding of [`PredictionUncertainty::none`]: per model a
/// zero varint (ν), eight zero bytes (MSE `0.0`) and a zero length. A format-1
/// payload is a format-2 payload without these trailing bytes.
pub(crate) const NONE_ENCODING: [u8; 20] = [0; 20];

/// The length `1 + 2k + k(k−1)/2` of the canonical quadratic basis of `k`
/// factors.
pub const fn basis_len(k: usize) -> usize {
    1 + 2 * k + k * k.saturating_sub(1) / 2
}

/// The index of `term` in the canonical quadratic basis of `k` factors
/// (`k = 1`: `[1, x, x²]`; `k = 4`: `[1, x0..x3, x0x1, x0x2, x0x3, x1x2,
/// x1x3, x2x3, x0²..x3²]`); `None` if the term names a factor beyond `k`.
/// The host uses it to lay out [`ModelUncertainty::xtx_inv`].
pub fn canonical_index(term: Term, k: usize) -> Option<usize> {
    let pairs = k * k.saturating_sub(1) / 2;
    match term {
        Term::Intercept => Some(0),
        Term::Linear(i) => (usize::from(i) < k).then(|| 1 + usize::from(i)),
        Term::Interaction(i, j) => {
            let (i, j) = (usize::from(i), usize::from(j));
            if i >= j || j >= k {
                return None;
            }
            // pairs before row i: i k − i (i + 1) / 2
            Some(1 + k + i * k - i * (i + 1) / 2 + (j - i - 1))
        }
        Term::Square(i) => (usize::from(i) < k).then(|| 1 + k + pairs + usize::from(i)),
    }
}

/// One model's compiled interval: `C` over the canonical basis of `P` terms
/// and `k_c = t_c · sqrt(MSE)` per confidence level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Interval<T, const P: usize> {
    pub(crate) c: SMatrix<T, P, P>,
    pub(crate) k: [T; N_CONFIDENCE],
    pub(crate) present: bool,
}

impl<T: Real, const P: usize> Interval<T, P> {
    /// No interval (a placeholder until [`Interval::compile_into`]).
    pub(crate) const fn none() -> Self {
        Self {
            c: SMatrix::from_array_storage(nalgebra::ArrayStorage([[T::ZERO; P]; P])),
            k: [T::ZERO; N_CONFIDENCE],
            present: false,
        }
    }

    /// Checks and compiles `u` (for `P` basis terms); `what` names it in
    /// errors.
    #[inline]
    pub(crate) fn compile_into(
        &mut self,
        u: &ModelUncertainty,
        what: &'static str,
    ) -> Result<(), Error> {
        self.present = false;
        self.present = unpack(self.c.as_mut_slice(), P, &mut self.k, u, what)?;
        Ok(())
    }

    /// The half width `t · sqrt(MSE (1 + bᵀ C b))` at basis vector `b`, or
    /// `None` without an interval. `bᵀ C b` is `nalgebra`'s fixed-size
    /// matrix-vector product and dot product.
    #[inline(never)]
    pub(crate) fn half_width(&self, b: &[T; P], c: Confidence) -> Option<T> {
        if !self.present {
            return None;
        }
        let k = *self.k.get(c as usize)?;
        let b = nalgebra::SVector::<T, P>::from_array_storage(nalgebra::ArrayStorage([*b]));
        // bᵀ C b ≥ 0 for the positive-definite C of a fit; a rounding
        // negative is clipped so the width never drops below t·s.
        // by reference: `self.c * b` would copy the matrix (900 B in f32)
        // onto the stack first
        #[allow(clippy::op_ref)]
        let q = (&self.c * &b).dot(&b).max_of(T::ZERO);
        Some(k * (T::ONE + q).sqrt())
    }
}

/// Checks `u` and unpacks its triangle into the dense symmetric `p × p`
/// matrix `c` (column-major), filling `k` with `t · sqrt(MSE)` per level;
/// `Ok(false)` for an absent interval (`c` zeroed). Checks: `ν ≥ 1`, a
/// finite `MSE ≥ 0` ([`Error::OutOfRange`] with the value, NaN included)
/// and `p (p + 1) / 2` finite entries. The diagonal is not checked: a
/// matrix that is not positive semi-definite cannot shrink an interval
/// below `t·s` (the quadratic form is clipped at 0). One function for both
/// models (not generic in `p`): it is firmware flash.
fn unpack<T: Real>(
    c: &mut [T],
    p: usize,
    k: &mut [T; N_CONFIDENCE],
    u: &ModelUncertainty,
    what: &'static str,
) -> Result<bool, Error> {
    c.iter_mut().for_each(|v| *v = T::ZERO);
    if !u.is_present() {
        return Ok(false);
    }
    if !(u.mse >= 0.0 && u.mse <= f64::MAX) {
        return Err(Error::OutOfRange {
            what,
            value: u.mse,
            min: 0.0,
            max: f64::MAX,
        });
    }
    if u.xtx_inv.len() != p * (p + 1) / 2 {
        return Err(Error::InvalidModel(
            "(X'X)^-1 must hold n (n + 1) / 2 entries, n the canonical basis length",
        ));
    }
    let mut entries = u.xtx_inv.iter();
    for r in 0..p {
        for col in r..p {
            let v = entries.next().copied().unwrap_or(f32::NAN);
            if !v.is_finite() {
                return Err(Error::NonFinite(what));
            }
            let v = T::of32(v);
            if let Some(s) = c.get_mut(col * p + r) {
                *s = v;
            }
            if let Some(s) = c.get_mut(r * p + col) {
                *s = v;
            }
        }
    }
    let s = T::of(u.mse).sqrt();
    for (k, conf) in k.iter_mut().zip(Confidence::ALL) {
        *k = t_quantile::<T>(conf, u.df_residual).ok_or(Error::InvalidModel(
            "a prediction interval needs residual degrees of freedom >= 1",
        ))? * s;
    }
    Ok(true)
}

/// The canonical quadratic basis of four coded factors.
#[inline]
pub(crate) fn basis4<T: Real>(x: &[T; 4]) -> [T; 15] {
    let [a, b, d, e] = *x;
    [
        T::ONE,
        a,
        b,
        d,
        e,
        a * b,
        a * d,
        a * e,
        b * d,
        b * e,
        d * e,
        a * a,
        b * b,
        d * d,
        e * e,
    ]
}

/// The canonical quadratic basis of one coded factor.
#[inline]
pub(crate) fn basis1<T: Real>(x: T) -> [T; 3] {
    [T::ONE, x, x * x]
}

#[cfg(test)]
mod tests {
    use super::{basis_len, canonical_index as canonical};
    use crate::Term;

    #[test]
    fn canonical_indices_cover_the_basis_once() {
        let mut seen = [false; 15];
        let mut terms = vec![Term::Intercept];
        for i in 0..4u8 {
            terms.push(Term::Linear(i));
            terms.push(Term::Square(i));
            for j in i + 1..4 {
                terms.push(Term::Interaction(i, j));
            }
        }
        for t in terms {
            let i = canonical(t, 4).unwrap();
            assert!(!seen[i], "{t:?}");
            seen[i] = true;
        }
        assert!(seen.iter().all(|s| *s));
        assert_eq!(canonical(Term::Interaction(0, 1), 4), Some(5));
        assert_eq!(canonical(Term::Interaction(2, 3), 4), Some(10));
        assert_eq!(canonical(Term::Square(0), 1), Some(2));
        assert_eq!(canonical(Term::Linear(1), 1), None);
        assert_eq!((basis_len(1), basis_len(4)), (3, 15));
    }
}
