//! The whole `regenerate` chain at the `smoke` resolution (a 4 mm pellet at
//! 400 mm/s: the machinery, not physics): every stage runs, the report,
//! figures and coefficient files are written and read back, stage times are
//! printed, and a second invocation resumes without running anything.

use std::path::Path;
use std::process::{Command, Output};

use fertibond::export;
use fertibond_validation::data_dir;

fn bin() -> std::path::PathBuf {
    // The binary of this workspace's release build (the test command builds
    // it with `cargo test --workspace --release`).
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/release/fertibond")
}

/// `fertibond regenerate --resolution smoke` into `out` with the `extra`
/// arguments.
fn regenerate(out: &Path, extra: &[&str]) -> Output {
    Command::new(bin())
        .args(["regenerate", "--resolution", "smoke"])
        .args(extra)
        .arg("--out")
        .arg(out)
        .arg("--data")
        .arg(data_dir())
        .output()
        .expect("fertibond binary (cargo build --release -p fertibond)")
}

#[test]
fn smoke_regeneration_writes_everything_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("regen");
    let run = || regenerate(&out, &["--threads", "2"]);
    let first = run();
    let stderr = String::from_utf8_lossy(&first.stderr).to_string();
    assert!(first.status.success(), "{stderr}");
    let (g, report) = check_stages_and_files(&out, &stderr);
    check_ascent(&g["ascent"]);
    let json = check_export(&out, &g, &report);

    // Resume: nothing left to run, same results.
    let before = std::fs::read_to_string(out.join("campaigns/validation/results.csv")).unwrap();
    let second = run();
    let stderr2 = String::from_utf8_lossy(&second.stderr).to_string();
    assert!(second.status.success(), "{stderr2}");
    assert!(stderr2.contains("(0 run now)"), "{stderr2}");
    assert!(!stderr2.contains("run now) in") || !stderr2.contains("(1 run now)"));
    let after = std::fs::read_to_string(out.join("campaigns/validation/results.csv")).unwrap();
    assert_eq!(before, after);
    assert_eq!(
        json,
        std::fs::read_to_string(out.join("coefficients/regenerated.json")).unwrap()
    );

    // Another seed into the same directory is refused.
    let third = regenerate(&out, &["--seed", "9", "--quiet"]);
    assert!(!third.status.success());
    assert!(String::from_utf8_lossy(&third.stderr).contains("other settings"));
}

/// Every stage ran (by the first run's `stderr`) and wrote its files into
/// `out`; returns `regeneration.json` and the report.
fn check_stages_and_files(out: &Path, stderr: &str) -> (serde_json::Value, String) {
    for stage in [
        "screening",
        "steepest-ascent",
        "box-behnken",
        "validation",
        "export",
        "total",
    ] {
        assert!(
            stderr.contains(&format!("stage {stage}")) || stderr.contains(stage),
            "{stage}: {stderr}"
        );
    }
    for f in [
        "report.md",
        "regeneration.json",
        "fig_curves.svg",
        "fig_pareto_screening_y2.svg",
        "fig_moisture.svg",
        "fig_validation.svg",
        "campaigns/screening/results.csv",
        "campaigns/box-behnken/results.csv",
        "coefficients/regenerated.json",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "Table 5",
        "Table 6",
        "Table 7",
        "Table 9",
        "Mean relative error",
    ] {
        assert!(report.contains(needle), "{needle}");
    }
    let g: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("regeneration.json")).unwrap())
            .unwrap();
    assert_eq!(g["screening"]["runs"].as_array().unwrap().len(), 12);
    assert_eq!(g["bbd"]["runs"].as_array().unwrap().len(), 29);
    assert_eq!(g["validation"].as_array().unwrap().len(), 5);
    (g, report)
}

/// The steepest-ascent rule, on `regeneration.json`'s `ascent`: the chosen
/// step is the simulated step nearest the target; the path ends because a
/// simulated step passed the target or for a stated reason; no forward
/// step follows the pair that first passed it; and the predicted path
/// (shifted through the simulated centre) reaches the target at step n
/// unless the step was capped.
fn check_ascent(a: &serde_json::Value) {
    let target = a["target_n"].as_f64().unwrap();
    let ascent = a["ascent"].as_bool().unwrap();
    let steps = a["steps"].as_array().unwrap();
    let y: Vec<Option<f64>> = steps.iter().map(|s| s["y2_n"].as_f64()).collect();
    let chosen = a["chosen"].as_u64().unwrap() as usize;
    let dist = |v: f64| (v - target).abs();
    let best = y
        .iter()
        .flatten()
        .map(|v| dist(*v))
        .fold(f64::INFINITY, f64::min);
    assert_eq!(
        dist(y[chosen].unwrap()),
        best,
        "chosen step {chosen} is not the nearest"
    );
    let passed = |v: f64| if ascent { v >= target } else { v <= target };
    assert!(
        a["passed_target"].as_bool().unwrap() || a["truncated"].is_string(),
        "the path neither passed the target nor says why it stopped: {a}"
    );
    // The forward path stops with the pair holding the first step that
    // passed: later steps (the refinement) lie closer to the centre.
    let t: Vec<u64> = steps.iter().map(|s| s["t"].as_u64().unwrap()).collect();
    if let Some(p) = y.iter().position(|v| v.is_some_and(passed)) {
        for i in p + 1..steps.len() {
            if !(p % 2 == 1 && i == p + 1) {
                assert!(t[i] < t[p], "the path went on past the target: {a}");
            }
        }
    }
    assert_eq!(ascent, target > y[0].unwrap());
    if !a["capped"].as_bool().unwrap() {
        let n = a["target_steps"].as_u64().unwrap() as f64;
        let pred = y[0].unwrap()
            + if ascent { 1.0 } else { -1.0 }
                * n
                * a["base_step_coded"].as_f64().unwrap()
                * a["gain_n_per_unit"].as_f64().unwrap();
        assert!(
            (pred - target).abs() < 1e-9 * target.abs().max(1.0),
            "{pred} vs {target}"
        );
    }
}

/// The exported set: if the run (`g`) says the predictor accepted its
/// surfaces, the JSON reads back through the predictor's own checks and the
/// blob decodes to the same set; if it says the predictor refused them, the
/// JSON is there for inspection, no blob is written, and the report says
/// so. Returns the JSON.
fn check_export(out: &Path, g: &serde_json::Value, report: &str) -> String {
    let json = std::fs::read_to_string(out.join("coefficients/regenerated.json")).unwrap();
    let blob_path = out.join("coefficients/regenerated.blob");
    if g["predictor_refusal"].is_null() {
        let set = export::json::from_str(&json, "regenerated.json").unwrap();
        let blob = std::fs::read(&blob_path).unwrap();
        assert_eq!(
            export::blob::from_bytes(&blob, "regenerated.blob").unwrap(),
            set
        );
        assert_eq!(set.name.as_str(), "regenerated");
        assert_eq!(set.table.len(), 5);
        assert!(out.join("coefficients/regenerated.rs").exists());
    } else {
        assert!(export::json::from_str(&json, "regenerated.json").is_err());
        assert!(!blob_path.exists());
        assert!(!out.join("coefficients/regenerated.rs").exists());
        assert!(report.contains("The predictor refuses these surfaces"));
    }
    json
}
