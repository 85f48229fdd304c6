//! Backward elimination: the rule (largest p above alpha out goes first)
//! and the hierarchy option.

use fertibond::doe::box_behnken;
use fertibond::fit::{reduce, FitSettings, ModelKind, RunData};

/// A 3-factor Box-Behnken run table with response `f` plus small
/// deterministic noise (so p values are defined).
fn data(f: impl Fn(&[f64]) -> f64) -> RunData {
    let d = box_behnken(3, 3).unwrap();
    let x: Vec<Vec<f64>> = d.points.clone();
    let y = x
        .iter()
        .enumerate()
        .map(|(i, p)| f(p) + 0.05 * (((i * 37) % 11) as f64 - 5.0) / 5.0)
        .collect();
    RunData::from_rows(&["A", "B", "C"], "Y", x, y).unwrap()
}

#[test]
fn hierarchy_keeps_a_main_effect_whose_square_stays() {
    // Only A² and B matter: A itself has no effect.
    let d = data(|p| 10.0 + 3.0 * p[0] * p[0] + 2.0 * p[1]);
    let s = FitSettings::new(ModelKind::Quadratic);
    let (h, removed_h) = reduce(&s, &d, 0.05, true).unwrap();
    let kept: Vec<String> = h.coefficients.iter().map(|c| c.name.clone()).collect();
    assert_eq!(
        kept,
        ["intercept", "A", "B", "A^2"],
        "removed {removed_h:?}"
    );
    let (n, _) = reduce(&s, &d, 0.05, false).unwrap();
    let kept: Vec<String> = n.coefficients.iter().map(|c| c.name.clone()).collect();
    assert_eq!(kept, ["intercept", "B", "A^2"]);
}

#[test]
fn terms_leave_in_order_of_decreasing_p_and_the_rest_are_significant() {
    let d = data(|p| 5.0 + 1.0 * p[0] - 0.8 * p[2] + 0.6 * p[0] * p[2]);
    let s = FitSettings::new(ModelKind::Quadratic);
    let full = s.fit(&d).unwrap();
    let (m, removed) = reduce(&s, &d, 0.1, false).unwrap();
    // The first term out is the full model's largest-p term.
    let worst = full
        .coefficients
        .iter()
        .skip(1)
        .max_by(|a, b| a.p.unwrap().total_cmp(&b.p.unwrap()))
        .unwrap();
    assert_eq!(removed[0].term, worst.name);
    assert!(removed.iter().all(|r| r.p > 0.1));
    assert!(m.coefficients.iter().skip(1).all(|c| c.p.unwrap() <= 0.1));
    assert!(reduce(&s, &d, 1.5, true).is_err());
}
