//! The settings of a regeneration: the checked command-line options
//! ([`RegenOptions`]), the numerical [`Resolution`] of every simulation, and
//! the chain's fixed settings (step rule, design sizes, tolerances).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::error::RegenError;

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
/// Refinement rounds of the ascent's bracket (stage 2 in the module docs of
/// [`crate::regen`]).
pub const ASCENT_REFINE_ROUNDS: usize = 2;
/// Steps simulated per steepest-ascent campaign (`steepest-ascent-1`, `-2`,
/// ...); fixed, so the steps simulated do not depend on the thread count.
pub const ASCENT_BATCH: usize = 2;
/// Centre points of the Box-Behnken design.
pub const BBD_CENTRE_POINTS: usize = 5;
/// Backward elimination's alpha out for the reduced BBD model.
pub const REDUCE_ALPHA_OUT: f64 = 0.1;
/// How far `--target-moisture` may lie from the measured level it names (%).
pub const TARGET_MOISTURE_TOL_PCT: f64 = 0.5;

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

/// The default packing seed of the design pellet.
pub const DEFAULT_SEED: u64 = 1;
/// The default significance level of the screening.
pub const DEFAULT_ALPHA: f64 = 0.05;
/// The default steepest-ascent target moisture (%): Table 9's 12.4 % level.
pub const DEFAULT_TARGET_MOISTURE_PCT: f64 = 12.4;

impl RegenOptions {
    /// The options of `fertibond regenerate --out OUT --data DATA_DIR` at
    /// `resolution`, every other flag at its default (seed
    /// [`DEFAULT_SEED`], alpha [`DEFAULT_ALPHA`], target
    /// [`DEFAULT_TARGET_MOISTURE_PCT`], Table 9 and Tables 1-2 as the
    /// measured data, all cores, progress shown).
    pub fn with_defaults(out: PathBuf, data_dir: PathBuf, resolution: Resolution) -> Self {
        RegenOptions {
            out,
            data_dir,
            measured: None,
            material: None,
            seed: DEFAULT_SEED,
            resolution,
            alpha: DEFAULT_ALPHA,
            target_moisture_pct: DEFAULT_TARGET_MOISTURE_PCT,
            threads: 0,
            force: false,
            quiet: false,
            plan_only: false,
        }
    }

    /// Refuses a significance level outside (0, 1) and zero replicates.
    pub fn check(&self) -> Result<(), RegenError> {
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return Err(RegenError::Setting {
                name: "alpha",
                value: self.alpha.to_string(),
                why: "must lie in (0, 1)".into(),
            });
        }
        if self.resolution.replicates == 0 {
            return Err(RegenError::Setting {
                name: "replicates",
                value: "0".into(),
                why: "must be at least 1".into(),
            });
        }
        Ok(())
    }

    /// The measured-data file: `--measured`, else Table 9 under `data/`.
    pub fn measured_path(&self) -> PathBuf {
        self.measured
            .clone()
            .unwrap_or_else(|| self.data_dir.join("measured/table9_max_load.csv"))
    }
}

/// Numerical resolution of every simulation of a regeneration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    /// Name (`quick`, `full`, `smoke`).
    pub name: String,
    /// Sphere radius (mm). Must be at least the largest bond radius E.
    pub sphere_radius_mm: f64,
    /// Top-plate speed (mm/s).
    pub plate_speed_mm_per_s: f64,
    /// Largest plate travel (mm).
    pub max_travel_mm: f64,
    /// Curve sampling interval (mm).
    pub output_every_mm: f64,
    /// Time step as a fraction of the critical time (-).
    pub timestep_fraction: f64,
    /// Pellet length (mm).
    pub length_mm: f64,
    /// Validation replicates per moisture (different packing seeds).
    pub replicates: usize,
    /// Run on the EDEM-equivalent construction (default: false): EDEM's
    /// separation rule and the plate gap calibrated to the paper's EDEM
    /// runs ([`crate::dem::CompressionConfig::edem_equivalent`]), the
    /// travel cap grown by the gap. Not written when false, so the
    /// default resolutions (and their campaign hashes) serialise as before.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub edem_rules: bool,
}

impl Resolution {
    /// `--quick`: the DEM engine's default pellet (R = 0.5 mm, about 300
    /// spheres, 6 mm x 10 mm), the plate at 100 mm/s instead of 50 (the
    /// engine's convergence study: halving 50 mm/s moves the peak by < 2 %;
    /// measured here: default pellet at the BBD centre 102.8 N at 50 mm/s,
    /// 100.2 N at 100 mm/s, -2.5 %), travel capped at 3.5 mm, the paper's
    /// 10 % time step, 3 validation replicates. About 6 s per run on one
    /// core. The cap: the paper's peaks lie at 1.0-2.1 mm, but at 2.5 mm
    /// the strongest screening run (pb-08: A low, B low, C, D, E high) was
    /// still loading (259.6 N at the cap); with the 3.5 mm cap it fractures
    /// at 2.78 mm (328.3 N). A run stops 0.2 mm past
    /// its peak, so the higher cap costs only the runs that would otherwise
    /// be truncated (pb-08: 44 520 steps against 34 540, x1.29; every other
    /// screening run is bit-identical to its 2.5 mm result). A run
    /// that still has not peaked is flagged (`peak_reached` false).
    pub fn quick() -> Self {
        Resolution {
            name: "quick".into(),
            sphere_radius_mm: 0.5,
            plate_speed_mm_per_s: 100.0,
            max_travel_mm: 3.5,
            output_every_mm: 0.0025,
            timestep_fraction: 0.1,
            length_mm: 10.0,
            replicates: 3,
            edem_rules: false,
        }
    }

    /// `--full`: R = 0.4 mm spheres (about 580, twice the quick count; the
    /// finest radius that still admits every bond radius of the paper's
    /// Tables 3 and 6, E <= 0.39 mm, with E at most the sphere radius), the
    /// engine's quasi-static 50 mm/s, 5 mm travel, 5 validation
    /// replicates. The cap: a partial `--full` screening with a 3.5 mm cap
    /// left pb-08 and pb-09 still loading at the cap (675.5 and 641.1 N);
    /// the travel at peak grows about 1.3 times from R = 0.5 to 0.4 mm at
    /// the BBD centre (resolution study), and pb-08 peaks at 3.02 mm in
    /// `quick`, so about 4 mm is expected; 5 mm leaves a margin, and costs
    /// only the runs that need it. Not a refinement of `quick` but its own calibration: with
    /// E an absolute bond radius, the load a parameter set carries grows as
    /// the spheres shrink (docs/REGENERATION.md, resolution study), so the
    /// parameters found absorb the resolution.
    pub fn full() -> Self {
        Resolution {
            name: "full".into(),
            sphere_radius_mm: 0.4,
            plate_speed_mm_per_s: 50.0,
            max_travel_mm: 5.0,
            output_every_mm: 0.0025,
            timestep_fraction: 0.1,
            length_mm: 10.0,
            replicates: 5,
            edem_rules: false,
        }
    }

    /// `smoke`: for testing the campaign machinery only (the default pellet,
    /// the plate at 400 mm/s, 0.3 mm travel, about a second per run). Its
    /// loads are not physical results.
    pub fn smoke() -> Self {
        Resolution {
            name: "smoke".into(),
            sphere_radius_mm: 0.5,
            plate_speed_mm_per_s: 400.0,
            max_travel_mm: 0.3,
            output_every_mm: 0.01,
            timestep_fraction: 0.1,
            length_mm: 10.0,
            replicates: 2,
            edem_rules: false,
        }
    }

    /// By name.
    pub fn named(name: &str) -> Option<Self> {
        match name {
            "quick" => Some(Self::quick()),
            "full" => Some(Self::full()),
            "smoke" => Some(Self::smoke()),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Resolution;

    #[test]
    fn edem_rules_are_written_only_when_set() {
        let quick = serde_json::to_string(&Resolution::quick()).unwrap();
        assert!(!quick.contains("edem_rules"), "{quick}");
        let edem = Resolution {
            edem_rules: true,
            ..Resolution::quick()
        };
        let text = serde_json::to_string(&edem).unwrap();
        assert!(text.contains("\"edem_rules\":true"), "{text}");
        let back: Resolution = serde_json::from_str(&text).unwrap();
        assert_eq!(back, edem);
        let old: Resolution = serde_json::from_str(&quick).unwrap();
        assert!(!old.edem_rules);
    }
}
