//! The pellet builder: bulk density, packing statistics, orientation,
//! determinism of the random packing.

use fertibond::dem::{Orientation, Packing, PelletConfig};

#[test]
fn bulk_density_sets_the_pellet_mass() {
    let cfg = PelletConfig::default();
    let p = cfg.build().unwrap();
    let s = p.stats;
    let v_env = std::f64::consts::PI * 6e-3 * 6e-3 / 4.0 * 10e-3;
    let bulk = s.mass_kg / v_env;
    eprintln!(
        "default pellet: {} spheres, {} bonds, coordination {:.3}, solid fraction {:.4}, particle density {:.1} kg/m^3",
        s.spheres, s.bonds, s.coordination_number, s.packing_fraction, s.particle_density_kg_per_m3
    );
    assert!(
        (bulk - 1000.32).abs() < 1e-9 * 1000.32,
        "bulk density {bulk}"
    );
    assert!((s.particle_density_kg_per_m3 * s.packing_fraction - 1000.32).abs() < 1e-9 * 1000.32);
    assert!((s.coordination_number - 2.0 * s.bonds as f64 / s.spheres as f64).abs() < 1e-12);
    // no sphere pokes out of the 6 x 10 mm envelope
    for (x, r) in p.particles.pos.iter().zip(&p.particles.radius) {
        assert!(x[0] - r >= -1e-12 && x[0] + r <= 10e-3 + 1e-12);
        assert!((x[1] * x[1] + x[2] * x[2]).sqrt() + r <= 3e-3 + 1e-12);
    }
    // overlaps are below the packing tolerance
    let n = p.particles.len();
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (p.particles.pos[i], p.particles.pos[j]);
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            assert!(
                d > 2.0 * 0.5e-3 * (1.0 - 1e-4) - 1e-12,
                "spheres {i}, {j} overlap: {d}"
            );
        }
    }
}

#[test]
fn random_packing_is_seeded_and_deterministic() {
    let a = PelletConfig::default().build().unwrap();
    let b = PelletConfig::default().build().unwrap();
    assert_eq!(a.particles.pos, b.particles.pos);
    assert_eq!(a.bonds, b.bonds);
    let c = PelletConfig {
        seed: 2,
        ..PelletConfig::default()
    }
    .build()
    .unwrap();
    assert_ne!(a.particles.pos, c.particles.pos);
}

#[test]
fn axial_orientation_turns_the_axis_onto_z() {
    let side = PelletConfig {
        packing: Packing::Fcc,
        ..PelletConfig::default()
    }
    .build()
    .unwrap();
    let axial = PelletConfig {
        packing: Packing::Fcc,
        orientation: Orientation::Axial,
        ..PelletConfig::default()
    }
    .build()
    .unwrap();
    assert_eq!(side.stats.spheres, axial.stats.spheres);
    assert!((side.stats.extent_m[0] - axial.stats.extent_m[2]).abs() < 1e-12);
    assert!(
        axial.stats.extent_m[2] > 9e-3,
        "the axis (about 9.5 mm) must be vertical"
    );
}
