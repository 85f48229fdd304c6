//! `fertibond convergence`: the paired, ensemble time-step and speed study
//! (see `fertibond::dem::convergence`).
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use fertibond::dem::convergence::{self, StudyConfig, StudyResult};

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
    /// Output directory (runs.csv, summary.json, report.md, convergence.svg).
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
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Runs `fertibond convergence`.
pub fn run(a: ConvergenceArgs) -> anyhow::Result<ExitCode> {
    let mut base = super::simulate::base_config(
        a.config.as_deref(),
        a.preset,
        std::path::Path::new("data/peers/lammps/data"),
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
    let specs = study.plan()?;
    if let Some(path) = &a.from_runs {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let runs = StudyResult::read_runs_csv(&study, &text)
            .with_context(|| format!("in {}", path.display()))?;
        return finish(&study, StudyResult::analyse(&study, runs), &a.out);
    }
    let mut earlier = Vec::new();
    for path in &a.reuse_runs {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        earlier.extend(
            convergence::parse_runs_csv(&text).with_context(|| format!("in {}", path.display()))?,
        );
    }
    let reused = convergence::reuse_runs(&specs, &earlier);
    let todo: Vec<convergence::RunSpec> = specs
        .iter()
        .zip(&reused)
        .filter(|(_, r)| r.is_none())
        .map(|(s, _)| s.clone())
        .collect();
    eprintln!(
        "{} runs ({} seeds), {} reused from earlier runs.csv, {} to run, {} in parallel",
        specs.len(),
        study.seeds.len(),
        specs.len() - todo.len(),
        todo.len(),
        a.threads
    );
    let bar = if a.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(todo.len() as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "convergence [{elapsed_precise}] {bar:30} {pos}/{len} runs, ETA {eta}  {msg}",
        ) {
            b.set_style(style);
        }
        b
    };
    // every finished run goes to runs.partial.csv at once, so that a study
    // cut short loses nothing: rerun it with --reuse-runs on that file
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let partial_path = a.out.join("runs.partial.csv");
    let partial = std::sync::Mutex::new(
        std::fs::File::create(&partial_path)
            .with_context(|| format!("creating {}", partial_path.display()))?,
    );
    {
        use std::io::Write;
        let mut f = partial
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        f.write_all(convergence::RUNS_CSV_HEADER.as_bytes())
            .with_context(|| format!("writing {}", partial_path.display()))?;
    }
    let done = |r: &convergence::RunRecord| {
        {
            use std::io::Write;
            let mut f = partial
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            if let Err(e) = f.write_all(r.csv_row().as_bytes()).and_then(|_| f.flush()) {
                bar.println(format!("cannot append to {}: {e}", partial_path.display()));
            }
        }
        match &r.error {
            Some(e) => bar.println(format!(
                "run seed {} {} level {} failed: {e}",
                r.seed, r.study, r.level
            )),
            None => bar.set_message(format!(
                "seed {} {} {}: Y2 {:.2} N",
                r.seed,
                r.study,
                r.level,
                r.y2_n.unwrap_or(f64::NAN)
            )),
        }
        bar.inc(1);
    };
    let mut fresh = convergence::run_all(&todo, a.threads, &done)?.into_iter();
    bar.finish_and_clear();
    // back into plan order
    let runs = reused
        .into_iter()
        .map(|r| r.or_else(|| fresh.next()))
        .collect::<Option<Vec<_>>>()
        .context("internal: fewer fresh runs than planned")?;
    let code = finish(&study, StudyResult::analyse(&study, runs), &a.out)?;
    // runs.csv now holds every run
    let _ = std::fs::remove_file(&partial_path);
    Ok(code)
}

/// Writes the outputs and prints the verdicts.
fn finish(
    study: &StudyConfig,
    result: StudyResult,
    out: &std::path::Path,
) -> anyhow::Result<ExitCode> {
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
