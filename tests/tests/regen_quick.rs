//! The validation suite on a `--quick` regeneration's output: the mean and
//! largest Table 9 errors within stated limits, the contact
//! parameters inside Table 2's ranges, the regenerated coefficient set
//! evaluated at Table 9's moistures next to the measured loads.
//!
//! The regeneration itself takes minutes, so it runs once, outside the test
//! harness, and these tests read its output:
//!
//! ```text
//! ./target/release/fertibond regenerate --quick --out target/regen-quick
//! FERTIBOND_REGEN_DIR=target/regen-quick cargo test --release -p fertibond-validation --test regen_quick -- --ignored
//! ```
//!
//! Without `FERTIBOND_REGEN_DIR` the tests fail (they are `#[ignore]`d in the
//! default suite, never silently passed).

use std::path::PathBuf;

use fertibond_predictor::ReferencePredictor;
use fertibond_validation::data_file;
use serde_json::Value;

fn output() -> (PathBuf, Value) {
    let dir = PathBuf::from(
        std::env::var("FERTIBOND_REGEN_DIR")
            .expect("set FERTIBOND_REGEN_DIR to a `regenerate --quick` output directory"),
    );
    // A relative path is relative to the workspace root (where the
    // documented command runs), not to this crate's directory.
    let dir = if dir.is_relative() {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join(dir)
    } else {
        dir
    };
    let text = std::fs::read_to_string(dir.join("regeneration.json")).expect("regeneration.json");
    (dir, serde_json::from_str(&text).expect("JSON"))
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// Mean absolute Table 9 error allowed at the quick resolution (%): the bar
/// of the quick regeneration (the full resolution's bar is the paper's 2 %).
const TABLE9_MEAN_ERROR_PCT: f64 = 4.0;
/// Largest single-moisture Table 9 error allowed at the quick resolution
/// (%): twice the mean bar.
const TABLE9_MAX_ERROR_PCT: f64 = 8.0;

#[test]
#[ignore = "needs a --quick regeneration: see the module docs"]
fn table9_mean_and_largest_errors_within_limits() {
    let (_, g) = output();
    assert_eq!(g["resolution"]["name"], "quick");
    let table9 = std::fs::read_to_string(data_file("measured/table9_max_load.csv")).unwrap();
    let rows = g["validation"].as_array().unwrap();
    assert_eq!(rows.len(), table9.lines().count() - 1);
    let mut errors = Vec::new();
    for v in rows {
        let (m, meas, sim) = (
            f(&v["moisture_content_pct"]),
            f(&v["measured_n"]),
            f(&v["simulated_mean_n"]),
        );
        assert!(
            table9.contains(&format!("{meas:.2}")),
            "{meas} not a Table 9 load"
        );
        let e = 100.0 * (sim - meas).abs() / meas;
        assert!(e.is_finite(), "{m} %: simulated {sim} N, measured {meas} N");
        assert!(
            e <= TABLE9_MAX_ERROR_PCT,
            "{m} %: simulated {sim:.2} N vs measured {meas:.2} N is {e:.2} % off, limit {TABLE9_MAX_ERROR_PCT} %"
        );
        errors.push(e);
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!(
        mean <= TABLE9_MEAN_ERROR_PCT,
        "mean Table 9 error {mean:.2} %, limit {TABLE9_MEAN_ERROR_PCT} % ({errors:.2?})"
    );
}

#[test]
#[ignore = "needs a --quick regeneration: see the module docs"]
fn contact_parameters_used_lie_in_table2_ranges() {
    let (_, g) = output();
    let c = &g["contact"];
    let used = [
        ("ff_restitution", f(&c["pellet_pellet"]["restitution"])),
        ("ff_static_friction", f(&c["pellet_pellet"]["friction"])),
        (
            "ff_rolling_friction",
            f(&c["pellet_pellet"]["rolling_friction"]),
        ),
        ("fs_restitution", f(&c["pellet_plate"]["restitution"])),
        ("fs_static_friction", f(&c["pellet_plate"]["friction"])),
        (
            "fs_rolling_friction",
            f(&c["pellet_plate"]["rolling_friction"]),
        ),
    ];
    let t2 = std::fs::read_to_string(data_file("measured/table2_contact_ranges.csv")).unwrap();
    let mut lines = t2.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for line in lines {
        let cells: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        for (name, v) in used {
            let lo = cells[header
                .iter()
                .position(|h| *h == format!("{name}_min"))
                .unwrap()];
            let hi = cells[header
                .iter()
                .position(|h| *h == format!("{name}_max"))
                .unwrap()];
            assert!(
                v >= lo && v <= hi,
                "{name} = {v} outside [{lo}, {hi}] at {} %",
                cells[0]
            );
        }
    }
}

#[test]
#[ignore = "needs a --quick regeneration: see the module docs"]
fn regenerated_set_at_table9_moistures() {
    let (dir, g) = output();
    let json = std::fs::read_to_string(dir.join("coefficients/regenerated.json")).unwrap();
    // Parsed without the predictor's checks: whether the predictor accepts
    // the set is reported in `predictor_refusal` (and, if accepted, the
    // set must load).
    let set = fertibond::export::json::set_from_str_unchecked(&json).unwrap();
    if g["predictor_refusal"].is_null() {
        ReferencePredictor::new(&set).expect("the run says the predictor accepts the set");
    } else {
        eprintln!("predictor refusal: {}", g["predictor_refusal"]);
    }
    // Its line is the least-squares line of the measured loads (Eq. 12
    // refitted), recomputed here by the closed form: equal to 1e-9 N.
    let rows = g["validation"].as_array().unwrap();
    let (xs, ys): (Vec<f64>, Vec<f64>) = rows
        .iter()
        .map(|v| (f(&v["moisture_content_pct"]), f(&v["measured_n"])))
        .unzip();
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let (c1, c0) = (sxy / sxx, my - sxy / sxx * mx);
    for v in rows {
        let m = f(&v["moisture_content_pct"]);
        let line = set.moisture_load.eval_actual(&[m]).unwrap();
        let meas = f(&v["measured_n"]);
        eprintln!(
            "{m} %: regenerated line {line:.2} N, measured {meas:.2} N, simulated {:.2} N",
            f(&v["simulated_mean_n"])
        );
        assert!(
            (line - (c0 + c1 * m)).abs() < 1e-9,
            "{m} %: {line} vs {}",
            c0 + c1 * m
        );
    }
    // Every solved parameter set lies inside the Box-Behnken box.
    for v in g["validation"].as_array().unwrap() {
        for (k, fac) in set.max_load.factors().iter().enumerate() {
            let x = fac.coding.code(f(&v["params"][k]));
            assert!(x.abs() <= 1.0 + 1e-9, "coded {x}");
        }
    }
}

/// The bootstrap's intervals (no extra DEM run): in `regeneration.json`,
/// equal in the coefficient JSON, in `report.md` with its figure, one per
/// measured moisture, ordered and finite.
#[test]
#[ignore = "needs a --quick regeneration: see the module docs"]
fn parameter_intervals_are_in_the_report_and_the_coefficient_json() {
    let (dir, g) = output();
    let b = &g["parameter_intervals"];
    assert!(b.is_object(), "no parameter_intervals in regeneration.json");
    assert_eq!(b["extra_dem_runs"], 0);
    let rows = b["per_moisture"].as_array().expect("per_moisture");
    assert_eq!(rows.len(), g["validation"].as_array().unwrap().len());
    for r in rows {
        for p in r["params"].as_array().unwrap() {
            let (lo, est, hi) = (f(&p["lower"]), f(&p["estimate"]), f(&p["upper"]));
            assert!(lo.is_finite() && hi.is_finite() && lo <= hi, "{p}");
            assert!(lo > 0.0 && est > 0.0, "{p}");
        }
    }
    for k in ["moisture_intercept_n", "moisture_slope_n_per_pct"] {
        assert!(f(&b[k]["lower"]) <= f(&b[k]["upper"]), "{k}");
    }
    let json: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("coefficients/regenerated.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(&json[fertibond::export::json::INTERVALS_KEY], b);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("## 7. Uncertainty of the parameters (bootstrap)"));
    assert!(md.contains("fig_parameter_intervals.svg"));
    assert!(
        std::fs::read_to_string(dir.join("fig_parameter_intervals.svg"))
            .unwrap()
            .starts_with("<svg")
    );
}

/// The drift check: the pipeline is deterministic (same seed, same inputs:
/// bit-identical results), so a fresh `--quick` regeneration (seed 1, the
/// default `data/`) must reproduce, byte for byte, the committed copy in
/// `data/coefficients/regenerated/` and the predictor's built-in
/// `simulation` set. It fails when the pipeline's numerics, the DEM engine
/// or the inputs change without the committed set being refreshed (copy
/// `DIR/coefficients/regenerated.*` to `data/coefficients/regenerated/` and
/// `regenerated.rs` to `predictor/src/builtin/simulation.rs`).
#[test]
#[ignore = "needs a --quick regeneration: see the module docs"]
fn regenerated_set_equals_the_committed_and_builtin_simulation_set() {
    let (dir, g) = output();
    assert_eq!(g["resolution"]["name"], "quick");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let committed = root.join("data/coefficients/regenerated");
    let read = |p: PathBuf| std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let fresh = dir.join("coefficients");
    for f in ["regenerated.json", "regenerated.blob", "regenerated.rs"] {
        assert!(
            read(fresh.join(f)) == read(committed.join(f)),
            "{f}: the fresh regeneration differs from data/coefficients/regenerated/{f}"
        );
    }
    assert!(
        read(fresh.join("regenerated.rs"))
            == read(root.join("predictor/src/builtin/simulation.rs")),
        "predictor/src/builtin/simulation.rs differs from the fresh regenerated.rs"
    );
    let builtin = fertibond_predictor::builtin::simulation().expect("the built-in simulation set");
    assert_eq!(
        fertibond_predictor::builtin::by_name("simulation").as_ref(),
        Some(&builtin)
    );
    let json = String::from_utf8(read(fresh.join("regenerated.json"))).expect("UTF-8");
    let set = fertibond::export::json::set_from_str_unchecked(&json).expect("JSON");
    assert!(
        set == builtin,
        "the fresh JSON set differs from builtin::simulation()"
    );
    let v: Value = serde_json::from_str(&json).expect("JSON");
    let intervals = v.get(fertibond::export::json::INTERVALS_KEY).cloned();
    assert_eq!(
        fertibond::export::json::to_string_with_intervals(&builtin, intervals).expect("JSON"),
        json,
        "builtin::simulation() does not serialise to the fresh JSON"
    );
    assert!(
        fertibond::export::blob::to_bytes(&builtin).expect("blob")
            == read(fresh.join("regenerated.blob")),
        "builtin::simulation() does not encode to the fresh blob"
    );
    ReferencePredictor::new(&builtin).expect("the predictor accepts the built-in simulation set");
}
