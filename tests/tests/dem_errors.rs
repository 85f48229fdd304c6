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
