//! Issue 17: every table of a compression config accepts any subset of its
//! keys, and each nested material or coefficient table is laid over the
//! defaults of its own slot: `[bond]` with only `normal_stiffness_n_per_m3`
//! parses, and is not refused with "missing field
//! `shear_stiffness_n_per_m3`".

use fertibond::dem::{BondParams, CompressionConfig, InteractionCoefficients, Material};

fn parse(text: &str) -> Result<CompressionConfig, String> {
    toml::from_str::<CompressionConfig>(text).map_err(|e| e.to_string())
}

#[test]
fn a_bond_table_with_one_key_keeps_the_other_defaults() {
    let c = parse("[bond]\nnormal_stiffness_n_per_m3 = 3.0e10\n").unwrap();
    let d = BondParams::default();
    assert_eq!(c.bond.normal_stiffness_n_per_m3, 3.0e10);
    assert_eq!(c.bond.shear_stiffness_n_per_m3, d.shear_stiffness_n_per_m3);
    assert_eq!(
        c.bond.critical_normal_stress_pa,
        d.critical_normal_stress_pa
    );
    assert_eq!(c.bond.critical_shear_stress_pa, d.critical_shear_stress_pa);
    assert_eq!(c.bond.bond_radius_mm, d.bond_radius_mm);
    assert!(c.validate().is_ok());
}

#[test]
fn a_partial_material_table_is_laid_over_its_own_slot() {
    let c = parse(
        "[contact.plate]\nyoungs_modulus_pa = 2.0e11\n[contact.pellet]\npoisson_ratio = 0.25\n",
    )
    .unwrap();
    assert_eq!(c.contact.plate.youngs_modulus_pa, 2.0e11);
    assert_eq!(
        c.contact.plate.density_kg_per_m3,
        Material::STEEL.density_kg_per_m3
    );
    assert_eq!(c.contact.plate.poisson_ratio, Material::STEEL.poisson_ratio);
    assert_eq!(c.contact.pellet.poisson_ratio, 0.25);
    assert_eq!(
        c.contact.pellet.youngs_modulus_pa,
        Material::PELLET.youngs_modulus_pa
    );
}

#[test]
fn a_partial_coefficient_table_is_laid_over_its_own_slot() {
    let c = parse(
        "[contact]\npellet_plate = { friction = 0.5 }\npellet_pellet = { restitution = 0.3 }\n",
    )
    .unwrap();
    let ps = InteractionCoefficients::PELLET_STEEL;
    let pp = InteractionCoefficients::PELLET_PELLET;
    assert_eq!(c.contact.pellet_plate.friction, 0.5);
    assert_eq!(c.contact.pellet_plate.restitution, ps.restitution);
    assert_eq!(c.contact.pellet_plate.rolling_friction, ps.rolling_friction);
    assert_eq!(c.contact.pellet_pellet.restitution, 0.3);
    assert_eq!(c.contact.pellet_pellet.friction, pp.friction);
}

#[test]
fn unknown_keys_are_still_named_in_every_table() {
    for (text, key) in [
        ("[bond]\nnormal_stifness = 1\n", "normal_stifness"),
        ("[contact.plate]\nyoung = 1\n", "young"),
        ("[contact]\npellet_plate = { fricton = 0.5 }\n", "fricton"),
        ("[contact]\nplate_rigd = true\n", "plate_rigd"),
    ] {
        let e = parse(text).unwrap_err();
        assert!(e.contains(key), "{text}: {e}");
    }
}

#[test]
fn a_full_config_round_trips_through_its_json() {
    let mut c = CompressionConfig::default();
    c.contact.plate_rigid = true;
    c.contact.pellet_plate.friction = 0.45;
    c.bond.break_beyond_contact_radius = true;
    let json = serde_json::to_string(&c).unwrap();
    let back: CompressionConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(back, c);
}
