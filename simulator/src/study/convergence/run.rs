//! Running a study: its runs go through [`crate::campaign`], the crate's
//! one batch runner, in a campaign directory of their own.
//!
//! The planned runs that earlier studies already made (their `runs.csv`,
//! [`reuse_runs`]) are taken from those files; the others are planned as a
//! campaign (one spec per run, id `seed-S-STUDY[-LEVEL]`), run by
//! [`Campaign::run_pending`] and read back by [`campaign::collect`]. So a
//! study inherits the campaign's guarantees: every result is written
//! atomically as its run finishes, a study that is killed resumes where it
//! stopped when it is started again with the same settings (finished runs
//! are skipped), a run that fails or panics is recorded with its error, and
//! `fertibond campaign slurm --dir DIR` runs the same specs as a SLURM job
//! array. Planning into a directory that holds the campaign of another study
//! replans it: specs that are unchanged keep their results, the rest run.

use std::path::Path;

use super::config::{PlannedRun, StudyConfig};
use super::error::ConvergenceError;
use super::runs_csv::ConvergenceRun;
use crate::campaign::{self, Campaign, RunRecord, RunStatus};

/// The campaign's name (its progress bar and SLURM job name).
pub const CAMPAIGN_NAME: &str = "convergence";

/// What the campaign's settings hash covers besides the specs.
#[derive(serde::Serialize)]
struct Settings<'a> {
    study: &'static str,
    seeds: &'a [u64],
    dt_levels: usize,
    speed_levels: usize,
}

/// Splits a plan into the runs that `done` (the runs of earlier studies,
/// e.g. [`super::parse_runs_csv`] of their `runs.csv`) already holds and
/// those still to run. A row is reused for a planned run when it has the
/// run's seed, study and level, the same time-step fraction and plate
/// speed, and when a time step was fixed (`time.timestep_s`), the same step
/// (to the 7 digits `runs.csv` keeps); failed rows are never reused (they
/// run again). The rows carry no other setting: the caller must give files
/// of the same base configuration (the CLI says so). Returns, in plan
/// order, `Some(row)` for a reused run and `None` for one to run.
pub fn reuse_runs(plan: &[PlannedRun], done: &[ConvergenceRun]) -> Vec<Option<ConvergenceRun>> {
    plan.iter()
        .map(|p| {
            let c = &p.spec.config;
            done.iter()
                .find(|r| {
                    r.seed == p.seed
                        && r.study == p.study()
                        && r.level == p.level
                        && r.error.is_none()
                        && r.y2_n.is_some()
                        && r.timestep_fraction == c.time.timestep_fraction
                        && r.speed_mm_per_s == c.loading.plate_speed_mm_per_s
                        && c.time
                            .timestep_s
                            .is_none_or(|dt| r.dt_s.is_some_and(|d| (d / dt - 1.0).abs() < 1e-6))
                })
                .cloned()
        })
        .collect()
}

/// The planned runs that `reused` (as [`reuse_runs`] returns it) lacks.
pub fn to_run<'a>(
    plan: &'a [PlannedRun],
    reused: &[Option<ConvergenceRun>],
) -> Vec<&'a PlannedRun> {
    plan.iter()
        .zip(reused)
        .filter(|(_, r)| r.is_none())
        .map(|(p, _)| p)
        .collect()
}

/// Plans the runs still to run (those `reused` lacks) as a campaign in
/// `dir`, or finds it planned there (a resumed study); `None` when every
/// run is reused.
pub fn plan_campaign(
    study: &StudyConfig,
    plan: &[PlannedRun],
    reused: &[Option<ConvergenceRun>],
    dir: &Path,
) -> Result<Option<Campaign>, ConvergenceError> {
    let specs: Vec<campaign::RunSpec> = to_run(plan, reused)
        .into_iter()
        .map(|p| p.spec.clone())
        .collect();
    if specs.is_empty() {
        return Ok(None);
    }
    let settings = Settings {
        study: CAMPAIGN_NAME,
        seeds: &study.seeds,
        dt_levels: study.dt_levels,
        speed_levels: study.speed_levels,
    };
    Ok(Some(campaign::plan_with(
        dir,
        CAMPAIGN_NAME,
        &settings,
        &specs,
        true,
    )?))
}

/// The study's runs in plan order: the reused rows, and the others from the
/// campaign's results ([`campaign::collect`], which also writes its
/// `results.csv`); every run of the campaign must be finished.
pub fn collect_runs(
    campaign: Option<&Campaign>,
    plan: &[PlannedRun],
    reused: Vec<Option<ConvergenceRun>>,
) -> Result<Vec<ConvergenceRun>, ConvergenceError> {
    let mut records = std::collections::HashMap::new();
    if let Some(c) = campaign {
        campaign::collect(c)?;
        records = c
            .complete_records()?
            .into_iter()
            .map(|(s, r)| (s.id, r))
            .collect();
    }
    plan.iter()
        .zip(reused)
        .map(|(p, r)| match r {
            Some(r) => Ok(r),
            None => match records.get(&p.spec.id) {
                Some(rec) => Ok(row(p, rec)),
                None => Err(campaign::CampaignError::Incomplete {
                    dir: campaign.map(|c| c.dir.clone()).unwrap_or_default(),
                    missing: 1,
                    total: plan.len(),
                    first: p.spec.id.clone(),
                }
                .into()),
            },
        })
        .collect()
}

/// Runs a study: every planned run that `reused` lacks goes through a
/// campaign in `dir` ([`plan_campaign`], then [`Campaign::run_pending`] on
/// `threads` threads, 0: one per core, with a progress bar unless `quiet`),
/// and the runs come back in plan order ([`collect_runs`]).
pub fn run_study(
    study: &StudyConfig,
    plan: &[PlannedRun],
    reused: Vec<Option<ConvergenceRun>>,
    dir: &Path,
    threads: usize,
    quiet: bool,
) -> Result<Vec<ConvergenceRun>, ConvergenceError> {
    let campaign = plan_campaign(study, plan, &reused, dir)?;
    if let Some(c) = &campaign {
        c.run_pending(threads, quiet)?;
    }
    collect_runs(campaign.as_ref(), plan, reused)
}

/// The `runs.csv` row of planned run `p` from its campaign record.
fn row(p: &PlannedRun, rec: &RunRecord) -> ConvergenceRun {
    let c = &p.spec.config;
    let ok = rec.status == RunStatus::Ok;
    ConvergenceRun {
        seed: p.seed,
        study: p.study(),
        level: p.level,
        dt_s: if ok { rec.dt_s } else { None },
        timestep_fraction: c.time.timestep_fraction,
        speed_mm_per_s: c.loading.plate_speed_mm_per_s,
        y2_n: rec.y2(),
        y1_mm: rec.y1(),
        peak_reached: if ok { rec.peak_reached } else { None },
        steps: if ok { rec.steps } else { None },
        stop: match (&rec.stop_reason, ok) {
            (Some(s), true) => s.clone(),
            _ => "failed".into(),
        },
        wall_s: rec.wall_time_s,
        error: rec.error.clone(),
    }
}
