//! Shape-preserving piecewise-cubic Hermite interpolation (PCHIP) of the
//! Table-9 knots, one curve per coded bonding parameter.
//!
//! Slopes follow Fritsch & Carlson (1980) in the form of Fritsch & Butland
//! (1984) that MATLAB's `pchip` and SciPy's `PchipInterpolator` use: with
//! interval widths `h_k` and secants `δ_k`, an interior slope is 0 where the
//! secants change sign (or one is 0), else the weighted harmonic mean
//! `(w1 + w2) / (w1/δ_{k-1} + w2/δ_k)`, `w1 = 2h_k + h_{k-1}`,
//! `w2 = h_k + 2h_{k-1}`. End slopes use the one-sided three-point formula,
//! set to 0 if its sign differs from the end secant and limited to `3δ` if the
//! secants change sign. The interpolant passes through every knot, is C¹, and
//! is monotone on every interval where the data are, so it never leaves the
//! range of the two knots that bound it: it stays inside the design box.

use crate::real::{clamp, Real};
use crate::set::{ParameterKnot, MAX_KNOTS, N_PARAMS};
use crate::{CodedFactor, Error};

/// The compiled table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Pchip<T> {
    pub(crate) n: usize,
    pub(crate) m: [T; MAX_KNOTS],
    pub(crate) y: [[T; N_PARAMS]; MAX_KNOTS],
    pub(crate) d: [[T; N_PARAMS]; MAX_KNOTS],
}

fn end_slope<T: Real>(h0: T, h1: T, d0: T, d1: T) -> T {
    let two = T::ONE + T::ONE;
    let three = two + T::ONE;
    let s = ((two * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
    let abs = |v: T| if v < T::ZERO { -v } else { v };
    if s * d0 <= T::ZERO {
        T::ZERO
    } else if d0 * d1 <= T::ZERO && abs(s) > abs(three * d0) {
        three * d0
    } else {
        s
    }
}

/// Slopes for knots `x` (strictly increasing) and values `y`, into `out`.
fn slopes<T: Real>(x: &[T], y: &[T], out: &mut [T]) {
    let n = x.len().min(y.len()).min(out.len());
    if n < 2 {
        return;
    }
    let get = |v: &[T], k: usize| v.get(k).copied().unwrap_or(T::ZERO);
    let h = |k: usize| get(x, k + 1) - get(x, k);
    let del = |k: usize| (get(y, k + 1) - get(y, k)) / h(k);
    if n == 2 {
        let d = del(0);
        out.iter_mut().take(2).for_each(|o| *o = d);
        return;
    }
    let two = T::ONE + T::ONE;
    for k in 1..n - 1 {
        let (d0, d1) = (del(k - 1), del(k));
        let v = if d0 * d1 <= T::ZERO {
            T::ZERO
        } else {
            let (h0, h1) = (h(k - 1), h(k));
            let w1 = two * h1 + h0;
            let w2 = h1 + two * h0;
            (w1 + w2) / (w1 / d0 + w2 / d1)
        };
        if let Some(o) = out.get_mut(k) {
            *o = v;
        }
    }
    if let Some(o) = out.get_mut(0) {
        *o = end_slope(h(0), h(1), del(0), del(1));
    }
    if let Some(o) = out.get_mut(n - 1) {
        *o = end_slope(h(n - 2), h(n - 3), del(n - 2), del(n - 3));
    }
}

impl<T: Real> Pchip<T> {
    /// Compiles `knots` into `self` (validated by the set: at least two, increasing,
    /// spanning the moisture range) in the coded units of `factors`,
    /// rejecting a knot outside the design box.
    pub(crate) fn compile_into(
        &mut self,
        knots: &[ParameterKnot],
        factors: &[CodedFactor],
    ) -> Result<(), Error> {
        *self = Self::empty();
        let p = self;
        p.n = knots.len().min(MAX_KNOTS);
        for (m, k) in p.m.iter_mut().zip(knots.iter()) {
            *m = T::of(k.moisture_pct);
        }
        // A knot may sit on the box face; allow printing round-off.
        let edge = T::ONE + T::of(1e-6);
        for (j, f) in factors.iter().enumerate().take(N_PARAMS) {
            let c = T::of(f.coding.center);
            let inv_h = T::ONE / T::of(f.coding.half_range);
            let mut ys = [T::ZERO; MAX_KNOTS];
            for (y, k) in ys.iter_mut().zip(knots.iter()) {
                let a = k.params.get(j).copied().unwrap_or(f64::NAN);
                *y = (T::of(a) - c) * inv_h;
                if !y.finite() {
                    return Err(Error::NonFinite("table knot (after coding)"));
                }
                if *y > edge || *y < -edge {
                    // Bounds in T: no f64 arithmetic on the target.
                    let (tc, th) = (T::of(f.coding.center), T::of(f.coding.half_range));
                    return Err(Error::OutOfRange {
                        what: "table9 moisture",
                        value: a,
                        min: (tc - th).f64(),
                        max: (tc + th).f64(),
                    });
                }
            }
            let mut ds = [T::ZERO; MAX_KNOTS];
            slopes(
                p.m.get(..p.n).unwrap_or(&[]),
                ys.get(..p.n).unwrap_or(&[]),
                &mut ds,
            );
            for ((row_y, row_d), (y, d)) in
                p.y.iter_mut()
                    .zip(p.d.iter_mut())
                    .zip(ys.iter().zip(ds.iter()))
                    .take(p.n)
            {
                if !d.finite() {
                    return Err(Error::NonFinite("table slope"));
                }
                if let (Some(a), Some(b)) = (row_y.get_mut(j), row_d.get_mut(j)) {
                    *a = *y;
                    *b = *d;
                }
            }
        }
        Ok(())
    }

    /// An empty table (to be filled by [`Pchip::compile_into`]).
    pub(crate) const fn empty() -> Self {
        Self {
            n: 0,
            m: [T::ZERO; MAX_KNOTS],
            y: [[T::ZERO; N_PARAMS]; MAX_KNOTS],
            d: [[T::ZERO; N_PARAMS]; MAX_KNOTS],
        }
    }

    /// The coded parameters at `moisture` (clamped into the knots' span).
    /// Returns `None` if the table is empty.
    pub(crate) fn eval(&self, moisture: T) -> Option<[T; N_PARAMS]> {
        if self.n < 2 {
            return None;
        }
        let first = *self.m.first()?;
        let last = *self.m.get(self.n - 1)?;
        let x = clamp(moisture, first, last);
        let mut k = 0;
        for (i, m) in self.m.iter().enumerate().take(self.n - 1) {
            if *m <= x {
                k = i;
            }
        }
        let (x0, x1) = (*self.m.get(k)?, *self.m.get(k + 1)?);
        let (y0, y1) = (self.y.get(k)?, self.y.get(k + 1)?);
        let (d0, d1) = (self.d.get(k)?, self.d.get(k + 1)?);
        let h = x1 - x0;
        let t = (x - x0) / h;
        let one = T::ONE;
        let two = one + one;
        let three = two + one;
        let t2 = t * t;
        let t3 = t2 * t;
        let h00 = two * t3 - three * t2 + one;
        let h10 = t3 - two * t2 + t;
        let h01 = -two * t3 + three * t2;
        let h11 = t3 - t2;
        let mut out = [T::ZERO; N_PARAMS];
        for (o, (((a, b), c), e)) in out
            .iter_mut()
            .zip(y0.iter().zip(y1.iter()).zip(d0.iter()).zip(d1.iter()))
        {
            *o = clamp(h00 * *a + h10 * h * *c + h01 * *b + h11 * h * *e, -one, one);
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slopes_match_scipy_pchip() {
        // scipy.interpolate.PchipInterpolator(x, y).derivative()(x) for
        // x = [0, 1, 3, 4], y = [0, 1, 1.5, 3]: interior slopes are the
        // weighted harmonic means, ends the shape-preserving 3-point rule.
        let x = [0.0, 1.0, 3.0, 4.0];
        let y = [0.0, 1.0, 1.5, 3.0];
        let mut d = [0.0f64; 4];
        slopes(&x, &y, &mut d);
        // Hand-derived: δ = [1, 0.25, 1.5], h = [1, 2, 1].
        // k=1: w1 = 2*2+1 = 5, w2 = 2+2 = 4: 9/(5/1 + 4/0.25) = 9/21.
        // k=2: w1 = 2*1+2 = 4, w2 = 1+4 = 5: 9/(4/0.25 + 5/1.5) = 9/19.3333.
        // end 0: ((2*1+2)*1 - 1*0.25)/3 = 1.25; end 3: ((2+2)*1.5 - 0.25)/3.
        let want = [
            1.25,
            9.0 / 21.0,
            9.0 / (16.0 + 10.0 / 3.0),
            (6.0 - 0.25) / 3.0,
        ];
        for (a, b) in d.iter().zip(want.iter()) {
            assert!((a - b).abs() < 1e-12, "{d:?} vs {want:?}");
        }
    }
}
