//! Hertz-Mindlin contact between a sphere and a plane wall.
//!
//! A wall is the half-space boundary `{x : (x - p) . n_w = 0}` with unit
//! normal `n_w` pointing into the domain; the point `p` moves at the wall's
//! prescribed velocity. A sphere of radius R at `x` with
//! `s = (x - p) . n_w < R` overlaps it by `delta = R - s`. The law is that
//! of [`super::contact_sphere_sphere`] with the wall as body i (infinite
//! mass and radius): `R* = R`, `m* = m`, normal `n = n_w` from the wall to
//! the sphere, `E*`, `G*` from the sphere and wall materials (a rigid wall
//! adds no compliance). The force on the wall is minus the sum of the forces
//! on the spheres; it is recorded every step.

use super::contact_sphere_sphere::{HertzMindlin, LeverArms, RollingModel};
use super::vec3::{self, V3};

/// A moving or fixed plane wall.
#[derive(Debug, Clone)]
pub struct Wall {
    /// A point on the plane (m); moves with `velocity`.
    pub point: V3,
    /// Unit normal pointing into the domain (-).
    pub normal: V3,
    /// Prescribed velocity (m/s).
    pub velocity: V3,
    /// The contact law against the spheres.
    pub law: HertzMindlin,
    /// Force exerted by the spheres on the wall in the last step (N).
    pub force: V3,
    /// Work done by the wall on the spheres so far (J).
    pub work_j: f64,
    pub(crate) slots: Vec<WallSlot>,
}

/// Per-sphere state of a wall contact: tangential history and output.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct WallSlot {
    pub xi: V3,
    pub m_r: V3,
    pub f: V3,
    pub t: V3,
    pub energy: f64,
    /// Whether the sphere touched the wall in the last step; an inactive
    /// slot holds zeros.
    pub active: bool,
}

impl WallSlot {
    /// Whether the slot adds anything this step (active, and not an exact
    /// zero: a sphere that only just touches adds nothing).
    #[inline]
    pub fn contributes(&self) -> bool {
        self.active && !(self.energy == 0.0 && self.f == vec3::ZERO)
    }
}

impl Wall {
    /// A new wall; `normal` is normalised.
    pub fn new(point: V3, normal: V3, velocity: V3, law: HertzMindlin) -> Self {
        let l = vec3::norm(normal);
        Wall {
            point,
            normal: vec3::scale(normal, 1.0 / l),
            velocity,
            law,
            force: vec3::ZERO,
            work_j: 0.0,
            slots: Vec::new(),
        }
    }

    /// Signed distance of `x` from the plane (m), positive inside.
    pub fn distance(&self, x: V3) -> f64 {
        vec3::dot(vec3::sub(x, self.point), self.normal)
    }

    /// The load on the wall along its inward normal, positive when the
    /// spheres push on it (N).
    pub fn load(&self) -> f64 {
        -vec3::dot(self.force, self.normal)
    }

    /// Evaluates the contact of sphere `k`; returns (force, torque) on it.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn contact(
        law: &HertzMindlin,
        point: V3,
        normal: V3,
        wall_vel: V3,
        x: V3,
        v: V3,
        omega: V3,
        r: f64,
        m: f64,
        inertia: f64,
        xi: &mut V3,
        m_r: &mut V3,
        dt: f64,
    ) -> (V3, V3, f64) {
        let s = vec3::dot(vec3::sub(x, point), normal);
        if s >= r {
            *xi = vec3::ZERO;
            *m_r = vec3::ZERO;
            return (vec3::ZERO, vec3::ZERO, 0.0);
        }
        let delta = r - s;
        let l = match law.lever_arms {
            LeverArms::ContactPoint => r - 0.5 * delta,
            LeverArms::Lammps => r,
        };
        // contact point velocity of the sphere relative to the wall
        let vc = vec3::add(v, vec3::cross(omega, vec3::scale(normal, -l)));
        let v_rel = vec3::sub(vc, wall_vel);
        let c = law.evaluate(delta, normal, r, m, v_rel, xi, dt);
        let f = c.force_on_j;
        // the sphere is body j of the law; the wall (i) does not spin
        let (roll, e_roll) = match law.rolling_model {
            RollingModel::Epsd => {
                let (t_wall, e) = law.epsd_torque(&c, r, normal, vec3::scale(omega, -1.0), m_r, dt);
                (vec3::scale(t_wall, -1.0), e)
            }
            RollingModel::EdemCdt => (
                law.rolling_torque(c.normal_force, r, omega, inertia, dt),
                0.0,
            ),
        };
        let t = vec3::add(vec3::scale(vec3::cross(normal, f), -l), roll);
        (f, t, c.elastic_energy + e_roll)
    }
}
