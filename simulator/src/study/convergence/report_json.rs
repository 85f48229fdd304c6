//! `summary.json`: the ensembles and verdicts of a study, and its failed
//! runs.

use super::analysis::{Ensemble, StudyResult, CONFIDENCE};
use super::config::StudyConfig;

/// A fraction as a percentage, `null` when not finite.
fn pct(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(100.0 * v)
    } else {
        serde_json::Value::Null
    }
}

fn ensemble(e: &Ensemble) -> serde_json::Value {
    serde_json::json!({
        "n": e.n,
        "mean_pct": pct(e.mean),
        "sd_pct": pct(e.sd),
        "se_pct": pct(e.se),
        "t_quantile": if e.t_quantile.is_finite() { serde_json::json!(e.t_quantile) } else { serde_json::Value::Null },
        "ci95_pct": [pct(e.ci_low), pct(e.ci_high)],
        "max_abs_pct": pct(e.max_abs),
        "max_abs_seed": e.max_abs_seed,
    })
}

impl StudyResult {
    /// `summary.json`: the ensembles and verdicts (and the failed runs).
    pub fn summary_json(&self, study: &StudyConfig) -> serde_json::Value {
        let halvings: Vec<_> = self
            .halvings
            .iter()
            .map(|h| {
                serde_json::json!({
                    "factor": h.factor.name(),
                    "level": h.level,
                    "from": h.from,
                    "to": h.to,
                    "threshold_pct": 100.0 * h.threshold,
                    "verdict": h.verdict.text(),
                    "single_packing_met": h.single_packing_met,
                    "packings_for_met": h.y2.packings_for_met(h.threshold),
                    "packings_within_threshold": h.packings_within(),
                    "y2": ensemble(&h.y2),
                    "y1": ensemble(&h.y1),
                    "y2_changes_pct": h.y2_changes.iter().map(|c| serde_json::json!({"seed": c.0, "change_pct": 100.0 * c.1})).collect::<Vec<_>>(),
                    "y1_changes_pct": h.y1_changes.iter().map(|c| serde_json::json!({"seed": c.0, "change_pct": 100.0 * c.1})).collect::<Vec<_>>(),
                    "seeds_missing": h.seeds_missing,
                })
            })
            .collect();
        let failed: Vec<_> = self
            .failed()
            .iter()
            .map(|r| serde_json::json!({"seed": r.seed, "study": r.study, "level": r.level, "error": r.error}))
            .collect();
        let base = &study.base;
        serde_json::json!({
            "confidence": CONFIDENCE,
            "seeds": study.seeds,
            "base": {
                "timestep_fraction": base.time.timestep_fraction,
                "timestep_s": base.time.timestep_s,
                "plate_speed_mm_per_s": base.loading.plate_speed_mm_per_s,
                "max_travel_mm": base.loading.max_travel_mm,
            },
            "base_y2_n": {
                "n": self.base_spread().n,
                "mean": self.base_spread().mean,
                "sd": self.base_spread().sd,
            },
            "runs": self.runs.len(),
            "runs_not_a_peak": self.runs_not_a_peak(),
            "cpu_seconds": self.cpu_seconds(),
            "halvings": halvings,
            "failed_runs": failed,
        })
    }
}
