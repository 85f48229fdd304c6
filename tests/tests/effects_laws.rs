//! The effect library's laws: the cohesion hook's force law, the moisture
//! law, and the mapping of each effect onto the DEM inputs.

use fertibond::dem::{CompressionConfig, HertzMindlin, InteractionCoefficients, TangentialDamping};
use fertibond::effects::{apply_to_config, EffectKind, MoistureLaw};

/// Round-off tolerance (relative).
const EPS: f64 = 1e-12;

#[test]
fn cohesion_subtracts_k_pi_rstar_delta_from_the_hertz_force() {
    let mut law = HertzMindlin::new(
        1.4e8,
        5.4e7,
        &InteractionCoefficients::PELLET_PELLET,
        TangentialDamping::Edem,
    );
    let (delta, r_star, m_star) = (5e-6, 2.5e-4, 1e-6);
    let n = [0.0, 0.0, 1.0];
    let mut xi = [0.0; 3];
    let f0 = law.evaluate(delta, n, r_star, m_star, [0.0; 3], &mut xi, 1e-7);
    law.cohesion_j_per_m3 = 1e7;
    let mut xi = [0.0; 3];
    let f1 = law.evaluate(delta, n, r_star, m_star, [0.0; 3], &mut xi, 1e-7);
    let want = 1e7 * std::f64::consts::PI * r_star * delta;
    let got = f0.force_on_j[2] - f1.force_on_j[2];
    assert!((got / want - 1.0).abs() < 1e-9, "{got} vs {want}");
}

#[test]
fn moisture_law_threshold_and_cap() {
    let l = MoistureLaw {
        threshold_pct: 13.9,
        rate_per_pct: 0.2,
    };
    assert_eq!(l.magnitude(12.0), 0.0);
    assert!((l.magnitude(15.9) - 0.4).abs() < EPS);
    assert_eq!(l.magnitude(25.0), 1.0);
    assert!(MoistureLaw {
        threshold_pct: f64::NAN,
        rate_per_pct: 0.1
    }
    .validate()
    .is_err());
}

#[test]
fn each_effect_touches_only_its_inputs() {
    let base = CompressionConfig::default();
    for k in EffectKind::ALL {
        let mut c = base.clone();
        apply_to_config(k, 1.0, &mut c).unwrap();
        let bond_stiff = c.bond.normal_stiffness_n_per_m3 != base.bond.normal_stiffness_n_per_m3;
        let bond_strength = c.bond.critical_normal_stress_pa != base.bond.critical_normal_stress_pa;
        let geometry = c.pellet != base.pellet;
        let damping = c.bond.damping_ratio != base.bond.damping_ratio;
        let expect = match k {
            EffectKind::BondSoftening => (true, false, false, false),
            EffectKind::BondWeakening => (false, true, false, false),
            EffectKind::Rate => (false, false, false, true),
            // act on the prepared test (bond removal, contact law, swelling
            // after bond formation)
            EffectKind::Cohesion | EffectKind::PreDamage | EffectKind::Swelling => {
                (false, false, false, false)
            }
        };
        assert_eq!(
            (bond_stiff, bond_strength, geometry, damping),
            expect,
            "{k}"
        );
    }
}
