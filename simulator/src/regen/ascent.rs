//! Stage 2, steepest ascent (or descent) from the screening centre toward
//! the target load `y_T`.
//!
//! With `b_i` the screening's coded Y2 coefficients (zero for the
//! insignificant factors, unless none is significant) and `j` the factor of
//! largest `|b|`, one base step moves factor `i` by `Δx_i = ± s b_i / |b_j|`
//! coded units, so that the first-order prediction changes by `s G`,
//! `G = Σ b_i² / |b_j|`. The centre is simulated first (`y_0`); `s =
//! |y_T − y_0| / (n G)` ([`ASCENT_TARGET_STEPS`] = n, capped at
//! [`ASCENT_MAX_BASE_STEP`]; [`crate::doe::steepest::step_to_target`]), `+`
//! when `y_T > y_0`. Step `k` lies [`ascent_position`]`(k)` base steps from
//! the centre. Steps are simulated [`ASCENT_BATCH`] at a time until one
//! reaches or passes the target ([`Walk::forward`]), a wide bracket is
//! refined at its thirds ([`Walk::refine`]), and the simulated step nearest
//! the target is kept.

use super::context::{factors_of, require_ok, Ctx, Records};
use super::error::{design_err, RegenError};
use super::options::{
    ASCENT_BASE_STEP, ASCENT_BATCH, ASCENT_MAX_BASE_STEP, ASCENT_MAX_STEPS, ASCENT_REFINE_ROUNDS,
    ASCENT_TARGET_STEPS,
};
use super::result::{AscentStep, AscentSummary, Factor5, ScreeningFactor, FACTORS};
use super::screening::Screening;
use super::sources::Sources;
use crate::doe::steepest::{self, Path as SteepestPath, TargetStep};

/// Where step `k` of the ascent lies, in base steps from the centre: `k`
/// for the first [`ASCENT_TARGET_STEPS`] steps (where the model predicts the
/// target), then doubling (`n 2^(k-n)`), so that a model that overestimates
/// the local slope (a curved response) still brackets the target in a few
/// runs.
pub fn ascent_position(k: usize) -> usize {
    let n = ASCENT_TARGET_STEPS;
    if k <= n {
        k
    } else {
        n << (k - n).min(20)
    }
}

/// The path being walked: the simulated steps so far and where the walk
/// stands.
struct Walk<'p> {
    /// The path at the ascent's base step.
    path: &'p SteepestPath,
    /// The step rule (its predictions along the path).
    rule: &'p TargetStep,
    /// Simulated centre load (N).
    y0: f64,
    /// Target load (N).
    target: f64,
    /// Ascent (true) or descent.
    ascent: bool,
    /// The simulated steps, the centre first.
    steps: Vec<AscentStep>,
    /// The next campaign's number (`steepest-ascent-N`).
    batch: usize,
    /// Whether a simulated step reached or passed the target.
    passed_target: bool,
    /// Why the path ends without passing the target.
    truncated: Option<String>,
}

impl Walk<'_> {
    /// Whether load `y` reached or passed the target.
    fn passed(&self, y: f64) -> bool {
        (self.ascent && y >= self.target) || (!self.ascent && y <= self.target)
    }

    /// Simulates the steps `(k, t)` (step number, base steps from the
    /// centre) as the next `steepest-ascent-N` campaign and records them.
    fn simulate(&mut self, ctx: &mut Ctx, kts: &[(usize, usize)]) -> Result<(), RegenError> {
        let specs = kts
            .iter()
            .map(|&(k, t)| {
                ctx.spec(
                    format!("sa-{k:02}"),
                    &factor5(&self.path.actual[t]),
                    Some(&self.path.coded[t]),
                    ctx.opts.seed,
                )
            })
            .collect();
        let name = format!("steepest-ascent-{}", self.batch);
        let recs = ctx.stage(&name, specs)?;
        self.batch += 1;
        for ((s, r), &(k, t)) in recs.iter().zip(kts) {
            if r.y2().is_some_and(|y| self.passed(y)) {
                self.passed_target = true;
            }
            self.steps.push(AscentStep {
                k,
                t,
                coded: factor5(&self.path.coded[t]),
                actual: factors_of(s),
                predicted_y2_n: self.rule.predicted(self.y0, t),
                y2_n: r.y2(),
                y1_mm: r.y1(),
                peak_reached: r.peak_reached,
                campaign: name.clone(),
            });
        }
        Ok(())
    }

    /// Why step `k` (at `t` base steps) cannot be simulated: a factor
    /// non-positive, or E above the sphere radius.
    fn invalid(&self, k: usize, t: usize, r_sphere: f64) -> Option<String> {
        let a = &self.path.actual[t];
        let why = (0..5)
            .find(|&i| a[i] <= 0.0)
            .map(|i| format!("{} = {:.4e} <= 0", FACTORS[i], a[i]))
            .or_else(|| {
                (a[4] > r_sphere)
                    .then(|| format!("E = {:.4} mm > sphere radius {r_sphere} mm", a[4]))
            })?;
        Some(format!(
            "the path ends before step {k} ({t} base steps), which would set {why}"
        ))
    }

    /// Simulates steps 1, 2, ... [`ASCENT_BATCH`] at a time until one
    /// passes the target, [`ASCENT_MAX_STEPS`] is reached, or a step cannot
    /// be simulated.
    fn forward(&mut self, ctx: &mut Ctx) -> Result<(), RegenError> {
        let r_sphere = ctx.opts.resolution.sphere_radius_mm;
        let mut k = 1;
        while !self.passed_target && k <= ASCENT_MAX_STEPS {
            let mut kts = Vec::new();
            while kts.len() < ASCENT_BATCH && k <= ASCENT_MAX_STEPS {
                let t = ascent_position(k);
                if let Some(why) = self.invalid(k, t, r_sphere) {
                    self.truncated = Some(why);
                    break;
                }
                kts.push((k, t));
                k += 1;
            }
            if kts.is_empty() {
                break;
            }
            self.simulate(ctx, &kts)?;
            if self.truncated.is_some() {
                break;
            }
        }
        if self.passed_target {
            // A step beyond the pair that passed the target was never needed.
            self.truncated = None;
        } else if self.truncated.is_none() {
            self.truncated = Some(format!(
                "the simulated load did not reach the target within {ASCENT_MAX_STEPS} steps ({} base steps)",
                ascent_position(ASCENT_MAX_STEPS)
            ));
        }
        Ok(())
    }

    /// When the first step that passed the target lies 3 or more base steps
    /// beyond the last simulated step short of it (the doubling phase),
    /// simulates the two points at the thirds of that bracket; up to
    /// [`ASCENT_REFINE_ROUNDS`] times.
    fn refine(&mut self, ctx: &mut Ctx) -> Result<(), RegenError> {
        for _ in 0..ASCENT_REFINE_ROUNDS {
            if !self.passed_target {
                break;
            }
            let mut by_t: Vec<(usize, Option<f64>)> =
                self.steps.iter().map(|s| (s.t, s.y2_n)).collect();
            by_t.sort_by_key(|p| p.0);
            let Some(hi) = by_t
                .iter()
                .find(|p| p.1.is_some_and(|y| self.passed(y)))
                .map(|p| p.0)
            else {
                break;
            };
            let lo = by_t
                .iter()
                .filter(|p| p.0 < hi && p.1.is_some())
                .map(|p| p.0)
                .max()
                .unwrap_or(0);
            if hi - lo < 3 {
                break;
            }
            let d = hi - lo;
            let k0 = self.steps.len();
            let kts = [(k0, lo + (d + 1) / 3), (k0 + 1, lo + (2 * d + 1) / 3)];
            self.simulate(ctx, &kts)?;
        }
        Ok(())
    }
}

/// The steepest-ascent stage: simulates the centre, walks the path and
/// keeps the simulated step nearest the target.
pub(crate) fn run(
    ctx: &mut Ctx,
    sources: &Sources,
    screening: &Screening,
) -> Result<AscentSummary, RegenError> {
    let target = sources.target.mean_load_n;
    let b = gradient(&screening.summary.factors);
    let model = &screening.y2_model;
    let codings: Vec<_> = model.factors.iter().map(|f| f.coding).collect();
    // The centre is simulated first: its load, not the first-order model's
    // intercept (biased by curvature), decides ascent or descent, and the
    // model's predictions along the path are shifted to pass through it.
    let centre_pred = model.predict_coded(&[0.0; 5]);
    let mid = sources.levels.mid();
    let centre_spec = ctx.spec("sa-00".into(), &mid, Some(&[0.0; 5]), ctx.opts.seed);
    let centre_recs = ctx.stage("steepest-centre", vec![centre_spec])?;
    let y_centre = centre_recs.first().and_then(|(_, r)| r.y2());
    require_ok("steepest-centre", &centre_recs, 1)?;
    let y0 = y_centre.unwrap_or(centre_pred);
    let rule = steepest::step_to_target(
        &b,
        None,
        y0,
        target,
        ASCENT_TARGET_STEPS,
        ASCENT_MAX_BASE_STEP,
    )
    .map_err(design_err("steepest-ascent"))?;
    let ascent = rule.ascent;
    // The Box-Behnken region: the textbook step at ASCENT_BASE_STEP.
    let region = steepest::textbook(&b, &codings, None, ASCENT_BASE_STEP, None, 1, ascent)
        .map_err(design_err("steepest-ascent"))?;
    let path = if rule.base_step > 0.0 {
        let n = ascent_position(ASCENT_MAX_STEPS);
        Some(
            steepest::textbook(&b, &codings, None, rule.base_step, None, n, ascent)
                .map_err(design_err("steepest-ascent"))?,
        )
    } else {
        None
    };
    let mut steps = centre_steps(&centre_recs, y0);
    let mut truncated = None;
    let mut passed_target = y_centre.is_some_and(|y| y == target);
    if let Some(path) = &path {
        let mut walk = Walk {
            path,
            rule: &rule,
            y0,
            target,
            ascent,
            steps,
            batch: 1,
            passed_target,
            truncated,
        };
        walk.forward(ctx)?;
        walk.refine(ctx)?;
        (steps, passed_target, truncated) = (walk.steps, walk.passed_target, walk.truncated);
    }
    let chosen = nearest_step(&steps, target);
    ctx.say(&format!(
        "stage steepest-ascent: {} from {y0:.2} N toward {target:.2} N, base step {:.4} coded, landed at step {} ({} N){}",
        if ascent { "ascent" } else { "descent" },
        rule.base_step,
        steps[chosen].k,
        steps[chosen].y2_n.map_or("-".into(), |y| format!("{y:.2}")),
        truncated.as_deref().map_or(String::new(), |t| format!("; {t}"))
    ));
    Ok(AscentSummary {
        target_n: target,
        target_moisture_pct: sources.target.moisture_content_pct,
        ascent,
        centre_y2_n: y0,
        base_step_coded: rule.base_step,
        target_steps: ASCENT_TARGET_STEPS,
        gain_n_per_unit: rule.gain_per_unit,
        capped: rule.capped,
        step_coded: path.as_ref().map_or([0.0; 5], |p| factor5(&p.step_coded)),
        step_actual: path.as_ref().map_or([0.0; 5], |p| factor5(&p.step_actual)),
        steps,
        chosen,
        passed_target,
        truncated,
        region_step_actual: factor5(&region.step_actual),
    })
}

/// The screening's coded Y2 coefficients the path follows: those of the
/// significant factors (the others stay at the centre), or all of them if
/// none is significant.
fn gradient(factors: &[ScreeningFactor]) -> Vec<f64> {
    let any_sig = factors.iter().any(|f| f.significant);
    factors
        .iter()
        .map(|f| {
            if f.significant || !any_sig {
                f.y2_coefficient
            } else {
                0.0
            }
        })
        .collect()
}

/// A path's per-factor vector (one value per factor A..E) as an array.
fn factor5(v: &[f64]) -> Factor5 {
    let mut f = [0.0; 5];
    f.copy_from_slice(v);
    f
}

/// The centre run as step 0 of the path.
fn centre_steps(recs: &Records, y0: f64) -> Vec<AscentStep> {
    recs.iter()
        .map(|(s, r)| AscentStep {
            k: 0,
            t: 0,
            coded: [0.0; 5],
            actual: factors_of(s),
            predicted_y2_n: y0,
            y2_n: r.y2(),
            y1_mm: r.y1(),
            peak_reached: r.peak_reached,
            campaign: "steepest-centre".into(),
        })
        .collect()
}

/// The index in `steps` of the simulated step nearest the target (the
/// centre if none gave a load).
fn nearest_step(steps: &[AscentStep], target: f64) -> usize {
    let chosen = steps
        .iter()
        .filter_map(|s| s.y2_n.map(|y| (s.k, (y - target).abs())))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
        .unwrap_or(0);
    steps.iter().position(|s| s.k == chosen).unwrap_or(0)
}
