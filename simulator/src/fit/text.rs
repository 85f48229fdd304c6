//! The fit's text report (what `fertibond fit` prints): the ANOVA and the
//! equations laid out like Design-Expert's, the terms removed by
//! reduction and the target solution. The JSON report is [`super::FitReport`].

use super::model::FittedModel;
use super::reduce::Removed;
use super::solve::TargetSolution;
use super::terms::term_name;

/// A p value as Design-Expert prints it.
fn fmt_p(p: Option<f64>) -> String {
    match p {
        None => String::new(),
        Some(p) if p < 1e-4 => "< 0.0001".into(),
        Some(p) => format!("{p:.4}"),
    }
}

/// A value to 4 decimals, or in exponent form outside [1e-3, 1e6).
fn fmt_g(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || (1e-3..1e6).contains(&a) {
        format!("{v:.4}")
    } else {
        format!("{v:.4e}")
    }
}

/// The ANOVA table, fit statistics, coefficients, the final equations in
/// coded and actual factors and the coding, laid out like Design-Expert's
/// (`label` names the model: `quadratic`, `reduced quadratic`, ...).
pub fn anova_text(m: &FittedModel, label: &str) -> String {
    let mut s = anova_table(m, label);
    s.push_str(&statistics_block(m));
    s.push_str(&coefficient_table(m));
    s.push_str(&equations(m));
    s
}

/// The header and the ANOVA rows, with Design-Expert's verdict on the model
/// and the lack of fit.
fn anova_table(m: &FittedModel, label: &str) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Response: {} ({} runs, file {})",
        m.response,
        m.stats.runs,
        m.source.display()
    );
    let _ = writeln!(
        s,
        "ANOVA for {label} model (Type III partial sums of squares)"
    );
    let _ = writeln!(
        s,
        "{:<14} {:>14} {:>4} {:>14} {:>10} {:>10}",
        "Source", "Sum of Squares", "df", "Mean Square", "F-value", "p-value"
    );
    for r in &m.anova {
        let (name, indent) = match r.term.as_str() {
            "model" => ("Model".to_string(), ""),
            "residual" => ("Residual".to_string(), ""),
            "lack_of_fit" => ("Lack of Fit".to_string(), "  "),
            "pure_error" => ("Pure Error".to_string(), "  "),
            "total" => ("Cor Total".to_string(), ""),
            t => (format!("{}-{t}", ""), "  "),
        };
        let name = format!("{indent}{}", name.trim_start_matches('-'));
        let verdict = match (r.term.as_str(), r.p) {
            ("model" | "lack_of_fit", Some(p)) if p < 0.05 => "significant",
            ("model" | "lack_of_fit", Some(_)) => "not significant",
            _ => "",
        };
        let _ = writeln!(
            s,
            "{:<14} {:>14} {:>4} {:>14} {:>10} {:>10}  {}",
            name,
            fmt_g(r.ss),
            r.df,
            r.ms.map(fmt_g).unwrap_or_default(),
            r.f.map(|f| format!("{f:.2}")).unwrap_or_default(),
            fmt_p(r.p),
            verdict
        );
    }
    s
}

/// The fit statistics, two columns as Design-Expert prints them.
fn statistics_block(m: &FittedModel) -> String {
    use std::fmt::Write;
    let st = &m.stats;
    let opt = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.4}"));
    let mut s = String::from("\n");
    let summary = [
        (
            "Std. Dev.",
            fmt_g(st.std_dev),
            "R²",
            format!("{:.4}", st.r2),
        ),
        (
            "Mean",
            fmt_g(st.mean),
            "Adjusted R²",
            format!("{:.4}", st.adj_r2),
        ),
        (
            "C.V. %",
            opt(st.cv_percent),
            "Predicted R²",
            opt(st.pred_r2),
        ),
        (
            "PRESS",
            opt(st.press),
            "Adeq Precision",
            opt(st.adeq_precision),
        ),
    ];
    for (left, left_value, right, right_value) in summary {
        let _ = writeln!(
            s,
            "{left:<10} {left_value:>12}   {right:<15} {right_value:>10}"
        );
    }
    s
}

/// The coefficients (coded units) with their inference.
fn coefficient_table(m: &FittedModel) -> String {
    use std::fmt::Write;
    let mut s = String::from("\n");
    let _ = writeln!(
        s,
        "{:<12} {:>14} {:>14} {:>10} {:>10} {:>8}",
        "Coefficient", "Estimate", "Std. Error", "t", "p", "VIF"
    );
    for c in &m.coefficients {
        let _ = writeln!(
            s,
            "{:<12} {:>14} {:>14} {:>10} {:>10} {:>8}",
            c.name,
            fmt_g(c.estimate),
            fmt_g(c.std_error),
            c.t.map(|t| format!("{t:.3}")).unwrap_or_default(),
            fmt_p(c.p),
            c.vif.map(|v| format!("{v:.3}")).unwrap_or_default()
        );
    }
    s
}

/// The final equations in coded and in actual factors, and the coding.
fn equations(m: &FittedModel) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let names = m.factor_names();
    let eq = |coefs: Vec<(fertibond_predictor::Term, f64)>, sci: bool| -> String {
        coefs
            .iter()
            .map(|(t, v)| {
                let n = term_name(*t, &names);
                let c = if sci || !(1e-3..1e6).contains(&v.abs()) {
                    format!("{v:+.6e}")
                } else {
                    format!("{v:+.4}")
                };
                if n == "intercept" {
                    c
                } else {
                    format!("{c} * {n}")
                }
            })
            .collect::<Vec<_>>()
            .join("\n    ")
    };
    let _ = writeln!(
        s,
        "\nFinal equation in terms of coded factors:\n  {} =\n    {}",
        m.response,
        eq(
            m.coefficients
                .iter()
                .map(|c| (c.term, c.estimate))
                .collect(),
            false
        )
    );
    let _ = writeln!(
        s,
        "\nFinal equation in terms of actual factors:\n  {} =\n    {}",
        m.response,
        eq(m.actual_coefficients(), true)
    );
    let _ = writeln!(s, "\nCoding (coded = (actual - center) / half_range):");
    for f in &m.factors {
        let _ = writeln!(
            s,
            "  {:<6} column {:<20} center {:<12} half_range {}",
            f.name,
            f.column,
            fmt_g(f.coding.center),
            fmt_g(f.coding.half_range)
        );
    }
    s
}

/// The terms removed by backward elimination at `alpha` out, with their p
/// values.
pub fn removed_text(removed: &[Removed], alpha: f64) -> String {
    let mut s = format!("\nRemoved by backward elimination (alpha out {alpha}):\n");
    for r in removed {
        s.push_str(&format!("  {:<8} p = {:.4}\n", r.term, r.p));
    }
    s
}

/// The factor settings that reach the target response `target`.
pub fn target_text(m: &FittedModel, target: f64, sol: &TargetSolution) -> String {
    let mut s = format!(
        "\nTarget {target}: predicted {:.6} at (closest to the design centre, coded distance {:.4}):\n",
        sol.predicted, sol.distance
    );
    for ((f, c), a) in m.factors.iter().zip(&sol.coded).zip(&sol.actual) {
        s.push_str(&format!(
            "  {:<6} coded {:>9.5}  actual {}\n",
            f.name,
            c,
            fmt_g(*a)
        ));
    }
    s
}
