//! The per-effect sensitivity campaign and its cached response surfaces.
//!
//! One campaign runs the coarse pellet ([`SensitivitySpec`]) with no effect
//! and with each effect of [`crate::effects`] at magnitudes `m` (default
//! 1/3, 2/3, 1), for a few packing seeds. For every effect `e` and response
//! `k` ([`Response`]) the log ratio to the same seed's no-effect run,
//! `l_k(m) = ln(Y_k(m) / Y_k(0))`, is fitted by least squares through the
//! origin with the quadratic
//!
//! `l_k(m) = b1 m + b2 m^2`
//!
//! (two coefficients; the origin is exact by construction). Its residual
//! standard deviation is kept as the surface's own uncertainty. The cache
//! (`sensitivity.json`) holds the spec, every run and the surfaces;
//! `fertibond diagnose` reads only the surfaces and never reruns DEM.
//!
//! **The runs** go through [`crate::campaign`] ([`run_campaign`]): one
//! [`RunSpec`] per run, whose factor named after the effect carries the
//! magnitude ([`RunSpec::effect`]), so that the campaign's guarantees hold
//! for the cache too: atomic files, a resumable build (finished runs are
//! kept), failed runs recorded, and `fertibond campaign slurm` over the
//! planned directory for a cluster. Each run's result is read back from
//! its `result.json` and `curve.csv` ([`SensitivityRun::from_record`]);
//! the curve features come from the stored curve
//! ([`crate::measured::curve`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::campaign::{self, Campaign, FactorValue, RunRecord, RunSpec, RunStatus};
use crate::dem::CompressionConfig;
use crate::effects::{EffectKind, Inputs, Mapping};
use crate::measured::curve::curve_features;
use crate::measured::MeasuredSample;

use super::DiscrepancyError;

/// Number of responses ([`Response::ALL`]).
pub const NR: usize = 5;

/// The scalar responses of a compression test: three from the test's
/// summary and two from its force-displacement curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Response {
    /// Maximum (peak) load Y2 (N): the "peak" region.
    MaxLoad,
    /// Displacement at the peak Y1 (mm): also the "peak" region.
    DisplacementAtMax,
    /// Initial stiffness (N/mm): the "initial slope" region.
    InitialStiffness,
    /// Pre-peak work ratio, `int_0^Y1 F dx / (Y2 Y1)` (-): the fullness of
    /// the rising curve (1/2 for a straight rise, 2/3 for a parabola
    /// `F ~ x^(1/2)`, less for a curve that stiffens); normalised so that it
    /// carries the curve's shape, not the peak's scatter again.
    PrePeakWorkRatio,
    /// Post-peak load ratio, `F(Y1 + 0.1 mm) / Y2` (-): the post-peak curve.
    PostPeakRatio,
}

impl Response {
    /// All, in column order.
    pub const ALL: [Response; NR] = [
        Response::MaxLoad,
        Response::DisplacementAtMax,
        Response::InitialStiffness,
        Response::PrePeakWorkRatio,
        Response::PostPeakRatio,
    ];
    /// Index 0..NR.
    pub fn index(self) -> usize {
        self as usize
    }
    /// The measured-data column.
    pub fn column(self) -> &'static str {
        match self {
            Response::MaxLoad => "max_load_N",
            Response::DisplacementAtMax => "displacement_at_max_mm",
            Response::InitialStiffness => "initial_stiffness_N_per_mm",
            Response::PrePeakWorkRatio => "pre_peak_work_ratio",
            Response::PostPeakRatio => "post_peak_load_ratio",
        }
    }
    /// The region of the curve it measures.
    pub fn region(self) -> &'static str {
        match self {
            Response::MaxLoad => "peak",
            Response::DisplacementAtMax => "peak (displacement)",
            Response::InitialStiffness => "initial slope",
            Response::PrePeakWorkRatio => "pre-peak curve",
            Response::PostPeakRatio => "post-peak",
        }
    }
    /// Whether it comes from the force-displacement curve (only with curves).
    pub fn from_curve(self) -> bool {
        matches!(self, Response::PrePeakWorkRatio | Response::PostPeakRatio)
    }

    /// Its value in a measured sample, if measured.
    pub fn of(self, s: &MeasuredSample) -> Option<f64> {
        match self {
            Response::MaxLoad => Some(s.max_load_n),
            Response::DisplacementAtMax => s.displacement_at_max_mm,
            Response::InitialStiffness => s.initial_stiffness_n_per_mm,
            Response::PrePeakWorkRatio => s.pre_peak_work_ratio,
            Response::PostPeakRatio => s.post_peak_load_ratio,
        }
    }
}

/// The sensitivity campaign's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivitySpec {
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
    /// Partial mappings run besides the effects' full ones (default:
    /// [`Mapping::PARTIAL`]; none in a cache written before they existed).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mappings: Vec<Mapping>,
    /// The DEM configuration the runs start from (default: none, the
    /// engine's [`CompressionConfig::default`]); the sphere radius, length,
    /// travel and seed above are set on it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<CompressionConfig>,
}

impl Default for SensitivitySpec {
    fn default() -> Self {
        SensitivitySpec {
            sphere_radius_mm: 0.5,
            length_mm: 10.0,
            max_travel_mm: 3.0,
            seeds: vec![1, 2],
            magnitudes: vec![1.0 / 3.0, 2.0 / 3.0, 1.0],
            effects: EffectKind::ALL.to_vec(),
            mappings: Mapping::PARTIAL.to_vec(),
            base: None,
        }
    }
}

impl SensitivitySpec {
    /// The no-effect run configuration for a seed: [`SensitivitySpec::base`]
    /// (default: the engine's default, the paper's Box-Behnken centre point
    /// A-E) on the coarse pellet.
    pub fn base_config(&self, seed: u64) -> CompressionConfig {
        let mut c = self.base.clone().unwrap_or_default();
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
pub struct SensitivityRun {
    /// Effect (`None`: baseline).
    pub effect: Option<EffectKind>,
    /// The inputs it scales (default: all; a partial [`Mapping`] otherwise).
    #[serde(default, skip_serializing_if = "Inputs::is_all")]
    pub inputs: Inputs,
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
    /// The force-displacement curve, `[travel mm, top-plate load N]`, every
    /// [`CURVE_STRIDE`]-th recorded row plus the peak row and the last row
    /// (empty in a cache of format version 1, which stored none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub curve: Vec<[f64; 2]>,
    /// Pre-peak work ratio from the stored curve (-) ([`curve_features`]).
    #[serde(default)]
    pub pre_peak_work_ratio: Option<f64>,
    /// Post-peak load ratio from the stored curve (-).
    #[serde(default)]
    pub post_peak_ratio: Option<f64>,
}

/// Stride of the stored curve over the engine's recorded rows (the engine
/// records every 0.0025 mm of travel by default, so 4 gives 0.01 mm).
pub const CURVE_STRIDE: usize = 4;

/// Downsamples a run's curve `(travel mm, top-plate load N)` for the
/// cache: every [`CURVE_STRIDE`]-th row, the row of the peak load
/// `peak_at_mm` and the last row, in travel order.
pub fn store_curve(curve: &[(f64, f64)], peak_at_mm: f64) -> Vec<[f64; 2]> {
    let n = curve.len();
    curve
        .iter()
        .enumerate()
        .filter(|(i, r)| i % CURVE_STRIDE == 0 || *i + 1 == n || r.0 == peak_at_mm)
        .map(|(_, r)| [r.0, r.1])
        .collect()
}

impl SensitivityRun {
    /// The run of the campaign record `rec` of `spec` (a successful one),
    /// with `curve` (travel mm, top-plate load N) its stored
    /// force-displacement curve (downsampled by [`store_curve`]).
    pub fn from_record(spec: &RunSpec, rec: &RunRecord, curve: &[(f64, f64)]) -> Self {
        let (effect, inputs, magnitude) = match spec.effect() {
            Some((k, m)) => (Some(k.kind), k.inputs, m),
            None => (None, Inputs::All, 0.0),
        };
        let peak = rec.displacement_at_peak_mm.unwrap_or(f64::NAN);
        let mut run = SensitivityRun {
            effect,
            inputs,
            magnitude,
            seed: spec.config.pellet.seed,
            max_load_n: rec.peak_load_n.unwrap_or(f64::NAN),
            displacement_at_max_mm: peak,
            initial_stiffness_n_per_mm: rec.initial_stiffness_n_per_mm,
            wall_time_s: rec.wall_time_s,
            curve: store_curve(curve, peak),
            pre_peak_work_ratio: None,
            post_peak_ratio: None,
        };
        run.fill_curve_features();
        run
    }

    /// The mapping the run applied (`None`: a baseline run).
    pub fn mapping(&self) -> Option<Mapping> {
        self.effect.map(|kind| Mapping {
            kind,
            inputs: self.inputs,
        })
    }

    /// The response value, if present.
    pub fn get(&self, r: Response) -> Option<f64> {
        match r {
            Response::MaxLoad => Some(self.max_load_n),
            Response::DisplacementAtMax => Some(self.displacement_at_max_mm),
            Response::InitialStiffness => self.initial_stiffness_n_per_mm,
            Response::PrePeakWorkRatio => self.pre_peak_work_ratio,
            Response::PostPeakRatio => self.post_peak_ratio,
        }
        .filter(|v| v.is_finite() && *v > 0.0)
    }

    /// The row of the peak in the stored curve.
    pub fn peak_row(&self) -> Option<usize> {
        self.curve
            .iter()
            .position(|p| p[0] == self.displacement_at_max_mm)
    }

    /// Fills the curve features from the stored curve (none without one).
    pub fn fill_curve_features(&mut self) {
        let (w, p) = match self.peak_row() {
            Some(i) => curve_features(&self.curve, i),
            None => (None, None),
        };
        self.pre_peak_work_ratio = w;
        self.post_peak_ratio = p;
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
    /// Covariance of `(b1, b2)`: `(c11, c12, c22)` of
    /// `residual_sd^2 (X^T X)^-1 points / seeds` (`X` the rows `(m, m^2)`):
    /// the least-squares covariance, inflated by the points per packing
    /// seed, because the runs of one seed share its packing and only the
    /// seeds are independent. `None` in a cache written before it existed
    /// ([`SensitivityCache::read`] refits it).
    #[serde(default)]
    pub cov: Option<[f64; 3]>,
}

impl Surface {
    /// `ln(Y/Y0)` at magnitude `m`.
    pub fn eval(&self, m: f64) -> f64 {
        self.b1 * m + self.b2 * m * m
    }

    /// The variance of [`Surface::eval`] at `m` from [`Surface::cov`] (0
    /// without one).
    pub fn eval_var(&self, m: f64) -> f64 {
        self.cov
            .map(|c| (m * m * c[0] + 2.0 * m * m * m * c[1] + m.powi(4) * c[2]).max(0.0))
            .unwrap_or(0.0)
    }
}

/// The surfaces of one effect (one per response; `None` where the runs did
/// not give that response).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EffectSurfaces {
    /// The effect.
    pub effect: EffectKind,
    /// The inputs it scales (default: all).
    #[serde(default, skip_serializing_if = "Inputs::is_all")]
    pub inputs: Inputs,
    /// One per [`Response::ALL`].
    pub surfaces: [Option<Surface>; NR],
}

/// The cache file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivityCache {
    /// Format version (2: five responses, curves stored).
    pub format_version: u32,
    /// How the runs were made.
    pub spec: SensitivitySpec,
    /// Every run.
    pub runs: Vec<SensitivityRun>,
    /// The surfaces.
    pub effects: Vec<EffectSurfaces>,
    /// Mean no-effect responses over the seeds, per [`Response::ALL`].
    pub baseline_mean: [Option<f64>; NR],
    /// Relative packing scatter: the standard deviation over seeds of the
    /// no-effect log responses (-).
    pub packing_sd: [Option<f64>; NR],
    /// Wall-clock time of the build that wrote the cache (s; a resumed
    /// build counts only its own part, and `--refit-only` keeps the value
    /// read).
    pub wall_time_s: f64,
}

/// Least squares through the origin of `y = b1 m + b2 m^2` over points
/// from `seeds` packing seeds, with its covariance ([`Surface::cov`]).
fn fit_surface(pts: &[(f64, f64)], seeds: usize) -> Option<Surface> {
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
    let quadratic = distinct >= 2 && det.abs() > 1e-12 * (s11 * s22).max(1e-300);
    let (b1, b2) = if quadratic {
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
    let var = ss / dof;
    let inflate = pts.len() as f64 / seeds.max(1) as f64;
    let cov = if quadratic {
        [s22 / det, -s12 / det, s11 / det]
    } else {
        [1.0 / s11, 0.0, 0.0]
    }
    .map(|c| c * var * inflate);
    Some(Surface {
        b1,
        b2,
        residual_sd: var.sqrt(),
        points: pts.len(),
        cov: Some(cov),
    })
}

impl SensitivityCache {
    /// Fits the surfaces and summaries from runs.
    pub fn from_runs(
        spec: SensitivitySpec,
        mut runs: Vec<SensitivityRun>,
        wall_time_s: f64,
    ) -> Self {
        for r in &mut runs {
            r.fill_curve_features();
        }
        let base = |seed: u64| {
            runs.iter()
                .find(|r| r.effect.is_none() && r.seed == seed)
                .cloned()
        };
        let mut baseline_mean = [None; NR];
        let mut packing_sd = [None; NR];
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
        let mut mappings: Vec<Mapping> = spec.effects.iter().map(|&e| e.into()).collect();
        mappings.extend(spec.mappings.iter().copied());
        let effects = mappings
            .iter()
            .map(|&mp| {
                let mut surfaces = [None; NR];
                for r in Response::ALL {
                    let mut seeds: Vec<u64> = Vec::new();
                    let pts: Vec<(f64, f64)> = runs
                        .iter()
                        .filter(|x| x.mapping() == Some(mp))
                        .filter_map(|x| {
                            let b = base(x.seed)?.get(r)?;
                            let y = (x.get(r)? / b).ln();
                            if !seeds.contains(&x.seed) {
                                seeds.push(x.seed);
                            }
                            Some((x.magnitude, y))
                        })
                        .collect();
                    surfaces[r.index()] = fit_surface(&pts, seeds.len());
                }
                EffectSurfaces {
                    effect: mp.kind,
                    inputs: mp.inputs,
                    surfaces,
                }
            })
            .collect();
        SensitivityCache {
            format_version: 2,
            spec,
            runs,
            effects,
            baseline_mean,
            packing_sd,
            wall_time_s,
        }
    }

    /// The surfaces of an effect's full mapping.
    pub fn surfaces(&self, e: EffectKind) -> Option<&EffectSurfaces> {
        self.mapping_surfaces(e.into())
    }

    /// The surfaces of a mapping.
    pub fn mapping_surfaces(&self, m: Mapping) -> Option<&EffectSurfaces> {
        self.effects
            .iter()
            .find(|s| s.effect == m.kind && s.inputs == m.inputs)
    }

    /// Every mapping with surfaces, in the cache's order.
    pub fn mappings(&self) -> Vec<Mapping> {
        self.effects
            .iter()
            .map(|s| Mapping {
                kind: s.effect,
                inputs: s.inputs,
            })
            .collect()
    }

    /// Reads a cache file.
    pub fn read(path: &Path) -> Result<Self, DiscrepancyError> {
        let text = std::fs::read_to_string(path).map_err(|e| DiscrepancyError::io(path, e))?;
        let c: SensitivityCache =
            serde_json::from_str(&text).map_err(|e| DiscrepancyError::Json {
                path: path.display().to_string(),
                source: e,
            })?;
        if c.format_version != 2 {
            return Err(DiscrepancyError::Format {
                path: path.display().to_string(),
                why: format!(
                    "format_version {} (expected 2; refit a cache of another version with `fertibond synth --build-cache DIR --refit-only`)",
                    c.format_version
                ),
            });
        }
        // a cache written before the surfaces carried their covariance
        let old = c
            .effects
            .iter()
            .any(|e| e.surfaces.iter().flatten().any(|s| s.cov.is_none()));
        Ok(if old {
            SensitivityCache::from_runs(c.spec, c.runs, c.wall_time_s)
        } else {
            c
        })
    }

    /// Reads only the spec, runs and wall time of a cache file of any
    /// format version (for `--refit-only`).
    pub fn read_runs(
        path: &Path,
    ) -> Result<(SensitivitySpec, Vec<SensitivityRun>, f64), DiscrepancyError> {
        #[derive(Deserialize)]
        struct Runs {
            spec: SensitivitySpec,
            runs: Vec<SensitivityRun>,
            wall_time_s: f64,
        }
        let text = std::fs::read_to_string(path).map_err(|e| DiscrepancyError::io(path, e))?;
        let r: Runs = serde_json::from_str(&text).map_err(|e| DiscrepancyError::Json {
            path: path.display().to_string(),
            source: e,
        })?;
        Ok((r.spec, r.runs, r.wall_time_s))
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

/// One run of the campaign: the effect's mapping (`None`: the baseline),
/// its magnitude and the packing seed.
pub type PlannedRun = (Option<Mapping>, f64, u64);

/// All runs of a spec (baselines first, then the effects' full mappings,
/// then the partial mappings).
pub fn plan(spec: &SensitivitySpec) -> Vec<PlannedRun> {
    let mut out: Vec<PlannedRun> = spec.seeds.iter().map(|&s| (None, 0.0, s)).collect();
    let mappings = spec
        .effects
        .iter()
        .map(|&e| Mapping::from(e))
        .chain(spec.mappings.iter().copied());
    for e in mappings {
        for &m in &spec.magnitudes {
            for &s in &spec.seeds {
                out.push((Some(e), m, s));
            }
        }
    }
    out
}

/// Whether the cached run `r` is the planned run `p` (same mapping, seed
/// and magnitude to 1e-9).
pub fn is_planned(r: &SensitivityRun, p: &PlannedRun) -> bool {
    r.mapping() == p.0 && r.seed == p.2 && (r.magnitude - p.1).abs() < 1e-9
}

/// The campaign spec of one run: id `MAPPING-mMMMM-sSEED` (the mapping's
/// name, [`Mapping::name`]; magnitude in thousandths; `none-sSEED` for a
/// baseline), the mapping as a factor named after it whose actual value is
/// the magnitude, and the spec's configuration for the seed.
pub fn run_spec(spec: &SensitivitySpec, (effect, magnitude, seed): PlannedRun) -> RunSpec {
    let (id, factors) = match effect {
        None => (format!("none-s{seed}"), Vec::new()),
        Some(e) => (
            format!("{}-m{:04}-s{seed}", e.name(), (magnitude * 1000.0).round()),
            vec![FactorValue {
                name: e.name().to_string(),
                coded: None,
                actual: magnitude,
            }],
        ),
    };
    RunSpec {
        id,
        factors,
        config: spec.base_config(seed),
    }
}

/// Plans `runs` of `spec` as a campaign in `dir` (`force`: replan a
/// directory planned with other settings, keeping the finished runs whose
/// spec is unchanged).
pub fn plan_runs(
    dir: &Path,
    spec: &SensitivitySpec,
    runs: &[PlannedRun],
    force: bool,
) -> Result<Campaign, DiscrepancyError> {
    let specs: Vec<RunSpec> = runs.iter().map(|&r| run_spec(spec, r)).collect();
    Ok(campaign::plan_with(
        dir,
        "sensitivity",
        spec,
        &specs,
        force,
    )?)
}

/// The finished runs of a planned campaign in design order; an error names
/// every run that failed or has not run.
pub fn collect_runs(c: &Campaign) -> Result<Vec<SensitivityRun>, DiscrepancyError> {
    let recs = campaign::collect(c)?;
    let bad: Vec<String> = recs
        .iter()
        .filter_map(|(s, r)| match r {
            None => Some(format!("{}: not run", s.id)),
            Some(r) if r.status == RunStatus::Failed => Some(format!(
                "{}: {}",
                s.id,
                r.error.as_deref().unwrap_or("failed")
            )),
            Some(_) => None,
        })
        .collect();
    if !bad.is_empty() {
        return Err(DiscrepancyError::Format {
            path: c.dir.display().to_string(),
            why: format!(
                "{} of {} runs have no result: {}",
                bad.len(),
                recs.len(),
                bad.join("; ")
            ),
        });
    }
    recs.into_iter()
        .filter_map(|(s, r)| r.map(|r| (s, r)))
        .map(|(s, r)| {
            let curve = campaign::read_curve(&c.dir, &s.id)?;
            Ok(SensitivityRun::from_record(&s, &r, &curve))
        })
        .collect()
}

/// Runs the whole campaign in the campaign directory `dir` (planned there
/// first; finished runs are kept, so an interrupted build resumes) on
/// `threads` threads (0: all cores) and fits the surfaces. `force`
/// replans a directory planned with other settings. The runs of `keep`
/// (those of an existing cache of the same spec, `--extend`) are not run
/// again: only the planned runs they do not hold go to the campaign.
pub fn run_campaign(
    spec: &SensitivitySpec,
    dir: &Path,
    threads: usize,
    force: bool,
    keep: &[SensitivityRun],
) -> Result<SensitivityCache, DiscrepancyError> {
    let start = std::time::Instant::now();
    let planned = plan(spec);
    let todo: Vec<PlannedRun> = planned
        .iter()
        .filter(|p| !keep.iter().any(|r| is_planned(r, p)))
        .copied()
        .collect();
    let mut fresh = Vec::new();
    if !todo.is_empty() {
        let c = plan_runs(dir, spec, &todo, force)?;
        c.run_pending(threads, false)?;
        fresh = collect_runs(&c)?;
    }
    let runs = planned
        .iter()
        .filter_map(|p| {
            keep.iter()
                .chain(&fresh)
                .find(|r| is_planned(r, p))
                .cloned()
        })
        .collect();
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
        let s = fit_surface(&pts, 4).unwrap();
        assert!(
            (s.b1 + 0.3).abs() < 1e-10 && (s.b2 - 0.1).abs() < 1e-10,
            "{s:?}"
        );
        assert!(s.residual_sd < 1e-10);
    }
}
