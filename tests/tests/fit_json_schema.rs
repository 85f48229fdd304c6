//! The fit report's JSON schema (`simulator/src/fit/SCHEMA.md`): its keys,
//! and the laws that tie them together (the coded model evaluates like the
//! fit, the actual-unit equation equals the coded one, the report is a
//! coding file).

use fertibond::fit::{parse_term, read_coding_file, FitReport, SCHEMA_ID};
use fertibond_predictor::CodedQuadratic;
use fertibond_validation::paper_bbd_y2 as fit;
use serde_json::Value;

/// Relative agreement between evaluation paths (coded vs actual units,
/// fit vs predictor type): only floating-point round-off separates them.
const EVAL_REL_TOL: f64 = 1e-9;
/// The actual-unit polynomial sums terms of size up to ~1e3 that cancel to
/// ~80 N (e.g. 642.6 E² against -323 E): a few more digits are lost.
const ACTUAL_REL_TOL: f64 = 1e-7;

#[test]
fn report_has_the_documented_keys() {
    let m = fit();
    let v: Value = serde_json::from_str(&FitReport::new(&m, &[]).to_json()).unwrap();
    assert_eq!(v["schema"], SCHEMA_ID);
    for k in [
        "source",
        "response",
        "factors",
        "terms",
        "coefficients_coded",
        "coefficients_actual",
        "coefficient_table",
        "anova",
        "r2",
        "adj_r2",
        "pred_r2",
        "adeq_precision",
        "cv_percent",
        "std_dev",
        "mean",
        "press",
        "runs",
        "removed",
        "coded_model",
    ] {
        assert!(v.get(k).is_some(), "missing key {k}");
    }
    for f in v["factors"].as_array().unwrap() {
        for k in ["name", "column", "center", "half_range"] {
            assert!(f.get(k).is_some(), "factor lacks {k}");
        }
    }
    let rows: Vec<&str> = v["anova"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["term"].as_str().unwrap())
        .collect();
    assert_eq!(rows.first(), Some(&"model"));
    assert_eq!(
        &rows[rows.len() - 4..],
        ["residual", "lack_of_fit", "pure_error", "total"]
    );
    assert!(rows.contains(&"A*B") && rows.contains(&"E^2"));
    for r in v["anova"].as_array().unwrap() {
        for k in ["term", "ss", "df", "ms", "f", "p"] {
            assert!(r.get(k).is_some(), "ANOVA row lacks {k}");
        }
    }
    let coded = v["coefficients_coded"].as_object().unwrap();
    assert!(
        coded.contains_key("intercept") && coded.contains_key("A*B") && coded.contains_key("A^2")
    );
}

#[test]
fn the_coded_model_evaluates_like_the_fit_and_the_actual_equation_agrees() {
    let m = fit();
    let v: Value = serde_json::from_str(&FitReport::new(&m, &[]).to_json()).unwrap();
    let q: CodedQuadratic = serde_json::from_value(v["coded_model"].clone()).unwrap();
    q.validate().unwrap();
    let names = m.factor_names();
    let actual = v["coefficients_actual"].as_object().unwrap();
    for x in [
        [0.0, 0.0, 0.0, 0.0],
        [1.0, -1.0, 0.5, -0.25],
        [-0.7, 0.3, -1.0, 1.0],
    ] {
        let want = m.predict_coded(&x);
        let got = q.eval_coded(&x).unwrap();
        assert!(
            (got - want).abs() <= EVAL_REL_TOL * want.abs(),
            "{got} vs {want}"
        );
        let a: Vec<f64> = x
            .iter()
            .zip(&m.factors)
            .map(|(c, f)| f.coding.decode(*c))
            .collect();
        let poly: f64 = actual
            .iter()
            .map(|(t, c)| c.as_f64().unwrap() * parse_term(t, &names).unwrap().basis(&a))
            .sum();
        assert!(
            (poly - want).abs() <= ACTUAL_REL_TOL * want.abs(),
            "actual-unit equation {poly} vs {want}"
        );
    }
}

#[test]
fn a_report_is_a_coding_file_for_the_next_fit() {
    let m = fit();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("fit.json");
    std::fs::write(&p, FitReport::new(&m, &[]).to_json()).unwrap();
    let c = read_coding_file(&p).unwrap();
    assert_eq!(c.len(), 4);
    for (nc, f) in c.iter().zip(&m.factors) {
        assert_eq!(nc.name, f.name);
        assert_eq!(nc.center, f.coding.center);
        assert_eq!(nc.half_range, f.coding.half_range);
    }
}
