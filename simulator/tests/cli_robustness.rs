//! The binary against hostile input and surroundings: no panic, and errors
//! that name the bad value and where it came from.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_fertibond");

/// A fresh scratch directory for test `name`.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fertibond-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR").to_owned() + "/..")
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Fails on a panic (exit status 101 or a panic message).
fn assert_no_panic(o: &Output) {
    let e = stderr(o);
    assert!(
        o.status.code() != Some(101) && !e.contains("panicked"),
        "panicked: {e}"
    );
}

/// A measured file with `rows` (after the header) in `dir`.
fn measured(dir: &Path, name: &str, header: &str, rows: &[String]) -> PathBuf {
    let p = dir.join(name);
    let mut s = format!("{header}\n");
    for r in rows {
        s.push_str(r);
        s.push('\n');
    }
    std::fs::write(&p, s).unwrap();
    p
}

#[test]
fn a_closed_stdout_ends_the_command_quietly() {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = Command::new(BIN)
        .args([
            "diagnose",
            "--measured",
            "data/measured/table9_max_load.csv",
            "--model",
            "data/discrepancy/paper-model",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR").to_owned() + "/..")
        .stdout(writer)
        .output()
        .unwrap();
    assert_no_panic(&o);
    assert_eq!(o.status.code(), Some(141), "{}", stderr(&o));
}

/// A valid measured file from `synth` (no effect), as lines.
fn synth_lines(dir: &Path) -> Vec<String> {
    let p = dir.join("base.csv");
    let o = run(&[
        "synth",
        "--effect",
        "none",
        "--strength",
        "0",
        "--seed",
        "1",
        "--out",
        p.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

/// `diagnose --measured FILE` with the shipped model.
fn diagnose(file: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "diagnose",
        "--measured",
        file.to_str().unwrap(),
        "--model",
        "data/discrepancy/model",
    ];
    args.extend_from_slice(extra);
    run(&args)
}

/// Fails unless `o` failed cleanly with every one of `needles` in its
/// error message.
fn assert_refused(o: &Output, needles: &[&str]) {
    assert_no_panic(o);
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(1), "not refused: {e}");
    for n in needles {
        assert!(e.contains(n), "the error lacks `{n}`: {e}");
    }
}

#[test]
fn diagnose_refuses_files_it_cannot_read_honestly() {
    let dir = scratch("diagnose-input");
    let lines = synth_lines(&dir);
    let header = lines[0].clone();
    let body = &lines[1..];
    let cols: Vec<&str> = header.split(',').collect();
    let col = |name: &str| cols.iter().position(|c| *c == name).unwrap();
    let edit = |row: &str, c: usize, v: &str| {
        let mut f: Vec<String> = row.split(',').map(String::from).collect();
        f[c] = v.into();
        f.join(",")
    };

    // a length far beyond a pellet's (it must not reach statrs as inf, which panics)
    let mut rows = body.to_vec();
    rows[3] = edit(&rows[3], col("length_mm"), "1e300");
    let f = measured(&dir, "len.csv", &header, &rows);
    assert_refused(&diagnose(&f, &[]), &["line 5", "length_mm", "1e300"]);

    // a column named twice (its values would be read as the first one's)
    let dup = header.replacen("length_mm", "max_load_N", 1);
    let f = measured(&dir, "dup.csv", &dup, body);
    assert_refused(
        &diagnose(&f, &[]),
        &["line 1", "`max_load_N` appears twice"],
    );

    // a sample id used twice
    let mut rows = body.to_vec();
    let first_id = rows[0].split(',').next().unwrap().to_string();
    rows[9] = edit(&rows[9], col("sample_id"), &first_id);
    let f = measured(&dir, "dupid.csv", &header, &rows);
    assert_refused(&diagnose(&f, &[]), &["line 11", &first_id, "line 2"]);

    // ids numbered per moisture level are fine (the same id at another moisture)
    let mut rows = body.to_vec();
    let other_level = rows[25].clone();
    rows[25] = edit(&other_level, col("sample_id"), &first_id);
    let f = measured(&dir, "perlevel.csv", &header, &rows);
    let o = diagnose(&f, &[]);
    assert!(o.status.success(), "{}", stderr(&o));

    // one moisture level: no moisture law can be fitted
    let rows: Vec<String> = body
        .iter()
        .map(|r| edit(r, col("moisture_content_pct"), "12.40"))
        .collect();
    let f = measured(&dir, "onew.csv", &header, &rows);
    assert_refused(&diagnose(&f, &[]), &["1 moisture level", "at least 3"]);

    // a moisture where the model's linear law predicts no positive load
    let mut rows = body.to_vec();
    let last = rows.len() - 1;
    rows[last] = edit(&rows[last], col("moisture_content_pct"), "60");
    let f = measured(&dir, "w60.csv", &header, &rows);
    assert_refused(
        &diagnose(&f, &[]),
        &[
            &format!("line {}", last + 2),
            "moisture 60 %",
            "no positive max load",
        ],
    );

    // a byte-order mark (Excel's "CSV UTF-8") is not an error
    let f = dir.join("bom.csv");
    std::fs::write(&f, format!("\u{feff}{}\n", lines.join("\n"))).unwrap();
    let o = diagnose(&f, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn diagnose_neither_overwrites_its_input_nor_keeps_a_stale_model() {
    let dir = scratch("diagnose-output");
    let lines = synth_lines(&dir);
    let f = measured(&dir, "m.csv", &lines[0], &lines[1..]);
    let before = std::fs::read_to_string(&f).unwrap();
    assert_refused(
        &diagnose(&f, &["--json", f.to_str().unwrap()]),
        &["--json", "--measured", "replace"],
    );
    assert_eq!(std::fs::read_to_string(&f).unwrap(), before);

    // a report folder whose model/ is the model being read
    let danger = dir.join("danger");
    let model = danger.join("model");
    std::fs::create_dir_all(&model).unwrap();
    let shipped = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/discrepancy/model");
    for f in ["model.json", "sensitivity.json"] {
        std::fs::copy(format!("{shipped}/{f}"), model.join(f)).unwrap();
    }
    let o = run(&[
        "diagnose",
        "--measured",
        f.to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
        "--out",
        danger.to_str().unwrap(),
    ]);
    assert_refused(&o, &["--out", "overlaps the --model directory"]);
    assert!(
        model.join("model.json").exists(),
        "the model being read was removed"
    );

    // an augmented model of an earlier diagnosis into the same folder
    let out = dir.join("rep");
    let stale = out.join("model");
    std::fs::create_dir_all(&stale).unwrap();
    std::fs::write(stale.join("model.json"), "{}").unwrap();
    let o = diagnose(&f, &["--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("effect: none"),
        "the no-effect file should answer none"
    );
    assert!(
        !stale.exists(),
        "the earlier model outlived a `none` answer"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_refuses_runs_it_cannot_do() {
    let dir = scratch("simulate");
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    // sphere counts that would exhaust memory
    assert_refused(
        &run(&[
            "simulate",
            "--quiet",
            "--radius-mm",
            "0.001",
            "-E",
            "0.0005",
            "--out",
            o,
        ]),
        &["sphere_radius_mm", "spheres", "limit"],
    );
    // a plate that jumps through the contacts in one step
    assert_refused(
        &run(&["simulate", "--quiet", "--speed-mm-per-s", "1e6", "--out", o]),
        &["plate_speed_mm_per_s", "per time step"],
    );
    // a travel shorter than one curve row
    assert_refused(
        &run(&["simulate", "--quiet", "--max-travel-mm", "1e-9", "--out", o]),
        &["max_travel_mm", "no step"],
    );
    // over-damped bonds
    let cfg = dir.join("damp.toml");
    std::fs::write(
        &cfg,
        "[bond]\nnormal_stiffness_n_per_m3 = 3.36e10\nshear_stiffness_n_per_m3 = 2.24e10\n\
         critical_normal_stress_pa = 2.0e7\ncritical_shear_stress_pa = 3.6e6\n\
         bond_radius_mm = 0.30\ndamping_ratio = 2.0\n",
    )
    .unwrap();
    assert_refused(
        &run(&[
            "simulate",
            "--quiet",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            o,
        ]),
        &["bond.damping_ratio", "[0, 1]"],
    );
    // writing the structure over the file it was read from
    let data = dir.join("init.data");
    std::fs::copy(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../data/peers/lammps/data/init_r05.data"
        ),
        &data,
    )
    .unwrap();
    let d = data.to_str().unwrap();
    assert_refused(
        &run(&[
            "simulate",
            "--quiet",
            "--preset",
            "peer-r05",
            "--lammps-data",
            d,
            "--export-lammps",
            d,
            "--max-travel-mm",
            "0.01",
            "--out",
            o,
        ]),
        &["--export-lammps", "replace"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_writes_its_figures_and_clears_stale_frames() {
    let dir = scratch("frames");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("spheres_00007.vtk"), "stale").unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let o = run(&[
        "simulate",
        "--quiet",
        "--max-travel-mm",
        "0.05",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !out.join("spheres_00007.vtk").exists(),
        "a stale frame survived"
    );
    assert!(
        out.join("notes.txt").exists(),
        "a file that is not a frame was removed"
    );
    for f in ["curve.svg", "bonds.svg", "energy.svg"] {
        let s = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(s.starts_with("<svg"), "{f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Curves that end at their peak (a softened pellet that had not broken by
/// the end of its record) lack a post-peak ratio: the file is still read.
#[test]
fn diagnose_reads_synth_curves_that_end_at_their_peak() {
    let dir = scratch("short-curves");
    let f = dir.join("m.csv");
    let o = run(&[
        "synth",
        "--effect",
        "bond_softening",
        "--strength",
        "1",
        "--seed",
        "2",
        "--curves",
        "--out",
        f.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = diagnose(&f, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("effect: bond_softening"));
    let _ = std::fs::remove_dir_all(&dir);
}
