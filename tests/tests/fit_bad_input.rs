//! Bad input gets a clear error naming the file, line and column, and never
//! a panic (property tests at the end).

use std::io::Write;
use std::path::{Path, PathBuf};

use fertibond::fit::{
    fit_csv, fit_csv_full, Coding, FitError, FitSettings, ModelKind, NamedCoding, RunData,
};
use proptest::prelude::*;

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let p = dir.path().join(name);
    let mut f = std::fs::File::create(&p).unwrap();
    f.write_all(text.as_bytes()).unwrap();
    p
}

/// A valid 3-factor BBD-like table (15 runs) with a quadratic-ish response.
fn good_table() -> String {
    let mut s = String::from("run,P_mm,Q_kPa,R_Pa,Y_N\n");
    let pts: [[f64; 3]; 15] = [
        [-1., -1., 0.],
        [1., -1., 0.],
        [-1., 1., 0.],
        [1., 1., 0.],
        [-1., 0., -1.],
        [1., 0., -1.],
        [-1., 0., 1.],
        [1., 0., 1.],
        [0., -1., -1.],
        [0., 1., -1.],
        [0., -1., 1.],
        [0., 1., 1.],
        [0., 0., 0.],
        [0., 0., 0.],
        [0., 0., 0.],
    ];
    for (i, p) in pts.iter().enumerate() {
        let y = 10.0 + 2.0 * p[0] - p[1]
            + 0.5 * p[0] * p[2]
            + 0.3 * p[1] * p[1]
            + 0.01 * (i as f64 % 3.0);
        s += &format!(
            "{},{},{},{},{}\n",
            i + 1,
            1.0 + 0.5 * p[0],
            200.0 + 50.0 * p[1],
            3e6 + 1e6 * p[2],
            y
        );
    }
    s
}

fn err(path: &Path, response: &str, factors: &[&str], model: ModelKind) -> FitError {
    fit_csv(path, response, factors, model).expect_err("must fail")
}

#[test]
fn the_good_table_fits() {
    let d = tempfile::tempdir().unwrap();
    let p = write(&d, "good.csv", &good_table());
    let m = fit_csv(&p, "Y", &["P", "Q", "R"], ModelKind::Quadratic).unwrap();
    assert_eq!(m.terms().len(), 10);
}

#[test]
fn missing_and_misspelled_columns_are_named() {
    let d = tempfile::tempdir().unwrap();
    let p = write(&d, "runs.csv", &good_table());
    let e = err(&p, "Y", &["P", "S"], ModelKind::Linear);
    let s = e.to_string();
    assert!(matches!(e, FitError::MissingColumn { .. }), "{s}");
    assert!(
        s.contains("runs.csv") && s.contains("`S`") && s.contains("P_mm"),
        "{s}"
    );
    let e = err(&p, "Yield", &["P"], ModelKind::Linear);
    assert!(e.to_string().contains("response `Yield`"), "{e}");
}

#[test]
fn non_numeric_and_non_finite_cells_name_file_line_and_column() {
    let d = tempfile::tempdir().unwrap();
    let mut t = good_table();
    t = t.replacen("\n4,", "\n4x,", 1); // the run column is not read: no error
    let bad = t.replacen(",200,", ",2OO,", 1);
    let p = write(&d, "cells.csv", &bad);
    let e = err(&p, "Y", &["P", "Q", "R"], ModelKind::Linear);
    let s = e.to_string();
    assert!(matches!(e, FitError::NonNumeric { .. }), "{s}");
    assert!(
        s.contains("cells.csv:") && s.contains("`Q_kPa`") && s.contains("`2OO`"),
        "{s}"
    );
    let line = bad.lines().position(|l| l.contains("2OO")).unwrap() as u64 + 1;
    assert!(
        matches!(e, FitError::NonNumeric { line: l, .. } if l == line),
        "{s}"
    );
    for cell in ["NaN", "inf", "-inf", "1e400", ""] {
        let t = good_table().replacen(",200,", &format!(",{cell},"), 1);
        let p = write(&d, "nf.csv", &t);
        let e = err(&p, "Y", &["P", "Q", "R"], ModelKind::Linear);
        assert!(
            matches!(e, FitError::NonFinite { .. } | FitError::NonNumeric { .. }),
            "{cell}: {e}"
        );
        assert!(e.to_string().contains("`Q_kPa`"), "{e}");
    }
}

/// Excel writes CRLF line ends: a bad cell on line 5 is reported on line 5
/// for them as for LF files (the paper's Table 7, one cell edited).
#[test]
fn crlf_and_lf_tables_name_the_same_line() {
    let d = tempfile::tempdir().unwrap();
    let t7 = std::fs::read_to_string(fertibond_validation::data_file(
        "paper-simulation/table7_bbd_runs.csv",
    ))
    .unwrap();
    let mut lines: Vec<String> = t7.lines().map(str::to_string).collect();
    let last = lines[4].rsplit(',').next().unwrap().to_string();
    lines[4] = lines[4].replacen(&last, "abc", 1);
    for (name, end) in [("lf.csv", "\n"), ("crlf.csv", "\r\n")] {
        let p = write(&d, name, &(lines.join(end) + end));
        let e = err(&p, "Y2", &["A", "B", "D", "E"], ModelKind::Quadratic);
        assert!(
            matches!(e, FitError::NonNumeric { line: 5, .. }),
            "{name}: {e}"
        );
        assert!(
            e.to_string().contains(":5: column `Y2_load_N`"),
            "{name}: {e}"
        );
    }
    // a ragged row too
    let t = good_table()
        .replacen("\n5,", "\n5,1,", 1)
        .replace('\n', "\r\n");
    let p = write(&d, "ragged-crlf.csv", &t);
    let e = err(&p, "Y", &["P"], ModelKind::Linear);
    assert!(matches!(e, FitError::Csv { line: 6, .. }), "{e}");
}

#[test]
fn a_ragged_row_is_a_csv_error_with_its_line() {
    let d = tempfile::tempdir().unwrap();
    let t = good_table().replacen("\n5,", "\n5,1,", 1);
    let p = write(&d, "ragged.csv", &t);
    let e = err(&p, "Y", &["P"], ModelKind::Linear);
    assert!(matches!(e, FitError::Csv { line: 6, .. }), "{e}");
}

#[test]
fn too_few_runs_and_aliased_terms_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let short: String = good_table()
        .lines()
        .take(9)
        .map(|l| format!("{l}\n"))
        .collect();
    let p = write(&d, "short.csv", &short);
    let e = err(&p, "Y", &["P", "Q", "R"], ModelKind::Quadratic);
    assert!(
        matches!(
            e,
            FitError::TooFewRuns {
                runs: 8,
                terms: 10,
                needed: 11,
                ..
            }
        ),
        "{e}"
    );
    let p = write(&d, "empty.csv", "P_mm,Y_N\n");
    assert!(matches!(
        err(&p, "Y", &["P"], ModelKind::Linear),
        FitError::TooFewRuns { runs: 0, .. }
    ));
    // A half fraction 2^(3-1) with C = AB: C*... A*B is aliased with C.
    let half =
        "A,B,C,Y\n-1,-1,1,1\n1,-1,-1,2\n-1,1,-1,3\n1,1,1,5\n-1,-1,1,1.2\n1,1,1,4.8\n0,0,0,3\n";
    let p = write(&d, "half.csv", half);
    let e = err(
        &p,
        "Y",
        &["A", "B", "C"],
        ModelKind::Terms(vec![
            fertibond_predictor::Term::Linear(0),
            fertibond_predictor::Term::Linear(1),
            fertibond_predictor::Term::Linear(2),
            fertibond_predictor::Term::Interaction(0, 1),
        ]),
    );
    let s = e.to_string();
    assert!(
        matches!(e, FitError::Aliased { .. }) && s.contains("`A*B`"),
        "{s}"
    );
    // Two identical factor columns.
    let twin = "A,B,Y\n1,1,1\n2,2,3\n3,3,2\n4,4,5\n";
    let p = write(&d, "twin.csv", twin);
    let s = err(&p, "Y", &["A", "B"], ModelKind::Linear).to_string();
    assert!(s.contains("`B`") && s.contains("aliased"), "{s}");
}

#[test]
fn constant_response_and_constant_factor_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let p = write(&d, "const.csv", "A,B,Y\n1,1,7\n2,1,7\n3,2,7\n4,2,7\n");
    let e = err(&p, "Y", &["A", "B"], ModelKind::Linear);
    assert!(
        matches!(e, FitError::ConstantResponse { runs: 4, .. }),
        "{e}"
    );
    let p = write(&d, "constf.csv", "A,B,Y\n1,1,7\n2,1,8\n3,1,6\n4,1,9\n");
    let e = err(&p, "Y", &["A", "B"], ModelKind::Linear);
    assert!(
        matches!(e, FitError::ConstantFactor { .. }) && e.to_string().contains("`B`"),
        "{e}"
    );
}

#[test]
fn values_outside_a_declared_coding_are_refused_with_their_line() {
    let d = tempfile::tempdir().unwrap();
    let p = write(&d, "runs.csv", &good_table());
    let coding = Coding::Given(vec![
        NamedCoding {
            name: "P".into(),
            center: 1.0,
            half_range: 0.5,
        },
        NamedCoding {
            name: "Q".into(),
            center: 200.0,
            half_range: 40.0,
        },
        NamedCoding {
            name: "R".into(),
            center: 3e6,
            half_range: 1e6,
        },
    ]);
    let s = FitSettings::new(ModelKind::Linear)
        .with_coding(coding)
        .unwrap();
    let e = fit_csv_full(&p, "Y", &["P", "Q", "R"], &s).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(e, FitError::OutsideCoding { line: 2, .. }),
        "{msg}"
    );
    assert!(msg.contains("`Q_kPa`") && msg.contains("150"), "{msg}");
    // A CCD's axial points are admitted by raising the coded limit.
    let s2 = s.clone().with_coded_limit(1.25).unwrap();
    assert!(fit_csv_full(&p, "Y", &["P", "Q", "R"], &s2).is_ok());
    // A coding that misses a factor, or is degenerate, is refused at once.
    let partial = Coding::Given(vec![NamedCoding {
        name: "P".into(),
        center: 1.0,
        half_range: 0.5,
    }]);
    let s3 = FitSettings::new(ModelKind::Linear)
        .with_coding(partial)
        .unwrap();
    assert!(matches!(
        fit_csv_full(&p, "Y", &["P", "Q"], &s3),
        Err(FitError::InvalidCoding(_))
    ));
    let zero = Coding::Given(vec![NamedCoding {
        name: "P".into(),
        center: 1.0,
        half_range: 0.0,
    }]);
    assert!(FitSettings::new(ModelKind::Linear)
        .with_coding(zero)
        .is_err());
}

#[test]
fn a_missing_file_is_an_io_error_naming_it() {
    let e = err(
        Path::new("/nonexistent/runs.csv"),
        "Y",
        &["A"],
        ModelKind::Linear,
    );
    assert!(matches!(e, FitError::Io { .. }) && e.to_string().contains("/nonexistent/runs.csv"));
}

fn cell() -> impl Strategy<Value = String> {
    prop_oneof![
        "-?[0-9]{0,3}(\\.[0-9]{0,3})?(e-?[0-9]{1,3})?",
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just(String::new()),
        "[ -~]{0,6}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Arbitrary bytes never panic the reader or the fit.
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let data = RunData::parse_csv(Path::new("fuzz.csv"), &bytes, "Y", &["A", "B"]);
        if let Ok(d) = data {
            let _ = FitSettings::new(ModelKind::Quadratic).fit(&d);
        }
    }

    /// Tables with the right header and arbitrary cells never panic, and a
    /// fit that succeeds has finite statistics.
    #[test]
    fn arbitrary_cells_never_panic(
        rows in proptest::collection::vec(proptest::collection::vec(cell(), 3), 0..14),
        kind in 0usize..3,
    ) {
        let mut text = String::from("A_mm,B_Pa,Y_N\n");
        for r in &rows {
            text += &r.join(",");
            text.push('\n');
        }
        let model = [ModelKind::Linear, ModelKind::Interactions, ModelKind::Quadratic][kind].clone();
        if let Ok(d) = RunData::parse_csv(Path::new("fuzz.csv"), text.as_bytes(), "Y", &["A", "B"]) {
            if let Ok(m) = FitSettings::new(model).fit(&d) {
                prop_assert!(m.stats.r2.is_finite() && m.stats.mse.is_finite());
                let _ = m.to_coded_quadratic();
                let _ = fertibond::fit::FitReport::new(&m, &[]).to_json();
                let _ = fertibond::fit::plots::pareto(&m, 0.05);
            }
        }
    }

    /// Numeric tables of any scale never panic the fit, the reduction or
    /// the solver.
    #[test]
    fn numeric_tables_never_panic(
        x in proptest::collection::vec((-1e6f64..1e6, -1e6f64..1e6, -1e12f64..1e12), 0..16),
        target in -1e12f64..1e12,
    ) {
        let xs: Vec<Vec<f64>> = x.iter().map(|(a, b, _)| vec![*a, *b]).collect();
        let ys: Vec<f64> = x.iter().map(|t| t.2).collect();
        let d = RunData::from_rows(&["A", "B"], "Y", xs, ys).unwrap();
        let s = FitSettings::new(ModelKind::Quadratic);
        if let Ok(m) = s.fit(&d) {
            let _ = fertibond::fit::solve_target(&m, target, &Default::default());
            let _ = fertibond::fit::reduce(&s, &d, 0.1, true);
        }
    }
}

#[test]
fn a_hand_built_inconsistent_run_table_is_an_error_not_a_panic() {
    let mut d = RunData::from_rows(
        &["A", "B"],
        "Y",
        vec![
            vec![0.0, 1.0],
            vec![1.0, 0.0],
            vec![2.0, 2.0],
            vec![3.0, 1.0],
        ],
        vec![1.0, 2.0, 3.0, 5.0],
    )
    .unwrap();
    d.x[2].pop();
    let e = FitSettings::new(ModelKind::Linear).fit(&d).unwrap_err();
    assert!(e.to_string().contains("line 3"), "{e}");
    d.x[2].push(f64::NAN);
    assert!(matches!(
        FitSettings::new(ModelKind::Linear).fit(&d),
        Err(FitError::NonFinite { .. })
    ));
    d.x[2][1] = 2.0;
    d.y.pop();
    assert!(FitSettings::new(ModelKind::Linear).fit(&d).is_err());
}
