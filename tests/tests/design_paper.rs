//! The paper's designs against fertibond's generators: Table 4 is a 12-run
//! Plackett-Burman design, Table 7 the 4-factor Box-Behnken design with five
//! centre points, Table 6 a chosen-step path.

use fertibond::doe::{box_behnken, plackett_burman, steepest};
use fertibond::fit::RunData;
use fertibond_predictor::FactorCoding;
use fertibond_validation::data_file;

fn coded_rows(file: &str, factors: &[&str]) -> Vec<Vec<i32>> {
    let d = RunData::read_csv(
        &data_file(&format!("paper-simulation/{file}")),
        "Y2",
        factors,
    )
    .unwrap();
    let k = factors.len();
    let (lo, hi): (Vec<f64>, Vec<f64>) = (0..k)
        .map(|f| {
            let v = d.x.iter().map(|r| r[f]);
            (
                v.clone().fold(f64::INFINITY, f64::min),
                v.fold(f64::NEG_INFINITY, f64::max),
            )
        })
        .unzip();
    d.x.iter()
        .map(|r| {
            (0..k)
                .map(|f| {
                    let c = FactorCoding::from_range(lo[f], hi[f]).unwrap().code(r[f]);
                    assert!((c - c.round()).abs() < 1e-9, "level {c} not on the grid");
                    c.round() as i32
                })
                .collect()
        })
        .collect()
}

fn sorted(mut v: Vec<Vec<i32>>) -> Vec<Vec<i32>> {
    v.sort();
    v
}

#[test]
fn table4_is_five_columns_of_the_12_run_plackett_burman_but_not_the_first_five() {
    let t4 = sorted(coded_rows("table4_pb_runs.csv", &["A", "B", "C", "D", "E"]));
    let pb = plackett_burman(12, 5).unwrap();
    assert_eq!(pb.dummies, 6);
    let cols = |c: &[usize]| -> Vec<Vec<i32>> {
        sorted(
            pb.points
                .iter()
                .map(|p| c.iter().map(|&j| p[j] as i32).collect())
                .collect(),
        )
    };
    assert_ne!(
        cols(&[0, 1, 2, 3, 4]),
        t4,
        "Table 4 is not the first five columns"
    );
    // Columns 1, 2, 3, 5 and 10 (1-based) carry A-E, up to run order.
    assert_eq!(cols(&[0, 1, 2, 4, 9]), t4);
}

#[test]
fn table7_is_the_four_factor_box_behnken_design_with_five_centre_points() {
    let t7 = sorted(coded_rows("table7_bbd_runs.csv", &["A", "B", "D", "E"]));
    let bbd = box_behnken(4, 5).unwrap();
    let ours = sorted(
        bbd.points
            .iter()
            .map(|p| p.iter().map(|v| *v as i32).collect())
            .collect(),
    );
    assert_eq!(ours, t7);
}

#[test]
fn table6_is_the_chosen_step_path_with_b_stepping_4_8e9_not_9_6e9() {
    let d = RunData::read_csv(
        &data_file("paper-simulation/table6_steepest_ascent.csv"),
        "Y2",
        &["A", "B", "D", "E"],
    )
    .unwrap();
    // Plackett-Burman coding (Table 3) of A, B, D, E.
    let codings = [
        FactorCoding::from_range(2.24e10, 3.36e10).unwrap(),
        FactorCoding::from_range(1.28e10, 3.20e10).unwrap(),
        FactorCoding::from_range(2.4e6, 3.6e6).unwrap(),
        FactorCoding::from_range(0.24, 0.36).unwrap(),
    ];
    let close = |p: &steepest::Path| {
        p.actual.iter().zip(&d.x).all(|(a, t)| {
            a.iter()
                .zip(t)
                .all(|(u, v)| (u - v).abs() <= 1e-9 * v.abs())
        })
    };
    let start = &d.x[0];
    let table = steepest::chosen_steps(start, &[5.6e9, -4.8e9, 6e5, 0.03], &codings, 5).unwrap();
    assert!(close(&table), "{:?}", table.actual);
    let prose = steepest::chosen_steps(start, &[5.6e9, -9.6e9, 6e5, 0.03], &codings, 5).unwrap();
    assert!(!close(&prose));
    // In coded units the paper's steps are A +1, B -0.5, D +1, E +0.5.
    let want = [1.0, -0.5, 1.0, 0.5];
    for (s, w) in table.step_coded.iter().zip(want) {
        assert!((s - w).abs() < 1e-12, "{:?}", table.step_coded);
    }
}

#[test]
fn the_textbook_path_from_table4_is_not_the_papers_path() {
    use fertibond::fit::{fit_csv_full, FitSettings, ModelKind};
    let m = fit_csv_full(
        &data_file("paper-simulation/table4_pb_runs.csv"),
        "Y2",
        &["A", "B", "D", "E"],
        &FitSettings::new(ModelKind::Linear),
    )
    .unwrap();
    let names = m.factor_names();
    let b: Vec<f64> = names
        .iter()
        .map(|n| m.coded(fertibond::fit::parse_term(n, &names).unwrap()))
        .collect();
    let codings: Vec<FactorCoding> = m.factors.iter().map(|f| f.coding).collect();
    // Base factor E (largest |b|), its step 0.5 coded (0.03 mm) as in Table 6.
    let p = steepest::textbook(&b, &codings, None, 0.5, None, 5, true).unwrap();
    let want = [0.1163, -0.2623, 0.3051, 0.5];
    for (s, w) in p.step_coded.iter().zip(want) {
        assert!((s - w).abs() < 5e-5, "{:?}", p.step_coded);
    }
    // The paper's coded steps (A +1, B -0.5, D +1, E +0.5) point elsewhere:
    // the angle between the two directions exceeds 30 degrees.
    let paper = [1.0, -0.5, 1.0, 0.5];
    let dot: f64 = p.step_coded.iter().zip(paper).map(|(a, b)| a * b).sum();
    let na = p.step_coded.iter().map(|v| v * v).sum::<f64>().sqrt();
    let nb = paper.iter().map(|v| v * v).sum::<f64>().sqrt();
    let angle = (dot / (na * nb)).acos().to_degrees();
    assert!(angle > 30.0, "angle {angle}");
}
