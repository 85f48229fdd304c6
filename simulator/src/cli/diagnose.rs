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
    #[arg(long, required_unless_present = "confusion_matrix")]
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
        if let Some(dev) = report::write_out(out, &d, &data, &model)? {
            println!("regenerated predictor coefficients: moisture_load refitted (largest deviation {dev:.3} N)");
        }
        println!("report in {}", out.display());
    }
    if let Some(p) = &a.json {
        std::fs::write(p, report::json_text(&d))
            .with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(ExitCode::SUCCESS)
}
