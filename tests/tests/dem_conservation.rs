//! Conservation laws: momentum to round-off, energy of an undamped bonded
//! cluster over 1e5 steps without drift.

use fertibond::dem::material::{effective_shear, effective_youngs};
use fertibond::dem::{
    Bond, BondLaw, BondParams, EngineParams, HertzMindlin, InteractionCoefficients, Material,
    Packing, PelletConfig, System, TangentialDamping,
};

/// Allowed energy excursion of the undamped cluster (the issue: 0.1 %).
const ENERGY_TOL: f64 = 1e-3;
/// Allowed drift between the first and last tenth of the run.
const DRIFT_TOL: f64 = 1e-4;
/// Momentum conserved to this multiple of the momentum scale (round-off).
const MOMENTUM_TOL: f64 = 1e-12;

fn cluster(hertz: bool, restitution: f64, seed: u64, speed: f64, dt: f64) -> System {
    let cfg = PelletConfig {
        diameter_mm: 3.0,
        length_mm: 3.0,
        sphere_radius_mm: 0.5,
        packing: Packing::Fcc,
        density_is_bulk: false,
        density_kg_per_m3: 1000.0,
        ..PelletConfig::default()
    };
    let pellet = cfg.build().unwrap();
    let mut p = pellet.particles;
    // a small deterministic generator (splitmix64) for the initial kick
    let mut state = seed;
    let mut uniform = move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for k in 0..p.len() {
        for a in 0..3 {
            p.vel[k][a] = speed * uniform();
            p.omega[k][a] = speed / 0.5e-3 * uniform();
        }
    }
    let bonds: Vec<Bond> = pellet
        .bonds
        .iter()
        .map(|&(i, j)| {
            let (a, b) = (p.pos[i as usize], p.pos[j as usize]);
            let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            Bond::new(i, j, [d[0] / l, d[1] / l, d[2] / l])
        })
        .collect();
    let m = Material::PELLET;
    let c = InteractionCoefficients {
        restitution,
        friction: 0.5,
        rolling_friction: 0.0,
    };
    let law = HertzMindlin::new(
        effective_youngs(&m, Some(&m)),
        effective_shear(&m, Some(&m)),
        &c,
        TangentialDamping::Edem,
    );
    let params = EngineParams {
        dt,
        pair_law: law,
        hertz_between_bonded: hertz,
        skin: 1e-4,
        max_speed: 100.0,
        parallel: false,
    };
    System::new(
        p,
        bonds,
        BondLaw::new(&BondParams::default()),
        vec![],
        params,
    )
    .unwrap()
}

#[test]
fn momentum_is_conserved_to_round_off() {
    // bonds, Hertz between bonded spheres, damping and friction all on
    let mut s = cluster(true, 0.3, 7, 0.05, 2e-7);
    let scale: f64 = (0..s.particles.len())
        .map(|k| s.particles.mass[k] * s.particles.vel[k].iter().map(|v| v * v).sum::<f64>().sqrt())
        .sum();
    let p0 = s.particles.momentum();
    let l0 = s.particles.angular_momentum();
    s.run(5000).unwrap();
    let p1 = s.particles.momentum();
    let l1 = s.particles.angular_momentum();
    for a in 0..3 {
        assert!(
            (p1[a] - p0[a]).abs() < MOMENTUM_TOL * scale,
            "momentum {a}: {} -> {}",
            p0[a],
            p1[a]
        );
        assert!(
            (l1[a] - l0[a]).abs() < 1e-9 * scale * 3e-3,
            "angular momentum {a}: {} -> {}",
            l0[a],
            l1[a]
        );
    }
}

#[test]
fn undamped_bonded_cluster_conserves_energy_without_drift() {
    // dt = 1e-7 s is 1.7 % of this cluster's critical time (5.75 us); the
    // Verlet energy oscillation scales as dt^2 (2e-7 s gave 1.0e-3).
    let mut s = cluster(false, 1.0, 11, 0.02, 1e-7);
    let total = |s: &System| {
        let e = s.energy();
        e.kinetic_j + e.bond_elastic_j + e.contact_elastic_j
    };
    let e0 = total(&s);
    let n = 100_000;
    let mut series = Vec::with_capacity(n / 10);
    let mut worst: f64 = 0.0;
    for k in 0..n {
        s.step().unwrap();
        if k % 10 == 0 {
            let e = total(&s);
            worst = worst.max(((e - e0) / e0).abs());
            series.push(e);
        }
    }
    let tenth = series.len() / 10;
    let first: f64 = series[..tenth].iter().sum::<f64>() / tenth as f64;
    let last: f64 = series[series.len() - tenth..].iter().sum::<f64>() / tenth as f64;
    let drift = (last - first) / e0;
    eprintln!(
        "{} spheres, {} bonds: worst energy excursion {worst:e}, drift {drift:e}",
        s.particles.len(),
        s.bonds.len()
    );
    assert_eq!(
        s.intact_bonds(),
        s.bonds.len(),
        "a bond broke: the test needs a smaller kick"
    );
    assert!(worst < ENERGY_TOL, "energy excursion {worst}");
    assert!(drift.abs() < DRIFT_TOL, "secular drift {drift}");
}
