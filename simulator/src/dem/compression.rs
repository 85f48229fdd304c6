//! The uniaxial compression test of the paper (section 2.3.3, Figure 7).
//!
//! The pellet lies between two steel plates (planes with normal z), each
//! touching it at the start (plane at the extreme sphere surface). The
//! bottom plate is fixed; the top plate descends at constant speed. The
//! paper loads at 30 mm/min; we accelerate to 50 mm/s (the peer deck's
//! 0.05 m/s). The paired study over 128 packings in `VALIDATION.md`
//! (`fertibond convergence`, `data/convergence/default-pellet-128/`) finds
//! a mean peak change of -0.58 % (95 % interval [-1.37, +0.22] %) for
//! 50 -> 25 mm/s and -0.15 % ([-0.92, +0.62] %) for halving the default
//! time step: the issue's 2 % and 1 % criteria hold for the mean over
//! packings (a single packing's peak moves by up to 16 %: a brittle
//! cascade). The
//! plates' orientation is fixed (normal z); the pellet's is set by
//! `pellet.orientation`.
//!
//! Every `output_every_mm` of travel a row of the force-displacement curve
//! is recorded: top and bottom plate loads, intact and broken bonds, and the
//! energy account. **Fracture** is the first row whose top-plate load falls
//! below `fracture_load_fraction` (default 0.7) of the largest load so far
//! while bonds have broken since that largest load;
//! the peak load Y2 is that largest load, Y1 the travel at which it occurs.
//! (After fracture the debris between the plates can carry rising loads
//! again; those are not the pellet's strength. The physical test also stops
//! at fracture.) If the pellet never fractures, Y2 is the largest load of
//! the run and `fractured` is false. The initial stiffness is the
//! secant between the first and last rows before the peak whose load lies
//! between 20 % and 60 % of the peak (the peer's `analyze.py` rule). The
//! run stops `stop_past_peak_mm` of travel after fracture, or (the peer
//! deck's rule) when the load averaged over each `chunk_mm` of travel falls
//! below `stop_load_fraction` of the largest such average at least
//! `stop_past_peak_mm` beyond it, or at `max_travel_mm`. A run that
//! neither fractured nor dropped its load by then has `peak_reached` false:
//! its Y2 is the largest load up to the cap, not a peak.

//!
//! A config file for `fertibond simulate --config run.toml` sets any subset
//! of the keys below (the rest keep their defaults; unknown keys are
//! refused):
//!
//! ```toml
//! threads = 1
//! [pellet]
//! sphere_radius_mm = 0.5
//! packing = "random"            # or "fcc", or { lammps = "init_r05.data" }
//! seed = 1
//! orientation = "side"          # or "axial"
//! [bond]                        # A, B, C, D, E of the paper
//! normal_stiffness_n_per_m3 = 3.36e10
//! shear_stiffness_n_per_m3 = 2.24e10
//! critical_normal_stress_pa = 2.0e7
//! critical_shear_stress_pa = 3.6e6
//! bond_radius_mm = 0.30
//! criterion = "separate"        # or "summed" (LAMMPS), "summed_peer_deck"
//! [contact]
//! hertz_between_bonded = true
//! rolling_model = "epsd"        # or "edem_cdt"
//! pellet_pellet = { restitution = 0.265, friction = 0.82, rolling_friction = 0.11 }
//! [loading]
//! plate_speed_mm_per_s = 50.0
//! max_travel_mm = 3.0
//! [time]
//! timestep_fraction = 0.05
//! ```

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::bond::{Bond, BondLaw, FailureCounts};
use super::contact_sphere_sphere::HertzMindlin;
use super::contact_sphere_wall::Wall;
use super::error::DemError;
use super::integrator::{EnergyAccount, EngineParams, System};
use super::material::{effective_shear, effective_youngs};
use super::particles::Particles;
use super::pellet::{Pellet, PelletStats};
use super::swelling::{self, SwellingReport, SwellingStage};
use super::timestep;
use super::vec3;

mod config;

pub use config::{
    CompressionConfig, ContactConfig, ContactPatch, LoadingConfig, PeerStructure, TimeConfig,
};

/// One row of the force-displacement curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurveRow {
    /// Time (s).
    pub time_s: f64,
    /// Top-plate travel (mm).
    pub displacement_mm: f64,
    /// Load on the top plate (N).
    pub load_top_n: f64,
    /// Load on the bottom plate (N).
    pub load_bottom_n: f64,
    /// Intact bonds.
    pub intact_bonds: usize,
    /// Broken bonds.
    pub broken_bonds: usize,
    /// Kinetic energy (J).
    pub kinetic_j: f64,
    /// Bond elastic energy (J).
    pub bond_elastic_j: f64,
    /// Contact elastic energy (J).
    pub contact_elastic_j: f64,
    /// Work done by the plates (J).
    pub wall_work_j: f64,
    /// Dissipated (J).
    pub dissipated_j: f64,
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The load fell past the peak (the peer deck's rule).
    LoadDropped,
    /// The pellet fractured and the plate ran `stop_past_peak_mm` further.
    Fractured,
    /// The travel reached its maximum.
    MaxTravel,
}

/// The outcome of a compression run.
#[derive(Debug, Clone, Serialize)]
pub struct CompressionResult {
    /// Peak load Y2 (N).
    pub peak_load_n: f64,
    /// Displacement at the peak Y1 (mm).
    pub displacement_at_peak_mm: f64,
    /// Initial stiffness (N/mm), if the curve allows it.
    pub initial_stiffness_n_per_mm: Option<f64>,
    /// Travel at the first broken bond (mm).
    pub first_break_mm: Option<f64>,
    /// Whether the load fell below `fracture_load_fraction` of its peak.
    pub fractured: bool,
    /// Whether the load fell past its peak before the run stopped: the
    /// pellet fractured, or the load dropped (`stop_reason` `load_dropped`).
    /// False means the travel cap ended a curve that had not yet shown a
    /// peak: `peak_load_n` is then the largest load up to the cap, a lower
    /// bound of the peak, not a peak.
    pub peak_reached: bool,
    /// The largest load of the whole run, fracture or not (N).
    pub max_load_n: f64,
    /// Why it stopped.
    pub stop_reason: StopReason,
    /// Time step (s).
    pub dt_s: f64,
    /// Critical time (s) and what limits it.
    pub critical_time_s: f64,
    /// What limits the critical time.
    pub critical_time_limited_by: &'static str,
    /// Steps taken.
    pub steps: u64,
    /// The pellet.
    pub pellet: PelletStats,
    /// Final energy account.
    pub energy: EnergyAccount,
    /// Final state hash (determinism checks).
    pub state_hash: u64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
    /// What the swelling stage before loading did, if there was one.
    pub swelling: Option<SwellingReport>,
    /// The bonds broken during loading up to the peak, by what broke them.
    pub failures_at_peak: FailureCounts,
    /// The bonds broken during loading, to the end of the run, by mode.
    pub failures: FailureCounts,
    /// The curve.
    #[serde(skip)]
    pub curve: Vec<CurveRow>,
}

/// Receives progress reports (travel so far and maximum, mm).
pub trait Progress: Send {
    /// Called after each curve row.
    fn update(&mut self, travel_mm: f64, max_travel_mm: f64, load_n: f64);
}

impl Progress for () {
    fn update(&mut self, _: f64, _: f64, _: f64) {}
}

/// A prepared compression test.
#[derive(Debug, Clone)]
pub struct CompressionTest {
    config: CompressionConfig,
    system: System,
    pellet_stats: PelletStats,
    critical: (f64, &'static str),
    vtk_dir: Option<PathBuf>,
    partial_curve: Option<PathBuf>,
    swelling: Option<SwellingStage>,
}

impl CompressionTest {
    /// Builds the pellet and the plates and checks the time step.
    pub fn new(config: CompressionConfig) -> Result<Self, DemError> {
        config.validate()?;
        let pellet = config.pellet.build()?;
        Self::with_pellet(config, pellet)
    }

    /// As [`CompressionTest::new`] with an already built pellet.
    pub fn with_pellet(config: CompressionConfig, pellet: Pellet) -> Result<Self, DemError> {
        config.validate()?;
        let rmin = pellet.particles.min_radius();
        let rb = config.bond.bond_radius_for(rmin);
        if rb > rmin {
            return Err(DemError::invalid(
                "bond.bond_radius_mm",
                config.bond.bond_radius_mm,
                &format!("must not exceed the sphere radius {} mm", rmin * 1e3),
            ));
        }
        let c = &config.contact;
        let plate = if c.plate_rigid { None } else { Some(&c.plate) };
        let mut pair = HertzMindlin::new(
            effective_youngs(&c.pellet, Some(&c.pellet)),
            effective_shear(&c.pellet, Some(&c.pellet)),
            &c.pellet_pellet,
            c.tangential_damping,
        );
        let mut wall = HertzMindlin::new(
            effective_youngs(&c.pellet, plate),
            effective_shear(&c.pellet, plate),
            &c.pellet_plate,
            c.tangential_damping,
        );
        pair.rolling_model = c.rolling_model;
        wall.rolling_model = c.rolling_model;
        pair.lever_arms = c.lever_arms;
        wall.lever_arms = c.lever_arms;
        let law = BondLaw::with_radius(&config.bond, rb);
        let p = &pellet.particles;
        let (dt, critical) = time_step(&config, p, &law, !pellet.bonds.is_empty())?;
        // plates touching the pellet
        let (zlo, zhi) = p.z_extent();
        let v = config.loading.plate_speed_mm_per_s * 1e-3;
        let walls = vec![
            Wall::new([0.0, 0.0, zlo], [0.0, 0.0, 1.0], vec3::ZERO, wall),
            Wall::new([0.0, 0.0, zhi], [0.0, 0.0, -1.0], [0.0, 0.0, -v], wall),
        ];
        let contact_factor = config.pellet.bond_distance_factor;
        let bonds: Vec<Bond> = pellet
            .bonds
            .iter()
            .map(|&(i, j)| {
                let d = vec3::sub(p.pos[j as usize], p.pos[i as usize]);
                let (ri, rj) = (p.radius[i as usize], p.radius[j as usize]);
                let mut b = Bond::with_radii(i, j, vec3::scale(d, 1.0 / vec3::norm(d)), ri, rj);
                if config.bond.break_beyond_contact_radius {
                    b.break_distance = (contact_factor * (ri + rj)) as f32;
                }
                b
            })
            .collect();
        let rmax = p.radius.iter().cloned().fold(0.0, f64::max);
        let params = EngineParams {
            dt,
            pair_law: pair,
            hertz_between_bonded: c.hertz_between_bonded,
            skin: 0.2 * rmax,
            // the runaway guard: 100 m/s, or 100 times the plate's speed
            // for a plate that fast (spheres pushed by the plate move with it)
            max_speed: f64::max(100.0, 100.0 * 1e-3 * config.loading.plate_speed_mm_per_s),
            parallel: config.threads > 1,
        };
        let stats = pellet.stats;
        let system = System::new(pellet.particles, bonds, law, walls, params)?;
        Ok(CompressionTest {
            config,
            system,
            pellet_stats: stats,
            critical,
            vtk_dir: None,
            partial_curve: None,
            swelling: None,
        })
    }

    /// Writes VTK frames into `dir` (every `vtk_every_mm`, default 0.1 mm),
    /// with their series file `frames.pvd` (plate travel as time).
    pub fn with_vtk(mut self, dir: &Path) -> Self {
        self.vtk_dir = Some(dir.to_path_buf());
        self
    }

    /// If the run stops with an error (a divergence), writes the curve
    /// recorded before the stretch in which it was found to `path` (same
    /// columns as `curve.csv`), so that a long run that fails late keeps
    /// what it measured; every row there precedes the first failing check.
    pub fn with_partial_curve(mut self, path: &Path) -> Self {
        self.partial_curve = Some(path.to_path_buf());
        self
    }

    /// Switches on linear cohesion between spheres (J/m^3, see
    /// [`super::cohesion`]); used by the discrepancy workflow's effects.
    pub fn with_cohesion(mut self, k_coh_j_per_m3: f64) -> Self {
        self.system.params.pair_law.cohesion_j_per_m3 = k_coh_j_per_m3;
        self
    }

    /// Makes the spheres swell by the linear strain `strain` after their
    /// bonds formed, before loading (see [`super::swelling`]): radii
    /// `(1 + strain) R`, masses kept. The time step is re-derived for the
    /// swollen spheres (their density is lower, so their Rayleigh time is
    /// shorter) and checked again. `strain = 0` changes nothing.
    pub fn with_swelling(mut self, strain: f64) -> Result<Self, DemError> {
        if strain == 0.0 {
            return Ok(self);
        }
        let stage = SwellingStage::new(strain, &self.system.particles)?;
        let swollen = stage.swollen(&self.system.particles);
        let bonded = !self.system.bonds.is_empty();
        let (dt, critical) = time_step(&self.config, &swollen, &self.system.bond_law, bonded)?;
        let rmax = swollen.radius.iter().cloned().fold(0.0, f64::max);
        self.system.params.dt = dt;
        self.system.params.skin = 0.2 * rmax;
        self.critical = critical;
        self.swelling = Some(stage);
        Ok(self)
    }

    /// The engine state.
    pub fn system(&self) -> &System {
        &self.system
    }

    /// The time step (s).
    pub fn dt(&self) -> f64 {
        self.system.params.dt
    }

    /// Runs the test (with `threads > 1`, through the engine's two-thread
    /// split; see the `dem::integrator` module docs).
    pub fn run(self, progress: &mut dyn Progress) -> Result<CompressionResult, DemError> {
        self.run_inner(progress)
    }

    fn run_inner(mut self, progress: &mut dyn Progress) -> Result<CompressionResult, DemError> {
        let start = std::time::Instant::now();
        let swelling = match self.swelling.take() {
            Some(stage) => Some(swelling::run(&mut self.system, &stage)?),
            None => None,
        };
        let broken_before = self.system.broken_bonds;
        let modes_before = FailureCounts::of(&self.system.bonds, &self.system.bond_law);
        let mut modes = vec![FailureCounts::default()];
        let l = self.config.loading.clone();
        let v = l.plate_speed_mm_per_s * 1e-3;
        let dt = self.system.params.dt;
        let per_row = ((l.output_every_mm * 1e-3 / (v * dt)).round() as u64).max(1);
        let gap = l.initial_gap_mm;
        let max_steps = ((l.max_travel_mm - gap) * 1e-3 / (v * dt)).round() as u64;
        let mut curve = Vec::new();
        let vtk_every = self.config.vtk_every_mm.unwrap_or(0.1);
        let mut next_vtk = 0.0;
        let mut frames = self.vtk_dir.as_deref().map(super::vtk::FrameSeries::new);
        let (mut chunk_sum, mut chunk_n, mut chunk_end) = (0.0, 0usize, gap + l.chunk_mm);
        let (mut peak_chunk, mut peak_chunk_at) = (f64::NEG_INFINITY, 0.0);
        let mut stop = StopReason::MaxTravel;
        let mut first_break = None;
        let (mut run_max, mut run_max_at, mut fracture) =
            (f64::NEG_INFINITY, 0usize, None::<usize>);
        if gap > 0.0 {
            // the plate's start, the gap above the pellet (module docs)
            curve.push(CurveRow {
                displacement_mm: 0.0,
                ..self.row()
            });
            modes.push(FailureCounts::default());
        }
        curve.push(self.row());
        loop {
            if let Some(series) = &mut frames {
                let travel = gap + self.system.time * v * 1e3;
                if travel >= next_vtk {
                    series.write(&self.system, travel)?;
                    next_vtk += vtk_every;
                }
            }
            if self.system.step >= max_steps {
                break;
            }
            let n = per_row.min(max_steps - self.system.step);
            if let Err(e) = self.system.run(n) {
                // the divergence is the error to report: a partial curve that
                // cannot be written is only missing (the caller checks for it)
                if let Some(path) = &self.partial_curve {
                    let _ = write_curve_rows(path, &curve);
                }
                return Err(e);
            }
            let row = self.row();
            if first_break.is_none() && row.broken_bonds > broken_before {
                first_break = Some(row.displacement_mm);
            }
            progress.update(row.displacement_mm, l.max_travel_mm, row.load_top_n);
            if fracture.is_none() {
                if row.load_top_n > run_max {
                    run_max = row.load_top_n;
                    run_max_at = curve.len();
                } else if row.load_top_n < l.fracture_load_fraction * run_max
                    && row.broken_bonds > curve[run_max_at].broken_bonds
                {
                    fracture = Some(run_max_at);
                }
            }
            chunk_sum += row.load_top_n;
            chunk_n += 1;
            curve.push(row);
            modes.push(if row.broken_bonds > broken_before {
                FailureCounts::of(&self.system.bonds, &self.system.bond_law).since(modes_before)
            } else {
                FailureCounts::default()
            });
            if let Some(k) = fracture {
                if row.displacement_mm > curve[k].displacement_mm + l.stop_past_peak_mm {
                    stop = StopReason::Fractured;
                    break;
                }
            }
            if row.displacement_mm >= chunk_end - 1e-9 {
                let avg = chunk_sum / chunk_n as f64;
                if avg > peak_chunk {
                    peak_chunk = avg;
                    peak_chunk_at = row.displacement_mm;
                }
                chunk_sum = 0.0;
                chunk_n = 0;
                chunk_end += l.chunk_mm;
                if avg < l.stop_load_fraction * peak_chunk
                    && row.displacement_mm > peak_chunk_at + l.stop_past_peak_mm
                {
                    stop = StopReason::LoadDropped;
                    break;
                }
            }
        }
        self.system.check_health()?;
        let (imax, max_load) =
            curve
                .iter()
                .enumerate()
                .fold((0, f64::NEG_INFINITY), |(k, m), (i, r)| {
                    if r.load_top_n > m {
                        (i, r.load_top_n)
                    } else {
                        (k, m)
                    }
                });
        let ipk = fracture.unwrap_or(imax);
        let pk = curve[ipk].load_top_n;
        let stiffness = stiffness_secant(&curve[..ipk], pk)
            .map(|(a, b)| (b.load_top_n - a.load_top_n) / (b.displacement_mm - a.displacement_mm));
        Ok(CompressionResult {
            peak_load_n: pk,
            displacement_at_peak_mm: curve[ipk].displacement_mm,
            initial_stiffness_n_per_mm: stiffness,
            first_break_mm: first_break,
            fractured: fracture.is_some(),
            peak_reached: fracture.is_some() || stop == StopReason::LoadDropped,
            max_load_n: max_load,
            stop_reason: stop,
            dt_s: dt,
            critical_time_s: self.critical.0,
            critical_time_limited_by: self.critical.1,
            steps: self.system.step,
            pellet: self.pellet_stats,
            energy: self.system.energy(),
            state_hash: self.system.state_hash(),
            wall_time_s: start.elapsed().as_secs_f64(),
            swelling,
            failures_at_peak: modes[ipk],
            failures: modes[modes.len() - 1],
            curve,
        })
    }

    fn row(&self) -> CurveRow {
        let s = &self.system;
        let e = s.energy();
        let v = self.config.loading.plate_speed_mm_per_s;
        CurveRow {
            time_s: s.time,
            displacement_mm: self.config.loading.initial_gap_mm + s.time * v,
            load_top_n: s.walls[1].load(),
            load_bottom_n: s.walls[0].load(),
            intact_bonds: s.intact_bonds(),
            broken_bonds: s.broken_bonds,
            kinetic_j: e.kinetic_j,
            bond_elastic_j: e.bond_elastic_j,
            contact_elastic_j: e.contact_elastic_j,
            wall_work_j: e.wall_work_j,
            dissipated_j: e.dissipated_j,
        }
    }
}

/// The time step of a run and the critical time it was set from (the
/// smallest, lightest sphere's Rayleigh and bond times), checked.
fn time_step(
    config: &CompressionConfig,
    p: &Particles,
    law: &BondLaw,
    bonded: bool,
) -> Result<(f64, (f64, &'static str)), DemError> {
    let (kmin, _) =
        p.mass.iter().enumerate().fold(
            (0, f64::INFINITY),
            |(k, m), (i, &mi)| if mi < m { (i, mi) } else { (k, m) },
        );
    let rho = p.mass[kmin] / (4.0 / 3.0 * std::f64::consts::PI * p.radius[kmin].powi(3));
    let t_r = timestep::rayleigh_time(p.min_radius(), rho, &config.contact.pellet);
    let t_b = timestep::bond_time(p.radius[kmin], p.mass[kmin], law);
    let critical = timestep::critical_time(t_r, bonded.then_some(t_b));
    let dt = config
        .time
        .timestep_s
        .unwrap_or(config.time.timestep_fraction * critical.0);
    timestep::check(dt, critical.0, critical.1)?;
    let plate_step_m = 1e-3 * config.loading.plate_speed_mm_per_s * dt;
    let r_min = p.min_radius();
    if plate_step_m > MAX_PLATE_STEP_FRACTION * r_min {
        return Err(DemError::invalid(
            "loading.plate_speed_mm_per_s",
            config.loading.plate_speed_mm_per_s,
            &format!(
                "the plate would move {:.3e} mm per time step ({dt:.3e} s), more than {} % of the smallest sphere radius ({:.3e} mm): contacts could not follow it; lower the speed (the default is {} mm/s) or the time step",
                1e3 * plate_step_m,
                100.0 * MAX_PLATE_STEP_FRACTION,
                1e3 * r_min,
                LoadingConfig::default().plate_speed_mm_per_s
            ),
        ));
    }
    if 1e-3 * config.loading.max_travel_mm < plate_step_m {
        return Err(DemError::invalid(
            "loading.max_travel_mm",
            config.loading.max_travel_mm,
            &format!(
                "is shorter than the plate's travel in one time step ({:.3e} mm): the run would take no step",
                1e3 * plate_step_m
            ),
        ));
    }
    Ok((dt, critical))
}

/// The largest plate travel per time step accepted, as a fraction of the
/// smallest sphere radius (-): Hertz overlaps are a few per mille of the
/// radius, so a plate that moves further per step jumps through them (the
/// default, 50 mm/s, moves 4e-5 of the radius per step).
const MAX_PLATE_STEP_FRACTION: f64 = 0.01;

/// Writes curve rows as CSV (units in the column names).
fn write_curve_rows(path: &Path, rows: &[CurveRow]) -> Result<(), DemError> {
    let mut s = String::from("time_s,displacement_mm,load_top_N,load_bottom_N,intact_bonds,broken_bonds,kinetic_J,bond_elastic_J,contact_elastic_J,wall_work_J,dissipated_J\n");
    for r in rows {
        s.push_str(&format!(
            "{:e},{:.6},{:.6e},{:.6e},{},{},{:e},{:e},{:e},{:e},{:e}\n",
            r.time_s,
            r.displacement_mm,
            r.load_top_n,
            r.load_bottom_n,
            r.intact_bonds,
            r.broken_bonds,
            r.kinetic_j,
            r.bond_elastic_j,
            r.contact_elastic_j,
            r.wall_work_j,
            r.dissipated_j
        ));
    }
    std::fs::write(path, s).map_err(|e| DemError::io(path, e))
}

/// The two rows of the initial-stiffness secant (module docs): the first
/// and last rows of the curve before the peak (`pre_peak`) whose load lies
/// between 20 % and 60 % of the peak load `peak_n`; `None` with fewer than
/// two such rows.
fn stiffness_secant(pre_peak: &[CurveRow], peak_n: f64) -> Option<(&CurveRow, &CurveRow)> {
    let mut sel = pre_peak
        .iter()
        .filter(|r| r.load_top_n >= 0.2 * peak_n && r.load_top_n <= 0.6 * peak_n);
    let a = sel.next()?;
    let b = sel.next_back()?;
    Some((a, b))
}

impl CompressionResult {
    /// The two points `(travel mm, load N)` of the initial-stiffness secant
    /// (`initial_stiffness_n_per_mm` is its slope), if the curve has them.
    pub fn stiffness_secant(&self) -> Option<[(f64, f64); 2]> {
        let ipk = self.curve.iter().position(|r| {
            r.displacement_mm == self.displacement_at_peak_mm && r.load_top_n == self.peak_load_n
        })?;
        let (a, b) = stiffness_secant(&self.curve[..ipk], self.peak_load_n)?;
        Some([
            (a.displacement_mm, a.load_top_n),
            (b.displacement_mm, b.load_top_n),
        ])
    }

    /// Writes the curve as CSV (units in the column names).
    pub fn write_curve_csv(&self, path: &Path) -> Result<(), DemError> {
        write_curve_rows(path, &self.curve)
    }

    /// The summary as JSON (keys include `peak_load_N` and
    /// `displacement_at_peak_mm`).
    pub fn summary_json(&self, config: &CompressionConfig) -> serde_json::Value {
        serde_json::json!({
            "peak_load_N": self.peak_load_n,
            "displacement_at_peak_mm": self.displacement_at_peak_mm,
            "initial_stiffness_N_per_mm": self.initial_stiffness_n_per_mm,
            "first_bond_break_mm": self.first_break_mm,
            "fractured": self.fractured,
            "max_load_N": self.max_load_n,
            "stop_reason": self.stop_reason,
            "dt_s": self.dt_s,
            "critical_time_s": self.critical_time_s,
            "critical_time_limited_by": self.critical_time_limited_by,
            "steps": self.steps,
            "pellet": self.pellet,
            "energy": self.energy,
            "state_hash": format!("{:016x}", self.state_hash),
            "wall_time_s": self.wall_time_s,
            "swelling": self.swelling,
            "bond_failures_at_peak": self.failures_at_peak,
            "bond_failures": self.failures,
            "config": config,
        })
    }
}

#[cfg(test)]
mod tests;
