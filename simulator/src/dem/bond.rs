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

use super::error::{non_negative, positive, DemError};
use super::vec3::{self, V3};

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

/// The bonding parameters of the paper (factors A-E) and options.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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
    /// Viscous bond damping ratio zeta (-) (default: 0, undamped as EDEM).
    #[serde(default)]
    pub damping_ratio: f64,
    /// Deformation measure (default: incremental; `lammps_total` for the
    /// peer preset, which takes no damping). Not written when default.
    #[serde(default, skip_serializing_if = "BondKinematics::is_default")]
    pub kinematics: BondKinematics,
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
        if self.kinematics == BondKinematics::LammpsTotal && self.damping_ratio > 0.0 {
            return Err(DemError::invalid(
                "bond.damping_ratio",
                self.damping_ratio,
                "must be 0 with bond.kinematics = lammps_total (its damping is not implemented)",
            ));
        }
        Ok(())
    }
    /// Bond radius R_B (m).
    pub fn bond_radius_m(&self) -> f64 {
        self.bond_radius_mm * 1e-3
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
    /// Derives the constants.
    pub fn new(p: &BondParams) -> Self {
        let r = p.bond_radius_m();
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

    /// Whether a bond state meets the failure rule (strengths scaled by the
    /// bond's `strength_scale`).
    #[inline]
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
    pub(crate) out_f_j: V3,
    pub(crate) out_t_i: V3,
    pub(crate) out_t_j: V3,
    pub(crate) broke_now: bool,
    /// [`BondKinematics::LammpsTotal`] only: reference vector `x_i - x_j`
    /// (m), the two spheres' orientations, and whether they are set.
    pub(crate) bpm_r0: V3,
    pub(crate) bpm_q_i: [f64; 4],
    pub(crate) bpm_q_j: [f64; 4],
    pub(crate) bpm_set: bool,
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
            out_f_j: vec3::ZERO,
            out_t_i: vec3::ZERO,
            out_t_j: vec3::ZERO,
            broke_now: false,
            bpm_r0: vec3::ZERO,
            bpm_q_i: super::bond_bpm::IDENTITY,
            bpm_q_j: super::bond_bpm::IDENTITY,
            bpm_set: false,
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

    /// Advances the bond by one step (the particles hold the new positions
    /// and the half-step velocities) and writes its output, given the
    /// block-staged geometry `g` (see [`update_bonds`]).
    #[inline(always)]
    fn update_staged(
        &mut self,
        law: &BondLaw,
        p: &super::particles::Particles,
        dt: f64,
        g: &Staged,
    ) {
        self.broke_now = false;
        if !self.intact {
            return;
        }
        if law.kinematics == BondKinematics::LammpsTotal {
            super::bond_bpm::update(self, law, p, dt);
            return;
        }
        let (i, j) = (self.i as usize, self.j as usize);
        let dist = g.dist;
        let n = g.n;
        let li = dist * self.frac_i;
        let lj = dist - li;
        // frame rotation of the stored shear force and bending moment
        let wi = p.omega[i];
        let wj = p.omega[j];
        let tilt = vec3::Rotation::from_parts(vec3::cross(self.n_prev, n), g.c, g.inv_tilt);
        let twist = vec3::Cayley::from_parts(g.h, g.s_twist);
        let ft = twist.apply(tilt.apply(self.f_t));
        let mt = twist.apply(tilt.apply(self.m_t));
        // remove round-off normal components
        let ft = vec3::sub(ft, vec3::scale(n, vec3::dot(ft, n)));
        let mt = vec3::sub(mt, vec3::scale(n, vec3::dot(mt, n)));
        self.n_prev = n;
        // relative motion
        let vci = vec3::add(p.vel[i], vec3::cross(wi, vec3::scale(n, li)));
        let vcj = vec3::add(p.vel[j], vec3::cross(wj, vec3::scale(n, -lj)));
        let v = vec3::sub(vcj, vci);
        let v_n = vec3::dot(v, n);
        let v_t = vec3::sub(v, vec3::scale(n, v_n));
        let w = vec3::sub(wj, wi);
        let w_n = vec3::dot(w, n);
        let w_t = vec3::sub(w, vec3::scale(n, w_n));
        let s = self.stiffness_scale;
        self.f_n -= law.k_n * s * v_n * dt;
        self.f_t = vec3::sub(ft, vec3::scale(v_t, law.k_t * s * dt));
        self.m_n -= law.k_twist * s * w_n * dt;
        self.m_t = vec3::sub(mt, vec3::scale(w_t, law.k_bend * s * dt));
        if law.fails(self) {
            self.intact = false;
            self.broke_now = true;
            self.out_f_j = vec3::ZERO;
            self.out_t_i = vec3::ZERO;
            self.out_t_j = vec3::ZERO;
            return;
        }
        let mut f = vec3::add(vec3::scale(n, self.f_n), self.f_t);
        let mut m = vec3::add(vec3::scale(n, self.m_n), self.m_t);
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
        // torques: on j, M + (-l_j n) x F; on i, -M + (l_i n) x (-F)
        let nxf = vec3::cross(n, f);
        self.out_f_j = f;
        self.out_t_j = vec3::sub(m, vec3::scale(nxf, lj));
        self.out_t_i = vec3::sub(vec3::scale(m, -1.0), vec3::scale(nxf, li));
    }
}

/// Bonds are updated in blocks of this many.
const BLOCK: usize = 16;

/// Geometry of one bond computed in the staged pass of a block.
#[derive(Clone, Copy, Default)]
struct Staged {
    n: V3,
    dist: f64,
    c: f64,
    inv_tilt: f64,
    h: V3,
    s_twist: f64,
}

/// Advances `bonds` by one step (the equations are in the module docs), in blocks of 16: the end-sphere data of a block is first
/// gathered into small buffers and its divisions and square roots (centre
/// distance, unit normal, the tilt rotation's `1/(1+c)`, the twist's Cayley
/// factor) run in straight loops the compiler vectorises; then each bond
/// finishes its update. Every bond performs exactly the same floating-point
/// operations in the same order as a bond-by-bond update, so the results
/// are bitwise the same.
pub(crate) fn update_bonds(
    bonds: &mut [Bond],
    law: &BondLaw,
    p: &super::particles::Particles,
    dt: f64,
) {
    for blk in bonds.chunks_mut(BLOCK) {
        let mut dx = [[1.0f64; BLOCK]; 3];
        let mut np = [[0.0f64; BLOCK]; 3];
        let mut ws = [[0.0f64; BLOCK]; 3];
        for (k, b) in blk.iter().enumerate() {
            let (i, j) = (b.i as usize, b.j as usize);
            let (pi, pj) = (p.pos[i], p.pos[j]);
            let (wi, wj) = (p.omega[i], p.omega[j]);
            for c in 0..3 {
                dx[c][k] = pj[c] - pi[c];
                np[c][k] = b.n_prev[c];
                ws[c][k] = wi[c] + wj[c];
            }
        }
        let mut out = [Staged::default(); BLOCK];
        let mut dist = [0.0f64; BLOCK];
        let mut inv_d = [0.0f64; BLOCK];
        for k in 0..BLOCK {
            dist[k] = (dx[0][k] * dx[0][k] + dx[1][k] * dx[1][k] + dx[2][k] * dx[2][k]).sqrt();
            inv_d[k] = 1.0 / dist[k];
        }
        let mut n = [[0.0f64; BLOCK]; 3];
        let mut cc = [0.0f64; BLOCK];
        let mut inv_t = [0.0f64; BLOCK];
        let mut hh = [[0.0f64; BLOCK]; 3];
        let mut st = [0.0f64; BLOCK];
        for k in 0..BLOCK {
            let (n0, n1, n2) = (
                dx[0][k] * inv_d[k],
                dx[1][k] * inv_d[k],
                dx[2][k] * inv_d[k],
            );
            n[0][k] = n0;
            n[1][k] = n1;
            n[2][k] = n2;
            let c = np[0][k] * n0 + np[1][k] * n1 + np[2][k] * n2;
            cc[k] = c;
            inv_t[k] = 1.0 / (1.0 + c).max(1e-12);
            let spin = 0.5 * (ws[0][k] * n0 + ws[1][k] * n1 + ws[2][k] * n2) * dt;
            let half = 0.5 * spin;
            let (h0, h1, h2) = (n0 * half, n1 * half, n2 * half);
            hh[0][k] = h0;
            hh[1][k] = h1;
            hh[2][k] = h2;
            st[k] = 2.0 / (1.0 + (h0 * h0 + h1 * h1 + h2 * h2));
        }
        for (k, o) in out.iter_mut().enumerate().take(blk.len()) {
            *o = Staged {
                n: [n[0][k], n[1][k], n[2][k]],
                dist: dist[k],
                c: cc[k],
                inv_tilt: inv_t[k],
                h: [hh[0][k], hh[1][k], hh[2][k]],
                s_twist: st[k],
            };
        }
        for (b, g) in blk.iter_mut().zip(&out) {
            b.update_staged(law, p, dt, g);
        }
    }
}
