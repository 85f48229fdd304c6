//! Against the LAMMPS peer (`../shared/peers/lammps/`): identical
//! structures, and the peer-compatible preset's rising curve.

use std::path::PathBuf;

use fertibond::dem::{lammps_io, packing, CompressionConfig, CompressionTest, PeerStructure};

/// Initial stiffness against the peer (the issue: 3 %).
const STIFFNESS_TOL: f64 = 0.03;
/// Peak load against the peer (the issue: 5 %).
const PEAK_TOL: f64 = 0.05;

fn peer_data(name: &str) -> PathBuf {
    fertibond_validation::data_dir()
        .join("../../shared/peers/lammps/data")
        .join(name)
}

fn same_set(mut a: Vec<[f64; 3]>, mut b: Vec<[f64; 3]>) {
    assert_eq!(a.len(), b.len());
    let key = |p: &[f64; 3]| {
        [
            (p[0] * 1e9).round() as i64,
            (p[1] * 1e9).round() as i64,
            (p[2] * 1e9).round() as i64,
        ]
    };
    a.sort_by_key(key);
    b.sort_by_key(key);
    for (p, q) in a.iter().zip(&b) {
        for k in 0..3 {
            assert!((p[k] - q[k]).abs() < 1e-12, "{p:?} vs {q:?}");
        }
    }
}

#[test]
fn fcc_packing_reproduces_the_peer_structures() {
    for (file, r, n, nb) in [
        ("init_r05.data", 0.5e-3, 243, 1088),
        ("init_r03.data.gz", 0.3e-3, 1488, 7688),
    ] {
        let s = lammps_io::read(&peer_data(file)).unwrap();
        assert_eq!((s.pos.len(), s.bonds.len()), (n, nb), "{file}");
        let ours = packing::fcc(r, 6e-3, 10e-3);
        same_set(ours.clone(), s.pos.clone());
        let radii = vec![r; ours.len()];
        assert_eq!(
            packing::bonds_within(&ours, &radii, 1.1).len(),
            nb,
            "{file}: bond count"
        );
    }
}

#[test]
fn lammps_export_round_trips() {
    let s = lammps_io::read(&peer_data("init_r05.data")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("out.data");
    lammps_io::write(&p, &s).unwrap();
    let back = lammps_io::read(&p).unwrap();
    assert_eq!(back, s);
}

fn peer_stiffness(curve: &[fertibond::dem::CurveRow], peak: f64) -> f64 {
    let sel: Vec<_> = curve
        .iter()
        .filter(|r| r.load_top_n >= 0.2 * peak && r.load_top_n <= 0.6 * peak)
        .collect();
    let (a, b) = (sel[0], sel[sel.len() - 1]);
    (b.load_top_n - a.load_top_n) / (b.displacement_mm - a.displacement_mm)
}

#[test]
fn peer_preset_matches_lammps_initial_stiffness_r05() {
    let mut c = CompressionConfig::lammps_peer(PeerStructure::R05, peer_data("init_r05.data"));
    c.loading.max_travel_mm = 0.75;
    let r = CompressionTest::new(c).unwrap().run(&mut ()).unwrap();
    // the peer's rule, with the peer's peak (98.42 N) fixing the 20-60 % window
    let k = peer_stiffness(&r.curve, 98.42);
    eprintln!("initial stiffness {k:.2} N/mm (LAMMPS 89.47)");
    assert!(((k - 89.47) / 89.47).abs() < STIFFNESS_TOL, "stiffness {k}");
    // the very first sample agrees to 5 digits with the peer's CSV (0.1343421 N)
    assert!(
        (r.curve[1].load_top_n - 0.1343421).abs() < 1e-5,
        "{}",
        r.curve[1].load_top_n
    );
}

/// `cargo test --release -p fertibond-validation --test dem_peer -- --ignored`
#[test]
#[ignore = "full peer runs: ~15 s (R = 0.5) and several minutes (R = 0.3)"]
fn peer_preset_matches_lammps_peak() {
    for (which, file, peak, at) in [
        (PeerStructure::R05, "init_r05.data", 98.42, 1.16),
        (PeerStructure::R03, "init_r03.data.gz", 329.7, 2.185),
    ] {
        let c = CompressionConfig::lammps_peer(which, peer_data(file));
        let r = CompressionTest::new(c).unwrap().run(&mut ()).unwrap();
        eprintln!(
            "{file}: peak {:.2} N at {:.3} mm (LAMMPS {peak} N at {at} mm), first break {:?} mm",
            r.peak_load_n, r.displacement_at_peak_mm, r.first_break_mm
        );
        assert!(
            ((r.peak_load_n - peak) / peak).abs() < PEAK_TOL,
            "{file}: peak {}",
            r.peak_load_n
        );
    }
}
