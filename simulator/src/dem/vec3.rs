//! Small fixed-size vector helpers on `[f64; 3]` (SI units throughout).

/// A 3-vector.
pub type V3 = [f64; 3];

/// The zero vector.
pub const ZERO: V3 = [0.0; 3];

#[inline(always)]
pub(crate) fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline(always)]
pub(crate) fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline(always)]
pub(crate) fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline(always)]
pub(crate) fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline(always)]
pub(crate) fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline(always)]
pub(crate) fn norm2(a: V3) -> f64 {
    dot(a, a)
}
#[inline(always)]
pub(crate) fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
#[inline(always)]
pub(crate) fn axpy(y: &mut V3, s: f64, x: V3) {
    y[0] += s * x[0];
    y[1] += s * x[1];
    y[2] += s * x[2];
}
#[inline(always)]
pub(crate) fn is_finite(a: V3) -> bool {
    a[0].is_finite() && a[1].is_finite() && a[2].is_finite()
}

/// The smallest rotation taking unit vector `from` onto unit vector `to`
/// (Rodrigues' formula in its branch-free form
/// `v' = c v + a x v + a (a.v) / (1 + c)` with `a = from x to`,
/// `c = from.to`); exact for any angle below pi.
#[derive(Clone, Copy)]
pub(crate) struct Rotation {
    a: V3,
    c: f64,
    inv: f64,
}

impl Rotation {
    /// The reference constructor (the bond update stages these parts per
    /// block and uses [`Rotation::from_parts`]).
    #[cfg(test)]
    pub fn between(from: V3, to: V3) -> Self {
        let c = dot(from, to);
        Rotation {
            a: cross(from, to),
            c,
            inv: 1.0 / (1.0 + c).max(1e-12),
        }
    }
    /// From precomputed `a = from x to`, `c = from.to` and
    /// `inv = 1 / max(1 + c, 1e-12)`.
    #[inline(always)]
    pub fn from_parts(a: V3, c: f64, inv: f64) -> Self {
        Rotation { a, c, inv }
    }
    #[inline(always)]
    pub fn apply(&self, v: V3) -> V3 {
        let k = dot(self.a, v) * self.inv;
        let axv = cross(self.a, v);
        [
            self.c * v[0] + axv[0] + self.a[0] * k,
            self.c * v[1] + axv[1] + self.a[1] * k,
            self.c * v[2] + axv[2] + self.a[2] * k,
        ]
    }
}

/// Rotation about the unit axis `n` by the angle `theta` (rad) with the
/// Cayley (Crank-Nicolson) map: it preserves |v| exactly and matches the
/// exact rotation to third order in `theta`.
#[derive(Clone, Copy)]
pub(crate) struct Cayley {
    h: V3,
    s: f64,
}

impl Cayley {
    /// The reference constructor (the bond update stages these parts per
    /// block and uses [`Cayley::from_parts`]).
    #[cfg(test)]
    pub fn about(n: V3, theta: f64) -> Self {
        let h = scale(n, 0.5 * theta);
        Cayley {
            h,
            s: 2.0 / (1.0 + norm2(h)),
        }
    }
    /// From precomputed `h = n theta/2` and `s = 2 / (1 + |h|^2)`.
    #[inline(always)]
    pub fn from_parts(h: V3, s: f64) -> Self {
        Cayley { h, s }
    }
    #[inline(always)]
    pub fn apply(&self, v: V3) -> V3 {
        let w = add(v, cross(self.h, v));
        add(v, scale(cross(self.h, w), self.s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn staged_rotations_match_the_reference_constructors_bitwise() {
        let from = [0.6, 0.0, 0.8];
        let to = [0.0, 0.6, 0.8];
        let v = [1.25, -0.5, 0.125];
        let c = dot(from, to);
        let r = Rotation::from_parts(cross(from, to), c, 1.0 / (1.0 + c).max(1e-12));
        let r0 = Rotation::between(from, to);
        assert_eq!(r.apply(v).map(f64::to_bits), r0.apply(v).map(f64::to_bits));
        let h = scale(to, 0.5 * 0.3);
        let q = Cayley::from_parts(h, 2.0 / (1.0 + norm2(h)));
        let q0 = Cayley::about(to, 0.3);
        assert_eq!(q.apply(v).map(f64::to_bits), q0.apply(v).map(f64::to_bits));
    }
}
