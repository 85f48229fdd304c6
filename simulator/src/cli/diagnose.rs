//! `fertibond diagnose`: the discrepancy workflow.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use fertibond::discrepancy::diagnose::{check_inputs, diagnose, Options};
use fertibond::discrepancy::measured::Measured;
use fertibond::discrepancy::model::Model;
use fertibond::discrepancy::{confusion, report};
use fertibond::effects::EffectKind;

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

/// Runs `fertibond diagnose`.
pub fn run(a: DiagnoseArgs) -> anyhow::Result<ExitCode> {
    let model =
        if !a.model.join("model.json").exists() && a.model.join("regeneration.json").exists() {
            Model::from_regeneration(&a.model, Some(&a.sensitivity), a.regen_baseline)
        } else {
            Model::load_with(&a.model, Some(&a.sensitivity))
        }
        .with_context(|| format!("loading the model directory {}", a.model.display()))?;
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
        print!("{}", c.table());
        println!("detection power (fraction of cases naming the hidden effect):");
        print!("{}", c.power_table());
        if let Some(p) = &a.json {
            std::fs::write(p, serde_json::to_string_pretty(&c)?)
                .with_context(|| format!("writing {}", p.display()))?;
        }
        return Ok(ExitCode::SUCCESS);
    }
    let path = a.measured.as_ref().context("--measured FILE is required")?;
    let data = Measured::read(path)?;
    check_inputs(&data, &model)?;
    if let Some(j) = &a.json {
        // every file the diagnosis reads
        let model_files = [
            a.model.join("model.json"),
            a.model.join("regeneration.json"),
            model.dir.join(&model.file.sensitivity),
        ];
        let mut inputs: Vec<(&str, &std::path::Path)> = vec![("--measured", path.as_path())];
        inputs.extend(model_files.iter().map(|f| ("--model", f.as_path())));
        inputs.extend(
            data.samples
                .iter()
                .filter_map(|s| s.curve.as_deref())
                .map(|c| ("a curve_csv of --measured", c)),
        );
        super::refuse_overwrite("--json", j, &inputs)?;
    }
    if let Some(out) = &a.out {
        // the report and the augmented model (DIR/model) must not land in
        // the model directory being read
        let m = a.model.canonicalize().ok();
        let canon = |x: &std::path::Path| x.canonicalize().ok().zip(m.clone());
        // DIR itself in the model directory, or DIR/model on or above it
        let report_in_model = canon(out).is_some_and(|(x, m)| x.starts_with(&m));
        let model_over_model =
            canon(&out.join("model")).is_some_and(|(x, m)| x == m || m.starts_with(&x));
        anyhow::ensure!(
            !report_in_model && !model_over_model,
            "--out {} overlaps the --model directory {}: the report and the augmented model would be written over the model being read; choose another --out",
            out.display(),
            a.model.display()
        );
        // an augmented model of an earlier diagnosis into this folder must
        // not outlive this one's answer (only the files a diagnosis writes)
        let stale = out.join("model");
        for f in ["model.json", "sensitivity.json", "coefficients.json"] {
            let p = stale.join(f);
            if p.exists() {
                std::fs::remove_file(&p)
                    .with_context(|| format!("removing the earlier model file {}", p.display()))?;
            }
        }
        let _ = std::fs::remove_dir(&stale); // only if now empty
    }
    let d = diagnose(&data, &model, &opt);
    let js = report::json(&d);
    println!("effect: {}  ({})", d.effect, d.reason);
    if !d.tied.is_empty() {
        println!(
            "tied: {}; would separate them: {}",
            d.tied.join(", "),
            d.separating_measurement.as_deref().unwrap_or("-")
        );
    }
    println!(
        "disagreement: structured = {}, covariate {}, region {}, change point {}, size at the wettest moisture {:+.1} %",
        d.disagreement.structured,
        d.disagreement.covariate,
        d.disagreement.region,
        d.disagreement
            .change_point_pct
            .map(|w| format!("{w:.2} %"))
            .unwrap_or_else(|| "-".into()),
        100.0 * d.disagreement.size
    );
    if let Some(n) = &d.disagreement.note {
        println!("note: {n}");
    }
    for c in &d.candidates {
        println!(
            "  {:>15}: evidence {:8.1}  threshold {:6.2} %  wettest magnitude {:.3}",
            c.effect, c.evidence, c.law.threshold_pct, c.wettest_magnitude
        );
    }
    let floor = d
        .gap_before
        .noise_floor
        .map(|f| format!(" (noise floor of the moisture means {:.2} %)", 100.0 * f))
        .unwrap_or_default();
    println!(
        "gap (mean relative error of max load): before {:.2} %, after {:.2} %{floor}",
        100.0 * d.gap_before.mean_relative_error,
        100.0 * d.gap_after.mean_relative_error
    );
    if let Some(n) = &d.gap_note {
        println!("note: {n}");
    }
    if let Some(out) = &a.out {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        std::fs::write(
            out.join("report.md"),
            report::markdown(&d, &data.origin, &model),
        )?;
        fertibond::plot::save(&out.join("residuals.svg"), &report::residual_svg(&d))?;
        std::fs::write(
            out.join("diagnosis.json"),
            serde_json::to_string_pretty(&js)?,
        )?;
        if let Some(dev) = report::write_augmented(&d, &model, out)? {
            println!("regenerated predictor coefficients: moisture_load refitted (largest deviation {dev:.3} N)");
        }
        println!("report in {}", out.display());
    }
    if let Some(p) = &a.json {
        std::fs::write(p, serde_json::to_string_pretty(&js)?)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(ExitCode::SUCCESS)
}
