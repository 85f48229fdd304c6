//! `fertibond regenerate`: the calibration chain end to end.
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use fertibond::regen::{self, RegenOptions, Resolution};

/// Arguments of `fertibond regenerate`.
#[derive(Debug, clap::Args)]
pub struct RegenerateArgs {
    /// Coarse but real resolution (CI; about 6 s per run on one core).
    #[arg(long, conflicts_with_all = ["full", "resolution"])]
    quick: bool,
    /// Publication-quality resolution (R = 0.4 mm spheres, 50 mm/s).
    #[arg(long, conflicts_with = "resolution")]
    full: bool,
    /// A named resolution: quick, full, or smoke (machinery tests only; not physical).
    #[arg(long)]
    resolution: Option<String>,
    /// Output directory (campaigns, report.md, figures, coefficients).
    #[arg(long)]
    out: PathBuf,
    /// Measured data (the measured-data format, data/README.md: sample_id,
    /// moisture_content_pct, max_load_N and optional columns). Default: Table 9.
    #[arg(long)]
    measured: Option<PathBuf>,
    /// Material file (TOML, Tables 1 and 2; see data/material/README.md).
    /// Default: data/measured/table1 + table2.
    #[arg(long)]
    material: Option<PathBuf>,
    /// Packing seed of the design pellet (validation uses seed+1..).
    #[arg(long, default_value_t = regen::DEFAULT_SEED)]
    seed: u64,
    /// Significance level of the screening.
    #[arg(long, default_value_t = regen::DEFAULT_ALPHA)]
    alpha: f64,
    /// Moisture (%) whose measured load is the steepest-ascent target: a
    /// measured level, to 0.5 %.
    #[arg(long, default_value_t = regen::DEFAULT_TARGET_MOISTURE_PCT)]
    target_moisture: f64,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// The repository's data directory.
    #[arg(long)]
    data: Option<PathBuf>,
    /// Replan campaigns whose settings changed (finished runs with unchanged specs are kept).
    #[arg(long)]
    force: bool,
    /// Plan the next stage's campaign and stop (for cluster use), instead of running it.
    #[arg(long)]
    plan_only: bool,
    /// No progress bars or stage lines.
    #[arg(long)]
    quiet: bool,
    /// Run every simulation on the EDEM-equivalent pellet (`--preset edem`
    /// of `simulate`: EDEM's separation rule, the calibrated plate gap).
    #[arg(long)]
    edem: bool,
}

/// Finds `data/` from the working directory or the source tree.
pub fn default_data_dir() -> PathBuf {
    let here = PathBuf::from("data");
    if here.join("paper-simulation").is_dir() {
        return here;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data")
}

/// Resolves the resolution flags.
pub fn resolution(quick: bool, full: bool, named: Option<&str>) -> anyhow::Result<Resolution> {
    if full {
        return Ok(Resolution::full());
    }
    if quick {
        return Ok(Resolution::quick());
    }
    match named {
        None => Ok(Resolution::quick()),
        Some(n) => Resolution::named(n)
            .with_context(|| format!("unknown resolution {n:?}: use quick, full or smoke")),
    }
}

/// Runs `fertibond regenerate`.
pub fn run(a: RegenerateArgs) -> anyhow::Result<ExitCode> {
    let opts = RegenOptions {
        out: a.out.clone(),
        data_dir: a.data.unwrap_or_else(default_data_dir),
        measured: a.measured,
        material: a.material,
        seed: a.seed,
        resolution: Resolution {
            edem_rules: a.edem,
            ..resolution(a.quick, a.full, a.resolution.as_deref())?
        },
        alpha: a.alpha,
        target_moisture_pct: a.target_moisture,
        threads: a.threads,
        force: a.force,
        quiet: a.quiet,
        plan_only: a.plan_only,
    };
    match regen::regenerate(&opts) {
        Ok(g) => {
            println!("report: {}", a.out.join("report.md").display());
            println!(
                "mean validation error {:.2} % (paper 1.98 %); BBD R² {:.4}; significant: {}",
                100.0 * g.mean_relative_error,
                g.bbd.y2_full.r2,
                g.screening
                    .factors
                    .iter()
                    .filter(|f| f.significant)
                    .map(|f| f.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            Ok(ExitCode::SUCCESS)
        }
        Err(e @ regen::RegenError::Planned { .. }) => {
            println!("{e}");
            Ok(ExitCode::from(3))
        }
        Err(e) => {
            Err(anyhow::Error::new(e).context(format!("regenerating into {}", a.out.display())))
        }
    }
}
