//! `fertibond campaign run-one|collect|slurm` through the binary: run-one
//! prints Y2 as a number, a run that fails after an earlier success leaves
//! no curve, collect names an unreadable result.json, and slurm refuses
//! options it cannot write safely and quotes the binary for the shell.
//!
//! The runs use the `smoke` resolution (well under a second each).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_fertibond");

fn fertibond(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the fertibond binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A smoke screening campaign planned into a fresh directory.
fn planned(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "fertibond-campaign-cli-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data");
    let o = fertibond(&[
        "campaign",
        "plan",
        "--dir",
        dir.to_str().unwrap(),
        "--resolution",
        "smoke",
        "--data",
        data.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    dir
}

fn spec(dir: &Path, id: &str) -> PathBuf {
    dir.join("runs").join(id).join("spec.json")
}

#[test]
fn run_one_prints_y2_and_a_later_failure_leaves_no_curve() {
    let dir = planned("run-one");
    let s = spec(&dir, "pb-01");
    let o = fertibond(&["campaign", "run-one", s.to_str().unwrap()]);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let y2 = out
        .trim()
        .strip_prefix("pb-01: Y2 = ")
        .and_then(|r| r.strip_suffix(" N"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(y2.parse::<f64>().is_ok(), "{out}");
    let curve = dir.join("runs/pb-01/curve.csv");
    assert!(curve.exists());
    // The same run, now with a time step the engine refuses: it fails, and
    // the earlier success's curve is gone.
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&s).unwrap()).unwrap();
    v["config"]["time"]["timestep_s"] = serde_json::json!(1e-3);
    std::fs::write(&s, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let o = fertibond(&["campaign", "run-one", s.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("pb-01: failed"));
    assert!(!curve.exists(), "a failed run keeps an old curve");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn collect_names_an_unreadable_result() {
    let dir = planned("collect");
    for (id, bad) in [("pb-02", "{not json"), ("pb-03", "")] {
        std::fs::create_dir_all(dir.join("runs").join(id)).unwrap();
        std::fs::write(dir.join("runs").join(id).join("result.json"), bad).unwrap();
    }
    let o = fertibond(&["campaign", "collect", "--dir", dir.to_str().unwrap()]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2));
    for id in ["pb-02", "pb-03"] {
        let file = dir.join("runs").join(id).join("result.json");
        assert!(
            err.contains(&format!("run {id}: unreadable result"))
                && err.contains(&file.display().to_string()),
            "{id}: {err}"
        );
    }
    assert!(text(&o.stdout).contains("(2 with an unreadable result.json)"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn slurm_refuses_unsafe_options_and_quotes_the_binary() {
    let dir = planned("slurm");
    let d = dir.to_str().unwrap();
    let slurm = |extra: &[&str]| {
        let mut args = vec!["campaign", "slurm", "--dir", d];
        args.extend_from_slice(extra);
        fertibond(&args)
    };
    for (args, want) in [
        (&["--time", "bogus"][..], "`--time` = \"bogus\""),
        (&["--time", "1:75:00"][..], "`--time`"),
        (&["--max-parallel", "0"][..], "`--max-parallel` = \"0\""),
        (&["--partition", "a b;rm -rf x"][..], "`--partition`"),
    ] {
        let o = slurm(args);
        let e = text(&o.stderr);
        assert!(!o.status.success() && e.contains(want), "{args:?}: {e}");
    }
    assert!(
        !dir.join("slurm.sh").exists(),
        "nothing written when refused"
    );
    for t in ["90", "90:30", "02:00:00", "1-12", "1-12:30", "1-12:30:15"] {
        assert!(slurm(&["--time", t]).status.success(), "{t}");
    }
    let o = slurm(&[
        "--binary",
        "/opt/my bin/fertibond",
        "--partition",
        "long",
        "--max-parallel",
        "3",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let script = std::fs::read_to_string(dir.join("slurm.sh")).unwrap();
    assert!(
        script.contains(&format!(
            "exec '/opt/my bin/fertibond' campaign run-one \"{d}/runs/$ID/spec.json\""
        )),
        "{script}"
    );
    assert!(script.contains("#SBATCH --partition=long\n"));
    assert!(script.contains("#SBATCH --array=0-11%3\n"));
    let _ = std::fs::remove_dir_all(&dir);
}
