//! Stage 1, Plackett-Burman screening: the 12-run design over A..E at
//! Table 3's levels (actual value `x = m + c h`, `m` and `h` the centre and
//! half range of the factor's levels, `c = ±1` coded), the first-order fits
//! `Y = b0 + Σ b_i c_i` of Y2 and Y1, and the factors with `p < alpha` for
//! Y2.

use std::path::Path;

use fertibond_predictor::Term;

use super::context::{fit_runs, require_ok, rows, Ctx, Response, RunBuilder, StageSettings};
use super::error::{design_err, RegenError};
use super::levels::{read_levels, FactorLevels};
use super::options::Resolution;
use super::result::{PbSummary, ScreeningFactor, FACTORS};
use super::sources::load_material;
use crate::campaign::{self, RunSpec};
use crate::doe;
use crate::fit::{FitReport, FittedModel, ModelKind};

/// The screening's outcome.
pub(crate) struct Screening {
    /// The summary for the report.
    pub summary: PbSummary,
    /// The first-order model of Y2 (sets the ascent's direction).
    pub y2_model: FittedModel,
}

/// The 12 screening runs `pb-01` .. `pb-12` on the design pellet.
fn specs(b: &RunBuilder, levels: &FactorLevels, seed: u64) -> Result<Vec<RunSpec>, RegenError> {
    let (lo, hi) = (&levels.lo, &levels.hi);
    let pb = doe::plackett_burman(12, 5).map_err(design_err("screening"))?;
    Ok((0..pb.runs())
        .map(|r| {
            let x = pb.coded_run(r);
            let mut f = [0.0; 5];
            for k in 0..5 {
                f[k] = 0.5 * (lo[k] + hi[k]) + x[k] * 0.5 * (hi[k] - lo[k]);
            }
            b.spec(format!("pb-{:02}", r + 1), &f, Some(x), seed)
        })
        .collect())
}

/// Runs the screening campaign (at least 7 runs must succeed) and fits it.
pub(crate) fn run(ctx: &mut Ctx, levels: &FactorLevels) -> Result<Screening, RegenError> {
    let specs = specs(&ctx.b, levels, ctx.opts.seed)?;
    let recs = ctx.stage("screening", specs)?;
    require_ok("screening", &recs, 7)?;
    let all = [0, 1, 2, 3, 4];
    let (y2, y1) = ctx.timed("screening-fit", |_| {
        let (_, _, m2) = fit_runs(
            "the screening model of Y2",
            &FACTORS,
            &all,
            &recs,
            Response::Y2,
            ModelKind::Linear,
        )?;
        let (_, _, m1) = fit_runs(
            "the screening model of Y1",
            &FACTORS,
            &all,
            &recs,
            Response::Y1,
            ModelKind::Linear,
        )?;
        Ok((m2, m1))
    })?;
    let alpha = ctx.opts.alpha;
    let summary = PbSummary {
        factors: (0..5).map(|i| factor(&y2, &y1, i, alpha)).collect(),
        alpha,
        y2: FitReport::new(&y2, &[]),
        y1: FitReport::new(&y1, &[]),
        runs: rows(&recs),
    };
    Ok(Screening {
        summary,
        y2_model: y2,
    })
}

/// Factor `i`'s coefficients and p values in the two first-order models.
fn factor(y2: &FittedModel, y1: &FittedModel, i: usize, alpha: f64) -> ScreeningFactor {
    let pval = |m: &FittedModel| {
        m.coefficients
            .iter()
            .find(|c| c.term == Term::Linear(i as u8))
            .and_then(|c| c.p)
    };
    ScreeningFactor {
        name: FACTORS[i].into(),
        y2_coefficient: y2.coded(Term::Linear(i as u8)),
        y2_p: pval(y2),
        y1_coefficient: y1.coded(Term::Linear(i as u8)),
        y1_p: pval(y1),
        significant: pval(y2).is_some_and(|p| p < alpha),
    }
}

/// Plans the screening stage of a regeneration into `dir` (what
/// `fertibond campaign plan` does): the same specs and settings hash as the
/// `screening` campaign of `regenerate` with the same options.
pub fn plan_screening(
    dir: &Path,
    data_dir: &Path,
    material: Option<&Path>,
    res: &Resolution,
    seed: u64,
    force: bool,
) -> Result<campaign::Campaign, RegenError> {
    let (material, name) = load_material(data_dir, material)?;
    let choice = material.choice(Path::new(&name))?;
    let levels = read_levels(data_dir)?;
    let b = RunBuilder {
        res: res.clone(),
        material,
        choice,
    };
    let specs = specs(&b, &levels, seed)?;
    let settings = StageSettings {
        stage: "screening",
        resolution: res,
        seed,
        material: &b.material,
    };
    Ok(campaign::plan_with(
        dir,
        "screening",
        &settings,
        &specs,
        force,
    )?)
}
