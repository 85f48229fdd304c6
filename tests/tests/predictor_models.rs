//! The predictor's models against the data and against the laws they
//! implement: the moisture line, the Y2 surface's box extremes, the inverse
//! rule's three promises (on target, inside the box, continuous), the Table-9
//! interpolation, the Hertz guidance, and `f32` against the `f64` reference.

use fertibond_predictor::{
    builtin, CoefficientSet, Error, InverseMode, Prediction, PredictionOf, Predictor,
    ReferencePredictor, SpreaderGeometry, Term,
};

/// The inverse must hit Y2(parameters) = Y(moisture) this closely, N (issue 4).
const TARGET_TOL_N: f64 = 0.05;
/// f32 chain vs f64 reference, relative (issue 4).
const F32_REL_TOL: f64 = 1e-4;
/// Exactness of closed-form laws evaluated in f32, relative.
const LAW_REL_TOL: f64 = 1e-5;

fn geometry() -> SpreaderGeometry {
    SpreaderGeometry {
        vane_entry_radius_m: 0.1,
        safety_factor: 1.5,
    }
}

fn paper() -> (CoefficientSet, Predictor, ReferencePredictor) {
    let set = builtin::paper();
    let p = Predictor::new(&set).expect("paper set compiles");
    let r = ReferencePredictor::new(&set).expect("paper set compiles in f64");
    (set, p, r)
}

fn coded(set: &CoefficientSet, p: &Prediction) -> [f64; 4] {
    let a = [p.a_n_per_m3, p.b_n_per_m3, p.d_pa, p.e_mm];
    let mut x = [0.0; 4];
    for ((x, a), f) in x.iter_mut().zip(a).zip(set.max_load.factors()) {
        *x = f.coding.code(f64::from(a));
    }
    x
}

fn read_measured() -> Vec<(f64, f64)> {
    let path = fertibond_validation::data_file("measured/table9_max_load.csv");
    let mut r = csv::Reader::from_path(&path).expect("measured loads");
    r.records()
        .map(|rec| {
            let rec = rec.expect("row");
            (
                rec[1].parse().expect("moisture"),
                rec[2].parse().expect("load"),
            )
        })
        .collect()
}

#[test]
fn moisture_line_is_the_least_squares_line_of_the_measured_loads() {
    let (set, p, _) = paper();
    let pts = read_measured();
    // Closed-form simple regression, independent of the fit engine.
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let slope = sxy / sxx;
    let icpt = my - slope * mx;
    let f = &set.moisture_load.factors()[0];
    let c0 = set.moisture_load.coefficient(Term::Intercept);
    let c1 = set.moisture_load.coefficient(Term::Linear(0));
    let got_slope = c1 / f.coding.half_range;
    let got_icpt = c0 - got_slope * f.coding.center;
    assert!(
        (got_slope - slope).abs() < 1e-9,
        "slope {got_slope} vs {slope}"
    );
    assert!(
        (got_icpt - icpt).abs() < 1e-7,
        "intercept {got_icpt} vs {icpt}"
    );
    // The validity range is the measured span, and the f32 chain follows it.
    assert_eq!(set.moisture_range_pct.min, 7.4);
    assert_eq!(set.moisture_range_pct.max, 18.9);
    for (m, _) in &pts {
        let y = f64::from(p.max_load_n(*m as f32).expect("in range"));
        assert!((y - (icpt + slope * m)).abs() < 1e-4 * y);
    }
    let sst: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    let r2 =
        |a: f64, b: f64| 1.0 - pts.iter().map(|p| (p.1 - a - b * p.0).powi(2)).sum::<f64>() / sst;
    let (r2_fit, r2_eq12) = (r2(icpt, slope), r2(116.193, -2.9));
    println!("fitted line: Y = {slope:.5} M + {icpt:.4}, R² {r2_fit:.4}; printed Eq. 12 (Y = -2.9 M + 116.193) has R² {r2_eq12:.4} on these loads (paper: 0.9921)");
    assert!(r2_fit >= r2_eq12, "least squares beats any other line");
}

/// Y2 at a coded point through the exchange type (independent of the
/// predictor's dense compiled form).
fn y2(set: &CoefficientSet, x: [f64; 4]) -> f64 {
    set.max_load.eval_coded(&x).expect("4 factors")
}

/// The box extremes of Y2 by a dense grid plus coordinate refinement.
fn box_extreme(set: &CoefficientSet, sign: f64) -> (f64, [f64; 4]) {
    let n: usize = 21;
    let mut best = (f64::INFINITY, [0.0; 4]);
    for i in 0..n.pow(4) {
        let x = [i % n, (i / n) % n, (i / n / n) % n, i / n / n / n]
            .map(|k| -1.0 + 2.0 * k as f64 / (n - 1) as f64);
        let v = sign * y2(set, x);
        if v < best.0 {
            best = (v, x);
        }
    }
    let mut x = best.1;
    for _ in 0..50 {
        for k in 0..4 {
            let mut bestv = (sign * y2(set, x), x[k]);
            for s in 0..=400 {
                let mut t = x;
                t[k] = (x[k] - 0.05 + 0.1 * s as f64 / 400.0).clamp(-1.0, 1.0);
                let v = sign * y2(set, t);
                if v < bestv.0 {
                    bestv = (v, t[k]);
                }
            }
            x[k] = bestv.1;
        }
    }
    (y2(set, x), x)
}

#[test]
fn reachable_range_is_the_box_range() {
    let (set, p, _) = paper();
    let (lo, hi) = p.reachable_load_n();
    let (lo, hi) = (f64::from(lo), f64::from(hi));
    let (box_min, at_min) = box_extreme(&set, 1.0);
    let (box_max, at_max) = box_extreme(&set, -1.0);
    let corner = y2(&set, [-1.0, 1.0, -1.0, -1.0]);
    println!(
        "rule reaches [{lo:.4}, {hi:.4}] N; box minimum {box_min:.4} N at coded {at_min:.3?} \
         (corner (-1, +1, -1, -1): {corner:.4} N); box maximum {box_max:.4} N at {at_max:.3?}"
    );
    // The path ends where the projected gradient vanishes: here, at the box
    // extremes themselves (the minimum lies just inside the B face).
    assert!(
        lo >= box_min - 1e-4 && lo - box_min < 1e-3,
        "lower end {lo} vs box minimum {box_min}"
    );
    assert!(
        hi <= box_max + 1e-4 && box_max - hi < 1e-3,
        "upper end {hi} vs box maximum {box_max}"
    );
    assert!(box_min < corner, "the minimum is not the corner");
}

#[test]
fn infeasible_targets_are_typed_errors_with_the_reachable_range() {
    let (_, p, _) = paper();
    let (lo, hi) = p.reachable_load_n();
    let target = p.max_load_n(18.9).expect("in range");
    assert!(
        target < lo,
        "Y(18.9 %) = {target} N is below the box minimum {lo} N"
    );
    match p.predict(18.9, &geometry()) {
        Err(Error::Infeasible {
            target: t,
            reachable_min,
            reachable_max,
        }) => {
            assert_eq!(t, f64::from(target));
            assert_eq!(reachable_min, f64::from(lo));
            assert_eq!(reachable_max, f64::from(hi));
        }
        other => panic!("expected Infeasible, got {other:?}"),
    }
    assert!(matches!(
        p.parameters_for_load(hi + 1.0),
        Err(Error::Infeasible { .. })
    ));
    let (s, sat) = p.predict_saturating(18.9, &geometry());
    assert!(sat.target_clamped && !sat.moisture_clamped);
    assert!((f64::from(s.surface_load_n) - f64::from(lo)).abs() < 1e-3);
}

/// Largest coded step between consecutive moistures `m0 + i h` in
/// `[m0, m1]`, and where it happened.
fn max_step(p: &Predictor, set: &CoefficientSet, m0: f64, m1: f64, h: f64) -> (f64, f64) {
    let mut prev: Option<[f64; 4]> = None;
    let mut worst = (0.0, m0);
    let n = ((m1 - m0) / h).round() as usize;
    for i in 0..=n {
        let m = (m0 + h * i as f64) as f32;
        let Ok(pr) = p.predict(m, &geometry()) else {
            prev = None;
            continue;
        };
        let x = coded(set, &pr);
        if let Some(q) = prev {
            let d = x
                .iter()
                .zip(q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            if d > worst.0 {
                worst = (d, f64::from(m));
            }
        }
        prev = Some(x);
    }
    worst
}

#[test]
fn minimum_distance_inverse_hits_the_target_inside_the_box_and_is_continuous() {
    let (set, p, _) = paper();
    let (lo, _) = p.reachable_load_n();
    let steps = 11_500; // 0.001 % apart
    let mut feasible = 0;
    let mut worst_miss = 0.0f64;
    for i in 0..=steps {
        let m = (7.4 + 11.5 * i as f32 / steps as f32).min(18.9);
        let load = p.max_load_n(m).expect("in range");
        if load < lo {
            assert!(matches!(
                p.predict(m, &geometry()),
                Err(Error::Infeasible { .. })
            ));
            continue;
        }
        feasible += 1;
        let pr = p.predict(m, &geometry()).expect("feasible");
        let x = coded(&set, &pr);
        assert!(
            x.iter().all(|v| (-1.0..=1.0).contains(v)),
            "outside the box at {m}: {x:?}"
        );
        let miss = (y2(&set, x) - f64::from(load)).abs();
        worst_miss = worst_miss.max(miss);
        assert!(
            miss < TARGET_TOL_N,
            "Y2 misses the target by {miss} N at {m} %"
        );
    }
    assert!(feasible > 10_000);
    // Continuity: refining the moisture step must shrink the largest jump. A
    // discontinuity keeps its jump at any step; a Lipschitz stretch shrinks it
    // tenfold per tenfold refinement; near the box minimum, where Y2's slope
    // along the path vanishes, x moves like √ΔY and the jump shrinks about
    // √10 ≈ 3.2-fold. Require at least 2.5-fold, twice over.
    let (j1, at) = max_step(&p, &set, 7.4, 18.9, 1e-3);
    let (j2, _) = max_step(&p, &set, at - 0.02, at + 0.02, 1e-4);
    let (j3, _) = max_step(&p, &set, at - 0.002, at + 0.002, 1e-5);
    println!(
        "{feasible} feasible moistures; worst |Y2 - target| = {worst_miss:.2e} N; largest coded step \
         {j1:.2e} per 0.001 % (at {at:.4} %), {j2:.2e} per 0.0001 %, {j3:.2e} per 0.00001 %"
    );
    assert!(
        j2 * 2.5 < j1 && j3 * 2.5 < j2,
        "jumps do not shrink: {j1}, {j2}, {j3}"
    );
}

#[test]
fn table9_mode_reproduces_table_9_and_preserves_shape() {
    let (set, p, _) = paper();
    let t = p
        .with_mode(InverseMode::Table9)
        .expect("paper set has a table");
    for k in &set.table {
        let pr = t
            .predict(k.moisture_pct as f32, &geometry())
            .expect("in range");
        let got = [pr.a_n_per_m3, pr.b_n_per_m3, pr.d_pa, pr.e_mm];
        for (g, w) in got.iter().zip(k.params) {
            assert!(
                (f64::from(*g) - w).abs() <= LAW_REL_TOL * w.abs(),
                "{g} vs {w} at {}",
                k.moisture_pct
            );
        }
    }
    // Between knots every parameter stays between its two bounding knots.
    for w in set.table.windows(2) {
        for s in 1..100 {
            let m = w[0].moisture_pct + (w[1].moisture_pct - w[0].moisture_pct) * s as f64 / 100.0;
            let pr = t.predict(m as f32, &geometry()).expect("in range");
            let got = [pr.a_n_per_m3, pr.b_n_per_m3, pr.d_pa, pr.e_mm];
            for ((g, a), b) in got.iter().zip(w[0].params).zip(w[1].params) {
                let (lo, hi) = (a.min(b), a.max(b));
                let g = f64::from(*g);
                assert!(
                    g >= lo * (1.0 - LAW_REL_TOL) && g <= hi * (1.0 + LAW_REL_TOL),
                    "overshoot {g} not in [{lo}, {hi}] at {m}"
                );
            }
        }
    }
}

#[test]
fn hertz_guidance_satisfies_the_impact_laws_and_the_kinematics() {
    let (set, p, _) = paper();
    let pel = set.pellet;
    let es = 2.0 * set.vane.shear_modulus_pa * (1.0 + set.vane.poisson_ratio);
    assert!(
        (es - 205.4e9).abs() < 1e3,
        "steel E from G = 79 GPa, nu = 0.3"
    );
    let e_star =
        1.0 / ((1.0 - pel.poisson_ratio.powi(2)) / pel.youngs_modulus_pa + (1.0 - 0.09) / es);
    let r = pel.diameter_m / 2.0;
    let m =
        pel.density_kg_per_m3 * std::f64::consts::PI * pel.diameter_m.powi(2) * pel.length_m / 4.0;
    for moisture in [7.4f32, 12.4, 18.0] {
        for (radius, sf) in [(0.05f32, 1.0f32), (0.1, 1.5), (0.3, 3.0)] {
            let g = SpreaderGeometry {
                vane_entry_radius_m: radius,
                safety_factor: sf,
            };
            let pr = p.predict(moisture, &g).expect("feasible");
            let f = f64::from(pr.max_load_n);
            let v = f64::from(pr.impact_speed_limit_m_per_s);
            // Peak force law gives the approach; energy balance gives v.
            let delta = (3.0 * f / (4.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
            let energy = 8.0 / 15.0 * e_star * r.sqrt() * delta.powf(2.5);
            assert!(
                (0.5 * m * v * v - energy).abs() <= LAW_REL_TOL * energy * 3.0,
                "energy balance at {moisture}"
            );
            let rpm = v / (f64::from(sf) * f64::from(radius)) * 60.0 / (2.0 * std::f64::consts::PI);
            assert!(
                (f64::from(pr.disc_speed_limit_rpm) - rpm).abs() <= LAW_REL_TOL * rpm,
                "kinematics"
            );
        }
    }
    // v ∝ F^(5/6): compare two moistures.
    let a = p.predict(7.4, &geometry()).expect("ok");
    let b = p.predict(15.0, &geometry()).expect("ok");
    let ratio = f64::from(a.impact_speed_limit_m_per_s / b.impact_speed_limit_m_per_s);
    let want = (f64::from(a.max_load_n) / f64::from(b.max_load_n)).powf(5.0 / 6.0);
    assert!((ratio - want).abs() < LAW_REL_TOL * want);
}

fn fields<T: Copy + Into<f64>>(p: &PredictionOf<T>) -> [(&'static str, f64); 10] {
    [
        ("max_load_n", p.max_load_n.into()),
        ("a", p.a_n_per_m3.into()),
        ("b", p.b_n_per_m3.into()),
        ("c", p.c_pa.into()),
        ("d", p.d_pa.into()),
        ("e", p.e_mm.into()),
        ("y1", p.displacement_at_peak_mm.into()),
        ("y2", p.surface_load_n.into()),
        ("v", p.impact_speed_limit_m_per_s.into()),
        ("rpm", p.disc_speed_limit_rpm.into()),
    ]
}

fn worst_rel(a: &Prediction, b: &PredictionOf<f64>) -> (f64, &'static str) {
    fields(a)
        .iter()
        .zip(fields(b).iter())
        .map(|((n, x), (_, y))| ((x - y).abs() / y.abs().max(f64::MIN_POSITIVE), *n))
        .fold((0.0, ""), |acc, v| if v.0 > acc.0 { v } else { acc })
}

#[test]
fn f32_chain_matches_the_f64_reference_over_the_moisture_range() {
    let (_, p, r) = paper();
    let t32 = p.clone().with_mode(InverseMode::Table9).expect("table");
    let t64 = r.clone().with_mode(InverseMode::Table9).expect("table");
    let mut worst = (0.0, "");
    for (radius, sf) in [(0.01f32, 1.0f32), (0.1, 1.5), (1.0, 10.0)] {
        let g = SpreaderGeometry {
            vane_entry_radius_m: radius,
            safety_factor: sf,
        };
        for i in 0..=4600 {
            let m = (7.4 + 11.5 * i as f32 / 4600.0).min(18.9);
            for (a, b) in [
                (
                    p.predict_saturating(m, &g).0,
                    r.predict_saturating(f64::from(m), &g).0,
                ),
                (
                    t32.predict_saturating(m, &g).0,
                    t64.predict_saturating(f64::from(m), &g).0,
                ),
            ] {
                let w = worst_rel(&a, &b);
                assert!(
                    w.0 < F32_REL_TOL,
                    "{} differs by {:.2e} relative at {m} %",
                    w.1,
                    w.0
                );
                if w.0 > worst.0 {
                    worst = w;
                }
            }
        }
    }
    println!(
        "worst f32 vs f64 relative difference over moisture: {:.2e} ({})",
        worst.0, worst.1
    );
}

#[test]
fn f32_surfaces_match_the_f64_reference_over_the_design_box() {
    let (_, p, r) = paper();
    let n: usize = 17;
    let mut worst = 0.0f64;
    for i in 0..n * n * n * n {
        let x = [i % n, (i / n) % n, (i / n / n) % n, i / n / n / n]
            .map(|k| -1.0 + 2.0 * k as f64 / (n - 1) as f64);
        let x32 = x.map(|v| v as f32);
        let x64 = x32.map(f64::from);
        for (a, b) in [
            (f64::from(p.surface_load_n(&x32)), r.surface_load_n(&x64)),
            (
                f64::from(p.surface_displacement_mm(&x32)),
                r.surface_displacement_mm(&x64),
            ),
        ] {
            let rel = (a - b).abs() / b.abs();
            worst = worst.max(rel);
            assert!(rel < F32_REL_TOL, "surface differs by {rel:.2e} at {x:?}");
        }
        // And the inverse at this point's load, where reachable.
        let t = r.surface_load_n(&x64);
        if let (Ok(a), Ok(b)) = (p.parameters_for_load(t as f32), r.parameters_for_load(t)) {
            for (ca, cb) in a.iter().zip(b) {
                assert!(
                    (f64::from(*ca) - cb).abs() < 1e-4,
                    "inverse coded {a:?} vs {b:?}"
                );
            }
        }
    }
    println!("worst f32 vs f64 relative difference of Y1, Y2 on a {n}^4 grid: {worst:.2e}");
}

/// Erratum pin (data/PAPER_ERRATA.md, "Moisture model and inverse"): the
/// paper's Table-9 parameters do not give the Table-9 loads on the Table-7
/// surface, and at 18.9 % no point of the box can.
#[test]
fn table9_parameters_miss_their_loads_on_the_table7_surface() {
    let (set, p, _) = paper();
    let path = fertibond_validation::data_file("paper-simulation/table9_solver_parameters.csv");
    let mut r = csv::Reader::from_path(&path).expect("table 9");
    let (lo, _) = p.reachable_load_n();
    let mut worst = 0.0f64;
    for rec in r.records() {
        let rec = rec.expect("row");
        let v: Vec<f64> = rec.iter().map(|s| s.parse().expect("number")).collect();
        let x: Vec<f64> = v[2..6]
            .iter()
            .zip(set.max_load.factors())
            .map(|(a, f)| f.coding.code(*a))
            .collect();
        let y = set.max_load.eval_coded(&x).expect("4 factors");
        println!("Table 9 at {:5.2} %: printed load {:6.2} N, Y2(printed parameters) = {y:7.3} N, coded {x:.3?}", v[0], v[1]);
        worst = worst.max((y - v[1]).abs());
        if v[0] == 18.9 {
            assert!(
                v[1] < f64::from(lo),
                "60.41 N lies below everything the box reaches"
            );
            assert!(y - v[1] > 2.0);
        }
    }
    assert!(worst > 2.0);
    // The highest moisture whose predicted load the box can still reach.
    let f = &set.moisture_load.factors()[0];
    let slope = set.moisture_load.coefficient(Term::Linear(0)) / f.coding.half_range;
    let icpt = set.moisture_load.coefficient(Term::Intercept) - slope * f.coding.center;
    let m_feasible = (f64::from(lo) - icpt) / slope;
    let m_eq12 = (116.193 - f64::from(lo)) / 2.9;
    println!("feasible up to {m_feasible:.3} % (refitted line), {m_eq12:.3} % (printed Eq. 12)");
    assert!(m_feasible < 18.9 && m_eq12 < 18.9);
}

/// Erratum pin: Eq. 13 is Eq. 11 substituted into Eq. 12 and solved for M,
/// `M = (116.193 - Y2)/2.9`, printed with the E coefficient's sign flipped and
/// "2.221.58" for 221.58.
#[test]
fn eq13_is_eq11_through_eq12_with_a_sign_error() {
    // Eq. 11 as printed: 80.26 - 1.52e-10 A - 5.22e-10 B + 1.2e-5 D - 3.32 E + 642.59 E².
    let eq11 = [80.26, -1.52e-10, -5.22e-10, 1.2e-5, -3.32, 642.59];
    let m: Vec<f64> = eq11
        .iter()
        .enumerate()
        .map(|(i, c)| {
            if i == 0 {
                (116.193 - c) / 2.9
            } else {
                -c / 2.9
            }
        })
        .collect();
    // Eq. 13 as printed: 12.39 + 5.2e-11 A + 1.8e-10 B - 4.1e-6 D - 1.15 E - 221.58 E².
    let eq13 = [12.39, 5.2e-11, 1.8e-10, -4.1e-6, -1.15, -221.58];
    for (k, (d, p)) in m.iter().zip(eq13).enumerate() {
        let rel = (d - p).abs() / p.abs();
        if k == 4 {
            assert!(
                (d + p).abs() / p.abs() < 0.01,
                "E: derived {d}, printed {p}: opposite sign"
            );
        } else {
            assert!(rel < 0.03, "term {k}: derived {d}, printed {p}");
        }
    }
    println!("Eq. 13 derived: {m:.4?}");
}

/// The rule's claim: for a linear surface, the clamped-gradient point is the
/// point of smallest coded distance from the anchor on `{Y2 = t} ∩ box`.
/// Checked against 200 000 random points of each level set (three
/// coordinates drawn, the fourth solved), none of which may be closer. For
/// the paper's quadratic the same comparison is printed, to show how far the
/// first-order rule is from the exact minimum-distance point.
#[test]
fn clamped_gradient_point_is_the_minimum_distance_point_for_a_linear_surface() {
    use fertibond_predictor::{CodedQuadratic, TermCoefficient};
    let paper_set = builtin::paper();
    let q = &paper_set.max_load;
    let linear: Vec<TermCoefficient> = q
        .terms()
        .iter()
        .copied()
        .filter(|t| matches!(t.term, Term::Intercept | Term::Linear(_)))
        .collect();
    let mut lin_set = paper_set.clone();
    lin_set.max_load = CodedQuadratic::new(q.factors(), &linear).expect("linear model");
    let b: Vec<f64> = (0..4)
        .map(|i| lin_set.max_load.coefficient(Term::Linear(i)))
        .collect();
    let b0 = lin_set.max_load.coefficient(Term::Intercept);
    // A small deterministic generator (xorshift), so the test is reproducible.
    let mut s = 0x2545_F491_4F6C_DD1Du64;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for (set, linear_case) in [(&lin_set, true), (&paper_set, false)] {
        let p = ReferencePredictor::new(set).expect("compiles");
        for t in [70.0, 75.0, 85.0, 95.0] {
            let x = p.parameters_for_load(t).expect("reachable");
            let ours = x.iter().map(|v| v * v).sum::<f64>().sqrt();
            let mut best = f64::INFINITY;
            for _ in 0..200_000 {
                let mut y = [rnd(), rnd(), rnd(), rnd()];
                let k = (y[0].abs() * 4.0) as usize % 4; // the coordinate to solve for
                if linear_case {
                    let rest: f64 = (0..4).filter(|&i| i != k).map(|i| b[i] * y[i]).sum();
                    y[k] = (t - b0 - rest) / b[k];
                } else {
                    // Y2 is quadratic in y[k]: take the root nearer 0.
                    let f = |v: f64| {
                        let mut z = y;
                        z[k] = v;
                        set.max_load.eval_coded(&z).expect("4") - t
                    };
                    let (c, l, r) = (f(0.0), f(1.0), f(-1.0));
                    let a2 = (l + r) / 2.0 - c;
                    let a1 = (l - r) / 2.0;
                    let disc = a1 * a1 - 4.0 * a2 * c;
                    if disc < 0.0 {
                        continue;
                    }
                    let r1 = (-a1 + disc.sqrt()) / (2.0 * a2);
                    let r2 = (-a1 - disc.sqrt()) / (2.0 * a2);
                    y[k] = if r1.abs() < r2.abs() { r1 } else { r2 };
                }
                if y[k].abs() <= 1.0 {
                    best = best.min(y.iter().map(|v| v * v).sum::<f64>().sqrt());
                }
            }
            if linear_case {
                assert!(
                    ours <= best + 1e-9,
                    "target {t}: rule distance {ours} > sampled {best}"
                );
            } else {
                println!("quadratic Y2 = {t} N: rule coded distance {ours:.4}, best of 200 000 level-set samples {best:.4}");
            }
        }
    }
}

/// A moisture model with a square term (what `diagnose` writes for an
/// augmented model): the load follows `c0 + c1 x + c2 x²`, and a NaN
/// moisture saturates to the moisture of the smallest load in the range,
/// here the parabola's vertex inside it.
#[test]
fn a_quadratic_moisture_model_is_evaluated_and_saturates_to_its_smallest_load() {
    use fertibond_predictor::{CodedQuadratic, TermCoefficient};
    let mut set = builtin::paper();
    let factors = set.moisture_load.factors().to_vec();
    let (c0, c1, c2) = (70.0, -2.0, 8.0);
    let terms = [
        TermCoefficient {
            term: Term::Intercept,
            value: c0,
        },
        TermCoefficient {
            term: Term::Linear(0),
            value: c1,
        },
        TermCoefficient {
            term: Term::Square(0),
            value: c2,
        },
    ];
    set.moisture_load = CodedQuadratic::new(&factors, &terms).unwrap();
    let r = ReferencePredictor::new(&set).expect("a quadratic moisture model compiles");
    let coding = factors[0].coding;
    for m in [8.0, 12.4, 17.0] {
        let x = coding.code(m);
        let want = c0 + c1 * x + c2 * x * x;
        let got = r.max_load_n(m).unwrap();
        assert!(
            (got - want).abs() <= LAW_REL_TOL * want,
            "{m} %: {got} vs {want}"
        );
    }
    // vertex at x = -c1 / (2 c2) = 0.125 coded, load c0 - c1^2 / (4 c2)
    let smallest = c0 - c1 * c1 / (4.0 * c2);
    let (p, sat) = r.predict_saturating(f64::NAN, &geometry());
    assert!(sat.moisture_non_finite);
    assert!(
        (p.max_load_n - smallest).abs() <= LAW_REL_TOL * smallest,
        "NaN gave {} N, the smallest load in the range is {smallest} N",
        p.max_load_n
    );
    // a cubic term is still refused
    let mut bad = set.clone();
    let terms = [TermCoefficient {
        term: Term::Linear(1),
        value: 1.0,
    }];
    assert!(
        CodedQuadratic::new(&factors, &terms).is_err() || {
            bad.moisture_load = CodedQuadratic::new(&factors, &terms).unwrap();
            Predictor::new(&bad).is_err()
        }
    );
}
