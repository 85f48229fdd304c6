//! `fertibond diagnose`: the discrepancy workflow.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use fertibond::discrepancy::diagnose::{
    check_inputs, diagnose, Options, LEVELS_PURPOSE, MIN_MOISTURE_LEVELS,
};
use fertibond::discrepancy::model::Model;
use fertibond::discrepancy::{confusion, report};
use fertibond::effects::EffectKind;
use fertibond::measured::MeasuredSet;

/// Arguments of `fertibond diagnose`.
#[derive(Debug, Args)]
pub struct DiagnoseArgs {
    /// Measured data (measured-data format, `data/README.md`).
    #[arg(long, required_unless_present_any = ["confusion_matrix", "proof"])]
    pub measured: Option<PathBuf>,
    /// Model directory (`model.json` + sensitivity cache; docs/DISCREPANCY.md).
    #[arg(long, default_value = "data/discrepancy/model")]
    pub model: PathBuf,
    /// Sensitivity cache for a `--model` that is a `fertibond regenerate`
    /// output directory without its own `sensitivity.json`.
    #[arg(long, default_value = "data/discrepancy/model/sensitivity.json")]
    pub sensitivity: PathBuf,
    /// For a regeneration directory as `--model`: its moisture line (fitted
    /// to the measured loads) or a line through its validation DEM runs.
    #[arg(long, value_enum, default_value = "moisture-line")]
    pub regen_baseline: fertibond::discrepancy::model::RegenBaseline,
    /// Report directory: report.md, residuals.svg, diagnosis.json and the
    /// augmented model (`model/`, with regenerated coefficients).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the JSON summary here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Relative noise level (log sd) for data without replicates.
    #[arg(long, allow_negative_numbers = true)]
    pub noise_cv: Option<f64>,
    /// Bootstrap resamples.
    #[arg(long, default_value_t = 200)]
    pub bootstrap: usize,
    /// Seed of the cross-validation folds and the bootstrap.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Instead: run the full confusion matrix on synthetic data (every
    /// effect and none, strengths 0.5 and 1, seeds 1..=N).
    #[arg(long)]
    pub confusion_matrix: bool,
    /// Seeds per cell of the confusion matrix.
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
    /// First scatter seed of the confusion matrix (seeds `first..first+N`).
    #[arg(long, default_value_t = 1)]
    pub first_seed: u64,
    /// Effects of the confusion matrix (default: all).
    #[arg(long, value_delimiter = ',')]
    pub effects: Vec<EffectKind>,
    /// Strengths of the confusion matrix.
    #[arg(long, value_delimiter = ',', default_values_t = [0.5, 1.0])]
    pub strengths: Vec<f64>,
    /// Replicates per moisture of the confusion matrix's files.
    #[arg(long, default_value_t = fertibond::discrepancy::synth::DEFAULT_REPLICATES)]
    pub replicates: usize,
    /// Confusion matrix: without the curve features (only max load,
    /// displacement at peak and initial stiffness, `synth`'s default file).
    #[arg(long)]
    pub no_curves: bool,
    /// With `--out`: put the named effect back into the simulation: rerun
    /// the model's validation runs (its cache's packings) with the effect's
    /// DEM input at each measured moisture (a resumable campaign in
    /// `OUT/rerun`), and report the max-load gap from those runs beside the
    /// surrogate's estimate (`OUT/rerun.json`, `OUT/report.md`).
    #[arg(long, requires = "out")]
    pub rerun: bool,
    /// Instead: the independent proof in this directory (docs/DISCREPANCY.md):
    /// DEM runs on packings outside the cache (a resumable campaign in
    /// `DIR/campaign`), data sets with hidden effects made from them, their
    /// diagnoses and confusion matrix, the named effects rerun in DEM.
    #[arg(long, conflicts_with_all = ["measured", "confusion_matrix"])]
    pub proof: Option<PathBuf>,
    /// Proof: first packing seed of the effect runs (the no-effect-only
    /// packings follow them).
    #[arg(long, default_value_t = 2001)]
    pub proof_first_packing: u64,
    /// Proof: number of effect packings.
    #[arg(long, default_value_t = 10)]
    pub proof_packings: u64,
    /// Proof: number of no-effect-only packings after the effect packings
    /// (default: twice the effect packings).
    #[arg(long)]
    pub proof_none_packings: Option<u64>,
    /// Proof: library mappings hidden (default: every full mapping and the
    /// partial ones bond_softening_a, bond_weakening_c, bond_weakening_d).
    #[arg(long, value_delimiter = ',', value_parser = parse_mapping)]
    pub proof_mappings: Vec<fertibond::effects::Mapping>,
    /// Proof: effects outside the library hidden (friction, restitution,
    /// density, particle_size; default: all four).
    #[arg(long, value_delimiter = ',', value_parser = parse_ool)]
    pub proof_out_of_library: Vec<fertibond::discrepancy::proof::OutOfLibrary>,
    /// Proof: magnitudes run per packing and hidden effect.
    #[arg(long, value_delimiter = ',', default_values_t = [0.25, 0.5, 1.0])]
    pub proof_magnitudes: Vec<f64>,
    /// Proof: data sets per (hidden effect, law, strength, noise) cell.
    #[arg(long, default_value_t = 2)]
    pub proof_sets_per_cell: u64,
    /// Proof: no-effect data sets per noise level.
    #[arg(long, default_value_t = 20)]
    pub proof_none_sets: u64,
    /// Proof: seed of the data sets' scatter.
    #[arg(long, default_value_t = 1)]
    pub proof_data_seed: u64,
    /// Proof: do not rerun the named effects in DEM (the gap is then the
    /// surrogate's estimate only).
    #[arg(long)]
    pub proof_no_rerun: bool,
    /// Proof: plan the DEM campaign and stop (run it with `fertibond
    /// campaign run --dir DIR/campaign` or `slurm`, then rerun this command).
    #[arg(long)]
    pub plan_only: bool,
    /// Proof: worker threads of the DEM campaign (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Proof: replan a campaign planned with another design (finished runs
    /// whose spec is unchanged are kept).
    #[arg(long)]
    pub force: bool,
}

/// The largest `--noise-cv` accepted: a log standard deviation of 1 is a
/// factor of e of scatter.
const MAX_NOISE_CV: f64 = 1.0;

/// Refuses argument values no diagnosis can use.
fn check(a: &DiagnoseArgs) -> anyhow::Result<()> {
    if let Some(cv) = a.noise_cv {
        anyhow::ensure!(
            cv.is_finite() && cv > 0.0 && cv <= MAX_NOISE_CV,
            "--noise-cv = {cv}: must lie in (0, {MAX_NOISE_CV}] (a log standard deviation; 0.03 is 3 %)"
        );
    }
    if a.confusion_matrix {
        anyhow::ensure!(
            a.measured.is_none(),
            "--confusion-matrix runs on synthetic data: it does not read --measured"
        );
        anyhow::ensure!(
            a.seeds >= 1,
            "--seeds = 0: the confusion matrix needs at least one seed"
        );
        anyhow::ensure!(
            a.first_seed.checked_add(a.seeds).is_some(),
            "--first-seed = {} with --seeds = {}: the seeds run past the largest seed {}",
            a.first_seed,
            a.seeds,
            u64::MAX
        );
        anyhow::ensure!(
            !a.strengths.is_empty(),
            "--strengths: give at least one strength"
        );
    }
    Ok(())
}

fn parse_mapping(s: &str) -> Result<fertibond::effects::Mapping, String> {
    fertibond::effects::Mapping::parse(s).map_err(|e| e.to_string())
}

fn parse_ool(s: &str) -> Result<fertibond::discrepancy::proof::OutOfLibrary, String> {
    fertibond::discrepancy::proof::OutOfLibrary::ALL
        .into_iter()
        .find(|o| o.name() == s)
        .ok_or_else(|| {
            format!("unknown out-of-library effect `{s}` (known: friction, restitution, density, particle_size)")
        })
}

/// `--proof DIR`: the independent proof.
fn proof(a: &DiagnoseArgs, dir: &Path, model: &Model, opt: &Options) -> anyhow::Result<ExitCode> {
    let mut design = fertibond::discrepancy::proof::ProofDesign::full(
        a.proof_first_packing,
        a.proof_packings,
        a.proof_data_seed,
    );
    design.magnitudes = a.proof_magnitudes.clone();
    if let Some(n) = a.proof_none_packings {
        let first = a.proof_first_packing + a.proof_packings;
        design.none_packings = (first..first + n).collect();
    }
    if !a.proof_mappings.is_empty() {
        design.mappings = a.proof_mappings.clone();
    }
    if !a.proof_out_of_library.is_empty() {
        design.out_of_library = a.proof_out_of_library.clone();
    }
    design.sets_per_cell = a.proof_sets_per_cell;
    design.none_sets = a.proof_none_sets;
    let c = fertibond::discrepancy::proof::plan(dir, &design, model, a.force)?;
    let pending = c.pending()?.len();
    eprintln!(
        "proof campaign: {} DEM runs in {} ({pending} to run)",
        c.index.runs.len(),
        c.dir.display()
    );
    if a.plan_only {
        println!(
            "planned {} runs in {d}: run them with `fertibond campaign run --dir {d}` (or `fertibond campaign slurm --dir {d}`), then rerun this command",
            c.index.runs.len(),
            d = c.dir.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let t0 = std::time::Instant::now();
    let ro = fertibond::discrepancy::proof::RunOptions {
        threads: a.threads,
        force: a.force,
        plan_only: false,
        rerun: !a.proof_no_rerun,
    };
    let res = fertibond::discrepancy::proof::run(dir, &design, model, opt, ro)?
        .context("the proof was only planned")?;
    print!(
        "{}",
        fertibond::discrepancy::proof::matrix::text(&res.cases)
    );
    println!(
        "{} data sets; {} DEM runs ({:.0} s summed run time), {} failed; {} grid reruns ({:.0} s); diagnoses {:.1} s wall; total {:.1} s wall; written to {}",
        res.cases.len(),
        res.dem_runs.0,
        res.dem_runs.1,
        res.failed_runs.len(),
        res.rerun_runs.0,
        res.rerun_runs.1,
        res.diagnosis_wall_s,
        t0.elapsed().as_secs_f64(),
        dir.join("proof.json").display()
    );
    for (id, e) in res.failed_runs.iter().take(5) {
        println!("  failed run {id}: {e}");
    }
    if !res.skipped_sets.is_empty() {
        println!(
            "{} data set(s) not made, no packing's runs giving their max load: {}",
            res.skipped_sets.len(),
            res.skipped_sets.join(", ")
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Runs `fertibond diagnose`.
pub fn run(a: DiagnoseArgs) -> anyhow::Result<ExitCode> {
    let model =
        if !a.model.join("model.json").exists() && a.model.join("regeneration.json").exists() {
            Model::from_regeneration(&a.model, Some(&a.sensitivity), a.regen_baseline)
        } else {
            Model::load_with(&a.model, Some(&a.sensitivity))
        }
        .with_context(|| format!("loading the model directory {}", a.model.display()))?;
    check(&a)?;
    let opt = Options {
        bootstrap: a.bootstrap,
        seed: a.seed,
        noise_cv: a.noise_cv,
        ..Options::default()
    };
    if let Some(dir) = &a.proof {
        return proof(&a, dir, &model, &opt);
    }
    if a.confusion_matrix {
        let effects = if a.effects.is_empty() {
            EffectKind::ALL.to_vec()
        } else {
            a.effects.clone()
        };
        let seeds: Vec<u64> = (a.first_seed..a.first_seed.saturating_add(a.seeds)).collect();
        let c = confusion::run(
            &model,
            &effects,
            &a.strengths,
            &seeds,
            a.replicates,
            !a.no_curves,
            &opt,
        )?;
        print!("{}", c.text());
        if let Some(p) = &a.json {
            std::fs::write(p, serde_json::to_string_pretty(&c)?)
                .with_context(|| format!("writing {}", p.display()))?;
        }
        return Ok(ExitCode::SUCCESS);
    }
    let path = a.measured.as_ref().context("--measured FILE is required")?;
    let data = MeasuredSet::read_with_levels(path, MIN_MOISTURE_LEVELS, LEVELS_PURPOSE)?;
    check_inputs(&data, &model)?;
    if let Some(j) = &a.json {
        let inputs = report::input_files(&data, &model, &a.model);
        let inputs: Vec<(&str, &Path)> = inputs.iter().map(|(f, p)| (*f, p.as_path())).collect();
        super::refuse_overwrite("--json", j, &inputs)?;
    }
    if let Some(out) = &a.out {
        report::prepare_out(out, &a.model)?;
    }
    let d = diagnose(&data, &model, &opt);
    print!("{}", report::summary(&d));
    if let Some(out) = &a.out {
        let named = EffectKind::parse(&d.effect).is_ok();
        let rerun = match (&d.augmented, a.rerun && named) {
            (Some(e), true) => {
                let r = fertibond::discrepancy::rerun::run_exact(
                    &out.join("rerun"),
                    &data,
                    &model,
                    e,
                    d.gap_after.mean_relative_error,
                    a.threads,
                )
                .context("rerunning the augmented model in DEM")?;
                println!(
                    "DEM reruns ({} runs, {:.0} s): max-load gap before {:.2} %, after {:.2} % (the surrogate's estimate {:.2} %)",
                    r.runs.0,
                    r.runs.1,
                    100.0 * r.gap_before,
                    100.0 * r.gap_after,
                    100.0 * r.surrogate_gap_after
                );
                Some(r)
            }
            (_, _) if a.rerun => {
                println!("no effect named: nothing to rerun");
                None
            }
            _ => None,
        };
        if let Some(r) = report::write_out(out, &d, &data, &model, rerun.as_ref())? {
            println!(
                "regenerated predictor coefficients: moisture_load refitted to {}{} (largest deviation {:.3} N)",
                r.source,
                report::carried_note(&d),
                r.largest_deviation_n
            );
        }
        println!("report in {}", out.display());
    }
    if let Some(p) = &a.json {
        std::fs::write(p, report::json_text(&d))
            .with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(ExitCode::SUCCESS)
}
