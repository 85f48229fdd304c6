//! The material: the paper's Tables 1 and 2, from a TOML material file
//! (`fertibond regenerate --material FILE.toml`) or from the CSV tables in
//! `data/measured/`.
//!
//! # Material file
//!
//! Tables 1 and 2 of the paper as TOML (unknown keys refused; toml's errors
//! give line and column):
//!
//! ```toml
//! [pellet]                       # Table 1
//! youngs_modulus_pa = 2.6e8      # Pa
//! poisson_ratio = 0.30           # -
//! density_kg_per_m3 = 1000.32    # kg/m^3, the pellet's bulk density
//!
//! [[contact]]                    # Table 2, one table per moisture
//! moisture_content_pct = 7.40
//! ff_restitution = [0.25, 0.33]  # [min, max], fertilizer-fertilizer
//! ff_static_friction = [0.66, 0.92]
//! ff_rolling_friction = [0.10, 0.14]
//! fs_restitution = [0.22, 0.37]  # fertilizer-steel
//! fs_static_friction = [0.32, 0.41]
//! fs_rolling_friction = [0.11, 0.18]
//! ```
//!
//! The contact coefficients used in every run are, as in the paper
//! (section 2.3.3, "the median value common to each of their moisture
//! content determination ranges"), the midpoints of the intersection of the
//! rows' `[min, max]` ranges; an empty intersection is an error naming the
//! coefficient. Without `--material` the same is read from
//! `data/measured/table1_intrinsic.csv` and
//! `data/measured/table2_contact_ranges.csv` (the table rules of
//! [`super`]); `data/material/paper.toml` is that default written in this
//! format.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::{field_error as field, read_text, MeasuredError};
use super::table::{Row, Table};
use crate::dem::{InteractionCoefficients, Material};

/// Table 1: the pellet's intrinsic properties.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PelletMaterial {
    /// Young's modulus (Pa).
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio (-).
    pub poisson_ratio: f64,
    /// Bulk density of the pellet (kg/m^3).
    pub density_kg_per_m3: f64,
}

/// Table 2: one moisture's measured ranges, each `[min, max]` (-).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactRanges {
    /// Moisture content (%).
    pub moisture_content_pct: f64,
    /// Fertilizer-fertilizer restitution.
    pub ff_restitution: [f64; 2],
    /// Fertilizer-fertilizer static friction.
    pub ff_static_friction: [f64; 2],
    /// Fertilizer-fertilizer rolling friction.
    pub ff_rolling_friction: [f64; 2],
    /// Fertilizer-steel restitution.
    pub fs_restitution: [f64; 2],
    /// Fertilizer-steel static friction.
    pub fs_static_friction: [f64; 2],
    /// Fertilizer-steel rolling friction.
    pub fs_rolling_friction: [f64; 2],
}

impl ContactRanges {
    fn named(&self) -> [(&'static str, [f64; 2]); 6] {
        [
            ("ff_restitution", self.ff_restitution),
            ("ff_static_friction", self.ff_static_friction),
            ("ff_rolling_friction", self.ff_rolling_friction),
            ("fs_restitution", self.fs_restitution),
            ("fs_static_friction", self.fs_static_friction),
            ("fs_rolling_friction", self.fs_rolling_friction),
        ]
    }
}

/// The material file: Tables 1 and 2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialFile {
    /// Table 1.
    pub pellet: PelletMaterial,
    /// Table 2, one entry per moisture.
    pub contact: Vec<ContactRanges>,
}

/// The contact coefficients used in the simulations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactChoice {
    /// Pellet-pellet.
    pub pellet_pellet: InteractionCoefficients,
    /// Pellet-steel.
    pub pellet_plate: InteractionCoefficients,
}

impl MaterialFile {
    /// Reads a TOML material file.
    pub fn read(path: &Path) -> Result<Self, MeasuredError> {
        let text = read_text(path)?;
        let m: MaterialFile = toml::from_str(&text).map_err(|e| MeasuredError::Toml {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        m.validate(path)?;
        Ok(m)
    }

    /// Reads the default from `data/measured/` (Tables 1 and 2 as CSV).
    pub fn from_data_dir(data: &Path) -> Result<Self, MeasuredError> {
        let t1 = data.join("measured/table1_intrinsic.csv");
        let t2 = data.join("measured/table2_contact_ranges.csv");
        let tab1 = Table::parse(&t1, &read_text(&t1)?)?;
        let r = tab1
            .rows
            .first()
            .ok_or_else(|| field(&t1, 0, "", "no data row"))?;
        let num1 = |name: &str| number(&t1, &tab1, r, name);
        let pellet = PelletMaterial {
            youngs_modulus_pa: num1("elastic_modulus_Pa")?,
            poisson_ratio: num1("poisson_ratio")?,
            density_kg_per_m3: num1("density_kg_per_m3")?,
        };
        let tab2 = Table::parse(&t2, &read_text(&t2)?)?;
        let mut contact = Vec::new();
        for r in &tab2.rows {
            let num = |name: &str| number(&t2, &tab2, r, name);
            let pair = |name: &str| -> Result<[f64; 2], MeasuredError> {
                Ok([num(&format!("{name}_min"))?, num(&format!("{name}_max"))?])
            };
            contact.push(ContactRanges {
                moisture_content_pct: num("moisture_content_pct")?,
                ff_restitution: pair("ff_restitution")?,
                ff_static_friction: pair("ff_static_friction")?,
                ff_rolling_friction: pair("ff_rolling_friction")?,
                fs_restitution: pair("fs_restitution")?,
                fs_static_friction: pair("fs_static_friction")?,
                fs_rolling_friction: pair("fs_rolling_friction")?,
            });
        }
        let m = MaterialFile { pellet, contact };
        m.validate(&t2)?;
        Ok(m)
    }

    fn validate(&self, path: &Path) -> Result<(), MeasuredError> {
        let p = &self.pellet;
        let chk = |name: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && v > lo && v < hi {
                Ok(())
            } else {
                Err(field(path, 0, name, format!("{v} is outside ({lo}, {hi})")))
            }
        };
        chk("pellet.youngs_modulus_pa", p.youngs_modulus_pa, 0.0, 1e13)?;
        chk("pellet.poisson_ratio", p.poisson_ratio, -1.0, 0.5)?;
        chk("pellet.density_kg_per_m3", p.density_kg_per_m3, 0.0, 1e5)?;
        if self.contact.is_empty() {
            return Err(field(path, 0, "contact", "no Table 2 rows"));
        }
        for (i, c) in self.contact.iter().enumerate() {
            let w = c.moisture_content_pct;
            let key = format!("contact[{i}].moisture_content_pct");
            if !(w.is_finite() && (0.0..100.0).contains(&w)) {
                return Err(field(path, 0, &key, format!("{w} is outside [0, 100)")));
            }
            if let Some(j) = self.contact[..i]
                .iter()
                .position(|d| d.moisture_content_pct == w)
            {
                return Err(field(
                    path,
                    0,
                    &key,
                    format!("moisture {w} % already has a row (contact[{j}])"),
                ));
            }
            for (name, [lo, hi]) in c.named() {
                let key = format!("contact[{i}].{name}");
                if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo <= hi) {
                    return Err(field(path, 0, &key, format!("[{lo}, {hi}] is not a range")));
                }
                if name.ends_with("restitution") && hi > 1.0 {
                    return Err(field(path, 0, &key, format!("restitution {hi} exceeds 1")));
                }
            }
        }
        self.choice(path).map(|_| ())
    }

    /// The midpoints of the intersections of the rows' ranges, rounded to
    /// 1e-9 so that the paper's decimal tables give exactly the values of
    /// `dem::material`'s defaults (`fertibond simulate`'s contact values).
    pub fn choice(&self, path: &Path) -> Result<ContactChoice, MeasuredError> {
        let mut mid = [0.0; 6];
        for (k, m) in mid.iter_mut().enumerate() {
            let mut lo = f64::NEG_INFINITY;
            let mut hi = f64::INFINITY;
            let mut name = "";
            for c in &self.contact {
                let (n, [a, b]) = c.named()[k];
                name = n;
                lo = lo.max(a);
                hi = hi.min(b);
            }
            if lo > hi {
                return Err(field(
                    path,
                    0,
                    name,
                    format!("the moisture rows' ranges do not overlap (largest min {lo} > smallest max {hi})"),
                ));
            }
            *m = decimal_midpoint(lo, hi);
        }
        Ok(ContactChoice {
            pellet_pellet: InteractionCoefficients {
                restitution: mid[0],
                friction: mid[1],
                rolling_friction: mid[2],
            },
            pellet_plate: InteractionCoefficients {
                restitution: mid[3],
                friction: mid[4],
                rolling_friction: mid[5],
            },
        })
    }

    /// The pellet as the DEM's material.
    pub fn dem_material(&self) -> Material {
        Material {
            youngs_modulus_pa: self.pellet.youngs_modulus_pa,
            poisson_ratio: self.pellet.poisson_ratio,
            density_kg_per_m3: self.pellet.density_kg_per_m3,
        }
    }
}

/// The field of column `name` of a Table 1 or 2 row as a finite number.
fn number(path: &Path, t: &Table, r: &Row, name: &str) -> Result<f64, MeasuredError> {
    let s = &r.fields[t.required(path, name)?];
    s.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| field(path, r.line, name, format!("{s:?} is not a finite number")))
}

/// `(lo + hi) / 2` rounded to 1e-9, so that decimal table entries give
/// their decimal midpoint. The plain `0.5 * (0.75 + 0.89)` is
/// `0.8200000000000001`, one ulp above the `0.82` that `fertibond simulate`
/// uses by default; a brittle run can be that sensitive: with that ulp (and
/// two like it) the quick screening run pb-08 peaked at 358.74 N, with the
/// decimal values at 328.28 N (measured 13 Dec 2026).
fn decimal_midpoint(lo: f64, hi: f64) -> f64 {
    const SCALE: f64 = 1e9;
    let m = 0.5 * (lo + hi);
    let r = (m * SCALE).round() / SCALE;
    // a midpoint with more digits than the scale keeps its exact value
    if (r - m).abs() <= 1e-12 * m.abs().max(1.0) {
        r
    } else {
        m
    }
}
