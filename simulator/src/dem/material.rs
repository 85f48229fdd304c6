//! Material data and the effective contact properties derived from them.
//!
//! Effective properties of two bodies 1, 2 (Hertz; Mindlin):
//!
//! - `1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2`
//! - `1/G* = (2 - nu1)/G1 + (2 - nu2)/G2`, `G = E / (2 (1 + nu))`
//! - `1/R* = 1/R1 + 1/R2`, `1/m* = 1/m1 + 1/m2` (a plane has infinite R, m)
//!
//! A rigid body (a platen in the LAMMPS peer deck) contributes zero to each
//! compliance sum.
//!
//! Defaults are those of Ke et al. (2026): the pellet (Table 1) E = 260 MPa,
//! nu = 0.30, rho = 1000.32 kg/m^3; steel rho = 7850 kg/m^3, nu = 0.3,
//! G = 79 GPa (section 2.3.3, hence E = 2 G (1 + nu) = 205.4 GPa).
//!
//! Contact coefficients (Table 2) are "the median value common to each of
//! their moisture content determination ranges" (section 2.3.3). We read
//! that as the midpoint of the intersection of the five moisture rows'
//! [min, max] ranges, which is non-empty for every coefficient; one moisture-
//! independent set then serves all runs, as in the paper's design tables:
//!
//! | coefficient | intersection | value |
//! |---|---|---|
//! | pellet-pellet restitution | [0.26, 0.27] | 0.265 |
//! | pellet-pellet static friction | [0.75, 0.89] | 0.82 |
//! | pellet-pellet rolling friction | [0.10, 0.12] | 0.11 |
//! | pellet-steel restitution | [0.31, 0.37] | 0.34 |
//! | pellet-steel static friction | [0.40, 0.41] | 0.405 |
//! | pellet-steel rolling friction | [0.14, 0.17] | 0.155 |
//!
//! `tests/tests/dem_material.rs` recomputes these from
//! `data/measured/table2_contact_ranges.csv`.

use serde::{Deserialize, Serialize};

use super::error::{positive, DemError};

/// An isotropic elastic material.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Young's modulus (Pa). Pellet default: 2.6e8 (Table 1).
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio (-). Pellet default: 0.30 (Table 1).
    pub poisson_ratio: f64,
    /// Density (kg/m^3). Pellet default: 1000.32 (Table 1).
    pub density_kg_per_m3: f64,
}

impl Material {
    /// The pellet material of Table 1.
    pub const PELLET: Material = Material {
        youngs_modulus_pa: 2.6e8,
        poisson_ratio: 0.30,
        density_kg_per_m3: 1000.32,
    };
    /// Steel: rho = 7850 kg/m^3, nu = 0.3, G = 79 GPa.
    pub const STEEL: Material = Material {
        youngs_modulus_pa: 2.0 * 79.0e9 * 1.3,
        poisson_ratio: 0.3,
        density_kg_per_m3: 7850.0,
    };
    /// Shear modulus G = E / (2 (1 + nu)) (Pa).
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }
    /// Checks the ranges; `key` prefixes the field names in errors.
    pub fn validate(&self, key: &str) -> Result<(), DemError> {
        positive(&format!("{key}.youngs_modulus_pa"), self.youngs_modulus_pa)?;
        positive(&format!("{key}.density_kg_per_m3"), self.density_kg_per_m3)?;
        let nu = self.poisson_ratio;
        if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
            return Err(DemError::invalid(
                &format!("{key}.poisson_ratio"),
                nu,
                "must lie in (-1, 0.5)",
            ));
        }
        Ok(())
    }
    fn e_compliance(&self) -> f64 {
        (1.0 - self.poisson_ratio * self.poisson_ratio) / self.youngs_modulus_pa
    }
    fn g_compliance(&self) -> f64 {
        (2.0 - self.poisson_ratio) / self.shear_modulus_pa()
    }
}

/// A [`Material`] table as written in a config: any subset of its keys,
/// laid over the defaults of the slot it fills ([`MaterialPatch::over`]):
/// `[contact.plate] youngs_modulus_pa = 2e11` keeps steel's density and
/// Poisson's ratio.
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialPatch {
    /// Young's modulus (Pa).
    pub youngs_modulus_pa: Option<f64>,
    /// Poisson's ratio (-).
    pub poisson_ratio: Option<f64>,
    /// Density (kg/m^3).
    pub density_kg_per_m3: Option<f64>,
}

impl MaterialPatch {
    /// `base` with the keys this patch sets.
    pub fn over(self, base: Material) -> Material {
        Material {
            youngs_modulus_pa: self.youngs_modulus_pa.unwrap_or(base.youngs_modulus_pa),
            poisson_ratio: self.poisson_ratio.unwrap_or(base.poisson_ratio),
            density_kg_per_m3: self.density_kg_per_m3.unwrap_or(base.density_kg_per_m3),
        }
    }
}

/// An [`InteractionCoefficients`] table as written: any subset of its keys,
/// laid over the defaults of its slot (pellet-pellet or pellet-plate).
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoefficientsPatch {
    /// Coefficient of restitution (-).
    pub restitution: Option<f64>,
    /// Coulomb friction coefficient (-).
    pub friction: Option<f64>,
    /// Rolling friction coefficient (-).
    pub rolling_friction: Option<f64>,
}

impl CoefficientsPatch {
    /// `base` with the keys this patch sets.
    pub fn over(self, base: InteractionCoefficients) -> InteractionCoefficients {
        InteractionCoefficients {
            restitution: self.restitution.unwrap_or(base.restitution),
            friction: self.friction.unwrap_or(base.friction),
            rolling_friction: self.rolling_friction.unwrap_or(base.rolling_friction),
        }
    }
}

/// Effective Hertz modulus E* (Pa) of two bodies; `None` means rigid.
pub fn effective_youngs(a: &Material, b: Option<&Material>) -> f64 {
    1.0 / (a.e_compliance() + b.map_or(0.0, Material::e_compliance))
}

/// Effective Mindlin shear modulus G* (Pa) of two bodies; `None` means rigid.
pub fn effective_shear(a: &Material, b: Option<&Material>) -> f64 {
    1.0 / (a.g_compliance() + b.map_or(0.0, Material::g_compliance))
}

/// Interaction coefficients of one pair of materials.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InteractionCoefficients {
    /// Coefficient of restitution (-), in (0, 1].
    pub restitution: f64,
    /// Coulomb (static) friction coefficient (-), >= 0.
    pub friction: f64,
    /// Rolling friction coefficient (-), >= 0 (EDEM's constant directional torque).
    pub rolling_friction: f64,
}

impl InteractionCoefficients {
    /// Pellet-pellet defaults (see the module docs).
    pub const PELLET_PELLET: Self = Self {
        restitution: 0.265,
        friction: 0.82,
        rolling_friction: 0.11,
    };
    /// Pellet-steel defaults (see the module docs).
    pub const PELLET_STEEL: Self = Self {
        restitution: 0.34,
        friction: 0.405,
        rolling_friction: 0.155,
    };
    /// Checks the ranges.
    pub fn validate(&self, key: &str) -> Result<(), DemError> {
        let e = self.restitution;
        if !(e.is_finite() && e > 0.0 && e <= 1.0) {
            return Err(DemError::invalid(
                &format!("{key}.restitution"),
                e,
                "must lie in (0, 1]",
            ));
        }
        super::error::non_negative(&format!("{key}.friction"), self.friction)?;
        super::error::non_negative(&format!("{key}.rolling_friction"), self.rolling_friction)?;
        Ok(())
    }
    /// The Tsuji/EDEM damping factor beta = ln e / sqrt(ln^2 e + pi^2) (<= 0).
    pub fn beta(&self) -> f64 {
        let l = self.restitution.ln();
        l / (l * l + std::f64::consts::PI * std::f64::consts::PI).sqrt()
    }
}
