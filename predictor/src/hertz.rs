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

/// The compiled constant `K` of `v_c = K F^{5/6}` (SI units).
pub(crate) fn speed_constant(p: &PelletProperties, v: &VaneMaterial) -> Result<f64, Error> {
    let es = v.youngs_modulus_pa();
    let inv = (1.0 - p.poisson_ratio * p.poisson_ratio) / p.youngs_modulus_pa
        + (1.0 - v.poisson_ratio * v.poisson_ratio) / es;
    let e_star = 1.0 / inv;
    let r = 0.5 * p.diameter_m;
    let m = p.density_kg_per_m3 * core::f64::consts::PI * p.diameter_m * p.diameter_m * p.length_m
        / 4.0;
    let a = e_star * libm::sqrt(r);
    let k = libm::sqrt(16.0 * a / (15.0 * m)) * libm::pow(3.0 / (4.0 * a), 5.0 / 6.0);
    if !(k.is_finite() && k > 0.0) {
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
        k * f_n.powf(T::of(5.0 / 6.0))
    } else {
        T::ZERO
    }
}
