//! `fertibond edem-calibrate`: arguments to [`CalibrationOptions`], run,
//! print (see `fertibond::study::edem_calibration`).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use fertibond::study::convergence::parse_seeds;
use fertibond::study::edem_calibration::{self, CalibrationOptions, GridAxis};

use super::simulate::{shipped_base_config, Preset};

/// Arguments of `fertibond edem-calibrate`.
#[derive(Debug, clap::Args)]
pub struct EdemCalibrateArgs {
    /// Output directory (calibration.csv, best.toml, report.md, and one
    /// resumable campaign per candidate).
    #[arg(long)]
    out: PathBuf,
    /// The base construction when no `--config` is given.
    #[arg(long, value_enum, default_value = "paper")]
    preset: Preset,
    /// TOML config of the base construction.
    #[arg(long)]
    config: Option<PathBuf>,
    /// A grid axis `KEY=V1,V2,...` over a dotted config key (repeat for
    /// more axes; candidates are their full factorial), e.g.
    /// `--grid pellet.bond_distance_factor=1.05,1.1,1.15`.
    #[arg(long)]
    grid: Vec<String>,
    /// Packing seeds per point: numbers and ranges.
    #[arg(long, default_value = "1-2")]
    seeds: String,
    /// Tables the construction is fitted to.
    #[arg(long, value_delimiter = ',', default_value = "4,6")]
    fit_tables: Vec<u8>,
    /// Tables held out (run once with the best construction; `none` for none).
    #[arg(long, default_value = "7")]
    holdout_tables: String,
    /// Runs at a time.
    #[arg(long, default_value_t = std::thread::available_parallelism().map_or(1, |n| n.get()))]
    threads: usize,
    /// The repository's data directory.
    #[arg(long, default_value = "data")]
    data: PathBuf,
    /// Replan campaigns planned with other settings.
    #[arg(long)]
    force: bool,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

/// Runs `fertibond edem-calibrate`.
pub fn run(a: EdemCalibrateArgs) -> anyhow::Result<ExitCode> {
    let base = shipped_base_config(a.config.as_deref(), a.preset)?;
    let grid = a
        .grid
        .iter()
        .map(|g| GridAxis::parse(g))
        .collect::<Result<Vec<_>, _>>()?;
    let holdout_tables = if a.holdout_tables.trim() == "none" {
        Vec::new()
    } else {
        a.holdout_tables
            .split(',')
            .map(|t| {
                t.trim().parse::<u8>().with_context(|| {
                    format!(
                        "--holdout-tables {:?}: not a table number",
                        a.holdout_tables
                    )
                })
            })
            .collect::<anyhow::Result<Vec<u8>>>()?
    };
    if let Some(t) = holdout_tables.iter().find(|t| a.fit_tables.contains(t)) {
        anyhow::bail!("table {t} is both a fit table and a hold-out table: a hold-out must be unseen by the fit");
    }
    let opts = CalibrationOptions {
        out: a.out.clone(),
        data_dir: super::shipped_fallback(&a.data),
        base,
        grid,
        seeds: parse_seeds(&a.seeds)?,
        fit_tables: a.fit_tables,
        holdout_tables,
        threads: a.threads,
        force: a.force,
        quiet: a.quiet,
    };
    let cal = edem_calibration::run(&opts).context("fertibond edem-calibrate")?;
    println!("rank,candidate,gap_mm,Y2_mean_abs_error_pct,Y1_mean_abs_error_pct,score");
    for (i, (c, s)) in cal.ranked.iter().enumerate() {
        println!(
            "{},{},{:.2},{:.2},{:.2},{:.2}",
            i + 1,
            c.name,
            s.gap_mm,
            s.y2_mean_abs_error_pct,
            s.y1_mean_abs_error_pct,
            s.total
        );
    }
    if let Some(h) = &cal.holdout {
        for t in &h.tables {
            println!(
                "holdout table {}: mean abs. Y2 error {:.2} %, Y1 {:.2} %",
                t.label(),
                t.mean_abs_y2_error_pct,
                t.mean_abs_y1_error_pct
            );
        }
    }
    eprintln!("best construction: {}", a.out.join("best.toml").display());
    Ok(ExitCode::SUCCESS)
}
