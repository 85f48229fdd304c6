//! Ensemble convergence study of the compression test: time step and plate
//! speed, decided over packings (seeds) with paired runs.
//!
//! On one packing the peak of a brittle fracture cascade moves by a couple
//! of per cent, with either sign, under any small perturbation (a smaller
//! step, a slower plate): which bond breaks first changes, and with it the
//! cascade. A single-packing comparison therefore mixes the discretisation
//! error with that noise. This study runs, for every packing seed `s`, the
//! base configuration and its halvings, and pairs them on the same packing:
//!
//! - time step: fraction `F -> F/2 (-> F/4)` of the critical time (or the
//!   fixed `time.timestep_s` halved, when one is set);
//! - plate speed: `V -> V/2 (-> V/4)`.
//!
//! For halving `k` (level `k-1` to level `k`) of factor `x` the paired
//! relative change on seed `s` is
//!
//! ```text
//! d_s = Y(s, k) / Y(s, k-1) - 1
//! ```
//!
//! for the peak load Y2 (and the same for Y1, the travel at the peak). Over
//! the `n` seeds whose both runs succeeded: mean `m`, sample standard
//! deviation `sd` (divisor `n - 1`), standard error `se = sd / sqrt(n)`,
//! and the two-sided 95 % Student-t interval `m +- t(0.975, n-1) se`
//! (quantile from `statrs`).
//!
//! **Verdict** against a threshold `T` (issue #3: 1 % for the time step,
//! 2 % for the speed; applied to Y2): *met* when the whole interval lies in
//! `(-T, T)`, *not met* when the whole interval lies outside `[-T, T]`
//! (the change is shown to exceed `T`), *undecided* otherwise (more seeds
//! narrow the interval; a mean outside `[-T, T]` with an interval that
//! reaches inside is undecided, not a failure shown). The largest single-packing
//! `|d_s|` is reported too (the single-packing criterion): it is the wrong
//! test for a brittle cascade, since it grows with the number of packings
//! tried even when the mean change is zero.
//!
//! Every run is an independent compression test with one thread inside;
//! the runs go through a [`crate::campaign`] (in parallel over its pool,
//! atomically stored, resumable, SLURM-ready; see [`run`]). A failed run is
//! kept (seed, factor, level and error) and its pairs are left out of the
//! ensemble, and named.
//!
//! One file per step:
//!
//! - [`config`]: the settings, their checks and the plan;
//! - [`run`]: the runs through the campaign, and the reuse of earlier runs;
//! - [`runs_csv`]: `runs.csv`, one row per run, written and read back;
//! - [`analysis`]: pairs, ensembles and verdicts;
//! - one exporter per format: `report_json` (`summary.json`), `report_md`
//!   (`report.md`), `report_svg` (`convergence.svg`).

use std::path::{Path, PathBuf};

use config::study_name;

pub mod analysis;
pub mod config;
mod error;
mod report_json;
mod report_md;
mod report_svg;
pub mod run;
pub mod runs_csv;

pub use analysis::{Ensemble, Halving, StudyResult, Verdict, CONFIDENCE};
pub use config::{parse_seeds, Factor, PlannedRun, StudyConfig, MAX_LEVELS};
pub use error::ConvergenceError;
pub use run::{collect_runs, plan_campaign, reuse_runs, run_study, to_run};
pub use runs_csv::{parse_runs_csv, ConvergenceRun, RUNS_CSV_HEADER};

impl StudyResult {
    /// `runs.csv`: one row per run.
    pub fn runs_csv(&self) -> String {
        let mut s = String::from(RUNS_CSV_HEADER);
        for r in &self.runs {
            s.push_str(&r.csv_row());
        }
        s
    }

    /// Reads the runs back from a `runs.csv` written by
    /// [`StudyResult::runs_csv`] (to redo the analysis without rerunning),
    /// and checks that it holds exactly one row for each run of `study`'s
    /// plan (extra rows are refused too).
    pub fn read_runs_csv(
        study: &StudyConfig,
        text: &str,
    ) -> Result<Vec<ConvergenceRun>, ConvergenceError> {
        let out = parse_runs_csv(text)?;
        let bad = |line: usize, msg: String| ConvergenceError::RunsFile { line, msg };
        let plan = study.plan()?;
        for p in &plan {
            let name = study_name(p.factor);
            let n = out
                .iter()
                .filter(|r| r.seed == p.seed && r.study == name && r.level == p.level)
                .count();
            if n != 1 {
                return Err(bad(
                    0,
                    format!(
                        "{n} rows for seed {} {name} level {}, the study plans one",
                        p.seed, p.level
                    ),
                ));
            }
        }
        if out.len() != plan.len() {
            return Err(bad(
                0,
                format!("{} rows, the study plans {} runs", out.len(), plan.len()),
            ));
        }
        Ok(out)
    }

    /// Writes runs.csv, summary.json, report.md and convergence.svg in `dir`.
    pub fn write(&self, study: &StudyConfig, dir: &Path) -> Result<(), ConvergenceError> {
        let io = |path: PathBuf| move |source| ConvergenceError::Io { path, source };
        std::fs::create_dir_all(dir).map_err(io(dir.to_path_buf()))?;
        let p = dir.join("runs.csv");
        std::fs::write(&p, self.runs_csv()).map_err(io(p.clone()))?;
        let p = dir.join("summary.json");
        let text = serde_json::to_string_pretty(&self.summary_json(study))
            .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
        std::fs::write(&p, text + "\n").map_err(io(p.clone()))?;
        let p = dir.join("report.md");
        std::fs::write(&p, self.report_md(study)).map_err(io(p.clone()))?;
        let p = dir.join("convergence.svg");
        crate::plot::save(&p, &self.svg()).map_err(io(p.clone()))?;
        Ok(())
    }
}
