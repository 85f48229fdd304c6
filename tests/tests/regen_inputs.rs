//! The regeneration's inputs checked against the physical data: Eq. 12's
//! moisture law refitted from `data/`, the contact coefficients inside
//! Table 2's measured ranges, the material file equal to the tables, and
//! bad `--measured` / `--material` files named by line and column, LF and
//! CRLF alike.

use std::path::Path;

use fertibond::fit::{FitSettings, ModelKind, RunData};
use fertibond::measured::{MaterialFile, MeasuredSet};
use fertibond_predictor::Term;
use fertibond_validation::{data_dir, data_file};

/// Refitted line of Table 9's five loads (data/PAPER_ERRATA.md, Eq. 12 item 1).
const REFIT_SLOPE: f64 = -2.95432;
const REFIT_INTERCEPT: f64 = 116.5769;
/// Half a unit in the last printed digit of those numbers.
const REFIT_TOL: f64 = 5e-5;
/// The paper's Eq. 12, `Y = -2.9 M + 116.193`.
const EQ12_SLOPE: f64 = -2.9;
const EQ12_INTERCEPT: f64 = 116.193;
/// Eq. 12's largest residual against Table 9 is 1.14 N (errata): it must
/// stay within 1.2 N of every measured load.
const EQ12_RESIDUAL_TOL_N: f64 = 1.2;

#[test]
fn eq12_moisture_law_refitted_from_data() {
    let m = MeasuredSet::read(&data_file("measured/table9_max_load.csv")).unwrap();
    let data = RunData::from_rows(
        &["moisture"],
        "max_load",
        m.samples
            .iter()
            .map(|s| vec![s.moisture_content_pct])
            .collect(),
        m.samples.iter().map(|s| s.max_load_n).collect(),
    )
    .unwrap();
    let fit = FitSettings::new(ModelKind::Linear).fit(&data).unwrap();
    let act = fit.actual_coefficients();
    let c = |t: Term| act.iter().find(|(u, _)| *u == t).unwrap().1;
    let (c0, c1) = (c(Term::Intercept), c(Term::Linear(0)));
    assert!((c1 - REFIT_SLOPE).abs() < REFIT_TOL, "slope {c1}");
    assert!((c0 - REFIT_INTERCEPT).abs() < REFIT_TOL, "intercept {c0}");
    // The paper's printed law is close to, but not, the least-squares line.
    assert!((c1 - EQ12_SLOPE).abs() > 0.05 && (c1 - EQ12_SLOPE).abs() < 0.06);
    for s in &m.samples {
        let eq12 = EQ12_INTERCEPT + EQ12_SLOPE * s.moisture_content_pct;
        assert!(
            (eq12 - s.max_load_n).abs() < EQ12_RESIDUAL_TOL_N,
            "Eq. 12 at {} %: {eq12} vs {}",
            s.moisture_content_pct,
            s.max_load_n
        );
    }
    assert!(fit.stats.r2 > 0.995, "R² {}", fit.stats.r2);
}

#[test]
fn contact_parameters_lie_inside_every_table2_range() {
    let m = MaterialFile::from_data_dir(&data_dir()).unwrap();
    let c = m.choice(Path::new("table2")).unwrap();
    let used = [
        c.pellet_pellet.restitution,
        c.pellet_pellet.friction,
        c.pellet_pellet.rolling_friction,
        c.pellet_plate.restitution,
        c.pellet_plate.friction,
        c.pellet_plate.rolling_friction,
    ];
    assert_eq!(m.contact.len(), 5, "Table 2 has five moisture rows");
    for row in &m.contact {
        let ranges = [
            row.ff_restitution,
            row.ff_static_friction,
            row.ff_rolling_friction,
            row.fs_restitution,
            row.fs_static_friction,
            row.fs_rolling_friction,
        ];
        for (v, [lo, hi]) in used.iter().zip(ranges) {
            assert!(
                *v >= lo && *v <= hi,
                "{v} outside [{lo}, {hi}] at {} %",
                row.moisture_content_pct
            );
        }
    }
    // The midpoints of the intersections (dem/material.rs's table), bit for
    // bit the defaults of `fertibond simulate`: one ulp of a friction
    // coefficient changes a brittle run's peak by several per cent.
    let want: [f64; 6] = [0.265, 0.82, 0.11, 0.34, 0.405, 0.155];
    for (v, w) in used.iter().zip(want) {
        assert_eq!(v.to_bits(), w.to_bits(), "{v} vs {w}");
    }
    let (pp, ps) = (
        fertibond::dem::InteractionCoefficients::PELLET_PELLET,
        fertibond::dem::InteractionCoefficients::PELLET_STEEL,
    );
    assert_eq!(c.pellet_pellet, pp);
    assert_eq!(c.pellet_plate, ps);
}

#[test]
fn material_file_equals_the_tables() {
    let from_toml = MaterialFile::read(&data_file("material/paper.toml")).unwrap();
    let from_csv = MaterialFile::from_data_dir(&data_dir()).unwrap();
    assert_eq!(from_toml, from_csv);
}

#[test]
fn bad_material_files_name_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(data_file("material/paper.toml")).unwrap();
    let cases = [
        (
            good.replace("poisson_ratio = 0.30", "poisson_ratio = \"x\""),
            "poisson_ratio",
        ),
        (good.replace("[pellet]", "[pellet]\ncolour = 1"), "colour"),
        (
            good.replace("poisson_ratio = 0.30", "poisson_ratio = 0.7"),
            "pellet.poisson_ratio",
        ),
        (
            good.replacen(
                "ff_restitution = [0.25, 0.33]",
                "ff_restitution = [0.25]",
                1,
            ),
            "ff_restitution",
        ),
        (
            good.replacen(
                "ff_restitution = [0.25, 0.33]",
                "ff_restitution = [0.01, 0.02]",
                1,
            ),
            "ff_restitution",
        ),
    ];
    for (i, (text, key)) in cases.iter().enumerate() {
        let p = dir.path().join(format!("m{i}.toml"));
        std::fs::write(&p, text).unwrap();
        let e = MaterialFile::read(&p).unwrap_err().to_string();
        assert!(e.contains(key), "case {i}: {e}");
        assert!(e.contains(&format!("m{i}.toml")), "case {i}: {e}");
    }
    // toml's own errors carry the line.
    let p = dir.path().join("m0.toml");
    let e = MaterialFile::read(&p).unwrap_err().to_string();
    assert!(e.contains("line"), "{e}");
}

#[test]
fn bad_measured_files_name_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "sample_id,moisture_content_pct,max_load_N\na,7.4,90\nb,12.x,80\n",
            "line 3",
            "moisture_content_pct",
        ),
        (
            "sample_id,moisture_content_pct,max_load_N\na,7.4,90\nb,12,inf\n",
            "line 3",
            "max_load_N",
        ),
        (
            "sample_id,moisture_content_pct\na,7.4\n",
            "line 1",
            "max_load_N",
        ),
        (
            "sample_id,moisture_content_pct,max_load_N,load\na,7.4,9,1\n",
            "line 1",
            "load",
        ),
        (
            "sample_id,moisture_content_pct,max_load_N\na,7.4,90\n,12,80\n",
            "line 3",
            "sample_id",
        ),
        (
            "sample_id,moisture_content_pct,max_load_N,length_mm\na,7.4,90,10\nb,12,80,-3\n",
            "line 3",
            "length_mm",
        ),
        (
            "sample_id,moisture_content_pct,max_load_N\na,7.4,90\nb,7.4,91\n",
            "",
            "1 moisture level(s) (7.4 %): fitting load against moisture needs at least 2",
        ),
    ];
    for (i, (text, line, key)) in cases.iter().enumerate() {
        // the same line for an Excel (CRLF) file
        for (ending, text) in [
            ("lf", text.to_string()),
            ("crlf", text.replace('\n', "\r\n")),
        ] {
            let p = dir.path().join(format!("d{i}-{ending}.csv"));
            std::fs::write(&p, &text).unwrap();
            let e = MeasuredSet::read(&p).unwrap_err().to_string();
            assert!(
                e.contains(line) && e.contains(key),
                "case {i} {ending}: {e}"
            );
        }
    }
    assert!(MeasuredSet::read(&dir.path().join("missing.csv")).is_err());
    // The shipped Table 9 file is in the format.
    let m = MeasuredSet::read(&data_file("measured/table9_max_load.csv")).unwrap();
    assert_eq!(m.levels().len(), 5);
}
