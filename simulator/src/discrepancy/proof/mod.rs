//! The independent proof of the diagnosis: data sets with a hidden effect
//! made from fresh DEM runs, none of which the diagnosis's sensitivity
//! cache holds (`fertibond diagnose --proof DIR`).
//!
//! `synth` samples the 57 runs of the cache whose surfaces the diagnosis
//! scores with, so its confusion matrix is in-sample. The proof's data
//! differ from the cache in everything a real measurement can differ in:
//!
//! - **packings**: seeds the cache does not use ([`ProofDesign::packings`]),
//!   at several pellet lengths ([`ProofDesign::lengths_mm`]);
//! - **laws**: four moisture laws ([`design::LawKind`]), only one of them
//!   the library's threshold-linear form;
//! - **mappings**: the library's effects through their full mappings and
//!   through partial ones (C only, D only, A only);
//! - **effects outside the library** ([`design::OutOfLibrary`]): friction,
//!   restitution, density and particle size;
//! - **offsets** per response (another machine or batch) and two noise
//!   levels; no-effect sets on pools of other packings.
//!
//! The DEM runs are a campaign of [`crate::campaign`] in `DIR/campaign`
//! (atomic, resumable, `--plan-only` for a cluster): every packing's
//! no-effect run and every hidden effect at the design's magnitudes on the
//! effect packings, on the base configuration of the model directory's
//! cache ([`crate::discrepancy::sensitivity::SensitivitySpec::base_config`]),
//! so that a cache rebuilt on another engine gives its own proof. A run
//! depends only on its configuration, so every data set reuses them
//! ([`data`]). The named effects are then put back into the simulation
//! ([`crate::discrepancy::rerun`]) and the max-load gap measured from
//! those reruns.

use std::path::{Path, PathBuf};

use crate::campaign::{self, Campaign, RunStatus};
use crate::discrepancy::diagnose::{check_inputs, diagnose, Options};
use crate::discrepancy::model::Model;
use crate::discrepancy::rerun;
use crate::discrepancy::sensitivity::SensitivityRun;
use crate::discrepancy::synth::{to_csv, CurveColumns};
use crate::discrepancy::DiscrepancyError;
use crate::effects::{Effect, Mapping};
use crate::measured::MeasuredSet;

pub mod data;
pub mod design;
pub mod matrix;

pub use data::{DataSet, Runs};
pub use design::{Hidden, LawKind, OutOfLibrary, ProofDesign};
pub use matrix::{ProofCase, Summary};

/// The campaign directory of a proof directory.
pub fn campaign_dir(dir: &Path) -> PathBuf {
    dir.join("campaign")
}

/// Plans the design's DEM runs as the campaign `DIR/campaign` (`force`:
/// replan a campaign planned with another design, keeping the finished
/// runs whose spec is unchanged). Refuses a packing seed of the cache.
pub fn plan(
    dir: &Path,
    design: &ProofDesign,
    model: &Model,
    force: bool,
) -> Result<Campaign, DiscrepancyError> {
    design.validate()?;
    let cached = &model.cache.spec.seeds;
    if let Some(s) = design
        .packings
        .iter()
        .chain(&design.none_packings)
        .find(|s| cached.contains(s))
    {
        return Err(DiscrepancyError::Invalid {
            name: "packings",
            value: s.to_string(),
            why: format!(
                "packing seed {s} is one of the sensitivity cache's ({cached:?}): the proof needs packings the cache does not hold"
            ),
        });
    }
    let specs = design.runs(&model.cache);
    // the settings are what the runs depend on (the data sets' scatter is not)
    let settings = serde_json::json!({
        "packings": design.packings,
        "none_packings": design.none_packings,
        "lengths_mm": design.lengths_mm,
        "magnitudes": design.magnitudes,
        "mappings": design.mappings,
        "out_of_library": design.out_of_library,
    });
    Ok(campaign::plan_with(
        &campaign_dir(dir),
        "proof",
        &settings,
        &specs,
        force,
    )?)
}

/// The finished runs of a proof campaign by id, and the failed ones (id,
/// error). Runs not yet made are an error.
pub fn collect(c: &Campaign) -> Result<(Runs, Vec<(String, String)>), DiscrepancyError> {
    let recs = campaign::collect(c)?;
    let pending: Vec<&str> = recs
        .iter()
        .filter(|(_, r)| r.is_none())
        .map(|(s, _)| s.id.as_str())
        .collect();
    if !pending.is_empty() {
        return Err(DiscrepancyError::Format {
            path: c.dir.display().to_string(),
            why: format!(
                "{} of {} runs have not run (first: {}); run them and rerun this command",
                pending.len(),
                recs.len(),
                pending[0]
            ),
        });
    }
    let mut runs = Runs::new();
    let mut failed = Vec::new();
    for (s, r) in recs.into_iter().filter_map(|(s, r)| r.map(|r| (s, r))) {
        if r.status == RunStatus::Failed {
            failed.push((s.id.clone(), r.error.clone().unwrap_or_default()));
            continue;
        }
        let curve = campaign::read_curve(&c.dir, &s.id)?;
        runs.insert(s.id.clone(), SensitivityRun::from_record(&s, &r, &curve));
    }
    Ok((runs, failed))
}

/// The proof's outcome.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ProofResult {
    /// The design.
    pub design: ProofDesign,
    /// Every case.
    pub cases: Vec<ProofCase>,
    /// The proof's DEM runs, and their summed run time (s).
    pub dem_runs: (usize, f64),
    /// The failed DEM runs (id, error); their points are left out of the
    /// interpolation.
    pub failed_runs: Vec<(String, String)>,
    /// The data sets not made because no packing's runs give the max load
    /// under their hidden effect (every such run failed): `label #index`.
    pub skipped_sets: Vec<String>,
    /// The grid reruns of the named effects (runs, summed run time s).
    pub rerun_runs: (usize, f64),
    /// Wall time of the diagnoses (s).
    pub diagnosis_wall_s: f64,
}

/// What [`evaluate`] found.
#[derive(Debug, Clone)]
pub struct Evaluated {
    /// Every case made.
    pub cases: Vec<ProofCase>,
    /// The grid reruns (runs, summed run time s).
    pub rerun_runs: (usize, f64),
    /// The data sets not made ([`ProofResult::skipped_sets`]).
    pub skipped_sets: Vec<String>,
}

/// Diagnoses every data set of `design` made from `runs`; then, with
/// `rerun`, plans and runs the grid reruns of the named effects in
/// `DIR/rerun` (`threads`, `force` as for the campaign) and measures each
/// named case's max-load gap from them.
pub fn evaluate(
    dir: &Path,
    design: &ProofDesign,
    model: &Model,
    runs: &Runs,
    opt: &Options,
    (threads, force, rerun): (usize, bool, bool),
) -> Result<Evaluated, DiscrepancyError> {
    let sets = DataSet::all(design);
    let one = |set: &DataSet| -> Result<Option<(ProofCase, MeasuredSet)>, DiscrepancyError> {
        let Some((rows, location, offsets)) = data::generate(design, runs, model, set) else {
            return Ok(None);
        };
        let text = to_csv(&rows, &CurveColumns::Features);
        let data = MeasuredSet::parse(&text, Path::new(&set.hidden.label()))?;
        check_inputs(&data, model)?;
        let o = Options {
            seed: set.seed(design.data_seed) ^ 0xd1a9,
            ..opt.clone()
        };
        let d = diagnose(&data, model, &o);
        let case = ProofCase {
            hidden: set.hidden.label(),
            expected: set.hidden.expected(),
            law: set.law.map(|l| l.name().to_string()),
            strength: set.strength,
            noise: set.noise,
            index: set.index,
            location,
            offsets: offsets.to_vec(),
            answer: d.effect.clone(),
            mapping: d.mapping.clone(),
            tied: d.tied.clone(),
            reason: d.reason.clone(),
            evidences: d
                .candidates
                .iter()
                .map(|c| (c.mapping.clone(), c.evidence))
                .collect(),
            shares: d
                .candidates
                .iter()
                .map(|c| (c.mapping.clone(), c.share_explained))
                .collect(),
            gap_before: d.gap_before.mean_relative_error,
            gap_after: d.gap_after.mean_relative_error,
            gap_noise_floor: d.gap_before.noise_floor.unwrap_or(f64::NAN),
            carried: d.augmented.map(|e| (e.mapping().name(), e.law)),
            rerun_gap: None,
        };
        Ok(Some((case, data)))
    };
    type Done = Result<Option<(ProofCase, MeasuredSet)>, DiscrepancyError>;
    #[cfg(feature = "parallel")]
    let done: Vec<Done> = {
        use rayon::prelude::*;
        sets.par_iter().map(one).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let done: Vec<Done> = sets.iter().map(one).collect();
    let done = done.into_iter().collect::<Result<Vec<_>, _>>()?;
    let skipped: Vec<String> = sets
        .iter()
        .zip(&done)
        .filter(|(_, d)| d.is_none())
        .map(|(s, _)| format!("{} #{}", s.hidden.label(), s.index))
        .collect();
    let mut done: Vec<(ProofCase, MeasuredSet)> = done.into_iter().flatten().collect();
    // the named effects put back into the simulation
    let mut named: Vec<Mapping> = done
        .iter()
        .filter(|(c, _)| c.named())
        .filter_map(|(c, _)| c.carried.as_ref().and_then(|x| Mapping::parse(&x.0).ok()))
        .collect();
    named.sort();
    named.dedup();
    if !rerun {
        return Ok(Evaluated {
            cases: done.into_iter().map(|x| x.0).collect(),
            rerun_runs: (0, 0.0),
            skipped_sets: skipped,
        });
    }
    let specs = rerun::grid_specs(model, &named);
    let mut rerun_cost = (0, 0.0);
    let mut reruns = rerun::Reruns::new(model, &[]);
    if !specs.is_empty() {
        let c = campaign::plan_with(&dir.join("rerun"), "rerun", &named, &specs, force)?;
        c.run_pending(threads, false)?;
        let (got, failed) = collect(&c)?;
        if let Some((id, e)) = failed.first() {
            return Err(DiscrepancyError::Format {
                path: c.dir.display().to_string(),
                why: format!("{} reruns failed (first: {id}: {e})", failed.len()),
            });
        }
        rerun_cost = (got.len(), got.values().map(|r| r.wall_time_s).sum());
        let pairs: Vec<(crate::campaign::RunSpec, SensitivityRun)> = specs
            .iter()
            .filter_map(|s| Some((s.clone(), got.get(&s.id)?.clone())))
            .collect();
        reruns = rerun::Reruns::new(model, &pairs);
    }
    for (case, data) in &mut done {
        if !case.named() {
            continue;
        }
        let Some((name, law)) = &case.carried else {
            continue;
        };
        let mapping = Mapping::parse(name)?;
        let e = Effect {
            kind: mapping.kind,
            inputs: mapping.inputs,
            law: *law,
        };
        case.rerun_gap = Some(rerun::rerun_gap(data, model, &e, &reruns));
    }
    Ok(Evaluated {
        cases: done.into_iter().map(|x| x.0).collect(),
        rerun_runs: rerun_cost,
        skipped_sets: skipped,
    })
}

/// How [`run`] runs.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// Worker threads of the DEM campaigns (0: all cores).
    pub threads: usize,
    /// Replan campaigns planned with other settings.
    pub force: bool,
    /// Plan the DEM campaign and stop.
    pub plan_only: bool,
    /// Rerun the named effects in DEM (else the gap is the surrogate's only).
    pub rerun: bool,
}

/// The whole proof in `dir`: plans and runs the DEM campaign (resumable;
/// `plan_only` stops after planning and returns `None`), makes and
/// diagnoses every data set, reruns the named effects, and writes
/// `DIR/proof.json` and `DIR/matrix.txt`.
pub fn run(
    dir: &Path,
    design: &ProofDesign,
    model: &Model,
    opt: &Options,
    ro: RunOptions,
) -> Result<Option<ProofResult>, DiscrepancyError> {
    let RunOptions {
        threads,
        force,
        plan_only,
        rerun,
    } = ro;
    let c = plan(dir, design, model, force)?;
    if plan_only {
        return Ok(None);
    }
    c.run_pending(threads, false)?;
    let (runs, failed_runs) = collect(&c)?;
    let dem_runs = (runs.len(), runs.values().map(|r| r.wall_time_s).sum());
    let t0 = std::time::Instant::now();
    let Evaluated {
        cases,
        rerun_runs,
        skipped_sets,
    } = evaluate(dir, design, model, &runs, opt, (threads, force, rerun))?;
    let res = ProofResult {
        design: design.clone(),
        cases,
        dem_runs,
        failed_runs,
        skipped_sets,
        rerun_runs,
        diagnosis_wall_s: t0.elapsed().as_secs_f64(),
    };
    let json = serde_json::to_string_pretty(&res).map_err(|e| DiscrepancyError::Json {
        path: dir.join("proof.json").display().to_string(),
        source: e,
    })?;
    crate::discrepancy::write_atomic(&dir.join("proof.json"), json.as_bytes())?;
    crate::discrepancy::write_atomic(&dir.join("matrix.txt"), matrix::text(&res.cases).as_bytes())?;
    Ok(Some(res))
}
