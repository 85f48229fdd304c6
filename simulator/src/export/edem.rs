//! The EDEM sheet: a coefficient set's bonding parameters per moisture and
//! the contact coefficients of Table 2, in the field names and units of
//! EDEM's dialogs, as CSV to type in or import.
//!
//! One row per value, long format, per moisture of the set's knot table
//! (the paper set: Table 9; a regenerated set: the parameters solved at each
//! measured moisture):
//!
//! ```text
//! moisture_content_pct,section,element,field,value,unit,table2_min,table2_max,source
//! ```
//!
//! | section | element | fields (unit) | value |
//! | --- | --- | --- | --- |
//! | `Bonding` | `pellet-pellet` | Normal Stiffness per unit Area (N/m^3), Shear Stiffness per unit Area (N/m^3), Critical Normal Stress (Pa), Critical Shear Stress (Pa), Bonded Disk Radius (mm); Bonded Disk Scale (-) when a sphere radius is given | A, B, C, D, E of the knot; E / sphere radius (Bonding V2) |
//! | `Material` | `pellet`, `steel` | Poisson's Ratio (-), Solids Density (kg/m^3), Shear Modulus (Pa) | Table 1 (`G = E / (2 (1 + ν))`); the set's steel and 7850 kg/m^3 |
//! | `Interaction` | `pellet-pellet`, `pellet-steel` | Coefficient of Restitution, Coefficient of Static Friction, Coefficient of Rolling Friction (-) | the values the calibration simulated with: the midpoints of the intersection of Table 2's ranges over the moistures (paper 2.3.3) |
//!
//! `table2_min` and `table2_max` give Table 2's own range for an interaction
//! coefficient at that moisture when Table 2 has a row there (within
//! 0.05 %), empty otherwise. The pellet's Solids Density is Table 1's bulk
//! density, as the paper gives it to EDEM; with a bonded-sphere pellet of
//! solid fraction φ, EDEM's solid spheres need that density divided by φ
//! for the same pellet mass (the `source` column says so).

use std::fmt::Write as _;

use fertibond_predictor::CoefficientSet;

use super::ExportError;
use crate::dem::material::{InteractionCoefficients, Material};
use crate::measured::{ContactChoice, ContactRanges, MaterialFile};

/// The sheet's header line.
pub const HEADER: &str =
    "moisture_content_pct,section,element,field,value,unit,table2_min,table2_max,source";

/// A CSV field, quoted when it holds a comma or a quote.
fn field(s: &str) -> String {
    if s.contains([',', '"']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The EDEM sheet of `set` with the pellet and contact data of `material`
/// (`contact`: the coefficients the calibration used, [`MaterialFile::choice`]);
/// `sphere_radius_mm` adds Bonding V2's Bonded Disk Scale.
pub fn sheet(
    set: &CoefficientSet,
    material: &MaterialFile,
    contact: &ContactChoice,
    sphere_radius_mm: Option<f64>,
) -> Result<String, ExportError> {
    check(set, sphere_radius_mm)?;
    let mut sheet = Sheet {
        out: String::from(HEADER),
    };
    sheet.out.push('\n');
    for k in &set.table {
        let m = k.moisture_pct;
        sheet.bonding(set, m, k.params, sphere_radius_mm);
        sheet.material(set, material, m);
        sheet.interaction(material, contact, m);
    }
    Ok(sheet.out)
}

/// Refuses a set without knots and a sphere radius that is not positive.
fn check(set: &CoefficientSet, sphere_radius_mm: Option<f64>) -> Result<(), ExportError> {
    if set.table.is_empty() {
        return Err(ExportError::Csv {
            path: "coefficient set".into(),
            line: 0,
            message: format!(
                "set {:?} has no parameters per moisture (its knot table is empty)",
                set.name.as_str()
            ),
        });
    }
    if let Some(r) = sphere_radius_mm {
        if !(r.is_finite() && r > 0.0) {
            return Err(ExportError::Csv {
                path: "--sphere-radius-mm".into(),
                line: 0,
                message: format!("sphere radius {r} mm must be positive"),
            });
        }
    }
    Ok(())
}

/// The sheet as it is written, row by row.
struct Sheet {
    out: String,
}

impl Sheet {
    /// One row: at moisture `m`, `value` (in `unit`) of field `name` of
    /// `element` in `section`, Table 2's range if any, and its source.
    #[allow(clippy::too_many_arguments)]
    fn row(
        &mut self,
        m: f64,
        section: &str,
        element: &str,
        name: &str,
        value: f64,
        unit: &str,
        range: Option<[f64; 2]>,
        source: &str,
    ) {
        let (lo, hi) = range.map_or((String::new(), String::new()), |[a, b]| {
            (format!("{a}"), format!("{b}"))
        });
        let _ = writeln!(
            self.out,
            "{m},{section},{element},{},{value:e},{unit},{lo},{hi},{}",
            field(name),
            field(source)
        );
    }

    /// The Bonding rows of the knot at moisture `m` with A, B, D, E
    /// `params`.
    fn bonding(
        &mut self,
        set: &CoefficientSet,
        m: f64,
        params: [f64; 4],
        sphere_radius_mm: Option<f64>,
    ) {
        let [a, b, d, e] = params;
        let knot = format!("set {:?}, knot at {m} %", set.name.as_str());
        let bonding = [
            ("Normal Stiffness per unit Area", a, "N/m^3"),
            ("Shear Stiffness per unit Area", b, "N/m^3"),
            ("Critical Normal Stress", set.fixed_c_pa, "Pa"),
            ("Critical Shear Stress", d, "Pa"),
            ("Bonded Disk Radius", e, "mm"),
        ];
        for (name, v, unit) in bonding {
            self.row(m, "Bonding", "pellet-pellet", name, v, unit, None, &knot);
        }
        if let Some(r) = sphere_radius_mm {
            let source = format!("Bonding V2: bonded disk radius / sphere radius {r} mm");
            let name = "Bonded Disk Scale";
            self.row(
                m,
                "Bonding",
                "pellet-pellet",
                name,
                e / r,
                "-",
                None,
                &source,
            );
        }
    }

    /// The Material rows of the pellet (Table 1) and the steel.
    fn material(&mut self, set: &CoefficientSet, material: &MaterialFile, m: f64) {
        let p = &material.pellet;
        let g_pellet = p.youngs_modulus_pa / (2.0 * (1.0 + p.poisson_ratio));
        let steel = "the paper's steel (p. 51)";
        let rows = [
            ("pellet", "Poisson's Ratio", p.poisson_ratio, "-", "Table 1"),
            (
                "pellet",
                "Solids Density",
                p.density_kg_per_m3,
                "kg/m^3",
                "Table 1 bulk density (divide by the bonded pellet's solid fraction for solid spheres)",
            ),
            (
                "pellet",
                "Shear Modulus",
                g_pellet,
                "Pa",
                "Table 1: E / (2 (1 + nu))",
            ),
            ("steel", "Poisson's Ratio", set.vane.poisson_ratio, "-", steel),
            (
                "steel",
                "Solids Density",
                Material::STEEL.density_kg_per_m3,
                "kg/m^3",
                "steel, fertibond's DEM default",
            ),
            ("steel", "Shear Modulus", set.vane.shear_modulus_pa, "Pa", steel),
        ];
        for (element, name, v, unit, source) in rows {
            self.row(m, "Material", element, name, v, unit, None, source);
        }
    }

    /// The Interaction rows: the coefficients the calibration used, with
    /// Table 2's ranges at moisture `m` where Table 2 has a row there.
    fn interaction(&mut self, material: &MaterialFile, contact: &ContactChoice, m: f64) {
        type Range = fn(&ContactRanges) -> [f64; 2];
        let t2 = material
            .contact
            .iter()
            .find(|c| (c.moisture_content_pct - m).abs() <= 0.05);
        let chosen = "calibration value: midpoint of Table 2's ranges common to every moisture";
        let pairs: [(&str, &InteractionCoefficients, [Range; 3]); 2] = [
            (
                "pellet-pellet",
                &contact.pellet_pellet,
                [
                    |c| c.ff_restitution,
                    |c| c.ff_static_friction,
                    |c| c.ff_rolling_friction,
                ],
            ),
            (
                "pellet-steel",
                &contact.pellet_plate,
                [
                    |c| c.fs_restitution,
                    |c| c.fs_static_friction,
                    |c| c.fs_rolling_friction,
                ],
            ),
        ];
        let names = [
            "Coefficient of Restitution",
            "Coefficient of Static Friction",
            "Coefficient of Rolling Friction",
        ];
        for (el, co, ranges) in pairs {
            let values = [co.restitution, co.friction, co.rolling_friction];
            for ((name, v), r) in names.into_iter().zip(values).zip(ranges) {
                self.row(m, "Interaction", el, name, v, "-", t2.map(r), chosen);
            }
        }
    }
}
