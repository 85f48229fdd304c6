//! `fertibond simulate` and `fertibond bench`.
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use fertibond::dem::{
    bench, lammps_io, BondKinematics, BreakCriterion, CompressionConfig, CompressionTest,
    LeverArms, Packing, PeerStructure, Progress,
};

/// Which preset the run starts from (flags and `--config` then override it).
/// Above this fraction of the pellet's bar-wave speed the plate speed is
/// warned about (a rule of thumb: quasi-static loading keeps the plate far
/// slower than the waves that equilibrate the pellet).
const QUASI_STATIC_WAVE_FRACTION: f64 = 0.01;

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Preset {
    /// The paper's set-up on the default random pellet.
    Paper,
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

/// Arguments of `fertibond bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Steps to time per case.
    #[arg(long, default_value_t = 20_000)]
    steps: u64,
    /// Directory of the LAMMPS peer's data files (the deck `in.pellet` is
    /// read from its parent): the vendored `data/peers/lammps/data` unless
    /// given.
    #[arg(long, default_value = "data/peers/lammps/data")]
    peer_data: PathBuf,
    /// Thread counts to measure.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    threads: Vec<usize>,
    /// LAMMPS binary (`lmp`) to time on the peer structures in the same
    /// run, one rank, same time step and steps (default: the environment
    /// variable `FERTIBOND_LMP`; neither given: LAMMPS is not measured).
    #[arg(long)]
    lammps: Option<PathBuf>,
    /// Rounds: every case, and LAMMPS, is timed once per round, the codes
    /// interleaved, and the summary reports the median and range over the
    /// rounds (ratios are formed within each round), and each ratio of the
    /// best rounds (`*_best_over_best`: the least disturbed run of each).
    #[arg(long, default_value_t = 3)]
    rounds: u32,
    /// Cases to time (all by default): `r05`, `r03` (the peer structures
    /// with our bond law), `r05-lammps-kinematics`,
    /// `r03-lammps-kinematics` (the peer preset), `default` (the default
    /// pellet). LAMMPS is timed on the peer structures of the chosen cases.
    #[arg(long, value_delimiter = ',', value_enum)]
    cases: Vec<BenchCase>,
}

/// A case of `fertibond bench`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BenchCase {
    /// The R = 0.5 mm peer structure, our (incremental) bond law.
    R05,
    /// The R = 0.3 mm peer structure, our (incremental) bond law.
    R03,
    /// The R = 0.5 mm peer preset (LAMMPS kinematics).
    R05LammpsKinematics,
    /// The R = 0.3 mm peer preset (LAMMPS kinematics).
    R03LammpsKinematics,
    /// The default pellet.
    Default,
}

/// Times the peer deck `in.pellet` (next to the data directory) in LAMMPS
/// for `steps` steps on one rank; returns (seconds, particle-steps/s) from
/// its "Loop time of T on P procs for N steps with M atoms" lines.
fn lammps_measure(
    lmp: &std::path::Path,
    peer_data: &std::path::Path,
    which: PeerStructure,
    steps: u64,
) -> anyhow::Result<(f64, f64)> {
    let deck = peer_data
        .join("../in.pellet")
        .canonicalize()
        .with_context(|| format!("peer deck in.pellet next to {}", peer_data.display()))?;
    let (r, dt) = match which {
        PeerStructure::R05 => ("0.5e-3", "2e-7"),
        PeerStructure::R03 => ("0.3e-3", "1e-7"),
    };
    let dir = std::env::temp_dir().join(format!("fertibond-bench-lammps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let out = std::process::Command::new(lmp)
        .current_dir(&dir)
        .args(["-in"])
        .arg(&deck)
        .args(["-var", "tag", "bench", "-var", "R", r, "-var", "dt", dt])
        .args(["-var", "nrun", &steps.to_string(), "-log", "none"])
        .output()
        .with_context(|| format!("running LAMMPS `{}`", lmp.display()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = out?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        let tail: String = text.lines().rev().take(5).collect::<Vec<_>>().join(" | ");
        anyhow::bail!("LAMMPS `{}` failed ({}): {tail}", lmp.display(), out.status);
    }
    let (mut seconds, mut particle_steps) = (0.0, 0.0);
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        // Loop time of T on P procs for N steps with M atoms
        if w.len() >= 13 && line.starts_with("Loop time of ") {
            let t: f64 = w[3].parse().context("LAMMPS loop time")?;
            let n: f64 = w[8].parse().context("LAMMPS loop steps")?;
            let m: f64 = w[11].parse().context("LAMMPS loop atoms")?;
            seconds += t;
            particle_steps += n * m;
        }
    }
    if seconds <= 0.0 {
        anyhow::bail!("LAMMPS `{}` printed no loop time", lmp.display());
    }
    Ok((seconds, particle_steps / seconds))
}

fn peer_file(dir: &std::path::Path, which: PeerStructure) -> PathBuf {
    let dir = super::shipped_fallback(dir);
    match which {
        PeerStructure::R05 => dir.join("init_r05.data"),
        PeerStructure::R03 => dir.join("init_r03.data.gz"),
    }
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

/// Adds a seeded uniform displacement in `[-amp, amp]` to each coordinate
/// of each sphere centre (`--perturb-positions-m`).
fn perturb_positions(
    pellet: &mut fertibond::dem::Pellet,
    amp: f64,
    seed: u64,
) -> anyhow::Result<()> {
    use rand::{Rng, SeedableRng};
    let rmin = pellet.particles.min_radius();
    let limit = 1e-3 * rmin;
    if !(amp.is_finite() && amp >= 0.0 && amp <= limit) {
        anyhow::bail!(
            "--perturb-positions-m = {amp}: must lie in [0, {limit:e}] m (1e-3 of the smallest sphere radius)"
        );
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for x in pellet.particles.pos.iter_mut() {
        for c in x.iter_mut() {
            *c += rng.gen_range(-amp..=amp);
        }
    }
    Ok(())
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
        perturb_positions(&mut pellet, amp, a.over.perturb_seed)?;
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
    // a loading speed that is a sizeable fraction of the pellet's bar-wave
    // speed sqrt(E / rho) makes an impact, not a quasi-static test
    let wave_m_per_s = (cfg.contact.pellet.youngs_modulus_pa / s.particle_density_kg_per_m3).sqrt();
    let plate_m_per_s = 1e-3 * cfg.loading.plate_speed_mm_per_s;
    if plate_m_per_s > QUASI_STATIC_WAVE_FRACTION * wave_m_per_s {
        let default_speed = CompressionConfig::default().loading.plate_speed_mm_per_s;
        eprintln!(
            "warning: loading.plate_speed_mm_per_s = {} is {:.1} % of the pellet's bar-wave speed ({:.0} m/s): above {} % the test is an impact, not quasi-static (the default {default_speed} mm/s is {:.3} %)",
            cfg.loading.plate_speed_mm_per_s,
            100.0 * plate_m_per_s / wave_m_per_s,
            wave_m_per_s,
            100.0 * QUASI_STATIC_WAVE_FRACTION,
            100.0 * 1e-3 * default_speed / wave_m_per_s
        );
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
    result.write_curve_csv(&a.out.join("curve.csv"))?;
    for (name, svg) in [
        (
            "curve.svg",
            fertibond::dem::curve_figures::load_svg(&result),
        ),
        (
            "bonds.svg",
            fertibond::dem::curve_figures::bonds_svg(&result),
        ),
        (
            "energy.svg",
            fertibond::dem::curve_figures::energy_svg(&result),
        ),
    ] {
        let p = a.out.join(name);
        fertibond::plot::save(&p, &svg).with_context(|| format!("writing {}", p.display()))?;
    }
    let summary = result.summary_json(&cfg);
    let sp = a.out.join("summary.json");
    std::fs::write(&sp, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", sp.display()))?;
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
    Ok(ExitCode::SUCCESS)
}

/// The case name of a peer structure (its LAMMPS rows use it too).
fn peer_name(which: PeerStructure) -> &'static str {
    match which {
        PeerStructure::R05 => "peer R=0.5 mm",
        PeerStructure::R03 => "peer R=0.3 mm",
    }
}

/// The SIMD features this binary was compiled for, as `bench` reports them.
fn built_vector_features() -> String {
    let features = [
        ("sse2", cfg!(target_feature = "sse2")),
        ("avx", cfg!(target_feature = "avx")),
        ("avx2", cfg!(target_feature = "avx2")),
        ("fma", cfg!(target_feature = "fma")),
        ("avx512f", cfg!(target_feature = "avx512f")),
        ("neon", cfg!(target_feature = "neon")),
    ];
    let on: Vec<&str> = features.iter().filter(|f| f.1).map(|f| f.0).collect();
    if on.is_empty() {
        "none".to_string()
    } else {
        on.join(" ")
    }
}

/// Runs `fertibond bench`.
///
/// The machine this runs on may be shared: its wall clock can scatter by
/// 1.5-2x between consecutive runs. So every case (and LAMMPS) is timed
/// once per round, the rounds interleave the codes, and the summary gives
/// the median and the range over rounds of each figure and of each ratio
/// formed *within* a round (ours against LAMMPS, two threads against one),
/// and the same ratios of the best (fastest) round of each code or thread
/// count (`*_best_over_best`, one value in all three columns): a busy
/// machine only ever slows a run down, so the fastest round is the least
/// disturbed one, as in hyperfine's `min`.
pub fn bench(a: BenchArgs) -> anyhow::Result<ExitCode> {
    if a.rounds == 0 {
        anyhow::bail!("--rounds must be at least 1 (got 0)");
    }
    if a.steps == 0 {
        anyhow::bail!("--steps must be at least 1 (got 0): a rate needs timed steps");
    }
    if a.threads.is_empty() || a.threads.contains(&0) {
        anyhow::bail!(
            "--threads must list thread counts of at least 1 (got {:?})",
            a.threads
        );
    }
    // The peer cases time our own (incremental) bond law on the peer's
    // structure and step, as the speed figures always have; the LAMMPS
    // kinematics of the peer preset are timed as a case of their own.
    let incremental = |which| {
        let mut c = CompressionConfig::lammps_peer(which, peer_file(&a.peer_data, which));
        c.bond.kinematics = BondKinematics::Incremental;
        c.contact.lever_arms = LeverArms::ContactPoint;
        c
    };
    let preset = |which| CompressionConfig::lammps_peer(which, peer_file(&a.peer_data, which));
    // (case, its name, config, the peer structure it shares with LAMMPS)
    let all = [
        (BenchCase::R05, "peer R=0.5 mm", Some(PeerStructure::R05)),
        (BenchCase::R03, "peer R=0.3 mm", Some(PeerStructure::R03)),
        (
            BenchCase::R05LammpsKinematics,
            "peer R=0.5 mm, LAMMPS kinematics (preset)",
            Some(PeerStructure::R05),
        ),
        (
            BenchCase::R03LammpsKinematics,
            "peer R=0.3 mm, LAMMPS kinematics (preset)",
            Some(PeerStructure::R03),
        ),
        (BenchCase::Default, "default pellet", None),
    ];
    let cases: Vec<_> = all
        .into_iter()
        .filter(|(k, _, _)| a.cases.is_empty() || a.cases.contains(k))
        .map(|(k, name, peer)| {
            let cfg = match (k, peer) {
                (BenchCase::R05 | BenchCase::R03, Some(w)) => incremental(w),
                (_, Some(w)) => preset(w),
                (_, None) => CompressionConfig::default(),
            };
            (name, cfg, peer)
        })
        .collect();
    let structures: Vec<PeerStructure> = [PeerStructure::R05, PeerStructure::R03]
        .into_iter()
        .filter(|w| cases.iter().any(|c| c.2 == Some(*w)))
        .collect();
    let lmp = a
        .lammps
        .clone()
        .or_else(|| std::env::var_os("FERTIBOND_LMP").map(PathBuf::from));
    eprintln!(
        "built for vector features: {} (from the build's target-cpu: native by .cargo/config.toml unless RUSTFLAGS overrides it; figures of builds for other features are not comparable)",
        built_vector_features()
    );
    eprintln!(
        "{} round(s) of {} steps per case{}",
        a.rounds,
        a.steps,
        if lmp.is_some() {
            ", LAMMPS timed in every round"
        } else {
            ""
        }
    );
    // (round, case, threads) -> particle-steps/s, and (round, structure)
    // -> LAMMPS's
    let mut rate = std::collections::BTreeMap::<(u32, &str, usize), f64>::new();
    let mut lammps = std::collections::BTreeMap::<(u32, &str), f64>::new();
    println!("round,code,case,threads,spheres,bonds,dt_s,steps,seconds,particle_steps_per_s,bond_steps_per_s");
    for round in 1..=a.rounds {
        for (name, cfg, _) in &cases {
            for &t in &a.threads {
                let f = bench::measure(name, cfg.clone(), t, a.steps)?;
                rate.insert((round, name, t), f.particle_steps_per_s);
                println!(
                    "{round},fertibond,{},{},{},{},{:.3e},{},{:.3},{:.4e},{:.4e}",
                    f.case,
                    f.threads,
                    f.spheres,
                    f.bonds,
                    f.dt_s,
                    f.steps,
                    f.seconds,
                    f.particle_steps_per_s,
                    f.bond_steps_per_s
                );
            }
        }
        if let Some(lmp) = &lmp {
            for &which in &structures {
                let name = peer_name(which);
                let (sec, ps) =
                    lammps_measure(lmp, &super::shipped_fallback(&a.peer_data), which, a.steps)?;
                lammps.insert((round, name), ps);
                println!("{round},lammps,{name},1,,,,{},{sec:.3},{ps:.4e},", a.steps);
            }
        }
    }
    println!();
    println!("summary,case,threads,figure,median,min,max,rounds");
    let spread = |v: &mut Vec<f64>| -> (f64, f64, f64) {
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let med = if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
        (med, v[0], v[n - 1])
    };
    let line = |case: &str, t: String, what: &str, mut v: Vec<f64>| {
        if v.is_empty() {
            return;
        }
        let n = v.len();
        let (med, lo, hi) = spread(&mut v);
        println!("summary,{case},{t},{what},{med:.4e},{lo:.4e},{hi:.4e},{n}");
    };
    let rounds = || 1..=a.rounds;
    let best_line = |case: &str, t: String, what: &str, v: f64| {
        println!(
            "summary,{case},{t},{what},{v:.4e},{v:.4e},{v:.4e},{}",
            a.rounds
        );
    };
    fn best<'a>(v: impl Iterator<Item = &'a f64>) -> Option<f64> {
        v.copied().reduce(f64::max)
    }
    let rates = |name: &str, t: usize| -> Vec<f64> {
        rounds()
            .filter_map(|r| rate.get(&(r, name, t)).copied())
            .collect()
    };
    for (name, _, peer) in &cases {
        for &t in &a.threads {
            let v = rounds()
                .filter_map(|r| rate.get(&(r, *name, t)).copied())
                .collect();
            line(name, t.to_string(), "particle_steps_per_s", v);
            if t == 1 {
                if let Some(peer_name) = peer.map(peer_name) {
                    let v = rounds()
                        .filter_map(|r| {
                            Some(rate.get(&(r, *name, 1))? / lammps.get(&(r, peer_name))?)
                        })
                        .collect();
                    line(name, "1".into(), "ours_over_lammps_1_core", v);
                    let best_lmp = best(rounds().filter_map(|r| lammps.get(&(r, peer_name))));
                    if let (Some(o), Some(l)) = (best(rates(name, 1).iter()), best_lmp) {
                        best_line(name, "1".into(), "ours_over_lammps_best_over_best", o / l);
                    }
                }
            } else if a.threads.contains(&1) {
                let v = rounds()
                    .filter_map(|r| Some(rate.get(&(r, *name, t))? / rate.get(&(r, *name, 1))?))
                    .collect();
                line(name, t.to_string(), "speed_up_over_1_thread", v);
                if let (Some(b2), Some(b1)) =
                    (best(rates(name, t).iter()), best(rates(name, 1).iter()))
                {
                    best_line(name, t.to_string(), "speed_up_best_over_best", b2 / b1);
                }
            }
        }
    }
    for name in structures.iter().map(|&w| peer_name(w)) {
        let v = rounds()
            .filter_map(|r| lammps.get(&(r, name)).copied())
            .collect();
        line(
            &format!("LAMMPS {name}"),
            "1".into(),
            "particle_steps_per_s",
            v,
        );
    }
    if lmp.is_none() {
        println!("(LAMMPS is not measured: give --lammps PATH or set FERTIBOND_LMP; the peer README's figures: 1.17-1.23 M particle-steps/s at R=0.5 and 1.04-1.05 M at R=0.3 on one core)");
    }
    Ok(ExitCode::SUCCESS)
}
