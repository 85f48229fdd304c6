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
//! both directions in `f64` and checks that `f` is strictly increasing on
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

fn cast<T: Real>(a: &[f64; N_PARAMS]) -> [T; N_PARAMS] {
    let mut o = [T::ZERO; N_PARAMS];
    for (o, a) in o.iter_mut().zip(a.iter()) {
        *o = T::of(*a);
    }
    o
}

fn side_f64(
    y: &Surface<f64>,
    x0: &[f64; N_PARAMS],
    d: &[f64; N_PARAMS],
    s: f64,
) -> Result<Side<f64>, Error> {
    let mut e = [0.0; N_PARAMS];
    for (e, d) in e.iter_mut().zip(d.iter()) {
        *e = s * d;
    }
    // Breakpoint of each coordinate (infinite if it never moves).
    let mut bp = [f64::INFINITY; N_PARAMS];
    for ((b, ei), xi) in bp.iter_mut().zip(e.iter()).zip(x0.iter()) {
        if *ei > 0.0 {
            *b = ((1.0 - xi) / ei).max(0.0);
        } else if *ei < 0.0 {
            *b = ((-1.0 - xi) / ei).max(0.0);
        }
    }
    let mut sorted = bp;
    sorted.sort_unstable_by(f64::total_cmp);
    let y0 = y.eval(x0);
    let at = |mu: f64| -> [f64; N_PARAMS] {
        let mut x = [0.0; N_PARAMS];
        for ((x, x0), e) in x.iter_mut().zip(x0.iter()).zip(e.iter()) {
            *x = (x0 + mu * e).clamp(-1.0, 1.0);
        }
        x
    };
    let mut side = Side {
        e,
        mu: [0.0; N_PARAMS],
        len: [0.0; N_PARAMS],
        f: [0.0; N_PARAMS],
        p: [0.0; N_PARAMS],
        g: [0.0; N_PARAMS],
        n: 0,
        f_end: 0.0,
    };
    let mut start = 0.0;
    for end in sorted.iter().copied().filter(|b| b.is_finite()) {
        let len = end - start;
        if len <= 0.0 {
            continue;
        }
        let xk = at(start);
        let mut ef = [0.0; N_PARAMS];
        for ((ef, e), b) in ef.iter_mut().zip(e.iter()).zip(bp.iter()) {
            if *b > start {
                *ef = *e;
            }
        }
        let fk = s * (y.eval(&xk) - y0);
        let pk = s * dot(&y.gradient(&xk), &ef);
        let gk = s * y.curvature(&ef);
        if !(pk > 0.0 && pk + 2.0 * gk * len > 0.0) {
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
    Ok(side)
}

fn cast_side<T: Real>(s: &Side<f64>) -> Side<T> {
    Side {
        e: cast(&s.e),
        mu: cast(&s.mu),
        len: cast(&s.len),
        f: cast(&s.f),
        p: cast(&s.p),
        g: cast(&s.g),
        n: s.n,
        f_end: T::of(s.f_end),
    }
}

impl<T: Real> Inverse<T> {
    /// Precomputes both directions of the path (in `f64`) for surface `y`
    /// and `anchor` (coded, inside the box).
    pub(crate) fn compile(y: &Surface<f64>, anchor: &[f64; N_PARAMS]) -> Result<Self, Error> {
        let d = y.gradient(anchor);
        let up = side_f64(y, anchor, &d, 1.0)?;
        let down = side_f64(y, anchor, &d, -1.0)?;
        Ok(Self {
            x0: cast(anchor),
            y0: T::of(y.eval(anchor)),
            up: cast_side(&up),
            down: cast_side(&down),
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
