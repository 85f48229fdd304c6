//! Linear cohesion between touching spheres (hook for the discrepancy
//! workflow's `cohesion` effect, `fertibond::effects`).
//!
//! EDEM's "Linear Cohesion" model (EDEM 2.x theory reference; the
//! JKR-derived simplification used for moist bulk solids): an attractive
//! normal force proportional to the Hertz contact area,
//!
//! `F_coh = k_coh * pi * a^2`, with `a^2 = R* delta`,
//!
//! where `k_coh` is the cohesion energy density (J/m^3), `R*` the effective
//! radius and `delta` the overlap. It is subtracted from the Hertz normal
//! force of sphere-sphere contacts only (not the plates). Its potential
//! `k_coh pi R* delta^2 / 2` is not part of the engine's energy account, so
//! with cohesion on, that account's "dissipated" term absorbs it. Off
//! (`k_coh = 0`) by default.

/// The attractive normal force (N, >= 0) for a cohesion energy density
/// `k_coh` (J/m^3), effective radius `r_star` (m) and overlap `delta` (m).
#[inline]
pub fn linear_cohesion_force(k_coh: f64, r_star: f64, delta: f64) -> f64 {
    k_coh * std::f64::consts::PI * r_star * delta.max(0.0)
}
