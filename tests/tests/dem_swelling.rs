//! Swelling after bond formation (`dem::swelling`): the analytic two-sphere
//! equilibrium, determinism across thread counts, no-op at zero strain,
//! and bad input.

use fertibond::dem::material::effective_youngs;
use fertibond::dem::{BondLaw, CompressionConfig, CompressionTest, Particles, Pellet, PelletStats};

/// Relative tolerance on the settled bond tension against the analytic
/// equilibrium (the rest of the stage leaves a damped oscillation; measured
/// 2e-14).
const TENSION_TOL: f64 = 1e-6;

fn two_bonded_spheres(r: f64) -> Pellet {
    let mut p = Particles::default();
    p.push([0.0, 0.0, 0.0], r, 1000.0).unwrap();
    p.push([2.0 * r, 0.0, 0.0], r, 1000.0).unwrap();
    let mass = p.mass.iter().sum();
    Pellet {
        particles: p,
        bonds: vec![(0, 1)],
        stats: PelletStats {
            spheres: 2,
            bonds: 1,
            coordination_number: 1.0,
            packing_fraction: 0.0,
            particle_density_kg_per_m3: 1000.0,
            mass_kg: mass,
            extent_m: [4.0 * r, 2.0 * r, 2.0 * r],
        },
    }
}

/// Two touching bonded spheres of radius `R` swell by `eps`: their overlap
/// would grow by `2 eps R`; the bond stretches by `u` until its tension
/// `S_n A u` equals the Hertz repulsion `4/3 E* sqrt(R*) (2 eps R - u)^1.5`
/// with `R* = (1 + eps) R / 2`.
#[test]
fn two_bonded_spheres_settle_where_bond_tension_balances_hertz() {
    let r: f64 = 0.5e-3;
    let eps: f64 = 0.05;
    let mut c = CompressionConfig::default();
    c.loading.max_travel_mm = 1e-3;
    let law = BondLaw::new(&c.bond);
    let e_star = effective_youngs(&c.contact.pellet, Some(&c.contact.pellet));
    let r_star = 0.5 * (1.0 + eps) * r;
    let grow = 2.0 * eps * r;
    let hertz = |d: f64| 4.0 / 3.0 * e_star * r_star.sqrt() * d.max(0.0).powf(1.5);
    // bisection for u in (0, grow)
    let (mut lo, mut hi) = (0.0, grow);
    for _ in 0..200 {
        let u = 0.5 * (lo + hi);
        if law.k_n * u > hertz(grow - u) {
            hi = u;
        } else {
            lo = u;
        }
    }
    let expect = law.k_n * 0.5 * (lo + hi);
    let res = CompressionTest::with_pellet(c, two_bonded_spheres(r))
        .unwrap()
        .with_swelling(eps)
        .unwrap()
        .run(&mut ())
        .unwrap();
    let sw = res.swelling.expect("a swelling report");
    let rel = sw.mean_bond_tension_n / expect - 1.0;
    eprintln!(
        "tension {} N, analytic {expect} N ({rel:+.2e}); height growth {}",
        sw.mean_bond_tension_n, sw.height_growth
    );
    assert!(rel.abs() < TENSION_TOL, "tension off by {rel:+.3e}");
    assert_eq!(sw.bonds_broken, 0);
    assert_eq!(sw.steps, 4000 + 2000);
    // the pair lies along x: its height is two swollen radii
    assert!(
        (sw.height_growth - eps).abs() < 1e-9,
        "{}",
        sw.height_growth
    );
}

fn small(threads: usize) -> CompressionConfig {
    let mut c = CompressionConfig::default();
    c.pellet.diameter_mm = 4.0;
    c.pellet.length_mm = 4.0;
    c.pellet.packing_fraction = 0.45;
    c.loading.max_travel_mm = 0.2;
    c.threads = threads;
    c
}

#[test]
fn a_swollen_pellet_is_prestressed_and_bitwise_identical_on_two_threads() {
    let run = |threads, eps| {
        CompressionTest::new(small(threads))
            .unwrap()
            .with_swelling(eps)
            .unwrap()
            .run(&mut ())
            .unwrap()
    };
    let one = run(1, 0.05);
    let two = run(2, 0.05);
    assert_eq!(one.state_hash, two.state_hash, "1 and 2 threads differ");
    assert_eq!(one.peak_load_n.to_bits(), two.peak_load_n.to_bits());
    let sw = one.swelling.unwrap();
    eprintln!("{sw:?}");
    // bonds in tension, contacts in compression; the pellet grows, by less
    // than its spheres (the bonds hold it), and has come to rest
    assert!(sw.mean_bond_tension_n > 0.0, "{sw:?}");
    assert!(sw.height_growth > 0.0 && sw.height_growth < 0.05, "{sw:?}");
    assert!(sw.contact_ratio_swollen > sw.contact_ratio_dry, "{sw:?}");
    assert!(sw.kinetic_left_j < 1e-3 * one.energy.bond_elastic_j.max(1e-12) + 1e-8);
    // zero strain is the plain run, bit for bit
    let plain = CompressionTest::new(small(1))
        .unwrap()
        .run(&mut ())
        .unwrap();
    let zero = run(1, 0.0);
    assert_eq!(plain.state_hash, zero.state_hash);
    assert!(zero.swelling.is_none());
}

#[test]
fn a_bad_swelling_strain_is_refused_with_its_value() {
    for bad in [-0.1, 0.6, f64::NAN] {
        let Err(e) = CompressionTest::new(small(1)).unwrap().with_swelling(bad) else {
            panic!("strain {bad} accepted");
        };
        let e = e.to_string();
        assert!(e.contains("swelling strain"), "{e}");
    }
}
