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
use crate::dem::material::Material;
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
    let p = &material.pellet;
    let g_pellet = p.youngs_modulus_pa / (2.0 * (1.0 + p.poisson_ratio));
    let mut out = String::from(HEADER);
    out.push('\n');
    let mut row = |m: f64,
                   section: &str,
                   element: &str,
                   name: &str,
                   value: f64,
                   unit: &str,
                   range: Option<[f64; 2]>,
                   source: &str| {
        let (lo, hi) = range.map_or((String::new(), String::new()), |[a, b]| {
            (format!("{a}"), format!("{b}"))
        });
        let _ = writeln!(
            out,
            "{m},{section},{element},{},{value:e},{unit},{lo},{hi},{}",
            field(name),
            field(source)
        );
    };
    for k in &set.table {
        let m = k.moisture_pct;
        let [a, b, d, e] = k.params;
        let knot = format!("set {:?}, knot at {m} %", set.name.as_str());
        let bonding = [
            ("Normal Stiffness per unit Area", a, "N/m^3"),
            ("Shear Stiffness per unit Area", b, "N/m^3"),
            ("Critical Normal Stress", set.fixed_c_pa, "Pa"),
            ("Critical Shear Stress", d, "Pa"),
            ("Bonded Disk Radius", e, "mm"),
        ];
        for (name, v, unit) in bonding {
            row(m, "Bonding", "pellet-pellet", name, v, unit, None, &knot);
        }
        if let Some(r) = sphere_radius_mm {
            row(
                m,
                "Bonding",
                "pellet-pellet",
                "Bonded Disk Scale",
                e / r,
                "-",
                None,
                &format!("Bonding V2: bonded disk radius / sphere radius {r} mm"),
            );
        }
        let t1 = "Table 1";
        row(
            m,
            "Material",
            "pellet",
            "Poisson's Ratio",
            p.poisson_ratio,
            "-",
            None,
            t1,
        );
        row(
            m,
            "Material",
            "pellet",
            "Solids Density",
            p.density_kg_per_m3,
            "kg/m^3",
            None,
            "Table 1 bulk density (divide by the bonded pellet's solid fraction for solid spheres)",
        );
        row(
            m,
            "Material",
            "pellet",
            "Shear Modulus",
            g_pellet,
            "Pa",
            None,
            "Table 1: E / (2 (1 + nu))",
        );
        let steel = "the paper's steel (p. 51)";
        row(
            m,
            "Material",
            "steel",
            "Poisson's Ratio",
            set.vane.poisson_ratio,
            "-",
            None,
            steel,
        );
        row(
            m,
            "Material",
            "steel",
            "Solids Density",
            Material::STEEL.density_kg_per_m3,
            "kg/m^3",
            None,
            "steel, fertibond's DEM default",
        );
        row(
            m,
            "Material",
            "steel",
            "Shear Modulus",
            set.vane.shear_modulus_pa,
            "Pa",
            None,
            steel,
        );
        let t2 = material
            .contact
            .iter()
            .find(|c| (c.moisture_content_pct - m).abs() <= 0.05);
        let ranges = |f: fn(&ContactRanges) -> [f64; 2]| t2.map(f);
        let chosen = "calibration value: midpoint of Table 2's ranges common to every moisture";
        let pp = &contact.pellet_pellet;
        let ps = &contact.pellet_plate;
        let inter = [
            (
                "pellet-pellet",
                "Coefficient of Restitution",
                pp.restitution,
                ranges(|c| c.ff_restitution),
            ),
            (
                "pellet-pellet",
                "Coefficient of Static Friction",
                pp.friction,
                ranges(|c| c.ff_static_friction),
            ),
            (
                "pellet-pellet",
                "Coefficient of Rolling Friction",
                pp.rolling_friction,
                ranges(|c| c.ff_rolling_friction),
            ),
            (
                "pellet-steel",
                "Coefficient of Restitution",
                ps.restitution,
                ranges(|c| c.fs_restitution),
            ),
            (
                "pellet-steel",
                "Coefficient of Static Friction",
                ps.friction,
                ranges(|c| c.fs_static_friction),
            ),
            (
                "pellet-steel",
                "Coefficient of Rolling Friction",
                ps.rolling_friction,
                ranges(|c| c.fs_rolling_friction),
            ),
        ];
        for (el, name, v, r) in inter {
            row(m, "Interaction", el, name, v, "-", r, chosen);
        }
    }
    Ok(out)
}
