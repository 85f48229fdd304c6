//! The proof's cases, its confusion matrix and the figures its bars are
//! judged by.

use serde::Serialize;

use crate::effects::{EffectKind, MoistureLaw};

/// One diagnosed data set of the proof.
#[derive(Debug, Clone, Serialize)]
pub struct ProofCase {
    /// What it hides ([`super::Hidden::label`]).
    pub hidden: String,
    /// The right answer ([`super::Hidden::expected`]).
    pub expected: String,
    /// The law (`null` for a no-effect set).
    pub law: Option<String>,
    /// The strength.
    pub strength: f64,
    /// The noise level.
    pub noise: f64,
    /// The set's number in its cell.
    pub index: u64,
    /// The law's drawn location (%).
    pub location: Option<f64>,
    /// The set's offsets per response (fractions).
    pub offsets: Vec<f64>,
    /// The diagnosis's answer.
    pub answer: String,
    /// The named mapping.
    pub mapping: Option<String>,
    /// The tied effects.
    pub tied: Vec<String>,
    /// Why.
    pub reason: String,
    /// Every effect's evidence, best first.
    pub evidences: Vec<(String, f64)>,
    /// Every effect's share of the systematic structure, same order.
    pub shares: Vec<(String, f64)>,
    /// The max-load gap before, offsets fitted (fraction).
    pub gap_before: f64,
    /// After, the surrogate's estimate (the cached surface at the fitted law).
    pub gap_after: f64,
    /// The noise floor of the gap.
    pub gap_noise_floor: f64,
    /// The effect the augmented model carries, and its fitted law.
    pub carried: Option<(String, MoistureLaw)>,
    /// The max-load gap measured from the DEM reruns: before (the model's
    /// own runs) and after (its runs with the named effect at each
    /// measured moisture); only for named effects.
    pub rerun_gap: Option<(f64, f64)>,
}

impl ProofCase {
    /// Whether the answer names a library effect.
    pub fn named(&self) -> bool {
        EffectKind::parse(&self.answer).is_ok()
    }
}

/// The figures of the proof's bars.
#[derive(Debug, Clone, Serialize, Default)]
pub struct Summary {
    /// Library-effect cases.
    pub library: usize,
    /// ... named right.
    pub library_right: usize,
    /// ... named wrong (another library effect).
    pub library_wrong: usize,
    /// No-effect cases.
    pub none: usize,
    /// ... with no effect named.
    pub none_not_named: usize,
    /// ... answered `none`.
    pub none_answered_none: usize,
    /// Out-of-library cases.
    pub out_of_library: usize,
    /// ... with no library name given.
    pub ool_not_named: usize,
    /// Cases with an effect named.
    pub named: usize,
    /// ... with a DEM rerun.
    pub named_rerun: usize,
    /// ... whose rerun max-load gap shrank by half or more.
    pub rerun_halved: usize,
    /// ... whose surrogate max-load gap shrank by half or more.
    pub surrogate_halved: usize,
}

impl Summary {
    /// The summary of `cases`.
    pub fn of(cases: &[ProofCase]) -> Self {
        let mut s = Summary::default();
        for c in cases {
            match c.expected.as_str() {
                "none" => {
                    s.none += 1;
                    s.none_not_named += usize::from(!c.named());
                    s.none_answered_none += usize::from(c.answer == "none");
                }
                "out_of_library" => {
                    s.out_of_library += 1;
                    s.ool_not_named += usize::from(!c.named());
                }
                e => {
                    s.library += 1;
                    s.library_right += usize::from(c.answer == e);
                    s.library_wrong += usize::from(c.named() && c.answer != e);
                }
            }
            if c.named() {
                s.named += 1;
                s.surrogate_halved += usize::from(c.gap_after <= 0.5 * c.gap_before);
                if let Some((b, a)) = c.rerun_gap {
                    s.named_rerun += 1;
                    s.rerun_halved += usize::from(a <= 0.5 * b);
                }
            }
        }
        s
    }
}

fn pct(n: usize, d: usize) -> String {
    if d == 0 {
        "-".into()
    } else {
        format!("{:.1} % ({n}/{d})", 100.0 * n as f64 / d as f64)
    }
}

/// The answers of the matrix's columns.
fn answers() -> Vec<String> {
    let mut a = vec!["none".to_string()];
    a.extend(EffectKind::ALL.iter().map(|e| e.name().to_string()));
    a.push("undetermined".into());
    a.push("unexplained".into());
    a
}

/// The confusion matrix (rows: what is hidden; columns: the answer), the
/// bars' figures and the detection power per law and strength.
pub fn text(cases: &[ProofCase]) -> String {
    let answers = answers();
    let short = |s: &str| s.chars().take(11).collect::<String>();
    let mut rows: Vec<String> = Vec::new();
    for c in cases {
        if !rows.contains(&c.hidden) {
            rows.push(c.hidden.clone());
        }
    }
    let mut s = format!("{:>22} |", "hidden \\ answer");
    for a in &answers {
        s.push_str(&format!(" {:>11}", short(a)));
    }
    s.push('\n');
    for r in &rows {
        s.push_str(&format!("{r:>22} |"));
        for a in &answers {
            let n = cases
                .iter()
                .filter(|c| &c.hidden == r && &c.answer == a)
                .count();
            s.push_str(&format!(" {n:>11}"));
        }
        s.push('\n');
    }
    let m = Summary::of(cases);
    s.push_str(&format!(
        "library effects: right {}, wrong name {}\nno-effect sets: no effect named {} (answered none {})\nout-of-library effects: no library name {}\nnamed: max-load gap halved, from the DEM reruns {}, the surrogate's estimate {}\n",
        pct(m.library_right, m.library),
        pct(m.library_wrong, m.library),
        pct(m.none_not_named, m.none),
        pct(m.none_answered_none, m.none),
        pct(m.ool_not_named, m.out_of_library),
        pct(m.rerun_halved, m.named_rerun),
        pct(m.surrogate_halved, m.named),
    ));
    s.push_str(&power(cases));
    s
}

/// Right answers of the library cases per law and strength.
fn power(cases: &[ProofCase]) -> String {
    let lib: Vec<&ProofCase> = cases
        .iter()
        .filter(|c| c.expected != "none" && c.expected != "out_of_library")
        .collect();
    let mut laws: Vec<String> = lib.iter().filter_map(|c| c.law.clone()).collect();
    laws.sort();
    laws.dedup();
    let mut st: Vec<f64> = lib.iter().map(|c| c.strength).collect();
    st.sort_by(|a, b| a.total_cmp(b));
    st.dedup();
    let mut s = format!("{:>22} |", "right: law \\ strength");
    for x in &st {
        s.push_str(&format!(" {x:>14}"));
    }
    s.push('\n');
    for l in &laws {
        s.push_str(&format!("{l:>22} |"));
        for x in &st {
            let cell: Vec<&&ProofCase> = lib
                .iter()
                .filter(|c| c.law.as_deref() == Some(l.as_str()) && c.strength == *x)
                .collect();
            let right = cell.iter().filter(|c| c.answer == c.expected).count();
            s.push_str(&format!(" {:>14}", pct(right, cell.len())));
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(
        hidden: &str,
        expected: &str,
        answer: &str,
        gaps: (f64, f64),
        rerun: Option<(f64, f64)>,
    ) -> ProofCase {
        ProofCase {
            hidden: hidden.into(),
            expected: expected.into(),
            law: Some("quadratic".into()),
            strength: 1.0,
            noise: 1.0,
            index: 0,
            location: None,
            offsets: Vec::new(),
            answer: answer.into(),
            mapping: None,
            tied: Vec::new(),
            reason: String::new(),
            evidences: Vec::new(),
            shares: Vec::new(),
            gap_before: gaps.0,
            gap_after: gaps.1,
            gap_noise_floor: 0.01,
            carried: None,
            rerun_gap: rerun,
        }
    }

    /// Hand-made cases, one of each kind of outcome, counted by hand.
    #[test]
    fn the_summary_counts_each_outcome_once() {
        let cases = vec![
            case(
                "bond_weakening_d",
                "bond_weakening",
                "bond_weakening",
                (0.1, 0.02),
                Some((0.1, 0.06)),
            ),
            case(
                "bond_weakening",
                "bond_weakening",
                "pre_damage",
                (0.1, 0.04),
                Some((0.1, 0.03)),
            ),
            case(
                "bond_softening_a",
                "bond_softening",
                "undetermined",
                (0.1, 0.1),
                None,
            ),
            case("none", "none", "none", (0.01, 0.01), None),
            case("none", "none", "unexplained", (0.01, 0.01), None),
            case("none", "none", "swelling", (0.01, 0.02), None),
            case(
                "ool:friction",
                "out_of_library",
                "unexplained",
                (0.03, 0.03),
                None,
            ),
            case(
                "ool:density",
                "out_of_library",
                "cohesion",
                (0.03, 0.01),
                None,
            ),
        ];
        let s = Summary::of(&cases);
        assert_eq!((s.library, s.library_right, s.library_wrong), (3, 1, 1));
        assert_eq!((s.none, s.none_not_named, s.none_answered_none), (3, 2, 1));
        assert_eq!((s.out_of_library, s.ool_not_named), (2, 1));
        // named: the two library names, swelling on a no-effect set, cohesion
        assert_eq!(s.named, 4);
        // surrogate halved: 0.02 <= 0.05, 0.04 <= 0.05, 0.01 <= 0.015; not 0.02 > 0.005
        assert_eq!(s.surrogate_halved, 3);
        // reruns: 0.06 > 0.05 not halved, 0.03 halved
        assert_eq!((s.named_rerun, s.rerun_halved), (2, 1));
        let t = text(&cases);
        assert!(t.contains("right 33.3 % (1/3)"), "{t}");
        assert!(t.contains("no library name 50.0 % (1/2)"), "{t}");
    }
}
