//! `fertibond edem-parity`: our engine at every parameter point of the
//! paper's own EDEM runs (Tables 4, 6 and 7, [`crate::paper`]), side by
//! side with EDEM's responses.
//!
//! The stages, each a call below: read the EDEM runs; plan one compression
//! run per point and packing seed on the construction under test (the
//! base configuration with A..E set to the point's); run them as a
//! resumable campaign under `OUT/campaign/` ([`crate::campaign`]: atomic,
//! killed and rerun it resumes, `fertibond campaign slurm` scripts it for a
//! cluster; every run's result, A..E, seed and state hash are gathered in
//! `OUT/campaign/results.csv`); analyse; write `OUT/parity.csv`, `OUT/summary.json`,
//! `OUT/report.md` and the parity plots `OUT/parity_y2.svg`,
//! `OUT/parity_y1.svg`.
//!
//! **Figures** (per point `p`, over the packings that gave a peak):
//! `Ybar_p` the mean of our runs, the relative error
//! `e_p = Ybar_p / Y_EDEM,p - 1`; per table the mean and the largest `|e_p|`, the mean `e_p` (bias)
//! and Pearson's r between `Ybar` and `Y_EDEM`. A run that reached the
//! travel cap without a peak (`peak_reached` false) counts with its load at
//! the cap, a lower bound of its peak, and is flagged.
//!
//! **The paper's analyses redone on our runs**, with the crate's fit engine
//! ([`crate::fit`]) on both sides so that like is compared with like: the
//! first-order Plackett-Burman model of Y2 on A..E of our Table 4 means
//! against the same model of EDEM's Table 4 and Table 5's printed p values
//! (significance at alpha = 0.05, signs); the full quadratic of Y2 on A, B,
//! D, E of our Table 7 means against the same model of EDEM's Table 7
//! (coded coefficients, p values, R^2).

mod analysis;
mod error;
mod plan;
mod report_csv;
mod report_md;
mod report_svg;

use std::path::{Path, PathBuf};

pub use analysis::{Parity, PointResult, ScreeningRow, SurfaceRow, TableSummary};
pub use error::ParityError;

use crate::campaign;
use crate::dem::CompressionConfig;

/// The significance level of the Plackett-Burman comparison (the paper's).
pub const ALPHA: f64 = 0.05;

/// Settings of one parity study.
#[derive(Debug, Clone)]
pub struct ParityOptions {
    /// Output directory (created).
    pub out: PathBuf,
    /// The repository's data directory (`data/`).
    pub data_dir: PathBuf,
    /// The construction under test: every setting but A..E, which each
    /// point sets, and the packing seed.
    pub base: CompressionConfig,
    /// A name for the construction in the report (a preset's name or the
    /// config file).
    pub base_name: String,
    /// Packing seeds per point (at least one).
    pub seeds: Vec<u64>,
    /// Tables to run (of 4, 6, 7).
    pub tables: Vec<u8>,
    /// Runs at a time.
    pub threads: usize,
    /// Plan the campaign and stop (for `fertibond campaign slurm`).
    pub plan_only: bool,
    /// Replan over a campaign planned with other settings.
    pub force: bool,
    /// No progress bar.
    pub quiet: bool,
}

impl ParityOptions {
    /// Checks the seeds, the tables and the base configuration.
    pub fn check(&self) -> Result<(), ParityError> {
        if self.seeds.is_empty() {
            return Err(ParityError::Options("--seeds names no seed".into()));
        }
        let mut seen = self.seeds.clone();
        seen.sort_unstable();
        seen.dedup();
        if seen.len() != self.seeds.len() {
            return Err(ParityError::Options(format!(
                "--seeds repeats a seed: {:?}",
                self.seeds
            )));
        }
        if self.tables.is_empty() {
            return Err(ParityError::Options("--tables names no table".into()));
        }
        for t in &self.tables {
            if !crate::paper::EDEM_TABLES.contains(t) {
                return Err(ParityError::Options(format!(
                    "--tables: table {t} holds no EDEM runs (the paper's are 4, 6 and 7)"
                )));
            }
        }
        if self.threads == 0 {
            return Err(ParityError::Options("--threads must be at least 1".into()));
        }
        if self.base.bond.bonded_disk_scale.is_some() {
            return Err(ParityError::Options(
                "the base configuration sets bond.bonded_disk_scale: the paper's E is an absolute bond radius (mm), which each run sets".into(),
            ));
        }
        self.base.validate().map_err(ParityError::Config)
    }
}

/// Runs the study (see the module docs); `None` with `plan_only`.
pub fn run(opts: &ParityOptions) -> Result<Option<Parity>, ParityError> {
    opts.check()?;
    let points = crate::paper::edem_runs(&opts.data_dir, &opts.tables)?;
    let campaign = plan::plan(&opts.out.join("campaign"), &points, opts)?;
    if opts.plan_only {
        return Ok(None);
    }
    campaign.run_pending(opts.threads, opts.quiet)?;
    let records = campaign::collect(&campaign)?;
    let parity = analysis::analyse(&points, &records, opts);
    write(&opts.out, &parity)?;
    Ok(Some(parity))
}

/// Writes every output of a study into `out`.
pub fn write(out: &Path, parity: &Parity) -> Result<(), ParityError> {
    let io = |p: PathBuf| move |e: std::io::Error| ParityError::Io { path: p, source: e };
    let csv = out.join("parity.csv");
    campaign::store::atomic_write(&csv, report_csv::render(parity).as_bytes())?;
    let json = out.join("summary.json");
    let text =
        serde_json::to_string_pretty(parity).map_err(|e| ParityError::Options(e.to_string()))?;
    campaign::store::atomic_write(&json, text.as_bytes())?;
    let md = out.join("report.md");
    campaign::store::atomic_write(&md, report_md::render(parity).as_bytes())?;
    for (name, svg) in report_svg::render(parity) {
        let p = out.join(name);
        crate::plot::save(&p, &svg).map_err(io(p.clone()))?;
    }
    Ok(())
}
