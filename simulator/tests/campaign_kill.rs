//! The campaign machinery tested for real through the `fertibond` binary:
//! SIGKILL in the middle of a campaign and resume loses nothing; plan +
//! `xargs -P 2` run-one + collect equals the in-process path byte for byte;
//! the thread count does not change the results; changed settings are
//! refused unless `--force`.
//!
//! The runs use the `smoke` resolution (the default pellet at 400 mm/s, 0.3 mm travel, well
//! under a second each): these tests are about the machinery, not physics.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_fertibond");
/// The Plackett-Burman screening has 12 runs.
const RUNS: usize = 12;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data")
}

fn fertibond(args: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the fertibond binary runs")
}

fn plan(dir: &Path, seed: &str, force: bool) -> std::process::Output {
    let d = dir.to_str().unwrap();
    let data = data_dir();
    let mut args = vec![
        "campaign",
        "plan",
        "--dir",
        d,
        "--resolution",
        "smoke",
        "--seed",
        seed,
        "--data",
        data.to_str().unwrap(),
    ];
    if force {
        args.push("--force");
    }
    fertibond(&args)
}

fn finished(dir: &Path) -> usize {
    std::fs::read_dir(dir.join("runs"))
        .map(|it| {
            it.flatten()
                .filter(|e| e.path().join("result.json").exists())
                .count()
        })
        .unwrap_or(0)
}

fn results(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("results.csv")).expect("results.csv")
}

fn run_in_process(dir: &Path, threads: &str) {
    let out = fertibond(&[
        "campaign",
        "run",
        "--dir",
        dir.to_str().unwrap(),
        "--threads",
        threads,
        "--quiet",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn sigkill_then_resume_loses_nothing_and_matches_other_paths() {
    let tmp = tempfile::tempdir().unwrap();
    // Reference: uninterrupted, one thread.
    let reference = tmp.path().join("reference");
    assert!(plan(&reference, "7", false).status.success());
    run_in_process(&reference, "1");
    let want = results(&reference);
    assert_eq!(want.lines().count(), RUNS + 1, "{want}");
    assert_eq!(want.matches(",ok,").count(), RUNS, "{want}");

    // Killed mid-campaign with SIGKILL (Child::kill), two threads.
    let killed = tmp.path().join("killed");
    assert!(plan(&killed, "7", false).status.success());
    let mut child = Command::new(BIN)
        .args([
            "campaign",
            "run",
            "--dir",
            killed.to_str().unwrap(),
            "--threads",
            "2",
            "--quiet",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while finished(&killed) < 2 && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let at_kill = finished(&killed);
    assert!(
        (2..RUNS).contains(&at_kill),
        "the kill must land mid-campaign: {at_kill} of {RUNS} finished"
    );
    // Every result present is whole (atomic writes): it parses.
    for e in std::fs::read_dir(killed.join("runs")).unwrap().flatten() {
        let p = e.path().join("result.json");
        if p.exists() {
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).expect("whole JSON");
            assert_eq!(v["status"], "ok");
        }
    }
    // Resume: finished runs are kept, not redone.
    let kept: Vec<(PathBuf, std::time::SystemTime)> = std::fs::read_dir(killed.join("runs"))
        .unwrap()
        .flatten()
        .map(|e| e.path().join("result.json"))
        .filter(|p| p.exists())
        .map(|p| {
            let t = std::fs::metadata(&p).unwrap().modified().unwrap();
            (p, t)
        })
        .collect();
    run_in_process(&killed, "2");
    assert_eq!(finished(&killed), RUNS);
    for (p, t) in kept {
        assert_eq!(
            std::fs::metadata(&p).unwrap().modified().unwrap(),
            t,
            "{} was redone",
            p.display()
        );
    }
    assert_eq!(
        results(&killed),
        want,
        "killed + resumed on 2 threads differs from 1 thread"
    );

    // Cluster path: plan, xargs -P 2 run-one, collect.
    let xargs = tmp.path().join("xargs");
    assert!(plan(&xargs, "7", false).status.success());
    let status = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ls {dir}/runs/*/spec.json | xargs -P 2 -n 1 {BIN} campaign run-one >/dev/null",
            dir = xargs.display()
        ))
        .status()
        .unwrap();
    assert!(status.success());
    let out = fertibond(&["campaign", "collect", "--dir", xargs.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        results(&xargs),
        want,
        "xargs run-one + collect differs from in-process"
    );

    // The SLURM script names every spec.
    let out = fertibond(&["campaign", "slurm", "--dir", xargs.to_str().unwrap()]);
    assert!(out.status.success());
    let script = std::fs::read_to_string(xargs.join("slurm.sh")).unwrap();
    assert!(
        script.contains(&format!("#SBATCH --array=0-{}", RUNS - 1)),
        "{script}"
    );
    assert!(script.contains("campaign run-one"), "{script}");
    assert!(script.contains("pb-12"), "{script}");
}

#[test]
fn changed_settings_are_refused_unless_forced() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("c");
    assert!(plan(&dir, "1", false).status.success());
    // Same settings: accepted (idempotent).
    assert!(plan(&dir, "1", false).status.success());
    let out = plan(&dir, "2", false);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("other settings") && err.contains("--force"),
        "{err}"
    );
    let out = plan(&dir, "2", true);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let spec = std::fs::read_to_string(dir.join("runs/pb-01/spec.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&spec).unwrap();
    assert_eq!(v["config"]["pellet"]["seed"], 2);
}

#[test]
fn campaign_plan_is_the_screening_stage_of_regenerate() {
    let tmp = tempfile::tempdir().unwrap();
    let planned = tmp.path().join("planned");
    assert!(plan(&planned, "5", false).status.success());
    let regen = tmp.path().join("regen");
    let data = data_dir();
    let out = fertibond(&[
        "regenerate",
        "--resolution",
        "smoke",
        "--seed",
        "5",
        "--plan-only",
        "--quiet",
        "--data",
        data.to_str().unwrap(),
        "--out",
        regen.to_str().unwrap(),
    ]);
    // --plan-only stops after planning the first stage with pending runs.
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stage = regen.join("campaigns/screening");
    assert!(stage.join("slurm.sh").exists());
    for f in ["settings.hash", "design.csv", "runs/pb-07/spec.json"] {
        assert_eq!(
            std::fs::read(planned.join(f)).unwrap(),
            std::fs::read(stage.join(f)).unwrap(),
            "{f}"
        );
    }
}
