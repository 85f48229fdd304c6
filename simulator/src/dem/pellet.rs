//! The pellet builder: a cylinder (default 6 mm x 10 mm) filled with equal
//! spheres and bonded at formation.
//!
//! **Density.** With `density_is_bulk = true` (default) the particle density
//! is set to `rho_p = rho_bulk / phi`, where `phi = N V_sphere / V_envelope`
//! is the solid fraction of the `D x L` envelope, so that the model pellet
//! has the mass of a real one (rho_bulk = 1000.32 kg/m^3, Table 1). With
//! `false` the given density is the particle density itself (the LAMMPS
//! peer uses 1000 kg/m^3 this way).
//!
//! **Orientation.** `side` keeps the axis along x, so the plates (normal z)
//! load the pellet across its diameter, as in the paper's Figure 7 and the
//! peer deck; `axial` turns the axis onto z, loading the pellet end-on.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::error::{positive, DemError};
use super::lammps_io;
use super::packing;
use super::particles::Particles;
use super::vec3::V3;

/// How the spheres are arranged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Packing {
    /// Seeded dense random packing (default).
    Random,
    /// FCC lattice of touching spheres (the LAMMPS peer's structure).
    Fcc,
    /// Positions and bonds read from a LAMMPS data file.
    Lammps(PathBuf),
}

/// How the pellet lies between the plates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Orientation {
    /// On its side: axis horizontal (along x), load across the diameter.
    #[default]
    Side,
    /// Axis vertical (along z), load end-on.
    Axial,
}

/// The pellet geometry and packing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PelletConfig {
    /// Pellet diameter (mm) (default: 6).
    pub diameter_mm: f64,
    /// Pellet length (mm) (default: 10).
    pub length_mm: f64,
    /// Sphere radius (mm) (default: 0.5). The paper leaves it open; it must
    /// be at least the bond radius E (up to 0.36 mm in the designs).
    pub sphere_radius_mm: f64,
    /// Packing (default: random).
    pub packing: Packing,
    /// Solid fraction of the envelope for the random packing (-) (default: 0.55).
    pub packing_fraction: f64,
    /// Seed of the random packing (default: 1).
    pub seed: u64,
    /// Orientation (default: side).
    pub orientation: Orientation,
    /// Bonds join spheres closer than this factor times the sum of radii (-) (default: 1.1).
    pub bond_distance_factor: f64,
    /// Density (kg/m^3) (default: 1000.32, Table 1).
    pub density_kg_per_m3: f64,
    /// Whether `density_kg_per_m3` is the pellet's bulk density (default: true).
    pub density_is_bulk: bool,
}

impl Default for PelletConfig {
    fn default() -> Self {
        PelletConfig {
            diameter_mm: 6.0,
            length_mm: 10.0,
            sphere_radius_mm: 0.5,
            packing: Packing::Random,
            packing_fraction: 0.55,
            seed: 1,
            orientation: Orientation::Side,
            bond_distance_factor: 1.1,
            density_kg_per_m3: 1000.32,
            density_is_bulk: true,
        }
    }
}

/// Facts about a built pellet.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PelletStats {
    /// Number of spheres.
    pub spheres: usize,
    /// Number of bonds.
    pub bonds: usize,
    /// Mean bonds per sphere, `2 N_b / N` (-).
    pub coordination_number: f64,
    /// Solid fraction of the `D x L` envelope (-).
    pub packing_fraction: f64,
    /// Particle density used (kg/m^3).
    pub particle_density_kg_per_m3: f64,
    /// Pellet mass (kg).
    pub mass_kg: f64,
    /// Extent of the sphere assembly along x, y, z (m).
    pub extent_m: V3,
}

/// A built pellet: spheres and bond list.
#[derive(Debug, Clone)]
pub struct Pellet {
    /// The spheres at rest.
    pub particles: Particles,
    /// Bonds (sorted `(i, j)`, `i < j`).
    pub bonds: Vec<(u32, u32)>,
    /// Facts.
    pub stats: PelletStats,
}

/// The most spheres a built pellet may have (a guard against a typo that
/// would exhaust memory; the default pellet has 297 spheres, the peer's
/// finest structure 1488).
pub const MAX_SPHERES: usize = 1_000_000;

impl PelletConfig {
    /// Checks ranges (keys as in the `[pellet]` table).
    pub fn validate(&self) -> Result<(), DemError> {
        positive("pellet.diameter_mm", self.diameter_mm)?;
        positive("pellet.length_mm", self.length_mm)?;
        positive("pellet.sphere_radius_mm", self.sphere_radius_mm)?;
        positive("pellet.density_kg_per_m3", self.density_kg_per_m3)?;
        let f = self.bond_distance_factor;
        if !(f.is_finite() && (1.0..=2.0).contains(&f)) {
            return Err(DemError::invalid(
                "pellet.bond_distance_factor",
                f,
                "must lie in [1, 2]",
            ));
        }
        let phi = self.packing_fraction;
        if !(phi.is_finite() && phi > 0.0 && phi < 0.7405) {
            return Err(DemError::invalid(
                "pellet.packing_fraction",
                phi,
                "must lie in (0, 0.7405) (0.7405: densest sphere packing)",
            ));
        }
        if !matches!(self.packing, Packing::Lammps(_)) {
            let r = self.sphere_radius_mm;
            let n = self.estimated_spheres();
            if n > MAX_SPHERES as f64 {
                return Err(DemError::invalid(
                    "pellet.sphere_radius_mm",
                    r,
                    &format!(
                        "a {} mm x {} mm pellet at packing fraction {phi} needs about {n:.3e} spheres of this radius, above the limit of {MAX_SPHERES}",
                        self.diameter_mm, self.length_mm
                    ),
                ));
            }
            if 2.0 * r > self.diameter_mm || 2.0 * r > self.length_mm {
                return Err(DemError::invalid(
                    "pellet.sphere_radius_mm",
                    r,
                    &format!(
                        "a {} mm x {} mm pellet cannot hold one sphere of this radius (diameter 2R must not exceed the pellet's diameter and length)",
                        self.diameter_mm, self.length_mm
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The number of spheres the cylinder holds at its packing fraction:
    /// `phi (pi D^2 L / 4) / (4/3 pi R^3)`.
    pub fn estimated_spheres(&self) -> f64 {
        let (d, l, r) = (self.diameter_mm, self.length_mm, self.sphere_radius_mm);
        self.packing_fraction * (0.25 * d * d * l) / (4.0 / 3.0 * r * r * r)
    }

    /// Builds the pellet.
    pub fn build(&self) -> Result<Pellet, DemError> {
        self.validate()?;
        let r = self.sphere_radius_mm * 1e-3;
        let (d, l) = (self.diameter_mm * 1e-3, self.length_mm * 1e-3);
        let (pos, radii, bonds, file_density) = match &self.packing {
            Packing::Fcc | Packing::Random => {
                let pos = if self.packing == Packing::Fcc {
                    packing::fcc(r, d, l)
                } else {
                    packing::random_dense(r, d, l, self.packing_fraction, self.seed)?
                };
                if pos.is_empty() {
                    return Err(DemError::Packing("the pellet holds no sphere".into()));
                }
                let radii = vec![r; pos.len()];
                let bonds = packing::bonds_within(&pos, &radii, self.bond_distance_factor);
                (pos, radii, bonds, None)
            }
            Packing::Lammps(path) => {
                let s = lammps_io::read(path)?;
                let rho = s.density[0];
                (s.pos, s.radius, s.bonds, Some(rho))
            }
        };
        let pos: Vec<V3> = match self.orientation {
            Orientation::Side => pos,
            Orientation::Axial => pos.iter().map(|p| [p[1], p[2], p[0]]).collect(),
        };
        let v_env = std::f64::consts::PI * d * d / 4.0 * l;
        let v_solid: f64 = radii
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            .sum();
        let phi = v_solid / v_env;
        let rho = match (file_density, self.density_is_bulk) {
            (_, true) => self.density_kg_per_m3 / phi,
            (Some(f), false) => f,
            (None, false) => self.density_kg_per_m3,
        };
        let mut particles = Particles::default();
        for (p, r) in pos.iter().zip(&radii) {
            particles.push(*p, *r, rho)?;
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for (p, r) in pos.iter().zip(&radii) {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a] - r);
                hi[a] = hi[a].max(p[a] + r);
            }
        }
        let n = particles.len();
        let stats = PelletStats {
            spheres: n,
            bonds: bonds.len(),
            coordination_number: 2.0 * bonds.len() as f64 / n as f64,
            packing_fraction: phi,
            particle_density_kg_per_m3: rho,
            mass_kg: particles.mass.iter().sum(),
            extent_m: [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]],
        };
        Ok(Pellet {
            particles,
            bonds,
            stats,
        })
    }
}

impl Pellet {
    /// The structure as a LAMMPS data set (for export).
    pub fn to_lammps(&self) -> lammps_io::LammpsStructure {
        lammps_io::LammpsStructure {
            pos: self.particles.pos.clone(),
            radius: self.particles.radius.clone(),
            density: self
                .particles
                .mass
                .iter()
                .zip(&self.particles.radius)
                .map(|(m, r)| m / (4.0 / 3.0 * std::f64::consts::PI * r.powi(3)))
                .collect(),
            bonds: self.bonds.clone(),
        }
    }
}
