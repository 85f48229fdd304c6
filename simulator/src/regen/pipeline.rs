//! The stages of `fertibond regenerate` (see the module docs of
//! [`crate::regen`]).

use std::path::{Path, PathBuf};
use std::time::Instant;

use fertibond_predictor::{CoefficientSet, ParameterKnot, ReferencePredictor, Term};
use serde::Serialize;

use super::Resolution;
use crate::campaign::{self, CampaignError, FactorValue, RunRecord, RunSpec, RunStatus};
use crate::dem::CompressionConfig;
use crate::doe::{self, DesignError};
use crate::export::{self, ExportError};
use crate::fit::{self, FitError, FitReport, FitSettings, FittedModel, ModelKind, RunData};
use crate::measured::{ContactChoice, MaterialFile, MeasuredError as InputError, MeasuredSet};

/// The five bonding factors, in the paper's order.
pub const FACTORS: [&str; 5] = ["A", "B", "C", "D", "E"];
/// The predictor's four parameters (indices into [`FACTORS`]).
const ABDE: [usize; 4] = [0, 1, 3, 4];
/// Coded step of the largest-effect factor that sets the Box-Behnken half
/// ranges (the textbook path's step; not the ascent's step, see
/// [`ASCENT_TARGET_STEPS`]).
pub const ASCENT_BASE_STEP: f64 = 0.5;
/// The ascent's step is chosen so that the screening model, shifted through
/// the simulated centre, reaches the target in this many steps.
pub const ASCENT_TARGET_STEPS: usize = 4;
/// Largest coded step of the base factor on the ascent path.
pub const ASCENT_MAX_BASE_STEP: f64 = 1.0;
/// Most steepest-ascent steps simulated.
pub const ASCENT_MAX_STEPS: usize = 12;

/// Refinement rounds of the ascent's bracket (see [`regenerate`]'s stage 2
/// in the module docs).
pub const ASCENT_REFINE_ROUNDS: usize = 2;

/// Where step `k` of the ascent lies, in base steps from the centre: `k`
/// for the first [`ASCENT_TARGET_STEPS`] steps (where the model predicts the
/// target), then doubling (`n 2^(k-n)`), so that a model that overestimates
/// the local slope (a curved response) still brackets the target in a few
/// runs.
pub fn ascent_position(k: usize) -> usize {
    let n = ASCENT_TARGET_STEPS;
    if k <= n {
        k
    } else {
        n << (k - n).min(20)
    }
}
/// Steps simulated per steepest-ascent campaign (`steepest-ascent-1`, `-2`,
/// ...); fixed, so the steps simulated do not depend on the thread count.
pub const ASCENT_BATCH: usize = 2;
/// Centre points of the Box-Behnken design.
pub const BBD_CENTRE_POINTS: usize = 5;
/// Backward elimination's alpha out for the reduced BBD model.
pub const REDUCE_ALPHA_OUT: f64 = 0.1;

/// Five factor values A (N/m^3), B (N/m^3), C (Pa), D (Pa), E (mm).
pub type Factor5 = [f64; 5];

/// Everything that can stop a regeneration.
#[derive(Debug, thiserror::Error)]
pub enum RegenError {
    /// A user file is wrong.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The campaign machinery failed.
    #[error(transparent)]
    Campaign(#[from] CampaignError),
    /// A design could not be built.
    #[error("building the {stage} design")]
    Design {
        /// Which stage.
        stage: &'static str,
        /// The cause.
        source: DesignError,
    },
    /// A fit failed.
    #[error("fitting {what}")]
    Fit {
        /// Which model.
        what: String,
        /// The cause.
        source: Box<FitError>,
    },
    /// Exporting or compiling the coefficient set failed.
    #[error("building the regenerated coefficient set")]
    Export(#[from] ExportError),
    /// The predictor refused the regenerated set.
    #[error("the predictor refused the regenerated set ({what}): {source}")]
    Predictor {
        /// Where.
        what: String,
        /// The cause.
        source: fertibond_predictor::Error,
    },
    /// Too few runs succeeded to go on.
    #[error("{stage}: only {ok} of {total} runs succeeded; failed runs: {failed}")]
    TooManyFailures {
        /// Which stage.
        stage: &'static str,
        /// Successful runs.
        ok: usize,
        /// All runs.
        total: usize,
        /// Ids and errors of the failed runs.
        failed: String,
    },
    /// A setting is out of range.
    #[error("invalid setting {name} = {value}: {why}")]
    Setting {
        /// The option.
        name: &'static str,
        /// Its value.
        value: String,
        /// The limit.
        why: String,
    },
    /// Writing an output failed.
    #[error("cannot write {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// `--plan-only`: a stage has been planned and waits for its runs.
    #[error("stage {stage} planned in {dir}: {pending} runs to do (`fertibond campaign run-one`, or `campaign slurm`); rerun `regenerate` afterwards")]
    Planned {
        /// Which stage.
        stage: String,
        /// Its campaign directory.
        dir: PathBuf,
        /// Runs without a result.
        pending: usize,
    },
}

fn fit_err(what: impl Into<String>) -> impl FnOnce(FitError) -> RegenError {
    let what = what.into();
    move |source| RegenError::Fit {
        what,
        source: Box::new(source),
    }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RegenError + '_ {
    move |source| RegenError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Options of a regeneration (the CLI's flags, checked).
#[derive(Debug, Clone)]
pub struct RegenOptions {
    /// Output directory.
    pub out: PathBuf,
    /// The repository's `data/` directory (Table 3 levels, defaults, paper tables).
    pub data_dir: PathBuf,
    /// Measured-data CSV (default: `data/measured/table9_max_load.csv`).
    pub measured: Option<PathBuf>,
    /// Material TOML (default: Tables 1 and 2 from `data/measured/`).
    pub material: Option<PathBuf>,
    /// Packing seed of the design pellet; validation uses `seed + 1 ..`.
    pub seed: u64,
    /// The resolution.
    pub resolution: Resolution,
    /// Significance level of the screening (default 0.05).
    pub alpha: f64,
    /// Moisture (%) whose measured load is the steepest-ascent target (default 12.4).
    pub target_moisture_pct: f64,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Replan campaigns whose settings changed.
    pub force: bool,
    /// No progress bars or stage lines.
    pub quiet: bool,
    /// Plan the next stage and stop instead of running it in-process.
    pub plan_only: bool,
}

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

/// Fitted models kept for the figures.
pub(crate) struct Models {
    pub pb_y2: FittedModel,
    pub bbd_y2_reduced: FittedModel,
}

struct Builder {
    res: Resolution,
    material: MaterialFile,
    choice: ContactChoice,
}

struct Ctx<'a> {
    opts: &'a RegenOptions,
    b: Builder,
    times: Vec<StageTime>,
    failed: Vec<(String, String)>,
    not_peaked: Vec<(String, String, f64)>,
}

#[derive(Serialize)]
struct StageSettings<'a> {
    stage: &'a str,
    resolution: &'a Resolution,
    seed: u64,
    material: &'a MaterialFile,
}

impl Builder {
    fn config(&self, f: &Factor5, seed: u64) -> CompressionConfig {
        let r = &self.res;
        let mut c = CompressionConfig::paper(f[0], f[1], f[2], f[3], f[4]);
        c.pellet.sphere_radius_mm = r.sphere_radius_mm;
        c.pellet.length_mm = r.length_mm;
        c.pellet.seed = seed;
        c.pellet.density_kg_per_m3 = self.material.pellet.density_kg_per_m3;
        c.contact.pellet = self.material.dem_material();
        c.contact.pellet_pellet = self.choice.pellet_pellet;
        c.contact.pellet_plate = self.choice.pellet_plate;
        c.loading.plate_speed_mm_per_s = r.plate_speed_mm_per_s;
        c.loading.max_travel_mm = r.max_travel_mm;
        c.loading.output_every_mm = r.output_every_mm;
        c.time.timestep_fraction = r.timestep_fraction;
        c
    }

    fn spec(&self, id: String, f: &Factor5, coded: Option<&[f64]>, seed: u64) -> RunSpec {
        RunSpec {
            id,
            factors: FACTORS
                .iter()
                .enumerate()
                .map(|(i, n)| FactorValue {
                    name: (*n).to_string(),
                    coded: coded.and_then(|c| c.get(i).copied()),
                    actual: f[i],
                })
                .collect(),
            config: self.config(f, seed),
        }
    }

    fn screening_specs(
        &self,
        lo: &Factor5,
        hi: &Factor5,
        seed: u64,
    ) -> Result<Vec<RunSpec>, RegenError> {
        let pb = doe::plackett_burman(12, 5).map_err(|source| RegenError::Design {
            stage: "screening",
            source,
        })?;
        Ok((0..pb.runs())
            .map(|r| {
                let x = pb.coded_run(r);
                let mut f = [0.0; 5];
                for k in 0..5 {
                    f[k] = 0.5 * (lo[k] + hi[k]) + x[k] * 0.5 * (hi[k] - lo[k]);
                }
                self.spec(format!("pb-{:02}", r + 1), &f, Some(x), seed)
            })
            .collect())
    }
}

impl Ctx<'_> {
    fn spec(&self, id: String, f: &Factor5, coded: Option<&[f64]>, seed: u64) -> RunSpec {
        self.b.spec(id, f, coded, seed)
    }

    fn say(&self, msg: &str) {
        if !self.opts.quiet {
            eprintln!("{msg}");
        }
    }

    fn stage(
        &mut self,
        name: &str,
        specs: Vec<RunSpec>,
    ) -> Result<Vec<(RunSpec, RunRecord)>, RegenError> {
        let t0 = Instant::now();
        let dir = self.opts.out.join("campaigns").join(name);
        let settings = StageSettings {
            stage: name,
            resolution: &self.b.res,
            seed: self.opts.seed,
            material: &self.b.material,
        };
        let c = campaign::plan_with(&dir, name, &settings, &specs, self.opts.force)?;
        let pending = c.pending()?.len();
        if self.opts.plan_only && pending > 0 {
            campaign::collect(&c)?;
            std::fs::write(
                dir.join("slurm.sh"),
                campaign::slurm_script(&c, &campaign::SlurmOptions::default()),
            )
            .map_err(io_err(&dir))?;
            return Err(RegenError::Planned {
                stage: name.to_string(),
                dir,
                pending,
            });
        }
        let now = c.run_pending(self.opts.threads, self.opts.quiet)?;
        campaign::collect(&c)?;
        let recs = c.complete_records()?;
        for (_, r) in &recs {
            if r.status == RunStatus::Failed {
                let e = r.error.clone().unwrap_or_default();
                self.say(&format!("  run {} FAILED: {e}", r.id));
                self.failed.push((r.id.clone(), e));
            } else if r.peak_reached == Some(false) {
                let y = r.peak_load_n.unwrap_or(f64::NAN);
                self.say(&format!(
                    "  run {}: PEAK NOT REACHED at the {} mm travel cap (largest load {y:.2} N)",
                    r.id, self.b.res.max_travel_mm
                ));
                self.not_peaked.push((name.to_string(), r.id.clone(), y));
            }
        }
        let secs = t0.elapsed().as_secs_f64();
        self.say(&format!(
            "stage {name}: {} runs ({now} run now) in {secs:.1} s",
            recs.len()
        ));
        self.times.push(StageTime {
            stage: name.into(),
            seconds: secs,
            runs: recs.len(),
            runs_now: now,
            run_seconds_sum: recs.iter().map(|(_, r)| r.wall_time_s).sum(),
        });
        Ok(recs)
    }

    fn timed<T>(
        &mut self,
        name: &str,
        f: impl FnOnce(&mut Self) -> Result<T, RegenError>,
    ) -> Result<T, RegenError> {
        let t0 = Instant::now();
        let v = f(self)?;
        let secs = t0.elapsed().as_secs_f64();
        self.say(&format!("stage {name}: {secs:.2} s"));
        self.times.push(StageTime {
            stage: name.into(),
            seconds: secs,
            runs: 0,
            runs_now: 0,
            run_seconds_sum: 0.0,
        });
        Ok(v)
    }
}

fn factors_of(s: &RunSpec) -> Factor5 {
    let b = &s.config.bond;
    [
        b.normal_stiffness_n_per_m3,
        b.shear_stiffness_n_per_m3,
        b.critical_normal_stress_pa,
        b.critical_shear_stress_pa,
        b.bond_radius_mm,
    ]
}

fn rows(recs: &[(RunSpec, RunRecord)]) -> Vec<RunRow> {
    recs.iter()
        .map(|(s, r)| RunRow {
            id: s.id.clone(),
            factors: factors_of(s),
            seed: s.config.pellet.seed,
            y1_mm: r.y1(),
            y2_n: r.y2(),
            error: r.error.clone(),
            peak_reached: r.peak_reached,
        })
        .collect()
}

fn require_ok(
    stage: &'static str,
    recs: &[(RunSpec, RunRecord)],
    min_ok: usize,
) -> Result<(), RegenError> {
    let ok = recs.iter().filter(|(_, r)| r.y2().is_some()).count();
    if ok < min_ok {
        let failed = recs
            .iter()
            .filter(|(_, r)| r.y2().is_none())
            .map(|(_, r)| format!("{} ({})", r.id, r.error.as_deref().unwrap_or("?")))
            .collect::<Vec<_>>()
            .join("; ");
        return Err(RegenError::TooManyFailures {
            stage,
            ok,
            total: recs.len(),
            failed,
        });
    }
    Ok(())
}

fn fit_runs(
    what: &str,
    names: &[&str],
    idx: &[usize],
    recs: &[(RunSpec, RunRecord)],
    y1: bool,
    kind: ModelKind,
) -> Result<(FitSettings, RunData, FittedModel), RegenError> {
    let mut x = Vec::new();
    let mut y = Vec::new();
    for (s, r) in recs {
        let v = if y1 { r.y1() } else { r.y2() };
        if let Some(v) = v {
            let f = factors_of(s);
            x.push(idx.iter().map(|&i| f[i]).collect());
            y.push(v);
        }
    }
    let resp = if y1 { "Y1" } else { "Y2" };
    let data = RunData::from_rows(names, resp, x, y).map_err(fit_err(what))?;
    let settings = FitSettings::new(kind);
    let model = settings.fit(&data).map_err(fit_err(what))?;
    Ok((settings, data, model))
}

fn read_levels(data_dir: &Path) -> Result<(Factor5, Factor5), RegenError> {
    let path = data_dir.join("paper-simulation/table3_pb_levels.csv");
    let text = std::fs::read_to_string(&path).map_err(|source| InputError::Io {
        path: path.clone(),
        source,
    })?;
    let mut lo = [f64::NAN; 5];
    let mut hi = [f64::NAN; 5];
    let cols = ["A_N_per_m3", "B_N_per_m3", "C_Pa", "D_Pa", "E_mm"];
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let lines = crate::csv_lines::LineIndex::new(text.as_bytes(), None);
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| bad(&path, 1, "header", &e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let msg = crate::csv_lines::error_message(&e);
            bad(&path, lines.error_line(&e), "row", &msg)
        })?;
        let line = rec.position().map_or(0, |p| lines.line(p));
        let get = |name: &str| -> Result<f64, RegenError> {
            let i = header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| bad(&path, 1, name, "missing column"))?;
            let s = rec.get(i).unwrap_or("");
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(&path, line, name, &format!("{s:?} is not a number")))
        };
        let level = get("level")?;
        let target = if level < 0.0 { &mut lo } else { &mut hi };
        for (k, c) in cols.iter().enumerate() {
            target[k] = get(c)?;
        }
    }
    for k in 0..5 {
        if !(lo[k].is_finite() && hi[k].is_finite() && lo[k] > 0.0 && hi[k] > lo[k]) {
            return Err(bad(
                &path,
                0,
                cols[k],
                "needs a -1 and a +1 row with 0 < low < high",
            ));
        }
    }
    Ok((lo, hi))
}

fn bad(path: &Path, line: u64, field: &str, msg: &str) -> RegenError {
    RegenError::Input(InputError::Field {
        path: path.to_path_buf(),
        line,
        field: field.into(),
        message: msg.into(),
    })
}

/// How far `--target-moisture` may lie from the measured level it names (%).
const TARGET_MOISTURE_TOL_PCT: f64 = 0.5;

/// Checks that `--target-moisture` names a level of `measured` (to
/// [`TARGET_MOISTURE_TOL_PCT`]), before any simulation runs.
fn check_target_moisture(
    measured: &MeasuredSet,
    target_pct: f64,
    measured_path: &Path,
) -> Result<(), RegenError> {
    let levels = measured.levels();
    let nearest = levels
        .iter()
        .map(|l| l.moisture_content_pct)
        .min_by(|a, b| (a - target_pct).abs().total_cmp(&(b - target_pct).abs()));
    // (written so that a NaN target fails too)
    if nearest.is_some_and(|w| (w - target_pct).abs() <= TARGET_MOISTURE_TOL_PCT) {
        return Ok(());
    }
    let listed: Vec<String> = levels
        .iter()
        .map(|l| format!("{}", l.moisture_content_pct))
        .collect();
    Err(RegenError::Setting {
        name: "target_moisture",
        value: target_pct.to_string(),
        why: format!(
            "must name a measured moisture level of {} to {TARGET_MOISTURE_TOL_PCT} % (levels: {} %)",
            measured_path.display(),
            listed.join(", ")
        ),
    })
}

/// Runs the whole chain and writes `DIR/regeneration.json`, `DIR/report.md`,
/// the figures and the coefficient files.
pub fn regenerate(opts: &RegenOptions) -> Result<Regeneration, RegenError> {
    if !(opts.alpha > 0.0 && opts.alpha < 1.0) {
        return Err(RegenError::Setting {
            name: "alpha",
            value: opts.alpha.to_string(),
            why: "must lie in (0, 1)".into(),
        });
    }
    if opts.resolution.replicates == 0 {
        return Err(RegenError::Setting {
            name: "replicates",
            value: "0".into(),
            why: "must be at least 1".into(),
        });
    }
    let t_all = Instant::now();
    let measured_path = opts
        .measured
        .clone()
        .unwrap_or_else(|| opts.data_dir.join("measured/table9_max_load.csv"));
    let measured = MeasuredSet::read(&measured_path)?;
    check_target_moisture(&measured, opts.target_moisture_pct, &measured_path)?;
    let (material, material_file) = load_material(&opts.data_dir, opts.material.as_deref())?;
    let choice = material.choice(Path::new(&material_file))?;
    let (lo, hi) = read_levels(&opts.data_dir)?;
    if hi[4] > opts.resolution.sphere_radius_mm {
        return Err(RegenError::Setting {
            name: "sphere_radius_mm",
            value: opts.resolution.sphere_radius_mm.to_string(),
            why: "must be at least the largest bond radius E of Table 3".into(),
        });
    }
    std::fs::create_dir_all(&opts.out).map_err(io_err(&opts.out))?;
    let mut ctx = Ctx {
        opts,
        b: Builder {
            res: opts.resolution.clone(),
            material: material.clone(),
            choice,
        },
        times: Vec::new(),
        failed: Vec::new(),
        not_peaked: Vec::new(),
    };

    // 1. Plackett-Burman screening.
    let specs = ctx.b.screening_specs(&lo, &hi, opts.seed)?;
    let pb_recs = ctx.stage("screening", specs)?;
    require_ok("screening", &pb_recs, 7)?;
    let (pb_y2_model, pb_y1_model) = ctx.timed("screening-fit", |_| {
        let (_, _, m2) = fit_runs(
            "the screening model of Y2",
            &FACTORS,
            &[0, 1, 2, 3, 4],
            &pb_recs,
            false,
            ModelKind::Linear,
        )?;
        let (_, _, m1) = fit_runs(
            "the screening model of Y1",
            &FACTORS,
            &[0, 1, 2, 3, 4],
            &pb_recs,
            true,
            ModelKind::Linear,
        )?;
        Ok((m2, m1))
    })?;
    let coef = |m: &FittedModel, i: usize| m.coded(Term::Linear(i as u8));
    let pval = |m: &FittedModel, i: usize| {
        m.coefficients
            .iter()
            .find(|c| c.term == Term::Linear(i as u8))
            .and_then(|c| c.p)
    };
    let screening_factors: Vec<ScreeningFactor> = (0..5)
        .map(|i| ScreeningFactor {
            name: FACTORS[i].into(),
            y2_coefficient: coef(&pb_y2_model, i),
            y2_p: pval(&pb_y2_model, i),
            y1_coefficient: coef(&pb_y1_model, i),
            y1_p: pval(&pb_y1_model, i),
            significant: pval(&pb_y2_model, i).is_some_and(|p| p < opts.alpha),
        })
        .collect();
    let screening = PbSummary {
        factors: screening_factors.clone(),
        alpha: opts.alpha,
        y2: FitReport::new(&pb_y2_model, &[]),
        y1: FitReport::new(&pb_y1_model, &[]),
        runs: rows(&pb_recs),
    };

    // 2. Steepest ascent toward the target.
    let levels = measured.levels();
    let target_level = levels
        .iter()
        .min_by(|a, b| {
            (a.moisture_content_pct - opts.target_moisture_pct)
                .abs()
                .total_cmp(&(b.moisture_content_pct - opts.target_moisture_pct).abs())
        })
        .copied()
        .ok_or_else(|| bad(&measured_path, 0, "moisture_content_pct", "no samples"))?;
    let target = target_level.mean_load_n;
    let any_sig = screening_factors.iter().any(|f| f.significant);
    let b: Vec<f64> = screening_factors
        .iter()
        .map(|f| {
            if f.significant || !any_sig {
                f.y2_coefficient
            } else {
                0.0
            }
        })
        .collect();
    let codings: Vec<_> = pb_y2_model.factors.iter().map(|f| f.coding).collect();
    // The centre is simulated first: its load, not the first-order model's
    // intercept (biased by curvature), decides ascent or descent, and the
    // model's predictions along the path are shifted to pass through it.
    let centre_pred = pb_y2_model.predict_coded(&[0.0; 5]);
    let mut mid = [0.0; 5];
    for k in 0..5 {
        mid[k] = 0.5 * (lo[k] + hi[k]);
    }
    let centre_spec = ctx.spec("sa-00".into(), &mid, Some(&[0.0; 5]), opts.seed);
    let centre_recs = ctx.stage("steepest-centre", vec![centre_spec])?;
    let y_centre = centre_recs.first().and_then(|(_, r)| r.y2());
    require_ok("steepest-centre", &centre_recs, 1)?;
    let y0 = y_centre.unwrap_or(centre_pred);
    let rule = doe::steepest::step_to_target(
        &b,
        None,
        y0,
        target,
        ASCENT_TARGET_STEPS,
        ASCENT_MAX_BASE_STEP,
    )
    .map_err(|source| RegenError::Design {
        stage: "steepest-ascent",
        source,
    })?;
    let ascent = rule.ascent;
    // The Box-Behnken region: the textbook step at ASCENT_BASE_STEP.
    let region = doe::steepest::textbook(&b, &codings, None, ASCENT_BASE_STEP, None, 1, ascent)
        .map_err(|source| RegenError::Design {
            stage: "steepest-ascent",
            source,
        })?;
    let path = if rule.base_step > 0.0 {
        Some(
            doe::steepest::textbook(
                &b,
                &codings,
                None,
                rule.base_step,
                None,
                ascent_position(ASCENT_MAX_STEPS),
                ascent,
            )
            .map_err(|source| RegenError::Design {
                stage: "steepest-ascent",
                source,
            })?,
        )
    } else {
        None
    };
    let r_sphere = opts.resolution.sphere_radius_mm;
    let passed = |y: f64| (ascent && y >= target) || (!ascent && y <= target);
    let centre_row = |recs: &[(RunSpec, RunRecord)]| -> Vec<AscentStep> {
        recs.iter()
            .map(|(s, r)| AscentStep {
                k: 0,
                t: 0,
                coded: [0.0; 5],
                actual: factors_of(s),
                predicted_y2_n: y0,
                y2_n: r.y2(),
                y1_mm: r.y1(),
                peak_reached: r.peak_reached,
                campaign: "steepest-centre".into(),
            })
            .collect()
    };
    let mut steps: Vec<AscentStep> = centre_row(&centre_recs);
    let mut truncated = None;
    let mut passed_target = y_centre.is_some_and(|y| y == target);
    if let Some(path) = &path {
        let mut k = 1;
        let mut batch = 1;
        while !passed_target && k <= ASCENT_MAX_STEPS {
            let mut specs = Vec::new();
            let mut ks = Vec::new();
            while specs.len() < ASCENT_BATCH && k <= ASCENT_MAX_STEPS {
                let t = ascent_position(k);
                let a = &path.actual[t];
                let bad = (0..5)
                    .find(|&i| a[i] <= 0.0)
                    .map(|i| format!("{} = {:.4e} <= 0", FACTORS[i], a[i]))
                    .or_else(|| {
                        (a[4] > r_sphere)
                            .then(|| format!("E = {:.4} mm > sphere radius {r_sphere} mm", a[4]))
                    });
                if let Some(why) = bad {
                    truncated = Some(format!(
                        "the path ends before step {k} ({t} base steps), which would set {why}"
                    ));
                    break;
                }
                let mut f = [0.0; 5];
                f.copy_from_slice(a);
                specs.push(ctx.spec(format!("sa-{k:02}"), &f, Some(&path.coded[t]), opts.seed));
                ks.push(k);
                k += 1;
            }
            if specs.is_empty() {
                break;
            }
            let name = format!("steepest-ascent-{batch}");
            let recs = ctx.stage(&name, specs)?;
            for ((s, r), &kk) in recs.iter().zip(&ks) {
                let mut coded = [0.0; 5];
                let t = ascent_position(kk);
                coded.copy_from_slice(&path.coded[t]);
                if r.y2().is_some_and(passed) {
                    passed_target = true;
                }
                steps.push(AscentStep {
                    k: kk,
                    coded,
                    actual: factors_of(s),
                    t,
                    predicted_y2_n: rule.predicted(y0, t),
                    y2_n: r.y2(),
                    y1_mm: r.y1(),
                    peak_reached: r.peak_reached,
                    campaign: name.clone(),
                });
            }
            batch += 1;
            if truncated.is_some() {
                break;
            }
        }
        if passed_target {
            // A step beyond the pair that passed the target was never needed.
            truncated = None;
        } else if truncated.is_none() {
            truncated = Some(format!(
                "the simulated load did not reach the target within {ASCENT_MAX_STEPS} steps ({} base steps)",
                ascent_position(ASCENT_MAX_STEPS)
            ));
        }
        // Refinement: when the first step that passed the target lies 3 or
        // more base steps beyond the last simulated step short of it (the
        // doubling phase), simulate the two points at the thirds of that
        // bracket; up to ASCENT_REFINE_ROUNDS times.
        for _ in 0..ASCENT_REFINE_ROUNDS {
            if !passed_target {
                break;
            }
            let mut by_t: Vec<(usize, Option<f64>)> = steps.iter().map(|s| (s.t, s.y2_n)).collect();
            by_t.sort_by_key(|p| p.0);
            let Some(hi) = by_t.iter().find(|p| p.1.is_some_and(passed)).map(|p| p.0) else {
                break;
            };
            let lo = by_t
                .iter()
                .filter(|p| p.0 < hi && p.1.is_some())
                .map(|p| p.0)
                .max()
                .unwrap_or(0);
            if hi - lo < 3 {
                break;
            }
            let d = hi - lo;
            let ts = [lo + (d + 1) / 3, lo + (2 * d + 1) / 3];
            let mut specs = Vec::new();
            let k0 = steps.len();
            for (q, &t) in ts.iter().enumerate() {
                let mut f = [0.0; 5];
                f.copy_from_slice(&path.actual[t]);
                let k = k0 + q;
                specs.push(ctx.spec(format!("sa-{k:02}"), &f, Some(&path.coded[t]), opts.seed));
            }
            let name = format!("steepest-ascent-{batch}");
            let recs = ctx.stage(&name, specs)?;
            batch += 1;
            for (q, ((s, r), &t)) in recs.iter().zip(&ts).enumerate() {
                let mut coded = [0.0; 5];
                coded.copy_from_slice(&path.coded[t]);
                steps.push(AscentStep {
                    k: k0 + q,
                    coded,
                    actual: factors_of(s),
                    t,
                    predicted_y2_n: rule.predicted(y0, t),
                    y2_n: r.y2(),
                    y1_mm: r.y1(),
                    peak_reached: r.peak_reached,
                    campaign: name.clone(),
                });
            }
        }
    }
    let chosen = steps
        .iter()
        .filter_map(|s| s.y2_n.map(|y| (s.k, (y - target).abs())))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
        .unwrap_or(0);
    let chosen_idx = steps.iter().position(|s| s.k == chosen).unwrap_or(0);
    ctx.say(&format!(
        "stage steepest-ascent: {} from {y0:.2} N toward {target:.2} N, base step {:.4} coded, landed at step {chosen} ({} N){}",
        if ascent { "ascent" } else { "descent" },
        rule.base_step,
        steps[chosen_idx].y2_n.map_or("-".into(), |y| format!("{y:.2}")),
        truncated.as_deref().map_or(String::new(), |t| format!("; {t}"))
    ));
    let mut step_coded = [0.0; 5];
    let mut step_actual = [0.0; 5];
    if let Some(path) = &path {
        step_coded.copy_from_slice(&path.step_coded);
        step_actual.copy_from_slice(&path.step_actual);
    }
    let mut region_step_actual = [0.0; 5];
    region_step_actual.copy_from_slice(&region.step_actual);
    let ascent_summary = AscentSummary {
        target_n: target,
        target_moisture_pct: target_level.moisture_content_pct,
        ascent,
        centre_y2_n: y0,
        base_step_coded: rule.base_step,
        target_steps: ASCENT_TARGET_STEPS,
        gain_n_per_unit: rule.gain_per_unit,
        capped: rule.capped,
        step_coded,
        step_actual,
        steps: steps.clone(),
        chosen: chosen_idx,
        passed_target,
        truncated,
        region_step_actual,
    };

    // 3. Box-Behnken in A, B, D, E around the chosen step.
    let landed = steps[chosen_idx].actual;
    let mut centre = [0.0; 4];
    let mut half = [0.0; 4];
    for (q, &i) in ABDE.iter().enumerate() {
        centre[q] = landed[i];
        let mut h = region_step_actual[i].abs();
        if h == 0.0 {
            h = ASCENT_BASE_STEP * 0.5 * (hi[i] - lo[i]);
        }
        h = h.min(0.5 * centre[q]);
        if i == 4 {
            h = h.min(r_sphere - centre[q]).max(0.25 * h);
        }
        half[q] = h;
    }
    let c_pa = landed[2];
    let bbd = doe::box_behnken(4, BBD_CENTRE_POINTS).map_err(|source| RegenError::Design {
        stage: "box-behnken",
        source,
    })?;
    let mut specs = Vec::new();
    let mut centre_count = 0;
    for r in 0..bbd.runs() {
        let x = bbd.coded_run(r);
        let mut f = [0.0; 5];
        f[2] = c_pa;
        let mut coded5 = [0.0; 5];
        for (q, &i) in ABDE.iter().enumerate() {
            f[i] = centre[q] + x[q] * half[q];
            coded5[i] = x[q];
        }
        // Centre replicates on different packings (the first one on the
        // design pellet), so that pure error is the packing scatter.
        let seed = if x.iter().all(|v| *v == 0.0) {
            centre_count += 1;
            if centre_count == 1 {
                opts.seed
            } else {
                opts.seed + 100 + centre_count
            }
        } else {
            opts.seed
        };
        specs.push(ctx.spec(format!("bbd-{:02}", r + 1), &f, Some(&coded5), seed));
    }
    let bbd_recs = ctx.stage("box-behnken", specs)?;
    require_ok("box-behnken", &bbd_recs, 16)?;
    let names4 = ["A", "B", "D", "E"];
    let (full2, red2, full1) = ctx.timed("box-behnken-fit", |_| {
        let (set2, data2, full2) = fit_runs(
            "the Box-Behnken quadratic of Y2",
            &names4,
            &ABDE,
            &bbd_recs,
            false,
            ModelKind::Quadratic,
        )?;
        let (red2, removed) = fit::reduce(&set2, &data2, REDUCE_ALPHA_OUT, true)
            .map_err(fit_err("the reduced Box-Behnken model of Y2"))?;
        let (_, _, full1) = fit_runs(
            "the Box-Behnken quadratic of Y1",
            &names4,
            &ABDE,
            &bbd_recs,
            true,
            ModelKind::Quadratic,
        )?;
        Ok((full2, (red2, removed), full1))
    })?;
    let bbd_summary = BbdSummary {
        centre,
        half_range: half,
        c_pa,
        y2_full: FitReport::new(&full2, &[]),
        y2_reduced: FitReport::new(&red2.0, &red2.1),
        y1_full: FitReport::new(&full1, &[]),
        runs: rows(&bbd_recs),
    };

    // 4-5. Moisture model, coefficient set, inverse rule.
    let model_dir = opts.out.join("model");
    std::fs::create_dir_all(&model_dir).map_err(io_err(&model_dir))?;
    let (moisture_model, line) = ctx.timed("moisture-model", |_| {
        let mdata = RunData::from_rows(
            &["moisture"],
            "max_load",
            measured
                .samples
                .iter()
                .map(|s| vec![s.moisture_content_pct])
                .collect(),
            measured.samples.iter().map(|s| s.max_load_n).collect(),
        )
        .map_err(fit_err("the moisture model"))?;
        let mm = FitSettings::new(ModelKind::Linear)
            .fit(&mdata)
            .map_err(fit_err("the moisture model"))?;
        let act = mm.actual_coefficients();
        let c0 = act
            .iter()
            .find(|(t, _)| *t == Term::Intercept)
            .map_or(f64::NAN, |v| v.1);
        let c1 = act
            .iter()
            .find(|(t, _)| *t == Term::Linear(0))
            .map_or(f64::NAN, |v| v.1);
        Ok((mm, (c0, c1)))
    })?;
    let t_inv = Instant::now();
    write_tables(&model_dir, &bbd_recs, &measured)?;
    let mut set = export::paper_set(&opts.data_dir)?;
    set.name = fertibond_predictor::FactorName::new();
    let _ = set.name.push_str("regenerated");
    let to_q = |m: &FittedModel, what: &str| m.to_coded_quadratic().map_err(fit_err(what));
    set.moisture_load = to_q(&moisture_model, "the moisture model")?;
    set.max_load = to_q(&full2, "the Box-Behnken quadratic of Y2")?;
    set.displacement = to_q(&full1, "the Box-Behnken quadratic of Y1")?;
    let (m_lo, m_hi) = levels
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), l| {
            (a.min(l.moisture_content_pct), b.max(l.moisture_content_pct))
        });
    set.moisture_range_pct = fertibond_predictor::Range {
        min: m_lo,
        max: m_hi,
    };
    set.fixed_c_pa = c_pa;
    // The template's Table-9 knots lie in the paper's box, not ours: none
    // until the inverse rule has solved ours.
    set.table = heapless::Vec::new();
    set.pellet.density_kg_per_m3 = material.pellet.density_kg_per_m3;
    set.pellet.youngs_modulus_pa = material.pellet.youngs_modulus_pa;
    set.pellet.poisson_ratio = material.pellet.poisson_ratio;
    // The predictor's inverse rule needs Y2 strictly monotone along its
    // path; if the full quadratic is not, try the reduced model, and if
    // neither is, solve with the fit engine's target solver (minimum coded
    // distance from the box centre) and say so.
    let mut inverse_rule = "predictor minimum-distance rule on the full quadratic".to_string();
    let mut predictor_refusal = None;
    let mut pred = match ReferencePredictor::new(&set) {
        Ok(p) => Some(p),
        Err(e_full) => {
            let mut s2 = set.clone();
            s2.max_load = to_q(&red2.0, "the reduced Box-Behnken model of Y2")?;
            let anchored = find_anchor(&set);
            match (anchored, ReferencePredictor::new(&s2)) {
                (Some((anchor, s3, p)), _) => {
                    inverse_rule = format!(
                        "predictor minimum-distance rule on the full quadratic from anchor {anchor:?} (coded; the nearest grid anchor whose path is monotone: from the centre it was refused: {e_full})"
                    );
                    set = s3;
                    Some(p)
                }
                (None, Ok(p)) => {
                    inverse_rule = format!(
                        "predictor minimum-distance rule on the reduced model (the full quadratic was refused from every anchor: {e_full})"
                    );
                    set = s2;
                    Some(p)
                }
                (None, Err(e_red)) => {
                    inverse_rule = "fit engine target solver on the full quadratic (minimum coded distance from the centre)".into();
                    predictor_refusal =
                        Some(format!("full quadratic: {e_full}; reduced model: {e_red}"));
                    None
                }
            }
        }
    };
    ctx.say(&format!("inverse: {inverse_rule}"));
    let mut knots: Vec<(f64, f64, bool, [f64; 4])> = Vec::new();
    for l in &levels {
        let t = l.mean_load_n;
        let p4 = match &pred {
            Some(pred) => {
                let (reach_lo, reach_hi) = pred.reachable_load_n();
                let tc = t.clamp(reach_lo, reach_hi);
                let x = pred
                    .parameters_for_load(tc)
                    .map_err(|source| RegenError::Predictor {
                        what: format!("inverse rule at {} %", l.moisture_content_pct),
                        source,
                    })?;
                let mut p = [0.0; 4];
                for (q, f) in set.max_load.factors().iter().enumerate().take(4) {
                    p[q] = f.coding.decode(x[q]);
                }
                (tc, p)
            }
            None => {
                let sol = solve_clamped(&full2, t).map_err(fit_err("the target solver"))?;
                let mut p = [0.0; 4];
                for (q, v) in sol.actual.iter().enumerate().take(4) {
                    p[q] = *v;
                }
                (sol.predicted, p)
            }
        };
        let (tc, p) = p4;
        knots.push((
            l.moisture_content_pct,
            tc,
            (tc - t).abs() > 1e-6 * t.abs().max(1.0),
            p,
        ));
    }
    let mut table = heapless::Vec::new();
    for (m, _, _, p) in &knots {
        let _ = table.push(ParameterKnot {
            moisture_pct: *m,
            params: *p,
        });
    }
    set.table = table;
    if pred.is_some() {
        pred = Some(
            ReferencePredictor::new(&set).map_err(|source| RegenError::Predictor {
                what: "compiling with the regenerated knots".into(),
                source,
            })?,
        );
    }
    let secs = t_inv.elapsed().as_secs_f64();
    ctx.say(&format!("stage inverse: {secs:.2} s"));
    ctx.times.push(StageTime {
        stage: "inverse".into(),
        seconds: secs,
        runs: 0,
        runs_now: 0,
        run_seconds_sum: 0.0,
    });

    // 6. Validation with replicates on fresh packings.
    let n_rep = opts.resolution.replicates;
    let mut specs = Vec::new();
    for (j, (_, _, _, p)) in knots.iter().enumerate() {
        for r in 1..=n_rep {
            let f = [p[0], p[1], c_pa, p[2], p[3]];
            specs.push(ctx.spec(
                format!("val-{:02}-r{r}", j + 1),
                &f,
                None,
                opts.seed + r as u64,
            ));
        }
    }
    let val_recs = ctx.stage("validation", specs)?;
    let mse = full2.stats.mse;
    let mut validation = Vec::new();
    for (j, (m, tc, clamped, p)) in knots.iter().enumerate() {
        let lvl = levels[j];
        let reps: Vec<&(RunSpec, RunRecord)> =
            val_recs[j * n_rep..(j + 1) * n_rep].iter().collect();
        let sims: Vec<Option<f64>> = reps.iter().map(|(_, r)| r.y2()).collect();
        let ok: Vec<f64> = sims.iter().flatten().copied().collect();
        let (mean, sd) = if ok.is_empty() {
            (f64::NAN, None)
        } else {
            crate::stats::mean_sd(&ok)
        };
        let u = match (
            sd,
            crate::stats::t_quantile(0.975, ok.len().saturating_sub(1) as f64),
        ) {
            (Some(sd), Some(t)) => Some(t * (sd * sd / ok.len() as f64 + mse).sqrt()),
            _ => None,
        };
        let coded: Vec<f64> = set
            .max_load
            .factors()
            .iter()
            .zip(p)
            .map(|(f, v)| f.coding.code(*v))
            .collect();
        let mut xc = [0.0; 4];
        xc.copy_from_slice(&coded);
        validation.push(ValidationRow {
            moisture_content_pct: *m,
            measured_n: lvl.mean_load_n,
            measured_sd_n: lvl.sd_load_n,
            line_n: line.0 + line.1 * *m,
            target_n: *tc,
            clamped: *clamped,
            params: *p,
            surface_n: match &pred {
                Some(p) => p.surface_load_n(&xc),
                None => full2.predict_coded(&coded),
            },
            simulated_n: sims,
            seeds: reps.iter().map(|(s, _)| s.config.pellet.seed).collect(),
            simulated_mean_n: mean,
            simulated_sd_n: sd,
            relative_error: (mean - lvl.mean_load_n).abs() / lvl.mean_load_n,
            stated_u95_n: u,
            within_u95: u.map(|u| (mean - lvl.mean_load_n).abs() <= u),
        });
    }
    let errs: Vec<f64> = validation
        .iter()
        .map(|v| v.relative_error)
        .filter(|e| e.is_finite())
        .collect();
    let mean_relative_error = if errs.is_empty() {
        f64::NAN
    } else {
        errs.iter().sum::<f64>() / errs.len() as f64
    };

    // 7. Export.
    let coefficient_files = ctx.timed("export", |_| {
        export_set(
            &opts.out.join("coefficients"),
            &set,
            predictor_refusal.is_some(),
        )
    })?;

    let mut regen = Regeneration {
        resolution: opts.resolution.clone(),
        seed: opts.seed,
        measured_file: measured_path.display().to_string(),
        material_file,
        material,
        contact: choice,
        screening,
        ascent: ascent_summary,
        bbd: bbd_summary,
        moisture_model: FitReport::new(&moisture_model, &[]),
        moisture_line: line,
        validation,
        mean_relative_error,
        inverse_rule,
        predictor_refusal,
        coefficient_files,
        stage_times: ctx.times,
        failed_runs: ctx.failed,
        peak_not_reached: ctx.not_peaked,
    };
    let models = Models {
        pb_y2: pb_y2_model,
        bbd_y2_reduced: red2.0,
    };
    let t0 = Instant::now();
    super::report::write(&opts.out, &opts.data_dir, &mut regen, &models)?;
    let secs = t0.elapsed().as_secs_f64();
    regen.stage_times.push(StageTime {
        stage: "report".into(),
        seconds: secs,
        runs: 0,
        runs_now: 0,
        run_seconds_sum: 0.0,
    });
    regen.stage_times.push(StageTime {
        stage: "total".into(),
        seconds: t_all.elapsed().as_secs_f64(),
        runs: regen.stage_times.iter().map(|s| s.runs).sum(),
        runs_now: regen.stage_times.iter().map(|s| s.runs_now).sum(),
        run_seconds_sum: regen.stage_times.iter().map(|s| s.run_seconds_sum).sum(),
    });
    if !opts.quiet {
        eprintln!("stage report: {secs:.2} s");
        eprintln!("total: {:.1} s", t_all.elapsed().as_secs_f64());
    }
    let json_path = opts.out.join("regeneration.json");
    let text = serde_json::to_string_pretty(&regen).map_err(|e| RegenError::Io {
        path: json_path.clone(),
        source: std::io::Error::other(e),
    })?;
    campaign::store::atomic_write(&json_path, text.as_bytes())?;
    Ok(regen)
}

fn load_material(
    data_dir: &Path,
    material: Option<&Path>,
) -> Result<(MaterialFile, String), RegenError> {
    Ok(match material {
        Some(p) => (MaterialFile::read(p)?, p.display().to_string()),
        None => (
            MaterialFile::from_data_dir(data_dir)?,
            "data/measured/table1_intrinsic.csv + table2_contact_ranges.csv".into(),
        ),
    })
}

/// Plans the screening stage of a regeneration into `dir` (what
/// `fertibond campaign plan` does): the same specs and settings hash as the
/// `screening` campaign of `regenerate` with the same options.
pub fn plan_screening(
    dir: &Path,
    data_dir: &Path,
    material: Option<&Path>,
    res: &Resolution,
    seed: u64,
    force: bool,
) -> Result<campaign::Campaign, RegenError> {
    let (material, name) = load_material(data_dir, material)?;
    let choice = material.choice(Path::new(&name))?;
    let (lo, hi) = read_levels(data_dir)?;
    let b = Builder {
        res: res.clone(),
        material,
        choice,
    };
    let specs = b.screening_specs(&lo, &hi, seed)?;
    let settings = StageSettings {
        stage: "screening",
        resolution: res,
        seed,
        material: &b.material,
    };
    Ok(campaign::plan_with(
        dir,
        "screening",
        &settings,
        &specs,
        force,
    )?)
}

/// The target solver, with an unreachable target moved toward the centre's
/// prediction (bisection, 40 halvings) to the nearest reachable load.
fn solve_clamped(model: &FittedModel, target: f64) -> Result<fit::TargetSolution, FitError> {
    let opts = fit::TargetOptions::default();
    match fit::solve_target(model, target, &opts) {
        Ok(s) => Ok(s),
        Err(e) => {
            let centre = model.predict_coded(&vec![0.0; model.factors.len()]);
            let (mut ok, mut bad) = (centre, target);
            let mut best = fit::solve_target(model, ok, &opts).map_err(|_| e)?;
            for _ in 0..40 {
                let mid = 0.5 * (ok + bad);
                match fit::solve_target(model, mid, &opts) {
                    Ok(s) => {
                        ok = mid;
                        best = s;
                    }
                    Err(_) => bad = mid,
                }
            }
            Ok(best)
        }
    }
}

/// Anchor grid for the inverse rule: every coded point of
/// `{-0.5, 0, 0.5}^4`, nearest the centre first (ties in lexicographic
/// order). The first anchor from which the predictor accepts the set wins.
fn find_anchor(set: &CoefficientSet) -> Option<([f64; 4], CoefficientSet, ReferencePredictor)> {
    let levels = [-0.5, 0.0, 0.5];
    let mut anchors = Vec::new();
    for a in levels {
        for b in levels {
            for d in levels {
                for e in levels {
                    anchors.push([a, b, d, e]);
                }
            }
        }
    }
    anchors.sort_by(|x, y| {
        let n = |v: &[f64; 4]| v.iter().map(|c| c * c).sum::<f64>();
        n(x).total_cmp(&n(y))
    });
    anchors.into_iter().find_map(|anchor| {
        let mut s = set.clone();
        s.inverse.anchor_coded = anchor;
        ReferencePredictor::new(&s).ok().map(|p| (anchor, s, p))
    })
}

fn write_tables(
    dir: &Path,
    bbd: &[(RunSpec, RunRecord)],
    measured: &MeasuredSet,
) -> Result<(), RegenError> {
    let mut t7 = String::from("run,A_N_per_m3,B_N_per_m3,D_Pa,E_mm,Y1_displacement_mm,Y2_load_N\n");
    let mut k = 0;
    for (s, r) in bbd {
        if let (Some(y1), Some(y2)) = (r.y1(), r.y2()) {
            k += 1;
            let f = factors_of(s);
            t7.push_str(&format!(
                "{k},{},{},{},{},{y1},{y2}\n",
                f[0], f[1], f[3], f[4]
            ));
        }
    }
    let bbd_path = dir.join("bbd_runs.csv");
    std::fs::write(&bbd_path, t7).map_err(io_err(&bbd_path))?;
    let mut ms = String::from("sample_id,moisture_content_pct,max_load_N\n");
    for s in &measured.samples {
        ms.push_str(&format!(
            "{},{},{}\n",
            s.sample_id.replace(',', ";"),
            s.moisture_content_pct,
            s.max_load_n
        ));
    }
    let m_path = dir.join("measured.csv");
    std::fs::write(&m_path, ms).map_err(io_err(&m_path))
}

fn export_set(dir: &Path, set: &CoefficientSet, refused: bool) -> Result<Vec<String>, RegenError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let json = export::json::to_string(set)?;
    // A set the predictor refuses gets no blob and no Rust module (it must
    // not pass for a usable built-in set); stale ones are removed.
    let blob = if refused {
        None
    } else {
        Some(export::blob::to_bytes(set)?)
    };
    let provenance = vec![
        "Regenerate: cargo run --release -p fertibond -- regenerate --quick --out DIR".to_string(),
        "(DIR/coefficients/regenerated.rs). Sources: fertibond's own DEM campaigns (Plackett-Burman,".into(),
        "steepest ascent, Box-Behnken) and the measured loads; see DIR/report.md.".into(),
    ];
    let rust = export::rust::module(set, "REGENERATED", &provenance);
    let mut out = Vec::new();
    for (name, bytes) in [
        ("regenerated.json", Some(json.into_bytes())),
        ("regenerated.blob", blob),
        ("regenerated.rs", (!refused).then(|| rust.into_bytes())),
    ] {
        let Some(bytes) = bytes else {
            let _ = std::fs::remove_file(dir.join(name));
            continue;
        };
        let p = dir.join(name);
        campaign::store::atomic_write(&p, &bytes)?;
        out.push(p.display().to_string());
    }
    Ok(out)
}
