//! The model directory (`--model DIR`).
//!
//! A model directory holds:
//!
//! - `model.json` ([`ModelFile`]): the current model's prediction of each
//!   response at a moisture `w` (% w.b.) and pellet length `L` (mm),
//!
//!   `Y_k(w, L) = (a_k + b_k w) (L / L_ref)^(p_k) exp(l_e,k(m(w)))`,
//!
//!   with the baseline line `a_k + b_k w` at the reference length `L_ref`,
//!   a length exponent `p_k` (1 for the maximum load and the stiffness, whose
//!   load path across a side-lying cylinder scales with its length; 0 for
//!   the displacement), and, in an augmented model, an effect `e` with its
//!   moisture law `m(w)` and its cached response surface `l_e,k`
//!   ([`super::sensitivity`]);
//! - the sensitivity cache `sensitivity.json` (path in `model.json`,
//!   relative to the directory);
//! - optionally a predictor coefficient set (path in `model.json`) whose
//!   `moisture_load` is regenerated from the augmented model.
//!
//! `fertibond synth --build-cache DIR` writes a model directory whose
//! baseline is the coarse DEM pellet at the Box-Behnken centre, with the
//! paper's moisture slope (Eq. 12, -2.9 N per %, relative to its value at
//! 12.4 %) on the maximum load. `data/discrepancy/paper-model/` is the
//! paper's own model: Eq. 12, `Y = -2.9 M + 116.193`, for the maximum load
//! only.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::sensitivity::{Response, SensitivityCache, NR};
use super::DiscrepancyError;
use crate::effects::Effect;

/// A baseline line `a + b w` at the reference length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Line {
    /// Intercept a (the response's unit).
    pub intercept: f64,
    /// Slope b per % moisture (the response's unit per %).
    pub slope_per_pct: f64,
}

/// `model.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Format version (1).
    pub format_version: u32,
    /// A name for reports.
    pub name: String,
    /// Reference pellet length L_ref (mm).
    pub reference_length_mm: f64,
    /// Length exponents p_k per response, in the order of
    /// [`Response::ALL`] (max load, displacement, stiffness, pre-peak work
    /// ratio, post-peak ratio) (-); missing trailing entries are 0.
    pub length_exponents: Vec<f64>,
    /// Baseline lines per response, same order (max load N, displacement
    /// mm, stiffness N/mm, the two curve ratios -); `null` or missing
    /// where the model does not predict it.
    pub baseline: Vec<Option<Line>>,
    /// The effect and its fitted law (`null`: the baseline model).
    pub effect: Option<Effect>,
    /// The sensitivity cache, relative to the directory.
    pub sensitivity: String,
    /// A predictor coefficient set to regenerate, relative to the directory.
    pub coefficients: Option<String>,
}

/// Which line of a regeneration directory is the current model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RegenBaseline {
    /// The moisture model fitted to the measured loads (what the predictor uses).
    MoistureLine,
    /// A line through the validation DEM runs (the simulation itself).
    Validation,
}

/// A loaded model directory.
#[derive(Debug, Clone)]
pub struct Model {
    /// Its directory.
    pub dir: PathBuf,
    /// `model.json`.
    pub file: ModelFile,
    /// The sensitivity cache.
    pub cache: SensitivityCache,
}

impl Model {
    /// Loads `DIR/model.json` and its cache, or a `fertibond regenerate`
    /// output directory ([`Model::from_regeneration`]; its sensitivity
    /// cache must then be `DIR/sensitivity.json`).
    pub fn load(dir: &Path) -> Result<Self, DiscrepancyError> {
        Self::load_with(dir, None)
    }

    /// As [`Model::load`]; a regeneration directory without its own
    /// `sensitivity.json` uses the cache `fallback_cache`.
    pub fn load_with(dir: &Path, fallback_cache: Option<&Path>) -> Result<Self, DiscrepancyError> {
        let p = dir.join("model.json");
        if !p.exists() && dir.join("regeneration.json").exists() {
            return Self::from_regeneration(dir, fallback_cache, RegenBaseline::MoistureLine);
        }
        let text = std::fs::read_to_string(&p).map_err(|e| DiscrepancyError::io(&p, e))?;
        let file: ModelFile = serde_json::from_str(&text).map_err(|e| DiscrepancyError::Json {
            path: p.display().to_string(),
            source: e,
        })?;
        let bad = |why: String| DiscrepancyError::Format {
            path: p.display().to_string(),
            why,
        };
        if file.format_version != 1 {
            return Err(bad(format!(
                "format_version {} (expected 1)",
                file.format_version
            )));
        }
        if !(file.reference_length_mm.is_finite() && file.reference_length_mm > 0.0) {
            return Err(bad(format!(
                "reference_length_mm = {} must be > 0",
                file.reference_length_mm
            )));
        }
        if file.baseline.first().copied().flatten().is_none() {
            return Err(bad("baseline[0] (max load) is required".into()));
        }
        if file.baseline.len() > NR || file.length_exponents.len() > NR {
            return Err(bad(format!(
                "baseline has {} and length_exponents {} entries (at most {NR}: {})",
                file.baseline.len(),
                file.length_exponents.len(),
                Response::ALL.map(|r| r.column()).join(", ")
            )));
        }
        if let Some(p) = file.length_exponents.iter().find(|p| !p.is_finite()) {
            return Err(bad(format!("length exponent {p} must be finite")));
        }
        if let Some(e) = &file.effect {
            e.law.validate()?;
            e.mapping().validate()?;
        }
        if let Some(c) = &file.coefficients {
            // read now, so that a diagnosis does not fail at its very end
            let src = dir.join(c);
            let text = std::fs::read_to_string(&src).map_err(|e| DiscrepancyError::io(&src, e))?;
            crate::export::json::from_str(&text, &src.display().to_string()).map_err(|e| {
                bad(format!(
                    "coefficients `{c}`: {}",
                    crate::error_chain::error_chain(&e)
                ))
            })?;
        }
        let cache = SensitivityCache::read(&dir.join(&file.sensitivity))?;
        Ok(Model {
            dir: dir.to_path_buf(),
            file,
            cache,
        })
    }

    /// The current model of a `fertibond regenerate` output directory
    /// (issue 5; `docs/REGENERATION.md`): its moisture model
    /// `regeneration.json: moisture_line = [a, b]` (`Y = a + b M`, the Eq. 12
    /// form refitted) is the max-load baseline at the resolution's pellet
    /// length (`resolution.length_mm`, length exponent 1), and its
    /// `coefficients/regenerated.json`, if present, is the coefficient set
    /// the diagnosis regenerates. The regeneration predicts no displacement,
    /// stiffness or curve for the moisture series, so only the max load is
    /// diagnosed. The effect surfaces are relative (`ln(Y/Y0)`), taken from
    /// `DIR/sensitivity.json` or else `fallback_cache`: a cache of another
    /// pellet (the default one is the coarse Box-Behnken centre) is an
    /// approximation for the regenerated parameters, stated in the report's
    /// model name.
    ///
    /// With [`RegenBaseline::Validation`] the baseline is instead the
    /// least-squares line through the regeneration's validation runs
    /// (`validation[].simulated_mean_n` against moisture): the DEM itself at
    /// each moisture's fitted parameters, which is what the paper compared
    /// with its tests.
    pub fn from_regeneration(
        dir: &Path,
        fallback_cache: Option<&Path>,
        which: RegenBaseline,
    ) -> Result<Self, DiscrepancyError> {
        let rp = dir.join("regeneration.json");
        let text = std::fs::read_to_string(&rp).map_err(|e| DiscrepancyError::io(&rp, e))?;
        let bad = |why: String| DiscrepancyError::Format {
            path: rp.display().to_string(),
            why,
        };
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| DiscrepancyError::Json {
                path: rp.display().to_string(),
                source: e,
            })?;
        let line = v
            .get("moisture_line")
            .and_then(|l| l.as_array())
            .filter(|l| l.len() == 2)
            .and_then(|l| Some((l[0].as_f64()?, l[1].as_f64()?)))
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .ok_or_else(|| {
                bad("`moisture_line` must be [intercept, slope] (two finite numbers)".into())
            })?;
        let line = match which {
            RegenBaseline::MoistureLine => line,
            RegenBaseline::Validation => {
                let pts: Vec<(f64, f64)> = v
                    .get("validation")
                    .and_then(|x| x.as_array())
                    .map(|a| {
                        a.iter()
                            .filter_map(|r| {
                                Some((
                                    r.get("moisture_content_pct")?.as_f64()?,
                                    r.get("simulated_mean_n")?.as_f64()?,
                                ))
                            })
                            .filter(|p| p.0.is_finite() && p.1.is_finite())
                            .collect()
                    })
                    .unwrap_or_default();
                if pts.len() < 2 {
                    return Err(bad(format!(
                        "`validation` has {} runs with moisture_content_pct and simulated_mean_n (need 2)",
                        pts.len()
                    )));
                }
                let n = pts.len() as f64;
                let (mx, my) = (
                    pts.iter().map(|p| p.0).sum::<f64>() / n,
                    pts.iter().map(|p| p.1).sum::<f64>() / n,
                );
                let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
                if sxx <= 0.0 {
                    return Err(bad("`validation` runs all at one moisture".into()));
                }
                let b = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / sxx;
                (my - b * mx, b)
            }
        };
        let length = v
            .pointer("/resolution/length_mm")
            .and_then(|x| x.as_f64())
            .filter(|x| x.is_finite() && *x > 0.0)
            .ok_or_else(|| bad("`resolution.length_mm` must be a number > 0".into()))?;
        let own = dir.join("sensitivity.json");
        let (cache_path, note) = if own.exists() {
            (own, "its own sensitivity cache".to_string())
        } else if let Some(f) = fallback_cache {
            (
                f.to_path_buf(),
                format!(
                    "effect surfaces of {} (another pellet: approximate)",
                    f.display()
                ),
            )
        } else {
            return Err(bad(format!(
                "a regeneration directory: no {} and no fallback sensitivity cache (give `--sensitivity FILE`, e.g. data/discrepancy/model/sensitivity.json)",
                own.display()
            )));
        };
        let cache = SensitivityCache::read(&cache_path)?;
        // the output directory's layout, or a copy with the set beside it
        // (data/coefficients/regenerated/)
        let coeff = ["coefficients/regenerated.json", "regenerated.json"]
            .into_iter()
            .find(|c| dir.join(c).exists());
        let file = ModelFile {
            format_version: 1,
            name: format!(
                "regenerated {} Y = {:.3} {:+.4} M (from {}), {note}",
                match which {
                    RegenBaseline::MoistureLine => "moisture model",
                    RegenBaseline::Validation => "validation DEM runs, line",
                },
                line.0,
                line.1,
                rp.display()
            ),
            reference_length_mm: length,
            length_exponents: vec![1.0],
            baseline: vec![Some(Line {
                intercept: line.0,
                slope_per_pct: line.1,
            })],
            effect: None,
            sensitivity: std::path::absolute(&cache_path)
                .unwrap_or(cache_path.clone())
                .display()
                .to_string(),
            coefficients: coeff.map(str::to_string),
        };
        Ok(Model {
            dir: dir.to_path_buf(),
            file,
            cache,
        })
    }

    /// The baseline prediction of response `r` (no effect), if the model has one.
    pub fn baseline(&self, r: Response, w_pct: f64, length_mm: Option<f64>) -> Option<f64> {
        let l = self.file.baseline.get(r.index()).copied().flatten()?;
        let y = l.intercept + l.slope_per_pct * w_pct;
        let ratio =
            length_mm.unwrap_or(self.file.reference_length_mm) / self.file.reference_length_mm;
        let p = self
            .file
            .length_exponents
            .get(r.index())
            .copied()
            .unwrap_or(0.0);
        let y = y * ratio.powf(p);
        (y.is_finite() && y > 0.0).then_some(y)
    }

    /// `ln(Y/Y_baseline)` of an effect at moisture `w` (0 if no surface).
    pub fn effect_log_ratio(&self, e: &Effect, r: Response, w_pct: f64) -> Option<f64> {
        let s = self.cache.mapping_surfaces(e.mapping())?.surfaces[r.index()]?;
        Some(s.eval(e.law.magnitude(w_pct)))
    }

    /// The full prediction (with the model's effect, if any).
    pub fn predict(&self, r: Response, w_pct: f64, length_mm: Option<f64>) -> Option<f64> {
        let b = self.baseline(r, w_pct, length_mm)?;
        match &self.file.effect {
            Some(e) => Some(b * self.effect_log_ratio(e, r, w_pct).unwrap_or(0.0).exp()),
            None => Some(b),
        }
    }

    /// Writes `model.json` (atomic).
    pub fn write_file(file: &ModelFile, dir: &Path) -> Result<(), DiscrepancyError> {
        let p = dir.join("model.json");
        let text = serde_json::to_string_pretty(file).map_err(|e| DiscrepancyError::Json {
            path: p.display().to_string(),
            source: e,
        })?;
        super::write_atomic(&p, text.as_bytes())
    }
}

/// The paper's moisture slope relative to its load at 12.4 % (Eq. 12:
/// `-2.9 / (116.193 - 2.9 * 12.4)`, 1/%).
pub fn paper_relative_slope() -> f64 {
    -2.9 / (116.193 - 2.9 * 12.4)
}

/// The baseline model of a freshly built cache: the DEM no-effect means at
/// 12.4 %, the paper's relative moisture slope on the maximum load, flat
/// displacement and stiffness.
pub fn baseline_from_cache(cache: &SensitivityCache, sensitivity: &str) -> ModelFile {
    let beta = paper_relative_slope();
    let mut baseline = vec![None; NR];
    for r in Response::ALL {
        if let Some(y0) = cache.baseline_mean[r.index()] {
            baseline[r.index()] = Some(if r == Response::MaxLoad {
                Line {
                    intercept: y0 * (1.0 - beta * 12.4),
                    slope_per_pct: y0 * beta,
                }
            } else {
                Line {
                    intercept: y0,
                    slope_per_pct: 0.0,
                }
            });
        }
    }
    ModelFile {
        format_version: 1,
        name: "coarse DEM baseline (Box-Behnken centre, paper's Eq. 12 moisture slope)".into(),
        reference_length_mm: cache.spec.length_mm,
        // load and stiffness scale with the length of the side-lying
        // cylinder, displacement and the curve-shape ratios not
        length_exponents: vec![1.0, 0.0, 1.0, 0.0, 0.0],
        baseline,
        effect: None,
        sensitivity: sensitivity.into(),
        coefficients: None,
    }
}
