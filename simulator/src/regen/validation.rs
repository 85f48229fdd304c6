//! Stage 6, validation: each moisture's parameters simulated on
//! `replicates` pellets with packing seeds `seed + 1 ..= seed + n` (none of
//! them the calibration pellet).
//!
//! Per moisture, with `Ȳ_sim` and `s` the mean and standard deviation of the
//! `n` successful replicates: the relative error `|Ȳ_sim − Ȳ_meas| /
//! Ȳ_meas`, and the stated 95 % uncertainty of the simulated mean
//! `U = t_{0.975, n−1} · sqrt(s²/n + MSE_BBD)` (replicate scatter of the
//! mean plus the full quadratic's residual mean square), with the check
//! `|Ȳ_sim − Ȳ_meas| <= U`. The mean relative error is over the moistures
//! with a finite error.

use super::box_behnken::BoxBehnken;
use super::context::Ctx;
use super::error::RegenError;
use super::inverse::{Inverse, Knot};
use super::moisture::MoistureModel;
use super::result::ValidationRow;
use crate::campaign::{RunRecord, RunSpec};
use crate::measured::MoistureLevel;
use crate::stats;

/// The validation stage's outcome.
pub(crate) struct Validation {
    /// One row per moisture.
    pub rows: Vec<ValidationRow>,
    /// Mean relative error over the moistures (-).
    pub mean_relative_error: f64,
}

/// Simulates the replicates of every knot (campaign `validation`) and
/// compares them with the measured loads.
pub(crate) fn run(
    ctx: &mut Ctx,
    levels: &[MoistureLevel],
    bbd: &BoxBehnken,
    moisture: &MoistureModel,
    inverse: &Inverse,
) -> Result<Validation, RegenError> {
    let n_rep = ctx.opts.resolution.replicates;
    let c_pa = bbd.summary.c_pa;
    let mut specs = Vec::new();
    for (j, k) in inverse.knots.iter().enumerate() {
        let p = &k.params;
        for r in 1..=n_rep {
            let f = [p[0], p[1], c_pa, p[2], p[3]];
            specs.push(ctx.spec(
                format!("val-{:02}-r{r}", j + 1),
                &f,
                None,
                ctx.opts.seed + r as u64,
            ));
        }
    }
    let recs = ctx.stage("validation", specs)?;
    let rows: Vec<ValidationRow> = inverse
        .knots
        .iter()
        .enumerate()
        .map(|(j, k)| {
            let reps = &recs[j * n_rep..(j + 1) * n_rep];
            row(k, &levels[j], reps, bbd, moisture, inverse)
        })
        .collect();
    let errs: Vec<f64> = rows
        .iter()
        .map(|v| v.relative_error)
        .filter(|e| e.is_finite())
        .collect();
    let mean_relative_error = if errs.is_empty() {
        f64::NAN
    } else {
        errs.iter().sum::<f64>() / errs.len() as f64
    };
    Ok(Validation {
        rows,
        mean_relative_error,
    })
}

/// The validation row of knot `k` at measured level `lvl` from its
/// replicates `reps`.
fn row(
    k: &Knot,
    lvl: &MoistureLevel,
    reps: &[(RunSpec, RunRecord)],
    bbd: &BoxBehnken,
    moisture: &MoistureModel,
    inverse: &Inverse,
) -> ValidationRow {
    let mse = bbd.y2_full.stats.mse;
    let sims: Vec<Option<f64>> = reps.iter().map(|(_, r)| r.y2()).collect();
    let ok: Vec<f64> = sims.iter().flatten().copied().collect();
    let (mean, sd) = if ok.is_empty() {
        (f64::NAN, None)
    } else {
        stats::mean_sd(&ok)
    };
    let u = match (
        sd,
        stats::t_quantile(0.975, ok.len().saturating_sub(1) as f64),
    ) {
        (Some(sd), Some(t)) => Some(t * (sd * sd / ok.len() as f64 + mse).sqrt()),
        _ => None,
    };
    let coded: Vec<f64> = inverse
        .set
        .max_load
        .factors()
        .iter()
        .zip(&k.params)
        .map(|(f, v)| f.coding.code(*v))
        .collect();
    let mut xc = [0.0; 4];
    xc.copy_from_slice(&coded);
    ValidationRow {
        moisture_content_pct: k.moisture_pct,
        measured_n: lvl.mean_load_n,
        measured_sd_n: lvl.sd_load_n,
        line_n: moisture.load_n(k.moisture_pct),
        target_n: k.target_n,
        clamped: k.clamped,
        params: k.params,
        surface_n: match &inverse.pred {
            Some(p) => p.surface_load_n(&xc),
            None => bbd.y2_full.predict_coded(&coded),
        },
        simulated_n: sims,
        seeds: reps.iter().map(|(s, _)| s.config.pellet.seed).collect(),
        simulated_mean_n: mean,
        simulated_sd_n: sd,
        relative_error: (mean - lvl.mean_load_n).abs() / lvl.mean_load_n,
        stated_u95_n: u,
        within_u95: u.map(|u| (mean - lvl.mean_load_n).abs() <= u),
    }
}
