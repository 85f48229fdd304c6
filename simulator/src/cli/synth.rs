//! `fertibond synth`: "measured" data with a hidden effect, and the
//! sensitivity campaign that builds the cache it and `diagnose` use.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use fertibond::discrepancy::campaign::{run_campaign, CampaignSpec};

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
    /// Output CSV (measured-data format).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Model directory whose baseline and sensitivity cache are used.
    #[arg(long, default_value = "data/discrepancy/model")]
    pub model: PathBuf,
    /// Also write each sample's force-displacement curve (a CSV per sample
    /// beside the output, named in a `curve_csv` column).
    #[arg(long)]
    pub curves: bool,
    /// Instead: run the sensitivity campaign and write the cache here
    /// (`sensitivity.json`) and a baseline `model.json`.
    #[arg(long)]
    pub build_cache: Option<PathBuf>,
    /// Campaign packing seeds (with `--build-cache`).
    #[arg(long, value_delimiter = ',', default_values_t = [1u64, 2])]
    pub campaign_seeds: Vec<u64>,
    /// Campaign effects (with `--build-cache`; default all).
    #[arg(long, value_delimiter = ',')]
    pub campaign_effects: Vec<fertibond::effects::EffectKind>,
    /// Campaign magnitudes (with `--build-cache`).
    #[arg(long, value_delimiter = ',')]
    pub campaign_magnitudes: Vec<f64>,
}

/// Runs `fertibond synth`.
pub fn run(a: SynthArgs) -> anyhow::Result<ExitCode> {
    if let Some(dir) = &a.build_cache {
        let mut spec = CampaignSpec {
            seeds: a.campaign_seeds.clone(),
            ..CampaignSpec::default()
        };
        if !a.campaign_effects.is_empty() {
            spec.effects = a.campaign_effects.clone();
        }
        if !a.campaign_magnitudes.is_empty() {
            spec.magnitudes = a.campaign_magnitudes.clone();
        }
        let n = fertibond::discrepancy::campaign::plan(&spec).len();
        eprintln!("sensitivity campaign: {n} DEM runs");
        let cache = run_campaign(&spec).context("running the sensitivity campaign")?;
        let path = dir.join("sensitivity.json");
        cache.write(&path)?;
        let cpu: f64 = cache.runs.iter().map(|r| r.wall_time_s).sum();
        println!(
            "wrote {} ({} runs, {:.1} s wall, {:.1} s summed run time)",
            path.display(),
            cache.runs.len(),
            cache.wall_time_s,
            cpu
        );
        return Ok(ExitCode::SUCCESS);
    }
    anyhow::bail!("synth data generation: not wired yet")
}
