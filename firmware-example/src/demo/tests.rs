use super::*;

extern crate std;
use std::string::String;

#[test]
fn the_demo_passes_its_own_checks_on_the_host() {
    let mut out = String::new();
    let mut c = Controller::unloaded();
    let mut scratch = Scratch::new();
    let r = run(&mut out, &BLOBS, &mut c, &mut scratch);
    assert_eq!(r, Ok(()), "demo output so far:\n{out}");
    let lines = |p: &str| out.lines().filter(|l| l.starts_with(p)).count();
    // 16 moistures × (min-distance + table9 if present) × 3 sets.
    assert!(lines("PRED ") >= 3 * SWEEP_PCT.len(), "{out}");
    assert_eq!(lines("CTRL "), scenario().len() + 3 + SWEEP_PCT.len());
    assert_eq!(lines("BLOB "), 9);
    // bounds for every sweep moisture of the three format-2 sets, one
    // (an error) for the format-1 blob
    assert_eq!(lines("BOUNDS "), 3 * SWEEP_PCT.len() + 1);
}

#[test]
fn the_scenario_reaches_the_wet_end_the_paper_inverse_cannot() {
    let c = Controller::with_builtin(ControllerConfig::default()).expect("defaults");
    let g = ControllerConfig::default().geometry;
    let n = scenario()
        .iter()
        .filter(|&&m| matches!(c.predictor().predict(m, &g), Err(Error::Infeasible { .. })))
        .count();
    assert!(n >= 2, "{n} wet-end readings");
}

#[test]
fn the_scenario_is_fully_written() {
    // The script fills its array exactly (the push closure would drop
    // extra readings silently): the last readings are the recovery.
    let s = scenario();
    assert_eq!(s[s.len() - 1], 14.5);
    assert_eq!(s[s.len() - 7], 14.2);
}
