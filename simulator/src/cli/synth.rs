//! `fertibond synth`: "measured" data with a hidden effect, and the
//! sensitivity campaign that builds the cache it and `diagnose` use.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use fertibond::discrepancy::model::{baseline_from_cache, Model};
use fertibond::discrepancy::sensitivity::{
    plan, plan_runs, run_campaign, SensitivityCache, SensitivitySpec,
};
use fertibond::discrepancy::synth::{generate, to_csv, write_curves, CurveColumns, SynthSpec};
use fertibond::effects::EffectKind;

/// Arguments of `fertibond synth`.
#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Effect hidden in the data: a library name or `none`.
    #[arg(long, default_value = "none")]
    pub effect: String,
    /// Effect magnitude reached at the wettest moisture (-, in [0, 1]).
    #[arg(long, default_value_t = 1.0)]
    pub strength: f64,
    /// Seed of the scatter (lengths, packing picks, noise, threshold).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Samples per moisture (default: the paper's 20).
    #[arg(long, default_value_t = fertibond::discrepancy::synth::DEFAULT_REPLICATES)]
    pub replicates: usize,
    /// Output CSV (measured-data format).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Model directory whose baseline and sensitivity cache are used.
    #[arg(long, default_value = "data/discrepancy/model")]
    pub model: PathBuf,
    /// Also write each sample's force-displacement curve: one CSV per
    /// sample in `OUT_curves/` beside the output, named in a `curve_csv`
    /// column (relative to the output file).
    #[arg(long)]
    pub curves: bool,
    /// Write only the three default responses (max load,
    /// displacement at max, initial stiffness), without the two scalar
    /// curve features (`pre_peak_work_ratio`, `post_peak_load_ratio`) that
    /// the file carries by default.
    #[arg(long, conflicts_with = "curves")]
    pub no_curve_features: bool,
    /// Instead: run the sensitivity campaign and write the cache here
    /// (`sensitivity.json`) and a baseline `model.json`.
    #[arg(long)]
    pub build_cache: Option<PathBuf>,
    /// With `--build-cache`: the campaign directory of the runs (resumable:
    /// finished runs are kept; default `BUILD_CACHE/campaign`).
    #[arg(long)]
    pub campaign_dir: Option<PathBuf>,
    /// With `--build-cache`: worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// With `--build-cache`: replan a campaign directory planned with other
    /// settings (finished runs with unchanged specs are kept).
    #[arg(long)]
    pub force: bool,
    /// With `--build-cache`: plan the campaign and stop (run it with
    /// `fertibond campaign run` or `slurm`, then rerun this command).
    #[arg(long)]
    pub plan_only: bool,
    /// With `--build-cache`: do not run DEM; refit the surfaces from the
    /// runs already in `DIR/sensitivity.json`.
    #[arg(long)]
    pub refit_only: bool,
    /// With `--build-cache`: replace an existing `DIR/model.json` with the
    /// new cache's baseline model.
    #[arg(long)]
    pub rewrite_model: bool,
    /// Campaign packing seeds (with `--build-cache`).
    #[arg(long, value_delimiter = ',', default_values_t = [1u64, 2, 3])]
    pub campaign_seeds: Vec<u64>,
    /// Campaign effects (with `--build-cache`; default all).
    #[arg(long, value_delimiter = ',')]
    pub campaign_effects: Vec<fertibond::effects::EffectKind>,
    /// Campaign magnitudes (with `--build-cache`).
    #[arg(long, value_delimiter = ',')]
    pub campaign_magnitudes: Vec<f64>,
    /// Partial mappings run besides the full ones (with `--build-cache`;
    /// default all four: bond_softening_a, bond_softening_b,
    /// bond_weakening_c, bond_weakening_d).
    #[arg(long, value_delimiter = ',', value_parser = parse_mapping)]
    pub campaign_mappings: Vec<fertibond::effects::Mapping>,
    /// With `--build-cache`: the DEM configuration (TOML, tables `pellet`,
    /// `bond`, `contact`, `loading`, `time`) the runs start from, instead of
    /// the engine's default; stored in the cache, so that `diagnose --proof`
    /// and the reruns of an augmented model use it too.
    #[arg(long)]
    pub base_config: Option<PathBuf>,
    /// With `--build-cache`: keep the runs of the existing
    /// `DIR/sensitivity.json` (same pellet, travel and base configuration)
    /// and run only the runs the campaign adds (new mappings, seeds or
    /// magnitudes).
    #[arg(long, conflicts_with_all = ["refit_only", "plan_only"])]
    pub extend: bool,
}

fn parse_mapping(s: &str) -> Result<fertibond::effects::Mapping, String> {
    fertibond::effects::Mapping::parse(s).map_err(|e| e.to_string())
}

/// `--extend`: the runs of the cache at `path`, which must have been made
/// with the same pellet, travel and base configuration as `spec`.
fn kept_runs(
    path: &std::path::Path,
    spec: &SensitivitySpec,
) -> anyhow::Result<Vec<fertibond::discrepancy::sensitivity::SensitivityRun>> {
    let (old, runs, _) = SensitivityCache::read_runs(path)
        .with_context(|| format!("--extend: reading the cache to extend, {}", path.display()))?;
    anyhow::ensure!(
        old.sphere_radius_mm == spec.sphere_radius_mm
            && old.length_mm == spec.length_mm
            && old.max_travel_mm == spec.max_travel_mm
            && old.base == spec.base,
        "--extend: {} was built with sphere radius {} mm, length {} mm, travel {} mm and {} \
         base configuration; this campaign has {} mm, {} mm, {} mm and {}: its runs cannot be kept",
        path.display(),
        old.sphere_radius_mm,
        old.length_mm,
        old.max_travel_mm,
        if old.base.is_some() {
            "its own"
        } else {
            "the default"
        },
        spec.sphere_radius_mm,
        spec.length_mm,
        spec.max_travel_mm,
        if spec.base.is_some() {
            "its own"
        } else {
            "the default"
        },
    );
    Ok(runs)
}

/// `--build-cache DIR`: runs (or plans) the sensitivity campaign, writes
/// `DIR/sensitivity.json` and the baseline `DIR/model.json`.
fn build_cache(a: &SynthArgs, dir: &std::path::Path) -> anyhow::Result<ExitCode> {
    let mut spec = SensitivitySpec {
        seeds: a.campaign_seeds.clone(),
        ..SensitivitySpec::default()
    };
    if !a.campaign_effects.is_empty() {
        spec.effects = a.campaign_effects.clone();
    }
    if !a.campaign_magnitudes.is_empty() {
        spec.magnitudes = a.campaign_magnitudes.clone();
    }
    if !a.campaign_mappings.is_empty() {
        spec.mappings = a.campaign_mappings.clone();
    }
    if let Some(p) = &a.base_config {
        spec.base = Some(super::simulate::base_config(
            Some(p),
            super::simulate::Preset::Paper,
            std::path::Path::new(""),
        )?);
    }
    let path = dir.join("sensitivity.json");
    let runs_dir = a
        .campaign_dir
        .clone()
        .unwrap_or_else(|| dir.join("campaign"));
    let cache = if a.refit_only {
        let (spec, runs, wall) = SensitivityCache::read_runs(&path)?;
        SensitivityCache::from_runs(spec, runs, wall)
    } else if a.plan_only {
        let c = plan_runs(&runs_dir, &spec, &plan(&spec), a.force)?;
        println!(
            "planned {} runs in {d}: run them with `fertibond campaign run --dir {d}` \
             (or `fertibond campaign slurm --dir {d}`), then rerun this command",
            c.index.runs.len(),
            d = runs_dir.display()
        );
        return Ok(ExitCode::SUCCESS);
    } else {
        let keep = if a.extend {
            kept_runs(&path, &spec)?
        } else {
            Vec::new()
        };
        eprintln!(
            "sensitivity campaign: {} DEM runs ({} kept from {}) in {}",
            plan(&spec).len(),
            keep.len(),
            path.display(),
            runs_dir.display()
        );
        run_campaign(&spec, &runs_dir, a.threads, a.force, &keep)
            .context("running the sensitivity campaign")?
    };
    cache.write(&path)?;
    let mp = dir.join("model.json");
    if mp.exists() && !a.rewrite_model {
        println!(
            "kept the existing {} (--rewrite-model replaces it with the cache's baseline)",
            mp.display()
        );
    } else {
        Model::write_file(&baseline_from_cache(&cache, "sensitivity.json"), dir)?;
        println!("wrote {}", mp.display());
    }
    let cpu: f64 = cache.runs.iter().map(|r| r.wall_time_s).sum();
    println!(
        "wrote {} ({} runs, {:.1} s wall, {:.1} s summed run time)",
        path.display(),
        cache.runs.len(),
        cache.wall_time_s,
        cpu
    );
    Ok(ExitCode::SUCCESS)
}

/// Runs `fertibond synth`.
pub fn run(a: SynthArgs) -> anyhow::Result<ExitCode> {
    if let Some(dir) = &a.build_cache {
        return build_cache(&a, dir);
    }
    let out = a
        .out
        .as_ref()
        .context("--out FILE.csv is required (or --build-cache DIR)")?;
    let effect = match a.effect.as_str() {
        "none" => None,
        s => Some(EffectKind::parse(s)?),
    };
    let model_dir = super::shipped_fallback(&a.model);
    let model = Model::load(&model_dir)
        .with_context(|| format!("loading the model directory {}", model_dir.display()))?;
    let (rows, _truth) = generate(
        &model,
        &SynthSpec {
            effect,
            strength: a.strength,
            seed: a.seed,
            replicates: a.replicates,
        },
    )?;
    let cols = if a.curves {
        let stem = out
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "measured".into());
        let name = format!("{stem}_curves");
        let dir = out.parent().unwrap_or(std::path::Path::new("")).join(&name);
        let n = write_curves(&rows, &dir)?;
        anyhow::ensure!(
            n > 0,
            "--curves: the sensitivity cache of {} stores no curves (rebuild it with --build-cache)",
            model_dir.display()
        );
        println!("wrote {n} curves to {}", dir.display());
        CurveColumns::Files(name)
    } else if a.no_curve_features {
        CurveColumns::None
    } else {
        CurveColumns::Features
    };
    std::fs::write(out, to_csv(&rows, &cols))
        .with_context(|| format!("writing {}", out.display()))?;
    println!("wrote {} ({} samples)", out.display(), rows.len());
    Ok(ExitCode::SUCCESS)
}
