//! What a regeneration found: one type per stage (screening, ascent,
//! Box-Behnken, validation), the whole [`Regeneration`] written to
//! `DIR/regeneration.json`, and the factor names they are indexed by.

use serde::Serialize;

use super::options::Resolution;
use crate::fit::{FitReport, FittedModel};
use crate::measured::{ContactChoice, MaterialFile};

/// The five bonding factors, in the paper's order.
pub const FACTORS: [&str; 5] = ["A", "B", "C", "D", "E"];
/// The predictor's four parameters (indices into [`FACTORS`]).
pub(crate) const ABDE: [usize; 4] = [0, 1, 3, 4];

/// Five factor values A (N/m^3), B (N/m^3), C (Pa), D (Pa), E (mm).
pub type Factor5 = [f64; 5];

/// Wall time of one stage.
#[derive(Debug, Clone, Serialize)]
pub struct StageTime {
    /// Stage name.
    pub stage: String,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Simulations in the stage (0 for fits).
    pub runs: usize,
    /// Of which run now (the rest were found finished).
    pub runs_now: usize,
    /// Sum of the runs' own wall times (s), as stored in their results: the
    /// stage's cost on one core, also after a resume.
    pub run_seconds_sum: f64,
}

impl StageTime {
    /// A stage without simulations (a fit, the inverse, the export, the
    /// report).
    pub(crate) fn without_runs(stage: &str, seconds: f64) -> Self {
        StageTime {
            stage: stage.into(),
            seconds,
            runs: 0,
            runs_now: 0,
            run_seconds_sum: 0.0,
        }
    }

    /// The `total` row over `stages`, with the invocation's wall time.
    pub(crate) fn total(stages: &[StageTime], seconds: f64) -> Self {
        StageTime {
            stage: "total".into(),
            seconds,
            runs: stages.iter().map(|s| s.runs).sum(),
            runs_now: stages.iter().map(|s| s.runs_now).sum(),
            run_seconds_sum: stages.iter().map(|s| s.run_seconds_sum).sum(),
        }
    }
}

/// One factor of the screening.
#[derive(Debug, Clone, Serialize)]
pub struct ScreeningFactor {
    /// A..E.
    pub name: String,
    /// Coded coefficient for Y2 (N per coded unit); the effect is twice it.
    pub y2_coefficient: f64,
    /// Its p value.
    pub y2_p: Option<f64>,
    /// Coded coefficient for Y1 (mm).
    pub y1_coefficient: f64,
    /// Its p value.
    pub y1_p: Option<f64>,
    /// `y2_p < alpha`.
    pub significant: bool,
}

/// The screening stage.
#[derive(Debug, Clone, Serialize)]
pub struct PbSummary {
    /// Per factor.
    pub factors: Vec<ScreeningFactor>,
    /// The significance level used.
    pub alpha: f64,
    /// Y2 fit report.
    pub y2: FitReport,
    /// Y1 fit report.
    pub y1: FitReport,
    /// Run table: id, factors, Y1, Y2 (None: failed).
    pub runs: Vec<RunRow>,
}

/// One simulated run in a summary table.
#[derive(Debug, Clone, Serialize)]
pub struct RunRow {
    /// Run id.
    pub id: String,
    /// A, B, C, D, E.
    pub factors: Factor5,
    /// Packing seed.
    pub seed: u64,
    /// Y1 (mm), None if failed.
    pub y1_mm: Option<f64>,
    /// Y2 (N), None if failed.
    pub y2_n: Option<f64>,
    /// The error of a failed run.
    pub error: Option<String>,
    /// Whether the load fell past its peak (false: Y2 is the largest load at
    /// the travel cap); None if failed.
    pub peak_reached: Option<bool>,
}

/// One step of the steepest-ascent path.
#[derive(Debug, Clone, Serialize)]
pub struct AscentStep {
    /// Step number (0: the centre).
    pub k: usize,
    /// Distance from the centre in base steps (`ascent_position`).
    pub t: usize,
    /// Coded A..E.
    pub coded: Factor5,
    /// Actual A..E.
    pub actual: Factor5,
    /// The screening model's prediction (N).
    pub predicted_y2_n: f64,
    /// Simulated Y2 (N), None if failed.
    pub y2_n: Option<f64>,
    /// Simulated Y1 (mm).
    pub y1_mm: Option<f64>,
    /// Whether the simulated load fell past its peak (false: Y2 is the
    /// largest load at the travel cap, not a peak).
    pub peak_reached: Option<bool>,
    /// The campaign (under `DIR/campaigns/`) that holds the run.
    pub campaign: String,
}

/// The steepest-ascent stage.
#[derive(Debug, Clone, Serialize)]
pub struct AscentSummary {
    /// Target load (N): the measured mean at `target_moisture_pct`.
    pub target_n: f64,
    /// The measured moisture level whose mean load is the target (%).
    pub target_moisture_pct: f64,
    /// Ascent (true) or descent.
    pub ascent: bool,
    /// Simulated Y2 at the centre, the path's start (N).
    pub centre_y2_n: f64,
    /// The base factor's coded step `s` (see `doe::steepest::step_to_target`).
    pub base_step_coded: f64,
    /// Steps in which the shifted screening model reaches the target.
    pub target_steps: usize,
    /// `G`: the model's change of Y2 per coded unit of base step (N).
    pub gain_n_per_unit: f64,
    /// Whether the base step was capped at `ASCENT_MAX_BASE_STEP`.
    pub capped: bool,
    /// Coded step per factor.
    pub step_coded: Factor5,
    /// Actual step per factor.
    pub step_actual: Factor5,
    /// The path.
    pub steps: Vec<AscentStep>,
    /// The chosen step (nearest the target).
    pub chosen: usize,
    /// Whether a simulated step reached or passed the target.
    pub passed_target: bool,
    /// Why the path ends without passing the target, if it does.
    pub truncated: Option<String>,
    /// Actual half ranges of the Box-Behnken (A..E; the textbook path's step
    /// at `ASCENT_BASE_STEP`).
    pub region_step_actual: Factor5,
}

/// The Box-Behnken stage.
#[derive(Debug, Clone, Serialize)]
pub struct BbdSummary {
    /// Centre A, B, D, E.
    pub centre: [f64; 4],
    /// Half ranges of A, B, D, E.
    pub half_range: [f64; 4],
    /// C held at (Pa).
    pub c_pa: f64,
    /// Full quadratic for Y2.
    pub y2_full: FitReport,
    /// Reduced model for Y2.
    pub y2_reduced: FitReport,
    /// Full quadratic for Y1.
    pub y1_full: FitReport,
    /// Runs.
    pub runs: Vec<RunRow>,
}

/// One validated moisture.
#[derive(Debug, Clone, Serialize)]
pub struct ValidationRow {
    /// Moisture (%).
    pub moisture_content_pct: f64,
    /// Measured mean load (N).
    pub measured_n: f64,
    /// Measured standard deviation (N), if replicated.
    pub measured_sd_n: Option<f64>,
    /// The regenerated line's load at this moisture (N).
    pub line_n: f64,
    /// Target given to the inverse rule (N).
    pub target_n: f64,
    /// Whether the target had to be clamped into the surface's reach.
    pub clamped: bool,
    /// Solved A, B, D, E.
    pub params: [f64; 4],
    /// Y2 of the surface at those parameters (N).
    pub surface_n: f64,
    /// Simulated loads per replicate (None: failed).
    pub simulated_n: Vec<Option<f64>>,
    /// Their seeds.
    pub seeds: Vec<u64>,
    /// Mean of the successful replicates (N).
    pub simulated_mean_n: f64,
    /// Their standard deviation (N).
    pub simulated_sd_n: Option<f64>,
    /// `|mean - measured| / measured` (-).
    pub relative_error: f64,
    /// The stated 95 % uncertainty U (N).
    pub stated_u95_n: Option<f64>,
    /// Whether the measured load lies within mean ± U.
    pub within_u95: Option<bool>,
}

/// The whole regeneration.
#[derive(Debug, Clone, Serialize)]
pub struct Regeneration {
    /// The resolution.
    pub resolution: Resolution,
    /// Packing seed.
    pub seed: u64,
    /// Measured-data file.
    pub measured_file: String,
    /// Material file (or the default tables).
    pub material_file: String,
    /// Pellet material.
    pub material: MaterialFile,
    /// Contact coefficients used.
    pub contact: ContactChoice,
    /// Screening.
    pub screening: PbSummary,
    /// Steepest ascent.
    pub ascent: AscentSummary,
    /// Box-Behnken.
    pub bbd: BbdSummary,
    /// Moisture model report.
    pub moisture_model: FitReport,
    /// Its intercept c0 (N) and slope c1 (N per %): `Y = c0 + c1 M`.
    pub moisture_line: (f64, f64),
    /// Validation per moisture.
    pub validation: Vec<ValidationRow>,
    /// Mean relative error over the moistures (-).
    pub mean_relative_error: f64,
    /// The bootstrap's 95 % intervals of the parameters and the moisture
    /// line (`None` when the predictor refused the set).
    pub parameter_intervals: Option<BootstrapSummary>,
    /// How the parameters per moisture were solved.
    pub inverse_rule: String,
    /// Why the predictor refused the regenerated surfaces, if it did (the
    /// set is then written for inspection but is not a valid built-in set).
    pub predictor_refusal: Option<String>,
    /// Written coefficient files.
    pub coefficient_files: Vec<String>,
    /// Stage times.
    pub stage_times: Vec<StageTime>,
    /// Every failed run, with its error.
    pub failed_runs: Vec<(String, String)>,
    /// Every successful run whose load had not fallen past its peak at the
    /// travel cap: (campaign, run id, largest load up to the cap in N).
    /// Their Y2 is a lower bound of the peak, used as it is in the fits.
    pub peak_not_reached: Vec<(String, String, f64)>,
}

/// Fitted models kept for the report's figures (not serialized).
pub(crate) struct Models {
    /// The screening's first-order model of Y2 (Pareto chart).
    pub pb_y2: FittedModel,
    /// The reduced Box-Behnken model of Y2 (residual diagnostics).
    pub bbd_y2_reduced: FittedModel,
}

/// A point estimate with its bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    /// The estimate of the regeneration itself.
    pub estimate: f64,
    /// Lower end (2.5 percentile), in the estimate's unit.
    pub lower: f64,
    /// Upper end (97.5 percentile).
    pub upper: f64,
}

/// The bootstrap intervals of one moisture's parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterIntervals {
    /// Moisture content (%).
    pub moisture_content_pct: f64,
    /// A (N/m^3), B (N/m^3), D (Pa), E (mm).
    pub params: [Interval; 4],
    /// Resamples whose target had to be clamped into the surface's reach.
    pub clamped: usize,
}

/// The bootstrap stage's result (in `regeneration.json`, `report.md` and the
/// coefficient JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BootstrapSummary {
    /// Resamples drawn.
    pub resamples: usize,
    /// Of which the inverse rule refused the resampled surface.
    pub refused: usize,
    /// The intervals' confidence level.
    pub level: f64,
    /// DEM runs the bootstrap added (it resamples the runs already made).
    pub extra_dem_runs: usize,
    /// Packing deviations in the pool: from the Box-Behnken centre points.
    pub centre_point_deviations: usize,
    /// ... and from the validation replicates.
    pub validation_replicate_deviations: usize,
    /// Measured samples whose residuals about the moisture line are
    /// resampled.
    pub measured_samples: usize,
    /// Per measured moisture.
    pub per_moisture: Vec<ParameterIntervals>,
    /// The moisture line's intercept c0 (N).
    pub moisture_intercept_n: Interval,
    /// The moisture line's slope c1 (N per %).
    pub moisture_slope_n_per_pct: Interval,
}
