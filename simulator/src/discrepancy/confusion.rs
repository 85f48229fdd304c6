//! The confusion matrix: synthetic data for every effect and for none, at
//! several strengths and seeds, diagnosed with only the file and the
//! baseline model.

use serde::Serialize;

use super::diagnose::{diagnose, Options, GAP_FLOORS};
use super::model::Model;
use super::synth::{generate, to_csv, CurveColumns, SynthSpec};
use super::DiscrepancyError;
use crate::effects::EffectKind;
use crate::measured::MeasuredSet;

/// One case.
#[derive(Debug, Clone, Serialize)]
pub struct Case {
    /// Hidden effect (`none`).
    pub truth: String,
    /// Strength (magnitude at the wettest moisture).
    pub strength: f64,
    /// Scatter seed.
    pub seed: u64,
    /// The answer.
    pub answer: String,
    /// Tied candidates when undetermined.
    pub tied: Vec<String>,
    /// Gap before (mean relative error of max load).
    pub gap_before: f64,
    /// Gap after.
    pub gap_after: f64,
    /// Noise floor of the gap before (`Gap::noise_floor`; NaN without
    /// replicates).
    pub gap_noise_floor: f64,
    /// Whether the structure tests found the residuals structured.
    pub structured: bool,
    /// Every candidate's evidence (2 ln scale), best first.
    pub evidences: Vec<(String, f64)>,
    /// The response where the disagreement was most structured.
    pub region: String,
    /// Its gap before (mean relative error of the moisture means).
    pub region_gap_before: f64,
    /// Its gap after.
    pub region_gap_after: f64,
    /// Its systematic (noise-corrected) gap before.
    pub region_systematic_before: f64,
    /// Its systematic gap after.
    pub region_systematic_after: f64,
}

/// The matrix and its summary.
#[derive(Debug, Clone, Serialize)]
pub struct Confusion {
    /// Every case.
    pub cases: Vec<Case>,
    /// Fraction of effect cases named right.
    pub right_effect: f64,
    /// Fraction of no-effect cases answered `none`.
    pub right_none: f64,
    /// Fraction of named-effect answers whose max-load gap shrank by >= 50 %.
    pub gap_halved: f64,
    /// Named-effect answers whose max-load gap before is at least
    /// `diagnose::GAP_FLOORS` noise floors (a gap the data can show closing).
    pub named_above_floor: usize,
    /// Fraction of those whose max-load gap shrank by >= 50 %.
    pub gap_halved_above_floor: f64,
    /// Fraction of named-effect answers whose gap in the region of the
    /// disagreement shrank by >= 50 %.
    pub region_gap_halved: f64,
    /// Fraction of named-effect answers whose systematic (noise-corrected)
    /// gap in the region of the disagreement shrank by >= 50 %.
    pub region_systematic_halved: f64,
    /// Fraction of effect cases answered with a wrong library name.
    pub wrong_name: f64,
    /// Fraction of named-effect answers whose residuals the structure tests
    /// did not call structured (the two decisions disagree).
    pub named_unstructured: f64,
    /// Wall time (s).
    pub wall_time_s: f64,
}

/// Runs the matrix over `effects` x `strengths` x `seeds` plus `none` x
/// `seeds`; with `curves`, the files carry the curve features (what
/// `diagnose` computes from `synth --curves` curve files).
pub fn run(
    model: &Model,
    effects: &[EffectKind],
    strengths: &[f64],
    seeds: &[u64],
    replicates: usize,
    curves: bool,
    opt: &Options,
) -> Result<Confusion, DiscrepancyError> {
    let start = std::time::Instant::now();
    let mut jobs: Vec<(Option<EffectKind>, f64, u64)> = Vec::new();
    for &s in seeds {
        jobs.push((None, 0.0, s));
    }
    for &e in effects {
        for &st in strengths {
            for &s in seeds {
                jobs.push((Some(e), st, s));
            }
        }
    }
    let one = |&(effect, strength, seed): &(Option<EffectKind>, f64, u64)| -> Result<Case, DiscrepancyError> {
        let spec = SynthSpec {
            effect,
            strength,
            seed,
            replicates,
        };
        let (rows, _) = generate(model, &spec)?;
        // through the file format, as a user would
        let cols = if curves {
            CurveColumns::Features
        } else {
            CurveColumns::None
        };
        let data = MeasuredSet::parse(&to_csv(&rows, &cols), std::path::Path::new("synth"))?;
        let d = diagnose(&data, model, &Options { seed: seed ^ 0xd1a9, ..opt.clone() });
        let region_sys = |g: &super::diagnose::Gap| {
            g.systematic_per_region
                .iter()
                .find(|(r, _)| *r == d.disagreement.response)
                .map(|x| x.1)
                .unwrap_or(f64::NAN)
        };
        let region_gap = |g: &super::diagnose::Gap| {
            g.per_region
                .iter()
                .find(|(r, _)| *r == d.disagreement.response)
                .map(|x| x.1)
                .unwrap_or(f64::NAN)
        };
        Ok(Case {
            truth: effect.map(|e| e.name().to_string()).unwrap_or_else(|| "none".into()),
            strength,
            seed,
            answer: d.effect.clone(),
            tied: d.tied.clone(),
            gap_before: d.gap_before.mean_relative_error,
            gap_after: d.gap_after.mean_relative_error,
            gap_noise_floor: d.gap_before.noise_floor.unwrap_or(f64::NAN),
            region_gap_before: region_gap(&d.gap_before),
            region_gap_after: region_gap(&d.gap_after),
            region_systematic_before: region_sys(&d.gap_before),
            region_systematic_after: region_sys(&d.gap_after),
            region: d.disagreement.response.clone(),
            structured: d.disagreement.structured,
            evidences: d
                .candidates
                .iter()
                .map(|c| (c.effect.clone(), c.evidence))
                .collect(),
        })
    };
    #[cfg(feature = "parallel")]
    let cases: Vec<Result<Case, DiscrepancyError>> = {
        use rayon::prelude::*;
        jobs.par_iter().map(one).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let cases: Vec<Result<Case, DiscrepancyError>> = jobs.iter().map(one).collect();
    let cases = cases.into_iter().collect::<Result<Vec<_>, _>>()?;
    let frac = |num: usize, den: usize| {
        if den == 0 {
            f64::NAN
        } else {
            num as f64 / den as f64
        }
    };
    let eff: Vec<&Case> = cases.iter().filter(|c| c.truth != "none").collect();
    let non: Vec<&Case> = cases.iter().filter(|c| c.truth == "none").collect();
    let named: Vec<&Case> = cases
        .iter()
        .filter(|c| EffectKind::parse(&c.answer).is_ok())
        .collect();
    let above: Vec<&&Case> = named
        .iter()
        .filter(|c| c.gap_before >= GAP_FLOORS * c.gap_noise_floor)
        .collect();
    Ok(Confusion {
        named_above_floor: above.len(),
        gap_halved_above_floor: frac(
            above
                .iter()
                .filter(|c| c.gap_after <= 0.5 * c.gap_before)
                .count(),
            above.len(),
        ),
        right_effect: frac(
            eff.iter().filter(|c| c.answer == c.truth).count(),
            eff.len(),
        ),
        right_none: frac(non.iter().filter(|c| c.answer == "none").count(), non.len()),
        gap_halved: frac(
            named
                .iter()
                .filter(|c| c.gap_after <= 0.5 * c.gap_before)
                .count(),
            named.len(),
        ),
        region_gap_halved: frac(
            named
                .iter()
                .filter(|c| c.region_gap_after <= 0.5 * c.region_gap_before)
                .count(),
            named.len(),
        ),
        region_systematic_halved: frac(
            named
                .iter()
                .filter(|c| c.region_systematic_after <= 0.5 * c.region_systematic_before)
                .count(),
            named.len(),
        ),
        wrong_name: frac(
            eff.iter()
                .filter(|c| c.answer != c.truth && EffectKind::parse(&c.answer).is_ok())
                .count(),
            eff.len(),
        ),
        named_unstructured: frac(named.iter().filter(|c| !c.structured).count(), named.len()),
        wall_time_s: start.elapsed().as_secs_f64(),
        cases,
    })
}

impl Confusion {
    /// The console report: the matrix ([`Confusion::table`]) and the
    /// detection power ([`Confusion::power_table`]).
    pub fn text(&self) -> String {
        format!(
            "{}detection power (fraction of cases naming the hidden effect):\n{}",
            self.table(),
            self.power_table()
        )
    }

    /// The matrix as text: rows truth, columns answer.
    pub fn table(&self) -> String {
        let mut answers: Vec<String> = vec!["none".into()];
        answers.extend(EffectKind::ALL.iter().map(|e| e.name().to_string()));
        answers.push("undetermined".into());
        answers.push("unexplained".into());
        let mut truths: Vec<String> = vec!["none".into()];
        for c in &self.cases {
            if !truths.contains(&c.truth) {
                truths.push(c.truth.clone());
            }
        }
        let short = |s: &str| s.chars().take(12).collect::<String>();
        let mut s = format!("{:>15} |", "truth \\ answer");
        for a in &answers {
            s.push_str(&format!(" {:>12}", short(a)));
        }
        s.push('\n');
        for t in &truths {
            s.push_str(&format!("{:>15} |", short(t)));
            for a in &answers {
                let n = self
                    .cases
                    .iter()
                    .filter(|c| &c.truth == t && &c.answer == a)
                    .count();
                s.push_str(&format!(" {n:>12}"));
            }
            s.push('\n');
        }
        s.push_str(&format!(
            "right effect {:.1} %, wrong effect named {:.1} %, none on no-effect data {:.1} %, when named: max-load gap halved {:.1} % ({:.1} % of the {} whose gap before is >= {GAP_FLOORS} noise floors), gap in the disagreeing region halved {:.1} %, its systematic (noise-corrected) gap halved {:.1} %, named with residuals the structure tests call unstructured {:.1} % ({} cases, {:.2} s)\n",
            100.0 * self.right_effect,
            100.0 * self.wrong_name,
            100.0 * self.right_none,
            100.0 * self.gap_halved,
            100.0 * self.gap_halved_above_floor,
            self.named_above_floor,
            100.0 * self.region_gap_halved,
            100.0 * self.region_systematic_halved,
            100.0 * self.named_unstructured,
            self.cases.len(),
            self.wall_time_s
        ));
        s
    }

    /// Detection power: per effect and strength, the fraction of cases in
    /// which the effect was named (and, for `none`, answered `none`).
    pub fn power_table(&self) -> String {
        let mut strengths: Vec<f64> = self
            .cases
            .iter()
            .filter(|c| c.truth != "none")
            .map(|c| c.strength)
            .collect();
        strengths.sort_by(|a, b| a.total_cmp(b));
        strengths.dedup();
        let mut s = format!("{:>15} |", "named \\ strength");
        for st in &strengths {
            s.push_str(&format!(" {st:>6}"));
        }
        s.push('\n');
        let mut truths: Vec<String> = Vec::new();
        for c in &self.cases {
            if c.truth != "none" && !truths.contains(&c.truth) {
                truths.push(c.truth.clone());
            }
        }
        for t in &truths {
            s.push_str(&format!("{t:>15} |"));
            for st in &strengths {
                let cell: Vec<&Case> = self
                    .cases
                    .iter()
                    .filter(|c| &c.truth == t && c.strength == *st)
                    .collect();
                let right = cell.iter().filter(|c| &c.answer == t).count();
                if cell.is_empty() {
                    s.push_str(&format!(" {:>6}", "-"));
                } else {
                    s.push_str(&format!(
                        " {:>5.0}%",
                        100.0 * right as f64 / cell.len() as f64
                    ));
                }
            }
            s.push('\n');
        }
        s
    }
}
