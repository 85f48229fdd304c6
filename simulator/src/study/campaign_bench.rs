//! `fertibond bench --campaign`: how well a campaign fills the cores. It
//! runs the quick regeneration (`fertibond regenerate --quick`; another
//! resolution on request) from scratch into a fresh directory on `cores`
//! threads, then compares, per stage and in all, the wall time of its
//! campaigns with the ideal `summed run time / cores` (each run's core
//! time is its own wall time times its threads,
//! [`crate::campaign::RunRecord::threads`]), and with the schedule model
//! ([`crate::campaign::schedule::makespan`]) fed the same run times. The
//! model, with the measured time outside the campaigns (fits, reports),
//! then predicts the wall time on larger nodes, e.g. a
//! 32-core SLURM node running one run per core.
//!
//! The run times are those measured here, with every core busy: on a node
//! whose cores share less (or more) memory bandwidth a run takes longer
//! (or shorter), and the prediction scales with it.

use std::path::PathBuf;

use crate::campaign::{schedule::makespan, Campaign, CampaignError};
use crate::regen::{self, RegenError, RegenOptions, Resolution};

/// Errors of the campaign bench.
#[derive(Debug, thiserror::Error)]
pub enum CampaignBenchError {
    /// The output directory holds something: the timing must start from
    /// scratch, and nothing of the user's is removed.
    #[error("--campaign-out {0} is not empty: give a new or empty directory (a campaign there would resume, not be timed)")]
    NotEmpty(PathBuf),
    /// A setting is out of range.
    #[error("{flag} must {limit}")]
    Invalid {
        /// The flag.
        flag: &'static str,
        /// The limit and the value given.
        limit: String,
    },
    /// The regeneration failed.
    #[error("the quick regeneration failed")]
    Regen(#[from] RegenError),
    /// A campaign could not be read back.
    #[error(transparent)]
    Campaign(#[from] CampaignError),
}

/// What to measure.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignBenchPlan {
    /// A new or empty directory for the regeneration.
    pub out: PathBuf,
    /// The data directory (`data/`).
    pub data_dir: PathBuf,
    /// Threads of the campaigns' pool (at least 1).
    pub cores: usize,
    /// Core counts to predict (each at least 1).
    pub model_cores: Vec<usize>,
    /// The regeneration's resolution ([`Resolution::quick`] is the
    /// measured figure; `smoke` tests the machinery in seconds).
    pub resolution: Resolution,
}

/// One campaign (stage) of the regeneration.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StageThroughput {
    /// Stage name.
    pub stage: String,
    /// Measured wall time of the stage (s).
    pub wall_s: f64,
    /// Each run's wall time (s), in design order.
    pub run_wall_s: Vec<f64>,
    /// The threads each run held ([`crate::campaign::inner_threads`]).
    pub run_threads: Vec<usize>,
}

impl StageThroughput {
    /// Runs.
    pub fn runs(&self) -> usize {
        self.run_wall_s.len()
    }
    /// Each run's core time (s): its wall time times the threads it held.
    pub fn run_s(&self) -> Vec<f64> {
        self.run_wall_s
            .iter()
            .zip(&self.run_threads)
            .map(|(w, &t)| w * t as f64)
            .collect()
    }
    /// Summed run time (s).
    pub fn run_sum_s(&self) -> f64 {
        self.run_s().iter().sum()
    }
    /// Summed run wall time (s): below [`Self::run_sum_s`] where runs
    /// held two cores.
    pub fn run_wall_sum_s(&self) -> f64 {
        self.run_wall_s.iter().sum()
    }
    /// The longest run (s).
    pub fn longest_s(&self) -> f64 {
        self.run_s().into_iter().fold(0.0, f64::max)
    }
}

/// What the campaign bench measured.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CampaignBench {
    /// Threads of the pool.
    pub cores: usize,
    /// The stages that ran simulations, in order.
    pub stages: Vec<StageThroughput>,
    /// Wall time of the whole regeneration (s).
    pub regeneration_wall_s: f64,
}

impl CampaignBench {
    /// Runs.
    pub fn runs(&self) -> usize {
        self.stages.iter().map(StageThroughput::runs).sum()
    }
    /// Wall time of the campaigns (s).
    pub fn campaign_wall_s(&self) -> f64 {
        self.stages.iter().map(|s| s.wall_s).sum()
    }
    /// Summed run time (s).
    pub fn run_sum_s(&self) -> f64 {
        self.stages.iter().map(StageThroughput::run_sum_s).sum()
    }
    /// The ideal wall time of the campaigns, summed run time over cores (s).
    pub fn ideal_s(&self) -> f64 {
        self.run_sum_s() / self.cores as f64
    }
    /// Measured wall time of the campaigns over the ideal (1 is perfect).
    pub fn wall_over_ideal(&self) -> f64 {
        self.campaign_wall_s() / self.ideal_s()
    }
    /// The same with every run counted as one core for its wall time
    /// (a run that held two cores then counts as if the second idled):
    /// the stricter figure.
    pub fn wall_over_ideal_serial(&self) -> f64 {
        let wall_sum: f64 = self
            .stages
            .iter()
            .map(StageThroughput::run_wall_sum_s)
            .sum();
        self.campaign_wall_s() / (wall_sum / self.cores as f64)
    }
    /// Runs per hour, measured.
    pub fn runs_per_hour(&self) -> f64 {
        self.runs() as f64 * 3600.0 / self.campaign_wall_s()
    }
    /// Wall time outside the campaigns (fits, reports, export) (s).
    pub fn other_s(&self) -> f64 {
        (self.regeneration_wall_s - self.campaign_wall_s()).max(0.0)
    }
    /// The modelled wall time of the campaigns on `cores` cores (s).
    pub fn model_campaign_s(&self, cores: usize) -> f64 {
        self.stages
            .iter()
            .map(|s| makespan(&s.run_s(), cores))
            .sum()
    }
    /// The predicted wall time of the whole regeneration on `cores` cores:
    /// the modelled campaigns and the measured time outside them (s).
    pub fn predicted_regeneration_s(&self, cores: usize) -> f64 {
        self.model_campaign_s(cores) + self.other_s()
    }
}

impl CampaignBenchPlan {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), CampaignBenchError> {
        if self.cores == 0 {
            return Err(CampaignBenchError::Invalid {
                flag: "--campaign-cores",
                limit: "be at least 1 (got 0)".into(),
            });
        }
        if self.model_cores.contains(&0) {
            return Err(CampaignBenchError::Invalid {
                flag: "--model-cores",
                limit: format!(
                    "list core counts of at least 1 (got {:?})",
                    self.model_cores
                ),
            });
        }
        let busy = std::fs::read_dir(&self.out)
            .map(|mut d| d.next().is_some())
            .unwrap_or(false);
        if busy {
            return Err(CampaignBenchError::NotEmpty(self.out.clone()));
        }
        Ok(())
    }
}

/// Runs the quick regeneration into `plan.out` and reads its campaigns'
/// run times back.
pub fn run(plan: &CampaignBenchPlan) -> Result<CampaignBench, CampaignBenchError> {
    plan.validate()?;
    let opts = RegenOptions {
        threads: plan.cores,
        quiet: true,
        ..RegenOptions::with_defaults(
            plan.out.clone(),
            plan.data_dir.clone(),
            plan.resolution.clone(),
        )
    };
    let g = regen::regenerate(&opts)?;
    let mut stages = Vec::new();
    for t in g
        .stage_times
        .iter()
        .filter(|t| t.runs > 0 && t.stage != "total")
    {
        let c = Campaign::open(&plan.out.join("campaigns").join(&t.stage))?;
        let recs = c.complete_records()?;
        stages.push(StageThroughput {
            stage: t.stage.clone(),
            wall_s: t.seconds,
            run_wall_s: recs.iter().map(|(_, r)| r.wall_time_s).collect(),
            run_threads: recs.iter().map(|(_, r)| r.threads.unwrap_or(1)).collect(),
        });
    }
    let regeneration_wall_s = g
        .stage_times
        .iter()
        .find(|t| t.stage == "total")
        .map_or_else(
            || g.stage_times.iter().map(|t| t.seconds).sum(),
            |t| t.seconds,
        );
    Ok(CampaignBench {
        cores: plan.cores,
        stages,
        regeneration_wall_s,
    })
}

/// The header of the per-stage rows.
pub const STAGE_HEADER: &str =
    "campaign,stage,runs,wall_s,summed_run_s,longest_run_s,ideal_s,wall_over_ideal,model_s";

/// The per-stage rows and the summary lines (`campaign_summary,figure,value`).
pub fn lines(b: &CampaignBench, model_cores: &[usize]) -> Vec<String> {
    let mut out = vec![STAGE_HEADER.to_string()];
    let cores = b.cores as f64;
    for s in &b.stages {
        let ideal = s.run_sum_s() / cores;
        out.push(format!(
            "campaign,{},{},{:.2},{:.2},{:.2},{:.2},{:.3},{:.2}",
            s.stage,
            s.runs(),
            s.wall_s,
            s.run_sum_s(),
            s.longest_s(),
            ideal,
            s.wall_s / ideal,
            makespan(&s.run_s(), b.cores)
        ));
    }
    out.push(String::new());
    out.push("campaign_summary,figure,value".into());
    let mut fig = |name: &str, v: String| out.push(format!("campaign_summary,{name},{v}"));
    fig("cores", b.cores.to_string());
    fig("runs", b.runs().to_string());
    fig("campaign_wall_s", format!("{:.2}", b.campaign_wall_s()));
    fig("summed_run_s", format!("{:.2}", b.run_sum_s()));
    fig(
        "ideal_s_summed_run_over_cores",
        format!("{:.2}", b.ideal_s()),
    );
    fig("wall_over_ideal", format!("{:.3}", b.wall_over_ideal()));
    fig(
        "wall_over_ideal_every_run_one_core",
        format!("{:.3}", b.wall_over_ideal_serial()),
    );
    fig("runs_per_hour", format!("{:.0}", b.runs_per_hour()));
    fig(
        "ideal_runs_per_hour",
        format!("{:.0}", b.runs() as f64 * 3600.0 / b.ideal_s()),
    );
    fig(
        &format!("model_campaign_s_{}_cores", b.cores),
        format!("{:.2}", b.model_campaign_s(b.cores)),
    );
    fig(
        "regeneration_wall_s",
        format!("{:.2}", b.regeneration_wall_s),
    );
    fig("outside_campaigns_s", format!("{:.2}", b.other_s()));
    for &c in model_cores {
        fig(
            &format!("predicted_campaign_s_{c}_cores"),
            format!("{:.2}", b.model_campaign_s(c)),
        );
        fig(
            &format!("predicted_regeneration_s_{c}_cores"),
            format!("{:.2}", b.predicted_regeneration_s(c)),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bench() -> CampaignBench {
        CampaignBench {
            cores: 2,
            stages: vec![
                StageThroughput {
                    stage: "a".into(),
                    wall_s: 5.5,
                    run_wall_s: vec![4.0, 3.0, 3.0],
                    run_threads: vec![1, 1, 1],
                },
                StageThroughput {
                    stage: "b".into(),
                    wall_s: 1.2,
                    run_wall_s: vec![1.0],
                    run_threads: vec![2],
                },
            ],
            regeneration_wall_s: 7.7,
        }
    }

    #[test]
    fn figures_follow_from_the_run_times() {
        let b = bench();
        assert_eq!(b.runs(), 4);
        assert_eq!(b.run_sum_s(), 12.0);
        assert_eq!(b.ideal_s(), 6.0);
        assert!((b.campaign_wall_s() - 6.7).abs() < 1e-12);
        assert!((b.other_s() - 1.0).abs() < 1e-12);
        // stage b's run held two cores for 1 s: 11 s of wall over 2 cores
        assert!((b.wall_over_ideal_serial() - 6.7 / 5.5).abs() < 1e-12);
        // 2 cores: stage a 6 (4 | 3+3), stage b 2
        assert_eq!(b.model_campaign_s(2), 8.0);
        assert_eq!(b.model_campaign_s(32), 6.0);
        assert!((b.predicted_regeneration_s(32) - 7.0).abs() < 1e-12);
        let l = lines(&b, &[32]);
        assert!(
            l.iter()
                .any(|x| x == "campaign_summary,wall_over_ideal,1.117"),
            "{l:?}"
        );
        assert!(l
            .iter()
            .any(|x| x == "campaign_summary,predicted_regeneration_s_32_cores,7.00"));
    }

    #[test]
    fn a_used_directory_and_zero_cores_are_refused() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("x"), "keep").unwrap();
        let plan = CampaignBenchPlan {
            out: d.path().to_path_buf(),
            data_dir: PathBuf::from("data"),
            cores: 2,
            model_cores: vec![32],
            resolution: Resolution::quick(),
        };
        assert!(matches!(
            plan.validate(),
            Err(CampaignBenchError::NotEmpty(_))
        ));
        let plan = CampaignBenchPlan { cores: 0, ..plan };
        assert!(matches!(
            plan.validate(),
            Err(CampaignBenchError::Invalid { .. })
        ));
    }
}
