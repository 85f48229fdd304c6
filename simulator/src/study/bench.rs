//! `fertibond bench`: engine throughput, in particle-steps/s and
//! bond-steps/s of the intact phase of a compression run (the plates move,
//! no bond has broken yet), and its ratio to the LAMMPS peer.
//!
//! The machine this runs on may be shared: its wall clock can scatter by
//! 1.5-2x between consecutive runs. So every case (and LAMMPS) is timed
//! once per round, the rounds interleave the codes, and the summary gives
//! the median and the range over rounds of each figure and of each ratio
//! formed *within* a round (ours against LAMMPS, two threads against one),
//! and the same ratios of the best (fastest) round of each code or thread
//! count (`*_best_over_best`, one value in all three columns): a busy
//! machine only ever slows a run down, so the fastest round is the least
//! disturbed one, as in hyperfine's `min`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::lammps::{self, peer_data_file, peer_name, LammpsError};
use crate::dem::{
    BondKinematics, CompressionConfig, CompressionTest, DemError, LeverArms, PeerStructure, System,
};

/// Errors of a benchmark.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A setting is outside its range (named as `fertibond bench`'s flag).
    #[error("{flag} must {limit}")]
    Invalid {
        /// The flag (`--rounds`, ...).
        flag: &'static str,
        /// The limit and the value given.
        limit: String,
    },
    /// The engine refused or failed a case.
    #[error(transparent)]
    Dem(#[from] DemError),
    /// LAMMPS could not be timed.
    #[error(transparent)]
    Lammps(#[from] LammpsError),
}

/// One benchmark figure.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchFigure {
    /// Case label.
    pub case: String,
    /// Threads.
    pub threads: usize,
    /// Spheres.
    pub spheres: usize,
    /// Bonds.
    pub bonds: usize,
    /// Steps timed.
    pub steps: u64,
    /// Time step (s).
    pub dt_s: f64,
    /// Wall time of the timed steps (s).
    pub seconds: f64,
    /// Particle-steps per second.
    pub particle_steps_per_s: f64,
    /// Bond-steps per second.
    pub bond_steps_per_s: f64,
}

/// Times `steps` steps of `config` on `threads` threads (after 200 warm-up
/// steps); `threads > 1` times the two-thread split.
pub fn measure(
    case: &str,
    mut config: CompressionConfig,
    threads: usize,
    steps: u64,
) -> Result<BenchFigure, DemError> {
    config.threads = threads;
    let t = CompressionTest::new(config)?;
    let mut sys = t.system().clone();
    // threads > 1: measure the two-thread split itself (a run would switch
    // to the serial path where that is measured faster)
    sys.split_choice.force_split = threads > 1;
    let go = |sys: &mut System| -> Result<f64, DemError> {
        sys.run(200)?;
        let s = std::time::Instant::now();
        sys.run(steps)?;
        Ok(s.elapsed().as_secs_f64())
    };
    #[cfg(feature = "parallel")]
    let seconds = {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build()
            .map_err(|e| DemError::invalid("threads", threads, &e.to_string()))?;
        pool.install(|| go(&mut sys))?
    };
    #[cfg(not(feature = "parallel"))]
    let seconds = go(&mut sys)?;
    let n = sys.particles.len();
    let nb = sys.bonds.len();
    Ok(BenchFigure {
        case: case.to_string(),
        threads,
        spheres: n,
        bonds: nb,
        steps,
        dt_s: sys.params.dt,
        seconds,
        particle_steps_per_s: n as f64 * steps as f64 / seconds,
        bond_steps_per_s: nb as f64 * steps as f64 / seconds,
    })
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

impl BenchCase {
    /// Every case, in the order they are timed and reported.
    pub const ALL: [BenchCase; 5] = [
        BenchCase::R05,
        BenchCase::R03,
        BenchCase::R05LammpsKinematics,
        BenchCase::R03LammpsKinematics,
        BenchCase::Default,
    ];

    /// Its name in the output.
    pub fn name(self) -> &'static str {
        match self {
            BenchCase::R05 => "peer R=0.5 mm",
            BenchCase::R03 => "peer R=0.3 mm",
            BenchCase::R05LammpsKinematics => "peer R=0.5 mm, LAMMPS kinematics (preset)",
            BenchCase::R03LammpsKinematics => "peer R=0.3 mm, LAMMPS kinematics (preset)",
            BenchCase::Default => "default pellet",
        }
    }

    /// The peer structure it shares with LAMMPS, if any.
    pub fn peer(self) -> Option<PeerStructure> {
        match self {
            BenchCase::R05 | BenchCase::R05LammpsKinematics => Some(PeerStructure::R05),
            BenchCase::R03 | BenchCase::R03LammpsKinematics => Some(PeerStructure::R03),
            BenchCase::Default => None,
        }
    }

    /// Its configuration, the peer structures read from `peer_data`. The
    /// `r05`/`r03` cases time our own (incremental) bond law on the peer's
    /// structure and step; the LAMMPS kinematics of the peer preset are
    /// timed as cases of their own.
    pub fn config(self, peer_data: &Path) -> CompressionConfig {
        match self.peer() {
            Some(w) => {
                let mut c = CompressionConfig::lammps_peer(w, peer_data_file(peer_data, w));
                if matches!(self, BenchCase::R05 | BenchCase::R03) {
                    c.bond.kinematics = BondKinematics::Incremental;
                    c.contact.lever_arms = LeverArms::ContactPoint;
                }
                c
            }
            None => CompressionConfig::default(),
        }
    }
}

/// What to time.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchPlan {
    /// Steps to time per case (at least 1).
    pub steps: u64,
    /// The peer's data directory (the deck `in.pellet` is in its parent).
    pub peer_data: PathBuf,
    /// Thread counts to measure (each at least 1).
    pub threads: Vec<usize>,
    /// The LAMMPS binary to time in every round, if any.
    pub lammps: Option<PathBuf>,
    /// Rounds (at least 1).
    pub rounds: u32,
    /// Cases to time (empty: all), timed in [`BenchCase::ALL`]'s order.
    pub cases: Vec<BenchCase>,
}

impl BenchPlan {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), BenchError> {
        if self.rounds == 0 {
            return Err(BenchError::Invalid {
                flag: "--rounds",
                limit: "be at least 1 (got 0)".into(),
            });
        }
        if self.steps == 0 {
            return Err(BenchError::Invalid {
                flag: "--steps",
                limit: "be at least 1 (got 0): a rate needs timed steps".into(),
            });
        }
        if self.threads.is_empty() || self.threads.contains(&0) {
            return Err(BenchError::Invalid {
                flag: "--threads",
                limit: format!("list thread counts of at least 1 (got {:?})", self.threads),
            });
        }
        Ok(())
    }

    /// The cases to time, in order.
    pub fn cases(&self) -> Vec<BenchCase> {
        BenchCase::ALL
            .into_iter()
            .filter(|k| self.cases.is_empty() || self.cases.contains(k))
            .collect()
    }

    /// The peer structures the chosen cases share with LAMMPS.
    pub fn structures(&self) -> Vec<PeerStructure> {
        let cases = self.cases();
        [PeerStructure::R05, PeerStructure::R03]
            .into_iter()
            .filter(|w| cases.iter().any(|c| c.peer() == Some(*w)))
            .collect()
    }
}

/// The header of the per-round rows.
pub const ROWS_HEADER: &str =
    "round,code,case,threads,spheres,bonds,dt_s,steps,seconds,particle_steps_per_s,bond_steps_per_s";

/// The header of the summary rows.
pub const SUMMARY_HEADER: &str = "summary,case,threads,figure,median,min,max,rounds";

/// One timing of one round.
#[derive(Debug, Clone)]
pub enum BenchRow {
    /// Our engine on a case.
    Ours {
        /// Round (from 1).
        round: u32,
        /// The figure.
        figure: BenchFigure,
    },
    /// LAMMPS on a peer structure.
    Lammps {
        /// Round (from 1).
        round: u32,
        /// The structure's case name.
        name: &'static str,
        /// Steps timed.
        steps: u64,
        /// The timing.
        timing: lammps::LammpsTiming,
    },
}

impl BenchRow {
    /// The row as a line of [`ROWS_HEADER`]'s columns.
    pub fn csv_line(&self) -> String {
        match self {
            BenchRow::Ours { round, figure: f } => format!(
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
            ),
            BenchRow::Lammps {
                round,
                name,
                steps,
                timing,
            } => format!(
                "{round},lammps,{name},1,,,,{steps},{:.3},{:.4e},",
                timing.seconds, timing.particle_steps_per_s
            ),
        }
    }
}

/// The rates of every round.
#[derive(Debug, Clone, Default)]
pub struct BenchResult {
    /// The plan's rounds.
    pub rounds: u32,
    /// The cases timed, in order.
    pub cases: Vec<BenchCase>,
    /// The thread counts timed.
    pub threads: Vec<usize>,
    /// The peer structures the cases share with LAMMPS.
    pub structures: Vec<PeerStructure>,
    /// Whether LAMMPS was timed.
    pub lammps_timed: bool,
    /// (round, case, threads) -> particle-steps/s.
    pub rate: BTreeMap<(u32, &'static str, usize), f64>,
    /// (round, structure's case name) -> LAMMPS's particle-steps/s.
    pub lammps: BTreeMap<(u32, &'static str), f64>,
    /// round -> the machine's 1-minute load average at the round's end
    /// (`/proc/loadavg`; absent where there is none): how busy the
    /// machine was while the round ran, this bench included.
    pub load: BTreeMap<u32, f64>,
}

/// The 1-minute load average of `/proc/loadavg`, where the system has one.
pub fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Times the plan, round by round, handing every timing to `row` as it is
/// taken.
pub fn run(plan: &BenchPlan, row: &mut dyn FnMut(&BenchRow)) -> Result<BenchResult, BenchError> {
    plan.validate()?;
    let cases: Vec<(BenchCase, CompressionConfig)> = plan
        .cases()
        .into_iter()
        .map(|k| (k, k.config(&plan.peer_data)))
        .collect();
    let structures = plan.structures();
    let mut res = BenchResult {
        rounds: plan.rounds,
        cases: plan.cases(),
        threads: plan.threads.clone(),
        structures: structures.clone(),
        lammps_timed: plan.lammps.is_some(),
        ..BenchResult::default()
    };
    for round in 1..=plan.rounds {
        for (case, cfg) in &cases {
            for &t in &plan.threads {
                let figure = measure(case.name(), cfg.clone(), t, plan.steps)?;
                res.rate
                    .insert((round, case.name(), t), figure.particle_steps_per_s);
                row(&BenchRow::Ours { round, figure });
            }
        }
        if let Some(lmp) = &plan.lammps {
            for &which in &structures {
                let name = peer_name(which);
                let timing = lammps::measure(lmp, &plan.peer_data, which, plan.steps)?;
                res.lammps
                    .insert((round, name), timing.particle_steps_per_s);
                row(&BenchRow::Lammps {
                    round,
                    name,
                    steps: plan.steps,
                    timing,
                });
            }
        }
        if let Some(l) = load_average() {
            res.load.insert(round, l);
        }
    }
    Ok(res)
}

/// One summary row: a figure's median and range over the rounds.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// The case (`LAMMPS ...` for the peer code's own rate).
    pub case: String,
    /// Threads (as text).
    pub threads: String,
    /// The figure's name.
    pub figure: &'static str,
    /// Median over the rounds.
    pub median: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
    /// Rounds it is formed over.
    pub rounds: usize,
}

impl SummaryRow {
    /// The row as a line of [`SUMMARY_HEADER`]'s columns.
    pub fn csv_line(&self) -> String {
        format!(
            "summary,{},{},{},{:.4e},{:.4e},{:.4e},{}",
            self.case, self.threads, self.figure, self.median, self.min, self.max, self.rounds
        )
    }
}

/// The median, smallest and largest of `v` (not empty).
fn spread(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let med = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    (med, v[0], v[n - 1])
}

fn best(v: impl Iterator<Item = f64>) -> Option<f64> {
    v.reduce(f64::max)
}

impl BenchResult {
    /// A summary row over the values `v` of the rounds; none without values.
    fn over_rounds(
        case: &str,
        t: String,
        figure: &'static str,
        mut v: Vec<f64>,
    ) -> Option<SummaryRow> {
        if v.is_empty() {
            return None;
        }
        let (median, min, max) = spread(&mut v);
        Some(SummaryRow {
            case: case.to_string(),
            threads: t,
            figure,
            median,
            min,
            max,
            rounds: v.len(),
        })
    }

    /// A summary row of one value (a ratio of the best rounds).
    fn single(&self, case: &str, t: String, figure: &'static str, v: f64) -> SummaryRow {
        SummaryRow {
            case: case.to_string(),
            threads: t,
            figure,
            median: v,
            min: v,
            max: v,
            rounds: self.rounds as usize,
        }
    }

    /// Our rate of `case` on `t` threads in every round that has it.
    fn rates(&self, case: &str, t: usize) -> Vec<f64> {
        (1..=self.rounds)
            .filter_map(|r| self.rate.get(&(r, case, t)).copied())
            .collect()
    }

    /// LAMMPS's rate on the structure `name` in every round that has it.
    fn lammps_rates(&self, name: &str) -> Vec<f64> {
        (1..=self.rounds)
            .filter_map(|r| self.lammps.get(&(r, name)).copied())
            .collect()
    }

    /// Within each round, our rate of (`case`, `t`) over `other`'s.
    fn ratios(&self, case: &str, t: usize, other: impl Fn(u32) -> Option<f64>) -> Vec<f64> {
        (1..=self.rounds)
            .filter_map(|r| Some(self.rate.get(&(r, case, t))? / other(r)?))
            .collect()
    }

    /// The summary: per case and thread count the rate, and on one thread
    /// the ratio to LAMMPS (where timed), on more the speed-up over one
    /// thread (where timed); then LAMMPS's own rates, and the machine's
    /// load at the end of each round.
    pub fn summary(&self) -> Vec<SummaryRow> {
        let mut out = Vec::new();
        for case in &self.cases {
            let name = case.name();
            for &t in &self.threads {
                out.extend(Self::over_rounds(
                    name,
                    t.to_string(),
                    "particle_steps_per_s",
                    self.rates(name, t),
                ));
                if t == 1 {
                    if let Some(peer) = case.peer().map(peer_name) {
                        let v = self.ratios(name, 1, |r| self.lammps.get(&(r, peer)).copied());
                        out.extend(Self::over_rounds(
                            name,
                            "1".into(),
                            "ours_over_lammps_1_core",
                            v,
                        ));
                        let best_lmp = best(self.lammps_rates(peer).into_iter());
                        if let (Some(o), Some(l)) =
                            (best(self.rates(name, 1).into_iter()), best_lmp)
                        {
                            out.push(self.single(
                                name,
                                "1".into(),
                                "ours_over_lammps_best_over_best",
                                o / l,
                            ));
                        }
                    }
                } else if self.threads.contains(&1) {
                    let v = self.ratios(name, t, |r| self.rate.get(&(r, name, 1)).copied());
                    out.extend(Self::over_rounds(
                        name,
                        t.to_string(),
                        "speed_up_over_1_thread",
                        v,
                    ));
                    if let (Some(b2), Some(b1)) = (
                        best(self.rates(name, t).into_iter()),
                        best(self.rates(name, 1).into_iter()),
                    ) {
                        out.push(self.single(
                            name,
                            t.to_string(),
                            "speed_up_best_over_best",
                            b2 / b1,
                        ));
                    }
                }
            }
        }
        for name in self.structures.iter().map(|&w| peer_name(w)) {
            out.extend(Self::over_rounds(
                &format!("LAMMPS {name}"),
                "1".into(),
                "particle_steps_per_s",
                self.lammps_rates(name),
            ));
        }
        out.extend(Self::over_rounds(
            "machine",
            String::new(),
            "load_1min_at_round_end",
            self.load.values().copied().collect(),
        ));
        out
    }
}

/// The SIMD features this binary was compiled for, as `bench` reports them.
pub fn built_vector_features() -> String {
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
