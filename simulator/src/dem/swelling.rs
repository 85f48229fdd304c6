//! Swelling after bond formation: the spheres of a bonded pellet take up
//! water and grow, and the bonds that were formed dry hold them together.
//!
//! The pellets are extruded, dried and screened, and only then take up the
//! water of their moisture content (Ke et al. 2026, section 2.1). Ke et
//! al. (section 3.5.1) explain their model's larger error at high moisture
//! by an internal structure that "becomes loose or expands ... leading to
//! structural damage". This stage models that sequence:
//!
//! 1. bonds form in the dry packing (zero force, [`super::bond`]);
//! 2. every sphere radius grows from `R` to `(1 + eps) R` with its mass
//!    unchanged (particle density `rho / (1 + eps)^3`, inertia
//!    `2/5 m R^2` following), linearly over `ramp_steps` in
//!    [`RAMP_CHUNKS`] increments, while the plates stand clear of the
//!    pellet;
//! 3. it then rests for `hold_steps`.
//!
//! A bonded pair whose overlap grows by `2 eps R` feels a Hertz repulsion
//! (EDEM's default: bonded spheres that overlap also feel the contact,
//! `contact.hertz_between_bonded`); the bond resists the separation through
//! its incremental law, `F_n = S_n A dU_n` (Potyondy & Cundall 2004), so
//! the pellet settles in a self-equilibrated state: contacts in
//! compression, bonds in tension. For two spheres of radius `R` whose
//! overlap grows by `2 eps R`, the bond extension `u` solves
//! `S_n A u = 4/3 E* sqrt(R/2) (2 eps R - u)^(3/2)`; with the Box-Behnken
//! centre (`S_n` = 3.36e10 N/m^3, `R_B` = 0.3 mm) and `R` = 0.5 mm at
//! `eps` = 0.1 that is `u` = 0.067 mm and a tension of 0.64 N, 11 % of the
//! bond's tensile strength `C A` = 5.7 N: the swollen pellet starts its
//! test with bonds partly used up, and bonds that would exceed C or D
//! during swelling break before loading. The pellet itself grows by what
//! the network lets it (reported as the height growth), not by an imposed
//! factor. Without Hertz between bonded spheres (the LAMMPS peer preset)
//! the growth has no mechanical effect.
//!
//! **Measured** (campaign pellet: R = 0.5 mm, 10 mm long, Box-Behnken
//! centre, seed 1, `eps` = 0.1): mean bond tension 0.58 N, no bond broken,
//! height +6.7 %, mean `a / R*` of the touching pairs 0.005 -> 0.35, and
//! the peak load *rises*, 108.4 -> 147.5 N (seeds 2, 3: +29 %, +30 %), with
//! the initial stiffness (+52 %): the swollen spheres also press on their
//! unbonded neighbours, and the pre-compressed Hertz network carries more
//! load before the bonds reach C and D. `a / R*` beyond about 0.2 (reached
//! at `eps` = 0.02) is past Hertz's small-strain range.
//!
//! After the stage the plates are moved to touch the swollen pellet, the
//! clock, step count and plate work restart from zero, and the energy
//! reference of the divergence check is re-recorded; broken bonds are kept.
//! Every radius increment is work done on the system from outside, so the
//! energy reference is re-recorded after each one as well.

use serde::Serialize;

use super::error::DemError;
use super::integrator::System;
use super::particles::Particles;
use super::vec3;

/// Radius increments of the ramp.
pub const RAMP_CHUNKS: u64 = 100;
/// Default steps of the radius ramp.
pub const DEFAULT_RAMP_STEPS: u64 = 4000;
/// Default steps of the rest after the ramp.
pub const DEFAULT_HOLD_STEPS: u64 = 2000;

/// Settings of the swelling stage.
#[derive(Debug, Clone, PartialEq)]
pub struct SwellingStage {
    /// Linear swelling strain of every sphere radius, `eps` (-) (> 0,
    /// at most 0.5).
    pub strain: f64,
    /// Steps over which the radii grow (default [`DEFAULT_RAMP_STEPS`]).
    pub ramp_steps: u64,
    /// Steps of rest after the ramp (default [`DEFAULT_HOLD_STEPS`]).
    pub hold_steps: u64,
    /// The dry radii (m).
    pub(super) dry_radii: Vec<f64>,
}

/// What the swelling stage did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SwellingReport {
    /// Linear strain of the sphere radii (-).
    pub strain: f64,
    /// Bonds broken while the spheres swelled (before loading).
    pub bonds_broken: usize,
    /// Growth of the pellet's height between the plates, swollen over dry,
    /// minus one (-).
    pub height_growth: f64,
    /// Mean normal force of the intact bonds after the stage (N), positive
    /// in tension.
    pub mean_bond_tension_n: f64,
    /// Mean Hertz contact-radius ratio `a / R* = sqrt(delta / R*)` of the
    /// touching sphere pairs in the dry pellet (-).
    pub contact_ratio_dry: f64,
    /// The same after swelling (-): Hertz theory is a small-strain result,
    /// and the library takes `a / R* <= 0.2` as its range (see `effects`).
    pub contact_ratio_swollen: f64,
    /// Kinetic energy left at the end of the rest (J).
    pub kinetic_left_j: f64,
    /// Steps the stage took (ramp and rest; not counted in the run's
    /// `steps`, which restart at zero for the loading).
    pub steps: u64,
}

impl SwellingStage {
    /// A stage with the default ramp and rest for `strain`, recording the
    /// current (dry) radii of `particles`.
    pub fn new(strain: f64, particles: &Particles) -> Result<Self, DemError> {
        if !(strain.is_finite() && strain > 0.0 && strain <= 0.5) {
            return Err(DemError::invalid(
                "swelling strain",
                strain,
                "must be finite, > 0 and <= 0.5",
            ));
        }
        Ok(SwellingStage {
            strain,
            ramp_steps: DEFAULT_RAMP_STEPS,
            hold_steps: DEFAULT_HOLD_STEPS,
            dry_radii: particles.radius.clone(),
        })
    }

    /// The particles at full swelling: radii `(1 + eps) R`, masses kept,
    /// inertia following (used to size the time step before the run).
    pub fn swollen(&self, particles: &Particles) -> Particles {
        let mut p = particles.clone();
        set_radii(&mut p, &self.dry_radii, 1.0 + self.strain);
        p
    }
}

/// Sets every radius to `factor` times `dry`, keeping the masses.
fn set_radii(p: &mut Particles, dry: &[f64], factor: f64) {
    for (k, r0) in dry.iter().enumerate() {
        let r = r0 * factor;
        p.radius[k] = r;
        p.inertia[k] = 0.4 * p.mass[k] * r * r;
    }
}

/// Mean `sqrt(delta / R*)` over the overlapping sphere pairs among the
/// candidate pairs of `sys` (0 when none overlaps).
fn mean_contact_ratio(sys: &System) -> f64 {
    let p = &sys.particles;
    let (mut sum, mut n) = (0.0, 0usize);
    for (i, j) in sys.candidate_pairs() {
        let (ri, rj) = (p.radius[i], p.radius[j]);
        let delta = ri + rj - vec3::norm(vec3::sub(p.pos[j], p.pos[i]));
        if delta > 0.0 {
            sum += (delta * (ri + rj) / (ri * rj)).sqrt();
            n += 1;
        }
    }
    if n == 0 {
        0.0
    } else {
        sum / n as f64
    }
}

/// Runs the stage on `sys`, whose walls 0 (bottom) and 1 (top) are the
/// plates: they stand still and clear of the pellet during the stage and
/// are then put back touching it, the top one with its velocity restored.
pub(super) fn run(sys: &mut System, stage: &SwellingStage) -> Result<SwellingReport, DemError> {
    let n = sys.particles.len();
    if stage.dry_radii.len() != n {
        return Err(DemError::invalid(
            "swelling",
            stage.dry_radii.len(),
            &format!("the stage was made for another pellet ({n} spheres)"),
        ));
    }
    let (broken0, step0) = (sys.broken_bonds, sys.step);
    set_radii(&mut sys.particles, &stage.dry_radii, 1.0);
    let (lo0, hi0) = sys.particles.z_extent();
    let contact_ratio_dry = mean_contact_ratio(sys);
    let clear = 2.0 * stage.strain * (hi0 - lo0) + 1e-3;
    let velocities: Vec<_> = sys.walls.iter().map(|w| w.velocity).collect();
    for (k, w) in sys.walls.iter_mut().enumerate() {
        w.velocity = [0.0; 3];
        w.point[2] += if k == 0 { -clear } else { clear };
    }
    sys.radii_changed();
    let per_chunk = (stage.ramp_steps / RAMP_CHUNKS).max(1);
    for c in 1..=RAMP_CHUNKS {
        let f = 1.0 + stage.strain * c as f64 / RAMP_CHUNKS as f64;
        set_radii(&mut sys.particles, &stage.dry_radii, f);
        sys.radii_changed();
        sys.run(per_chunk)?;
    }
    sys.run(stage.hold_steps)?;
    sys.check_health()?;
    let (lo, hi) = sys.particles.z_extent();
    for (k, w) in sys.walls.iter_mut().enumerate() {
        w.point[2] = if k == 0 { lo } else { hi };
        w.velocity = velocities[k];
        w.work_j = 0.0;
    }
    let steps = sys.step - step0;
    sys.restart_clock();
    let (tension, intact) = sys
        .bonds
        .iter()
        .filter(|b| b.intact)
        .fold((0.0, 0usize), |(t, n), b| (t - b.f_n, n + 1));
    Ok(SwellingReport {
        strain: stage.strain,
        bonds_broken: sys.broken_bonds - broken0,
        height_growth: (hi - lo) / (hi0 - lo0) - 1.0,
        mean_bond_tension_n: if intact == 0 {
            0.0
        } else {
            tension / intact as f64
        },
        contact_ratio_dry,
        contact_ratio_swollen: mean_contact_ratio(sys),
        kinetic_left_j: sys.particles.kinetic_energy(),
        steps,
    })
}
