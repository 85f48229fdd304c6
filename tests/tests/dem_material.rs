//! The default contact coefficients are the midpoints of the intersection
//! of the Table 2 ranges over the five moisture rows.

use fertibond::dem::{InteractionCoefficients, Material};

#[test]
fn table2_defaults_are_the_common_range_midpoints() {
    let path = fertibond_validation::data_file("measured/table2_contact_ranges.csv");
    let mut rdr = csv::Reader::from_path(&path).unwrap();
    let headers = rdr.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let common_mid = |prefix: &str| -> f64 {
        let lo = rows
            .iter()
            .map(|r| r[col(&format!("{prefix}_min"))].parse::<f64>().unwrap())
            .fold(f64::NEG_INFINITY, f64::max);
        let hi = rows
            .iter()
            .map(|r| r[col(&format!("{prefix}_max"))].parse::<f64>().unwrap())
            .fold(f64::INFINITY, f64::min);
        assert!(lo <= hi, "{prefix}: the ranges have no common part");
        0.5 * (lo + hi)
    };
    let pp = InteractionCoefficients::PELLET_PELLET;
    let ps = InteractionCoefficients::PELLET_STEEL;
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert!(close(pp.restitution, common_mid("ff_restitution")));
    assert!(close(pp.friction, common_mid("ff_static_friction")));
    assert!(close(
        pp.rolling_friction,
        common_mid("ff_rolling_friction")
    ));
    assert!(close(ps.restitution, common_mid("fs_restitution")));
    assert!(close(ps.friction, common_mid("fs_static_friction")));
    assert!(close(
        ps.rolling_friction,
        common_mid("fs_rolling_friction")
    ));
}

#[test]
fn table1_and_steel_values() {
    let p = Material::PELLET;
    assert_eq!(p.youngs_modulus_pa, 2.6e8);
    assert_eq!(p.poisson_ratio, 0.30);
    assert_eq!(p.density_kg_per_m3, 1000.32);
    let s = Material::STEEL;
    assert!((s.shear_modulus_pa() - 79e9).abs() < 1.0);
    assert_eq!(s.density_kg_per_m3, 7850.0);
}
