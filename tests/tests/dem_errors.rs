//! Bad input is refused with an error that names the key and the limit.

use fertibond::dem::{CompressionConfig, CompressionTest, DemError, Packing};

fn err_of(cfg: CompressionConfig) -> String {
    match CompressionTest::new(cfg) {
        Ok(_) => panic!("accepted a bad config"),
        Err(e) => e.to_string(),
    }
}

fn expect(cfg: CompressionConfig, key: &str, limit: &str) {
    let msg = err_of(cfg);
    assert!(
        msg.contains(key) && msg.contains(limit),
        "message `{msg}` lacks `{key}` / `{limit}`"
    );
}

#[test]
fn negative_or_zero_radius_and_stiffness() {
    let mut c = CompressionConfig::default();
    c.pellet.sphere_radius_mm = -0.5;
    expect(c, "pellet.sphere_radius_mm", "> 0");
    let mut c = CompressionConfig::default();
    c.bond.normal_stiffness_n_per_m3 = 0.0;
    expect(c, "bond.normal_stiffness_n_per_m3", "> 0");
    let mut c = CompressionConfig::default();
    c.bond.shear_stiffness_n_per_m3 = -1.0;
    expect(c, "bond.shear_stiffness_n_per_m3", "> 0");
    let mut c = CompressionConfig::default();
    c.bond.critical_shear_stress_pa = f64::NAN;
    expect(c, "bond.critical_shear_stress_pa", "finite");
}

#[test]
fn bond_radius_larger_than_sphere_radius() {
    let mut c = CompressionConfig::default();
    c.pellet.sphere_radius_mm = 0.3;
    c.bond.bond_radius_mm = 0.36;
    expect(c, "bond.bond_radius_mm", "sphere radius 0.3");
}

#[test]
fn restitution_outside_unit_interval() {
    for e in [0.0, -0.1, 1.2] {
        let mut c = CompressionConfig::default();
        c.contact.pellet_pellet.restitution = e;
        expect(c, "contact.pellet_pellet.restitution", "(0, 1]");
    }
}

#[test]
fn pellet_too_small_for_one_sphere() {
    let mut c = CompressionConfig::default();
    c.pellet.diameter_mm = 0.8;
    expect(c, "pellet.sphere_radius_mm", "cannot hold one sphere");
}

#[test]
fn zero_plate_speed() {
    let mut c = CompressionConfig::default();
    c.loading.plate_speed_mm_per_s = 0.0;
    expect(c, "loading.plate_speed_mm_per_s", "> 0");
}

#[test]
fn too_large_time_step_is_refused() {
    let mut c = CompressionConfig::default();
    c.time.timestep_s = Some(1e-5);
    match CompressionTest::new(c) {
        Err(DemError::TimestepTooLarge { dt_s, max_s, .. }) => assert!(dt_s > max_s),
        other => panic!("expected TimestepTooLarge, got {other:?}"),
    }
    let mut c = CompressionConfig::default();
    c.time.timestep_fraction = 0.5;
    expect(c, "time.timestep_fraction", "(0, 0.3]");
}

#[test]
fn missing_lammps_file_names_the_path() {
    let mut c = CompressionConfig::default();
    c.pellet.packing = Packing::Lammps("/nonexistent/init.data".into());
    let msg = err_of(c);
    assert!(msg.contains("/nonexistent/init.data"), "{msg}");
}

mod divergence {
    use fertibond::dem::material::{effective_shear, effective_youngs};
    use fertibond::dem::{
        Bond, BondLaw, BondParams, DemError, EngineParams, HertzMindlin, InteractionCoefficients,
        Material, Particles, System, TangentialDamping, Wall,
    };

    fn params(dt: f64) -> EngineParams {
        let m = Material::PELLET;
        EngineParams {
            dt,
            pair_law: HertzMindlin::new(
                effective_youngs(&m, Some(&m)),
                effective_shear(&m, Some(&m)),
                &InteractionCoefficients::PELLET_PELLET,
                TangentialDamping::Edem,
            ),
            hertz_between_bonded: false,
            skin: 1e-4,
            max_speed: 100.0,
            parallel: false,
        }
    }

    #[test]
    fn an_unstable_step_stops_with_step_and_cause() {
        // a bonded chain stepped at ten times its critical time
        let r = 0.5e-3;
        let mut p = Particles::default();
        for k in 0..4 {
            p.push([2.0 * r * k as f64, 0.0, 0.0], r, 1000.0).unwrap();
        }
        p.vel[1] = [0.0, 0.01, 0.0];
        let bonds = (0..3)
            .map(|k| Bond::new(k, k + 1, [1.0, 0.0, 0.0]))
            .collect();
        let mut s = System::new(
            p,
            bonds,
            BondLaw::new(&BondParams::default()),
            vec![],
            params(6e-5),
        )
        .unwrap();
        match s.run(100_000) {
            Err(DemError::Diverged { step, cause, .. }) => {
                assert!(step > 0);
                assert!(
                    cause.contains("runaway") || cause.contains("non-finite"),
                    "{cause}"
                );
            }
            other => panic!("expected divergence, got {other:?}"),
        }
    }

    #[test]
    fn a_sphere_through_a_wall_is_reported_lost() {
        let r = 0.5e-3;
        let m = Material::PELLET;
        let law = HertzMindlin::new(
            effective_youngs(&m, Some(&Material::STEEL)),
            effective_shear(&m, Some(&Material::STEEL)),
            &InteractionCoefficients::PELLET_STEEL,
            TangentialDamping::Edem,
        );
        let mut p = Particles::default();
        // one step carries the centre from 0.6 mm above the plate to 0.2 mm below
        p.push([0.0, 0.0, 1.2 * r], r, 1000.0).unwrap();
        p.vel[0] = [0.0, 0.0, -80.0];
        let wall = Wall::new([0.0; 3], [0.0, 0.0, 1.0], [0.0; 3], law);
        let mut s = System::new(
            p,
            vec![],
            BondLaw::new(&BondParams::default()),
            vec![wall],
            params(1e-5),
        )
        .unwrap();
        s.step().unwrap();
        match s.check_health() {
            Err(DemError::Diverged { cause, .. }) => assert!(cause.contains("wall 0"), "{cause}"),
            other => panic!("expected a lost sphere, got {other:?}"),
        }
    }
}
