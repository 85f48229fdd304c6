//! Reproducibility of the whole `regenerate` chain at the `smoke`
//! resolution: the same seed gives the same campaigns, fits and coefficient
//! set, bit for bit, whether the pipeline runs on one thread or two, and
//! whether it was killed with SIGKILL mid-run and run again or not.
//!
//! Compared byte for byte: every campaign's `design.csv`, `settings.hash`,
//! `results.csv`, each run's `spec.json` and `curve.csv` (none for a failed
//! run: its error is in `results.csv`), the files in `coefficients/`,
//! and `regeneration.json` as a JSON value without its `stage_times` (wall
//! times, the only field that may differ; they are also in `report.md`,
//! which is therefore not compared) and with its `coefficient_files` made
//! relative to the output directory.
//!
//! The one-thread reference runs concurrently with the two-thread run that
//! is killed and rerun (about a minute in all on 2 cores).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use fertibond_validation::data_dir;

fn bin() -> PathBuf {
    // The binary of this workspace's release build (the test command builds
    // it with `cargo test --workspace --release`).
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/release/fertibond")
}

fn regenerate(out: &Path, threads: &str) -> Command {
    let mut c = Command::new(bin());
    c.args([
        "regenerate",
        "--resolution",
        "smoke",
        "--quiet",
        "--threads",
        threads,
        "--out",
    ])
    .arg(out)
    .arg("--data")
    .arg(data_dir());
    c
}

fn run_to_end(out: &Path, threads: &str) {
    let o = regenerate(out, threads)
        .output()
        .expect("fertibond binary (cargo build --release -p fertibond)");
    assert!(
        o.status.success(),
        "{}: {}",
        out.display(),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Finished runs (a `result.json` exists: it is written last, atomically)
/// across every campaign of a regeneration directory.
fn finished(out: &Path) -> usize {
    let Ok(campaigns) = std::fs::read_dir(out.join("campaigns")) else {
        return 0;
    };
    campaigns
        .flatten()
        .filter_map(|c| std::fs::read_dir(c.path().join("runs")).ok())
        .flat_map(|runs| runs.flatten())
        .filter(|r| r.path().join("result.json").exists())
        .count()
}

/// The compared files, as (path relative to `out`, bytes), sorted.
fn snapshot(out: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    let mut push = |p: PathBuf| {
        let rel = p.strip_prefix(out).unwrap().display().to_string();
        let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        files.push((rel, bytes));
    };
    for c in std::fs::read_dir(out.join("campaigns")).unwrap().flatten() {
        for f in ["design.csv", "settings.hash", "results.csv"] {
            push(c.path().join(f));
        }
        for r in std::fs::read_dir(c.path().join("runs")).unwrap().flatten() {
            push(r.path().join("spec.json"));
            // A failed run has no curve; its failure is in results.csv.
            let curve = r.path().join("curve.csv");
            if curve.exists() {
                push(curve);
            }
        }
    }
    for f in std::fs::read_dir(out.join("coefficients"))
        .unwrap()
        .flatten()
    {
        push(f.path());
    }
    let mut g: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("regeneration.json")).unwrap())
            .unwrap();
    let o = g.as_object_mut().unwrap();
    let times = o.remove("stage_times").expect("stage_times");
    assert!(!times.as_array().unwrap().is_empty());
    // The coefficient files are named by their path under `out`.
    let prefix = out.display().to_string();
    for f in o["coefficient_files"]
        .as_array_mut()
        .expect("coefficient_files")
    {
        let rel = f
            .as_str()
            .and_then(|p| p.strip_prefix(&prefix))
            .unwrap_or_else(|| panic!("{f} not under {prefix}"))
            .to_string();
        *f = serde_json::Value::String(rel);
    }
    files.push((
        "regeneration.json without stage_times".into(),
        serde_json::to_vec_pretty(&g).unwrap(),
    ));
    files.sort();
    files
}

fn assert_same(a: &[(String, Vec<u8>)], b: &[(String, Vec<u8>)], what: &str) {
    let names = |s: &[(String, Vec<u8>)]| s.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(a), names(b), "{what}: different files");
    for ((name, x), (_, y)) in a.iter().zip(b) {
        assert!(x == y, "{what}: {name} differs");
    }
}

fn kill(mut child: Child) {
    child.kill().expect("SIGKILL");
    child.wait().expect("reaped");
}

#[test]
fn same_seed_same_regeneration_whatever_the_threads_and_interruptions() {
    let tmp = tempfile::tempdir().unwrap();
    let one = tmp.path().join("threads-1");
    let two = tmp.path().join("threads-2-killed");

    // The one-thread reference, uninterrupted, in the background.
    let reference_run = regenerate(&one, "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("fertibond binary (cargo build --release -p fertibond)");

    // Two threads, killed with SIGKILL (Child::kill) past the screening
    // stage and before the end, then run again to the end.
    let child = regenerate(&two, "2")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("fertibond binary (cargo build --release -p fertibond)");
    let t0 = Instant::now();
    while finished(&two) < 14 && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(5));
    }
    kill(child);
    let at_kill = finished(&two);
    let done_at_kill = two.join("regeneration.json").exists();
    run_to_end(&two, "2");
    let o = reference_run.wait_with_output().expect("reference run");
    assert!(
        o.status.success(),
        "1 thread: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let reference = snapshot(&one);
    let total = finished(&one);
    // 12 screening runs, 29 Box-Behnken runs, the path and the validation.
    assert!(total > 41, "{total} runs");
    assert!(reference.len() > total, "{} files", reference.len());
    assert!(
        (14..total).contains(&at_kill) && !done_at_kill,
        "the kill must land mid-run: {at_kill} of {total} runs finished"
    );
    assert_eq!(finished(&two), total);
    assert_same(&reference, &snapshot(&two), "2 threads, killed and rerun");
}
