//! The moisture-to-parameters inverse: the clamped steepest-ascent path.
//!
//! Four unknowns (coded A, B, D, E) and one equation `Y2(x) = t` leave a
//! three-dimensional level set; we pick one point on it by a rule that is
//! deterministic, continuous in `t`, stays inside the box `[-1, 1]⁴` and hits
//! the target exactly.
//!
//! **The path.** From the anchor `x0` (default: the design centre) two
//! polylines leave in the directions `±∇Y2(x0)`, one raising Y2 and one
//! lowering it. Each is a chain of straight segments `x_k + u e_k`,
//! `0 ≤ u ≤ L_k`, built once when the set is compiled:
//!
//! - a segment runs along its direction `e_k` until a coordinate reaches a
//!   face of the box, or until the rate of change of Y2 along it has fallen to
//!   `ρ = 1/4` of its value at the segment start, whichever comes first;
//! - at a face, the direction keeps going with that coordinate frozen
//!   (`e` masked), unless the masked direction has become a poor ascent
//!   direction (`cos` to the projected gradient below `ρ`); then, and after a
//!   rate cut, the direction is re-aimed along the projected gradient
//!   `±P∇Y2(x)` (components that would leave the box removed);
//! - the chain stops when the projected gradient vanishes (a constrained
//!   extremum of Y2, typically a box corner) or after [`MAX_SEGMENTS`]
//!   segments.
//!
//! Along every segment the rate of change of Y2 stays at least `ρ` times a
//! positive start value, so Y2 is strictly monotone along the whole path:
//! each reachable target is met at exactly one point, and that point moves
//! continuously with the target (hence with moisture). Every segment lies in
//! the box.
//!
//! **Why this point.** For a *linear* surface `Y = y0 + dᵀ(x - x0)` the path
//! is `clamp(x0 + λ d, -1, +1)`, and the point where it meets the target is
//! exactly the point of smallest coded distance `‖x - x0‖` on
//! `{Y = t} ∩ box` (the KKT conditions of that separable projection: every
//! free coordinate moves along `d`, every other sits on its bound). For the
//! quadratic Y2 it is the first-order minimum-distance rule, re-aimed where
//! the curvature would otherwise bend the ascent away. For the paper's Y2
//! the rule's coded distance from the centre is within 1.3 % of the best of
//! 200 000 sampled level-set points at 70, 75, 85 and 95 N
//! (`tests/tests/predictor_models.rs`, which also checks exact optimality
//! for the linear part).
//!
//! **Solving.** On a segment, with `s = +1` on the raising side and `-1` on
//! the lowering side and `f = s (Y2 - Y2(x0))`, Y2 is an exact quadratic in
//! `u`:
//!
//! ```text
//! f(u) = f_k + p_k u + g_k u²,   p_k = s ∇Y2(x_k)·e_k,   g_k = s e_kᵀ Q e_k
//! ```
//!
//! so the root is closed-form, `u = 2r / (p_k + √(p_k² + 4 g_k r))` with
//! `r = τ - f_k` (the cancellation-free form; it is also exact as `g_k → 0`),
//! found after a scan of at most [`MAX_SEGMENTS`] segment start values. The
//! reachable loads are the two ends of the path; a target outside gives
//! [`Error::Infeasible`] (never an extrapolation).

use crate::real::{clamp, Real};
use crate::set::N_PARAMS;
use crate::surface::{dot, Surface};
use crate::Error;

/// The most segments per side of the path.
pub const MAX_SEGMENTS: usize = 12;

/// One direction (raising or lowering Y2) of the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Side<T> {
    /// Segment start points (coded).
    pub(crate) x: [[T; N_PARAMS]; MAX_SEGMENTS],
    /// Segment directions (coded per unit `u`).
    pub(crate) e: [[T; N_PARAMS]; MAX_SEGMENTS],
    /// Segment lengths in `u`.
    pub(crate) len: [T; MAX_SEGMENTS],
    /// `f` at the segment start.
    pub(crate) f: [T; MAX_SEGMENTS],
    /// `df/du` at the segment start.
    pub(crate) p: [T; MAX_SEGMENTS],
    /// `d²f/du² / 2` on the segment.
    pub(crate) g: [T; MAX_SEGMENTS],
    /// Number of segments in use.
    pub(crate) n: usize,
    /// `f` at the path's end.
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

fn norm<T: Real>(a: &[T; N_PARAMS]) -> T {
    dot(a, a).sqrt()
}

/// `s ∇Y2(x)` with the components that would leave the box removed.
fn projected_ascent<T: Real>(y: &Surface<T>, x: &[T; N_PARAMS], s: T) -> [T; N_PARAMS] {
    let mut e = y.gradient(x);
    for (ei, xi) in e.iter_mut().zip(x.iter()) {
        *ei = s * *ei;
        if (*xi >= T::ONE && *ei > T::ZERO) || (*xi <= -T::ONE && *ei < T::ZERO) {
            *ei = T::ZERO;
        }
    }
    e
}

impl<T: Real> Side<T> {
    fn empty() -> Self {
        let zero4 = [T::ZERO; N_PARAMS];
        Side {
            x: [zero4; MAX_SEGMENTS],
            e: [zero4; MAX_SEGMENTS],
            len: [T::ZERO; MAX_SEGMENTS],
            f: [T::ZERO; MAX_SEGMENTS],
            p: [T::ZERO; MAX_SEGMENTS],
            g: [T::ZERO; MAX_SEGMENTS],
            n: 0,
            f_end: T::ZERO,
        }
    }
}

/// Builds one side into `side` (written in place: the firmware's stack is
/// small and a side is over a kilobyte).
fn side_into<T: Real>(
    y: &Surface<T>,
    x0: &[T; N_PARAMS],
    s: T,
    side: &mut Side<T>,
) -> Result<(), Error> {
    let one = T::ONE;
    let two = one + one;
    let rho = T::of(0.25);
    *side = Side::empty();
    let y0 = y.eval(x0);
    let mut x = *x0;
    let mut e = projected_ascent(y, &x, s);
    let p0 = s * dot(&y.gradient(&x), &e);
    if !(p0 > T::ZERO && p0.finite()) {
        return Err(Error::InvalidModel(
            "the gradient of Y2 vanishes at the inverse anchor",
        ));
    }
    // Below this rate the path has reached a constrained extremum.
    let p_stop = p0 * T::of(1e-6);
    for k in 0..MAX_SEGMENTS {
        let p = s * dot(&y.gradient(&x), &e);
        if !p.finite() || p <= p_stop {
            break;
        }
        let g = s * y.curvature(&e);
        // Where each coordinate meets its face, and the first of them.
        let mut bp = [T::INFINITY; N_PARAMS];
        for ((b, ei), xi) in bp.iter_mut().zip(e.iter()).zip(x.iter()) {
            if *ei > T::ZERO {
                *b = ((one - *xi) / *ei).max_of(T::ZERO);
            } else if *ei < T::ZERO {
                *b = ((-one - *xi) / *ei).max_of(T::ZERO);
            }
        }
        let l_face = bp.iter().fold(T::INFINITY, |a, b| a.min_of(*b));
        // Where the rate p + 2 g u falls to rho p.
        let l_cut = if g < T::ZERO {
            (rho - one) * p / (two * g)
        } else {
            T::INFINITY
        };
        let at_face = l_face <= l_cut;
        let len = if at_face { l_face } else { l_cut };
        if !(len.finite() && len >= T::ZERO) {
            return Err(Error::NonFinite("inverse path segment"));
        }
        let f = s * (y.eval(&x) - y0);
        let slots = (
            side.x.get_mut(k),
            side.e.get_mut(k),
            side.len.get_mut(k),
            side.f.get_mut(k),
            side.p.get_mut(k),
            side.g.get_mut(k),
        );
        if let (Some(xs), Some(es), Some(ls), Some(fs), Some(ps), Some(gs)) = slots {
            (*xs, *es, *ls, *fs, *ps, *gs) = (x, e, len, f, p, g);
        }
        side.n = k + 1;
        // Advance; snap the coordinates that reached a face onto it.
        let mut next = x;
        for ((ni, ei), b) in next.iter_mut().zip(e.iter()).zip(bp.iter()) {
            *ni = if *b <= len {
                if *ei > T::ZERO {
                    one
                } else {
                    -one
                }
            } else {
                clamp(*ni + len * *ei, -one, one)
            };
        }
        x = next;
        let pg = projected_ascent(y, &x, s);
        let mut masked = e;
        for (mi, xi) in masked.iter_mut().zip(x.iter()) {
            if (*xi >= one && *mi > T::ZERO) || (*xi <= -one && *mi < T::ZERO) {
                *mi = T::ZERO;
            }
        }
        let keep = at_face && {
            let (nm, ng) = (norm(&masked), norm(&pg));
            let d = s * dot(&y.gradient(&x), &masked);
            nm > T::ZERO && d > rho * nm * ng
        };
        e = if keep { masked } else { pg };
    }
    side.f_end = s * (y.eval(&x) - y0);
    if !side.f_end.finite() {
        return Err(Error::NonFinite("inverse path end"));
    }
    Ok(())
}

impl<T: Real> Inverse<T> {
    /// An inverse with no path (to be filled by [`Inverse::compile_into`]).
    pub(crate) fn empty() -> Self {
        Self {
            x0: [T::ZERO; N_PARAMS],
            y0: T::ZERO,
            up: Side::empty(),
            down: Side::empty(),
        }
    }

    /// Builds both sides of the path for surface `y` and `anchor` (coded,
    /// inside the box) into `self`, in `T` (no `f64` arithmetic on the
    /// target).
    pub(crate) fn compile_into(
        &mut self,
        y: &Surface<T>,
        anchor: &[f64; N_PARAMS],
    ) -> Result<(), Error> {
        for (x, a) in self.x0.iter_mut().zip(anchor.iter()) {
            *x = T::of(*a);
        }
        self.y0 = y.eval(&self.x0);
        side_into(y, &self.x0, T::ONE, &mut self.up)?;
        side_into(y, &self.x0, -T::ONE, &mut self.down)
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
        let zero4 = [T::ZERO; N_PARAMS];
        let pick = |a: &[T; MAX_SEGMENTS]| a.get(k).copied().unwrap_or(T::ZERO);
        let (len, f, p, g) = (pick(&side.len), pick(&side.f), pick(&side.p), pick(&side.g));
        let xk = side.x.get(k).copied().unwrap_or(self.x0);
        let ek = side.e.get(k).copied().unwrap_or(zero4);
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
        let mut x = [T::ZERO; N_PARAMS];
        for ((x, a), e) in x.iter_mut().zip(xk.iter()).zip(ek.iter()) {
            *x = clamp(*a + u * *e, -T::ONE, T::ONE);
        }
        x
    }
}
