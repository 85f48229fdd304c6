//! The spheres, stored as a structure of arrays (one `Vec` per field).
//!
//! Solid spheres: mass `m = rho 4/3 pi R^3`, moment of inertia
//! `I = 2/5 m R^2`.

use super::error::{positive, DemError};
use super::vec3::{self, V3};

/// All spheres of a simulation (SI units).
#[derive(Debug, Clone, Default)]
pub struct Particles {
    /// Centre positions (m).
    pub pos: Vec<V3>,
    /// Velocities (m/s).
    pub vel: Vec<V3>,
    /// Angular velocities (rad/s).
    pub omega: Vec<V3>,
    /// Force of the current step (N).
    pub force: Vec<V3>,
    /// Torque of the current step (N m).
    pub torque: Vec<V3>,
    /// Radii (m).
    pub radius: Vec<f64>,
    /// Masses (kg).
    pub mass: Vec<f64>,
    /// Moments of inertia (kg m^2).
    pub inertia: Vec<f64>,
    /// Broken-bond count per sphere (for output).
    pub broken_bonds: Vec<u32>,
}

impl Particles {
    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// The smallest sphere radius (m); infinite when there are no spheres.
    pub fn min_radius(&self) -> f64 {
        self.radius.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Vertical extent of the spheres, `(min z - R, max z + R)` (m): where
    /// plates of normal z touch them.
    pub fn z_extent(&self) -> (f64, f64) {
        self.pos
            .iter()
            .zip(&self.radius)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (x, r)| {
                (lo.min(x[2] - r), hi.max(x[2] + r))
            })
    }
    /// Adds a sphere at rest.
    pub fn push(&mut self, pos: V3, radius: f64, density: f64) -> Result<(), DemError> {
        positive("sphere radius", radius)?;
        positive("particle density", density)?;
        let m = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        self.pos.push(pos);
        self.vel.push(vec3::ZERO);
        self.omega.push(vec3::ZERO);
        self.force.push(vec3::ZERO);
        self.torque.push(vec3::ZERO);
        self.radius.push(radius);
        self.mass.push(m);
        self.inertia.push(0.4 * m * radius * radius);
        self.broken_bonds.push(0);
        Ok(())
    }
    /// Translational plus rotational kinetic energy (J).
    pub fn kinetic_energy(&self) -> f64 {
        let mut e = 0.0;
        for k in 0..self.len() {
            e += 0.5 * self.mass[k] * vec3::norm2(self.vel[k])
                + 0.5 * self.inertia[k] * vec3::norm2(self.omega[k]);
        }
        e
    }
    /// Total linear momentum (kg m/s).
    pub fn momentum(&self) -> V3 {
        let mut p = vec3::ZERO;
        for k in 0..self.len() {
            vec3::axpy(&mut p, self.mass[k], self.vel[k]);
        }
        p
    }
    /// Total angular momentum about the origin (kg m^2/s).
    pub fn angular_momentum(&self) -> V3 {
        let mut l = vec3::ZERO;
        for k in 0..self.len() {
            let lin = vec3::cross(self.pos[k], vec3::scale(self.vel[k], self.mass[k]));
            l = vec3::add(
                l,
                vec3::add(lin, vec3::scale(self.omega[k], self.inertia[k])),
            );
        }
        l
    }
    /// Sets every density to `density` (kg/m^3), recomputing mass and inertia.
    pub fn set_density(&mut self, density: f64) -> Result<(), DemError> {
        positive("particle density", density)?;
        for k in 0..self.len() {
            let r = self.radius[k];
            let m = density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
            self.mass[k] = m;
            self.inertia[k] = 0.4 * m * r * r;
        }
        Ok(())
    }
}
