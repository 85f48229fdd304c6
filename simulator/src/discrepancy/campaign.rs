//! The per-effect sensitivity campaign and its cached response surfaces.
//!
//! One campaign runs the coarse pellet ([`CampaignSpec`]) with no effect and
//! with each effect of [`crate::effects`] at magnitudes `m` (default 1/3,
//! 2/3, 1), for a few packing seeds. For every effect `e` and response `k`
//! (maximum load, displacement at peak, initial stiffness) the log ratio to
//! the same seed's no-effect run, `l_k(m) = ln(Y_k(m) / Y_k(0))`, is fitted
//! by least squares through the origin with the quadratic
//!
//! `l_k(m) = b1 m + b2 m^2`
//!
//! (two coefficients; the origin is exact by construction). Its residual
//! standard deviation is kept as the surface's own uncertainty. The cache
//! (`sensitivity.json`) holds the spec, every run and the surfaces;
//! `fertibond diagnose` reads only the surfaces and never reruns DEM.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::dem::CompressionConfig;
use crate::effects::{run_with_effect, EffectKind};

use super::DiscrepancyError;

/// The three scalar responses of a compression test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Response {
    /// Maximum (peak) load Y2 (N): the "peak" region.
    MaxLoad,
    /// Displacement at the peak Y1 (mm): also the "peak" region.
    DisplacementAtMax,
    /// Initial stiffness (N/mm): the "initial slope" region.
    InitialStiffness,
}

impl Response {
    /// All, in column order.
    pub const ALL: [Response; 3] = [
        Response::MaxLoad,
        Response::DisplacementAtMax,
        Response::InitialStiffness,
    ];
    /// Index 0..3.
    pub fn index(self) -> usize {
        self as usize
    }
    /// The measured-data column.
    pub fn column(self) -> &'static str {
        match self {
            Response::MaxLoad => "max_load_N",
            Response::DisplacementAtMax => "displacement_at_max_mm",
            Response::InitialStiffness => "initial_stiffness_N_per_mm",
        }
    }
    /// The region of the curve it measures.
    pub fn region(self) -> &'static str {
        match self {
            Response::MaxLoad => "peak",
            Response::DisplacementAtMax => "peak (displacement)",
            Response::InitialStiffness => "initial slope",
        }
    }
}

/// The coarse campaign's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSpec {
    /// Sphere radius (mm) (default: 0.5, the DEM default pellet).
    pub sphere_radius_mm: f64,
    /// Pellet length (mm) (default: 10, the reference length).
    pub length_mm: f64,
    /// Maximum plate travel (mm) (default: 3).
    pub max_travel_mm: f64,
    /// Packing seeds (default: 1, 2).
    pub seeds: Vec<u64>,
    /// Effect magnitudes run (-) (default: 1/3, 2/3, 1).
    pub magnitudes: Vec<f64>,
    /// Effects run (default: all).
    pub effects: Vec<EffectKind>,
}

impl Default for CampaignSpec {
    fn default() -> Self {
        CampaignSpec {
            sphere_radius_mm: 0.5,
            length_mm: 10.0,
            max_travel_mm: 3.0,
            seeds: vec![1, 2],
            magnitudes: vec![1.0 / 3.0, 2.0 / 3.0, 1.0],
            effects: EffectKind::ALL.to_vec(),
        }
    }
}

impl CampaignSpec {
    /// The no-effect run configuration for a seed (the paper's Box-Behnken
    /// centre point A-E on the coarse pellet).
    pub fn base_config(&self, seed: u64) -> CompressionConfig {
        let mut c = CompressionConfig::default();
        c.pellet.sphere_radius_mm = self.sphere_radius_mm;
        c.pellet.length_mm = self.length_mm;
        c.pellet.seed = seed;
        c.loading.max_travel_mm = self.max_travel_mm;
        c
    }
}

/// One campaign run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignRun {
    /// Effect (`None`: baseline).
    pub effect: Option<EffectKind>,
    /// Magnitude (-).
    pub magnitude: f64,
    /// Packing seed.
    pub seed: u64,
    /// Maximum load (N).
    pub max_load_n: f64,
    /// Displacement at the peak (mm).
    pub displacement_at_max_mm: f64,
    /// Initial stiffness (N/mm), if the curve gave one.
    pub initial_stiffness_n_per_mm: Option<f64>,
    /// Wall-clock time of the run (s).
    pub wall_time_s: f64,
}

impl CampaignRun {
    /// The response value, if present.
    pub fn get(&self, r: Response) -> Option<f64> {
        match r {
            Response::MaxLoad => Some(self.max_load_n),
            Response::DisplacementAtMax => Some(self.displacement_at_max_mm),
            Response::InitialStiffness => self.initial_stiffness_n_per_mm,
        }
        .filter(|v| v.is_finite() && *v > 0.0)
    }
}

/// The fitted surface of one effect and response.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Surface {
    /// Linear coefficient b1 of `ln(Y/Y0) = b1 m + b2 m^2` (-).
    pub b1: f64,
    /// Quadratic coefficient b2 (-).
    pub b2: f64,
    /// Residual standard deviation of the log ratios about the fit (-).
    pub residual_sd: f64,
    /// Number of log ratios fitted.
    pub points: usize,
}

impl Surface {
    /// `ln(Y/Y0)` at magnitude `m`.
    pub fn eval(&self, m: f64) -> f64 {
        self.b1 * m + self.b2 * m * m
    }
}

/// The surfaces of one effect (one per response; `None` where the runs did
/// not give that response).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EffectSurfaces {
    /// The effect.
    pub effect: EffectKind,
    /// Max load, displacement at peak, initial stiffness.
    pub surfaces: [Option<Surface>; 3],
}

/// The cache file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivityCache {
    /// Format version (1).
    pub format_version: u32,
    /// How the runs were made.
    pub spec: CampaignSpec,
    /// Every run.
    pub runs: Vec<CampaignRun>,
    /// The surfaces.
    pub effects: Vec<EffectSurfaces>,
    /// Mean no-effect responses over the seeds (max load N, displacement mm,
    /// stiffness N/mm).
    pub baseline_mean: [Option<f64>; 3],
    /// Relative packing scatter: the standard deviation over seeds of the
    /// no-effect log responses (-).
    pub packing_sd: [Option<f64>; 3],
    /// Total wall-clock time of the campaign (s).
    pub wall_time_s: f64,
}

/// Least squares through the origin of `y = b1 m + b2 m^2`.
fn fit_surface(pts: &[(f64, f64)]) -> Option<Surface> {
    let (mut s11, mut s12, mut s22, mut t1, mut t2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(m, y) in pts {
        let (x1, x2) = (m, m * m);
        s11 += x1 * x1;
        s12 += x1 * x2;
        s22 += x2 * x2;
        t1 += x1 * y;
        t2 += x2 * y;
    }
    let det = s11 * s22 - s12 * s12;
    let distinct = {
        let mut ms: Vec<f64> = pts.iter().map(|p| p.0).collect();
        ms.sort_by(|a, b| a.total_cmp(b));
        ms.dedup();
        ms.len()
    };
    let (b1, b2) = if distinct >= 2 && det.abs() > 1e-12 * (s11 * s22).max(1e-300) {
        ((t1 * s22 - t2 * s12) / det, (s11 * t2 - s12 * t1) / det)
    } else if s11 > 0.0 {
        (t1 / s11, 0.0)
    } else {
        return None;
    };
    let ss: f64 = pts
        .iter()
        .map(|&(m, y)| (y - b1 * m - b2 * m * m).powi(2))
        .sum();
    let dof = pts.len().saturating_sub(2).max(1) as f64;
    Some(Surface {
        b1,
        b2,
        residual_sd: (ss / dof).sqrt(),
        points: pts.len(),
    })
}

impl SensitivityCache {
    /// Fits the surfaces and summaries from runs.
    pub fn from_runs(spec: CampaignSpec, runs: Vec<CampaignRun>, wall_time_s: f64) -> Self {
        let base = |seed: u64| {
            runs.iter()
                .find(|r| r.effect.is_none() && r.seed == seed)
                .cloned()
        };
        let mut baseline_mean = [None; 3];
        let mut packing_sd = [None; 3];
        for r in Response::ALL {
            let v: Vec<f64> = spec
                .seeds
                .iter()
                .filter_map(|&s| base(s).and_then(|b| b.get(r)))
                .collect();
            if !v.is_empty() {
                baseline_mean[r.index()] = Some(v.iter().sum::<f64>() / v.len() as f64);
            }
            if v.len() > 1 {
                let l: Vec<f64> = v.iter().map(|x| x.ln()).collect();
                let m = l.iter().sum::<f64>() / l.len() as f64;
                let var = l.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (l.len() - 1) as f64;
                packing_sd[r.index()] = Some(var.sqrt());
            }
        }
        let effects = spec
            .effects
            .iter()
            .map(|&e| {
                let mut surfaces = [None; 3];
                for r in Response::ALL {
                    let pts: Vec<(f64, f64)> = runs
                        .iter()
                        .filter(|x| x.effect == Some(e))
                        .filter_map(|x| {
                            let b = base(x.seed)?.get(r)?;
                            Some((x.magnitude, (x.get(r)? / b).ln()))
                        })
                        .collect();
                    surfaces[r.index()] = fit_surface(&pts);
                }
                EffectSurfaces {
                    effect: e,
                    surfaces,
                }
            })
            .collect();
        SensitivityCache {
            format_version: 1,
            spec,
            runs,
            effects,
            baseline_mean,
            packing_sd,
            wall_time_s,
        }
    }

    /// The surfaces of an effect.
    pub fn surfaces(&self, e: EffectKind) -> Option<&EffectSurfaces> {
        self.effects.iter().find(|s| s.effect == e)
    }

    /// Reads a cache file.
    pub fn read(path: &Path) -> Result<Self, DiscrepancyError> {
        let text = std::fs::read_to_string(path).map_err(|e| DiscrepancyError::io(path, e))?;
        let c: SensitivityCache =
            serde_json::from_str(&text).map_err(|e| DiscrepancyError::Json {
                path: path.display().to_string(),
                source: e,
            })?;
        if c.format_version != 1 {
            return Err(DiscrepancyError::Format {
                path: path.display().to_string(),
                why: format!("format_version {} (expected 1)", c.format_version),
            });
        }
        Ok(c)
    }

    /// Writes the cache atomically (temp file, then rename).
    pub fn write(&self, path: &Path) -> Result<(), DiscrepancyError> {
        let text = serde_json::to_string_pretty(self).map_err(|e| DiscrepancyError::Json {
            path: path.display().to_string(),
            source: e,
        })?;
        super::write_atomic(path, text.as_bytes())
    }
}

/// All `(effect, magnitude, seed)` runs of a spec (baselines first).
pub fn plan(spec: &CampaignSpec) -> Vec<(Option<EffectKind>, f64, u64)> {
    let mut out: Vec<(Option<EffectKind>, f64, u64)> =
        spec.seeds.iter().map(|&s| (None, 0.0, s)).collect();
    for &e in &spec.effects {
        for &m in &spec.magnitudes {
            for &s in &spec.seeds {
                out.push((Some(e), m, s));
            }
        }
    }
    out
}

/// Runs one planned run.
pub fn run_one(
    spec: &CampaignSpec,
    (effect, magnitude, seed): (Option<EffectKind>, f64, u64),
) -> Result<CampaignRun, DiscrepancyError> {
    let cfg = spec.base_config(seed);
    let r = run_with_effect(&cfg, effect, magnitude, &mut ())?;
    Ok(CampaignRun {
        effect,
        magnitude,
        seed,
        max_load_n: r.peak_load_n,
        displacement_at_max_mm: r.displacement_at_peak_mm,
        initial_stiffness_n_per_mm: r.initial_stiffness_n_per_mm,
        wall_time_s: r.wall_time_s,
    })
}

/// Runs the whole campaign (in parallel over runs with the `parallel`
/// feature) and fits the surfaces.
pub fn run_campaign(spec: &CampaignSpec) -> Result<SensitivityCache, DiscrepancyError> {
    let start = std::time::Instant::now();
    let runs = plan(spec);
    #[cfg(feature = "parallel")]
    let results: Vec<Result<CampaignRun, DiscrepancyError>> = {
        use rayon::prelude::*;
        runs.par_iter().map(|&r| run_one(spec, r)).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let results: Vec<Result<CampaignRun, DiscrepancyError>> =
        runs.iter().map(|&r| run_one(spec, r)).collect();
    let runs = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(SensitivityCache::from_runs(
        spec.clone(),
        runs,
        start.elapsed().as_secs_f64(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn surface_fit_recovers_a_quadratic_through_the_origin() {
        let pts: Vec<(f64, f64)> = [0.2, 0.5, 0.9, 1.0]
            .iter()
            .map(|&m| (m, -0.3 * m + 0.1 * m * m))
            .collect();
        let s = fit_surface(&pts).unwrap();
        assert!(
            (s.b1 + 0.3).abs() < 1e-10 && (s.b2 - 0.1).abs() < 1e-10,
            "{s:?}"
        );
        assert!(s.residual_sd < 1e-10);
    }
}
