//! Spreader guidance: the impact speed at which a pellet striking a steel
//! vane reaches its crushing load, by Hertz impact theory, and the disc speed
//! that keeps impacts below it.
//!
//! Hertz (Johnson, *Contact Mechanics*, 1985, §4.2 and §11.4): for a sphere
//! of effective radius `R*` and mass `m*` striking a half-space,
//!
//! ```text
//! F = (4/3) E* √R* δ^{3/2}                     (elastic contact force)
//! ½ m* v² = (8/15) E* √R* δ_max^{5/2}          (all kinetic energy stored)
//! 1/E* = (1 - ν_p²)/E_p + (1 - ν_s²)/E_s
//! ```
//!
//! Setting the peak force equal to the crushing load `F_c` and eliminating
//! `δ_max` gives
//!
//! ```text
//! v_c = K F_c^{5/6},   K = √(16 E* √R* / (15 m*)) · (3 / (4 E* √R*))^{5/6}
//! ```
//!
//! Assumptions of this first-order estimate: the pellet (Table 1: d = 6 mm,
//! L = 10 mm, ρ = 1000.32 kg/m³, E = 260 MPa, ν = 0.30) is treated as a
//! sphere of radius `R* = d/2` (the curvature across its diameter, which is
//! what meets the vane in an edge or end-on impact) carrying the cylinder's
//! whole mass `m* = ρ π d² L / 4`; the vane is flat (`R_s = ∞`) and
//! infinitely massive; steel has `E_s = 2 G (1 + ν) = 205.4 GPa` from
//! `G = 79 GPa`, `ν = 0.3` (p. 51); impact is normal and elastic up to
//! crushing; the pellet's moisture-dependent crushing load is the measured
//! maximum load of the uniaxial test.
//!
//! Kinematics: the pellet drops onto the spinning disc at the vane entry
//! radius `r` with negligible velocity in the disc plane, so the vane, moving
//! at `ω r`, strikes it at relative speed `ω r`. The safety factor `S` is
//! applied to the impact speed: `ω_max = v_c / (S r)`, and
//! `n_max = 60 ω_max / (2π)` rpm.

use crate::real::Real;
use crate::set::{PelletProperties, VaneMaterial};
use crate::Error;

/// The compiled constant `K` of `v_c = K F^{5/6}` (SI units), computed in
/// the predictor's float type `T` (every intermediate of a physical pellet is
/// well inside `f32`'s range; a set that overflows is rejected).
pub(crate) fn speed_constant<T: Real>(p: &PelletProperties, v: &VaneMaterial) -> Result<T, Error> {
    let one = T::ONE;
    let c = |x: f64| T::of(x);
    let (nu_p, nu_s) = (c(p.poisson_ratio), c(v.poisson_ratio));
    let es = c(2.0) * c(v.shear_modulus_pa) * (one + nu_s);
    let inv = (one - nu_p * nu_p) / c(p.youngs_modulus_pa) + (one - nu_s * nu_s) / es;
    let e_star = one / inv;
    let d = c(p.diameter_m);
    let r = d / c(2.0);
    let m = c(p.density_kg_per_m3) * c(core::f64::consts::PI) * d * d * c(p.length_m) / c(4.0);
    let a = e_star * r.sqrt();
    let q = c(3.0) / (c(4.0) * a);
    // q^(5/6) = q^(1/2) q^(1/3): sqrt and cbrt are far smaller than pow.
    let k = (c(16.0) * a / (c(15.0) * m)).sqrt() * q.sqrt() * q.cbrt();
    if !(k.finite() && k > T::ZERO) {
        return Err(Error::InvalidModel(
            "Hertz speed constant is not a positive finite number",
        ));
    }
    Ok(k)
}

/// `v_c = K F^{5/6}`, m/s, for a crushing load `f_n` in N (0 if `f_n <= 0`).
#[inline]
pub(crate) fn impact_speed<T: Real>(k: T, f_n: T) -> T {
    if f_n > T::ZERO {
        // F^(5/6) = √F · ∛F (no overflow, and cheaper than powf).
        k * f_n.sqrt() * f_n.cbrt()
    } else {
        T::ZERO
    }
}
