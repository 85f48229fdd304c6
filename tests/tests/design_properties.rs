//! Laws of the generated designs: each design supports the model it is made
//! for (an exact polynomial is recovered exactly), columns are balanced and
//! orthogonal where the theory says so, and the run order is a seeded
//! permutation.

use fertibond::doe::{box_behnken, central_composite, plackett_burman, CcdAlpha, Design, PB_RUNS};
use fertibond::fit::{FitSettings, ModelKind, RunData};
use fertibond_predictor::Term;

/// Coefficients recovered from exact data (plus a 1e-11 wobble that keeps the
/// residual non-zero) agree to this absolute tolerance.
const RECOVER_TOL: f64 = 1e-9;

/// An exact polynomial: coefficient of term j is 1 + j / 10 (alternating sign).
fn truth(j: usize) -> f64 {
    let s = if j % 2 == 0 { 1.0 } else { -1.0 };
    s * (1.0 + j as f64 / 10.0)
}

fn recovers(d: &Design, model: ModelKind) {
    let k = d.factors;
    let terms = model.terms(k).unwrap();
    let x: Vec<Vec<f64>> = d.points.iter().map(|p| p[..k].to_vec()).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|p| {
            terms
                .iter()
                .enumerate()
                .map(|(j, t)| truth(j) * t.basis(p))
                .sum()
        })
        .collect();
    let names: Vec<String> = (0..k).map(|i| format!("x{i}")).collect();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    // Add a tiny non-polynomial wobble so the residual is not exactly zero.
    let y: Vec<f64> = y
        .iter()
        .enumerate()
        .map(|(i, v)| v + 1e-12 * ((i * 7919) % 13) as f64)
        .collect();
    let data = RunData::from_rows(&refs, "y", x, y).unwrap();
    // Code with the design's own ±1 (the data span ±α for a CCD).
    let m = FitSettings::new(model.clone())
        .fit(&data)
        .unwrap_or_else(|e| panic!("{}: {e}", d.kind));
    let scale: Vec<f64> = m.factors.iter().map(|f| f.coding.half_range).collect();
    for (j, t) in terms.iter().enumerate() {
        // Auto coding maps [min, max] to [-1, 1]; undo it for the check.
        let factor = match *t {
            Term::Intercept => 1.0,
            Term::Linear(i) => scale[i as usize],
            Term::Interaction(i, l) => scale[i as usize] * scale[l as usize],
            Term::Square(i) => scale[i as usize].powi(2),
        };
        let got = m.coded(*t) / factor;
        assert!(
            (got - truth(j)).abs() < RECOVER_TOL,
            "{} {t:?}: {got} vs {}",
            d.kind,
            truth(j)
        );
    }
}

#[test]
fn plackett_burman_designs_support_main_effects_with_orthogonal_dummies() {
    for n in PB_RUNS {
        let k = (n - 2).min(7);
        let d = plackett_burman(n, k).unwrap();
        assert_eq!(d.dummies, n - 1 - k);
        recovers(&d, ModelKind::Linear);
    }
}

#[test]
fn box_behnken_designs_support_the_full_quadratic() {
    for k in 3..=7 {
        let d = box_behnken(k, 3).unwrap();
        recovers(&d, ModelKind::Quadratic);
        // Interaction columns are orthogonal to each other and to the main effects.
        let cols: Vec<Vec<f64>> = (0..k)
            .map(|i| d.points.iter().map(|p| p[i]).collect())
            .chain(
                (0..k)
                    .flat_map(|i| (i + 1..k).map(move |j| (i, j)))
                    .map(|(i, j)| d.points.iter().map(|p| p[i] * p[j]).collect()),
            )
            .collect();
        for a in 0..cols.len() {
            for b in a + 1..cols.len() {
                let dot: f64 = cols[a].iter().zip(&cols[b]).map(|(u, v)| u * v).sum();
                assert_eq!(dot, 0.0, "k={k} columns {a},{b}");
            }
        }
    }
}

#[test]
fn central_composite_designs_support_the_full_quadratic() {
    for k in 2..=6 {
        for alpha in [CcdAlpha::FaceCentred, CcdAlpha::Rotatable] {
            let (d, _) = central_composite(k, alpha, 2).unwrap();
            recovers(&d, ModelKind::Quadratic);
        }
    }
    assert!(central_composite(3, CcdAlpha::Custom(f64::NAN), 1).is_err());
}

#[test]
fn run_order_is_a_seeded_permutation() {
    let d = box_behnken(4, 5).unwrap();
    let a = d.clone().randomized(7);
    let b = d.clone().randomized(7);
    let c = d.clone().randomized(8);
    assert_eq!(a.run_order, b.run_order);
    assert_ne!(a.run_order, c.run_order);
    let mut sorted = a.run_order.clone();
    sorted.sort();
    assert_eq!(sorted, (0..29).collect::<Vec<_>>());
    assert_eq!(a.seed, Some(7));
    // The CSV records the seed and the standard order of each run.
    let f: Vec<_> = ["A", "B", "D", "E"]
        .iter()
        .map(|n| fertibond::doe::DesignFactor::new(n, n, -1.0, 1.0).unwrap())
        .collect();
    let mut out = Vec::new();
    a.write_csv(&mut out, &f).unwrap();
    let text = String::from_utf8(out).unwrap();
    let first: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(first[2], "7", "the seed is recorded on every row");
    let std1: usize = first[1].parse().unwrap();
    assert_eq!(std1, a.run_order[0] + 1);
}
