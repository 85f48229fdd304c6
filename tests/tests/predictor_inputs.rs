//! Bad input: NaN and infinity give `NonFinite`, out-of-range values give
//! `OutOfRange` with the offending value and its range, the saturating variant
//! clamps and says so, and no `f32` input panics any function.

use fertibond_predictor::{builtin, Error, InverseMode, Predictor, SpreaderGeometry};
use proptest::prelude::*;

fn predictor() -> Predictor {
    Predictor::new(&builtin::paper()).expect("paper set compiles")
}

fn g(r: f32, s: f32) -> SpreaderGeometry {
    SpreaderGeometry {
        vane_entry_radius_m: r,
        safety_factor: s,
    }
}

#[test]
fn non_finite_inputs_are_named() {
    let p = predictor();
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert_eq!(
            p.predict(bad, &g(0.1, 1.5)),
            Err(Error::NonFinite("moisture"))
        );
        assert_eq!(
            p.predict(12.0, &g(bad, 1.5)),
            Err(Error::NonFinite("vane entry radius"))
        );
        assert_eq!(
            p.predict(12.0, &g(0.1, bad)),
            Err(Error::NonFinite("safety factor"))
        );
        assert_eq!(p.max_load_n(bad), Err(Error::NonFinite("moisture")));
        assert_eq!(
            p.parameters_for_load(bad),
            Err(Error::NonFinite("target load"))
        );
    }
}

#[test]
fn out_of_range_inputs_carry_value_and_range() {
    let p = predictor();
    let (lo, hi) = p.moisture_range_pct();
    assert_eq!(
        p.predict(5.0, &g(0.1, 1.5)),
        Err(Error::OutOfRange {
            what: "moisture",
            value: 5.0,
            min: f64::from(lo),
            max: f64::from(hi)
        })
    );
    assert!(
        matches!(p.predict(19.0, &g(0.1, 1.5)), Err(Error::OutOfRange { value, .. }) if value == 19.0)
    );
    assert!(
        matches!(p.predict(12.0, &g(0.0, 1.5)), Err(Error::OutOfRange { value, .. }) if value == 0.0)
    );
    assert!(
        matches!(p.predict(12.0, &g(0.1, 0.5)), Err(Error::OutOfRange { value, .. }) if value == 0.5)
    );
    // The interval ends themselves are valid.
    assert!(p.predict(lo, &g(0.01, 1.0)).is_ok());
    assert!(p.predict(12.0, &g(1.0, 10.0)).is_ok());
}

#[test]
fn saturating_clamps_reports_and_picks_the_safe_end() {
    let p = predictor();
    let (lo, hi) = p.moisture_range_pct();
    let (a, s) = p.predict_saturating(3.0, &g(0.1, 1.5));
    assert!(s.moisture_clamped && !s.moisture_non_finite && !s.geometry_clamped && s.any());
    assert_eq!(a, p.predict(lo, &g(0.1, 1.5)).expect("low end feasible"));
    // NaN moisture: the end with the lower crushing load (slower disc).
    let (n, s) = p.predict_saturating(f32::NAN, &g(0.1, 1.5));
    assert!(s.moisture_non_finite && s.target_clamped);
    let (h, _) = p.predict_saturating(hi, &g(0.1, 1.5));
    assert_eq!(n, h);
    assert!(n.disc_speed_limit_rpm < a.disc_speed_limit_rpm);
    // NaN geometry: the slowest disc the limits allow.
    let (q, s) = p.predict_saturating(12.0, &g(f32::NAN, f32::NAN));
    assert!(s.geometry_clamped);
    let slowest = p.predict(12.0, &g(1.0, 10.0)).expect("ok");
    assert_eq!(q, slowest);
    // In range: nothing clamped, same numbers as predict.
    let (ok, s) = p.predict_saturating(12.0, &g(0.1, 1.5));
    assert!(!s.any());
    assert_eq!(ok, p.predict(12.0, &g(0.1, 1.5)).expect("ok"));
}

fn all_finite(p: &fertibond_predictor::Prediction) -> bool {
    [
        p.max_load_n,
        p.a_n_per_m3,
        p.b_n_per_m3,
        p.c_pa,
        p.d_pa,
        p.e_mm,
        p.displacement_at_peak_mm,
        p.surface_load_n,
        p.impact_speed_limit_m_per_s,
        p.disc_speed_limit_rpm,
    ]
    .iter()
    .all(|v| v.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Any f32 (NaN, infinities, subnormals included) in any argument.
    #[test]
    fn no_f32_input_panics(m in proptest::num::f32::ANY, r in proptest::num::f32::ANY, s in proptest::num::f32::ANY,
                           x in proptest::array::uniform4(proptest::num::f32::ANY)) {
        let p = predictor();
        for q in [p.clone(), p.clone().with_mode(InverseMode::Table9).expect("table")] {
            let strict = q.predict(m, &g(r, s));
            let (sat, _) = q.predict_saturating(m, &g(r, s));
            prop_assert!(all_finite(&sat), "saturating result not finite: {sat:?}");
            if let Ok(v) = strict {
                prop_assert!(all_finite(&v));
                prop_assert_eq!(v, sat);
            }
            let _ = q.max_load_n(m);
            let _ = q.parameters_for_load(m);
            let _ = q.surface_load_n(&x);
            let _ = q.surface_displacement_mm(&x);
        }
    }

    /// Feasible in-range inputs always succeed and sit inside the box.
    #[test]
    fn feasible_inputs_succeed(m in 7.4f32..18.0, r in 0.01f32..1.0, s in 1.0f32..10.0) {
        let p = predictor();
        let v = p.predict(m, &g(r, s));
        prop_assert!(v.is_ok(), "{v:?}");
    }
}

/// A surface with the paper's linear terms and random curvature/interaction
/// terms, coded like Table 7 (stands in for other designs and seeds).
fn perturbed(quad: &[f64; 10], anchor: [f64; 4]) -> fertibond_predictor::CoefficientSet {
    use fertibond_predictor::{CodedQuadratic, Term, TermCoefficient};
    let mut set = builtin::paper();
    let q = &set.max_load;
    let mut terms: Vec<TermCoefficient> = q
        .terms()
        .iter()
        .copied()
        .filter(|t| matches!(t.term, Term::Intercept | Term::Linear(_)))
        .collect();
    let mut k = 0;
    for i in 0..4u8 {
        for j in i + 1..4 {
            terms.push(TermCoefficient {
                term: Term::Interaction(i, j),
                value: quad[k],
            });
            k += 1;
        }
    }
    for i in 0..4u8 {
        terms.push(TermCoefficient {
            term: Term::Square(i),
            value: quad[k],
        });
        k += 1;
    }
    set.max_load = CodedQuadratic::new(q.factors(), &terms).expect("valid terms");
    set.inverse.anchor_coded = anchor;
    set
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// For any surface the predictor accepts (others must be refused with a
    /// typed error, never a panic), the inverse hits every reachable target
    /// within 0.05 N inside the box, from any anchor inside the box.
    #[test]
    fn inverse_holds_for_other_surfaces_and_anchors(
        quad in proptest::array::uniform10(-1.5f64..1.5),
        anchor in proptest::array::uniform4(-0.8f64..0.8),
        u in 0.001f64..0.999,
    ) {
        let set = perturbed(&quad, anchor);
        match fertibond_predictor::ReferencePredictor::new(&set) {
            Err(e) => prop_assert!(matches!(e, Error::InvalidModel(_)), "{e:?}"),
            Ok(p) => {
                let (lo, hi) = p.reachable_load_n();
                let t = lo + u * (hi - lo);
                let x = p.parameters_for_load(t).expect("reachable");
                prop_assert!(x.iter().all(|v| v.abs() <= 1.0));
                let y = set.max_load.eval_coded(&x).expect("4 factors");
                prop_assert!((y - t).abs() < 0.05, "Y2 {y} vs target {t}");
                // f32 may refuse a surface whose path derivative is within
                // rounding of zero; when it accepts, it must also hold.
                if let Ok(f) = Predictor::new(&set) {
                    let x32 = f.parameters_for_load(t as f32).expect("reachable in f32");
                    let y32 = set.max_load.eval_coded(&x32.map(f64::from)).expect("4 factors");
                    prop_assert!((y32 - t).abs() < 0.05, "f32: Y2 {y32} vs target {t}");
                }
            }
        }
    }
}

#[test]
fn disc_limit_falls_as_moisture_rises() {
    let p = predictor();
    let mut prev = f32::INFINITY;
    for i in 0..=115 {
        let m = 7.4 + 0.1 * i as f32;
        let (v, _) = p.predict_saturating(m.min(18.9), &g(0.1, 1.5));
        assert!(v.disc_speed_limit_rpm <= prev, "not monotone at {m} %");
        prev = v.disc_speed_limit_rpm;
    }
}

/// The property above is not vacuous: most such surfaces are accepted.
#[test]
fn most_perturbed_surfaces_are_accepted() {
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let n = 400;
    let mut accepted = 0;
    for _ in 0..n {
        let quad: [f64; 10] = std::array::from_fn(|_| 1.5 * rnd());
        let anchor: [f64; 4] = std::array::from_fn(|_| 0.8 * rnd());
        if Predictor::new(&perturbed(&quad, anchor)).is_ok() {
            accepted += 1;
        }
    }
    println!("{accepted} of {n} perturbed surfaces accepted");
    assert!(accepted * 2 > n, "only {accepted} of {n} accepted");
}
