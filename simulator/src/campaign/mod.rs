//! Campaigns of compression simulations that lose nothing and scale past
//! one machine: the crate's one batch runner, used by the regeneration
//! ([`crate::regen`]) and the convergence study
//! ([`crate::study::convergence`]).
//!
//! # Layout
//!
//! A campaign is a directory:
//!
//! ```text
//! DIR/campaign.json       name, settings hash, run ids in design order
//! DIR/settings.json       the settings the campaign was planned with
//! DIR/settings.hash       their hash (16 hex digits, see `store`)
//! DIR/design.csv          one row per run: id, factors (coded and actual), seed
//! DIR/runs/ID/spec.json   the run's spec: id, factors, full DEM config
//! DIR/runs/ID/result.json its result (status ok or failed, with the error)
//! DIR/runs/ID/curve.csv   its force-displacement curve
//! DIR/results.csv         all results, one row per run, in design order
//! ```
//!
//! # Guarantees
//!
//! - Every file is written atomically (temp file + fsync + rename), and a
//!   run's `result.json` is written last, after its curve. A run counts as
//!   finished when its `result.json` parses and records the hash of the
//!   current spec. Killing the process at any moment (SIGKILL included) and
//!   running again therefore resumes: finished runs are skipped, the others
//!   rerun from scratch, and none is lost or half-written.
//! - A run that fails (the DEM diverges, a parameter is refused, or the
//!   engine panics) is recorded with `status = "failed"` and its error; it
//!   is counted, listed in `results.csv` and reported, never dropped.
//! - Planning into a directory that holds a campaign with another settings
//!   hash is refused ([`CampaignError::SettingsChanged`]) unless `force`;
//!   with `force` the specs are rewritten and results whose spec changed are
//!   rerun.
//! - Runs are spread over a rayon pool, one per thread, each serial inside
//!   (DEM `threads = 0`); only when there are fewer pending runs than
//!   threads does each run use the engine's two-thread split on the idle
//!   cores ([`inner_threads`]), which gives the same bits as the serial
//!   step. A run's result depends only on its spec, so the campaign
//!   is the same bit for bit whatever the thread count, the order in which
//!   runs finish and whether it was interrupted; `results.csv` holds no
//!   wall-clock times so that it can be compared byte for byte.
//! - For a cluster: [`plan`] writes the specs, [`run_one`] runs one spec
//!   (`fertibond campaign run-one DIR/runs/ID/spec.json`), [`collect`]
//!   aggregates, and [`slurm_script`] writes a SLURM job array over the
//!   specs.

mod error;
pub mod schedule;
mod slurm;
pub mod store;

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::dem::{CompressionConfig, CompressionResult, CompressionTest};
use crate::effects::{run_with_mapping, Mapping};

pub use error::CampaignError;
pub use slurm::{slurm_script, try_slurm_script, SlurmOptions};

/// Version of the on-disk layout.
pub const LAYOUT_VERSION: u32 = 1;

/// One factor of a run: its name, coded and actual value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FactorValue {
    /// Factor name (`A` .. `E`, or `moisture`).
    pub name: String,
    /// Coded value (-), if the run belongs to a coded design.
    pub coded: Option<f64>,
    /// Actual value, in the unit of the factor (A, B: N/m^3; C, D: Pa; E: mm; moisture: %).
    pub actual: f64,
}

/// Everything needed to run one simulation, and nothing else.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Run id: a short file-name-safe label (`pb-01`), unique in its campaign.
    pub id: String,
    /// The factors this run sets (for tables; `config` is authoritative,
    /// except that a factor named after an effect of [`crate::effects`]
    /// makes the run that effect's at the factor's value: [`RunSpec::effect`]).
    pub factors: Vec<FactorValue>,
    /// The full DEM configuration.
    pub config: CompressionConfig,
}

impl RunSpec {
    /// The spec's hash (16 hex digits).
    pub fn hash(&self) -> String {
        store::hash_json(self).unwrap_or_else(|_| "unhashable".into())
    }

    /// The effect mapping of [`crate::effects`] that a factor names (the
    /// discrepancy workflow's sensitivity campaign: factor `swelling` =
    /// magnitude 0.5, `bond_weakening_d` = the partial mapping on D alone),
    /// with its magnitude; the run then goes through
    /// [`crate::effects::run_with_mapping`].
    pub fn effect(&self) -> Option<(Mapping, f64)> {
        self.factors
            .iter()
            .find_map(|f| Mapping::parse(&f.name).ok().map(|k| (k, f.actual)))
    }

    fn check_id(&self) -> Result<(), CampaignError> {
        let ok = !self.id.is_empty()
            && self.id.len() <= 64
            && self
                .id
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            && !self.id.starts_with('-');
        if ok {
            Ok(())
        } else {
            Err(CampaignError::BadRunId {
                id: self.id.clone(),
                why: "must be 1-64 characters of A-Z, a-z, 0-9, '-' or '_', not starting with '-'",
            })
        }
    }
}

/// Whether a run succeeded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// The simulation finished.
    Ok,
    /// It failed; `error` says why.
    Failed,
}

/// The stored result of one run (`runs/ID/result.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRecord {
    /// Run id.
    pub id: String,
    /// Hash of the spec this result belongs to.
    pub spec_hash: String,
    /// Outcome.
    pub status: RunStatus,
    /// The error chain of a failed run.
    pub error: Option<String>,
    /// Y2, the peak load (N).
    #[serde(rename = "peak_load_N")]
    pub peak_load_n: Option<f64>,
    /// Y1, the plate travel at the peak (mm).
    pub displacement_at_peak_mm: Option<f64>,
    /// Initial stiffness (N/mm).
    #[serde(rename = "initial_stiffness_N_per_mm")]
    pub initial_stiffness_n_per_mm: Option<f64>,
    /// Travel at the first broken bond (mm).
    pub first_break_mm: Option<f64>,
    /// Why the run stopped (the DEM engine's `StopReason`, snake_case).
    pub stop_reason: Option<String>,
    /// Whether the load fell past its peak before the run stopped (false:
    /// Y2 is the largest load at the travel cap, not a peak).
    #[serde(default)]
    pub peak_reached: Option<bool>,
    /// Time steps taken.
    pub steps: Option<u64>,
    /// The time step of the run (s); absent in records of older layouts.
    #[serde(default)]
    pub dt_s: Option<f64>,
    /// Spheres in the pellet.
    pub spheres: Option<usize>,
    /// Bonds at formation.
    pub bonds: Option<usize>,
    /// Final state hash of the DEM system (16 hex digits).
    pub state_hash: Option<String>,
    /// Wall-clock time of the run (s); not part of `results.csv`.
    pub wall_time_s: f64,
    /// Threads inside the run (1: serial; [`inner_threads`]); absent in
    /// records of older layouts (they ran serially). Its core time is
    /// `wall_time_s * threads`.
    #[serde(default)]
    pub threads: Option<usize>,
}

impl RunRecord {
    /// Y2 (N) of a successful run.
    pub fn y2(&self) -> Option<f64> {
        match self.status {
            RunStatus::Ok => self.peak_load_n,
            RunStatus::Failed => None,
        }
    }
    /// Y1 (mm) of a successful run.
    pub fn y1(&self) -> Option<f64> {
        match self.status {
            RunStatus::Ok => self.displacement_at_peak_mm,
            RunStatus::Failed => None,
        }
    }
}

/// The campaign's index file (`campaign.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignIndex {
    /// Layout version ([`LAYOUT_VERSION`]).
    pub layout_version: u32,
    /// Free-form name (`screening`, `bbd`, ...).
    pub name: String,
    /// Hash of the settings and all specs.
    pub settings_hash: String,
    /// Run ids in design order.
    pub runs: Vec<String>,
}

/// A planned campaign on disk.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// Its directory.
    pub dir: PathBuf,
    /// Its index.
    pub index: CampaignIndex,
}

/// Paths of one run's files.
pub fn run_dir(dir: &Path, id: &str) -> PathBuf {
    dir.join("runs").join(id)
}

fn io<T>(r: std::io::Result<T>, p: &Path) -> Result<T, CampaignError> {
    r.map_err(|e| CampaignError::io(p, e))
}

/// Plans a campaign: writes the settings, their hash, the design table and
/// every spec into `dir` (created if needed). `settings` is any serializable
/// description of how the specs were made; the hash covers it and the specs.
/// An existing campaign with another hash is refused unless `force`.
pub fn plan<S: Serialize>(
    dir: &Path,
    name: &str,
    settings: &S,
    specs: &[RunSpec],
) -> Result<Campaign, CampaignError> {
    plan_with(dir, name, settings, specs, false)
}

/// [`plan`] with the `force` switch.
pub fn plan_with<S: Serialize>(
    dir: &Path,
    name: &str,
    settings: &S,
    specs: &[RunSpec],
    force: bool,
) -> Result<Campaign, CampaignError> {
    let mut seen = std::collections::BTreeSet::new();
    for s in specs {
        s.check_id()?;
        if !seen.insert(s.id.as_str()) {
            return Err(CampaignError::BadRunId {
                id: s.id.clone(),
                why: "used by two runs",
            });
        }
    }
    let settings_json = serde_json::to_value(settings).map_err(|source| CampaignError::Json {
        path: dir.join("settings.json"),
        source,
    })?;
    let spec_hashes: Vec<String> = specs.iter().map(RunSpec::hash).collect();
    let hash = store::hash_json(&(&settings_json, &spec_hashes)).map_err(|source| {
        CampaignError::Json {
            path: dir.join("settings.json"),
            source,
        }
    })?;
    let index_path = dir.join("campaign.json");
    if index_path.exists() {
        let old: CampaignIndex = store::read_json(&index_path)?;
        if old.settings_hash == hash {
            remove_stale_temporaries(dir, &old.runs);
            return Ok(Campaign {
                dir: dir.to_path_buf(),
                index: old,
            });
        }
        if !force {
            return Err(CampaignError::SettingsChanged {
                dir: dir.to_path_buf(),
                found: old.settings_hash,
                expected: hash,
            });
        }
    }
    io(std::fs::create_dir_all(dir.join("runs")), dir)?;
    store::remove_temporaries(dir);
    for s in specs {
        let rd = run_dir(dir, &s.id);
        io(std::fs::create_dir_all(&rd), &rd)?;
        store::remove_temporaries(&rd);
        store::write_json(&rd.join("spec.json"), s)?;
    }
    store::write_json(&dir.join("settings.json"), &settings_json)?;
    store::atomic_write(&dir.join("settings.hash"), format!("{hash}\n").as_bytes())?;
    store::atomic_write(&dir.join("design.csv"), design_csv(specs).as_bytes())?;
    let index = CampaignIndex {
        layout_version: LAYOUT_VERSION,
        name: name.to_string(),
        settings_hash: hash,
        runs: specs.iter().map(|s| s.id.clone()).collect(),
    };
    // The index goes last: a campaign without it is not yet planned.
    store::write_json(&index_path, &index)?;
    Ok(Campaign {
        dir: dir.to_path_buf(),
        index,
    })
}

fn remove_stale_temporaries(dir: &Path, runs: &[String]) {
    store::remove_temporaries(dir);
    for id in runs {
        store::remove_temporaries(&run_dir(dir, id));
    }
}

fn design_csv(specs: &[RunSpec]) -> String {
    let mut names: Vec<String> = Vec::new();
    for s in specs {
        for f in &s.factors {
            if !names.contains(&f.name) {
                names.push(f.name.clone());
            }
        }
    }
    let mut out = String::from("run_id");
    for n in &names {
        out.push_str(&format!(",{n}_coded,{}", actual_column(n)));
    }
    out.push_str(",packing_seed\n");
    for s in specs {
        out.push_str(&s.id);
        for n in &names {
            match s.factors.iter().find(|f| &f.name == n) {
                Some(f) => {
                    out.push(',');
                    if let Some(c) = f.coded {
                        out.push_str(&c.to_string());
                    }
                    out.push_str(&format!(",{}", f.actual));
                }
                None => out.push_str(",,"),
            }
        }
        out.push_str(&format!(",{}\n", s.config.pellet.seed));
    }
    out
}

/// The unit-suffixed column name of a factor's actual value.
pub fn actual_column(name: &str) -> String {
    match name {
        "A" => "A_N_per_m3".into(),
        "B" => "B_N_per_m3".into(),
        "C" => "C_Pa".into(),
        "D" => "D_Pa".into(),
        "E" => "E_mm".into(),
        "moisture" => "moisture_content_pct".into(),
        other => other.to_string(),
    }
}

impl Campaign {
    /// Opens a planned campaign.
    pub fn open(dir: &Path) -> Result<Self, CampaignError> {
        let p = dir.join("campaign.json");
        if !p.exists() {
            return Err(CampaignError::NotACampaign(dir.to_path_buf()));
        }
        Ok(Campaign {
            dir: dir.to_path_buf(),
            index: store::read_json(&p)?,
        })
    }

    /// The spec of run `id`.
    pub fn spec(&self, id: &str) -> Result<RunSpec, CampaignError> {
        store::read_json(&run_dir(&self.dir, id).join("spec.json"))
    }

    /// All specs in design order.
    pub fn specs(&self) -> Result<Vec<RunSpec>, CampaignError> {
        self.index.runs.iter().map(|id| self.spec(id)).collect()
    }

    /// The finished result of `spec`, if any (a result of an older spec is
    /// not finished).
    pub fn finished(&self, spec: &RunSpec) -> Option<RunRecord> {
        finished_record(&run_dir(&self.dir, &spec.id), spec)
    }

    /// Why the `result.json` of `spec` cannot be read, if it exists but is
    /// not valid JSON of a run record (empty, truncated, edited); such a run
    /// counts as pending and runs again.
    pub fn unreadable_result(&self, spec: &RunSpec) -> Option<String> {
        let p = run_dir(&self.dir, &spec.id).join("result.json");
        if !p.exists() {
            return None;
        }
        match store::read_json::<RunRecord>(&p) {
            Ok(_) => None,
            Err(e) => Some(crate::error_chain::error_chain(&e)),
        }
    }

    /// The specs that have no finished result yet.
    pub fn pending(&self) -> Result<Vec<RunSpec>, CampaignError> {
        Ok(self
            .specs()?
            .into_iter()
            .filter(|s| self.finished(s).is_none())
            .collect())
    }

    /// Runs every pending spec on a pool of `threads` threads (0: rayon's
    /// default), showing a progress bar with an ETA unless `quiet` or stderr
    /// is not a terminal. Returns the number of runs done now.
    pub fn run_pending(&self, threads: usize, quiet: bool) -> Result<usize, CampaignError> {
        let pending = self.pending()?;
        let n = pending.len();
        if n == 0 {
            return Ok(0);
        }
        let bar = if quiet {
            indicatif::ProgressBar::hidden()
        } else {
            let b = indicatif::ProgressBar::new(n as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{prefix} [{elapsed_precise}] {bar:30} {pos}/{len} runs, ETA {eta}  {msg}",
            ) {
                b.set_style(style);
            }
            b.set_prefix(self.index.name.clone());
            b
        };
        let dir = self.dir.clone();
        // `inner`: threads inside each run (`inner_threads`)
        let work = |s: &RunSpec, inner: usize| -> Result<(), CampaignError> {
            let rec = execute(&run_dir(&dir, &s.id), s, inner)?;
            if rec.status == RunStatus::Failed {
                bar.println(format!(
                    "run {} failed: {}",
                    rec.id,
                    rec.error.as_deref().unwrap_or("?")
                ));
            }
            bar.inc(1);
            Ok(())
        };
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| CampaignError::Pool {
                    threads,
                    why: e.to_string(),
                })?;
            let inner = inner_threads(pool.current_num_threads(), n);
            pool.install(|| pending.par_iter().try_for_each(|s| work(s, inner)))?;
        }
        #[cfg(not(feature = "parallel"))]
        {
            let _ = threads;
            pending.iter().try_for_each(|s| work(s, 1))?;
        }
        bar.finish_and_clear();
        Ok(n)
    }

    /// All finished records in design order (`None` for runs not finished).
    pub fn records(&self) -> Result<Vec<(RunSpec, Option<RunRecord>)>, CampaignError> {
        Ok(self
            .specs()?
            .into_iter()
            .map(|s| {
                let r = self.finished(&s);
                (s, r)
            })
            .collect())
    }

    /// Like [`Campaign::records`], but every run must be finished.
    pub fn complete_records(&self) -> Result<Vec<(RunSpec, RunRecord)>, CampaignError> {
        let recs = self.records()?;
        let missing: Vec<&str> = recs
            .iter()
            .filter(|(_, r)| r.is_none())
            .map(|(s, _)| s.id.as_str())
            .collect();
        if let Some(first) = missing.first() {
            return Err(CampaignError::Incomplete {
                dir: self.dir.clone(),
                missing: missing.len(),
                total: recs.len(),
                first: (*first).to_string(),
            });
        }
        Ok(recs
            .into_iter()
            .filter_map(|(s, r)| r.map(|r| (s, r)))
            .collect())
    }
}

fn finished_record(rd: &Path, spec: &RunSpec) -> Option<RunRecord> {
    let r: RunRecord = store::read_json(&rd.join("result.json")).ok()?;
    (r.spec_hash == spec.hash() && r.id == spec.id).then_some(r)
}

/// Runs the spec file at `spec_path` (in `DIR/runs/ID/`) unless its result
/// is already there, and returns the record.
pub fn run_one(spec_path: &Path) -> Result<RunRecord, CampaignError> {
    let spec: RunSpec = store::read_json(spec_path)?;
    spec.check_id()?;
    let rd = spec_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    if let Some(r) = finished_record(&rd, &spec) {
        return Ok(r);
    }
    execute(&rd, &spec, 1)
}

/// Threads inside each run when `runs` runs share a pool of `cores`
/// threads: one per run, unless there are fewer runs than cores, when each
/// run gets its share of the idle cores (the engine's split uses two, so a
/// share of two or more means two).
pub fn inner_threads(cores: usize, runs: usize) -> usize {
    if runs == 0 || runs >= cores {
        1
    } else {
        cores / runs
    }
}

/// Runs `spec` and stores curve and result in `rd`, result last. The curve
/// of an earlier run is removed first, so that a run that fails leaves no
/// curve that could pass for its own.
fn execute(rd: &Path, spec: &RunSpec, threads: usize) -> Result<RunRecord, CampaignError> {
    io(std::fs::create_dir_all(rd), rd)?;
    let curve = rd.join("curve.csv");
    match std::fs::remove_file(&curve) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(CampaignError::io(&curve, e))
        }
        _ => {}
    }
    let start = Instant::now();
    let mut cfg = spec.config.clone();
    cfg.threads = if threads > 1 { threads } else { 0 };
    cfg.vtk_every_mm = None;
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| simulate(spec, cfg)));
    let wall = start.elapsed().as_secs_f64();
    let mut rec = RunRecord {
        id: spec.id.clone(),
        spec_hash: spec.hash(),
        status: RunStatus::Failed,
        error: None,
        peak_load_n: None,
        displacement_at_peak_mm: None,
        initial_stiffness_n_per_mm: None,
        first_break_mm: None,
        stop_reason: None,
        peak_reached: None,
        steps: None,
        dt_s: None,
        spheres: None,
        bonds: None,
        state_hash: None,
        wall_time_s: wall,
        threads: Some(threads.max(1)),
    };
    match outcome {
        Ok(Ok(r)) => {
            store::atomic_write(&curve, curve_csv(&r).as_bytes())?;
            rec.status = RunStatus::Ok;
            rec.peak_load_n = Some(r.peak_load_n);
            rec.displacement_at_peak_mm = Some(r.displacement_at_peak_mm);
            rec.initial_stiffness_n_per_mm = r.initial_stiffness_n_per_mm;
            rec.first_break_mm = r.first_break_mm;
            // The engine's own snake_case name (`load_dropped`, ...).
            rec.stop_reason = serde_json::to_value(r.stop_reason)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string));
            rec.peak_reached = Some(r.peak_reached);
            rec.steps = Some(r.steps);
            rec.dt_s = Some(r.dt_s);
            rec.spheres = Some(r.pellet.spheres);
            rec.bonds = Some(r.pellet.bonds);
            rec.state_hash = Some(format!("{:016x}", r.state_hash));
        }
        Ok(Err(e)) => {
            rec.error = Some(crate::error_chain::error_chain(e.as_ref()));
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            rec.error = Some(format!("the DEM engine panicked: {what}"));
        }
    }
    store::write_json(&rd.join("result.json"), &rec)?;
    Ok(rec)
}

/// The simulation of `spec` with the configuration `cfg`: with the effect
/// a factor names ([`RunSpec::effect`]), or of the configuration alone.
fn simulate(
    spec: &RunSpec,
    cfg: CompressionConfig,
) -> Result<CompressionResult, Box<dyn std::error::Error + Send + Sync>> {
    Ok(match spec.effect() {
        Some((mapping, m)) => run_with_mapping(&cfg, Some(mapping), m, &mut ())?,
        None => CompressionTest::new(cfg).and_then(|t| t.run(&mut ()))?,
    })
}

/// The force-displacement curve as CSV (displacement, loads, bonds), in
/// Rust's shortest round-trip float form.
fn curve_csv(r: &crate::dem::CompressionResult) -> String {
    let mut s =
        String::from("time_s,displacement_mm,load_top_N,load_bottom_N,intact_bonds,broken_bonds\n");
    for row in &r.curve {
        s.push_str(&format!(
            "{},{},{},{},{},{}\n",
            row.time_s,
            row.displacement_mm,
            row.load_top_n,
            row.load_bottom_n,
            row.intact_bonds,
            row.broken_bonds
        ));
    }
    s
}

/// Reads a run's stored curve as (displacement mm, top load N) pairs.
pub fn read_curve(dir: &Path, id: &str) -> Result<Vec<(f64, f64)>, CampaignError> {
    let p = run_dir(dir, id).join("curve.csv");
    let text = io(std::fs::read_to_string(&p), &p)?;
    Ok(text
        .lines()
        .skip(1)
        .filter_map(|l| {
            let mut it = l.split(',');
            let _t = it.next()?;
            let d: f64 = it.next()?.parse().ok()?;
            let f: f64 = it.next()?.parse().ok()?;
            Some((d, f))
        })
        .collect())
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Aggregates the campaign's results into `DIR/results.csv` (atomically) and
/// returns the finished records in design order. Runs without a result are
/// listed with status `pending`. The file holds no wall-clock times, so two
/// campaigns of the same specs give the same bytes.
pub fn collect(campaign: &Campaign) -> Result<Vec<(RunSpec, Option<RunRecord>)>, CampaignError> {
    let recs = campaign.records()?;
    let mut out = String::from(
        "run_id,status,A_N_per_m3,B_N_per_m3,C_Pa,D_Pa,E_mm,packing_seed,sphere_radius_mm,\
         Y1_displacement_mm,Y2_load_N,initial_stiffness_N_per_mm,first_break_mm,stop_reason,\
         peak_reached,steps,spheres,bonds,state_hash,error\n",
    );
    for (s, r) in &recs {
        let b = &s.config.bond;
        let status = match r.as_ref().map(|r| r.status) {
            Some(RunStatus::Ok) => "ok",
            Some(RunStatus::Failed) => "failed",
            None => "pending",
        };
        out.push_str(&format!(
            "{},{status},{},{},{},{},{},{},{},",
            s.id,
            b.normal_stiffness_n_per_m3,
            b.shear_stiffness_n_per_m3,
            b.critical_normal_stress_pa,
            b.critical_shear_stress_pa,
            b.bond_radius_mm,
            s.config.pellet.seed,
            s.config.pellet.sphere_radius_mm
        ));
        match r {
            Some(r) => out.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{}\n",
                opt(r.displacement_at_peak_mm),
                opt(r.peak_load_n),
                opt(r.initial_stiffness_n_per_mm),
                opt(r.first_break_mm),
                r.stop_reason.clone().unwrap_or_default(),
                r.peak_reached.map(|v| v.to_string()).unwrap_or_default(),
                r.steps.map(|v| v.to_string()).unwrap_or_default(),
                r.spheres.map(|v| v.to_string()).unwrap_or_default(),
                r.bonds.map(|v| v.to_string()).unwrap_or_default(),
                r.state_hash.clone().unwrap_or_default(),
                csv_field(r.error.as_deref().unwrap_or(""))
            )),
            None => out.push_str(",,,,,,,,,,\n"),
        }
    }
    store::atomic_write(&campaign.dir.join("results.csv"), out.as_bytes())?;
    Ok(recs)
}
