//! Time-step selection.
//!
//! - Rayleigh time (the usual DEM estimate, e.g. the EDEM manual):
//!   `T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766)`, for the smallest
//!   sphere.
//! - Bond time: the shortest period scale of a single bond acting on the
//!   lightest sphere, `T_B = min( sqrt(m / k_n), sqrt(I_p / (k_t R^2)),
//!   sqrt(I_p / k_bend), sqrt(I_p / k_twist) )`, with `k_n = S_n A`,
//!   `k_t = S_t A`, `k_bend = S_n I`, `k_twist = S_t J` and `I_p = 2/5 m R^2`
//!   (the shear spring acting at lever arm R drives rotation hardest).
//! - The step is a user fraction of `T_c = min(T_R, T_B)`; the paper uses
//!   10 %. A step above [`MAX_FRACTION`] of `T_c` is refused. The LAMMPS
//!   peer measured, for its R = 0.5 mm pellet (`T_c` = 5.75 us by this
//!   formula), stability at 2 us (0.35 T_c) and blow-up at 3 us (0.52 T_c).

use super::bond::BondLaw;
use super::error::DemError;
use super::material::Material;

/// The largest allowed fraction of the critical time.
pub const MAX_FRACTION: f64 = 0.3;

/// Rayleigh time (s) of a sphere of radius `r` (m) of `material`, using the
/// given particle density (kg/m^3).
pub fn rayleigh_time(r: f64, density: f64, material: &Material) -> f64 {
    let g = material.shear_modulus_pa();
    std::f64::consts::PI * r * (density / g).sqrt() / (0.1631 * material.poisson_ratio + 0.8766)
}

/// Bond time (s) for the lightest sphere `(r, m)`.
pub fn bond_time(r: f64, m: f64, law: &BondLaw) -> f64 {
    let ip = 0.4 * m * r * r;
    (m / law.k_n)
        .sqrt()
        .min((ip / (law.k_t * r * r)).sqrt())
        .min((ip / law.k_bend).sqrt())
        .min((ip / law.k_twist).sqrt())
}

/// The critical time and what limits it.
pub fn critical_time(rayleigh: f64, bond: Option<f64>) -> (f64, &'static str) {
    match bond {
        Some(b) if b < rayleigh => (b, "bond stiffness"),
        _ => (rayleigh, "Rayleigh time"),
    }
}

/// Checks a step against the critical time.
pub fn check(dt: f64, critical: f64, limited_by: &'static str) -> Result<(), DemError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(DemError::invalid(
            "time.timestep_s",
            dt,
            "must be finite and > 0",
        ));
    }
    if dt > MAX_FRACTION * critical {
        return Err(DemError::TimestepTooLarge {
            dt_s: dt,
            critical_s: critical,
            max_fraction: MAX_FRACTION,
            max_s: MAX_FRACTION * critical,
            limited_by,
        });
    }
    Ok(())
}
