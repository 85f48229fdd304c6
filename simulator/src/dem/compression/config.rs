//! The compression test's configuration: the `[pellet]`, `[bond]`,
//! `[contact]`, `[loading]` and `[time]` tables of a run file (the keys are
//! listed in [`super`]'s docs), their defaults, the paper's and the LAMMPS
//! peer's presets, and the check of every value.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::super::bond::{BondKinematics, BondParams, BreakCriterion};
use super::super::contact_sphere_sphere::{LeverArms, RollingModel, TangentialDamping};
use super::super::error::{non_negative, positive, DemError};
use super::super::material::{CoefficientsPatch, InteractionCoefficients, Material, MaterialPatch};
use super::super::pellet::{Packing, PelletConfig};
use super::super::timestep;

/// Contact-model settings. A `[contact]` table may set any subset of the
/// keys, and each material or coefficient table in it any subset of its
/// own: the missing keys keep the defaults of their slot (a partial
/// `plate` is laid over steel, a partial `pellet_plate` over the
/// pellet-steel medians; see [`ContactPatch`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "ContactPatch")]
pub struct ContactConfig {
    /// Pellet material for the contact law (default: Table 1). Its density
    /// is not used (see `pellet.density_kg_per_m3`).
    pub pellet: Material,
    /// Plate material (default: steel).
    pub plate: Material,
    /// Treat the plates as rigid (default: false).
    pub plate_rigid: bool,
    /// Pellet-pellet coefficients (default: Table 2 medians).
    pub pellet_pellet: InteractionCoefficients,
    /// Pellet-plate coefficients (default: Table 2 medians).
    pub pellet_plate: InteractionCoefficients,
    /// Tangential damping rule (default: edem).
    pub tangential_damping: TangentialDamping,
    /// Hertz contact also between bonded, overlapping spheres (default: true, as EDEM).
    pub hertz_between_bonded: bool,
    /// Rolling friction law (default: epsd; `edem_cdt` is EDEM's constant torque).
    pub rolling_model: RollingModel,
    /// Lever arms of slip and torque (default: contact_point; `lammps` for
    /// the peer preset). Not written when default, so default
    /// configurations (and their campaign hashes) serialise as before.
    #[serde(skip_serializing_if = "LeverArms::is_default")]
    pub lever_arms: LeverArms,
}

/// The `[contact]` table as written (every key optional), laid over
/// [`ContactConfig::default`] field by field.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactPatch {
    /// See [`ContactConfig::pellet`].
    pub pellet: Option<MaterialPatch>,
    /// See [`ContactConfig::plate`].
    pub plate: Option<MaterialPatch>,
    /// See [`ContactConfig::plate_rigid`].
    pub plate_rigid: Option<bool>,
    /// See [`ContactConfig::pellet_pellet`].
    pub pellet_pellet: Option<CoefficientsPatch>,
    /// See [`ContactConfig::pellet_plate`].
    pub pellet_plate: Option<CoefficientsPatch>,
    /// See [`ContactConfig::tangential_damping`].
    pub tangential_damping: Option<TangentialDamping>,
    /// See [`ContactConfig::hertz_between_bonded`].
    pub hertz_between_bonded: Option<bool>,
    /// See [`ContactConfig::rolling_model`].
    pub rolling_model: Option<RollingModel>,
    /// See [`ContactConfig::lever_arms`].
    pub lever_arms: Option<LeverArms>,
}

impl From<ContactPatch> for ContactConfig {
    fn from(p: ContactPatch) -> Self {
        let d = ContactConfig::default();
        ContactConfig {
            pellet: p.pellet.unwrap_or_default().over(d.pellet),
            plate: p.plate.unwrap_or_default().over(d.plate),
            plate_rigid: p.plate_rigid.unwrap_or(d.plate_rigid),
            pellet_pellet: p.pellet_pellet.unwrap_or_default().over(d.pellet_pellet),
            pellet_plate: p.pellet_plate.unwrap_or_default().over(d.pellet_plate),
            tangential_damping: p.tangential_damping.unwrap_or(d.tangential_damping),
            hertz_between_bonded: p.hertz_between_bonded.unwrap_or(d.hertz_between_bonded),
            rolling_model: p.rolling_model.unwrap_or(d.rolling_model),
            lever_arms: p.lever_arms.unwrap_or(d.lever_arms),
        }
    }
}

impl Default for ContactConfig {
    fn default() -> Self {
        ContactConfig {
            pellet: Material::PELLET,
            plate: Material::STEEL,
            plate_rigid: false,
            pellet_pellet: InteractionCoefficients::PELLET_PELLET,
            pellet_plate: InteractionCoefficients::PELLET_STEEL,
            tangential_damping: TangentialDamping::Edem,
            hertz_between_bonded: true,
            rolling_model: RollingModel::Epsd,
            lever_arms: LeverArms::ContactPoint,
        }
    }
}

/// Loading and stop settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoadingConfig {
    /// Top-plate speed (mm/s) (default: 50).
    pub plate_speed_mm_per_s: f64,
    /// Largest travel (mm) (default: 3).
    pub max_travel_mm: f64,
    /// Curve sampling interval in travel (mm) (default: 0.0025).
    pub output_every_mm: f64,
    /// Stop-check chunk of travel (mm) (default: 0.05).
    pub chunk_mm: f64,
    /// Stop when the chunk load falls below this fraction of the peak chunk load (-) (default: 0.3).
    pub stop_load_fraction: f64,
    /// ... and the travel is this far past the peak chunk (mm); also the
    /// travel run past fracture (default: 0.2).
    pub stop_past_peak_mm: f64,
    /// Fracture: the load falls below this fraction of the largest load so far (-) (default: 0.7).
    pub fracture_load_fraction: f64,
    /// Gap between the top plate and the pellet at the start (mm), as in
    /// an EDEM set-up whose geometry starts clear of the particles: travel
    /// (Y1, the curve's displacement, every travel of the summary) counts
    /// from the plate's start, this far above the highest sphere. The
    /// approach is not simulated: nothing touches the pellet before the
    /// plate does, and a built pellet lies at rest (its spheres overlap by
    /// less than 1e-4 R), so the run is the touching run with its travel
    /// offset by the gap (default: 0, the plate touching the pellet). Not
    /// written when 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub initial_gap_mm: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl LoadingConfig {
    /// Starts the plate `gap_mm` clear of the pellet
    /// ([`LoadingConfig::initial_gap_mm`]), the travel cap grown by the gap so
    /// that the pellet is pressed as far as before.
    pub fn start_clear_by(&mut self, gap_mm: f64) {
        self.initial_gap_mm = gap_mm;
        self.max_travel_mm += gap_mm;
    }
}

impl Default for LoadingConfig {
    fn default() -> Self {
        LoadingConfig {
            plate_speed_mm_per_s: 50.0,
            max_travel_mm: 3.0,
            output_every_mm: 0.0025,
            chunk_mm: 0.05,
            stop_load_fraction: 0.3,
            stop_past_peak_mm: 0.2,
            fracture_load_fraction: 0.7,
            initial_gap_mm: 0.0,
        }
    }
}

/// Time-step settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimeConfig {
    /// Step as a fraction of the critical time (-) (default: 0.05). The paper
    /// uses 10 %; on the default pellet, over 128 packings, halving 5 % to
    /// 2.5 % moves the peak by -0.15 % on average (95 % interval -0.92 to
    /// +0.62 %; single packings up to 15.6 %), see VALIDATION.md, section 2.
    pub timestep_fraction: f64,
    /// A fixed step (s), overriding the fraction (default: none).
    pub timestep_s: Option<f64>,
}

impl Default for TimeConfig {
    fn default() -> Self {
        TimeConfig {
            timestep_fraction: 0.05,
            timestep_s: None,
        }
    }
}

/// A whole compression run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct CompressionConfig {
    /// Pellet geometry and packing.
    pub pellet: PelletConfig,
    /// Bonding parameters A-E.
    pub bond: BondParams,
    /// Contact model.
    pub contact: ContactConfig,
    /// Loading.
    pub loading: LoadingConfig,
    /// Time step.
    pub time: TimeConfig,
    /// Threads inside the run (0 or 1: serial; more: the engine's persistent
    /// two-thread split, taken only while measured faster) (default: 0).
    pub threads: usize,
    /// Write VTK frames every this much travel (mm), if set (default: none).
    pub vtk_every_mm: Option<f64>,
}

/// The peer structures shipped with the LAMMPS deck.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeerStructure {
    /// R = 0.5 mm, 243 spheres, 1088 bonds, dt = 2e-7 s.
    R05,
    /// R = 0.3 mm, 1488 spheres, 7688 bonds, dt = 1e-7 s.
    R03,
}

impl CompressionConfig {
    /// The paper's set-up at given bonding parameters A (N/m^3), B (N/m^3),
    /// C (Pa), D (Pa), E (mm), on the default pellet.
    pub fn paper(a: f64, b: f64, c: f64, d: f64, e_mm: f64) -> Self {
        let mut cfg = Self::default();
        cfg.bond.normal_stiffness_n_per_m3 = a;
        cfg.bond.shear_stiffness_n_per_m3 = b;
        cfg.bond.critical_normal_stress_pa = c;
        cfg.bond.critical_shear_stress_pa = d;
        cfg.bond.bond_radius_mm = e_mm;
        cfg
    }

    /// The LAMMPS peer deck's settings on its own structure (`data` is the
    /// data file): its contact values (E = 1e8 Pa, nu = 0.25, e = 0.5,
    /// mu = 0.5, no rolling friction, rigid platens, normal damping prefactor
    /// reused tangentially, LAMMPS's lever arms [`LeverArms::Lammps`]), no
    /// Hertz between bonded spheres, the summed break criterion with the
    /// deck's torque limits ([`BreakCriterion::SummedPeerDeck`]), the
    /// bpm/rotational bond kinematics ([`BondKinematics::LammpsTotal`]),
    /// particle density 1000 kg/m^3 and the deck's steps.
    pub fn lammps_peer(which: PeerStructure, data: PathBuf) -> Self {
        let mut cfg = Self::default();
        cfg.pellet.packing = Packing::Lammps(data);
        cfg.pellet.density_is_bulk = false;
        cfg.pellet.sphere_radius_mm = match which {
            PeerStructure::R05 => 0.5,
            PeerStructure::R03 => 0.3,
        };
        let m = Material {
            youngs_modulus_pa: 1e8,
            poisson_ratio: 0.25,
            density_kg_per_m3: 1000.0,
        };
        let co = InteractionCoefficients {
            restitution: 0.5,
            friction: 0.5,
            rolling_friction: 0.0,
        };
        cfg.contact = ContactConfig {
            pellet: m,
            plate: m,
            plate_rigid: true,
            pellet_pellet: co,
            pellet_plate: co,
            tangential_damping: TangentialDamping::NormalPrefactor,
            hertz_between_bonded: false,
            rolling_model: RollingModel::Epsd,
            lever_arms: LeverArms::Lammps,
        };
        cfg.bond.criterion = BreakCriterion::SummedPeerDeck;
        cfg.bond.kinematics = BondKinematics::LammpsTotal;
        cfg.time.timestep_s = Some(match which {
            PeerStructure::R05 => 2e-7,
            PeerStructure::R03 => 1e-7,
        });
        cfg.loading.max_travel_mm = match which {
            PeerStructure::R05 => 3.0,
            PeerStructure::R03 => 5.0,
        };
        cfg
    }

    /// Checks every value; errors name the key.
    pub fn validate(&self) -> Result<(), DemError> {
        self.pellet.validate()?;
        self.bond.validate()?;
        self.contact.pellet.validate("contact.pellet")?;
        self.contact.plate.validate("contact.plate")?;
        self.contact
            .pellet_pellet
            .validate("contact.pellet_pellet")?;
        self.contact.pellet_plate.validate("contact.pellet_plate")?;
        let l = &self.loading;
        positive("loading.plate_speed_mm_per_s", l.plate_speed_mm_per_s)?;
        positive("loading.max_travel_mm", l.max_travel_mm)?;
        positive("loading.output_every_mm", l.output_every_mm)?;
        positive("loading.chunk_mm", l.chunk_mm)?;
        positive("loading.stop_past_peak_mm", l.stop_past_peak_mm)?;
        non_negative("loading.initial_gap_mm", l.initial_gap_mm)?;
        if l.initial_gap_mm >= l.max_travel_mm {
            return Err(DemError::invalid(
                "loading.initial_gap_mm",
                l.initial_gap_mm,
                &format!(
                    "must be below loading.max_travel_mm ({} mm): the plate would never reach the pellet",
                    l.max_travel_mm
                ),
            ));
        }
        if !(l.fracture_load_fraction > 0.0 && l.fracture_load_fraction < 1.0) {
            return Err(DemError::invalid(
                "loading.fracture_load_fraction",
                l.fracture_load_fraction,
                "must lie in (0, 1)",
            ));
        }
        if !(l.stop_load_fraction > 0.0 && l.stop_load_fraction < 1.0) {
            return Err(DemError::invalid(
                "loading.stop_load_fraction",
                l.stop_load_fraction,
                "must lie in (0, 1)",
            ));
        }
        let f = self.time.timestep_fraction;
        if !(f.is_finite() && f > 0.0 && f <= timestep::MAX_FRACTION) {
            return Err(DemError::invalid(
                "time.timestep_fraction",
                f,
                &format!("must lie in (0, {}]", timestep::MAX_FRACTION),
            ));
        }
        if let Some(v) = self.vtk_every_mm {
            positive("vtk_every_mm", v)?;
        }
        Ok(())
    }
}
