//! The committed built-in `paper` set, its generated Rust module, blob and
//! JSON all equal a fresh regeneration from `data/`, so they cannot drift.
//! If this fails after a data or fit change, rerun
//! `cargo run --release -p fertibond -- export --set paper --rust predictor/src/builtin/paper.rs`.

use fertibond::export;
use fertibond_predictor::{builtin, CoefficientSet};

fn fresh() -> CoefficientSet {
    export::paper_set(&fertibond_validation::data_dir()).expect("regenerates from data/")
}

fn repo_file(rel: &str) -> std::path::PathBuf {
    fertibond_validation::data_dir().join("..").join(rel)
}

#[test]
fn builtin_paper_set_equals_a_fresh_regeneration() {
    assert_eq!(builtin::paper(), fresh());
}

#[test]
fn generated_module_is_what_export_writes() {
    let text = export::rust::module(&fresh(), "PAPER", &export::rust::provenance("paper"));
    let committed = std::fs::read_to_string(repo_file("predictor/src/builtin/paper.rs"))
        .expect("committed module");
    assert!(text == committed, "predictor/src/builtin/paper.rs is stale: rerun `fertibond export --set paper --rust predictor/src/builtin/paper.rs`");
}

#[test]
fn committed_blob_and_json_are_what_export_writes() {
    let set = fresh();
    let blob = std::fs::read(fertibond_validation::data_file("coefficients/paper.blob"))
        .expect("committed blob");
    assert_eq!(blob, export::blob::to_bytes(&set).expect("encodes"));
    let json = std::fs::read_to_string(fertibond_validation::data_file("coefficients/paper.json"))
        .expect("committed JSON");
    assert_eq!(json, export::json::to_string(&set).expect("encodes"));
    assert_eq!(
        export::json::from_str(&json, "paper.json").expect("decodes"),
        set
    );
}

#[test]
fn regeneration_reports_bad_data_with_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    for sub in ["measured", "paper-simulation"] {
        std::fs::create_dir_all(dir.path().join(sub)).expect("mkdir");
    }
    let data = fertibond_validation::data_dir();
    for f in [
        "paper-simulation/table7_bbd_runs.csv",
        "paper-simulation/table9_solver_parameters.csv",
        "measured/table1_intrinsic.csv",
    ] {
        std::fs::copy(data.join(f), dir.path().join(f)).expect("copy");
    }
    std::fs::write(
        dir.path().join("measured/table9_max_load.csv"),
        "sample_id,moisture_content_pct,max_load_N\nx,7.4,93.7\ny,twelve,80\n",
    )
    .expect("write");
    let err = export::paper_set(dir.path()).expect_err("bad moisture value");
    let msg = format!("{err}");
    assert!(msg.contains("table9_max_load.csv"), "{msg}");
}
