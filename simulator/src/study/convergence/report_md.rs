//! `report.md`: a study's tables in words (the base settings, one row per
//! halving with its interval and verdict, the packings a verdict would
//! need, the single-packing criterion, and the paired changes per packing).

use std::fmt::Write as _;

use super::analysis::{StudyResult, Verdict, CONFIDENCE};
use super::config::StudyConfig;

impl StudyResult {
    /// `report.md`: the tables in words.
    pub fn report_md(&self, study: &StudyConfig) -> String {
        let mut s = String::new();
        self.md_header(&mut s, study);
        self.md_halvings(&mut s);
        self.md_packings_for_met(&mut s);
        self.md_single_packing(&mut s);
        self.md_per_packing(&mut s, study);
        self.md_failed_and_totals(&mut s);
        s
    }

    fn md_header(&self, s: &mut String, study: &StudyConfig) {
        let b = &study.base;
        let _ = writeln!(
            s,
            "# Convergence study (paired, {} packings)\n",
            study.seeds.len()
        );
        let _ = writeln!(
            s,
            "Base: time step {} of the critical time{}, plate speed {} mm/s, max travel {} mm. \
             Seeds: {:?}. Paired change `d = Y(halved) / Y(before) - 1` per packing; \
             {:.0} % Student-t interval over packings. Verdict on Y2: met when the whole \
             interval lies within +-threshold, not met when the whole interval lies \
             outside, undecided otherwise.\n",
            b.time.timestep_fraction,
            b.time
                .timestep_s
                .map_or(String::new(), |v| format!(" (fixed step {v:e} s)")),
            b.loading.plate_speed_mm_per_s,
            b.loading.max_travel_mm,
            study.seeds,
            100.0 * CONFIDENCE
        );
    }

    fn md_halvings(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "| halving | n | mean dY2 | sd | se | 95 % CI | threshold | verdict | max single |dY2| (seed) | mean dY1 (95 % CI) |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
        for h in &self.halvings {
            let e = &h.y2;
            let _ = writeln!(
                s,
                "| {} | {} | {:+.2} % | {:.2} % | {:.2} % | [{:+.2}, {:+.2}] % | +-{} % | **{}** | {:.2} % ({}) | {:+.2} % [{:+.2}, {:+.2}] |",
                h.label(),
                e.n,
                100.0 * e.mean,
                100.0 * e.sd,
                100.0 * e.se,
                100.0 * e.ci_low,
                100.0 * e.ci_high,
                100.0 * h.threshold,
                h.verdict.text(),
                100.0 * e.max_abs,
                e.max_abs_seed.map_or("-".into(), |v| v.to_string()),
                100.0 * h.y1.mean,
                100.0 * h.y1.ci_low,
                100.0 * h.y1.ci_high,
            );
        }
    }

    fn md_packings_for_met(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "\nPackings for a *met* verdict if the mean and sd stayed as observed \
             (`n = (1.96 sd / (threshold - |mean|))^2`):"
        );
        for h in &self.halvings {
            let need = if h.verdict == Verdict::Met {
                format!("met with the {} packings run", h.y2.n)
            } else {
                h.y2.packings_for_met(h.threshold).map_or(
                    "none suffices (the mean is not inside the threshold)".to_string(),
                    |n| format!("about {n:.0}"),
                )
            };
            let _ = writeln!(s, "- {}: {need}", h.label());
        }
    }

    fn md_single_packing(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "\nSingle-packing criterion (every |dY2| within the threshold):"
        );
        for h in &self.halvings {
            let _ = writeln!(
                s,
                "- {}: {} (largest {:.2} % on seed {}; {} of {} packings within +-{} %)",
                h.label(),
                if h.single_packing_met {
                    "met"
                } else {
                    "not met"
                },
                100.0 * h.y2.max_abs,
                h.y2.max_abs_seed.map_or("-".into(), |v| v.to_string()),
                h.packings_within(),
                h.y2.n,
                100.0 * h.threshold
            );
        }
        let spread = self.base_spread();
        let _ = writeln!(
            s,
            "\nBase Y2 over the packings (seed-to-seed spread, for scale): mean {:.2} N, sd {:.2} N ({:.2} %), n = {}.",
            spread.mean,
            spread.sd,
            100.0 * spread.sd / spread.mean,
            spread.n
        );
    }

    fn md_per_packing(&self, s: &mut String, study: &StudyConfig) {
        let _ = writeln!(s, "\n## Per packing: Y2 (N), Y1 (mm) and paired changes\n");
        let mut head = String::from("| seed | Y2 base | Y1 base |");
        let mut rule = String::from("|---|---|---|");
        for h in &self.halvings {
            let _ = write!(head, " dY2 {} | dY1 |", h.label());
            rule.push_str("---|---|");
        }
        let _ = writeln!(s, "{head}\n{rule}");
        let f = |v: Option<f64>, p: usize| v.map_or("-".to_string(), |v| format!("{v:.p$}"));
        for &seed in &study.seeds {
            let base = self
                .runs
                .iter()
                .find(|r| r.seed == seed && r.study == "base");
            let _ = write!(
                s,
                "| {seed} | {} | {} |",
                f(base.and_then(|r| r.y2_n), 2),
                f(base.and_then(|r| r.y1_mm), 4)
            );
            for h in &self.halvings {
                let change = |v: &[(u64, f64)]| v.iter().find(|c| c.0 == seed).map(|c| 100.0 * c.1);
                let (c2, c1) = (change(&h.y2_changes), change(&h.y1_changes));
                let _ = write!(s, " {} | {} |", f(c2, 2), f(c1, 2));
            }
            s.push('\n');
        }
    }

    fn md_failed_and_totals(&self, s: &mut String) {
        let failed = self.failed();
        if !failed.is_empty() {
            let _ = writeln!(s, "\n## Failed runs (left out of the pairs)\n");
            for r in failed {
                let _ = writeln!(
                    s,
                    "- seed {} {} level {}: {}",
                    r.seed,
                    r.study,
                    r.level,
                    r.error.as_deref().unwrap_or("?")
                );
            }
        }
        let _ = writeln!(
            s,
            "\n{} runs, {} whose Y2 is the load at the travel cap (no peak), {:.0} s of run time in all.",
            self.runs.len(),
            self.runs_not_a_peak(),
            self.cpu_seconds()
        );
    }
}
