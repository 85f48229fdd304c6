//! `fertibond bench`: arguments to a [`BenchPlan`], run, print (see
//! `fertibond::study::bench`).
use std::path::PathBuf;
use std::process::ExitCode;

use fertibond::study::bench::{self, BenchCase, BenchPlan, BenchRow};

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

/// Runs `fertibond bench`.
pub fn run(a: BenchArgs) -> anyhow::Result<ExitCode> {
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
