//! The parallel bond of EDEM's "Hertz-Mindlin with Bonding" (Ke et al. 2026,
//! Eq. 6-8) in the form of Potyondy & Cundall (2004).
//!
//! A bond of radius `R_B` joins spheres i and j from its formation on. Its
//! cross-section has area `A = pi R_B^2`, polar moment `J = pi R_B^4 / 2` and
//! second moment `I = J / 2 = pi R_B^4 / 4` (Eq. 7). With the per-area
//! stiffnesses `S_n` (factor A of the paper, N/m^3) and `S_t` (factor B), the
//! stored force and moment grow incrementally each step from the relative
//! motion at the bond (Eq. 6, corrected as in P&C 2004 and the EDEM manual):
//!
//! - `dF_n = -S_n A v_n dt` (normal force on j, along `n`),
//! - `dF_t = -S_t A v_t dt` (shear force on j),
//! - `dM_n = -S_t J omega_n dt` (twisting moment on j; the paper prints
//!   `S_n J`),
//! - `dM_t = -S_n I omega_t dt` (bending moment on j; the paper prints
//!   `S_t J/2`),
//!
//! where `v = v_j + omega_j x (-l_j n) - v_i - omega_i x (l_i n)` is the
//! relative velocity of the bond's contact point (`l_i = l_j` = half the
//! centre distance for equal spheres), `omega = omega_j - omega_i`, and the
//! subscripts n and t are the components along and across the unit normal
//! `n` from i to j. The velocities are the half-step (leapfrog) velocities
//! of the Verlet step, so `v dt` is exactly the displacement increment.
//!
//! **Frame rotation.** Before each increment the stored shear force and
//! bending moment are turned with the bond: first by the smallest rotation
//! that takes the previous normal onto the current one, then about the
//! current normal by the mean spin `(omega_i + omega_j)/2 . n dt`. Without
//! this a rigidly rotating bonded pair would develop spurious forces.
//!
//! **Failure** (P&C 2004, Eq. 8 corrected): with `F_n^T` the tensile normal
//! force (positive in tension),
//!
//! - `sigma = F_n^T / A + |M_t| R_B / I`,
//! - `tau = |F_t| / A + |M_n| R_B / J`;
//!
//! [`BreakCriterion::Separate`] (EDEM / P&C) breaks the bond when
//! `sigma > C` or `tau > D`. [`BreakCriterion::Summed`] is LAMMPS's
//! `bpm/rotational` rule `F_n^T/(C A) + |F_t|/(D A) + |M_t|/(C I/R_B) +
//! |M_n|/(D J/R_B) >= 1`, for comparison with the peer.
//! [`BreakCriterion::SummedPeerDeck`] is the same sum with the two torque
//! limits as the peer deck `../shared/peers/lammps/in.pellet` actually sets
//! them: its `bond_coeff` line passes `C I/R_B` then `D J/R_B` into the
//! slots that `bpm/rotational` reads as the twist limit `Tct` then the
//! bending limit `Tcb` (LAMMPS `BondBPMRotational::coeff`), so the deck
//! breaks on `|M_t|/(D J/R_B) + |M_n|/(C I/R_B)`. For R_B = 0.3 mm that
//! makes its bending limit 2.78 times lower (1.53e-4 instead of 4.24e-4
//! N m) and its twist limit 2.78 times higher. The peer preset uses this
//! rule because it must model what the deck computes (see
//! `VALIDATION.md`).
//!
//! A broken bond carries no load; its spheres then interact by contact only.
//!
//! **Kinematics.** [`BondKinematics::Incremental`] (default) is the law
//! above. [`BondKinematics::LammpsTotal`] replaces it by LAMMPS
//! `bpm/rotational`'s total-deformation law ([`super::bond_bpm`]) for the
//! peer preset: on the peer's R = 0.5 mm structure the incremental law
//! carries a 1.7 % higher load at 1 mm and does not collapse where the
//! peer does; the total law matches the peer's curve to 3e-7 up to the
//! first break and its peak to 0.01 % (VALIDATION.md).
//!
//! **Optional damping** (`damping_ratio` zeta, off by default: EDEM bonds
//! are undamped) adds viscous forces `-gamma v` that are not stored, with
//! `gamma = 2 zeta sqrt(k m*)` for the normal and shear springs and
//! `2 zeta sqrt(k I*)` for twist and bending (`m*`, `I*` reduced mass and
//! moment of inertia).
//!
//! **Modifiers.** Each bond carries a stiffness and a strength scale
//! (default 1); moisture softening, weakening or pre-damage set them without
//! touching the time loop.

use serde::{Deserialize, Serialize};

use super::bond_lanes::LaneBond;
#[cfg(test)]
use super::bond_lanes::{BondOut, Ends};
use super::error::{non_negative, positive, DemError};
use super::vec3::{self, V3};

mod block;

pub(crate) use block::update_bonds;

/// The largest bond damping ratio accepted (critical damping; the `rate`
/// effect spans 0 to 1).
pub const MAX_DAMPING_RATIO: f64 = 1.0;

/// Which failure rule a bond uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BreakCriterion {
    /// EDEM / Potyondy-Cundall: `sigma > C` or `tau > D` (default).
    #[default]
    Separate,
    /// LAMMPS bpm/rotational: the four ratios summed, `>= 1`.
    Summed,
    /// The summed rule with the torque limits swapped as the peer deck
    /// `in.pellet` passes them: bending limit `D J/R_B`, twist limit
    /// `C I/R_B`.
    SummedPeerDeck,
}

/// How a bond measures its deformation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BondKinematics {
    /// Potyondy & Cundall's incremental law of this module (default).
    #[default]
    Incremental,
    /// LAMMPS `bpm/rotational`'s total-deformation law with orientation
    /// quaternions ([`super::bond_bpm`]); used by the LAMMPS peer preset.
    LammpsTotal,
}

impl BondKinematics {
    /// Whether this is the default (for `skip_serializing_if`, so that
    /// default configurations serialise as before).
    pub fn is_default(&self) -> bool {
        *self == BondKinematics::Incremental
    }
}

/// The bonding parameters of the paper (factors A-E) and options. A
/// `[bond]` table may set any subset of the keys; the rest keep their
/// defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BondParams {
    /// Normal stiffness per unit area S_n, factor A (N/m^3) (default: 3.36e10).
    pub normal_stiffness_n_per_m3: f64,
    /// Shear stiffness per unit area S_t, factor B (N/m^3) (default: 2.24e10).
    pub shear_stiffness_n_per_m3: f64,
    /// Critical normal stress C (Pa) (default: 2.0e7).
    pub critical_normal_stress_pa: f64,
    /// Critical shear stress D (Pa) (default: 3.6e6).
    pub critical_shear_stress_pa: f64,
    /// Bond radius R_B, factor E (mm, as the paper prints it) (default: 0.30).
    pub bond_radius_mm: f64,
    /// Failure rule (default: separate).
    #[serde(default)]
    pub criterion: BreakCriterion,
    /// Viscous bond damping ratio zeta (-) in [0, 1] (default: 0, undamped
    /// as EDEM).
    #[serde(default)]
    pub damping_ratio: f64,
    /// Deformation measure (default: incremental; `lammps_total` for the
    /// peer preset, which takes no damping). Not written when default.
    #[serde(default, skip_serializing_if = "BondKinematics::is_default")]
    pub kinematics: BondKinematics,
    /// EDEM's separation rule: a bond also breaks when its spheres' centres
    /// lie farther apart than the sum of their contact radii
    /// (`pellet.bond_distance_factor` times the sum of the physical radii),
    /// as in the paper's section 2.3.1 ("or the distance between particles
    /// exceeds the set contact radius") (default: false). Not written when
    /// default.
    #[serde(default, skip_serializing_if = "is_false")]
    pub break_beyond_contact_radius: bool,
    /// EDEM Bonding V2's bonded disk scale (-): when set, the bond radius is
    /// this times the smaller sphere's radius and `bond_radius_mm` is not
    /// used (default: none, the absolute radius `bond_radius_mm`, EDEM's
    /// legacy "bonded disk radius"). Not written when unset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bonded_disk_scale: Option<f64>,
}

fn is_false(b: &bool) -> bool {
    !*b
}

impl Default for BondParams {
    /// The Box-Behnken centre point of the paper.
    fn default() -> Self {
        BondParams {
            normal_stiffness_n_per_m3: 3.36e10,
            shear_stiffness_n_per_m3: 2.24e10,
            critical_normal_stress_pa: 2.0e7,
            critical_shear_stress_pa: 3.6e6,
            bond_radius_mm: 0.30,
            criterion: BreakCriterion::Separate,
            damping_ratio: 0.0,
            kinematics: BondKinematics::Incremental,
            break_beyond_contact_radius: false,
            bonded_disk_scale: None,
        }
    }
}

impl BondParams {
    /// Checks ranges (keys as in the config's `[bond]` table).
    pub fn validate(&self) -> Result<(), DemError> {
        positive(
            "bond.normal_stiffness_n_per_m3",
            self.normal_stiffness_n_per_m3,
        )?;
        positive(
            "bond.shear_stiffness_n_per_m3",
            self.shear_stiffness_n_per_m3,
        )?;
        positive(
            "bond.critical_normal_stress_pa",
            self.critical_normal_stress_pa,
        )?;
        positive(
            "bond.critical_shear_stress_pa",
            self.critical_shear_stress_pa,
        )?;
        positive("bond.bond_radius_mm", self.bond_radius_mm)?;
        non_negative("bond.damping_ratio", self.damping_ratio)?;
        if self.damping_ratio > MAX_DAMPING_RATIO {
            return Err(DemError::invalid(
                "bond.damping_ratio",
                self.damping_ratio,
                "must lie in [0, 1]: the time step is derived for undamped springs, and a sphere's summed bond damping above critical makes the explicit step unstable",
            ));
        }
        if let Some(scale) = self.bonded_disk_scale {
            if !(scale.is_finite() && scale > 0.0 && scale <= 1.0) {
                return Err(DemError::invalid(
                    "bond.bonded_disk_scale",
                    scale,
                    "must lie in (0, 1]: the bond radius is this times the smaller sphere's radius",
                ));
            }
        }
        if self.kinematics == BondKinematics::LammpsTotal && self.break_beyond_contact_radius {
            return Err(DemError::invalid(
                "bond.break_beyond_contact_radius",
                "true",
                "is not implemented with bond.kinematics = lammps_total",
            ));
        }
        if self.kinematics == BondKinematics::LammpsTotal && self.damping_ratio > 0.0 {
            return Err(DemError::invalid(
                "bond.damping_ratio",
                self.damping_ratio,
                "must be 0 with bond.kinematics = lammps_total (its damping is not implemented)",
            ));
        }
        Ok(())
    }
    /// Bond radius R_B (m) of the absolute radius `bond_radius_mm`; see
    /// [`BondParams::bond_radius_for`] for the radius a run uses.
    pub fn bond_radius_m(&self) -> f64 {
        self.bond_radius_mm * 1e-3
    }

    /// The bond radius R_B (m) between spheres whose smaller radius is
    /// `min_sphere_radius_m`: `bonded_disk_scale` times it when the scale
    /// is set, else `bond_radius_mm`.
    pub fn bond_radius_for(&self, min_sphere_radius_m: f64) -> f64 {
        match self.bonded_disk_scale {
            Some(scale) => scale * min_sphere_radius_m,
            None => self.bond_radius_m(),
        }
    }
}

/// Constants derived from [`BondParams`] once per run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondLaw {
    /// Bond radius (m).
    pub radius: f64,
    /// Area A (m^2).
    pub area: f64,
    /// Second moment I (m^4).
    pub i_moment: f64,
    /// Polar moment J (m^4).
    pub j_moment: f64,
    /// Axial stiffness S_n A (N/m).
    pub k_n: f64,
    /// Shear stiffness S_t A (N/m).
    pub k_t: f64,
    /// Twisting stiffness S_t J (N m/rad).
    pub k_twist: f64,
    /// Bending stiffness S_n I (N m/rad).
    pub k_bend: f64,
    /// C (Pa).
    pub sigma_c: f64,
    /// D (Pa).
    pub tau_c: f64,
    /// Failure rule.
    pub criterion: BreakCriterion,
    /// Damping ratio zeta (-).
    pub damping_ratio: f64,
    /// Deformation measure.
    pub kinematics: BondKinematics,
    /// Precomputed `1/A`, `R_B/I`, `R_B/J` and the four summed-rule
    /// reciprocals `1/(C A)`, `1/(D A)`, `R_B/(C I)`, `R_B/(D J)`.
    inv: [f64; 7],
}

impl BondLaw {
    /// Derives the constants for the absolute bond radius `bond_radius_mm`.
    pub fn new(p: &BondParams) -> Self {
        Self::with_radius(p, p.bond_radius_m())
    }

    /// Derives the constants for bond radius `r` (m) (see
    /// [`BondParams::bond_radius_for`]).
    pub fn with_radius(p: &BondParams, r: f64) -> Self {
        let area = std::f64::consts::PI * r * r;
        let j_moment = 0.5 * std::f64::consts::PI * r.powi(4);
        let i_moment = 0.5 * j_moment;
        BondLaw {
            radius: r,
            area,
            i_moment,
            j_moment,
            k_n: p.normal_stiffness_n_per_m3 * area,
            k_t: p.shear_stiffness_n_per_m3 * area,
            k_twist: p.shear_stiffness_n_per_m3 * j_moment,
            k_bend: p.normal_stiffness_n_per_m3 * i_moment,
            sigma_c: p.critical_normal_stress_pa,
            tau_c: p.critical_shear_stress_pa,
            criterion: p.criterion,
            damping_ratio: p.damping_ratio,
            kinematics: p.kinematics,
            inv: [
                1.0 / area,
                r / i_moment,
                r / j_moment,
                1.0 / (p.critical_normal_stress_pa * area),
                1.0 / (p.critical_shear_stress_pa * area),
                r / (p.critical_normal_stress_pa * i_moment),
                r / (p.critical_shear_stress_pa * j_moment),
            ],
        }
    }

    /// Normal (tension + bending) and shear (shear + twist) peak stresses
    /// of a bond state (Pa).
    pub fn stresses(&self, b: &Bond) -> (f64, f64) {
        let sigma = -b.f_n * self.inv[0] + vec3::norm(b.m_t) * self.inv[1];
        let tau = vec3::norm(b.f_t) * self.inv[0] + b.m_n.abs() * self.inv[2];
        (sigma, tau)
    }

    /// What broke bond `b` (its state as it was when it broke: a broken bond
    /// keeps that state): the largest of the failure rule's four terms
    /// against its limit when the stress rule is met, else the separation
    /// rule.
    pub fn failure_mode(&self, b: &Bond) -> FailureMode {
        if !self.fails(b) {
            return FailureMode::Separation;
        }
        let s = b.strength_scale;
        let terms = [
            (
                FailureMode::Tension,
                -b.f_n * self.inv[0] / (self.sigma_c * s),
            ),
            (
                FailureMode::Bending,
                vec3::norm(b.m_t) * self.inv[1] / (self.sigma_c * s),
            ),
            (
                FailureMode::Shear,
                vec3::norm(b.f_t) * self.inv[0] / (self.tau_c * s),
            ),
            (
                FailureMode::Twist,
                b.m_n.abs() * self.inv[2] / (self.tau_c * s),
            ),
        ];
        terms
            .iter()
            .fold(
                (FailureMode::Separation, f64::NEG_INFINITY),
                |best, &(m, r)| {
                    if r > best.1 {
                        (m, r)
                    } else {
                        best
                    }
                },
            )
            .0
    }

    /// Whether a bond state meets the failure rule (strengths scaled by the
    /// bond's `strength_scale`).
    #[inline(always)]
    pub fn fails(&self, b: &Bond) -> bool {
        let s = b.strength_scale;
        match self.criterion {
            BreakCriterion::Separate => {
                let (sigma, tau) = self.stresses(b);
                sigma > self.sigma_c * s || tau > self.tau_c * s
            }
            BreakCriterion::Summed => {
                let ratio = -b.f_n * self.inv[3]
                    + vec3::norm(b.f_t) * self.inv[4]
                    + vec3::norm(b.m_t) * self.inv[5]
                    + b.m_n.abs() * self.inv[6];
                ratio >= s
            }
            BreakCriterion::SummedPeerDeck => {
                let ratio = -b.f_n * self.inv[3]
                    + vec3::norm(b.f_t) * self.inv[4]
                    + vec3::norm(b.m_t) * self.inv[6]
                    + b.m_n.abs() * self.inv[5];
                ratio >= s
            }
        }
    }
}

/// What broke a bond: the largest of the four terms of the failure rule,
/// each against its limit, or EDEM's separation rule when no stress term
/// reached it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureMode {
    /// Axial tension `F_n^T / A` against C.
    Tension,
    /// Bending `|M_t| R_B / I` against C.
    Bending,
    /// Shear `|F_t| / A` against D.
    Shear,
    /// Twisting `|M_n| R_B / J` against D.
    Twist,
    /// The centre distance passed the contact radii
    /// ([`BondParams::break_beyond_contact_radius`]).
    Separation,
}

/// Broken bonds counted by [`FailureMode`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct FailureCounts {
    /// Broken by axial tension.
    pub tension: usize,
    /// Broken by bending.
    pub bending: usize,
    /// Broken by shear.
    pub shear: usize,
    /// Broken by twisting.
    pub twist: usize,
    /// Broken by the separation rule.
    pub separation: usize,
}

impl FailureCounts {
    /// The broken bonds of `bonds` by mode.
    pub fn of(bonds: &[Bond], law: &BondLaw) -> Self {
        let mut c = FailureCounts::default();
        for b in bonds.iter().filter(|b| !b.intact) {
            match law.failure_mode(b) {
                FailureMode::Tension => c.tension += 1,
                FailureMode::Bending => c.bending += 1,
                FailureMode::Shear => c.shear += 1,
                FailureMode::Twist => c.twist += 1,
                FailureMode::Separation => c.separation += 1,
            }
        }
        c
    }

    /// `self - earlier`, mode by mode (the bonds broken since `earlier`).
    pub fn since(self, earlier: FailureCounts) -> Self {
        FailureCounts {
            tension: self.tension.saturating_sub(earlier.tension),
            bending: self.bending.saturating_sub(earlier.bending),
            shear: self.shear.saturating_sub(earlier.shear),
            twist: self.twist.saturating_sub(earlier.twist),
            separation: self.separation.saturating_sub(earlier.separation),
        }
    }
}

/// One bond: its end spheres, its stored (elastic) force and moment on
/// sphere j, and its per-step output.
#[derive(Debug, Clone, Copy)]
pub struct Bond {
    /// First sphere.
    pub i: u32,
    /// Second sphere.
    pub j: u32,
    /// Stored normal force on j along n (N); negative in tension.
    pub f_n: f64,
    /// Stored shear force on j (N).
    pub f_t: V3,
    /// Stored twisting moment on j about n (N m).
    pub m_n: f64,
    /// Stored bending moment on j (N m).
    pub m_t: V3,
    /// Whether the bond still holds.
    pub intact: bool,
    /// Stiffness modifier (-), default 1.
    pub stiffness_scale: f64,
    /// Strength modifier (-), default 1.
    pub strength_scale: f64,
    pub(crate) n_prev: V3,
    /// `R_i / (R_i + R_j)`: the contact point's share of the centre distance.
    pub(crate) frac_i: f64,
    /// Whether the bond broke in the last step (set by [`update_bonds`]).
    pub(crate) broke_now: bool,
    /// Centre distance beyond which the bond breaks (m) (EDEM's separation
    /// rule, [`BondParams::break_beyond_contact_radius`]); infinite when the
    /// rule is off. Single precision (6e-8 relative, 0.06 um on a 1 mm
    /// bond) so that a bond stays within two cache lines.
    pub break_distance: f32,
}

impl Bond {
    /// A stress-free bond between equal spheres `i` and `j` whose current
    /// normal is `n` (see [`Bond::with_radii`] for unequal ones).
    pub fn new(i: u32, j: u32, n: V3) -> Self {
        Self::with_radii(i, j, n, 1.0, 1.0)
    }

    /// A stress-free bond between spheres of radii `r_i`, `r_j`.
    pub fn with_radii(i: u32, j: u32, n: V3, r_i: f64, r_j: f64) -> Self {
        Bond {
            i,
            j,
            f_n: 0.0,
            f_t: vec3::ZERO,
            m_n: 0.0,
            m_t: vec3::ZERO,
            intact: true,
            stiffness_scale: 1.0,
            strength_scale: 1.0,
            n_prev: n,
            frac_i: r_i / (r_i + r_j),
            broke_now: false,
            break_distance: f32::INFINITY,
        }
    }

    /// Elastic energy stored in the bond (J).
    pub fn energy(&self, law: &BondLaw) -> f64 {
        if !self.intact {
            return 0.0;
        }
        let s = self.stiffness_scale;
        0.5 * (self.f_n * self.f_n / (law.k_n * s)
            + vec3::norm2(self.f_t) / (law.k_t * s)
            + self.m_n * self.m_n / (law.k_twist * s)
            + vec3::norm2(self.m_t) / (law.k_bend * s))
    }
}

impl LaneBond for Bond {
    #[inline(always)]
    fn ends(&self) -> (usize, usize) {
        (self.i as usize, self.j as usize)
    }
    #[inline(always)]
    fn intact(&self) -> bool {
        self.intact
    }
    #[inline(always)]
    fn break_now(&mut self) {
        self.intact = false;
        self.broke_now = true;
    }
}

/// The bitwise tests' comparison of two bond states.
#[cfg(test)]
impl Bond {
    /// Asserts that `self` and `other` (bond `k` of the test) hold the
    /// same flags and the same bits of every stored value.
    pub(crate) fn assert_same_bits(&self, other: &Bond, k: usize) {
        let bits = |v: V3| v.map(f64::to_bits);
        let (x, b) = (self, other);
        assert_eq!((x.intact, x.broke_now), (b.intact, b.broke_now), "bond {k}");
        assert_eq!(x.f_n.to_bits(), b.f_n.to_bits(), "bond {k}");
        assert_eq!(x.m_n.to_bits(), b.m_n.to_bits(), "bond {k}");
        assert_eq!(bits(x.f_t), bits(b.f_t), "bond {k}");
        assert_eq!(bits(x.m_t), bits(b.m_t), "bond {k}");
        assert_eq!(bits(x.n_prev), bits(b.n_prev), "bond {k}");
    }
}

#[cfg(test)]
mod tests;
