//! "Measured" data with a hidden effect (`fertibond synth`).
//!
//! The truth is the model directory's baseline ([`super::model`]) times the
//! effect's response, with the paper's kind of scatter:
//!
//! - moistures 7.4, 10.7, 12.4, 13.9, 15.3, 17.0 and 18.9 % (Table 9's five
//!   and two more), `replicates` samples each (default 20, the paper's
//!   number of replicates per moisture);
//! - pellet length uniform in 6-15 mm, entering through the model's length
//!   law;
//! - packing: each sample takes one of the campaign's packing seeds at
//!   random and carries that seed's DEM responses: its no-effect deviation
//!   from the seed mean and, with the effect on, its own DEM response at the
//!   effect's magnitude, interpolated piecewise-linearly (in the log) between
//!   the campaign's magnitudes. So the data come from the DEM runs
//!   themselves, not from the fitted surfaces that `diagnose` scores with;
//! - measurement noise: log-normal, 3 % on the load, 5 % on the
//!   displacement, 6 % on the stiffness (choices, typical of a universal
//!   testing machine on small pellets);
//! - the force-displacement curve (always built, written with `--curves`):
//!   the seed's DEM curves at the two campaign magnitudes around `m`, each
//!   normalised (pre-peak: `F / F_pk` against `x / x_pk`; post-peak:
//!   `F / F_pk` against the travel past the peak), blended linearly in
//!   `m`, then scaled to the sample's peak load and displacement. Its
//!   shape carries measurement-like noise too: the rising part is warped
//!   `g -> g^a` with `ln a ~ N(0, 4 %)` (the fullness, about 4 %) and the
//!   post-peak part scaled by `exp(n min(1, t / 0.05 mm))` with
//!   `n ~ N(0, 5 %)` (choices, like the scalar noise), capped at the peak
//!   load so that the curve's largest load is the sample's max load. The pre-peak work
//!   ratio and post-peak ratio of the sample are computed from this curve
//!   ([`crate::measured::curve::curve_features`]), exactly as `diagnose` computes
//!   them from a curve file.
//!
//! The effect's law is threshold-linear with `threshold` drawn uniformly in
//! 11.5-15.5 % from the seed and its rate set so the magnitude reaches
//! `strength` at 18.9 %. The file holds only measurement columns.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::model::Model;
use super::sensitivity::{Response, SensitivityCache, SensitivityRun, NR};
use super::DiscrepancyError;
use crate::effects::{Effect, EffectKind, MoistureLaw};
use crate::measured::curve::{curve_features, peak_row};

/// Moistures of a synthetic data set (% w.b.).
pub const MOISTURES: [f64; 7] = [7.4, 10.7, 12.4, 13.9, 15.3, 17.0, 18.9];
/// Measurement noise, log-normal sd for max load, displacement, stiffness (-).
pub const MEASUREMENT_SD: [f64; 3] = [0.03, 0.05, 0.06];
/// Shape noise of the synthetic curve: sd of the log of the rising part's
/// warp exponent, and of the log post-peak scale (-).
pub const CURVE_SHAPE_SD: [f64; 2] = [0.04, 0.05];
/// Default replicates per moisture (the paper's 20).
pub const DEFAULT_REPLICATES: usize = 20;
/// Points of the synthetic curve's rising part (0 to the peak).
const PRE_POINTS: usize = 101;

/// Travel past the peak of the synthetic curve (mm) and its step.
const POST_TRAVEL_MM: f64 = 0.2;
const POST_STEP_MM: f64 = 0.01;

/// What to synthesise.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthSpec {
    /// The hidden effect (`None`: no effect).
    pub effect: Option<EffectKind>,
    /// Magnitude at 18.9 % (-, in [0, 1]).
    pub strength: f64,
    /// Scatter seed.
    pub seed: u64,
    /// Samples per moisture.
    pub replicates: usize,
}

/// One synthetic sample.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthRow {
    /// Moisture (%).
    pub moisture_pct: f64,
    /// Length (mm).
    pub length_mm: f64,
    /// Responses in the order of [`Response::ALL`] (the curve features
    /// from [`SynthRow::curve`]).
    pub y: [Option<f64>; NR],
    /// The force-displacement curve `[travel mm, load N]` (empty when the
    /// cache stores no curves).
    pub curve: Vec<[f64; 2]>,
}

/// The hidden truth (for tests and the confusion matrix; never written to
/// the data file).
#[derive(Debug, Clone, PartialEq)]
pub struct SynthTruth {
    /// The effect and law, if any.
    pub effect: Option<Effect>,
}

/// Per-seed log ratio `ln(Y(m)/Y(0))` of the DEM runs, interpolated in `m`.
fn dem_log_ratio(
    cache: &SensitivityCache,
    e: EffectKind,
    seed: u64,
    r: Response,
    m: f64,
) -> Option<f64> {
    let base = cache
        .runs
        .iter()
        .find(|x| x.effect.is_none() && x.seed == seed)?
        .get(r)?;
    let mut pts: Vec<(f64, f64)> = vec![(0.0, 0.0)];
    for x in cache
        .runs
        .iter()
        .filter(|x| x.mapping() == Some(e.into()) && x.seed == seed)
    {
        pts.push((x.magnitude, (x.get(r)? / base).ln()));
    }
    super::interp::piecewise_linear(&mut pts, m)
}

/// A normalised curve shape: the rising part `F/F_pk` at `x/x_pk` =
/// 0, 0.01, .., 1, and the post-peak part `F/F_pk` at 0, 0.01, .. 0.2 mm
/// past the peak (`None` when the run stopped at the peak).
#[derive(Debug, Clone, PartialEq)]
struct Shape {
    pre: Vec<f64>,
    post: Option<Vec<f64>>,
}

fn interp(curve: &[[f64; 2]], x: f64) -> Option<f64> {
    let last = curve.last()?;
    if x > last[0] + 1e-12 {
        return None;
    }
    for w in curve.windows(2) {
        if x <= w[1][0] + 1e-12 {
            let t = ((x - w[0][0]) / (w[1][0] - w[0][0]).max(1e-15)).clamp(0.0, 1.0);
            return Some(w[0][1] + t * (w[1][1] - w[0][1]));
        }
    }
    Some(last[1])
}

fn shape_of(run: &SensitivityRun) -> Option<Shape> {
    let ipk = run.peak_row()?;
    let c = &run.curve;
    let [xp, fp] = c[ipk];
    if !(xp > c[0][0] && fp > 0.0) {
        return None;
    }
    let pre = (0..PRE_POINTS)
        .map(|i| {
            let u = i as f64 / (PRE_POINTS - 1) as f64;
            interp(&c[..=ipk], c[0][0] + u * (xp - c[0][0])).map(|f| f / fp)
        })
        .collect::<Option<Vec<f64>>>()?;
    let npost = (POST_TRAVEL_MM / POST_STEP_MM).round() as usize + 1;
    let post = (0..npost)
        .map(|j| interp(&c[ipk..], xp + j as f64 * POST_STEP_MM).map(|f| f / fp))
        .collect::<Option<Vec<f64>>>();
    Some(Shape { pre, post })
}

/// The seed's curve shape of effect `e` at magnitude `m`, blended between
/// the campaign magnitudes around `m` (the no-effect run is `m = 0`).
fn blended_shape(
    cache: &SensitivityCache,
    e: Option<EffectKind>,
    seed: u64,
    m: f64,
) -> Option<Shape> {
    let base = cache
        .runs
        .iter()
        .find(|x| x.effect.is_none() && x.seed == seed)?;
    let mut pts: Vec<(f64, Shape)> = vec![(0.0, shape_of(base)?)];
    if let Some(e) = e {
        for x in cache
            .runs
            .iter()
            .filter(|x| x.mapping() == Some(e.into()) && x.seed == seed)
        {
            pts.push((x.magnitude, shape_of(x)?));
        }
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let k = pts.iter().position(|p| p.0 >= m - 1e-12)?;
    if k == 0 || (pts[k].0 - m).abs() < 1e-12 {
        return Some(pts[k].1.clone());
    }
    let (ma, a) = (&pts[k - 1].0, &pts[k - 1].1);
    let (mb, b) = (&pts[k].0, &pts[k].1);
    let t = (m - ma) / (mb - ma);
    let mix = |u: &[f64], v: &[f64]| -> Vec<f64> {
        u.iter()
            .zip(v)
            .map(|(p, q)| (1.0 - t) * p + t * q)
            .collect()
    };
    Some(Shape {
        pre: mix(&a.pre, &b.pre),
        post: match (&a.post, &b.post) {
            (Some(p), Some(q)) => Some(mix(p, q)),
            _ => None,
        },
    })
}

/// A sample's curve: `shape` scaled to peak `fp` at `xp`, with the shape
/// noise `(ln a, n)` of [`CURVE_SHAPE_SD`].
fn sample_curve(shape: &Shape, xp: f64, fp: f64, noise: [f64; 2]) -> Vec<[f64; 2]> {
    let a = noise[0].exp();
    let mut c: Vec<[f64; 2]> = shape
        .pre
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let u = i as f64 / (PRE_POINTS - 1) as f64;
            [u * xp, fp * g.max(0.0).powf(a)]
        })
        .collect();
    if let Some(post) = &shape.post {
        for (j, h) in post.iter().enumerate().skip(1) {
            let t = j as f64 * POST_STEP_MM;
            // never above the peak: the file's max_load_N is the curve's
            // largest load, as a reader of the curve finds it
            c.push([
                xp + t,
                (fp * h * (noise[1] * (t / 0.05).min(1.0)).exp()).min(fp),
            ]);
        }
    }
    c
}

/// Generates a data set. Returns the rows and the hidden truth.
pub fn generate(
    model: &Model,
    spec: &SynthSpec,
) -> Result<(Vec<SynthRow>, SynthTruth), DiscrepancyError> {
    if !(spec.strength.is_finite() && (0.0..=1.0).contains(&spec.strength)) {
        return Err(DiscrepancyError::Invalid {
            name: "strength",
            value: spec.strength.to_string(),
            why: "must lie in [0, 1]".into(),
        });
    }
    if spec.replicates < 2 {
        return Err(DiscrepancyError::Invalid {
            name: "replicates",
            value: spec.replicates.to_string(),
            why: "need at least 2 per moisture (the noise level comes from them)".into(),
        });
    }
    let cache = &model.cache;
    if cache.spec.seeds.is_empty() {
        return Err(DiscrepancyError::Format {
            path: model.dir.display().to_string(),
            why: "the sensitivity cache has no packing seeds".into(),
        });
    }
    let mut rng =
        ChaCha8Rng::seed_from_u64(spec.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ 0x51_7e);
    let threshold = rng.gen_range(11.5..15.5);
    let wmax = MOISTURES[MOISTURES.len() - 1];
    let effect = spec.effect.map(|kind| Effect {
        kind,
        inputs: crate::effects::Inputs::All,
        law: MoistureLaw {
            threshold_pct: threshold,
            rate_per_pct: spec.strength / (wmax - threshold),
        },
    });
    if let Some(e) = &effect {
        if cache.surfaces(e.kind).is_none() {
            return Err(DiscrepancyError::Invalid {
                name: "effect",
                value: e.kind.to_string(),
                why: "not in the sensitivity cache".into(),
            });
        }
    }
    // per-seed no-effect deviation from the seed mean (log)
    let seed_dev = |seed: u64, r: Response| -> f64 {
        let mean = cache.baseline_mean[r.index()];
        let run = cache
            .runs
            .iter()
            .find(|x| x.effect.is_none() && x.seed == seed);
        match (mean, run.and_then(|x| x.get(r))) {
            (Some(m), Some(v)) => (v / m).ln(),
            _ => 0.0,
        }
    };
    let mut rows = Vec::new();
    for &w in &MOISTURES {
        for _ in 0..spec.replicates {
            let length = rng.gen_range(6.0..15.0);
            let seed = cache.spec.seeds[rng.gen_range(0..cache.spec.seeds.len())];
            let mut y = [None; NR];
            for r in &Response::ALL[..3] {
                let r = *r;
                let Some(b) = model.baseline(r, w, Some(length)) else {
                    continue;
                };
                let mut l = b.ln() + seed_dev(seed, r);
                if let Some(e) = &effect {
                    let m = e.law.magnitude(w);
                    let d = dem_log_ratio(cache, e.kind, seed, r, m)
                        .or_else(|| model.effect_log_ratio(e, r, w));
                    match d {
                        Some(d) => l += d,
                        None => continue,
                    }
                }
                let n = Normal::new(0.0, MEASUREMENT_SD[r.index()]).map_err(|e| {
                    DiscrepancyError::Invalid {
                        name: "measurement sd",
                        value: MEASUREMENT_SD[r.index()].to_string(),
                        why: e.to_string(),
                    }
                })?;
                l += n.sample(&mut rng);
                y[r.index()] = Some(l.exp());
            }
            // the curve, and its features
            let noise = [
                Normal::new(0.0, CURVE_SHAPE_SD[0])
                    .map(|d| d.sample(&mut rng))
                    .unwrap_or(0.0),
                Normal::new(0.0, CURVE_SHAPE_SD[1])
                    .map(|d| d.sample(&mut rng))
                    .unwrap_or(0.0),
            ];
            let m = effect.map(|e| e.law.magnitude(w)).unwrap_or(0.0);
            let mut curve = Vec::new();
            if let (Some(fp), Some(xp), Some(shape)) = (
                y[0],
                y[1],
                blended_shape(cache, effect.map(|e| e.kind), seed, m),
            ) {
                curve = sample_curve(&shape, xp, fp, noise);
                // the peak as a reader of the curve file finds it: the
                // largest load, the row at xp (the post-peak part is capped)
                let (wr, pp) = curve_features(&curve, peak_row(&curve));
                y[Response::PrePeakWorkRatio.index()] = wr;
                y[Response::PostPeakRatio.index()] = pp;
            }
            rows.push(SynthRow {
                moisture_pct: w,
                length_mm: length,
                y,
                curve,
            });
        }
    }
    Ok((rows, SynthTruth { effect }))
}

/// What the CSV carries besides the three default responses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CurveColumns {
    /// Nothing (the default file).
    None,
    /// The curve features as columns (what `diagnose` would compute from
    /// the curves; used in memory by the confusion matrix).
    Features,
    /// A `curve_csv` column naming `DIR/S###.csv` (written by
    /// [`write_curves`]).
    Files(String),
}

/// The rows as measured-data CSV (no column names the effect).
pub fn to_csv(rows: &[SynthRow], curves: &CurveColumns) -> String {
    let mut s = String::from(
        "sample_id,moisture_content_pct,length_mm,max_load_N,displacement_at_max_mm,initial_stiffness_N_per_mm",
    );
    match curves {
        CurveColumns::None => {}
        CurveColumns::Features => s.push_str(",pre_peak_work_ratio,post_peak_load_ratio"),
        CurveColumns::Files(_) => s.push_str(",curve_csv"),
    }
    s.push('\n');
    let f = |v: Option<f64>| v.map(|x| format!("{x:.6}")).unwrap_or_default();
    for (i, r) in rows.iter().enumerate() {
        s.push_str(&format!(
            "S{:03},{:.2},{:.3},{},{},{}",
            i + 1,
            r.moisture_pct,
            r.length_mm,
            f(r.y[0]),
            f(r.y[1]),
            f(r.y[2])
        ));
        match curves {
            CurveColumns::None => {}
            CurveColumns::Features => {
                s.push_str(&format!(",{},{}", f(r.y[3]), f(r.y[4])));
            }
            CurveColumns::Files(dir) => {
                if r.curve.is_empty() {
                    s.push(',');
                } else {
                    s.push_str(&format!(",{dir}/S{:03}.csv", i + 1));
                }
            }
        }
        s.push('\n');
    }
    s
}

/// One sample's curve as CSV (`displacement_mm,load_N`).
pub fn curve_csv(curve: &[[f64; 2]]) -> String {
    let mut s = String::from("displacement_mm,load_N\n");
    for p in curve {
        s.push_str(&format!("{:.6},{:.6}\n", p[0], p[1]));
    }
    s
}

/// Writes every sample's curve to `dir/S###.csv` (the names [`to_csv`]
/// gives with [`CurveColumns::Files`]).
pub fn write_curves(rows: &[SynthRow], dir: &std::path::Path) -> Result<usize, DiscrepancyError> {
    std::fs::create_dir_all(dir).map_err(|e| DiscrepancyError::io(dir, e))?;
    let mut n = 0;
    for (i, r) in rows.iter().enumerate() {
        if !r.curve.is_empty() {
            let p = dir.join(format!("S{:03}.csv", i + 1));
            std::fs::write(&p, curve_csv(&r.curve)).map_err(|e| DiscrepancyError::io(&p, e))?;
            n += 1;
        }
    }
    Ok(n)
}
