//! `fertibond simulate --swelling-strain` through the binary: the stage's
//! report lands in summary.json, and a bad strain is refused with its flag
//! and value, without a panic.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_fertibond");

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fertibond-swelling-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `fertibond simulate --swelling-strain STRAIN` on a small pellet (4 mm x
/// 4 mm, 0.1 mm of travel) into `dir`.
fn simulate(dir: &Path, strain: &str) -> Output {
    let cfg_dir = dir.join("cfg");
    std::fs::create_dir_all(&cfg_dir).unwrap();
    let cfg = cfg_dir.join("small.toml");
    std::fs::write(
        &cfg,
        "[pellet]\ndiameter_mm = 4.0\nlength_mm = 4.0\npacking_fraction = 0.45\n[loading]\nmax_travel_mm = 0.1\n",
    )
    .unwrap();
    Command::new(BIN)
        .args([
            "simulate",
            "--quiet",
            "--swelling-strain",
            strain,
            "--config",
        ])
        .arg(&cfg)
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap()
}

#[test]
fn the_swelling_report_is_in_the_summary() {
    let dir = out_dir("ok");
    let out = simulate(&dir, "0.05");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let js: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let sw = &js["swelling"];
    assert_eq!(sw["strain"].as_f64(), Some(0.05));
    assert!(sw["mean_bond_tension_n"].as_f64().unwrap() > 0.0, "{sw}");
    assert!(sw["height_growth"].as_f64().unwrap() > 0.0, "{sw}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_swelling_strain_is_named() {
    let dir = out_dir("bad");
    let out = simulate(&dir, "-0.2");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--swelling-strain") && err.contains("-0.2"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
