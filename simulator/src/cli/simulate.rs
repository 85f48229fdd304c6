//! `fertibond simulate`: arguments to a configuration, one compression
//! run, its files (`fertibond::study::simulate`) and its figures printed.
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use fertibond::dem::{
    lammps_io, BondKinematics, BreakCriterion, CompressionConfig, CompressionTest, LeverArms,
    Packing, PeerStructure, Progress,
};
use fertibond::study::{lammps::peer_data_file, simulate};

/// Which preset the run starts from (flags and `--config` then override it).
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Preset {
    /// The paper's set-up on the default random pellet.
    Paper,
    /// The EDEM-equivalent pellet: the default pellet with EDEM's
    /// separation rule and the plate gap calibrated to the paper's EDEM
    /// runs (`data/edem/`).
    Edem,
    /// The LAMMPS peer deck on its R = 0.5 mm structure.
    PeerR05,
    /// The LAMMPS peer deck on its R = 0.3 mm structure.
    PeerR03,
}

/// Arguments of `fertibond simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// TOML config (tables `pellet`, `bond`, `contact`, `loading`, `time`);
    /// unknown keys are refused. Replaces the preset.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output directory (curve.csv, summary.json, the figures curve.svg,
    /// bonds.svg and energy.svg, optional VTK frames; a
    /// run that stops with an error leaves curve.partial.csv instead: the
    /// curve up to the stretch in which the error was found).
    #[arg(long)]
    out: PathBuf,
    /// Starting preset when no `--config` is given.
    #[arg(long, value_enum, default_value = "paper")]
    preset: Preset,
    /// Directory of the LAMMPS peer's data files (for the peer presets):
    /// the vendored copies in `data/peers/lammps/data` (relative to the
    /// working directory, the repository root) unless given, e.g.
    /// `../shared/peers/lammps/data`.
    #[arg(long, default_value = "data/peers/lammps/data")]
    peer_data: PathBuf,
    #[command(flatten)]
    over: Box<Overrides>,
    /// Swell every sphere by this linear strain after its bonds formed and
    /// before loading (0-0.5, mass kept; the bonds hold the swelling
    /// spheres, so the pellet starts pre-stressed; see `dem::swelling` and
    /// the `swelling` effect, whose magnitude 1 is 0.1). The stage's report
    /// goes to summary.json under `swelling`.
    #[arg(long, allow_negative_numbers = true)]
    swelling_strain: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Flags that override the preset or config file.
#[derive(Debug, clap::Args)]
pub struct Overrides {
    /// A: normal stiffness per area (N/m^3).
    #[arg(long = "normal-stiffness", short = 'A')]
    a: Option<f64>,
    /// B: shear stiffness per area (N/m^3).
    #[arg(long = "shear-stiffness", short = 'B')]
    b: Option<f64>,
    /// C: critical normal stress (Pa).
    #[arg(long = "critical-normal-stress", short = 'C')]
    c: Option<f64>,
    /// D: critical shear stress (Pa).
    #[arg(long = "critical-shear-stress", short = 'D')]
    d: Option<f64>,
    /// E: bond radius (mm).
    #[arg(long = "bond-radius-mm", short = 'E')]
    e: Option<f64>,
    /// Break rule.
    #[arg(long, value_enum)]
    criterion: Option<Criterion>,
    /// Hertz contact between bonded, overlapping spheres (true/false).
    #[arg(long)]
    hertz_between_bonded: Option<bool>,
    /// Bond deformation measure (the peer presets: lammps-total).
    #[arg(long, value_enum)]
    bond_kinematics: Option<Kinematics>,
    /// Contact lever arms (the peer presets: lammps).
    #[arg(long, value_enum)]
    lever_arms: Option<Arms>,
    /// Sphere radius (mm).
    #[arg(long)]
    radius_mm: Option<f64>,
    /// Random-packing seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Read the structure from a LAMMPS data file.
    #[arg(long)]
    lammps_data: Option<PathBuf>,
    /// Also write the structure as a LAMMPS data file here.
    #[arg(long)]
    export_lammps: Option<PathBuf>,
    /// Top-plate speed (mm/s).
    #[arg(long)]
    speed_mm_per_s: Option<f64>,
    /// Maximum travel (mm).
    #[arg(long)]
    max_travel_mm: Option<f64>,
    /// Time step as a fraction of the critical time.
    #[arg(long)]
    timestep_fraction: Option<f64>,
    /// Fixed time step (s).
    #[arg(long)]
    timestep_s: Option<f64>,
    /// Threads inside the run (0 or 1: serial, the default; more: a rayon pool of that size).
    #[arg(long)]
    threads: Option<usize>,
    /// Write VTK frames every this much travel (mm).
    #[arg(long)]
    vtk_every_mm: Option<f64>,
    /// Sensitivity studies: move every initial sphere centre by a seeded
    /// displacement, each coordinate uniform in [-A, A] (m), before the
    /// bonds and plates are set up (so the bonds start unstrained). Meant
    /// for amplitudes far below any physical length (e.g. 1e-12); at most
    /// 1e-3 of the smallest sphere radius. Off by default.
    #[arg(long)]
    perturb_positions_m: Option<f64>,
    /// Seed of `--perturb-positions-m` (ChaCha8 stream).
    #[arg(long, default_value_t = 1)]
    perturb_seed: u64,
}

/// Break rule on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Criterion {
    /// EDEM / Potyondy-Cundall: sigma > C or tau > D.
    Separate,
    /// LAMMPS: the four ratios summed.
    Summed,
    /// The summed rule with the peer deck's swapped torque limits.
    SummedPeerDeck,
}

/// Bond deformation measure on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Kinematics {
    /// Potyondy & Cundall's incremental law (the default).
    Incremental,
    /// LAMMPS bpm/rotational's total formulation with orientations.
    LammpsTotal,
}

/// Contact lever arms on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Arms {
    /// `R - delta/2` for slip and torque (the default).
    ContactPoint,
    /// LAMMPS granular: full radii for slip, `R` for wall torques.
    Lammps,
}

/// The peer's structure file `which` in `dir` (or in the checkout's copy).
fn peer_file(dir: &std::path::Path, which: PeerStructure) -> PathBuf {
    peer_data_file(&super::shipped_fallback(dir), which)
}

/// The configuration of `--config` or, without one, of the preset.
pub(super) fn base_config(
    config: Option<&std::path::Path>,
    preset: Preset,
    peer_data: &std::path::Path,
) -> anyhow::Result<CompressionConfig> {
    Ok(if let Some(path) = config {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        toml::from_str::<CompressionConfig>(&text)
            .with_context(|| format!("in {}", path.display()))?
    } else {
        match preset {
            Preset::Paper => CompressionConfig::default(),
            Preset::Edem => CompressionConfig::edem_equivalent(),
            Preset::PeerR05 => CompressionConfig::lammps_peer(
                PeerStructure::R05,
                peer_file(peer_data, PeerStructure::R05),
            ),
            Preset::PeerR03 => CompressionConfig::lammps_peer(
                PeerStructure::R03,
                peer_file(peer_data, PeerStructure::R03),
            ),
        }
    })
}

/// [`base_config`] with the shipped peer structures
/// (`data/peers/lammps/data`).
pub(super) fn shipped_base_config(
    config: Option<&std::path::Path>,
    preset: Preset,
) -> anyhow::Result<CompressionConfig> {
    base_config(config, preset, &PathBuf::from("data/peers/lammps/data"))
}

fn config_from(args: &SimulateArgs) -> anyhow::Result<CompressionConfig> {
    let a = &args.over;
    let mut cfg = base_config(args.config.as_deref(), args.preset, &args.peer_data)?;
    let b = &mut cfg.bond;
    if let Some(v) = a.a {
        b.normal_stiffness_n_per_m3 = v;
    }
    if let Some(v) = a.b {
        b.shear_stiffness_n_per_m3 = v;
    }
    if let Some(v) = a.c {
        b.critical_normal_stress_pa = v;
    }
    if let Some(v) = a.d {
        b.critical_shear_stress_pa = v;
    }
    if let Some(v) = a.e {
        b.bond_radius_mm = v;
    }
    if let Some(c) = a.criterion {
        b.criterion = match c {
            Criterion::Separate => BreakCriterion::Separate,
            Criterion::Summed => BreakCriterion::Summed,
            Criterion::SummedPeerDeck => BreakCriterion::SummedPeerDeck,
        };
    }
    if let Some(v) = a.hertz_between_bonded {
        cfg.contact.hertz_between_bonded = v;
    }
    if let Some(k) = a.bond_kinematics {
        cfg.bond.kinematics = match k {
            Kinematics::Incremental => BondKinematics::Incremental,
            Kinematics::LammpsTotal => BondKinematics::LammpsTotal,
        };
    }
    if let Some(k) = a.lever_arms {
        cfg.contact.lever_arms = match k {
            Arms::ContactPoint => LeverArms::ContactPoint,
            Arms::Lammps => LeverArms::Lammps,
        };
    }
    if let Some(v) = a.radius_mm {
        cfg.pellet.sphere_radius_mm = v;
    }
    if let Some(v) = a.seed {
        cfg.pellet.seed = v;
    }
    if let Some(p) = &a.lammps_data {
        cfg.pellet.packing = Packing::Lammps(p.clone());
    }
    if let Some(v) = a.speed_mm_per_s {
        cfg.loading.plate_speed_mm_per_s = v;
    }
    if let Some(v) = a.max_travel_mm {
        cfg.loading.max_travel_mm = v;
    }
    if let Some(v) = a.timestep_fraction {
        cfg.time.timestep_fraction = v;
        cfg.time.timestep_s = None;
    }
    if let Some(v) = a.timestep_s {
        cfg.time.timestep_s = Some(v);
    }
    if let Some(v) = a.threads {
        cfg.threads = v;
    }
    if let Some(v) = a.vtk_every_mm {
        cfg.vtk_every_mm = Some(v);
    }
    Ok(cfg)
}

struct Bar(indicatif::ProgressBar);

impl Progress for Bar {
    fn update(&mut self, travel_mm: f64, max_mm: f64, load_n: f64) {
        self.0.set_length((max_mm * 1000.0) as u64);
        self.0.set_position((travel_mm * 1000.0) as u64);
        self.0
            .set_message(format!("{travel_mm:.3} mm, {load_n:.2} N"));
    }
}

/// Runs `fertibond simulate`.
pub fn run(a: SimulateArgs) -> anyhow::Result<ExitCode> {
    let cfg = config_from(&a)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut pellet = cfg.pellet.build().context("building the pellet")?;
    if let Some(amp) = a.over.perturb_positions_m {
        simulate::perturb_positions(&mut pellet, amp, a.over.perturb_seed)?;
    }
    if let Some(p) = &a.over.export_lammps {
        let mut inputs: Vec<(&str, &std::path::Path)> = Vec::new();
        if let Packing::Lammps(d) = &cfg.pellet.packing {
            inputs.push(("LAMMPS data (--lammps-data or pellet.packing)", d));
        }
        if let Some(c) = &a.config {
            inputs.push(("--config", c));
        }
        super::refuse_overwrite("--export-lammps", p, &inputs)?;
        lammps_io::write(p, &pellet.to_lammps())?;
    }
    let s = pellet.stats;
    eprintln!(
        "pellet: {} spheres, {} bonds, coordination {:.2}, solid fraction {:.3}, particle density {:.1} kg/m^3",
        s.spheres, s.bonds, s.coordination_number, s.packing_fraction, s.particle_density_kg_per_m3
    );
    let mut test = CompressionTest::with_pellet(cfg.clone(), pellet)?;
    if let Some(eps) = a.swelling_strain {
        test = test.with_swelling(eps).context("--swelling-strain")?;
    }
    // frames of an earlier run into this folder must not pass for this one's
    let stale = fertibond::dem::vtk::remove_frames(&a.out)?;
    if stale > 0 {
        eprintln!(
            "removed {stale} VTK frame files of an earlier run from {}",
            a.out.display()
        );
    }
    if cfg.vtk_every_mm.is_some() {
        test = test.with_vtk(&a.out);
    }
    eprintln!("time step {:.3e} s", test.dt());
    if let Some(w) = simulate::impact_warning(&cfg, s.particle_density_kg_per_m3) {
        eprintln!("warning: {w}");
    }
    let partial = a.out.join("curve.partial.csv");
    // a stale partial curve of an earlier run must not pass for this one's
    let _ = std::fs::remove_file(&partial);
    let test = test.with_partial_curve(&partial);
    let kept = |e: fertibond::dem::DemError| {
        let e = anyhow::Error::new(e);
        if partial.exists() {
            e.context(format!(
                "the run stopped; its curve up to the last stretch before the failure is in {}",
                partial.display()
            ))
        } else {
            e
        }
    };
    let result = if a.quiet {
        test.run(&mut ()).map_err(kept)?
    } else {
        let bar = indicatif::ProgressBar::new(1000);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {msg} [{elapsed_precise}]")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        let mut b = Bar(bar);
        let r = test.run(&mut b);
        b.0.finish_and_clear();
        r.map_err(kept)?
    };
    simulate::write_outputs(&a.out, &result, &cfg)?;
    print_result(&result);
    Ok(ExitCode::SUCCESS)
}

/// Prints the run's figures (stdout) and its swelling stage and steps
/// (stderr).
fn print_result(result: &fertibond::dem::CompressionResult) {
    // (`+ 0.0` prints a negative zero as 0)
    println!(
        "Y1 (displacement at peak) = {:.4} mm",
        result.displacement_at_peak_mm + 0.0
    );
    println!(
        "Y2 (peak load)            = {:.3} N",
        result.peak_load_n + 0.0
    );
    if let Some(k) = result.initial_stiffness_n_per_mm {
        println!("initial stiffness         = {k:.2} N/mm");
    }
    if let Some(sw) = &result.swelling {
        eprintln!(
            "swelling (strain {}): {} bonds broken, pellet height +{:.2} %, mean bond tension {:.3} N, mean a/R* {:.3} -> {:.3}, {} steps before loading",
            sw.strain,
            sw.bonds_broken,
            100.0 * sw.height_growth,
            sw.mean_bond_tension_n,
            sw.contact_ratio_dry,
            sw.contact_ratio_swollen,
            sw.steps
        );
    }
    eprintln!(
        "{} steps in {:.1} s; stop: {:?}",
        result.steps, result.wall_time_s, result.stop_reason
    );
}
