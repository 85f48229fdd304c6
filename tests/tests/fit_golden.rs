//! Cross-checks against golden values that statsmodels computed once
//! (`tests/golden/make_golden.py`, committed next to the values) for a
//! 3-factor and a 5-factor design with synthetic responses.

use std::path::PathBuf;

use fertibond::fit::{fit_csv_full, FitSettings, ModelKind};
use serde_json::Value;

/// Relative tolerance on sums of squares, coefficients and statistics: both
/// sides are double-precision least squares (QR here, pseudo-inverse in
/// statsmodels) on well-conditioned coded designs.
const REL_TOL: f64 = 1e-9;
/// Absolute tolerance on p values (distribution tails from statrs vs scipy).
const P_TOL: f64 = 1e-9;

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("golden")
}

fn close(what: &str, got: f64, want: f64) {
    let tol = REL_TOL * want.abs().max(1e-6);
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got:.12e}, statsmodels {want:.12e}"
    );
}

fn num(v: &Value, k: &str) -> f64 {
    v[k].as_f64().unwrap_or_else(|| panic!("golden key {k}"))
}

#[test]
fn fits_match_statsmodels() {
    let text = std::fs::read_to_string(golden_dir().join("fit_golden.json")).unwrap();
    let g: Value = serde_json::from_str(&text).unwrap();
    let cases = g["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let factors: Vec<&str> = c["factors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f.as_str().unwrap())
            .collect();
        let model = match c["model"].as_str().unwrap() {
            "linear" => ModelKind::Linear,
            "interactions" => ModelKind::Interactions,
            _ => ModelKind::Quadratic,
        };
        let path = golden_dir().join(c["data"].as_str().unwrap());
        let m = fit_csv_full(
            &path,
            c["response"].as_str().unwrap(),
            &factors,
            &FitSettings::new(model),
        )
        .unwrap();
        assert_eq!(m.stats.runs as f64, num(c, "runs"), "{name}");
        let coefs = c["coefficients_coded"].as_object().unwrap();
        assert_eq!(coefs.len(), m.coefficients.len(), "{name}: term count");
        for co in &m.coefficients {
            let t = &co.name;
            close(
                &format!("{name} coef {t}"),
                co.estimate,
                coefs[t].as_f64().unwrap(),
            );
            close(
                &format!("{name} se {t}"),
                co.std_error,
                c["std_errors"][t].as_f64().unwrap(),
            );
            close(
                &format!("{name} t {t}"),
                co.t.unwrap(),
                c["t"][t].as_f64().unwrap(),
            );
            let p = co.p.unwrap();
            assert!(
                (p - c["p"][t].as_f64().unwrap()).abs() <= P_TOL,
                "{name} p {t}: {p}"
            );
        }
        for row in c["anova"].as_array().unwrap() {
            let t = row["term"].as_str().unwrap();
            let r = m
                .anova_row(t)
                .unwrap_or_else(|| panic!("{name}: no ANOVA row {t}"));
            close(&format!("{name} SS {t}"), r.ss, num(row, "ss"));
            close(&format!("{name} F {t}"), r.f.unwrap(), num(row, "f"));
            assert!(
                (r.p.unwrap() - num(row, "p")).abs() <= P_TOL,
                "{name} p {t}"
            );
        }
        let row = |t: &str| {
            m.anova_row(t)
                .unwrap_or_else(|| panic!("{name}: no row {t}"))
        };
        close(
            &format!("{name} model SS"),
            row("model").ss,
            num(c, "model_ss"),
        );
        assert_eq!(row("model").df as f64, num(c, "model_df"));
        close(
            &format!("{name} model F"),
            row("model").f.unwrap(),
            num(c, "model_f"),
        );
        assert!((row("model").p.unwrap() - num(c, "model_p")).abs() <= P_TOL);
        close(
            &format!("{name} residual"),
            row("residual").ss,
            num(c, "residual_ss"),
        );
        assert_eq!(row("residual").df as f64, num(c, "residual_df"));
        close(
            &format!("{name} pure error"),
            row("pure_error").ss,
            num(c, "pure_error_ss"),
        );
        assert_eq!(row("pure_error").df as f64, num(c, "pure_error_df"));
        close(
            &format!("{name} lack of fit"),
            row("lack_of_fit").ss,
            num(c, "lack_of_fit_ss"),
        );
        assert_eq!(row("lack_of_fit").df as f64, num(c, "lack_of_fit_df"));
        close(
            &format!("{name} LOF F"),
            row("lack_of_fit").f.unwrap(),
            num(c, "lack_of_fit_f"),
        );
        assert!((row("lack_of_fit").p.unwrap() - num(c, "lack_of_fit_p")).abs() <= P_TOL);
        close(
            &format!("{name} total"),
            row("total").ss,
            num(c, "total_ss"),
        );
        let s = &m.stats;
        close(&format!("{name} R2"), s.r2, num(c, "r2"));
        close(&format!("{name} adj R2"), s.adj_r2, num(c, "adj_r2"));
        close(&format!("{name} PRESS"), s.press.unwrap(), num(c, "press"));
        close(
            &format!("{name} pred R2"),
            s.pred_r2.unwrap(),
            num(c, "pred_r2"),
        );
        close(
            &format!("{name} adeq precision"),
            s.adeq_precision.unwrap(),
            num(c, "adeq_precision"),
        );
        close(
            &format!("{name} CV"),
            s.cv_percent.unwrap(),
            num(c, "cv_percent"),
        );
    }
}
