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

#[cfg(test)]
use super::bond_lanes::BondOut;
use super::bond_lanes::{at, put, BondSink, Ends, Lane, BLOCK};
use super::error::{non_negative, positive, DemError};
use super::vec3::{self, V3};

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

/// Advances `bonds` by one step (the equations are in the module docs) and
/// hands each bond's output to `sink`, in bond order; returns the number of
/// bonds that broke in this step (their `broke_now` is set). This is the
/// default kinematics; [`BondKinematics::LammpsTotal`] has its own pass
/// (`bond_bpm::update_bonds_total`).
///
/// **Layout.** Bonds go in blocks of [`BLOCK`]. A block first copies its
/// bonds' state and its end spheres' positions, velocities and spins into
/// small per-component arrays (structure of arrays, reused from block to
/// block); three straight, branch-free loops over all lanes (geometry,
/// frame rotation, increments and output; the compiler vectorises them)
/// then run the whole update, a fourth applies the failure rule, and a last
/// loop writes the new state back, leaving broken bonds untouched, and
/// emits the outputs. Every bond performs exactly the same floating-point
/// operations in the same order as the bond-by-bond reference
/// (`reference_update` in the tests), so the results are bitwise the same;
/// only the work of broken bonds (and of the padding lanes of the last
/// block) is done and thrown away.
pub(crate) fn update_bonds<S: BondSink + ?Sized>(
    bonds: &mut [Bond],
    sink: &mut S,
    law: &BondLaw,
    p: Ends<'_>,
    dt: f64,
) -> usize {
    let mut scratch = Scratch::new();
    let mut broke = 0;
    for (b, blk) in bonds.chunks_mut(BLOCK).enumerate() {
        broke += if law.damping_ratio > 0.0 {
            update_block::<true, S>(blk, b * BLOCK, sink, law, p, dt, &mut scratch)
        } else {
            update_block::<false, S>(blk, b * BLOCK, sink, law, p, dt, &mut scratch)
        };
    }
    broke
}

/// The per-lane arrays of one block, reused across blocks (lanes past the
/// end of a short last block keep earlier, finite values).
struct Scratch {
    dx: [Lane; 3],
    vi: [Lane; 3],
    vj: [Lane; 3],
    wi: [Lane; 3],
    wj: [Lane; 3],
    np: [Lane; 3],
    ft0: [Lane; 3],
    mt0: [Lane; 3],
    fn0: Lane,
    mn0: Lane,
    frac: Lane,
    ks: Lane,
    mi: Lane,
    mj: Lane,
    ii: Lane,
    ij: Lane,
    n_o: [Lane; 3],
    ft1: [Lane; 3],
    mt1: [Lane; 3],
    fn1: Lane,
    mn1: Lane,
    ftn: Lane,
    mtn: Lane,
    of: [Lane; 3],
    oti: [Lane; 3],
    otj: [Lane; 3],
    fail: [bool; BLOCK],
    dist_l: Lane,
    c_l: Lane,
    inv_tilt_l: Lane,
    h_l: [Lane; 3],
    s_twist_l: Lane,
}

impl Scratch {
    fn new() -> Self {
        const Z: [Lane; 3] = [[0.0; BLOCK]; 3];
        const O: Lane = [1.0; BLOCK];
        Scratch {
            // unit centre offset and masses in unused lanes: no 0/0
            dx: [O; 3],
            vi: Z,
            vj: Z,
            wi: Z,
            wj: Z,
            np: Z,
            ft0: Z,
            mt0: Z,
            fn0: [0.0; BLOCK],
            mn0: [0.0; BLOCK],
            frac: [0.5; BLOCK],
            ks: O,
            mi: O,
            mj: O,
            ii: O,
            ij: O,
            n_o: Z,
            ft1: Z,
            mt1: Z,
            fn1: [0.0; BLOCK],
            mn1: [0.0; BLOCK],
            ftn: [0.0; BLOCK],
            mtn: [0.0; BLOCK],
            of: Z,
            oti: Z,
            otj: Z,
            fail: [false; BLOCK],
            dist_l: O,
            c_l: [0.0; BLOCK],
            inv_tilt_l: O,
            h_l: Z,
            s_twist_l: O,
        }
    }
}

/// One block of [`update_bonds`] (at most [`BLOCK`] bonds); `DAMP` selects
/// the optional viscous bond damping.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn update_block<const DAMP: bool, S: BondSink + ?Sized>(
    blk: &mut [Bond],
    first: usize,
    sink: &mut S,
    law: &BondLaw,
    p: Ends<'_>,
    dt: f64,
    sc: &mut Scratch,
) -> usize {
    let Scratch {
        dx,
        vi,
        vj,
        wi,
        wj,
        np,
        ft0,
        mt0,
        fn0,
        mn0,
        frac,
        ks,
        mi,
        mj,
        ii,
        ij,
        n_o,
        ft1,
        mt1,
        fn1,
        mn1,
        ftn,
        mtn,
        of,
        oti,
        otj,
        fail,
        dist_l,
        c_l,
        inv_tilt_l,
        h_l,
        s_twist_l,
    } = sc;
    // 1. gather
    for (k, b) in blk.iter().enumerate() {
        let (i, j) = (b.i as usize, b.j as usize);
        let d = vec3::sub(p.pos[j], p.pos[i]);
        put(dx, k, d);
        put(vi, k, p.vel[i]);
        put(vj, k, p.vel[j]);
        put(wi, k, p.omega[i]);
        put(wj, k, p.omega[j]);
        put(np, k, b.n_prev);
        put(ft0, k, b.f_t);
        put(mt0, k, b.m_t);
        fn0[k] = b.f_n;
        mn0[k] = b.m_n;
        frac[k] = b.frac_i;
        ks[k] = b.stiffness_scale;
        if DAMP {
            (mi[k], mj[k]) = (p.mass[i], p.mass[j]);
            (ii[k], ij[k]) = (p.inertia[i], p.inertia[j]);
        }
    }
    // 2. the update, all lanes, no branches, in three loops (fewer live
    // values per loop, so fewer register spills)
    // 2a. centre distance, unit normal i -> j, the tilt rotation n_prev ->
    // n and the twist about n by the mean spin (omega_i + omega_j)/2 . n dt
    for k in 0..BLOCK {
        let d = at(dx, k);
        let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let inv_d = 1.0 / dist;
        let n = [d[0] * inv_d, d[1] * inv_d, d[2] * inv_d];
        let n_prev = at(np, k);
        let c = n_prev[0] * n[0] + n_prev[1] * n[1] + n_prev[2] * n[2];
        let ws = vec3::add(at(wi, k), at(wj, k));
        let spin = 0.5 * (ws[0] * n[0] + ws[1] * n[1] + ws[2] * n[2]) * dt;
        let half = 0.5 * spin;
        let h = [n[0] * half, n[1] * half, n[2] * half];
        put(n_o, k, n);
        dist_l[k] = dist;
        c_l[k] = c;
        inv_tilt_l[k] = 1.0 / (1.0 + c).max(1e-12);
        put(h_l, k, h);
        s_twist_l[k] = 2.0 / (1.0 + (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]));
    }
    // 2b. turn the stored shear force and bending moment with the bond and
    // remove their round-off normal components
    for k in 0..BLOCK {
        let n = at(n_o, k);
        let tilt = vec3::Rotation::from_parts(vec3::cross(at(np, k), n), c_l[k], inv_tilt_l[k]);
        let twist = vec3::Cayley::from_parts(at(h_l, k), s_twist_l[k]);
        let ft = twist.apply(tilt.apply(at(ft0, k)));
        let mt = twist.apply(tilt.apply(at(mt0, k)));
        put(ft0, k, vec3::sub(ft, vec3::scale(n, vec3::dot(ft, n))));
        put(mt0, k, vec3::sub(mt, vec3::scale(n, vec3::dot(mt, n))));
    }
    // 2c. relative motion of the contact point, increments, output
    for k in 0..BLOCK {
        let n = at(n_o, k);
        let (wiv, wjv) = (at(wi, k), at(wj, k));
        let (ft, mt) = (at(ft0, k), at(mt0, k));
        let dist = dist_l[k];
        let li = dist * frac[k];
        let lj = dist - li;
        let vci = vec3::add(at(vi, k), vec3::cross(wiv, vec3::scale(n, li)));
        let vcj = vec3::add(at(vj, k), vec3::cross(wjv, vec3::scale(n, -lj)));
        let v = vec3::sub(vcj, vci);
        let v_n = vec3::dot(v, n);
        let v_t = vec3::sub(v, vec3::scale(n, v_n));
        let w = vec3::sub(wjv, wiv);
        let w_n = vec3::dot(w, n);
        let w_t = vec3::sub(w, vec3::scale(n, w_n));
        // increments
        let s = ks[k];
        let f_n = fn0[k] - law.k_n * s * v_n * dt;
        let f_t = vec3::sub(ft, vec3::scale(v_t, law.k_t * s * dt));
        let m_n = mn0[k] - law.k_twist * s * w_n * dt;
        let m_t = vec3::sub(mt, vec3::scale(w_t, law.k_bend * s * dt));
        fn1[k] = f_n;
        mn1[k] = m_n;
        put(ft1, k, f_t);
        put(mt1, k, m_t);
        ftn[k] = vec3::norm(f_t);
        mtn[k] = vec3::norm(m_t);
        // output (used only if the bond holds)
        let mut f = vec3::add(vec3::scale(n, f_n), f_t);
        let mut m = vec3::add(vec3::scale(n, m_n), m_t);
        if DAMP {
            let z2 = 2.0 * law.damping_ratio;
            let m_star = mi[k] * mj[k] / (mi[k] + mj[k]);
            let i_star = ii[k] * ij[k] / (ii[k] + ij[k]);
            let gn = z2 * (law.k_n * s * m_star).sqrt();
            let gt = z2 * (law.k_t * s * m_star).sqrt();
            let gtw = z2 * (law.k_twist * s * i_star).sqrt();
            let gb = z2 * (law.k_bend * s * i_star).sqrt();
            f = vec3::sub(f, vec3::add(vec3::scale(n, gn * v_n), vec3::scale(v_t, gt)));
            m = vec3::sub(
                m,
                vec3::add(vec3::scale(n, gtw * w_n), vec3::scale(w_t, gb)),
            );
        }
        // torques: on j, M + (-l_j n) x F; on i, -M + (l_i n) x (-F)
        let nxf = vec3::cross(n, f);
        put(of, k, f);
        put(otj, k, vec3::sub(m, vec3::scale(nxf, lj)));
        put(
            oti,
            k,
            vec3::sub(vec3::scale(m, -1.0), vec3::scale(nxf, li)),
        );
    }
    // 3. the failure rule (the same expressions as `BondLaw::fails`)
    let inv = &law.inv;
    match law.criterion {
        BreakCriterion::Separate => {
            for (k, b) in blk.iter().enumerate() {
                let s = b.strength_scale;
                let sigma = -fn1[k] * inv[0] + mtn[k] * inv[1];
                let tau = ftn[k] * inv[0] + mn1[k].abs() * inv[2];
                fail[k] = sigma > law.sigma_c * s || tau > law.tau_c * s;
            }
        }
        BreakCriterion::Summed => {
            for (k, b) in blk.iter().enumerate() {
                let ratio =
                    -fn1[k] * inv[3] + ftn[k] * inv[4] + mtn[k] * inv[5] + mn1[k].abs() * inv[6];
                fail[k] = ratio >= b.strength_scale;
            }
        }
        BreakCriterion::SummedPeerDeck => {
            for (k, b) in blk.iter().enumerate() {
                let ratio =
                    -fn1[k] * inv[3] + ftn[k] * inv[4] + mtn[k] * inv[6] + mn1[k].abs() * inv[5];
                fail[k] = ratio >= b.strength_scale;
            }
        }
    }
    // 3b. EDEM's separation rule (never true for an infinite distance)
    for (k, b) in blk.iter().enumerate() {
        fail[k] |= dist_l[k] > f64::from(b.break_distance);
    }
    // 4. write back (broken bonds keep their state) and emit
    let mut broke = 0;
    for (k, b) in blk.iter_mut().enumerate() {
        b.broke_now = false;
        if !b.intact {
            sink.dead(first + k);
            continue;
        }
        b.n_prev = at(n_o, k);
        b.f_n = fn1[k];
        b.f_t = at(ft1, k);
        b.m_n = mn1[k];
        b.m_t = at(mt1, k);
        if fail[k] {
            b.intact = false;
            b.broke_now = true;
            broke += 1;
            sink.dead(first + k);
            continue;
        }
        sink.live(
            first + k,
            b.i as usize,
            b.j as usize,
            at(of, k),
            at(oti, k),
            at(otj, k),
        );
    }
    broke
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::particles::Particles;

    /// The bond-by-bond form of the update (each bond computes its own
    /// geometry): the reference the blocks must match bit for bit. Returns
    /// the output, `None` when the bond is or becomes broken.
    fn reference_update(b: &mut Bond, law: &BondLaw, p: &Particles, dt: f64) -> Option<BondOut> {
        b.broke_now = false;
        if !b.intact {
            return None;
        }
        let (i, j) = (b.i as usize, b.j as usize);
        let d = vec3::sub(p.pos[j], p.pos[i]);
        let dist = vec3::norm(d);
        let n = vec3::scale(d, 1.0 / dist);
        let li = dist * b.frac_i;
        let lj = dist - li;
        let (wi, wj) = (p.omega[i], p.omega[j]);
        let tilt = vec3::Rotation::between(b.n_prev, n);
        let twist = vec3::Cayley::about(n, 0.5 * vec3::dot(vec3::add(wi, wj), n) * dt);
        let ft = twist.apply(tilt.apply(b.f_t));
        let mt = twist.apply(tilt.apply(b.m_t));
        let ft = vec3::sub(ft, vec3::scale(n, vec3::dot(ft, n)));
        let mt = vec3::sub(mt, vec3::scale(n, vec3::dot(mt, n)));
        b.n_prev = n;
        let vci = vec3::add(p.vel[i], vec3::cross(wi, vec3::scale(n, li)));
        let vcj = vec3::add(p.vel[j], vec3::cross(wj, vec3::scale(n, -lj)));
        let v = vec3::sub(vcj, vci);
        let v_n = vec3::dot(v, n);
        let v_t = vec3::sub(v, vec3::scale(n, v_n));
        let w = vec3::sub(wj, wi);
        let w_n = vec3::dot(w, n);
        let w_t = vec3::sub(w, vec3::scale(n, w_n));
        let s = b.stiffness_scale;
        b.f_n -= law.k_n * s * v_n * dt;
        b.f_t = vec3::sub(ft, vec3::scale(v_t, law.k_t * s * dt));
        b.m_n -= law.k_twist * s * w_n * dt;
        b.m_t = vec3::sub(mt, vec3::scale(w_t, law.k_bend * s * dt));
        if law.fails(b) || dist > f64::from(b.break_distance) {
            b.intact = false;
            b.broke_now = true;
            return None;
        }
        let mut f = vec3::add(vec3::scale(n, b.f_n), b.f_t);
        let mut m = vec3::add(vec3::scale(n, b.m_n), b.m_t);
        if law.damping_ratio > 0.0 {
            let z2 = 2.0 * law.damping_ratio;
            let m_star = p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]);
            let i_star = p.inertia[i] * p.inertia[j] / (p.inertia[i] + p.inertia[j]);
            let gn = z2 * (law.k_n * s * m_star).sqrt();
            let gt = z2 * (law.k_t * s * m_star).sqrt();
            let gtw = z2 * (law.k_twist * s * i_star).sqrt();
            let gb = z2 * (law.k_bend * s * i_star).sqrt();
            f = vec3::sub(f, vec3::add(vec3::scale(n, gn * v_n), vec3::scale(v_t, gt)));
            m = vec3::sub(
                m,
                vec3::add(vec3::scale(n, gtw * w_n), vec3::scale(w_t, gb)),
            );
        }
        let nxf = vec3::cross(n, f);
        Some(BondOut {
            f_j: f,
            t_j: vec3::sub(m, vec3::scale(nxf, lj)),
            t_i: vec3::sub(vec3::scale(m, -1.0), vec3::scale(nxf, li)),
            live: true,
        })
    }

    /// The hot loop streams the bonds: the LAMMPS kinematics' state lives
    /// in its side table (`bond_bpm::BpmState`), not in every bond (216
    /// bytes with it, measured 8 % slower at R = 0.5).
    #[test]
    fn a_bond_stays_within_two_cache_lines() {
        assert!(
            std::mem::size_of::<Bond>() <= 128,
            "{}",
            std::mem::size_of::<Bond>()
        );
    }

    fn bits(v: V3) -> [u64; 3] {
        v.map(f64::to_bits)
    }

    #[test]
    fn block_update_matches_the_bond_by_bond_reference_bitwise() {
        // a small deterministic generator (no dependency)
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut u = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut p = Particles::default();
        for _ in 0..30 {
            p.push(
                [1e-3 * u(), 1e-3 * u(), 1e-3 * u()],
                2e-4 * (1.0 + 0.2 * u()),
                1500.0,
            )
            .unwrap();
        }
        for k in 0..p.len() {
            // fast enough that each step's increments are comparable to the
            // stored loads, so that any change in their rounding shows
            p.vel[k] = [u(), u(), u()];
            p.omega[k] = [500.0 * u(), 500.0 * u(), 500.0 * u()];
        }
        // 37 bonds: full blocks and a partial one; some already broken,
        // some weak enough to break now
        let mut bonds = Vec::new();
        for k in 0..37u32 {
            let (i, j) = (k % 30, (k * 7 + 3) % 30);
            let (i, j) = if i == j { (i, (j + 1) % 30) } else { (i, j) };
            let d = vec3::sub(p.pos[j as usize], p.pos[i as usize]);
            let n = vec3::scale(d, 1.0 / vec3::norm(d));
            let n_prev = vec3::add(n, [0.05 * u(), 0.05 * u(), 0.05 * u()]);
            let mut b = Bond::with_radii(
                i,
                j,
                vec3::scale(n_prev, 1.0 / vec3::norm(n_prev)),
                p.radius[i as usize],
                p.radius[j as usize],
            );
            b.f_n = 0.5 * u();
            b.f_t = [0.1 * u(), 0.1 * u(), 0.1 * u()];
            b.m_n = 1e-5 * u();
            b.m_t = [1e-5 * u(), 1e-5 * u(), 1e-5 * u()];
            b.stiffness_scale = 1.0 + 0.3 * u();
            b.strength_scale = if k % 5 == 0 { 1e-3 } else { 1.0 + 0.3 * u() };
            b.intact = k % 11 != 4;
            // the separation rule: some bonds already beyond their limit,
            // some just inside it
            if k % 7 == 2 {
                b.break_distance = (0.999 * vec3::norm(d)) as f32;
            } else if k % 7 == 5 {
                b.break_distance = (1.001 * vec3::norm(d)) as f32;
            }
            bonds.push(b);
        }
        let mut broke_any = 0;
        for criterion in [
            BreakCriterion::Separate,
            BreakCriterion::Summed,
            BreakCriterion::SummedPeerDeck,
        ] {
            for damping_ratio in [0.0, 0.3] {
                let law = BondLaw::new(&BondParams {
                    criterion,
                    damping_ratio,
                    ..BondParams::default()
                });
                let dt = 1e-5;
                let mut a = bonds.clone();
                let mut out = vec![BondOut::default(); a.len()];
                let broke = update_bonds(&mut a, &mut out[..], &law, Ends::of(&p), dt);
                let mut r = bonds.clone();
                let mut broke_ref = 0;
                for (k, b) in r.iter_mut().enumerate() {
                    let o = reference_update(b, &law, &p, dt);
                    broke_ref += b.broke_now as usize;
                    let x = &a[k];
                    assert_eq!((x.intact, x.broke_now), (b.intact, b.broke_now), "bond {k}");
                    assert_eq!(x.f_n.to_bits(), b.f_n.to_bits(), "bond {k}");
                    assert_eq!(x.m_n.to_bits(), b.m_n.to_bits(), "bond {k}");
                    assert_eq!(bits(x.f_t), bits(b.f_t), "bond {k}");
                    assert_eq!(bits(x.m_t), bits(b.m_t), "bond {k}");
                    assert_eq!(bits(x.n_prev), bits(b.n_prev), "bond {k}");
                    assert_eq!(out[k].live, o.is_some(), "bond {k}");
                    if let Some(o) = o {
                        assert_eq!(bits(out[k].f_j), bits(o.f_j), "bond {k}");
                        assert_eq!(bits(out[k].t_i), bits(o.t_i), "bond {k}");
                        assert_eq!(bits(out[k].t_j), bits(o.t_j), "bond {k}");
                    }
                }
                assert_eq!(broke, broke_ref);
                broke_any += broke;
            }
        }
        assert!(broke_any > 0, "the test must exercise breakage");
    }
}
