//! `fertibond convergence`: arguments to a study, its runs through a
//! campaign in `OUT/campaign`, the analysis written and the verdicts
//! printed (see `fertibond::study::convergence`).
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use fertibond::study::convergence::{self, StudyConfig, StudyResult};

use super::simulate::Preset;

/// Which factors to halve.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Study {
    /// The time step (fraction of the critical time, or a fixed step).
    Dt,
    /// The top-plate speed.
    Speed,
    /// Both (one shared base run per seed).
    Both,
}

/// Arguments of `fertibond convergence`.
#[derive(Debug, clap::Args)]
pub struct ConvergenceArgs {
    /// TOML config of the base run (as `fertibond simulate --config`);
    /// replaces the preset. Its packing must be random.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Starting preset when no `--config` is given.
    #[arg(long, value_enum, default_value = "paper")]
    preset: Preset,
    /// Packing seeds: numbers and ranges, e.g. `1-16` or `1-4,9`.
    #[arg(long, default_value = "1-16")]
    seeds: String,
    /// Which factors to halve.
    #[arg(long, value_enum, default_value = "both")]
    study: Study,
    /// Levels per factor: 2 (X, X/2) or 3 (X, X/2, X/4).
    #[arg(long, default_value_t = 2)]
    levels: usize,
    /// Levels of the time-step study (overrides `--levels`).
    #[arg(long)]
    dt_levels: Option<usize>,
    /// Levels of the speed study (overrides `--levels`).
    #[arg(long)]
    speed_levels: Option<usize>,
    /// Verdict threshold of the time-step study (%).
    #[arg(long, default_value_t = 1.0)]
    dt_threshold_pct: f64,
    /// Verdict threshold of the speed study (%).
    #[arg(long, default_value_t = 2.0)]
    speed_threshold_pct: f64,
    /// Runs in parallel (each run single-threaded; 0: one per core).
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Output directory (runs.csv, summary.json, report.md, convergence.svg;
    /// the runs themselves are a campaign in `OUT/campaign`, which a study
    /// started again with the same settings resumes).
    #[arg(long)]
    out: PathBuf,
    /// Base top-plate speed (mm/s).
    #[arg(long)]
    speed_mm_per_s: Option<f64>,
    /// Base time step as a fraction of the critical time.
    #[arg(long)]
    timestep_fraction: Option<f64>,
    /// Maximum travel (mm).
    #[arg(long)]
    max_travel_mm: Option<f64>,
    /// Sphere radius (mm).
    #[arg(long)]
    radius_mm: Option<f64>,
    /// Redo the analysis from this `runs.csv` of the same study (same
    /// seeds, levels and base) instead of running; it must hold every run.
    #[arg(long)]
    from_runs: Option<PathBuf>,
    /// Reuse the runs of earlier studies (their `runs.csv`; repeatable):
    /// a planned run whose seed, study, level, time-step fraction and plate
    /// speed match a successful row is taken from it instead of run again.
    /// The files must come from the same base configuration (preset or
    /// config and flags): `runs.csv` does not record the rest.
    #[arg(long, value_name = "RUNS_CSV")]
    reuse_runs: Vec<PathBuf>,
    /// Plan the study's campaign in `OUT/campaign` and stop: run it there
    /// (`fertibond campaign run --dir OUT/campaign`, or as a SLURM job array
    /// with `fertibond campaign slurm --dir OUT/campaign`), then give this
    /// command again without the flag to analyse.
    #[arg(long, conflicts_with = "from_runs")]
    plan_only: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// The study the arguments ask for: the base configuration (preset or
/// config file, then the flags), the seeds, factors, levels and thresholds.
fn study_config(a: &ConvergenceArgs) -> anyhow::Result<StudyConfig> {
    let mut base = super::simulate::base_config(
        a.config.as_deref(),
        a.preset,
        Path::new("data/peers/lammps/data"),
    )?;
    if let Some(v) = a.speed_mm_per_s {
        base.loading.plate_speed_mm_per_s = v;
    }
    if let Some(v) = a.timestep_fraction {
        base.time.timestep_fraction = v;
        base.time.timestep_s = None;
    }
    if let Some(v) = a.max_travel_mm {
        base.loading.max_travel_mm = v;
    }
    if let Some(v) = a.radius_mm {
        base.pellet.sphere_radius_mm = v;
    }
    for (flag, v) in [
        ("--levels", Some(a.levels)),
        ("--dt-levels", a.dt_levels),
        ("--speed-levels", a.speed_levels),
    ] {
        if let Some(v) = v {
            if !(2..=convergence::MAX_LEVELS).contains(&v) {
                anyhow::bail!(
                    "invalid `{flag}` = {v}: must be 2 or 3 (`--study` picks the factors to halve)"
                );
            }
        }
    }
    let seeds = convergence::parse_seeds(&a.seeds)?;
    let mut study = StudyConfig::new(base, seeds, a.levels);
    let (dt, sp) = match a.study {
        Study::Dt => (true, false),
        Study::Speed => (false, true),
        Study::Both => (true, true),
    };
    study.dt_levels = if dt {
        a.dt_levels.unwrap_or(a.levels)
    } else {
        0
    };
    study.speed_levels = if sp {
        a.speed_levels.unwrap_or(a.levels)
    } else {
        0
    };
    study.dt_threshold = a.dt_threshold_pct / 100.0;
    study.speed_threshold = a.speed_threshold_pct / 100.0;
    Ok(study)
}

/// Reads a `runs.csv`, naming the file in errors.
fn read_runs(path: &Path) -> anyhow::Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))
}

/// Runs `fertibond convergence`.
pub fn run(a: ConvergenceArgs) -> anyhow::Result<ExitCode> {
    let study = study_config(&a)?;
    let plan = study.plan()?;
    if let Some(path) = &a.from_runs {
        let runs = StudyResult::read_runs_csv(&study, &read_runs(path)?)
            .with_context(|| format!("in {}", path.display()))?;
        return finish(&study, StudyResult::analyse(&study, runs), &a.out);
    }
    let mut earlier = Vec::new();
    for path in &a.reuse_runs {
        earlier.extend(
            convergence::parse_runs_csv(&read_runs(path)?)
                .with_context(|| format!("in {}", path.display()))?,
        );
    }
    let reused = convergence::reuse_runs(&plan, &earlier);
    let dir = a.out.join("campaign");
    let campaign = convergence::plan_campaign(&study, &plan, &reused, &dir)
        .with_context(|| format!("planning the study's campaign in {}", dir.display()))?;
    let todo = convergence::to_run(&plan, &reused).len();
    let pending = match &campaign {
        Some(c) => c.pending()?.len(),
        None => 0,
    };
    eprintln!(
        "{} runs ({} seeds), {} reused from earlier runs.csv, {} to run, {} in parallel",
        plan.len(),
        study.seeds.len(),
        plan.len() - todo,
        pending,
        a.threads
    );
    if pending < todo {
        eprintln!(
            "resuming: {} of the study's runs already finished in {}",
            todo - pending,
            dir.display()
        );
    }
    if a.plan_only {
        println!(
            "planned {} ({pending} runs pending); run it with `fertibond campaign run --dir {0}` or `fertibond campaign slurm --dir {0}`, then give this command again without --plan-only",
            dir.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(c) = &campaign {
        c.run_pending(a.threads, a.quiet)?;
    }
    let runs = convergence::collect_runs(campaign.as_ref(), &plan, reused)?;
    finish(&study, StudyResult::analyse(&study, runs), &a.out)
}

/// Writes the outputs and prints the verdicts.
fn finish(study: &StudyConfig, result: StudyResult, out: &Path) -> anyhow::Result<ExitCode> {
    result
        .write(study, out)
        .with_context(|| format!("writing the study to {}", out.display()))?;
    for h in &result.halvings {
        let e = &h.y2;
        println!(
            "{}: Y2 change mean {:+.2} %, 95 % CI [{:+.2}, {:+.2}] % (n = {}), threshold +-{} %: {}; largest single packing {:.2} % (seed {})",
            h.label(),
            100.0 * e.mean,
            100.0 * e.ci_low,
            100.0 * e.ci_high,
            e.n,
            100.0 * h.threshold,
            h.verdict.text(),
            100.0 * e.max_abs,
            e.max_abs_seed.map_or("-".into(), |v| v.to_string()),
        );
    }
    let failed = result.failed();
    for r in &failed {
        eprintln!(
            "failed: seed {} {} level {}: {}",
            r.seed,
            r.study,
            r.level,
            r.error.as_deref().unwrap_or("?")
        );
    }
    println!("wrote {}", out.display());
    Ok(if failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
