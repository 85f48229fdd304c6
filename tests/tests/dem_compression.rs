//! The compression test: determinism across thread counts (golden hash),
//! time-step convergence of the peak, the summary contents.

use fertibond::dem::{CompressionConfig, CompressionTest};
use fertibond_validation::small_pellet as small;

/// The pinned state hash of the 0.4 mm default run. A change of physics,
/// packing or summation order changes it: check the physics tests, then
/// update it on purpose.
const GOLDEN_HASH: u64 = 0x9967_adc7_0445_ea6e;

/// Halving the step must move the peak by less than this (the issue: 1 %).
const DT_PEAK_TOL: f64 = 0.01;

#[test]
fn runs_are_bitwise_identical_for_one_and_two_threads() {
    let mut hashes = Vec::new();
    for threads in [1, 2, 1] {
        let mut c = CompressionConfig::default();
        c.loading.max_travel_mm = 0.4;
        c.threads = threads;
        let r = CompressionTest::new(c).unwrap().run(&mut ()).unwrap();
        hashes.push((r.state_hash, r.peak_load_n));
    }
    eprintln!("state hashes {hashes:x?}");
    assert_eq!(hashes[0], hashes[1], "1 and 2 threads differ");
    assert_eq!(hashes[0], hashes[2], "two serial runs differ");
    assert_eq!(hashes[0].0, GOLDEN_HASH, "golden state hash changed");
}

#[test]
fn halving_the_time_step_moves_the_peak_by_under_one_percent() {
    let mut peaks = Vec::new();
    for f in [0.05, 0.025] {
        let mut c = small();
        c.time.timestep_fraction = f;
        let r = CompressionTest::new(c).unwrap().run(&mut ()).unwrap();
        eprintln!(
            "fraction {f}: dt {:.3e} s, {} spheres, {} bonds, peak {:.4} N at {:.4} mm",
            r.dt_s, r.pellet.spheres, r.pellet.bonds, r.peak_load_n, r.displacement_at_peak_mm
        );
        assert!(
            r.first_break_mm.is_some(),
            "no bond broke: the test must reach the peak"
        );
        peaks.push(r.peak_load_n);
    }
    let rel = (peaks[1] - peaks[0]).abs() / peaks[0];
    assert!(rel < DT_PEAK_TOL, "peak moved by {:.3} %", 100.0 * rel);
}

#[test]
fn energy_account_balances_and_plates_agree_before_breakage() {
    let mut c = CompressionConfig::default();
    c.loading.max_travel_mm = 0.5;
    let r = CompressionTest::new(c).unwrap().run(&mut ()).unwrap();
    let e = r.energy;
    assert!(e.wall_work_j > 0.0);
    // nothing is created: the stored and kinetic energy never exceed the input
    assert!(e.kinetic_j + e.bond_elastic_j + e.contact_elastic_j <= e.initial_j + e.wall_work_j);
    assert!(
        e.dissipated_j >= -1e-6 * e.wall_work_j,
        "negative dissipation {}",
        e.dissipated_j
    );
    // quasi-static: top and bottom plate loads agree once loaded
    for row in r.curve.iter().filter(|row| row.displacement_mm > 0.2) {
        let rel = (row.load_top_n - row.load_bottom_n).abs() / row.load_top_n;
        assert!(
            rel < 0.02,
            "at {} mm: top {} N, bottom {} N",
            row.displacement_mm,
            row.load_top_n,
            row.load_bottom_n
        );
    }
    let s = r.summary_json(&CompressionConfig::default());
    assert!(s["peak_load_N"].is_number());
    assert!(s["displacement_at_peak_mm"].is_number());
}

/// The figures of a run show what its summary says: the peak marker is the
/// run's (Y1, Y2), and the drawn secant's slope is the reported initial
/// stiffness, through rows at 20-60 % of the peak before it.
#[test]
fn the_figures_show_the_runs_peak_and_stiffness_secant() {
    use fertibond::study::curve_figures::{bonds_svg, energy_svg, load_svg};
    let r = CompressionTest::new(small()).unwrap().run(&mut ()).unwrap();
    let k = r
        .initial_stiffness_n_per_mm
        .expect("the small pellet has a stiffness");
    let [a, b] = r.stiffness_secant().expect("and its secant");
    let slope = (b.1 - a.1) / (b.0 - a.0);
    assert!(
        (slope - k).abs() <= 1e-12 * k,
        "secant slope {slope} vs stiffness {k}"
    );
    for (x, f) in [a, b] {
        assert!(
            x < r.displacement_at_peak_mm,
            "secant row at {x} mm past the peak"
        );
        assert!(
            (0.2 * r.peak_load_n..=0.6 * r.peak_load_n).contains(&f),
            "secant row load {f} N outside 20-60 % of the peak {} N",
            r.peak_load_n
        );
    }
    let svg = load_svg(&r);
    let label = format!(
        "Y2 = {:.1} N at Y1 = {:.3} mm",
        r.peak_load_n, r.displacement_at_peak_mm
    );
    assert!(r.peak_reached, "the small pellet reaches its peak");
    assert!(svg.contains(&label), "the load figure lacks `{label}`");
    assert!(svg.contains(&format!("initial stiffness {k:.1} N/mm")));
    for s in [bonds_svg(&r), energy_svg(&r)] {
        assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
    }
}

#[test]
fn a_plate_started_clear_offsets_the_travel_by_the_gap() {
    let touching = CompressionTest::new(small()).unwrap().run(&mut ()).unwrap();
    let gap_mm = 0.3;
    let mut c = small();
    c.loading.initial_gap_mm = gap_mm;
    c.loading.max_travel_mm += gap_mm;
    let clear = CompressionTest::new(c).unwrap().run(&mut ()).unwrap();
    assert_eq!(clear.curve[0].displacement_mm, 0.0);
    assert_eq!(clear.curve[0].load_top_n, 0.0);
    assert_eq!(clear.curve.len(), touching.curve.len() + 1);
    for (a, b) in touching.curve.iter().zip(&clear.curve[1..]) {
        assert_eq!(a.load_top_n.to_bits(), b.load_top_n.to_bits());
        assert!((b.displacement_mm - gap_mm - a.displacement_mm).abs() < 1e-12);
    }
    assert_eq!(clear.state_hash, touching.state_hash);
    assert_eq!(clear.peak_load_n, touching.peak_load_n);
    assert!(
        (clear.displacement_at_peak_mm - gap_mm - touching.displacement_at_peak_mm).abs() < 1e-12
    );
    let mut bad = small();
    bad.loading.initial_gap_mm = 2.0;
    let e = CompressionTest::new(bad).unwrap_err().to_string();
    assert!(e.contains("initial_gap_mm"), "{e}");
}
