//! The gap between model and data, before and after, and its noise floor.

use super::law::Obs;
use super::types::{Gap, GAP_FLOORS};
use crate::discrepancy::sensitivity::{Response, NR};

/// The gap of the model whose log prediction of response `k` is the
/// baseline's plus `adj(obs, k)` (see [`Gap`]).
pub(super) fn gap(obs: &[Obs], groups: &[f64], adj: &dyn Fn(&Obs, usize) -> f64) -> Gap {
    let mut g = Gap::default();
    // per group and response: (sum of y/p, count)
    let mut ratio = vec![[(0.0, 0usize); NR]; groups.len()];
    let mut ratio2 = vec![[0.0; NR]; groups.len()];
    let (mut se, mut abs_sum, mut n0) = (0.0, 0.0, 0usize);
    for o in obs {
        for k in 0..NR {
            if let Some((_, pred, y)) = o.r[k] {
                let p = pred * adj(o, k).exp();
                ratio[o.group][k].0 += y / p;
                ratio[o.group][k].1 += 1;
                ratio2[o.group][k] += (y / p).powi(2);
                if k == 0 {
                    se += (y - p).powi(2);
                    abs_sum += (y / p - 1.0).abs();
                    n0 += 1;
                }
            }
        }
    }
    // per moisture with at least two samples: the mean m of y / Y and the
    // variance of that mean, s^2 / n
    let moments = |k: usize| -> Vec<(f64, f64)> {
        ratio
            .iter()
            .zip(&ratio2)
            .filter(|(r, _)| r[k].1 > 1)
            .map(|(r, r2)| {
                let n = r[k].1 as f64;
                let m = r[k].0 / n;
                (m, ((r2[k] - n * m * m) / (n - 1.0)).max(0.0) / n)
            })
            .collect()
    };
    let mean = |e: Vec<f64>| (!e.is_empty()).then(|| e.iter().sum::<f64>() / e.len() as f64);
    let systematic = |k: usize| -> Option<f64> {
        mean(
            moments(k)
                .into_iter()
                .map(|(m, v)| (m - 1.0).powi(2) - v)
                .collect(),
        )
        .map(|e| e.max(0.0).sqrt())
    };
    let mean_err = |k: usize| -> Option<f64> {
        mean(
            ratio
                .iter()
                .filter(|r| r[k].1 > 0)
                .map(|r| (r[k].0 / r[k].1 as f64 - 1.0).abs())
                .collect(),
        )
    };
    g.mean_relative_error = mean_err(0).unwrap_or(f64::NAN);
    g.noise_floor = mean(
        moments(0)
            .into_iter()
            .map(|(_, v)| (2.0 / std::f64::consts::PI * v).sqrt())
            .collect(),
    );
    g.per_sample_mean_relative_error = abs_sum / n0.max(1) as f64;
    g.rmse_n = (se / n0.max(1) as f64).sqrt();
    for r in Response::ALL {
        if let Some(e) = mean_err(r.index()) {
            g.per_region.push((r.column().to_string(), e));
        }
        if let Some(e) = systematic(r.index()) {
            g.systematic_per_region.push((r.column().to_string(), e));
        }
    }
    for (gi, r) in ratio.iter().enumerate() {
        if r[0].1 > 0 {
            g.per_moisture
                .push((groups[gi], (r[0].0 / r[0].1 as f64 - 1.0).abs()));
        }
    }
    g
}

/// Whether the model with gap `after` leaves the max-load gap larger than
/// the one with gap `before`: compared on the systematic (noise-corrected)
/// max-load gap where both have one, since the raw gap keeps the noise
/// floor of the moisture means, which no model removes, and two models at
/// that floor differ only by noise; on the raw gap otherwise.
pub(super) fn worse(before: &Gap, after: &Gap) -> bool {
    let col = Response::MaxLoad.column();
    let sys = |g: &Gap| {
        g.systematic_per_region
            .iter()
            .find(|(c, _)| c == col)
            .map(|(_, v)| *v)
    };
    match (sys(before), sys(after)) {
        (Some(b), Some(a)) => a > b,
        _ => after.mean_relative_error > before.mean_relative_error,
    }
}

/// The note of a named effect whose max-load gap before is under
/// [`GAP_FLOORS`] noise floors: the data show no max-load gap to close;
/// it names the response whose systematic gap fell most.
pub(super) fn note(named: bool, before: &Gap, after: &Gap) -> Option<String> {
    let floor = before.noise_floor.filter(|_| named)?;
    (before.mean_relative_error < GAP_FLOORS * floor).then_some(())?;
    let region = before
        .systematic_per_region
        .iter()
        .zip(&after.systematic_per_region)
        .max_by(|a, b| (a.0 .1 - a.1 .1).total_cmp(&(b.0 .1 - b.1 .1)));
    let closed = match region {
        Some(((r, b), (_, a))) if b > a => format!(
            "; the largest reduction is in `{r}`, systematic (noise-corrected) gap {:.2} % -> {:.2} %",
            100.0 * b,
            100.0 * a
        ),
        _ => String::new(),
    };
    Some(format!(
        "the max-load gap before ({:.2} %) is under {GAP_FLOORS} times the noise floor of the \
         moisture means ({:.2} %): the data show no max-load gap to close, so its halving \
         is not evidence either way{closed}",
        100.0 * before.mean_relative_error,
        100.0 * floor
    ))
}
