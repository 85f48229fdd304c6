//! Stage 3, the Box-Behnken design in A, B, D, E around the ascent's
//! chosen step, and its response surfaces.
//!
//! Half range of factor `i`: `h_i = |Δ_i|`, the textbook path's actual step
//! at [`ASCENT_BASE_STEP`] coded units of the largest-effect factor (a
//! factor that did not move gets `ASCENT_BASE_STEP` times its screening half
//! range), at most half the centre value, and for E at most the distance to
//! the sphere radius (but at least a quarter of `h`). C is held at the
//! step's value. The [`BBD_CENTRE_POINTS`] centre points use packing seeds
//! `seed`, `seed + 102`, `seed + 103`, ... so that the pure error is the
//! packing scatter; every other run uses the design pellet. Fits: the full
//! quadratic `Y = b0 + Σ b_i x_i + Σ b_ij x_i x_j + Σ b_ii x_i²` of Y2 and
//! Y1, and Y2 reduced by backward elimination (alpha out
//! [`REDUCE_ALPHA_OUT`], hierarchical).

use super::context::{fit_runs, require_ok, rows, Ctx, Records, Response};
use super::error::{design_err, fit_err, RegenError};
use super::levels::FactorLevels;
use super::options::{ASCENT_BASE_STEP, BBD_CENTRE_POINTS, REDUCE_ALPHA_OUT};
use super::result::{AscentSummary, BbdSummary, ABDE};
use crate::campaign::RunSpec;
use crate::doe;
use crate::fit::{self, FitReport, FittedModel, ModelKind, Removed};

/// The Box-Behnken stage's outcome.
pub(crate) struct BoxBehnken {
    /// The summary for the report.
    pub summary: BbdSummary,
    /// The runs and their records.
    pub recs: Records,
    /// Full quadratic of Y2.
    pub y2_full: FittedModel,
    /// Reduced model of Y2.
    pub y2_reduced: FittedModel,
    /// Full quadratic of Y1.
    pub y1_full: FittedModel,
}

/// The design's centre and half ranges in A, B, D, E, and C (Pa).
fn region(
    ascent: &AscentSummary,
    levels: &FactorLevels,
    r_sphere: f64,
) -> ([f64; 4], [f64; 4], f64) {
    let landed = ascent.steps[ascent.chosen].actual;
    let mut centre = [0.0; 4];
    let mut half = [0.0; 4];
    for (q, &i) in ABDE.iter().enumerate() {
        centre[q] = landed[i];
        let mut h = ascent.region_step_actual[i].abs();
        if h == 0.0 {
            h = ASCENT_BASE_STEP * 0.5 * (levels.hi[i] - levels.lo[i]);
        }
        h = h.min(0.5 * centre[q]);
        if i == 4 {
            h = h.min(r_sphere - centre[q]).max(0.25 * h);
        }
        half[q] = h;
    }
    (centre, half, landed[2])
}

/// The runs `bbd-01` .. of the design.
fn specs(
    ctx: &Ctx,
    centre: &[f64; 4],
    half: &[f64; 4],
    c_pa: f64,
) -> Result<Vec<RunSpec>, RegenError> {
    let bbd = doe::box_behnken(4, BBD_CENTRE_POINTS).map_err(design_err("box-behnken"))?;
    let seed0 = ctx.opts.seed;
    let mut specs = Vec::new();
    let mut centre_count = 0;
    for r in 0..bbd.runs() {
        let x = bbd.coded_run(r);
        let mut f = [0.0; 5];
        f[2] = c_pa;
        let mut coded5 = [0.0; 5];
        for (q, &i) in ABDE.iter().enumerate() {
            f[i] = centre[q] + x[q] * half[q];
            coded5[i] = x[q];
        }
        // Centre replicates on different packings (the first one on the
        // design pellet), so that pure error is the packing scatter.
        let seed = if x.iter().all(|v| *v == 0.0) {
            centre_count += 1;
            if centre_count == 1 {
                seed0
            } else {
                seed0 + 100 + centre_count
            }
        } else {
            seed0
        };
        specs.push(ctx.spec(format!("bbd-{:02}", r + 1), &f, Some(&coded5), seed));
    }
    Ok(specs)
}

/// Runs the Box-Behnken campaign (at least 16 runs must succeed) and fits
/// its surfaces.
pub(crate) fn run(
    ctx: &mut Ctx,
    levels: &FactorLevels,
    ascent: &AscentSummary,
) -> Result<BoxBehnken, RegenError> {
    let r_sphere = ctx.opts.resolution.sphere_radius_mm;
    let (centre, half, c_pa) = region(ascent, levels, r_sphere);
    let specs = specs(ctx, &centre, &half, c_pa)?;
    let recs = ctx.stage("box-behnken", specs)?;
    require_ok("box-behnken", &recs, 16)?;
    let Surfaces {
        y2_full,
        y2_reduced,
        removed,
        y1_full,
    } = ctx.timed("box-behnken-fit", |_| fit_surfaces(&recs))?;
    let summary = BbdSummary {
        centre,
        half_range: half,
        c_pa,
        y2_full: FitReport::new(&y2_full, &[]),
        y2_reduced: FitReport::new(&y2_reduced, &removed),
        y1_full: FitReport::new(&y1_full, &[]),
        runs: rows(&recs),
    };
    Ok(BoxBehnken {
        summary,
        recs,
        y2_full,
        y2_reduced,
        y1_full,
    })
}

/// The fitted surfaces of the design.
struct Surfaces {
    y2_full: FittedModel,
    y2_reduced: FittedModel,
    /// The terms the reduction removed.
    removed: Vec<Removed>,
    y1_full: FittedModel,
}

/// The full quadratic of Y2, its reduced model and the full quadratic of Y1.
fn fit_surfaces(recs: &Records) -> Result<Surfaces, RegenError> {
    let names4 = ["A", "B", "D", "E"];
    let (set2, data2, full2) = fit_runs(
        "the Box-Behnken quadratic of Y2",
        &names4,
        &ABDE,
        recs,
        Response::Y2,
        ModelKind::Quadratic,
    )?;
    let (y2_reduced, removed) = fit::reduce(&set2, &data2, REDUCE_ALPHA_OUT, true)
        .map_err(fit_err("the reduced Box-Behnken model of Y2"))?;
    let (_, _, full1) = fit_runs(
        "the Box-Behnken quadratic of Y1",
        &names4,
        &ABDE,
        recs,
        Response::Y1,
        ModelKind::Quadratic,
    )?;
    Ok(Surfaces {
        y2_full: full2,
        y2_reduced,
        removed,
        y1_full: full1,
    })
}
