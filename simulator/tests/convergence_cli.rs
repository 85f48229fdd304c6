//! `fertibond convergence` through the binary: `--from-runs` reads
//! `runs.csv` by its header names and refuses bad loads with the file and
//! line; bad `--seeds`, `--levels` and base settings are reported with what
//! was given; `--plan-only` plans the study's campaign for a cluster.
//! Nothing here runs a simulation.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_fertibond");

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "fertibond-convergence-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `fertibond convergence --quiet ARGS --out DIR`.
fn convergence(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .arg("convergence")
        .arg("--quiet")
        .args(args)
        .arg("--out")
        .arg(dir.join("out"))
        .env("FERTIBOND_PNG", "0")
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A finished `--seeds 1-3 --study dt` study's rows (paper preset), as
/// (column, values per row).
const COLUMNS: [(&str, [&str; 6]); 13] = [
    ("seed", ["1", "1", "2", "2", "3", "3"]),
    ("study", ["base", "dt", "base", "dt", "base", "dt"]),
    ("level", ["0", "1", "0", "1", "0", "1"]),
    (
        "dt_s",
        ["3.6e-7", "1.8e-7", "3.6e-7", "1.8e-7", "3.6e-7", "1.8e-7"],
    ),
    (
        "timestep_fraction",
        ["0.05", "0.025", "0.05", "0.025", "0.05", "0.025"],
    ),
    ("speed_mm_per_s", ["50", "50", "50", "50", "50", "50"]),
    ("y2_n", ["60", "60.3", "62", "61.5", "58", "58.4"]),
    ("y1_mm", ["0.5", "0.7", "0.52", "0.6", "0.48", "0.9"]),
    ("peak_reached", ["true"; 6]),
    ("steps", ["1000", "2000", "1000", "2000", "1000", "2000"]),
    ("stop", ["fractured"; 6]),
    ("wall_s", ["1.00"; 6]),
    ("error", [""; 6]),
];

/// `runs.csv` with its columns in `order` (indices into `COLUMNS`), and
/// `edit` applied to the (column, row) cells it names.
fn runs_csv(order: &[usize], edit: &dyn Fn(&str, usize, &str) -> String) -> String {
    let mut s = order
        .iter()
        .map(|&c| COLUMNS[c].0)
        .collect::<Vec<_>>()
        .join(",");
    s.push('\n');
    for r in 0..6 {
        let row: Vec<String> = order
            .iter()
            .map(|&c| edit(COLUMNS[c].0, r, COLUMNS[c].1[r]))
            .collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

const STUDY: [&str; 4] = ["--seeds", "1-3", "--study", "dt"];

fn from_runs(dir: &Path, name: &str, text: &str) -> Output {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let mut args = STUDY.to_vec();
    args.extend(["--from-runs", path.to_str().unwrap()]);
    convergence(dir, &args)
}

#[test]
fn from_runs_reads_columns_by_name() {
    let dir = out_dir("by-name");
    let keep = |_: &str, _: usize, v: &str| v.to_string();
    let natural: Vec<usize> = (0..13).collect();
    let a = from_runs(&dir, "a.csv", &runs_csv(&natural, &keep));
    assert!(a.status.success(), "{}", stderr(&a));
    let verdict = String::from_utf8_lossy(&a.stdout)
        .lines()
        .next()
        .unwrap()
        .to_string();
    // Mean of 0.5 %, -0.806 %, 0.690 %.
    assert!(verdict.contains("Y2 change mean +0.13 %"), "{verdict}");
    // The same data with its columns in another order: the same analysis.
    let b = from_runs(
        &dir,
        "b.csv",
        &runs_csv(&[7, 6, 12, 0, 1, 2, 3, 4, 5, 8, 9, 10, 11], &keep),
    );
    assert!(b.status.success(), "{}", stderr(&b));
    assert_eq!(
        String::from_utf8_lossy(&b.stdout).lines().next(),
        Some(verdict.as_str())
    );
    // A missing column is named.
    let mut no_y2 = natural.clone();
    no_y2.retain(|&c| c != 6);
    let c = from_runs(&dir, "c.csv", &runs_csv(&no_y2, &keep));
    let e = stderr(&c);
    assert!(!c.status.success());
    assert!(
        e.contains("c.csv") && e.contains("missing column `y2_n`"),
        "{e}"
    );
}

#[test]
fn from_runs_refuses_bad_loads_with_file_and_line() {
    let dir = out_dir("bad-loads");
    let natural: Vec<usize> = (0..13).collect();
    for bad in ["NaN", "-5", "0"] {
        let edit = |c: &str, r: usize, v: &str| {
            if c == "y2_n" && r == 2 {
                bad.to_string()
            } else {
                v.to_string()
            }
        };
        let o = from_runs(&dir, "bad.csv", &runs_csv(&natural, &edit));
        let e = stderr(&o);
        assert!(!o.status.success(), "{bad}");
        assert!(
            e.contains("bad.csv") && e.contains("line 4") && e.contains("`y2_n`"),
            "{bad}: {e}"
        );
    }
}

#[test]
fn bad_settings_say_what_was_given() {
    let dir = out_dir("settings");
    let e = stderr(&convergence(&dir, &["--seeds=0"]));
    assert!(e.contains("`seeds` = 0:") && e.contains("(1 given)"), "{e}");
    let e = stderr(&convergence(&dir, &["--levels", "0"]));
    assert!(e.contains("`--levels` = 0"), "{e}");
    let e = stderr(&convergence(&dir, &["--seeds", "1-2", "--dt-levels", "4"]));
    assert!(e.contains("`--dt-levels` = 4"), "{e}");
    let e = stderr(&convergence(&dir, &["--seeds", "1-2", "--radius-mm", "0"]));
    assert!(
        e.contains("invalid `base configuration`: ") && e.contains("sphere_radius_mm"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
}

/// `--plan-only` writes the study's runs as a campaign in `OUT/campaign`
/// (one spec per seed and level, a SLURM array can run them) and runs
/// nothing; planning again with more seeds keeps the planned runs' ids.
#[test]
fn plan_only_plans_the_campaign_and_runs_nothing() {
    let dir = out_dir("plan-only");
    let o = convergence(&dir, &["--seeds", "1-2", "--study", "dt", "--plan-only"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let camp = dir.join("out").join("campaign");
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(camp.join("campaign.json")).unwrap())
            .unwrap();
    let ids: Vec<&str> = index["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(
        ids,
        ["seed-1-base", "seed-1-dt-1", "seed-2-base", "seed-2-dt-1"]
    );
    assert!(stderr(&o).contains("4 to run"), "{}", stderr(&o));
    assert!(!camp.join("runs/seed-1-base/result.json").exists());
    assert!(!dir.join("out").join("runs.csv").exists());
    let spec: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(camp.join("runs/seed-2-dt-1/spec.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(spec["config"]["pellet"]["seed"], 2);
    assert_eq!(spec["config"]["time"]["timestep_fraction"], 0.025);
    let o = convergence(&dir, &["--seeds", "1-3", "--study", "dt", "--plan-only"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let design = std::fs::read_to_string(camp.join("design.csv")).unwrap();
    assert_eq!(design.lines().count(), 7, "{design}");
    assert!(design.contains("\nseed-3-dt-1,"), "{design}");
}
