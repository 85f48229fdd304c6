//! `fertibond campaign plan|run|run-one|collect|slurm`.
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use fertibond::campaign::{self, Campaign, RunStatus, SlurmOptions};
use fertibond::regen;

/// Arguments of `fertibond campaign`.
#[derive(Debug, clap::Args)]
pub struct CampaignArgs {
    #[command(subcommand)]
    cmd: CampaignCmd,
}

#[derive(Debug, clap::Subcommand)]
enum CampaignCmd {
    /// Plan the screening campaign (the Plackett-Burman stage of `regenerate`) into DIR.
    Plan {
        /// Campaign directory.
        #[arg(long)]
        dir: PathBuf,
        /// Resolution: quick, full or smoke.
        #[arg(long, default_value = "quick")]
        resolution: String,
        /// Packing seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Material file (TOML); default: data/measured tables.
        #[arg(long)]
        material: Option<PathBuf>,
        /// The repository's data directory.
        #[arg(long)]
        data: Option<PathBuf>,
        /// Replan over a campaign with other settings.
        #[arg(long)]
        force: bool,
    },
    /// Run every pending spec of DIR in-process (rayon), then collect.
    Run {
        /// Campaign directory.
        #[arg(long)]
        dir: PathBuf,
        /// Worker threads (0: all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Run one spec (DIR/runs/ID/spec.json) unless its result exists.
    RunOne {
        /// The spec file.
        spec: PathBuf,
    },
    /// Aggregate DIR's results into DIR/results.csv and report failures.
    Collect {
        /// Campaign directory.
        #[arg(long)]
        dir: PathBuf,
    },
    /// Write a SLURM job-array script for DIR's specs.
    Slurm {
        /// Campaign directory.
        #[arg(long)]
        dir: PathBuf,
        /// Where to write it (default: DIR/slurm.sh).
        #[arg(long)]
        out: Option<PathBuf>,
        /// The fertibond binary on the cluster (written as one shell word,
        /// quoted where needed: give the path itself, shell variables such
        /// as `$HOME` are not expanded).
        #[arg(long, default_value = "fertibond")]
        binary: String,
        /// Time limit per task, in a SLURM form: MM, MM:SS, HH:MM:SS, D-HH,
        /// D-HH:MM or D-HH:MM:SS.
        #[arg(long, default_value = "01:00:00")]
        time: String,
        /// Most tasks at once (at least 1; default: no limit).
        #[arg(long)]
        max_parallel: Option<usize>,
        /// SLURM partition (letters, digits, `_`, `-`, `.`; a comma-separated
        /// list for several).
        #[arg(long)]
        partition: Option<String>,
    },
}

/// Runs `fertibond campaign`.
pub fn run(a: CampaignArgs) -> anyhow::Result<ExitCode> {
    match a.cmd {
        CampaignCmd::Plan {
            dir,
            resolution,
            seed,
            material,
            data,
            force,
        } => {
            let res = regen::Resolution::named(&resolution).with_context(|| {
                format!("unknown resolution {resolution:?}: use quick, full or smoke")
            })?;
            let data = data.unwrap_or_else(super::regenerate::default_data_dir);
            let c = regen::plan_screening(&dir, &data, material.as_deref(), &res, seed, force)
                .with_context(|| format!("planning {}", dir.display()))?;
            println!(
                "planned {} runs in {} (settings hash {})",
                c.index.runs.len(),
                dir.display(),
                c.index.settings_hash
            );
            Ok(ExitCode::SUCCESS)
        }
        CampaignCmd::Run {
            dir,
            threads,
            quiet,
        } => {
            let c = Campaign::open(&dir)?;
            let n = c.run_pending(threads, quiet)?;
            let recs = campaign::collect(&c)?;
            let failed = report(&recs);
            report_unreadable(&c, &recs);
            println!("{n} runs done now; {}", dir.join("results.csv").display());
            Ok(if failed > 0 {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            })
        }
        CampaignCmd::RunOne { spec } => {
            let r =
                campaign::run_one(&spec).with_context(|| format!("running {}", spec.display()))?;
            match r.status {
                RunStatus::Ok => {
                    match r.peak_load_n {
                        Some(y2) => println!("{}: Y2 = {y2} N", r.id),
                        None => println!("{}: finished, but its result records no Y2", r.id),
                    }
                    Ok(ExitCode::SUCCESS)
                }
                RunStatus::Failed => {
                    eprintln!("{}: failed: {}", r.id, r.error.unwrap_or_default());
                    Ok(ExitCode::from(2))
                }
            }
        }
        CampaignCmd::Collect { dir } => {
            let c = Campaign::open(&dir)?;
            let recs = campaign::collect(&c)?;
            let pending = recs.iter().filter(|(_, r)| r.is_none()).count();
            let failed = report(&recs);
            let unreadable = report_unreadable(&c, &recs);
            let unreadable = if unreadable > 0 {
                format!(" ({unreadable} with an unreadable result.json)")
            } else {
                String::new()
            };
            println!(
                "{}: {} runs, {pending} pending{unreadable}, {failed} failed",
                dir.join("results.csv").display(),
                recs.len()
            );
            Ok(if pending + failed > 0 {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            })
        }
        CampaignCmd::Slurm {
            dir,
            out,
            binary,
            time,
            max_parallel,
            partition,
        } => {
            let c = Campaign::open(&dir)?;
            let text = campaign::try_slurm_script(
                &c,
                &SlurmOptions {
                    binary,
                    time_limit: time,
                    max_parallel,
                    partition,
                },
            )?;
            let out = out.unwrap_or_else(|| dir.join("slurm.sh"));
            campaign::store::atomic_write(&out, text.as_bytes())?;
            println!("wrote {}", out.display());
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// Says, per run without a finished result, when its `result.json` exists
/// but cannot be read (it counts as pending and runs again); returns how
/// many.
fn report_unreadable(
    c: &Campaign,
    recs: &[(campaign::RunSpec, Option<campaign::RunRecord>)],
) -> usize {
    let mut n = 0;
    for (s, _) in recs.iter().filter(|(_, r)| r.is_none()) {
        if let Some(why) = c.unreadable_result(s) {
            n += 1;
            eprintln!("run {}: unreadable result, counted as pending: {why}", s.id);
        }
    }
    n
}

fn report(recs: &[(campaign::RunSpec, Option<campaign::RunRecord>)]) -> usize {
    let mut failed = 0;
    for r in recs.iter().filter_map(|(_, r)| r.as_ref()) {
        if r.status == RunStatus::Failed {
            failed += 1;
            eprintln!("run {} failed: {}", r.id, r.error.as_deref().unwrap_or("?"));
        }
    }
    failed
}
