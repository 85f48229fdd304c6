//! The moisture-to-parameters inverse: the clamped-gradient path.
//!
//! Four unknowns (coded A, B, D, E) and one equation `Y2(x) = t` leave a
//! three-dimensional level set; we pick one point on it by a rule that is
//! deterministic, continuous in `t`, stays inside the box `[-1, 1]⁴` and hits
//! the target exactly.
//!
//! With anchor `x0` (default: the design centre) and `d = ∇Y2(x0)`, the path
//!
//! ```text
//! x(λ) = clamp(x0 + λ d, -1, +1)          (component-wise)
//! ```
//!
//! runs from the box corner `-sign(d)` (λ → -∞) through `x0` (λ = 0) to the
//! corner `sign(d)` (λ → +∞). The rule returns `x(λ*)` with
//! `Y2(x(λ*)) = t`.
//!
//! Why this point: for a *linear* surface `Y = y0 + dᵀ(x - x0)`, the point of
//! smallest coded distance `‖x - x0‖` on `{Y = t} ∩ box` is exactly
//! `clamp(x0 + λ d)` for the λ that meets the target (the KKT conditions of
//! this separable projection: every free coordinate moves along `d`, every
//! other sits on its bound). For the quadratic Y2 the path keeps the anchor's
//! steepest-ascent direction and is the first-order minimum-distance rule; its
//! curvature only moves *where* along the path the target is met.
//!
//! Between two consecutive clamping breakpoints the free set is fixed, `x` is
//! affine in λ and `Y2` is an exact quadratic in λ:
//!
//! ```text
//! f(μ_k + u) = f_k + p_k u + g_k u²,   f = s (Y2 - Y2(x0)),  λ = s μ,  s = ±1
//! p_k = s ∇Y2(x_k)·e_F,  g_k = s e_Fᵀ Q e_F,  e = s d masked to the free set F
//! ```
//!
//! so the root is closed-form, `u = 2r / (p_k + √(p_k² + 4 g_k r))` with
//! `r = τ - f_k` (the cancellation-free form; it is also exact as `g_k → 0`).
//! [`Inverse::compile`] precomputes the breakpoints and `(f_k, p_k, g_k)` for
//! both directions (in the predictor's float type) and checks that `f` is strictly increasing on
//! every segment (derivative positive at both ends suffices, since it is
//! affine in `u`). Strict monotonicity makes `λ*(t)` unique and continuous, so
//! the parameters are continuous in moisture; a set without it is rejected.
//! The reachable loads are `[Y2(corner -sign d), Y2(corner sign d)]`; a target
//! outside gives [`Error::Infeasible`] (never an extrapolation).

use crate::real::{clamp, Real};
use crate::set::N_PARAMS;
use crate::surface::{dot, Surface};
use crate::Error;

/// One direction (up or down in load) of the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Side<T> {
    /// `s · d`, the coded direction of travel.
    pub(crate) e: [T; N_PARAMS],
    /// Segment start `μ_k`.
    pub(crate) mu: [T; N_PARAMS],
    /// Segment length `L_k` (0 for unused segments).
    pub(crate) len: [T; N_PARAMS],
    /// `f` at the segment start.
    pub(crate) f: [T; N_PARAMS],
    /// `df/du` at the segment start.
    pub(crate) p: [T; N_PARAMS],
    /// `d²f/du² / 2` on the segment.
    pub(crate) g: [T; N_PARAMS],
    /// Number of segments in use.
    pub(crate) n: usize,
    /// `f` at the path's end (all moving coordinates clamped).
    pub(crate) f_end: T,
}

/// The compiled inverse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Inverse<T> {
    pub(crate) x0: [T; N_PARAMS],
    pub(crate) y0: T,
    pub(crate) up: Side<T>,
    pub(crate) down: Side<T>,
}

/// Sorts four values ascending (insertion sort; the values are finite or
/// +inf, never NaN).
fn sort4<T: Real>(a: &mut [T; N_PARAMS]) {
    for i in 1..N_PARAMS {
        let mut j = i;
        while j > 0 {
            let (Some(&x), Some(&y)) = (a.get(j - 1), a.get(j)) else {
                break;
            };
            if y < x {
                a.swap(j - 1, j);
                j -= 1;
            } else {
                break;
            }
        }
    }
}

fn side<T: Real>(
    y: &Surface<T>,
    x0: &[T; N_PARAMS],
    d: &[T; N_PARAMS],
    s: T,
) -> Result<Side<T>, Error> {
    let one = T::ONE;
    let two = one + one;
    let mut e = [T::ZERO; N_PARAMS];
    for (e, d) in e.iter_mut().zip(d.iter()) {
        *e = s * *d;
    }
    // Breakpoint of each coordinate (infinite if it never moves).
    let mut bp = [T::INFINITY; N_PARAMS];
    for ((b, ei), xi) in bp.iter_mut().zip(e.iter()).zip(x0.iter()) {
        if *ei > T::ZERO {
            *b = ((one - *xi) / *ei).max_of(T::ZERO);
        } else if *ei < T::ZERO {
            *b = ((-one - *xi) / *ei).max_of(T::ZERO);
        }
    }
    let mut sorted = bp;
    sort4(&mut sorted);
    let y0 = y.eval(x0);
    let at = |mu: T| -> [T; N_PARAMS] {
        let mut x = [T::ZERO; N_PARAMS];
        for ((x, x0), e) in x.iter_mut().zip(x0.iter()).zip(e.iter()) {
            *x = clamp(*x0 + mu * *e, -one, one);
        }
        x
    };
    let mut side = Side {
        e,
        mu: [T::ZERO; N_PARAMS],
        len: [T::ZERO; N_PARAMS],
        f: [T::ZERO; N_PARAMS],
        p: [T::ZERO; N_PARAMS],
        g: [T::ZERO; N_PARAMS],
        n: 0,
        f_end: T::ZERO,
    };
    let mut start = T::ZERO;
    for end in sorted.iter().copied().filter(|b| b.finite()) {
        let len = end - start;
        if len <= T::ZERO {
            continue;
        }
        let xk = at(start);
        let mut ef = [T::ZERO; N_PARAMS];
        for ((ef, e), b) in ef.iter_mut().zip(e.iter()).zip(bp.iter()) {
            if *b > start {
                *ef = *e;
            }
        }
        let fk = s * (y.eval(&xk) - y0);
        let pk = s * dot(&y.gradient(&xk), &ef);
        let gk = s * y.curvature(&ef);
        if !(pk > T::ZERO && pk + two * gk * len > T::ZERO) {
            return Err(Error::InvalidModel(
                "Y2 is not strictly monotone along the inverse path from the anchor",
            ));
        }
        let k = side.n;
        let slots = (
            side.mu.get_mut(k),
            side.len.get_mut(k),
            side.f.get_mut(k),
            side.p.get_mut(k),
            side.g.get_mut(k),
        );
        if let (Some(m), Some(l), Some(f), Some(p), Some(g)) = slots {
            (*m, *l, *f, *p, *g) = (start, len, fk, pk, gk);
        } else {
            return Err(Error::InvalidModel("more path segments than factors"));
        }
        side.n += 1;
        start = end;
    }
    if side.n == 0 {
        return Err(Error::InvalidModel("the anchor gradient of Y2 vanishes"));
    }
    side.f_end = s * (y.eval(&at(start)) - y0);
    if !side.f_end.finite() {
        return Err(Error::NonFinite("inverse path end"));
    }
    Ok(side)
}

impl<T: Real> Inverse<T> {
    /// Precomputes both directions of the path for surface `y` and
    /// `anchor` (coded, inside the box), in `T` (no `f64` on the target).
    pub(crate) fn compile(y: &Surface<T>, anchor: &[f64; N_PARAMS]) -> Result<Self, Error> {
        let mut x0 = [T::ZERO; N_PARAMS];
        for (x, a) in x0.iter_mut().zip(anchor.iter()) {
            *x = T::of(*a);
        }
        let d = y.gradient(&x0);
        let up = side(y, &x0, &d, T::ONE)?;
        let down = side(y, &x0, &d, -T::ONE)?;
        Ok(Self {
            x0,
            y0: y.eval(&x0),
            up,
            down,
        })
    }

    /// The reachable loads `[min, max]`, N.
    pub(crate) fn reachable(&self) -> (T, T) {
        (self.y0 - self.down.f_end, self.y0 + self.up.f_end)
    }

    /// The coded point on the path where `Y2 = target`, or
    /// [`Error::Infeasible`]. `target` must be finite.
    pub(crate) fn solve(&self, target: T) -> Result<[T; N_PARAMS], Error> {
        let r = target - self.y0;
        let (side, tau) = if r >= T::ZERO {
            (&self.up, r)
        } else {
            (&self.down, -r)
        };
        if tau > side.f_end {
            let (lo, hi) = self.reachable();
            return Err(Error::Infeasible {
                target: target.f64(),
                reachable_min: lo.f64(),
                reachable_max: hi.f64(),
            });
        }
        Ok(self.walk(side, tau))
    }

    /// Like [`Inverse::solve`] with the target clamped into the reachable
    /// range; also says whether it clamped. A NaN target maps to the
    /// lower end.
    pub(crate) fn solve_saturating(&self, target: T) -> ([T; N_PARAMS], bool) {
        let (lo, hi) = self.reachable();
        let t = clamp(target, lo, hi);
        let clamped = !(target >= lo && target <= hi);
        let r = t - self.y0;
        let x = if r >= T::ZERO {
            self.walk(&self.up, r.min_of(self.up.f_end))
        } else {
            self.walk(&self.down, (-r).min_of(self.down.f_end))
        };
        (x, clamped)
    }

    fn walk(&self, side: &Side<T>, tau: T) -> [T; N_PARAMS] {
        // Last segment whose start value does not exceed tau.
        let mut k = 0;
        for (i, f) in side.f.iter().enumerate().take(side.n) {
            if *f <= tau {
                k = i;
            }
        }
        let pick = |a: &[T; N_PARAMS]| a.get(k).copied().unwrap_or(T::ZERO);
        let (mu, len, f, p, g) = (
            pick(&side.mu),
            pick(&side.len),
            pick(&side.f),
            pick(&side.p),
            pick(&side.g),
        );
        let r = tau - f;
        let two = T::ONE + T::ONE;
        let disc = (p * p + two * two * g * r).max_of(T::ZERO);
        let den = p + disc.sqrt();
        let u = if den > T::ZERO {
            two * r / den
        } else {
            T::ZERO
        };
        let u = clamp(u, T::ZERO, len);
        let m = mu + u;
        let mut x = [T::ZERO; N_PARAMS];
        for ((x, x0), e) in x.iter_mut().zip(self.x0.iter()).zip(side.e.iter()) {
            *x = clamp(*x0 + m * *e, -T::ONE, T::ONE);
        }
        x
    }
}
