//! Stage 4, the moisture model: `max_load = c0 + c1 M` by least squares on
//! every measured sample (the form of the paper's Eq. 12,
//! `Y = -2.9 M + 116.193`).

use fertibond_predictor::Term;

use super::context::Ctx;
use super::error::{fit_err, RegenError};
use crate::fit::{FitSettings, FittedModel, ModelKind, RunData};
use crate::measured::MeasuredSet;

/// The fitted moisture line.
pub(crate) struct MoistureModel {
    /// The first-order fit of the maximum load on the moisture.
    pub model: FittedModel,
    /// Its intercept c0 (N) and slope c1 (N per %).
    pub line: (f64, f64),
}

impl MoistureModel {
    /// The line's load at moisture `m` (%), N.
    pub fn load_n(&self, m: f64) -> f64 {
        self.line.0 + self.line.1 * m
    }
}

/// Fits the moisture line to `measured` (stage `moisture-model`).
pub(crate) fn run(ctx: &mut Ctx, measured: &MeasuredSet) -> Result<MoistureModel, RegenError> {
    ctx.timed("moisture-model", |_| {
        let data = RunData::from_rows(
            &["moisture"],
            "max_load",
            measured
                .samples
                .iter()
                .map(|s| vec![s.moisture_content_pct])
                .collect(),
            measured.samples.iter().map(|s| s.max_load_n).collect(),
        )
        .map_err(fit_err("the moisture model"))?;
        let model = FitSettings::new(ModelKind::Linear)
            .fit(&data)
            .map_err(fit_err("the moisture model"))?;
        let act = model.actual_coefficients();
        let c0 = act
            .iter()
            .find(|(t, _)| *t == Term::Intercept)
            .map_or(f64::NAN, |v| v.1);
        let c1 = act
            .iter()
            .find(|(t, _)| *t == Term::Linear(0))
            .map_or(f64::NAN, |v| v.1);
        Ok(MoistureModel {
            model,
            line: (c0, c1),
        })
    })
}
