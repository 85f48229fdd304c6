//! Hertz-Mindlin (no slip) contact between two spheres, as in EDEM.
//!
//! With overlap `delta = R_i + R_j - |x_j - x_i| > 0`, unit normal `n` from
//! i to j, effective radius R*, mass m*, moduli E*, G*
//! (see [`super::material`]):
//!
//! - contact radius `a = sqrt(R* delta)`;
//! - Hertz normal force `F_n = 4/3 E* sqrt(R*) delta^(3/2)` (Hertz 1882);
//! - normal stiffness `S_n = 2 E* a`, tangential stiffness
//!   `S_t = 8 G* a` (Mindlin 1949, no-slip);
//! - damping (Tsuji et al. 1992 as used by EDEM):
//!   `beta = ln e / sqrt(ln^2 e + pi^2)`,
//!   `F_n^d = -2 sqrt(5/6) |beta| sqrt(S_n m*) v_n`,
//!   `F_t^d = -2 sqrt(5/6) |beta| sqrt(S_t m*) v_t` (EDEM) or, in the
//!   LAMMPS peer preset, the normal prefactor reused for the tangential
//!   direction (`damping coeff_restitution`, `x_gamma_t = 1`);
//! - all velocities are the half-step velocities of the Verlet step (a
//!   full-step prediction `v + dt/2 F/m` for the damping was tried and made
//!   the peak far more time-step dependent);
//! - tangential force `F_t = -S_t xi + F_t^d`, where the tangential spring
//!   `xi` integrates the tangential relative velocity at the contact point,
//!   `xi += v_t dt`, after being turned onto the current tangent plane
//!   (projected and rescaled to its old length);
//! - Coulomb limit `|F_t| <= mu F_n`: beyond it the force is scaled to the
//!   limit and the spring is reset to match (`xi = -(F_t - F_t^d)/S_t`);
//! - rolling friction, two models ([`RollingModel`]):
//!   - `epsd` (default): the elastic-plastic spring-dashpot model without
//!     dashpot (Ai, Chen, Rotter & Ooi 2011, model C; LIGGGHTS `epsd2`):
//!     a rolling spring `M_r += -k_r omega_r dt` with
//!     `k_r = 2.25 S_n mu_r^2 R*^2`, capped at `|M_r| <= mu_r R* F_n`,
//!     where `omega_r` is the rolling part (across n) of `omega_i -
//!     omega_j`; torque `M_r` on i and `-M_r` on j. Objective and
//!     independent of dt;
//!   - `edem_cdt`: EDEM's constant directional torque (model A),
//!     `tau_i = -mu_r F_n R_i omega_i / |omega_i|`, with its magnitude capped
//!     at `I_i |omega_i| / dt` against chatter. Measured here, it makes the
//!     peak depend on dt: halving dt moved the peak of a small pellet by
//!     3.7 % (5 % -> 2.5 % of the critical time), against 0.25 % with EPSD
//!     or without rolling friction (VALIDATION.md).
//!
//! Signs: `v_n = v_rel . n` is positive when the spheres separate; the
//! returned force is the force on j, the force on i is its negative.

use serde::{Deserialize, Serialize};

use super::vec3::{self, V3};

/// How the tangential damping coefficient is set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum TangentialDamping {
    /// EDEM: `2 sqrt(5/6) |beta| sqrt(S_t m*)` (default).
    #[default]
    Edem,
    /// LAMMPS `damping coeff_restitution`: the normal coefficient reused.
    NormalPrefactor,
}

/// Which rolling-friction law a contact uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum RollingModel {
    /// Elastic-plastic rolling spring (Ai et al. 2011, model C) (default).
    #[default]
    Epsd,
    /// EDEM's constant directional torque (model A), chatter-capped.
    EdemCdt,
}

/// Which lever arms a contact uses for the slip velocity at the contact
/// point and for the torque of the contact force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LeverArms {
    /// The centre-to-contact-point distance `l = R - delta/2` for both, at
    /// a sphere and at a wall (default).
    #[default]
    ContactPoint,
    /// LAMMPS `pair_style granular` / `fix wall/gran/region`
    /// (`GranularModel::calculate_forces`): the slip velocity uses the full
    /// radii, `v_t - (R_i omega_i + R_j omega_j) x n`; the torque arm is
    /// `R - delta/2` between spheres and the full radius `R` at a wall.
    /// Only the LAMMPS peer preset uses it: at the deck's platens the
    /// overlap reaches about 30 % of R (R = 0.3 mm).
    Lammps,
}

impl LeverArms {
    /// Whether this is the default (for `skip_serializing_if`, so that
    /// default configurations serialise as before).
    pub fn is_default(&self) -> bool {
        *self == LeverArms::ContactPoint
    }
}

/// The derived constants of a Hertz-Mindlin contact law for one pair type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzMindlin {
    /// Effective Young's modulus E* (Pa).
    pub e_star: f64,
    /// Effective shear modulus G* (Pa).
    pub g_star: f64,
    /// `2 sqrt(5/6) |beta|` (-), from the restitution coefficient.
    pub damping_factor: f64,
    /// Coulomb friction coefficient (-).
    pub friction: f64,
    /// Rolling friction coefficient (-).
    pub rolling_friction: f64,
    /// Tangential damping rule.
    pub tangential_damping: TangentialDamping,
    /// Rolling friction law.
    pub rolling_model: RollingModel,
    /// Lever arms of the slip velocity and the torque.
    pub lever_arms: LeverArms,
    /// Linear cohesion energy density (J/m^3), 0 = off (see `dem::cohesion`).
    pub cohesion_j_per_m3: f64,
}

/// The result of one contact evaluation.
#[derive(Debug, Clone, Copy, Default)]
pub struct ContactForce {
    /// Force on body j (N).
    pub force_on_j: V3,
    /// Total normal force magnitude, clamped at 0 (N); enters the rolling
    /// friction torque.
    pub normal_force: f64,
    /// Elastic energy stored in the contact (J): `2/5 F_n^el delta` plus
    /// `|S_t xi|^2 / (2 S_t)`.
    pub elastic_energy: f64,
    /// Normal contact stiffness `S_n = 2 E* a` (N/m).
    pub normal_stiffness: f64,
}

impl HertzMindlin {
    /// Builds the law from moduli and interaction coefficients.
    pub fn new(
        e_star: f64,
        g_star: f64,
        coefficients: &super::material::InteractionCoefficients,
        tangential_damping: TangentialDamping,
    ) -> Self {
        HertzMindlin {
            e_star,
            g_star,
            damping_factor: 2.0 * (5.0f64 / 6.0).sqrt() * coefficients.beta().abs(),
            friction: coefficients.friction,
            rolling_friction: coefficients.rolling_friction,
            tangential_damping,
            rolling_model: RollingModel::Epsd,
            lever_arms: LeverArms::ContactPoint,
            cohesion_j_per_m3: 0.0,
        }
    }

    /// Evaluates the contact. `delta` > 0 is the overlap (m), `n` the unit
    /// normal from i to j, `v_rel` the velocity of j's contact point relative
    /// to i's (m/s, the half-step velocity), `xi` the tangential spring (m),
    /// updated in place.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate(
        &self,
        delta: f64,
        n: V3,
        r_star: f64,
        m_star: f64,
        v_rel: V3,
        xi: &mut V3,
        dt: f64,
    ) -> ContactForce {
        let a = (r_star * delta).sqrt();
        let s_n = 2.0 * self.e_star * a;
        let s_t = 8.0 * self.g_star * a;
        let f_el = 2.0 / 3.0 * s_n * delta;
        let v_n = vec3::dot(v_rel, n);
        let v_t = vec3::sub(v_rel, vec3::scale(n, v_n));
        let c_n = self.damping_factor * (s_n * m_star).sqrt();
        let c_t = match self.tangential_damping {
            TangentialDamping::Edem => self.damping_factor * (s_t * m_star).sqrt(),
            TangentialDamping::NormalPrefactor => c_n,
        };
        let f_n = f_el
            - c_n * v_n
            - super::cohesion::linear_cohesion_force(self.cohesion_j_per_m3, r_star, delta);
        // Turn the spring onto the current tangent plane, keeping its length.
        let old = vec3::norm2(*xi);
        if old > 0.0 {
            let p = vec3::sub(*xi, vec3::scale(n, vec3::dot(*xi, n)));
            let new = vec3::norm2(p);
            *xi = if new > 0.0 {
                vec3::scale(p, (old / new).sqrt())
            } else {
                vec3::ZERO
            };
        }
        vec3::axpy(xi, dt, v_t);
        let mut f_t = vec3::sub(vec3::scale(*xi, -s_t), vec3::scale(v_t, c_t));
        let f_n_pos = f_n.max(0.0);
        let lim = self.friction * f_n_pos;
        let ft2 = vec3::norm2(f_t);
        if ft2 > lim * lim {
            let ft = ft2.sqrt();
            f_t = vec3::scale(f_t, lim / ft);
            // spring consistent with the limited force
            *xi = vec3::scale(vec3::add(f_t, vec3::scale(v_t, c_t)), -1.0 / s_t);
        }
        let f_spring = s_t * vec3::norm(*xi);
        ContactForce {
            force_on_j: vec3::add(vec3::scale(n, f_n), f_t),
            normal_force: f_n_pos,
            elastic_energy: 0.4 * f_el * delta + 0.5 * f_spring * f_spring / s_t.max(1e-300),
            normal_stiffness: s_n,
        }
    }

    /// The EPSD rolling torque on body i: advances the rolling spring `m_r`
    /// (N m, in place) with the relative spin `omega_rel = omega_i -
    /// omega_j` and returns the torque on i (on j it is the negative) and
    /// the spring energy.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn epsd_torque(
        &self,
        c: &ContactForce,
        r_star: f64,
        n: V3,
        omega_rel: V3,
        m_r: &mut V3,
        dt: f64,
    ) -> (V3, f64) {
        if self.rolling_friction == 0.0 {
            *m_r = vec3::ZERO;
            return (vec3::ZERO, 0.0);
        }
        let k_r = 2.25
            * c.normal_stiffness
            * self.rolling_friction
            * self.rolling_friction
            * r_star
            * r_star;
        // keep the spring across n, with its length
        let old = vec3::norm2(*m_r);
        if old > 0.0 {
            let p = vec3::sub(*m_r, vec3::scale(n, vec3::dot(*m_r, n)));
            let new = vec3::norm2(p);
            *m_r = if new > 0.0 {
                vec3::scale(p, (old / new).sqrt())
            } else {
                vec3::ZERO
            };
        }
        let w_r = vec3::sub(omega_rel, vec3::scale(n, vec3::dot(omega_rel, n)));
        vec3::axpy(m_r, -k_r * dt, w_r);
        let lim = self.rolling_friction * r_star * c.normal_force;
        let m2 = vec3::norm2(*m_r);
        if m2 > lim * lim {
            *m_r = vec3::scale(*m_r, lim / m2.sqrt());
        }
        let e = if k_r > 0.0 {
            0.5 * vec3::norm2(*m_r) / k_r
        } else {
            0.0
        };
        (*m_r, e)
    }

    /// EDEM's rolling friction torque on a sphere of radius `r` and moment
    /// of inertia `inertia` spinning at `omega` under normal force `f_n`
    /// (N m), capped so that it cannot reverse the spin within `dt`.
    #[inline]
    pub fn rolling_torque(&self, f_n: f64, r: f64, omega: V3, inertia: f64, dt: f64) -> V3 {
        let w = vec3::norm(omega);
        if self.rolling_friction == 0.0 || w < 1e-300 || dt <= 0.0 {
            return vec3::ZERO;
        }
        let t = (self.rolling_friction * f_n * r).min(inertia * w / dt);
        vec3::scale(omega, -t / w)
    }
}

/// One candidate sphere-sphere pair in the neighbour list, with its
/// tangential history and its per-step output.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PairContact {
    pub i: u32,
    pub j: u32,
    /// Index of the bond between i and j, or `u32::MAX`.
    pub bond: u32,
    pub xi: V3,
    pub m_r: V3,
    pub out_f_j: V3,
    pub out_t_i: V3,
    pub out_t_j: V3,
    pub energy: f64,
    pub touching: bool,
}

impl PairContact {
    pub fn new(i: u32, j: u32, bond: u32) -> Self {
        PairContact {
            i,
            j,
            bond,
            xi: vec3::ZERO,
            m_r: vec3::ZERO,
            out_f_j: vec3::ZERO,
            out_t_i: vec3::ZERO,
            out_t_j: vec3::ZERO,
            energy: 0.0,
            touching: false,
        }
    }

    /// Evaluates this pair (writes only its own output fields).
    #[inline]
    pub fn compute(
        &mut self,
        law: &HertzMindlin,
        p: &super::particles::Particles,
        dt: f64,
        skip: bool,
    ) {
        let (i, j) = (self.i as usize, self.j as usize);
        let (ri, rj) = (p.radius[i], p.radius[j]);
        let rs = ri + rj;
        let d = vec3::sub(p.pos[j], p.pos[i]);
        let dist2 = if skip { f64::INFINITY } else { vec3::norm2(d) };
        if dist2 >= rs * rs {
            self.xi = vec3::ZERO;
            self.m_r = vec3::ZERO;
            self.out_f_j = vec3::ZERO;
            self.out_t_i = vec3::ZERO;
            self.out_t_j = vec3::ZERO;
            self.energy = 0.0;
            self.touching = false;
            return;
        }
        let dist = dist2.sqrt();
        let n = vec3::scale(d, 1.0 / dist);
        let delta = rs - dist;
        let li = ri - 0.5 * delta;
        let lj = rj - 0.5 * delta;
        let (vi, vj) = match law.lever_arms {
            LeverArms::ContactPoint => (li, lj),
            LeverArms::Lammps => (ri, rj),
        };
        // contact-point velocities
        let vci = vec3::add(p.vel[i], vec3::cross(p.omega[i], vec3::scale(n, vi)));
        let vcj = vec3::add(p.vel[j], vec3::cross(p.omega[j], vec3::scale(n, -vj)));
        let v_rel = vec3::sub(vcj, vci);
        let r_star = ri * rj / rs;
        let m_star = p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]);
        let c = law.evaluate(delta, n, r_star, m_star, v_rel, &mut self.xi, dt);
        let f = c.force_on_j;
        // torque on i: (li n) x (-f); on j: (-lj n) x f
        let nxf = vec3::cross(n, f);
        let (roll_i, roll_j, e_roll) = match law.rolling_model {
            RollingModel::Epsd => {
                let w_rel = vec3::sub(p.omega[i], p.omega[j]);
                let (t, e) = law.epsd_torque(&c, r_star, n, w_rel, &mut self.m_r, dt);
                (t, vec3::scale(t, -1.0), e)
            }
            RollingModel::EdemCdt => (
                law.rolling_torque(c.normal_force, ri, p.omega[i], p.inertia[i], dt),
                law.rolling_torque(c.normal_force, rj, p.omega[j], p.inertia[j], dt),
                0.0,
            ),
        };
        self.out_t_i = vec3::add(vec3::scale(nxf, -li), roll_i);
        self.out_t_j = vec3::add(vec3::scale(nxf, -lj), roll_j);
        self.out_f_j = f;
        self.energy = c.elastic_energy + e_roll;
        self.touching = true;
    }
}
