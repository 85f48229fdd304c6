//! Stage 5, parameters per moisture: the regenerated coefficient set (the
//! moisture line and the Box-Behnken surfaces, on the `paper` set's
//! template) and, at each measured moisture's mean load, the parameters
//! A, B, D, E the predictor's inverse rule gives (minimum coded distance
//! from the box centre along a path on which Y2 is strictly monotone).
//!
//! Fallbacks, in order, when the predictor refuses the full quadratic from
//! the centre: the full quadratic from the nearest anchor of the grid
//! `{-0.5, 0, 0.5}^4` from which it is accepted ([`find_anchor`]); the
//! reduced model from the centre; the fit engine's target solver on the
//! full quadratic ([`solve_clamped`]), and the set is then flagged as
//! refused. A target outside the surface's reach is clamped to it (the
//! predictor's reachable range, or by bisection toward the centre's
//! prediction) and flagged.

use std::path::Path;

use fertibond_predictor::{
    CodedQuadratic, CoefficientSet, ModelUncertainty, ParameterKnot, ReferencePredictor,
};

use super::box_behnken::BoxBehnken;
use super::context::Ctx;
use super::error::{fit_err, RegenError};
use super::export::write_model_tables;
use super::moisture::MoistureModel;
use super::sources::Sources;
use crate::export;
use crate::fit::{self, FitError, FittedModel};
use crate::measured::MoistureLevel;

/// The parameters solved at one measured moisture.
pub(crate) struct Knot {
    /// Moisture (%).
    pub moisture_pct: f64,
    /// The load given to the inverse rule (N), after clamping.
    pub target_n: f64,
    /// Whether the measured mean had to be clamped into reach.
    pub clamped: bool,
    /// A, B, D, E.
    pub params: [f64; 4],
}

/// The inverse stage's outcome.
pub(crate) struct Inverse {
    /// The regenerated coefficient set, its table holding the knots.
    pub set: CoefficientSet,
    /// The predictor compiled from it, unless it refused the surfaces.
    pub pred: Option<ReferencePredictor>,
    /// One knot per measured moisture, in the levels' order.
    pub knots: Vec<Knot>,
    /// How the knots were solved (for the report).
    pub rule: String,
    /// Why the predictor refused the set, if it did.
    pub refusal: Option<String>,
}

/// A coefficient set compiled by the predictor, or the reasons it was not.
struct Compiled {
    set: CoefficientSet,
    pred: Option<ReferencePredictor>,
    rule: String,
    refusal: Option<String>,
}

/// `m` as the predictor's coded quadratic.
fn to_q(m: &FittedModel, what: &str) -> Result<CodedQuadratic, RegenError> {
    m.to_coded_quadratic().map_err(fit_err(what))
}

/// What the predictor's prediction interval of `m` needs.
fn to_u(m: &FittedModel, what: &str) -> Result<ModelUncertainty, RegenError> {
    m.to_model_uncertainty().map_err(fit_err(what))
}

/// Writes `DIR/model/`'s tables, builds and compiles the regenerated set
/// and solves the parameters per moisture (stage `inverse`).
pub(crate) fn run(
    ctx: &mut Ctx,
    sources: &Sources,
    model_dir: &Path,
    bbd: &BoxBehnken,
    moisture: &MoistureModel,
) -> Result<Inverse, RegenError> {
    ctx.timed("inverse", |ctx| {
        write_model_tables(model_dir, &bbd.recs, &sources.measured)?;
        let set = coefficient_set(&ctx.opts.data_dir, sources, bbd, moisture)?;
        let Compiled {
            mut set,
            pred,
            rule,
            refusal,
        } = compile(set, bbd)?;
        ctx.say(&format!("inverse: {rule}"));
        let knots = solve_knots(&sources.moisture_levels, pred.as_ref(), &set, &bbd.y2_full)?;
        let mut table = heapless::Vec::new();
        for k in &knots {
            let _ = table.push(ParameterKnot {
                moisture_pct: k.moisture_pct,
                params: k.params,
            });
        }
        set.table = table;
        let pred = match pred {
            Some(_) => {
                Some(
                    ReferencePredictor::new(&set).map_err(|source| RegenError::Predictor {
                        what: "compiling with the regenerated knots".into(),
                        source,
                    })?,
                )
            }
            None => None,
        };
        Ok(Inverse {
            set,
            pred,
            knots,
            rule,
            refusal,
        })
    })
}

/// The regenerated set: the `paper` set's template with the moisture line,
/// the Box-Behnken surfaces, the measured moisture range, C and the pellet
/// material of this regeneration, and no knots yet (the template's lie in
/// the paper's box, not ours).
fn coefficient_set(
    data_dir: &Path,
    sources: &Sources,
    bbd: &BoxBehnken,
    moisture: &MoistureModel,
) -> Result<CoefficientSet, RegenError> {
    let mut set = export::paper_set(data_dir)?;
    set.name = fertibond_predictor::FactorName::new();
    let _ = set.name.push_str("regenerated");
    set.moisture_load = to_q(&moisture.model, "the moisture model")?;
    set.max_load = to_q(&bbd.y2_full, "the Box-Behnken quadratic of Y2")?;
    set.uncertainty.moisture_load = to_u(&moisture.model, "the moisture model")?;
    set.uncertainty.max_load = to_u(&bbd.y2_full, "the Box-Behnken quadratic of Y2")?;
    set.displacement = to_q(&bbd.y1_full, "the Box-Behnken quadratic of Y1")?;
    let (m_lo, m_hi) = sources
        .moisture_levels
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), l| {
            (a.min(l.moisture_content_pct), b.max(l.moisture_content_pct))
        });
    set.moisture_range_pct = fertibond_predictor::Range {
        min: m_lo,
        max: m_hi,
    };
    set.fixed_c_pa = bbd.summary.c_pa;
    set.table = heapless::Vec::new();
    let pellet = &sources.material.pellet;
    set.pellet.density_kg_per_m3 = pellet.density_kg_per_m3;
    set.pellet.youngs_modulus_pa = pellet.youngs_modulus_pa;
    set.pellet.poisson_ratio = pellet.poisson_ratio;
    Ok(set)
}

/// Compiles `set` with the predictor; the inverse rule needs Y2 strictly
/// monotone along its path, so on a refusal tries the other anchors, then
/// the reduced model, and otherwise leaves the knots to the fit engine's
/// target solver and says so.
fn compile(set: CoefficientSet, bbd: &BoxBehnken) -> Result<Compiled, RegenError> {
    let e_full = match ReferencePredictor::new(&set) {
        Ok(p) => {
            return Ok(Compiled {
                set,
                pred: Some(p),
                rule: "predictor minimum-distance rule on the full quadratic".to_string(),
                refusal: None,
            })
        }
        Err(e) => e,
    };
    let mut s2 = set.clone();
    s2.max_load = to_q(&bbd.y2_reduced, "the reduced Box-Behnken model of Y2")?;
    s2.uncertainty.max_load = to_u(&bbd.y2_reduced, "the reduced Box-Behnken model of Y2")?;
    let anchored = find_anchor(&set);
    Ok(match (anchored, ReferencePredictor::new(&s2)) {
        (Some((anchor, s3, p)), _) => Compiled {
            set: s3,
            pred: Some(p),
            rule: format!(
                "predictor minimum-distance rule on the full quadratic from anchor {anchor:?} (coded; the nearest grid anchor whose path is monotone: from the centre it was refused: {e_full})"
            ),
            refusal: None,
        },
        (None, Ok(p)) => Compiled {
            set: s2,
            pred: Some(p),
            rule: format!(
                "predictor minimum-distance rule on the reduced model (the full quadratic was refused from every anchor: {e_full})"
            ),
            refusal: None,
        },
        (None, Err(e_red)) => Compiled {
            set,
            pred: None,
            rule: "fit engine target solver on the full quadratic (minimum coded distance from the centre)".into(),
            refusal: Some(format!("full quadratic: {e_full}; reduced model: {e_red}")),
        },
    })
}

/// The parameters at each level's mean load: by the predictor's inverse
/// rule when it compiled the set, else by [`solve_clamped`] on `full2`.
fn solve_knots(
    levels: &[MoistureLevel],
    pred: Option<&ReferencePredictor>,
    set: &CoefficientSet,
    full2: &FittedModel,
) -> Result<Vec<Knot>, RegenError> {
    let mut knots = Vec::new();
    for l in levels {
        let t = l.mean_load_n;
        let mut p = [0.0; 4];
        let tc = match pred {
            Some(pred) => {
                let (reach_lo, reach_hi) = pred.reachable_load_n();
                let tc = t.clamp(reach_lo, reach_hi);
                let x = pred
                    .parameters_for_load(tc)
                    .map_err(|source| RegenError::Predictor {
                        what: format!("inverse rule at {} %", l.moisture_content_pct),
                        source,
                    })?;
                for (q, f) in set.max_load.factors().iter().enumerate().take(4) {
                    p[q] = f.coding.decode(x[q]);
                }
                tc
            }
            None => {
                let sol = solve_clamped(full2, t).map_err(fit_err("the target solver"))?;
                for (q, v) in sol.actual.iter().enumerate().take(4) {
                    p[q] = *v;
                }
                sol.predicted
            }
        };
        knots.push(Knot {
            moisture_pct: l.moisture_content_pct,
            target_n: tc,
            clamped: (tc - t).abs() > 1e-6 * t.abs().max(1.0),
            params: p,
        });
    }
    Ok(knots)
}

/// The target solver, with an unreachable target moved toward the centre's
/// prediction (bisection, 40 halvings) to the nearest reachable load.
fn solve_clamped(model: &FittedModel, target: f64) -> Result<fit::TargetSolution, FitError> {
    let opts = fit::TargetOptions::default();
    match fit::solve_target(model, target, &opts) {
        Ok(s) => Ok(s),
        Err(e) => {
            let centre = model.predict_coded(&vec![0.0; model.factors.len()]);
            let (mut ok, mut bad) = (centre, target);
            let mut best = fit::solve_target(model, ok, &opts).map_err(|_| e)?;
            for _ in 0..40 {
                let mid = 0.5 * (ok + bad);
                match fit::solve_target(model, mid, &opts) {
                    Ok(s) => {
                        ok = mid;
                        best = s;
                    }
                    Err(_) => bad = mid,
                }
            }
            Ok(best)
        }
    }
}

/// Anchor grid for the inverse rule: every coded point of
/// `{-0.5, 0, 0.5}^4`, nearest the centre first (ties in lexicographic
/// order). The first anchor from which the predictor accepts the set wins.
fn find_anchor(set: &CoefficientSet) -> Option<([f64; 4], CoefficientSet, ReferencePredictor)> {
    let levels = [-0.5, 0.0, 0.5];
    let mut anchors = Vec::new();
    for a in levels {
        for b in levels {
            for d in levels {
                for e in levels {
                    anchors.push([a, b, d, e]);
                }
            }
        }
    }
    anchors.sort_by(|x, y| {
        let n = |v: &[f64; 4]| v.iter().map(|c| c * c).sum::<f64>();
        n(x).total_cmp(&n(y))
    });
    anchors.into_iter().find_map(|anchor| {
        let mut s = set.clone();
        s.inverse.anchor_coded = anchor;
        ReferencePredictor::new(&s).ok().map(|p| (anchor, s, p))
    })
}
