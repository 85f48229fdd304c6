use super::super::bond::BondParams;
use super::super::integrator::HEALTH_INTERVAL;
use super::super::pellet::PelletConfig;
use super::*;

#[test]
fn unknown_config_keys_and_bad_values_are_named() {
    let bad = "[pellet]\nsphere_radius_mm = 0.5\nradius_typo = 3\n";
    let e = toml::from_str::<CompressionConfig>(bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("radius_typo"), "{e}");
    let wrong_type = "[loading]\nplate_speed_mm_per_s = \"fast\"\n";
    let e = toml::from_str::<CompressionConfig>(wrong_type)
        .unwrap_err()
        .to_string();
    assert!(e.contains("plate_speed_mm_per_s"), "{e}");
    let ok = "[bond]\nnormal_stiffness_n_per_m3 = 3.0e10\nshear_stiffness_n_per_m3 = 2.0e10\ncritical_normal_stress_pa = 2e7\ncritical_shear_stress_pa = 3e6\nbond_radius_mm = 0.3\n";
    let c: CompressionConfig = toml::from_str(ok).unwrap();
    assert_eq!(c.bond.normal_stiffness_n_per_m3, 3.0e10);
    assert_eq!(c.pellet, PelletConfig::default());
}

/// A run that diverges keeps, with `with_partial_curve`, every row
/// recorded before the stretch in which the failing check fell.
#[test]
fn a_diverging_run_keeps_its_curve_up_to_the_failing_stretch() {
    let mut c = CompressionConfig::default();
    c.pellet.diameter_mm = 3.0;
    c.pellet.length_mm = 3.0;
    c.pellet.packing_fraction = 0.45;
    let mut t = CompressionTest::new(c).unwrap();
    // one row per step
    let dt = t.dt();
    t.config.loading.output_every_mm = dt * t.config.loading.plate_speed_mm_per_s;
    let k = t.system.particles.len() - 1;
    // three times the largest speed the checks allow: the first fails
    t.system.particles.vel[k] = [300.0, 0.0, 0.0];
    let dir = std::env::temp_dir().join(format!("fertibond-partial-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("curve.partial.csv");
    let e = t.with_partial_curve(&path).run(&mut ()).unwrap_err();
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let check = HEALTH_INTERVAL;
    assert!(e.to_string().contains(&format!("step {check}")), "{e}");
    // the initial row and the steps before the failing check's stretch
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), HEALTH_INTERVAL as usize, "{text}");
    let last_t: f64 = rows[rows.len() - 1]
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (last_t / dt - (check - 1) as f64).abs() < 1e-6,
        "last row at {last_t} s"
    );
}

#[test]
fn the_documented_config_example_parses() {
    let doc = include_str!("../compression.rs");
    let start = doc.find("//! ```toml").unwrap();
    let end = start + doc[start..].find("//! ```\n").unwrap();
    let toml_text: String = doc[start..end]
        .lines()
        .skip(1)
        .map(|l| l.trim_start_matches("//!").trim_start_matches(' '))
        .collect::<Vec<_>>()
        .join("\n");
    let c: CompressionConfig = toml::from_str(&toml_text).unwrap();
    assert_eq!(c.bond, BondParams::default());
    assert!(c.validate().is_ok());
}
