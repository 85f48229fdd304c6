//! The EDEM sheet (`fertibond export --format edem`): every knot's bonding
//! parameters in EDEM's field names and units, Table 1's material data and
//! the calibration's contact coefficients, with Table 2's ranges where the
//! moisture is one of its rows.

use std::collections::HashMap;

use fertibond::export::edem;
use fertibond::measured::MaterialFile;
use fertibond_predictor::builtin;

fn rows(text: &str) -> Vec<HashMap<String, String>> {
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let head: Vec<String> = r
        .headers()
        .expect("header")
        .iter()
        .map(String::from)
        .collect();
    r.records()
        .map(|rec| {
            let rec = rec.expect("row");
            head.iter()
                .cloned()
                .zip(rec.iter().map(String::from))
                .collect()
        })
        .collect()
}

fn num(r: &HashMap<String, String>, k: &str) -> f64 {
    r[k].parse().unwrap_or_else(|_| panic!("{k} = {:?}", r[k]))
}

#[test]
fn the_paper_sheet_lists_every_knot_in_edem_names_and_units() {
    let set = builtin::paper();
    let data = fertibond_validation::data_dir();
    let material = MaterialFile::from_data_dir(&data).expect("Tables 1 and 2");
    let contact = material
        .choice(&data.join("measured/table2_contact_ranges.csv"))
        .expect("common ranges");
    let text = edem::sheet(&set, &material, &contact, Some(0.5)).expect("sheet");
    assert!(text.starts_with(edem::HEADER));
    let rows = rows(&text);
    // per knot: 6 bonding (with the disk scale), 6 material, 6 interaction rows
    assert_eq!(rows.len(), set.table.len() * 18);
    let find = |m: f64, section: &str, element: &str, field: &str| {
        let hits: Vec<_> = rows
            .iter()
            .filter(|r| {
                (num(r, "moisture_content_pct") - m).abs() < 1e-9
                    && r["section"] == section
                    && r["element"] == element
                    && r["field"] == field
            })
            .collect();
        assert_eq!(hits.len(), 1, "{m} {section} {element} {field}");
        hits[0].clone()
    };
    for k in &set.table {
        let m = k.moisture_pct;
        let bond = [
            ("Normal Stiffness per unit Area", k.params[0], "N/m^3"),
            ("Shear Stiffness per unit Area", k.params[1], "N/m^3"),
            ("Critical Normal Stress", set.fixed_c_pa, "Pa"),
            ("Critical Shear Stress", k.params[2], "Pa"),
            ("Bonded Disk Radius", k.params[3], "mm"),
            ("Bonded Disk Scale", k.params[3] / 0.5, "-"),
        ];
        for (field, v, unit) in bond {
            let r = find(m, "Bonding", "pellet-pellet", field);
            assert_eq!(num(&r, "value"), v, "{field} at {m}");
            assert_eq!(r["unit"], unit);
        }
        let p = &material.pellet;
        assert_eq!(
            num(&find(m, "Material", "pellet", "Poisson's Ratio"), "value"),
            p.poisson_ratio
        );
        assert_eq!(
            num(&find(m, "Material", "pellet", "Solids Density"), "value"),
            p.density_kg_per_m3
        );
        let g = num(&find(m, "Material", "pellet", "Shear Modulus"), "value");
        assert!(
            (g - 1.0e8).abs() < 1.0,
            "G = E / (2 (1 + nu)) = 1e8 Pa, got {g}"
        );
        assert_eq!(
            num(&find(m, "Material", "steel", "Shear Modulus"), "value"),
            7.9e10
        );
        let pp = find(
            m,
            "Interaction",
            "pellet-pellet",
            "Coefficient of Restitution",
        );
        assert_eq!(num(&pp, "value"), contact.pellet_pellet.restitution);
        let ps = find(
            m,
            "Interaction",
            "pellet-steel",
            "Coefficient of Static Friction",
        );
        assert_eq!(num(&ps, "value"), contact.pellet_plate.friction);
        let pr = find(
            m,
            "Interaction",
            "pellet-steel",
            "Coefficient of Rolling Friction",
        );
        assert_eq!(num(&pr, "value"), contact.pellet_plate.rolling_friction);
        // Table 2's own range where it has this moisture, inside which the value lies
        match material
            .contact
            .iter()
            .find(|c| (c.moisture_content_pct - m).abs() <= 0.05)
        {
            Some(c) => {
                assert_eq!(
                    [num(&pp, "table2_min"), num(&pp, "table2_max")],
                    c.ff_restitution
                );
                assert!(
                    c.ff_restitution[0] <= num(&pp, "value")
                        && num(&pp, "value") <= c.ff_restitution[1]
                );
            }
            None => assert!(pp["table2_min"].is_empty()),
        }
    }
    // Table 9's moistures are all there (7.4 % is a Table-2 row too)
    let m74 = find(
        7.4,
        "Interaction",
        "pellet-pellet",
        "Coefficient of Static Friction",
    );
    assert_eq!(
        [num(&m74, "table2_min"), num(&m74, "table2_max")],
        [0.66, 0.92]
    );
}

#[test]
fn a_set_without_knots_or_a_bad_radius_is_refused() {
    let data = fertibond_validation::data_dir();
    let material = MaterialFile::from_data_dir(&data).expect("tables");
    let contact = material
        .choice(&data.join("measured/table2_contact_ranges.csv"))
        .expect("ranges");
    let mut set = builtin::paper();
    assert!(edem::sheet(&set, &material, &contact, Some(0.0)).is_err());
    set.table.clear();
    assert!(edem::sheet(&set, &material, &contact, None).is_err());
}
