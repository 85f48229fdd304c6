//! Fits the paper's Table 4 (Plackett-Burman, main effects in A-E) and
//! Table 7 (Box-Behnken, full quadratic in A, B, D, E) and compares every
//! printed cell of Tables 5 and 8 with a tolerance set by its printed
//! rounding. Cells the printed data cannot reproduce are listed with the
//! reason (see `data/PAPER_ERRATA.md`), and each listed reason is itself
//! tested: the cell must really disagree with the printed data, and the
//! explanation must reproduce it.

use std::path::{Path, PathBuf};

use fertibond::fit::{fit_csv_full, FitSettings, FittedModel, ModelKind, RunData};
use fertibond_predictor::Term;
use fertibond_validation::data_file;

/// A printed cell: the text, its value and the half-unit of its last
/// printed digit (the rounding tolerance).
#[derive(Debug, Clone)]
struct Printed {
    text: String,
    value: f64,
    /// "<0.0001": the computed value must be below `value`.
    below: bool,
    /// Half a unit in the last printed digit.
    half_ulp: f64,
}

fn parse_printed(s: &str) -> Option<Printed> {
    let t = s.trim().trim_end_matches('*');
    if t.is_empty() {
        return None;
    }
    let (below, num) = match t.strip_prefix('<') {
        Some(r) => (true, r),
        None => (false, t),
    };
    // The paper pads every cell with zeros to a fixed number of decimals
    // ("54.6100" for 54.6133), so trailing zeros carry no information.
    let decimals = num
        .split_once('.')
        .map_or(0, |(_, d)| d.trim_end_matches('0').len());
    Some(Printed {
        text: s.trim().to_string(),
        value: num.parse().ok()?,
        below,
        half_ulp: 0.5 * 10f64.powi(-(decimals as i32)),
    })
}

/// Relative slack added to the rounding tolerance for the floating-point
/// path (the data are exact decimals; this only absorbs round-off).
const FP_SLACK: f64 = 1e-9;

/// Whether `computed` rounds to the printed cell.
fn matches(p: &Printed, computed: f64) -> bool {
    if p.below {
        return computed < p.value;
    }
    (computed - p.value).abs() <= p.half_ulp * (1.0 + FP_SLACK) + FP_SLACK * p.value.abs()
}

/// The computed value of a printed (row, column) cell, e.g. ("AB", "SS").
fn computed(m: &FittedModel, source: &str, stat: &str) -> Option<f64> {
    let s = &m.stats;
    match source {
        "R2" => return Some(s.r2),
        "Adjusted R2" => return Some(s.adj_r2),
        "Predicted R2" => return s.pred_r2,
        "Adeq precision" => return s.adeq_precision,
        "CV" => return s.cv_percent,
        _ => {}
    }
    let term = match source {
        "model" => "model".to_string(),
        "Residual" => "residual".to_string(),
        "Lack of fit" => "lack_of_fit".to_string(),
        "Pure error" => "pure_error".to_string(),
        "Total" => "total".to_string(),
        t if t.len() == 2 && t.ends_with('2') => format!("{}^2", &t[..1]),
        t if t.len() == 2 => format!("{}*{}", &t[..1], &t[1..]),
        t => t.to_string(),
    };
    let row = m.anova_row(&term)?;
    match stat {
        "SS" => Some(row.ss),
        "df" => Some(row.df as f64),
        "MS" => row.ms,
        "F" => row.f,
        "p" => row.p,
        _ => None,
    }
}

/// Every printed cell of a paper ANOVA table for `response` (`Y1`/`Y2`):
/// (source, stat, printed).
fn printed_cells(table: &Path, response: &str) -> Vec<(String, String, Printed)> {
    let mut rdr = csv::Reader::from_path(table).expect("paper table");
    let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    let mut out = Vec::new();
    for rec in rdr.records() {
        let rec = rec.unwrap();
        let source = rec[0].to_string();
        for (h, cell) in header.iter().zip(rec.iter()).skip(1) {
            let Some((resp, stat)) = h.split_once('_') else {
                continue;
            };
            if resp != response {
                continue;
            }
            if let Some(p) = parse_printed(cell) {
                // Fit statistics are printed in the first column only.
                let stat = if stat == "SS" && computed_is_stat(&source) {
                    "value"
                } else {
                    stat
                };
                out.push((source.clone(), stat.to_string(), p));
            }
        }
    }
    out
}

fn computed_is_stat(source: &str) -> bool {
    matches!(
        source,
        "R2" | "Adjusted R2" | "Predicted R2" | "Adeq precision" | "CV"
    )
}

/// The cells that do not round to the printed value: (source, stat, printed, computed).
fn mismatches(
    m: &FittedModel,
    cells: &[(String, String, Printed)],
) -> Vec<(String, String, String, f64)> {
    let mut bad = Vec::new();
    for (source, stat, p) in cells {
        let c = computed(m, source, stat).unwrap_or(f64::NAN);
        if !matches(p, c) {
            bad.push((source.clone(), stat.clone(), p.text.clone(), c));
        }
    }
    bad
}

fn fit_file(path: &Path, response: &str, factors: &[&str], model: ModelKind) -> FittedModel {
    fit_csv_full(path, response, factors, &FitSettings::new(model)).expect("fit")
}

fn fit_data(data: &RunData, model: ModelKind) -> FittedModel {
    FitSettings::new(model).fit(data).expect("fit")
}

fn table(name: &str) -> PathBuf {
    data_file(&format!("paper-simulation/{name}"))
}

/// Loads truncated (toward zero) to 0.1 N, the explanation of Table 8's Y2.
fn truncated_to_tenth(v: f64) -> f64 {
    // The printed loads have two decimals: scale, nudge off representation
    // error, truncate.
    (v * 10.0 + 1e-7).trunc() / 10.0
}

const PB: &str = "table4_pb_runs.csv";
const BBD: &str = "table7_bbd_runs.csv";
const T5: &str = "table5_pb_anova_paper.csv";
const T8: &str = "table8_bbd_anova_paper.csv";
const PB_FACTORS: [&str; 5] = ["A", "B", "C", "D", "E"];
const BBD_FACTORS: [&str; 4] = ["A", "B", "D", "E"];

fn data(file: &str, response: &str, factors: &[&str]) -> RunData {
    RunData::read_csv(&table(file), response, factors).expect("paper table")
}

fn with_loads(mut d: RunData, f: impl Fn(f64) -> f64) -> RunData {
    d.y.iter_mut().for_each(|v| *v = f(*v));
    d
}

fn keys(bad: &[(String, String, String, f64)]) -> Vec<(String, String)> {
    bad.iter().map(|b| (b.0.clone(), b.1.clone())).collect()
}

fn owned(v: &[(&str, &str)]) -> Vec<(String, String)> {
    v.iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect()
}

/// Printed typos in Table 8's Y2 columns that no data can reproduce (see
/// `typos_in_table8_contradict_the_table_itself`).
const TABLE8_Y2_TYPOS: [(&str, &str); 2] = [("A", "p"), ("Total", "SS")];

#[test]
fn table5_y1_every_cell_is_reproduced_from_the_printed_data() {
    let m = fit_file(&table(PB), "Y1", &PB_FACTORS, ModelKind::Linear);
    let cells = printed_cells(&table(T5), "Y1");
    assert_eq!(cells.len(), 35, "Table 5 prints 35 Y1 cells");
    let bad = mismatches(&m, &cells);
    assert!(bad.is_empty(), "cells not reproduced: {bad:#?}");
}

#[test]
fn table8_y1_every_cell_is_reproduced_from_the_printed_data() {
    let m = fit_file(&table(BBD), "Y1", &BBD_FACTORS, ModelKind::Quadratic);
    let cells = printed_cells(&table(T8), "Y1");
    assert_eq!(cells.len(), 90, "Table 8 prints 90 Y1 cells");
    let bad = mismatches(&m, &cells);
    assert!(bad.is_empty(), "cells not reproduced: {bad:#?}");
}

#[test]
fn table8_y2_is_not_reproduced_from_the_printed_loads() {
    let m = fit_data(&data(BBD, "Y2", &BBD_FACTORS), ModelKind::Quadratic);
    let bad = keys(&mismatches(&m, &printed_cells(&table(T8), "Y2")));
    // The interaction sums of squares of a Box-Behnken design are
    // (contrast)²/4 with contrasts of the loads; from the printed loads they
    // are 0.2809, 0.4096, 2.2350, 1.6641, 3.2041, not the printed 0.3025,
    // 0.4225, 2.25, 1.69, 3.24 (squares of multiples of 0.05).
    for cell in [
        ("AB", "SS"),
        ("AD", "SS"),
        ("BD", "SS"),
        ("BE", "SS"),
        ("DE", "SS"),
    ] {
        assert!(
            bad.contains(&(cell.0.into(), cell.1.into())),
            "{cell:?} unexpectedly reproduced"
        );
    }
    assert_eq!(bad.len(), 64, "cells that differ: {bad:?}");
}

#[test]
fn table8_y2_is_reproduced_from_loads_truncated_to_a_tenth_of_a_newton() {
    let cells = printed_cells(&table(T8), "Y2");
    let trunc = fit_data(
        &with_loads(data(BBD, "Y2", &BBD_FACTORS), truncated_to_tenth),
        ModelKind::Quadratic,
    );
    let bad = keys(&mismatches(&trunc, &cells));
    assert_eq!(
        bad,
        owned(&TABLE8_Y2_TYPOS),
        "with truncated loads only the typos remain"
    );
    // Truncation, not rounding: rounding to 0.1 N gives the same linear and
    // interaction rows but misses the squares, residual and statistics.
    let round = fit_data(
        &with_loads(data(BBD, "Y2", &BBD_FACTORS), |v| (v * 10.0).round() / 10.0),
        ModelKind::Quadratic,
    );
    let bad_round = keys(&mismatches(&round, &cells));
    for cell in [
        ("A2", "SS"),
        ("Residual", "SS"),
        ("Adeq precision", "value"),
    ] {
        assert!(
            bad_round.contains(&owned(&[cell])[0]),
            "{cell:?} reproduced by rounding too"
        );
    }
    // Whole newtons reproduce far less.
    let whole = fit_data(
        &with_loads(data(BBD, "Y2", &BBD_FACTORS), f64::trunc),
        ModelKind::Quadratic,
    );
    assert!(mismatches(&whole, &cells).len() > 40);
    // The adequate precision is the sharpest witness: 34.1108 printed.
    let ap = trunc.stats.adeq_precision.unwrap();
    assert!((ap - 34.1108).abs() < 5e-5, "adequate precision {ap}");
}

#[test]
fn typos_in_table8_contradict_the_table_itself() {
    // A's p for Y2 is printed 0.0251 beside F = 42.99 on (1, 14) df.
    let p = fertibond::fit::f_test_p(42.99, 1, 14).unwrap();
    assert!(p < 1e-4, "p of F = 42.99 is {p}");
    // The total is printed 1340.0000 although model + residual = 1322.80 + 17.78.
    assert!((1322.80f64 + 17.78 - 1340.0).abs() > 0.5);
    // The prose gives the Y2 model F as 72.94; the table and the fit say 74.38.
    let trunc = fit_data(
        &with_loads(data(BBD, "Y2", &BBD_FACTORS), truncated_to_tenth),
        ModelKind::Quadratic,
    );
    let fm = trunc.anova_row("model").unwrap().f.unwrap();
    assert!(
        (fm - 74.38).abs() < 0.005 && (fm - 72.94).abs() > 1.0,
        "model F {fm}"
    );
}

#[test]
fn significance_stars_follow_p_below_005_except_the_listed_ones() {
    // Listed exception: Table 8 Y1 A (p 0.6919 printed with a star).
    let mut wrong = Vec::new();
    for (t, r) in [(T5, "Y1"), (T5, "Y2"), (T8, "Y1"), (T8, "Y2")] {
        for (source, stat, p) in printed_cells(&table(t), r) {
            if stat != "p" {
                continue;
            }
            let starred = p.text.ends_with('*');
            if starred != (p.value < 0.05 || p.below) {
                wrong.push(format!("{t} {r} {source}"));
            }
        }
    }
    assert_eq!(wrong, vec![format!("{T8} Y1 A")]);
}

/// A way of reading a printed load.
type LoadReading = fn(f64) -> f64;

/// Table 5's Y2 columns against simple readings of Table 4's loads.
#[test]
fn table5_y2_is_not_reproduced_by_any_reading_of_the_loads_tested() {
    let cells = printed_cells(&table(T5), "Y2");
    let hypotheses: [(&str, LoadReading); 5] = [
        ("as printed", |v| v),
        ("truncated to 0.1 N", truncated_to_tenth),
        ("rounded to 0.1 N", |v| (v * 10.0).round() / 10.0),
        ("truncated to 1 N", f64::trunc),
        ("rounded to 1 N", f64::round),
    ];
    for (name, f) in hypotheses {
        let m = fit_data(
            &with_loads(data(PB, "Y2", &PB_FACTORS), f),
            ModelKind::Linear,
        );
        let bad = keys(&mismatches(&m, &cells));
        // (Rounding to whole newtons happens to give B's 546.75 = 81²/12.)
        assert!(bad.len() >= 10, "{name}: only {bad:?} differ");
        for cell in [("A", "SS"), ("Total", "SS")] {
            assert!(
                bad.contains(&owned(&[cell])[0]),
                "{name}: {cell:?} reproduced"
            );
        }
    }
    // The printed table is self-consistent (the PB design is orthogonal, so
    // the model SS is the sum of the factor SS, and total = model + residual)
    // and so comes from other loads than Table 4 prints.
    let ss = [105.61, 546.75, 35.36, 733.20, 1981.47];
    assert!((ss.iter().sum::<f64>() - 3402.40).abs() < 0.05);
    assert!((3402.40f64 + 41.31 - 3443.71).abs() < 0.005);
    // With the loads as printed (untruncated), no single misprinted load
    // explains it: changing run i's load by δ changes every factor contrast
    // c_j by ±δ, but the printed sums of squares need contrast changes of
    // unequal size. (With the loads truncated to 0.1 N, one change does:
    // see the next test.)
    let d = data(PB, "Y2", &PB_FACTORS);
    let m = fit_data(&d, ModelKind::Linear);
    let dc: Vec<f64> = ["A", "B", "C", "D", "E"]
        .iter()
        .zip(ss)
        .map(|(t, s)| {
            let c = m.coded(fertibond::fit::parse_term(t, &m.factor_names()).unwrap()) * 12.0;
            c.signum() * (12.0 * s).sqrt() - c
        })
        .collect();
    let spread = dc.iter().map(|v| v.abs()).fold(0.0, f64::max)
        - dc.iter().map(|v| v.abs()).fold(f64::INFINITY, f64::min);
    // Printed SS carry two decimals: contrasts are then known to ±0.001.
    assert!(spread > 0.1, "contrast changes {dc:?}");
}

/// The printed PB effect signs (Section 3.1) against Table 4.
#[test]
fn pb_effect_signs_in_the_prose_contradict_table4_for_y1() {
    let y1 = fit_file(&table(PB), "Y1", &PB_FACTORS, ModelKind::Linear);
    let names = y1.factor_names();
    let b = |m: &FittedModel, t: &str| m.coded(fertibond::fit::parse_term(t, &names).unwrap());
    // Prose: "B and E have a positive effect ..., while D has a negative effect" on Y1.
    assert!(b(&y1, "B") < 0.0 && b(&y1, "E") < 0.0 && b(&y1, "D") > 0.0);
    // Prose for Y2: "E, D, A and C having a positive effect": true (and B negative).
    let y2 = fit_file(&table(PB), "Y2", &PB_FACTORS, ModelKind::Linear);
    for t in ["A", "C", "D", "E"] {
        assert!(b(&y2, t) > 0.0, "{t}");
    }
    assert!(b(&y2, "B") < 0.0);
    // The stated rankings by significance hold: Y1 B, D, E, C, A; Y2 E, D, B, A, C.
    for (m, order) in [
        (&y1, ["B", "D", "E", "C", "A"]),
        (&y2, ["E", "D", "B", "A", "C"]),
    ] {
        let ss: Vec<f64> = order.iter().map(|t| m.anova_row(t).unwrap().ss).collect();
        assert!(ss.windows(2).all(|w| w[0] > w[1]), "{order:?}: {ss:?}");
    }
}

/// Whether `value` rounds to `printed`, which shows `digits` significant
/// digits: within half a unit of the last printed digit.
fn agrees(printed: f64, digits: u32, value: f64) -> bool {
    let last = 10f64.powf(printed.abs().log10().floor() - (digits as f64 - 1.0));
    (value - printed).abs() <= 0.5 * last * (1.0 + FP_SLACK)
}

fn actual(m: &FittedModel) -> Vec<(Term, f64)> {
    m.actual_coefficients()
}

fn actual_of(m: &FittedModel, name: &str) -> f64 {
    let names = m.factor_names();
    let t = fertibond::fit::parse_term(name, &names).unwrap();
    actual(m)
        .into_iter()
        .find(|(x, _)| *x == t)
        .map_or(0.0, |x| x.1)
}

#[test]
fn equation_9_matches_the_y1_fit_except_the_missing_e_squared() {
    let m = fit_file(&table(BBD), "Y1", &BBD_FACTORS, ModelKind::Quadratic);
    // (term, printed coefficient, printed significant digits)
    let printed: [(&str, f64, u32); 14] = [
        ("intercept", 1.79, 3),
        ("A", -3.33e-12, 3),
        ("B", 1.36e-11, 3),
        ("D", 1.03e-6, 3),
        ("E", -13.27, 4),
        ("A*B", 9.30e-23, 3),
        ("A*D", -1.49e-18, 3),
        ("A*E", 1.49e-11, 3),
        ("B*D", -1.04e-17, 3),
        ("B*E", -8.68e-11, 3),
        ("D*E", 5.56e-7, 3),
        ("A^2", 4.52e-23, 3),
        ("B^2", 3.87e-22, 3),
        ("D^2", -1.07e-13, 3),
    ];
    let mut off = Vec::new();
    for (t, p, d) in printed {
        let v = actual_of(&m, t);
        if !agrees(p, d, v) {
            off.push(format!("{t}: printed {p}, fit {v:.5e}"));
        }
    }
    // E is printed -13.27 where the fit gives -13.28 (-13.2778): a rounding
    // slip in the last digit.
    assert_eq!(off.len(), 1, "{off:#?}");
    assert!(off[0].starts_with("E:"), "{off:#?}");
    let e = actual_of(&m, "E");
    assert!((e - -13.27).abs() < 0.01, "E {e}");
    // Eq. 9 omits E², whose coefficient is far from negligible.
    let e2 = actual_of(&m, "E^2");
    assert!(e2.abs() > 10.0, "E^2 {e2}");
}

#[test]
fn equation_10_matches_the_truncated_y2_fit_except_its_typos() {
    let m = fit_data(
        &with_loads(data(BBD, "Y2", &BBD_FACTORS), truncated_to_tenth),
        ModelKind::Quadratic,
    );
    let printed: [(&str, f64, u32); 15] = [
        ("intercept", 80.26, 4),
        ("A", -1.52e-10, 3),
        ("B", -5.22e-10, 3),
        ("D", 1.2e-5, 2),
        ("E", -3.32, 3),
        ("A*B", 1.02e-20, 3),
        ("A*D", 9.67e-17, 3),
        ("A*E", 2.97e-9, 3),
        ("B*D", -2.6e-16, 2),
        ("B*E", -4.51e-9, 3),
        ("D*E", 5e-5, 1), // printed as "CE": C is not a Box-Behnken factor
        ("A^2", 6.48e-21, 3),
        ("B^2", 4.19e-20, 3),
        ("D^2", -1.9e12, 2),
        ("E^2", 642.59, 5),
    ];
    let mut off = Vec::new();
    for (t, p, d) in printed {
        let v = actual_of(&m, t);
        if !agrees(p, d, v) {
            off.push(t.to_string());
        }
    }
    // A*E is printed 2.97e-9 for 2.976e-9 (truncated rather than rounded).
    assert_eq!(off, vec!["A", "E", "A*E", "D^2"], "coefficients off");
    let a = actual_of(&m, "A");
    assert!(
        (a / -1.52e-9 - 1.0).abs() < 0.005,
        "A {a}: printed 1.52e-10, one decade off"
    );
    let e = actual_of(&m, "E");
    assert!((e / -323.3 - 1.0).abs() < 0.001, "E {e}: printed -3.32");
    let ae = actual_of(&m, "A*E");
    assert!((ae - 2.97e-9).abs() < 0.01e-9, "A*E {ae}");
    let d2 = actual_of(&m, "D^2");
    assert!(
        (d2 / -1.9e-12 - 1.0).abs() < 0.01,
        "D^2 {d2}: printed -1.9e12, exponent sign lost"
    );
}

#[test]
fn equation_11_is_equation_10_with_terms_struck_out_not_a_refit() {
    let d = with_loads(data(BBD, "Y2", &BBD_FACTORS), truncated_to_tenth);
    let full = fit_data(&d, ModelKind::Quadratic);
    // Eq. 11 keeps Eq. 10's intercept and A, B, D, E, E² coefficients, but
    // in actual units the interaction and square terms feed the linear
    // coefficients: dropping them without refitting moves the surface.
    // Evaluate Eq. 11 (with A and E corrected as in Eq. 10) at the centre.
    let c = [3.36e10, 2.24e10, 3.6e6, 0.30];
    let eq11 = |a: f64, b: f64, dd: f64, e: f64| {
        80.26 - 1.525e-9 * a - 5.22e-10 * b + 1.2e-5 * dd - 323.3 * e + 642.59 * e * e
    };
    let at_centre = eq11(c[0], c[1], c[2], c[3]);
    let fitted_centre = full.predict_coded(&[0.0; 4]);
    assert!(
        (at_centre - 21.37).abs() < 0.005,
        "Eq. 11 at the centre: {at_centre}"
    );
    assert!(
        (fitted_centre - 78.06).abs() < 0.005,
        "fit at the centre: {fitted_centre}"
    );
    // The reduced model the paper describes (significant terms, p < 0.05)
    // keeps B² (p = 0.047) and drops E² (p = 0.21), unlike Eq. 11.
    let b2 = full.anova_row("B^2").unwrap().p.unwrap();
    let e2 = full.anova_row("E^2").unwrap().p.unwrap();
    assert!(b2 < 0.05 && e2 > 0.05, "B^2 p {b2}, E^2 p {e2}");
}

/// Table 4's loads as the paper's software must have read them: truncated
/// to 0.1 N, and run 9's load as 60.0 N instead of the printed 60.21 N
/// (run 5's 60.02 N truncates to 60.0 N: a value read from the wrong row).
fn pb_loads_as_read(d: RunData) -> RunData {
    let mut d = with_loads(d, truncated_to_tenth);
    // Run 9 is the ninth data row (line 10 of the file).
    let i = d.lines.iter().position(|&l| l == 10).expect("run 9");
    assert!((d.y[i] - 60.2).abs() < 1e-9, "run 9 truncated is 60.2");
    d.y[i] = 60.0;
    d
}

#[test]
fn table5_y2_is_reproduced_from_loads_truncated_to_a_tenth_with_run_9_at_60_newtons() {
    let cells = printed_cells(&table(T5), "Y2");
    assert_eq!(cells.len(), 35);
    let m = fit_data(
        &pb_loads_as_read(data(PB, "Y2", &PB_FACTORS)),
        ModelKind::Linear,
    );
    let bad = mismatches(&m, &cells);
    assert!(bad.is_empty(), "cells not reproduced: {bad:#?}");
    // Each half of the explanation alone fails: truncation alone (tested
    // above), and run 9 at 60.0 N with the other loads as printed.
    let mut d = data(PB, "Y2", &PB_FACTORS);
    let i = d.lines.iter().position(|&l| l == 10).unwrap();
    d.y[i] = 60.0;
    let half = fit_data(&d, ModelKind::Linear);
    assert!(mismatches(&half, &cells).len() > 10);
}

#[test]
fn backward_elimination_of_the_truncated_y2_model_keeps_a_b_d_e_and_b_squared() {
    let d = with_loads(data(BBD, "Y2", &BBD_FACTORS), truncated_to_tenth);
    let (m, removed) =
        fertibond::fit::reduce(&FitSettings::new(ModelKind::Quadratic), &d, 0.05, true).unwrap();
    let kept: Vec<String> = m.coefficients.iter().map(|c| c.name.clone()).collect();
    assert_eq!(kept, ["intercept", "A", "B", "D", "E", "B^2"]);
    assert_eq!(removed.len(), 9);
    // Each removal had p above alpha out, and every kept term is below it.
    assert!(removed.iter().all(|r| r.p > 0.05));
    assert!(m.coefficients.iter().skip(1).all(|c| c.p.unwrap() < 0.05));
    // Numbers quoted in PAPER_ERRATA.md.
    assert!((m.stats.r2 - 0.9751).abs() < 5e-5, "R² {}", m.stats.r2);
    assert!((m.stats.adj_r2 - 0.9696).abs() < 5e-5);
    assert!((m.stats.pred_r2.unwrap() - 0.9577).abs() < 5e-5);
    assert!((m.coded(Term::Square(1)) - 0.9525).abs() < 5e-5);
}

/// Figure 9c's "R² of predicted vs actual = 0.9932": for least squares with
/// an intercept the squared correlation of predicted and actual is the
/// model R² (0.9867); 0.9932 is near R = sqrt(R²) = 0.9933 instead.
#[test]
fn predicted_vs_actual_r2_is_the_model_r2_not_0_9932() {
    let m = fit_data(
        &with_loads(data(BBD, "Y2", &BBD_FACTORS), truncated_to_tenth),
        ModelKind::Quadratic,
    );
    let n = m.observed.len() as f64;
    let (my, mf) = (
        m.observed.iter().sum::<f64>() / n,
        m.fitted.iter().sum::<f64>() / n,
    );
    let sxy: f64 = m
        .observed
        .iter()
        .zip(&m.fitted)
        .map(|(y, f)| (y - my) * (f - mf))
        .sum();
    let sxx: f64 = m.observed.iter().map(|y| (y - my).powi(2)).sum();
    let syy: f64 = m.fitted.iter().map(|f| (f - mf).powi(2)).sum();
    let r2 = sxy * sxy / (sxx * syy);
    assert!((r2 - m.stats.r2).abs() < 1e-12, "{r2} vs {}", m.stats.r2);
    assert!((r2 - 0.9932).abs() > 0.006);
    assert!((r2.sqrt() - 0.9932).abs() < 0.0002, "R = {}", r2.sqrt());
}
