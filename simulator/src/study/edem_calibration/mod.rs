//! `fertibond edem-calibrate`: the construction of an EDEM-equivalent
//! pellet fitted to the paper's EDEM runs.
//!
//! The paper prints A..E but not how its pellet was built: the sphere
//! radius, the contact radius (which sets which pairs bond and, through
//! EDEM's separation rule, when a bond lets go), how densely the cylinder
//! was filled, and where the top plate started. These are calibrated here,
//! not guessed. The stages, each a call below:
//!
//! 1. **Candidates**: the full factorial of `--grid KEY=V1,V2,...` over the
//!    base configuration (any config key, `pellet.sphere_radius_mm`,
//!    `pellet.bond_distance_factor`, ...; [`grid`]).
//! 2. **Fit runs**: each candidate at every EDEM point of the fit tables
//!    (default Tables 4 and 6) on every packing seed, one
//!    [`super::edem_parity`] campaign per candidate under
//!    `OUT/candidates/NAME/` (resumable, SLURM-ready).
//! 3. **Score** ([`objective`]): the plate's starting gap `g` shifts every
//!    run's travel by `g` and nothing else (`loading.initial_gap_mm`;
//!    `tests/tests/dem_compression.rs` checks the shift), so it is fitted
//!    without new runs: `g` minimises the mean `|Y1 + g - Y1_EDEM| /
//!    Y1_EDEM` over the fit points (0.01 mm grid on [0, 1.5] mm). The
//!    score is `mean |e_Y2| + mean |e_Y1(g)|` over the fit points, equal
//!    weights.
//! 4. **Hold-out**: the best candidate, with its gap set in the
//!    configuration, run at the hold-out tables (default Table 7), which no
//!    choice above has seen.
//! 5. **Report**: `OUT/calibration.csv` (every candidate's score),
//!    `OUT/best.toml` (the calibrated construction, a config for
//!    `fertibond simulate --config`), `OUT/report.md`; the hold-out's own
//!    parity files under `OUT/holdout/`.

pub mod grid;
pub mod objective;
mod report;

use std::path::PathBuf;

use serde::Serialize;

use super::edem_parity::{self, Parity, ParityError, ParityOptions};
use crate::dem::CompressionConfig;
pub use grid::{Candidate, GridAxis};
pub use objective::Score;

/// Settings of a calibration.
#[derive(Debug, Clone)]
pub struct CalibrationOptions {
    /// Output directory.
    pub out: PathBuf,
    /// The repository's data directory.
    pub data_dir: PathBuf,
    /// The base configuration the grid varies.
    pub base: CompressionConfig,
    /// The grid's axes.
    pub grid: Vec<GridAxis>,
    /// Packing seeds per point.
    pub seeds: Vec<u64>,
    /// Tables the construction is fitted to.
    pub fit_tables: Vec<u8>,
    /// Tables held out, run once with the best construction.
    pub holdout_tables: Vec<u8>,
    /// Runs at a time.
    pub threads: usize,
    /// Replan campaigns planned with other settings.
    pub force: bool,
    /// No progress bars.
    pub quiet: bool,
}

/// A calibration's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    /// Every candidate with its score, best first.
    pub ranked: Vec<(Candidate, Score)>,
    /// The best construction (its gap set).
    pub best: CompressionConfig,
    /// The best candidate at the fit tables.
    pub fit: Parity,
    /// The best construction at the hold-out tables (none without hold-out
    /// tables).
    pub holdout: Option<Parity>,
}

/// The calibration's error.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// A bad option.
    #[error("{0}")]
    Options(String),
    /// A parity study failed.
    #[error("candidate {name}")]
    Parity {
        /// The candidate.
        name: String,
        /// The cause.
        #[source]
        source: ParityError,
    },
    /// An output cannot be written.
    #[error("cannot write {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// Runs the calibration (module docs).
pub fn run(opts: &CalibrationOptions) -> Result<Calibration, CalibrationError> {
    let candidates = grid::candidates(&opts.base, &opts.grid)?;
    let mut scored = Vec::new();
    for c in candidates {
        let parity = parity(
            opts,
            &c.name,
            c.config.clone(),
            &opts.fit_tables,
            &format!("candidates/{}", c.name),
        )?;
        let score = objective::score(&parity);
        scored.push((c, score, parity));
    }
    scored.sort_by(|a, b| a.1.total.total_cmp(&b.1.total));
    let (best_c, best_s, fit) = scored[0].clone();
    let mut best = best_c.config.clone();
    best.loading.start_clear_by(best_s.gap_mm);
    let holdout = if opts.holdout_tables.is_empty() {
        None
    } else {
        Some(parity(
            opts,
            &format!("{} (gap {} mm)", best_c.name, best_s.gap_mm),
            best.clone(),
            &opts.holdout_tables,
            "holdout",
        )?)
    };
    let cal = Calibration {
        ranked: scored.into_iter().map(|(c, s, _)| (c, s)).collect(),
        best,
        fit,
        holdout,
    };
    report::write(&opts.out, &cal)?;
    Ok(cal)
}

/// One candidate's parity study at `tables` under `OUT/sub`.
fn parity(
    opts: &CalibrationOptions,
    name: &str,
    base: CompressionConfig,
    tables: &[u8],
    sub: &str,
) -> Result<Parity, CalibrationError> {
    let p = ParityOptions {
        out: opts.out.join(sub),
        data_dir: opts.data_dir.clone(),
        base,
        base_name: name.to_string(),
        seeds: opts.seeds.clone(),
        tables: tables.to_vec(),
        threads: opts.threads,
        plan_only: false,
        force: opts.force,
        quiet: opts.quiet,
    };
    edem_parity::run(&p)
        .map_err(|source| CalibrationError::Parity {
            name: name.to_string(),
            source,
        })?
        .ok_or_else(|| CalibrationError::Options("a parity study was only planned".into()))
}
