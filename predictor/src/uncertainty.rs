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
//! parameters gives). `C` is stored as its upper triangle, row by row, with
//! rows and columns in the order of the model's own terms; the predictor
//! scatters it into a dense matrix over the canonical quadratic basis
//! `[1, x_i, x_i x_j (i<j), x_i²]`, where a term the model lacks has a zero
//! row and column. `t` is [`crate::student::t_quantile`]; `t · sqrt(MSE)`
//! is computed once per level when the set is compiled.

use nalgebra::SMatrix;
use serde::{Deserialize, Serialize};

use crate::real::Real;
use crate::student::{t_quantile, Confidence, N_CONFIDENCE};
use crate::{CodedQuadratic, Error, Term};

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
    /// `(XᵀX)⁻¹` in coded units: the upper triangle, row by row
    /// (`c00, c01, …, c0,p−1, c11, …`), rows and columns in the order of the
    /// model's terms; `p (p + 1) / 2` entries. Stored in `f32`, the
    /// precision the firmware evaluates in (unlike the set's other numbers):
    /// it halves the 120-entry triangle in the blob, in RAM and on the
    /// decoder's stack, and the interval moves by under 1e-7 relative.
    pub xtx_inv: heapless::Vec<f32, MAX_COVARIANCE>,
}

impl ModelUncertainty {
    /// No interval.
    pub const fn none() -> Self {
        Self {
            df_residual: 0,
            mse: 0.0,
            xtx_inv: heapless::Vec::new(),
        }
    }

    /// Whether this holds an interval.
    pub fn is_present(&self) -> bool {
        self.df_residual > 0 || !self.xtx_inv.is_empty()
    }

    /// Checks this against `model`: absent, or `ν ≥ 1`, a finite `MSE ≥ 0`
    /// and a finite triangle of `p (p + 1) / 2` entries with a positive
    /// diagonal.
    pub fn validate(&self, model: &CodedQuadratic, what: &'static str) -> Result<(), Error> {
        if !self.is_present() {
            return Ok(());
        }
        if self.df_residual == 0 {
            return Err(Error::InvalidModel(
                "a prediction interval needs residual degrees of freedom >= 1",
            ));
        }
        if !self.mse.is_finite() || self.xtx_inv.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite(what));
        }
        if self.mse < 0.0 {
            return Err(Error::OutOfRange {
                what,
                value: self.mse,
                min: 0.0,
                max: f64::MAX,
            });
        }
        let p = model.terms().len();
        if self.xtx_inv.len() != p * (p + 1) / 2 {
            return Err(Error::InvalidModel(
                "(X'X)^-1 must hold p (p + 1) / 2 entries, p the model's terms",
            ));
        }
        let mut k = 0;
        for row in 0..p {
            if self.xtx_inv.get(k).is_none_or(|d| *d <= 0.0) {
                return Err(Error::InvalidModel(
                    "(X'X)^-1 must have a positive diagonal",
                ));
            }
            k += p - row;
        }
        Ok(())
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

/// The index of `term` in the canonical basis of `k` factors (`k = 1`:
/// `[1, x, x²]`; `k = 4`: `[1, x0..x3, x0x1, x0x2, x0x3, x1x2, x1x3, x2x3,
/// x0²..x3²]`).
fn canonical(term: Term, k: usize) -> Option<usize> {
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

    /// Compiles `u` for `model` (already validated) in `factors` factors.
    pub(crate) fn compile_into(
        &mut self,
        u: &ModelUncertainty,
        model: &CodedQuadratic,
        factors: usize,
    ) -> Result<(), Error> {
        self.present = false;
        self.c.fill(T::ZERO);
        if !u.is_present() {
            return Ok(());
        }
        let terms = model.terms();
        let mut entries = u.xtx_inv.iter();
        for (a, ta) in terms.iter().enumerate() {
            let ia = canonical(ta.term, factors)
                .filter(|i| *i < P)
                .ok_or(Error::InvalidModel("interval term outside the basis"))?;
            for tb in terms.iter().skip(a) {
                let ib = canonical(tb.term, factors)
                    .filter(|i| *i < P)
                    .ok_or(Error::InvalidModel("interval term outside the basis"))?;
                let v = T::of32(*entries.next().ok_or(Error::InvalidModel(
                    "(X'X)^-1 must hold p (p + 1) / 2 entries, p the model's terms",
                ))?);
                if let Some(s) = self.c.get_mut((ia, ib)) {
                    *s = v;
                }
                if let Some(s) = self.c.get_mut((ib, ia)) {
                    *s = v;
                }
            }
        }
        let s = T::of(u.mse).sqrt();
        for (k, c) in self.k.iter_mut().zip(Confidence::ALL) {
            let t: T = t_quantile(c, u.df_residual).ok_or(Error::InvalidModel(
                "a prediction interval needs residual degrees of freedom >= 1",
            ))?;
            *k = t * s;
        }
        self.present = true;
        Ok(())
    }

    /// The half width `t · sqrt(MSE (1 + bᵀ C b))` at basis vector `b`, or
    /// `None` without an interval.
    #[inline]
    pub(crate) fn half_width(&self, b: &nalgebra::SVector<T, P>, c: Confidence) -> Option<T> {
        if !self.present {
            return None;
        }
        // bᵀ C b ≥ 0 for the positive-definite C of a fit; a rounding
        // negative is clipped so the width never drops below t·s.
        let q = b.dot(&(self.c * b)).max_of(T::ZERO);
        self.k.get(c as usize).map(|k| *k * (T::ONE + q).sqrt())
    }
}

/// The canonical quadratic basis of four coded factors.
#[inline]
pub(crate) fn basis4<T: Real>(x: &[T; 4]) -> nalgebra::SVector<T, 15> {
    let [a, b, d, e] = *x;
    nalgebra::SVector::<T, 15>::from_array_storage(nalgebra::ArrayStorage([[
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
    ]]))
}

/// The canonical quadratic basis of one coded factor.
#[inline]
pub(crate) fn basis1<T: Real>(x: T) -> nalgebra::SVector<T, 3> {
    nalgebra::SVector::<T, 3>::from_array_storage(nalgebra::ArrayStorage([[T::ONE, x, x * x]]))
}

#[cfg(test)]
mod tests {
    use super::canonical;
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
    }
}
