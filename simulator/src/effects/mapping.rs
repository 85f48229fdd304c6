//! Mappings: which of an effect's DEM inputs it acts on.
//!
//! The library's bond effects act on two inputs each: `bond_softening` on
//! the bond stiffnesses A and B, `bond_weakening` on the critical stresses C
//! and D, both scaled by `1 - 0.6 m`. Nothing in the physics of a
//! plasticised or dissolved binder says that both inputs change alike: a
//! binder may lose shear strength (D) and keep its tensile strength (C).
//! A [`Mapping`] is an effect with the inputs it scales: [`Inputs::All`]
//! (the library's mapping) or one of the two alone, with the same scale.
//! The sensitivity campaign runs the partial mappings as their own
//! surfaces, and the diagnosis scores every mapping of an effect as a
//! variant of that effect (`docs/DISCREPANCY.md`).
//!
//! Names: the effect's name for [`Inputs::All`], else the effect's name and
//! the input, `bond_softening_a`, `bond_softening_b`, `bond_weakening_c`,
//! `bond_weakening_d`.

use serde::{Deserialize, Serialize};

use super::{EffectError, EffectKind, SOFTENING_MAX, WEAKENING_MAX};
use crate::dem::CompressionConfig;

/// The inputs a mapping scales.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, Default,
)]
#[serde(rename_all = "snake_case")]
pub enum Inputs {
    /// Every input of the effect (the library's mapping).
    #[default]
    All,
    /// Bond normal stiffness A alone (`bond_softening`).
    A,
    /// Bond shear stiffness B alone (`bond_softening`).
    B,
    /// Critical normal stress C alone (`bond_weakening`).
    C,
    /// Critical shear stress D alone (`bond_weakening`).
    D,
}

impl Inputs {
    /// Whether this is [`Inputs::All`] (for `skip_serializing_if`).
    pub fn is_all(&self) -> bool {
        *self == Inputs::All
    }
}

/// An effect acting on some of its inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mapping {
    /// The effect.
    pub kind: EffectKind,
    /// The inputs it scales.
    #[serde(default, skip_serializing_if = "Inputs::is_all")]
    pub inputs: Inputs,
}

impl From<EffectKind> for Mapping {
    fn from(kind: EffectKind) -> Self {
        Mapping {
            kind,
            inputs: Inputs::All,
        }
    }
}

impl Mapping {
    /// The partial mappings of the library, in a fixed order.
    pub const PARTIAL: [Mapping; 4] = [
        Mapping {
            kind: EffectKind::BondSoftening,
            inputs: Inputs::A,
        },
        Mapping {
            kind: EffectKind::BondSoftening,
            inputs: Inputs::B,
        },
        Mapping {
            kind: EffectKind::BondWeakening,
            inputs: Inputs::C,
        },
        Mapping {
            kind: EffectKind::BondWeakening,
            inputs: Inputs::D,
        },
    ];

    /// Every mapping: each effect's full mapping, then [`Mapping::PARTIAL`].
    pub fn all() -> Vec<Mapping> {
        let mut v: Vec<Mapping> = EffectKind::ALL.iter().map(|&k| k.into()).collect();
        v.extend(Self::PARTIAL);
        v
    }

    /// Checks that the effect has the inputs (A, B for softening; C, D for
    /// weakening; only `All` for the others).
    pub fn validate(&self) -> Result<(), EffectError> {
        let ok = match self.inputs {
            Inputs::All => true,
            Inputs::A | Inputs::B => self.kind == EffectKind::BondSoftening,
            Inputs::C | Inputs::D => self.kind == EffectKind::BondWeakening,
        };
        if ok {
            Ok(())
        } else {
            Err(EffectError::BadMapping {
                effect: self.kind.name(),
                inputs: self.input_letter().unwrap_or("all"),
            })
        }
    }

    fn input_letter(&self) -> Option<&'static str> {
        match self.inputs {
            Inputs::All => None,
            Inputs::A => Some("a"),
            Inputs::B => Some("b"),
            Inputs::C => Some("c"),
            Inputs::D => Some("d"),
        }
    }

    /// The name (`bond_weakening`, `bond_weakening_d`, ...).
    pub fn name(&self) -> String {
        match self.input_letter() {
            None => self.kind.name().to_string(),
            Some(l) => format!("{}_{l}", self.kind.name()),
        }
    }

    /// What it scales, for reports (`C and D`, `D only`, ...).
    pub fn describe(&self) -> &'static str {
        match (self.kind, self.inputs) {
            (EffectKind::BondSoftening, Inputs::All) => "A and B",
            (EffectKind::BondWeakening, Inputs::All) => "C and D",
            (_, Inputs::All) => "the library's input",
            (_, Inputs::A) => "A only",
            (_, Inputs::B) => "B only",
            (_, Inputs::C) => "C only",
            (_, Inputs::D) => "D only",
        }
    }

    /// Parses a name of [`Mapping::name`].
    pub fn parse(s: &str) -> Result<Self, EffectError> {
        if let Ok(kind) = EffectKind::parse(s) {
            return Ok(kind.into());
        }
        Self::PARTIAL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| EffectError::Unknown(s.to_string()))
    }

    /// Applies the mapping at magnitude `m` to the parts of a run
    /// configuration a config can express ([`super::apply_to_config`] for
    /// [`Inputs::All`]; a partial mapping scales its one input by the
    /// effect's factor).
    pub fn apply_to_config(&self, m: f64, cfg: &mut CompressionConfig) -> Result<(), EffectError> {
        self.validate()?;
        if self.inputs == Inputs::All {
            return super::apply_to_config(self.kind, m, cfg);
        }
        super::check_magnitude(m)?;
        let b = &mut cfg.bond;
        match self.inputs {
            Inputs::A => b.normal_stiffness_n_per_m3 *= 1.0 - SOFTENING_MAX * m,
            Inputs::B => b.shear_stiffness_n_per_m3 *= 1.0 - SOFTENING_MAX * m,
            Inputs::C => b.critical_normal_stress_pa *= 1.0 - WEAKENING_MAX * m,
            Inputs::D => b.critical_shear_stress_pa *= 1.0 - WEAKENING_MAX * m,
            Inputs::All => {}
        }
        Ok(())
    }
}

impl std::fmt::Display for Mapping {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_partial_mappings_scale_one_input() {
        for m in Mapping::all() {
            assert_eq!(Mapping::parse(&m.name()).unwrap(), m);
            m.validate().unwrap();
        }
        let base = CompressionConfig::default();
        let mut c = base.clone();
        Mapping::parse("bond_weakening_d")
            .unwrap()
            .apply_to_config(1.0, &mut c)
            .unwrap();
        assert_eq!(
            c.bond.critical_normal_stress_pa,
            base.bond.critical_normal_stress_pa
        );
        let f = c.bond.critical_shear_stress_pa / base.bond.critical_shear_stress_pa;
        assert!((f - (1.0 - WEAKENING_MAX)).abs() < 1e-12, "{f}");
        let bad = Mapping {
            kind: EffectKind::Cohesion,
            inputs: Inputs::C,
        };
        assert!(bad.validate().is_err());
        assert!(Mapping::parse("bond_weakening_x").is_err());
    }
}
