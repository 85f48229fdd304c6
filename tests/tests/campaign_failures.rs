//! Campaign bookkeeping through the library: a failing run is recorded with
//! its error and listed in results.csv, never dropped; a result belongs to
//! its spec (a changed spec reruns); ids are checked; a run on idle cores
//! (fewer runs than threads) gives the bits of a serial one.

use fertibond::campaign::{self, Campaign, CampaignError, FactorValue, RunSpec, RunStatus};
use fertibond::dem::CompressionConfig;

fn tiny(id: &str, seed: u64) -> RunSpec {
    let mut c = CompressionConfig::paper(3.36e10, 2.24e10, 2.0e7, 3.6e6, 0.30);
    c.pellet.seed = seed;
    c.loading.plate_speed_mm_per_s = 400.0;
    c.loading.max_travel_mm = 0.3;
    c.loading.output_every_mm = 0.01;
    RunSpec {
        id: id.into(),
        factors: vec![FactorValue {
            name: "E".into(),
            coded: Some(0.0),
            actual: 0.30,
        }],
        config: c,
    }
}

#[test]
fn a_failing_run_is_recorded_with_its_error_and_reported() {
    let tmp = tempfile::tempdir().unwrap();
    let mut bad = tiny("bad", 1);
    // A time step far beyond the stability limit: the engine refuses it.
    bad.config.time.timestep_s = Some(1e-3);
    let specs = vec![tiny("good", 1), bad];
    let c = campaign::plan(tmp.path(), "t", &"settings", &specs).unwrap();
    assert_eq!(c.run_pending(1, true).unwrap(), 2);
    let recs = campaign::collect(&c).unwrap();
    let bad = recs[1].1.as_ref().expect("the failed run has a result");
    assert_eq!(bad.status, RunStatus::Failed);
    let err = bad.error.as_deref().unwrap();
    assert!(err.contains("time step"), "{err}");
    assert_eq!(recs[0].1.as_ref().unwrap().status, RunStatus::Ok);
    let csv = std::fs::read_to_string(tmp.path().join("results.csv")).unwrap();
    assert!(csv.contains("bad,failed,"), "{csv}");
    assert!(csv.contains("time step"), "{csv}");
    // A failed run counts as finished: resuming does not loop on it.
    assert_eq!(c.run_pending(1, true).unwrap(), 0);
}

#[test]
fn results_belong_to_their_spec() {
    let tmp = tempfile::tempdir().unwrap();
    let c = campaign::plan(tmp.path(), "t", &1, &[tiny("r", 1)]).unwrap();
    c.run_pending(1, true).unwrap();
    let first = c.complete_records().unwrap()[0].1.clone();
    // Same settings, new spec: refused without force.
    let e = campaign::plan(tmp.path(), "t", &1, &[tiny("r", 2)]).unwrap_err();
    assert!(matches!(e, CampaignError::SettingsChanged { .. }), "{e}");
    let c = campaign::plan_with(tmp.path(), "t", &1, &[tiny("r", 2)], true).unwrap();
    assert_eq!(
        c.pending().unwrap().len(),
        1,
        "the old result must not count"
    );
    c.run_pending(1, true).unwrap();
    let second = Campaign::open(tmp.path())
        .unwrap()
        .complete_records()
        .unwrap()[0]
        .1
        .clone();
    assert_ne!(first.spec_hash, second.spec_hash);
    assert_ne!(first.state_hash, second.state_hash, "another packing seed");
}

#[test]
fn bad_and_duplicate_ids_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    for id in ["", "../x", "a b", "-x"] {
        let e = campaign::plan(tmp.path(), "t", &1, &[tiny(id, 1)]).unwrap_err();
        assert!(matches!(e, CampaignError::BadRunId { .. }), "{id:?}: {e}");
    }
    let e = campaign::plan(tmp.path(), "t", &1, &[tiny("a", 1), tiny("a", 2)]).unwrap_err();
    assert!(e.to_string().contains("two runs"), "{e}");
    assert!(matches!(
        Campaign::open(&tmp.path().join("nothing")),
        Err(CampaignError::NotACampaign(_))
    ));
}

#[test]
fn fewer_runs_than_cores_run_split_with_the_serial_bits() {
    assert_eq!(campaign::inner_threads(2, 1), 2);
    assert_eq!(campaign::inner_threads(2, 2), 1);
    assert_eq!(campaign::inner_threads(32, 12), 2);
    assert_eq!(campaign::inner_threads(32, 40), 1);
    assert_eq!(campaign::inner_threads(4, 0), 1);
    let serial = tempfile::tempdir().unwrap();
    let split = tempfile::tempdir().unwrap();
    let spec = [tiny("r", 1)];
    let a = campaign::plan(serial.path(), "t", &1, &spec).unwrap();
    a.run_pending(1, true).unwrap();
    let b = campaign::plan(split.path(), "t", &1, &spec).unwrap();
    b.run_pending(2, true).unwrap();
    let (ra, rb) = (
        a.complete_records().unwrap()[0].1.clone(),
        b.complete_records().unwrap()[0].1.clone(),
    );
    assert_eq!(ra.threads, Some(1));
    assert_eq!(rb.threads, Some(2), "one run on a two-thread pool");
    assert_eq!(ra.state_hash, rb.state_hash);
    assert_eq!(ra.peak_load_n, rb.peak_load_n);
    let curve = |d: &std::path::Path| std::fs::read(d.join("runs/r/curve.csv")).unwrap();
    assert_eq!(curve(serial.path()), curve(split.path()));
    assert_eq!(
        std::fs::read(serial.path().join("results.csv")).ok(),
        std::fs::read(split.path().join("results.csv")).ok()
    );
}
