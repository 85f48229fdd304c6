//! `fertibond edem-parity`: arguments to [`ParityOptions`], run, print (see
//! `fertibond::study::edem_parity`).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use fertibond::study::convergence::parse_seeds;
use fertibond::study::edem_parity::{self, ParityOptions};

use super::simulate::{shipped_base_config, Preset};

/// Arguments of `fertibond edem-parity`.
#[derive(Debug, clap::Args)]
pub struct EdemParityArgs {
    /// Output directory: parity.csv, summary.json, report.md, the parity
    /// plots, and the resumable campaign under campaign/.
    #[arg(long)]
    out: PathBuf,
    /// The construction to test when no `--config` is given.
    #[arg(long, value_enum, default_value = "paper")]
    preset: Preset,
    /// TOML config of the construction (tables `pellet`, `bond`, `contact`,
    /// `loading`, `time`); A..E and the packing seed are set per run.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Packing seeds per point: numbers and ranges, e.g. `1-4` or `1,3`.
    #[arg(long, default_value = "1-2")]
    seeds: String,
    /// The paper's tables to run (of 4, 6, 7).
    #[arg(long, value_delimiter = ',', default_value = "4,6,7")]
    tables: Vec<u8>,
    /// Runs at a time.
    #[arg(long, default_value_t = std::thread::available_parallelism().map_or(1, |n| n.get()))]
    threads: usize,
    /// The repository's data directory.
    #[arg(long, default_value = "data")]
    data: PathBuf,
    /// Plan the campaign (for `fertibond campaign slurm --dir OUT/campaign`)
    /// and run nothing.
    #[arg(long)]
    plan_only: bool,
    /// Replan over a campaign planned with other settings.
    #[arg(long)]
    force: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Runs `fertibond edem-parity`.
pub fn run(a: EdemParityArgs) -> anyhow::Result<ExitCode> {
    let base = shipped_base_config(a.config.as_deref(), a.preset)?;
    let base_name = match &a.config {
        Some(p) => p.display().to_string(),
        None => format!("preset {:?}", a.preset).to_lowercase(),
    };
    let opts = ParityOptions {
        out: a.out.clone(),
        data_dir: super::shipped_fallback(&a.data),
        base,
        base_name,
        seeds: parse_seeds(&a.seeds)?,
        tables: a.tables,
        threads: a.threads,
        plan_only: a.plan_only,
        force: a.force,
        quiet: a.quiet,
    };
    let Some(parity) = edem_parity::run(&opts).context("fertibond edem-parity")? else {
        eprintln!(
            "planned {}; run it with `fertibond campaign run --dir {0}` or script it with `fertibond campaign slurm`",
            a.out.join("campaign").display()
        );
        return Ok(ExitCode::SUCCESS);
    };
    println!("table,points,mean_abs_Y2_error_pct,max_abs_Y2_error_pct,worst,Y2_bias_pct,mean_abs_Y1_error_pct,Y1_bias_pct");
    for t in &parity.tables {
        println!(
            "{},{},{:.2},{:.2},{},{:+.2},{:.2},{:+.2}",
            t.label(),
            t.points,
            t.mean_abs_y2_error_pct,
            t.max_abs_y2_error_pct,
            t.worst_y2,
            t.y2_bias_pct,
            t.mean_abs_y1_error_pct,
            t.y1_bias_pct
        );
    }
    if let Some(rows) = &parity.screening {
        let sig: Vec<&str> = rows
            .iter()
            .filter(|r| r.ours_p.is_some_and(|p| p < edem_parity::ALPHA))
            .map(|r| r.factor.as_str())
            .collect();
        println!(
            "screening: significant Y2 factors (ours): {}",
            sig.join(", ")
        );
    }
    eprintln!("report: {}", a.out.join("report.md").display());
    Ok(ExitCode::SUCCESS)
}
