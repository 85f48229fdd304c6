//! The split gives the serial path's bits: through bond breakage, with the
//! LAMMPS kinematics, across path switches and at a divergence.

use super::super::HEALTH_INTERVAL;
use crate::dem::{BondKinematics, CompressionConfig, CompressionTest, PeerStructure};

/// Runs `steps` steps of `c` serially and on the forced split from the
/// same start and compares the bits; returns the bonds broken.
fn split_matches_serial(c: CompressionConfig, steps: u64) -> usize {
    // the split alone (no switching to serial)
    split_matches_serial_with(c, steps, true)
}

/// [`split_matches_serial`], with `force`: the split alone, else the
/// run's own choice between the split and the serial path.
fn split_matches_serial_with(mut c: CompressionConfig, steps: u64, force: bool) -> usize {
    c.threads = 1;
    let mut one = CompressionTest::new(c.clone()).unwrap().system().clone();
    one.run(steps).unwrap();
    c.threads = 2;
    let mut two = CompressionTest::new(c).unwrap().system().clone();
    two.split_choice.force_split = force;
    two.run(steps).unwrap();
    assert_eq!(two.broken_bonds, one.broken_bonds);
    assert_eq!(
        two.energy().released_by_breakage_j.to_bits(),
        one.energy().released_by_breakage_j.to_bits()
    );
    assert_eq!(two.state_hash(), one.state_hash(), "1 and 2 threads differ");
    for (a, b) in two.walls.iter().zip(&one.walls) {
        assert_eq!(a.force.map(f64::to_bits), b.force.map(f64::to_bits));
        assert_eq!(a.work_j.to_bits(), b.work_j.to_bits());
    }
    assert_eq!(two.bpm, one.bpm, "LAMMPS-kinematics states differ");
    assert_eq!(two.rebuilds(), one.rebuilds());
    one.broken_bonds
}

/// A 3 mm pellet, loosely packed: few spheres, bonds break early.
fn small_pellet() -> CompressionConfig {
    let mut c = CompressionConfig::default();
    c.pellet.diameter_mm = 3.0;
    c.pellet.length_mm = 3.0;
    c.pellet.packing_fraction = 0.45;
    c
}

/// The split must give the serial bits also once bonds break (the
/// golden-hash test covers the intact phase of the default pellet), with
/// and without the Hertz contact between bonded spheres.
#[test]
fn two_threads_match_one_bitwise_through_bond_breakage() {
    for hertz_between_bonded in [true, false] {
        let mut c = small_pellet();
        c.contact.hertz_between_bonded = hertz_between_bonded;
        let dt = CompressionTest::new(c.clone()).unwrap().system().params.dt;
        // 0.6 mm of travel at the default 50 mm/s
        let steps = (0.6e-3 / 50e-3 / dt) as u64;
        let broken = split_matches_serial(c, steps);
        assert!(broken > 0, "no bond broke: the test must exercise breakage");
    }
}

/// The LAMMPS kinematics on the split (each thread advancing the
/// orientations of its bonds' ends in its own table) through bond
/// breakage: forced, and with the run's own choice, which times a
/// serial stretch, then a split one, then keeps the faster (so the
/// serial table goes stale in a split session and is taken back from
/// the bonds' copies afterwards).
#[test]
fn lammps_kinematics_split_matches_serial_through_breakage_and_path_switches() {
    let mut c = small_pellet();
    c.bond.kinematics = BondKinematics::LammpsTotal;
    let dt = CompressionTest::new(c.clone()).unwrap().system().params.dt;
    let steps = (0.6e-3 / 50e-3 / dt) as u64;
    assert!(steps > 3 * HEALTH_INTERVAL, "the run must switch paths");
    for force in [true, false] {
        let broken = split_matches_serial_with(c.clone(), steps, force);
        assert!(broken > 0, "no bond broke: the test must exercise breakage");
    }
}

/// A divergence found by a check inside a split session (here in the
/// helper's range) stops the run at the same step, with the same cause
/// and the same state, as on the serial path.
#[test]
fn a_divergence_inside_a_session_stops_as_the_serial_run_does() {
    let c = small_pellet();
    let run = |threads: usize| {
        let mut c = c.clone();
        c.threads = threads;
        let mut s = CompressionTest::new(c).unwrap().system().clone();
        s.split_choice.force_split = true;
        let k = s.particles.len() - 1;
        // three times max_speed (100 m/s): the first check fails
        s.particles.vel[k] = [300.0, 0.0, 0.0];
        let e = s.run(4 * HEALTH_INTERVAL).unwrap_err();
        (e.to_string(), s.step, s.state_hash())
    };
    let one = run(1);
    assert_eq!(one.1, HEALTH_INTERVAL, "{}", one.0);
    assert_eq!(run(2), one);
}

/// The forced split through a whole default run to fracture (88 596
/// steps) and on the peer's R = 0.3 mm structure: heavy, run with
/// `cargo test --release -p fertibond -- --ignored split`.
#[test]
#[ignore]
fn two_threads_match_one_bitwise_on_full_runs() {
    let broken = split_matches_serial(CompressionConfig::default(), 88_596);
    assert!(
        broken > 100,
        "the default run must fracture: {broken} broken"
    );
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../data/peers/lammps/data/init_r03.data.gz");
    for kinematics in [BondKinematics::Incremental, BondKinematics::LammpsTotal] {
        let mut c = CompressionConfig::lammps_peer(PeerStructure::R03, data.clone());
        c.bond.kinematics = kinematics;
        split_matches_serial(c, 5_000);
    }
}

/// The same on the LAMMPS peer's R = 0.5 mm structure with its preset
/// (LAMMPS bond kinematics and lever arms), intact phase.
#[test]
fn two_threads_match_one_bitwise_on_the_peer_preset() {
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../data/peers/lammps/data/init_r05.data");
    let c = CompressionConfig::lammps_peer(PeerStructure::R05, data);
    split_matches_serial(c, 3000);
}
