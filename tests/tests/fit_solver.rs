//! The target solver's rule: the point of the level set ŷ = target inside
//! the coded box that is closest to the design centre.

use fertibond::fit::{
    solve_target, FitError, FitSettings, FittedModel, ModelKind, RunData, TargetOptions,
};
use fertibond_validation::paper_bbd_y2 as bbd_y2;

/// Tolerance on |ŷ − target| checked here (response units, N).
const TARGET_TOL: f64 = 1e-7;
/// Slack on the distance comparison with the brute-force ray search (coded).
const DIST_TOL: f64 = 1e-6;

/// Deterministic quasi-random unit directions in 4-D.
fn directions(n: usize, k: usize) -> Vec<Vec<f64>> {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..n)
        .map(|_| loop {
            let v: Vec<f64> = (0..k).map(|_| next()).collect();
            let r = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if r > 0.1 && r <= 1.0 {
                break v.iter().map(|x| x / r).collect();
            }
        })
        .collect()
}

/// Smallest t > 0 with ŷ(t d) = target and t d inside the unit box, by
/// bisection on a fine scan along the ray.
fn ray_hit(m: &FittedModel, d: &[f64], target: f64) -> Option<f64> {
    let tmax = d
        .iter()
        .map(|v| 1.0 / v.abs().max(1e-12))
        .fold(f64::INFINITY, f64::min);
    let f = |t: f64| m.predict_coded(&d.iter().map(|v| v * t).collect::<Vec<_>>()) - target;
    let steps = 400;
    let mut a = 0.0;
    let mut fa = f(0.0);
    for i in 1..=steps {
        let b = tmax * i as f64 / steps as f64;
        let fb = f(b);
        if fa == 0.0 {
            return Some(a);
        }
        if fa * fb <= 0.0 {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if f(lo) * f(mid) <= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Some(0.5 * (lo + hi));
        }
        a = b;
        fa = fb;
    }
    None
}

#[test]
fn a_linear_model_gives_the_foot_of_the_perpendicular() {
    // y = 10 + 2 x1 - x2 (exact data on a 2² design with a centre point).
    let xs = vec![
        vec![-1.0, -1.0],
        vec![1.0, -1.0],
        vec![-1.0, 1.0],
        vec![1.0, 1.0],
        vec![0.0, 0.0],
    ];
    let ys = xs
        .iter()
        .map(|x| 10.0 + 2.0 * x[0] - x[1] + if x[0] == 0.0 { 0.0 } else { 1e-3 * x[0] * x[1] })
        .collect();
    let d = RunData::from_rows(&["A", "B"], "Y", xs, ys).unwrap();
    let m = FitSettings::new(ModelKind::Linear).fit(&d).unwrap();
    let s = solve_target(&m, 11.0, &TargetOptions::default()).unwrap();
    // Foot of the perpendicular from 0 to g·x = 1 with g = (2, -1): g/|g|².
    assert!(
        (s.coded[0] - 0.4).abs() < 1e-9 && (s.coded[1] + 0.2).abs() < 1e-9,
        "{:?}",
        s.coded
    );
    // With the box active: target 12.8 needs g·x = 2.8; the least-norm point
    // in the box is (1, -0.8).
    let s = solve_target(&m, 12.8, &TargetOptions::default()).unwrap();
    assert!(
        (s.coded[0] - 1.0).abs() < 1e-9 && (s.coded[1] + 0.8).abs() < 1e-9,
        "{:?}",
        s.coded
    );
    // Beyond reach: max is 13 at (1, -1).
    let e = solve_target(&m, 13.5, &TargetOptions::default()).unwrap_err();
    assert!(matches!(e, FitError::TargetUnreachable { .. }), "{e}");
}

#[test]
fn quadratic_solutions_hit_the_target_and_are_nearest_to_the_centre() {
    let m = bbd_y2();
    let dirs = directions(6000, 4);
    for target in [66.0, 72.5, 80.1, 86.3, 93.73] {
        let s = solve_target(&m, target, &TargetOptions::default()).unwrap();
        assert!(
            (s.predicted - target).abs() < TARGET_TOL,
            "{target}: {}",
            s.predicted
        );
        assert!(
            s.coded.iter().all(|v| v.abs() <= 1.0 + 1e-12),
            "{target}: {:?}",
            s.coded
        );
        let again = solve_target(&m, target, &TargetOptions::default()).unwrap();
        assert_eq!(s, again, "deterministic");
        let best = dirs
            .iter()
            .filter_map(|d| ray_hit(&m, d, target))
            .fold(f64::INFINITY, f64::min);
        assert!(
            s.distance <= best + DIST_TOL,
            "{target}: solver distance {} > ray search {best}",
            s.distance
        );
        // The actual settings decode the coded ones.
        for ((a, c), f) in s.actual.iter().zip(&s.coded).zip(&m.factors) {
            assert!((a - f.coding.decode(*c)).abs() <= 1e-12 * a.abs());
        }
    }
}

#[test]
fn a_stationary_centre_is_left_deterministically() {
    // y = 1 + A² + B² (a bowl with zero gradient at the centre): every point
    // of the circle A² + B² = 0.5 is nearest; the solver must still land on
    // the circle, inside the box, the same way every time.
    let mut xs = Vec::new();
    for a in [-1.0, 0.0, 1.0] {
        for b in [-1.0, 0.0, 1.0] {
            xs.push(vec![a, b]);
        }
    }
    xs.push(vec![0.0, 0.0]);
    let ys: Vec<f64> = xs
        .iter()
        .enumerate()
        .map(|(i, x)| 1.0 + x[0] * x[0] + x[1] * x[1] + 1e-4 * (i % 3) as f64)
        .collect();
    let d = RunData::from_rows(&["A", "B"], "Y", xs, ys).unwrap();
    let m = FitSettings::new(ModelKind::Quadratic).fit(&d).unwrap();
    let target = m.predict_coded(&[0.0, 0.0]) + 0.5;
    let s = solve_target(&m, target, &TargetOptions::default()).unwrap();
    assert!((s.predicted - target).abs() < TARGET_TOL);
    let again = solve_target(&m, target, &TargetOptions::default()).unwrap();
    assert_eq!(s.coded, again.coded);
    // A target below the bowl's minimum is unreachable.
    assert!(solve_target(&m, target - 10.0, &TargetOptions::default()).is_err());
    assert!(solve_target(&m, f64::NAN, &TargetOptions::default()).is_err());
}

#[test]
fn far_targets_report_the_surface_extreme_on_their_side() {
    // Table 7's Y2 surface spans about [63.157, 100.769] N over the box; a
    // target beyond it, however far, reports that end (these targets include
    // those at which a Newton iteration can stall: at coded E = ±0.5 from
    // |target| ≈ 3e5 on, and at the centre for 1e300).
    let m = bbd_y2();
    for target in [110.0, 1e5, 3e5, 1e6, 1e12, 1e300] {
        let e = solve_target(&m, target, &TargetOptions::default()).unwrap_err();
        let FitError::TargetUnreachable { closest, at, .. } = e else {
            panic!("{target}: {e}");
        };
        assert!((closest - 100.769).abs() < 1e-3, "{target}: {closest}");
        assert_eq!(at, vec![1.0, -1.0, 1.0, 1.0], "{target}");
        let e = solve_target(&m, -target, &TargetOptions::default()).unwrap_err();
        let FitError::TargetUnreachable { closest, .. } = e else {
            panic!("{}: {e}", -target);
        };
        assert!((closest - 63.157).abs() < 1e-3, "{}: {closest}", -target);
    }
}
