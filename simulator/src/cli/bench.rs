//! `fertibond bench`: arguments to a [`BenchPlan`], run, print (see
//! `fertibond::study::bench`); with `--campaign`, campaign throughput
//! (`fertibond::study::campaign_bench`).
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use fertibond::regen::Resolution;
use fertibond::study::bench::{self, BenchCase, BenchPlan, BenchRow};
use fertibond::study::campaign_bench;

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
    /// Measure campaign throughput instead of the engine: run the quick
    /// regeneration from scratch and compare its campaigns' wall time with
    /// their summed run time over the cores, and predict larger nodes.
    #[arg(long)]
    campaign: bool,
    /// Where `--campaign` regenerates (a new or empty directory; kept).
    /// Default: a temporary directory, removed afterwards.
    #[arg(long, requires = "campaign")]
    campaign_out: Option<PathBuf>,
    /// Threads of `--campaign`'s pool (0: all cores).
    #[arg(long, default_value_t = 0, requires = "campaign")]
    campaign_cores: usize,
    /// The resolution `--campaign` regenerates at (quick: the figure of
    /// VALIDATION.md; smoke: the machinery only, in seconds).
    #[arg(long, default_value = "quick", requires = "campaign")]
    campaign_resolution: String,
    /// Core counts for which `--campaign` predicts the wall time.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "32",
        requires = "campaign"
    )]
    model_cores: Vec<usize>,
}

/// Runs `fertibond bench --campaign`.
fn run_campaign(a: BenchArgs) -> anyhow::Result<ExitCode> {
    let cores = match a.campaign_cores {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    let (out, scratch) = match a.campaign_out {
        Some(d) => (d, None),
        None => {
            let t = tempfile::Builder::new()
                .prefix("fertibond-bench-campaign-")
                .tempdir()?;
            (t.path().to_path_buf(), Some(t))
        }
    };
    let plan = campaign_bench::CampaignBenchPlan {
        out,
        data_dir: super::regenerate::default_data_dir(),
        cores,
        model_cores: a.model_cores,
        resolution: Resolution::named(&a.campaign_resolution).with_context(|| {
            format!(
                "unknown --campaign-resolution {:?}: use quick, full or smoke",
                a.campaign_resolution
            )
        })?,
    };
    plan.validate()?;
    eprintln!(
        "campaign throughput: the quick regeneration from scratch in {} on {cores} thread(s) (load average before: {})",
        plan.out.display(),
        bench::load_average().map_or("n/a".into(), |l| format!("{l:.2}"))
    );
    let b = campaign_bench::run(&plan)
        .with_context(|| format!("regenerating into {}", plan.out.display()))?;
    for line in campaign_bench::lines(&b, &plan.model_cores) {
        println!("{line}");
    }
    println!(
        "campaign_summary,load_1min_after,{}",
        bench::load_average().map_or("n/a".into(), |l| format!("{l:.2}"))
    );
    drop(scratch);
    Ok(ExitCode::SUCCESS)
}

/// Runs `fertibond bench`.
pub fn run(a: BenchArgs) -> anyhow::Result<ExitCode> {
    if a.campaign {
        return run_campaign(a);
    }
    let plan = BenchPlan {
        steps: a.steps,
        peer_data: super::shipped_fallback(&a.peer_data),
        threads: a.threads,
        lammps: a
            .lammps
            .or_else(|| std::env::var_os("FERTIBOND_LMP").map(PathBuf::from)),
        rounds: a.rounds,
        cases: a.cases,
    };
    plan.validate()?;
    eprintln!(
        "built for vector features: {} (from the build's target-cpu: native by .cargo/config.toml unless RUSTFLAGS overrides it; figures of builds for other features are not comparable)",
        bench::built_vector_features()
    );
    eprintln!(
        "{} round(s) of {} steps per case{}",
        plan.rounds,
        plan.steps,
        if plan.lammps.is_some() {
            ", LAMMPS timed in every round"
        } else {
            ""
        }
    );
    println!("{}", bench::ROWS_HEADER);
    let result = bench::run(&plan, &mut |row: &BenchRow| println!("{}", row.csv_line()))?;
    println!();
    println!("{}", bench::SUMMARY_HEADER);
    for row in result.summary() {
        println!("{}", row.csv_line());
    }
    if plan.lammps.is_none() {
        println!("(LAMMPS is not measured: give --lammps PATH or set FERTIBOND_LMP; the peer README's figures: 1.17-1.23 M particle-steps/s at R=0.5 and 1.04-1.05 M at R=0.3 on one core)");
    }
    Ok(ExitCode::SUCCESS)
}
