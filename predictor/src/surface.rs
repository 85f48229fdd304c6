//! A [`CodedQuadratic`] in four factors compiled to dense form
//! `y = c0 + l·x + xᵀ Q x` (Q symmetric: `Q_ii = b_ii`, `Q_ij = Q_ji = b_ij / 2`),
//! so evaluation and gradient are a few fused loops with no term dispatch.

use crate::real::Real;
use crate::set::N_PARAMS;
use crate::{CodedQuadratic, Error, Term};

/// A dense coded quadratic in [`N_PARAMS`] factors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Surface<T> {
    pub(crate) c0: T,
    pub(crate) lin: [T; N_PARAMS],
    pub(crate) q: [[T; N_PARAMS]; N_PARAMS],
}

fn add<T: Real>(slot: Option<&mut T>, v: T) -> Result<(), Error> {
    match slot {
        Some(s) => {
            *s += v;
            Ok(())
        }
        None => Err(Error::InvalidModel("term names a factor the model lacks")),
    }
}

impl<T: Real> Surface<T> {
    /// The zero surface (a placeholder until [`Surface::compile`] runs).
    pub(crate) const fn zero() -> Self {
        Self {
            c0: T::ZERO,
            lin: [T::ZERO; N_PARAMS],
            q: [[T::ZERO; N_PARAMS]; N_PARAMS],
        }
    }

    /// Compiles `m` (which must have [`N_PARAMS`] factors), rounding each
    /// coefficient to `T` and rejecting any that becomes non-finite.
    pub(crate) fn compile(m: &CodedQuadratic) -> Result<Self, Error> {
        if m.factors().len() != N_PARAMS {
            return Err(Error::Arity {
                expected: N_PARAMS,
                got: m.factors().len(),
            });
        }
        let mut s = Self {
            c0: T::ZERO,
            lin: [T::ZERO; N_PARAMS],
            q: [[T::ZERO; N_PARAMS]; N_PARAMS],
        };
        for t in m.terms() {
            let v = T::of(t.value);
            if !v.finite() {
                return Err(Error::NonFinite("surface coefficient (after rounding)"));
            }
            let half = v / (T::ONE + T::ONE);
            match t.term {
                Term::Intercept => s.c0 += v,
                Term::Linear(i) => add(s.lin.get_mut(usize::from(i)), v)?,
                Term::Square(i) => add(
                    s.q.get_mut(usize::from(i))
                        .and_then(|r| r.get_mut(usize::from(i))),
                    v,
                )?,
                Term::Interaction(i, j) => {
                    let (i, j) = (usize::from(i), usize::from(j));
                    add(s.q.get_mut(i).and_then(|r| r.get_mut(j)), half)?;
                    add(s.q.get_mut(j).and_then(|r| r.get_mut(i)), half)?;
                }
            }
        }
        Ok(s)
    }

    /// `y(x)`.
    #[inline]
    pub(crate) fn eval(&self, x: &[T; N_PARAMS]) -> T {
        let mut y = self.c0;
        for ((l, row), xi) in self.lin.iter().zip(self.q.iter()).zip(x.iter()) {
            let mut qx = T::ZERO;
            for (qij, xj) in row.iter().zip(x.iter()) {
                qx += *qij * *xj;
            }
            y += *xi * (*l + qx);
        }
        y
    }

    /// `∇y(x) = l + 2 Q x`.
    #[inline]
    pub(crate) fn gradient(&self, x: &[T; N_PARAMS]) -> [T; N_PARAMS] {
        let mut g = self.lin;
        for (gi, row) in g.iter_mut().zip(self.q.iter()) {
            let mut qx = T::ZERO;
            for (qij, xj) in row.iter().zip(x.iter()) {
                qx += *qij * *xj;
            }
            *gi += (T::ONE + T::ONE) * qx;
        }
        g
    }

    /// `uᵀ Q u`.
    #[inline]
    pub(crate) fn curvature(&self, u: &[T; N_PARAMS]) -> T {
        let mut c = T::ZERO;
        for (row, ui) in self.q.iter().zip(u.iter()) {
            let mut qu = T::ZERO;
            for (qij, uj) in row.iter().zip(u.iter()) {
                qu += *qij * *uj;
            }
            c += *ui * qu;
        }
        c
    }
}

/// `a · b`.
#[inline]
pub(crate) fn dot<T: Real>(a: &[T; N_PARAMS], b: &[T; N_PARAMS]) -> T {
    let mut s = T::ZERO;
    for (x, y) in a.iter().zip(b.iter()) {
        s += *x * *y;
    }
    s
}
