//! `report.md`: the study's figures laid out for reading, with the
//! targets the engine is held to (issue bars, [`TARGETS`]).

use super::{Parity, TableSummary, ALPHA};

/// The targets checked in the report: `(table, Y2 mean |error| %, Y1 mean
/// |error| %)`, table 0 meaning all the runs. Table 7 is the points the
/// construction was not fitted to.
pub const TARGETS: [(u8, Option<f64>, Option<f64>); 2] =
    [(7, Some(10.0), Some(15.0)), (0, Some(10.0), None)];

/// The report's text.
pub(super) fn render(p: &Parity) -> String {
    let mut s = format!(
        "# Parity with the paper's EDEM runs\n\nConstruction: `{}`; packing seeds {:?} per point (our value is the mean over them). Rerun: `fertibond edem-parity` with the same options; the runs are in `campaign/`.\n\n",
        p.construction, p.seeds
    );
    s.push_str(&tables(&p.tables));
    s.push_str(&targets(&p.tables));
    s.push_str(&screening(p));
    s.push_str(&surface(p));
    s.push_str(&points(p));
    s
}

fn name(t: u8) -> String {
    match t {
        0 => "all".into(),
        4 => "4 (Plackett-Burman)".into(),
        6 => "6 (steepest ascent)".into(),
        7 => "7 (Box-Behnken)".into(),
        t => t.to_string(),
    }
}

fn tables(ts: &[TableSummary]) -> String {
    let mut s = String::from("## Errors per table\n\n| table | points | mean abs. Y2 error | largest (point) | Y2 bias | mean abs. Y1 error | largest | Y1 bias | r (Y2) |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for t in ts {
        s.push_str(&format!(
            "| {} | {} | {:.1} % | {:.1} % ({}) | {:+.1} % | {:.1} % | {:.1} % | {:+.1} % | {} |\n",
            name(t.table),
            t.points,
            t.mean_abs_y2_error_pct,
            t.max_abs_y2_error_pct,
            t.worst_y2,
            t.y2_bias_pct,
            t.mean_abs_y1_error_pct,
            t.max_abs_y1_error_pct,
            t.y1_bias_pct,
            t.y2_pearson_r.map_or("-".into(), |r| format!("{r:.3}"))
        ));
    }
    s.push('\n');
    s
}

fn targets(ts: &[TableSummary]) -> String {
    let mut s = String::from(
        "## Targets\n\n| check | measured | target | verdict |\n| --- | --- | --- | --- |\n",
    );
    for (t, y2, y1) in TARGETS {
        let Some(sum) = ts.iter().find(|x| x.table == t) else {
            continue;
        };
        for (what, got, lim) in [
            ("mean abs. Y2 error", sum.mean_abs_y2_error_pct, y2),
            ("mean abs. Y1 error", sum.mean_abs_y1_error_pct, y1),
        ] {
            if let Some(lim) = lim {
                s.push_str(&format!(
                    "| table {}: {what} | {got:.1} % | <= {lim} % | {} |\n",
                    name(t),
                    if got <= lim { "met" } else { "not met" }
                ));
            }
        }
    }
    s.push('\n');
    s
}

fn p_text(p: Option<f64>) -> String {
    match p {
        Some(p) if p < 1e-4 => "<0.0001".into(),
        Some(p) => format!("{p:.4}"),
        None => "-".into(),
    }
}

fn screening(p: &Parity) -> String {
    let Some(rows) = &p.screening else {
        return "## Plackett-Burman (Table 4, Table 5)\n\nNot compared: Table 4 was not run in full.\n\n".into();
    };
    let mut s = format!(
        "## Plackett-Burman (Table 4, Table 5)\n\nFirst-order model of Y2 on the coded A..E, fitted to our Table 4 means and to EDEM's Table 4 by the same engine; significant at p < {ALPHA}.\n\n| factor | ours: coefficient (N) | ours: p | EDEM: coefficient (N) | EDEM: p | Table 5 p | same significance | same sign |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n"
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {:+.2} | {} | {:+.2} | {} | {} | {} | {} |\n",
            r.factor,
            r.ours_coefficient,
            p_text(r.ours_p),
            r.edem_coefficient,
            p_text(r.edem_p),
            r.table5_p.as_deref().unwrap_or("-"),
            if r.same_significance { "yes" } else { "no" },
            if r.same_sign { "yes" } else { "no" }
        ));
    }
    if let Some((a, b)) = p.screening_r2 {
        s.push_str(&format!("\nR^2: ours {a:.4}, EDEM {b:.4}.\n"));
    }
    s.push('\n');
    s
}

fn surface(p: &Parity) -> String {
    let Some(rows) = &p.surface else {
        return "## Box-Behnken (Table 7, Table 8)\n\nNot compared: Table 7 was not run in full.\n\n".into();
    };
    let mut s = String::from("## Box-Behnken (Table 7, Table 8)\n\nFull quadratic of Y2 on the coded A, B, D, E, fitted to our Table 7 means and to EDEM's Table 7 by the same engine.\n\n| term | ours: coefficient (N) | ours: p | EDEM: coefficient (N) | EDEM: p |\n| --- | --- | --- | --- | --- |\n");
    for r in rows {
        s.push_str(&format!(
            "| {} | {:+.3} | {} | {:+.3} | {} |\n",
            r.term,
            r.ours_coefficient,
            p_text(r.ours_p),
            r.edem_coefficient,
            p_text(r.edem_p)
        ));
    }
    if let Some((a, b)) = p.surface_r2 {
        s.push_str(&format!("\nR^2: ours {a:.4}, EDEM {b:.4}.\n"));
    }
    s.push('\n');
    s
}

fn points(p: &Parity) -> String {
    let mut s = String::from("## Per point\n\n| point | A | B | C | D | E (mm) | EDEM Y1 (mm) | ours Y1 | error | EDEM Y2 (N) | ours Y2 (sd) | error | runs (no peak) |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    let o = |v: Option<f64>, d: usize| v.map_or("-".to_string(), |v| format!("{v:.d$}"));
    for r in &p.points {
        let f = r.factors;
        s.push_str(&format!(
            "| {} | {:.3e} | {:.3e} | {:.2e} | {:.2e} | {} | {} | {} | {} % | {} | {} ({}) | {} % | {} ({}) |\n",
            r.label,
            f[0],
            f[1],
            f[2],
            f[3],
            f[4],
            r.y1_edem_mm,
            o(r.y1_mm, 2),
            o(r.y1_error_pct, 1),
            r.y2_edem_n,
            o(r.y2_n, 1),
            o(r.y2_sd_n, 1),
            o(r.y2_error_pct, 1),
            r.runs_ok,
            r.runs_without_peak
        ));
    }
    s
}
