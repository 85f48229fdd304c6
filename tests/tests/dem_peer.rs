//! Against the LAMMPS peer (`../shared/peers/lammps/`, vendored in
//! `data/peers/lammps/`): identical structures, and the peer-compatible
//! preset's rising curve.

use std::path::PathBuf;

use fertibond::dem::{lammps_io, packing, CompressionConfig, CompressionTest, PeerStructure};

/// Initial stiffness against the peer (the issue: 3 %).
const STIFFNESS_TOL: f64 = 0.03;
/// Peak load against the peer (the issue: 5 %).
const PEAK_TOL: f64 = 0.05;
/// Travel at the first bond break against the peer (relative); the peer's
/// CSV samples every 2.5 um (0.2 % of 1.0875 mm), ours every 5 um.
const FIRST_BREAK_TOL: f64 = 0.03;
/// The rising curve against the peer's, sample by sample (relative), with
/// the LAMMPS bond kinematics (`BondKinematics::LammpsTotal`) of the preset.
/// Measured: 3.3e-7 (VALIDATION.md); the bound leaves room for other libm
/// `acos`/`sqrt` roundings.
const CURVE_TOL: f64 = 1e-5;

fn peer_data(name: &str) -> PathBuf {
    fertibond_validation::data_dir()
        .join("peers/lammps/data")
        .join(name)
}

/// One row of a peer force-displacement CSV
/// (`time_s,disp_mm,F_top_N,F_bot_N,n_bonds,n_atoms`).
struct PeerRow {
    disp_mm: f64,
    top_n: f64,
    bonds: usize,
}

/// A peer curve from `data/peers/lammps/results/`.
fn peer_curve(name: &str) -> Vec<PeerRow> {
    let path = fertibond_validation::data_dir()
        .join("peers/lammps/results")
        .join(name);
    let mut rd =
        csv::Reader::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    rd.records()
        .map(|r| {
            let r = r.unwrap();
            PeerRow {
                disp_mm: r[1].parse().unwrap(),
                top_n: r[2].parse().unwrap(),
                bonds: r[4].parse().unwrap(),
            }
        })
        .collect()
}

/// The peer's first bond break (mm): the first row with fewer bonds than
/// the first row.
fn peer_first_break(c: &[PeerRow]) -> f64 {
    c.iter().find(|r| r.bonds < c[0].bonds).unwrap().disp_mm
}

/// The peer's peak as its README defines it: the largest top load (N) and
/// its travel (mm).
fn peer_peak(c: &[PeerRow]) -> (f64, f64) {
    c.iter().fold((f64::NEG_INFINITY, 0.0), |(m, d), r| {
        if r.top_n > m {
            (r.top_n, r.disp_mm)
        } else {
            (m, d)
        }
    })
}

/// The 20-60 % secant stiffness (N/mm) of the rising part (up to the
/// travel `until` mm) of a curve of (travel mm, load N), with the window set
/// by the peak load `peak` (N).
fn secant(curve: impl Iterator<Item = (f64, f64)>, peak: f64, until: f64) -> f64 {
    let sel: Vec<(f64, f64)> = curve
        .take_while(|&(d, _)| d <= until)
        .filter(|&(_, f)| f >= 0.2 * peak && f <= 0.6 * peak)
        .collect();
    let (a, b) = (sel[0], sel[sel.len() - 1]);
    (b.1 - a.1) / (b.0 - a.0)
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

/// The orientation step of the LAMMPS kinematics: 1000 steps of 1e-4 s at
/// 10 rad/s about z turn a sphere by 1 rad.
#[test]
fn lammps_orientation_step_turns_at_the_angular_velocity() {
    let mut q = fertibond::dem::bond_bpm::IDENTITY;
    for _ in 0..1000 {
        q = fertibond::dem::bond_bpm::richardson(q, [0.0, 0.0, 10.0], 0.5e-4);
    }
    let want = [0.5f64.cos(), 0.0, 0.0, 0.5f64.sin()];
    for k in 0..4 {
        // second order: about N (omega dt)^3 = 1e-6 at most
        assert!((q[k] - want[k]).abs() < 1e-6, "{q:?}");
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

/// The peer preset against the peer's whole R = 0.5 mm curve
/// (`results/fd_r05_np1.csv`): initial stiffness, first sample, first bond
/// break, the rising curve sample by sample, and the peak.
#[test]
fn peer_preset_matches_lammps_r05() {
    let lmp = peer_curve("fd_r05_np1.csv");
    let (peak, at) = peer_peak(&lmp); // 98.42 N at 1.16 mm
    let lmp_k = secant(lmp.iter().map(|r| (r.disp_mm, r.top_n)), peak, at);
    let lmp_break = peer_first_break(&lmp);
    let c = CompressionConfig::lammps_peer(PeerStructure::R05, peer_data("init_r05.data"));
    let r = CompressionTest::new(c).unwrap().run(&mut ()).unwrap();
    // initial stiffness by the peer's rule (the 20-60 % window of its peak)
    let k = secant(
        r.curve.iter().map(|r| (r.displacement_mm, r.load_top_n)),
        peak,
        at,
    );
    eprintln!("initial stiffness {k:.2} N/mm (LAMMPS {lmp_k:.2})");
    assert!(((k - lmp_k) / lmp_k).abs() < STIFFNESS_TOL, "stiffness {k}");
    // the very first sample (2.5 um) agrees to 5 digits with the peer's
    assert!(
        (lmp[1].disp_mm - r.curve[1].displacement_mm).abs() < 1e-9
            && (r.curve[1].load_top_n - lmp[1].top_n).abs() < 1e-5,
        "{} vs {}",
        r.curve[1].load_top_n,
        lmp[1].top_n
    );
    // the first bond break
    let fb = r.first_break_mm.expect("no bond broke");
    eprintln!("first bond break {fb:.4} mm (LAMMPS {lmp_break})");
    assert!(
        ((fb - lmp_break) / lmp_break).abs() < FIRST_BREAK_TOL,
        "first break {fb} mm"
    );
    // the rising curve, sample by sample from 0.01 mm up to the first break
    let mut worst: f64 = 0.0;
    for (a, b) in r.curve.iter().zip(&lmp).skip(4) {
        assert!((a.displacement_mm - b.disp_mm).abs() < 1e-9);
        if b.disp_mm >= lmp_break {
            break;
        }
        worst = worst.max(((a.load_top_n - b.top_n) / b.top_n).abs());
    }
    eprintln!("rising curve: largest relative difference {worst:.2e}");
    assert!(worst < CURVE_TOL, "rising curve off by {worst}");
    // the peak, by our fracture rule
    eprintln!(
        "peak {:.2} N at {:.4} mm (LAMMPS {peak} N at {at} mm), fractured {}",
        r.peak_load_n, r.displacement_at_peak_mm, r.fractured
    );
    assert!(r.fractured, "no fracture");
    assert!(
        ((r.peak_load_n - peak) / peak).abs() < PEAK_TOL,
        "peak {}",
        r.peak_load_n
    );
}

/// `cargo test --release -p fertibond-validation --test dem_peer -- --ignored`
///
/// The R = 0.3 mm peak (329.7 N at 2.185 mm): about 440 000 steps. Fails
/// (290.14 N at 1.940 mm, -12.0 %) and stays ignored. What is known
/// (VALIDATION.md, section 3.5): up to the final collapse our
/// curve follows the peer's within about 1 % in load and 0.3 % in intact
/// bonds; the peak is the load at which the damaged pellet collapses, and
/// that travel moves with sub-physical perturbations (time step x 0.999:
/// 303.74 N at 2.042 mm; initial positions +- 1e-12 m: 416.90 N at
/// 2.485 mm), and so does LAMMPS's (1 rank instead of the peer's 2:
/// 286.53 N at 1.920 mm). `scripts/peer_r03_ensemble.sh` runs the
/// ensemble. A single-run 5 % criterion on this peak therefore tests one
/// draw of a chaotic event; the test is kept as the criterion, not
/// weakened. Both codes' ensembles (VALIDATION.md, section 3.5: 11 runs of
/// ours, 4 of LAMMPS) cannot be told apart: mean -3.9 %, Welch 95 % CI
/// [-25, +17] %.
#[test]
#[ignore = "full R = 0.3 peer run: tens of minutes; fails (-12 %), see VALIDATION.md"]
fn peer_preset_matches_lammps_peak_r03() {
    let (peak, at) = peer_peak(&peer_curve("fd_r03_np2.csv"));
    let c = CompressionConfig::lammps_peer(PeerStructure::R03, peer_data("init_r03.data.gz"));
    let r = CompressionTest::new(c).unwrap().run(&mut ()).unwrap();
    eprintln!(
        "R = 0.3: peak {:.2} N at {:.3} mm (LAMMPS {peak} N at {at} mm), first break {:?} mm",
        r.peak_load_n, r.displacement_at_peak_mm, r.first_break_mm
    );
    assert!(
        ((r.peak_load_n - peak) / peak).abs() < PEAK_TOL,
        "peak {}",
        r.peak_load_n
    );
}
