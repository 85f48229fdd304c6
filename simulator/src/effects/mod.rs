//! The effect library: physics that the paper's moisture-calibrated bonding
//! model leaves out, each switchable, each with a moisture law, and how each
//! maps onto the DEM inputs of [`crate::dem`].
//!
//! Ke et al. (2026, section 4) found the error of their model growing with
//! moisture (2.66 % below 13.4 %, 4.82 % from 13.9 % up), blamed a loosened
//! or swollen internal structure and proposed JKR cohesion. The candidates:
//!
//! | name | physics | DEM input at magnitude `m` in [0, 1] |
//! | --- | --- | --- |
//! | `cohesion` | liquid-bridge / JKR-type attraction of touching spheres, EDEM "linear cohesion" `F = k pi a^2` ([`crate::dem::cohesion`]) | `k = m * K_MAX`, `K_MAX` = 1e7 J/m^3 |
//! | `bond_softening` | moisture plasticises the binder: bond stiffness drops | `A, B <- A, B * (1 - 0.6 m)` |
//! | `bond_weakening` | moisture dissolves / weakens the binder bridges: strength drops | `C, D <- C, D * (1 - 0.6 m)` |
//! | `pre_damage` | a loosened structure: a fraction of the bonds is missing at formation | fraction `0.5 m` of the bonds removed, seeded |
//! | `swelling` | the spheres of the bonded pellet take up water and swell, mass conserved ([`crate::dem::swelling`]) | after bond formation, every sphere radius `<- (1 + eps) R`, `eps = 0.1 m`, particle density `/ (1 + eps)^3`; the dry-formed bonds resist, so the pellet grows by what its bond network lets it and starts its test pre-stressed (bonds in tension, contacts in compression); bond radius E unchanged (the binder bridges do not swell) |
//! | `rate` | visco-elastic binder: viscous bond damping | bond damping ratio `zeta = m` |
//!
//! The scales (0.6, 0.5, 0.1, 1e7 J/m^3, 1) set what `m = 1` means; they
//! are choices of this library, not measured values. Sources: Potyondy &
//! Cundall (2004) for the bond law whose A-E are scaled; EDEM's linear
//! cohesion (a simplification of Johnson, Kendall & Roberts 1971 surface
//! energy: the pull-off force of JKR is `3/2 pi gamma R*`, linear cohesion
//! makes the attraction proportional to the contact area instead); for
//! moisture softening and weakening of binder bridges in agglomerates, e.g.
//! Rumpf's bridge-strength picture; swelling with mass conservation.
//!
//! **Swelling acts after bond formation.** The pellets
//! are extruded, dried and screened before they take up the water of their
//! moisture content (paper section 2.1). A pellet built swollen
//! (diameter, length and sphere radius scaled by `1 + eps`, bonds formed
//! in that state) would be a geometrically similar pellet with the same bond count, bond area and strength, whose
//! splitting load is unchanged up to packing scatter (its sensitivity
//! surface on the maximum load was `-0.125 m + 0.137 m^2`, +1.2 % at
//! `m = 1`). Only swelling against dry-formed bonds can loosen or
//! pre-stress the structure, as the paper's explanation of its high-moisture
//! error has it. At `m = 1` the mean Hertz contact-radius ratio of the
//! touching pairs rises from 0.005 to 0.35 (mean bond tension 0.58 N, 10 %
//! of `C A`; no bond breaks; the pellet's height grows 6.7 %; measured on
//! the campaign pellet, seed 1): that is beyond the `a / R* <= 0.2` small-
//! strain bound argued for cohesion below, so the swelling response at
//! `m > 0.2` (`a / R*` 0.20 at `eps` = 0.02) is an extrapolation of the
//! Hertz law. The scale 0.1 was not changed.
//!
//! **Why `K_MAX` is not larger.** Linear cohesion grows like `delta`, the
//! Hertz repulsion like `delta^(3/2)`, so two touching spheres with no load
//! are pulled together until `4/3 E* sqrt(R*) delta^(3/2) = pi k R* delta`:
//!
//! `delta_eq / R* = (3 pi k / (4 E*))^2`, contact radius `a / R* = 3 pi k / (4 E*)`.
//!
//! With the pellet's `E* = E / (2 (1 - nu^2))` = 1.43e8 Pa (Table 1: E =
//! 2.6e8 Pa, nu = 0.3), `k` = 1e7 J/m^3 gives `a / R*` = 0.165 and
//! `delta_eq / R*` = 2.7 %; 2e7 would give 0.33 and 11 %. Hertz theory is
//! a small-strain result (`a << R*`); taking `a / R* <= 0.2` as its limit
//! bounds `k <= 0.2 * 4 E* / (3 pi)` = 1.2e7 J/m^3, so 1e7 is kept. It is
//! already strong: the attraction at `delta_eq` between two R = 0.5 mm
//! spheres is 0.053 N, about 500 times the largest capillary force of a
//! water bridge between them, `2 pi gamma R*` = 1.1e-4 N (`gamma` = 0.072
//! N/m). The cohesion of this library is therefore a soft-binder adhesion
//! at the upper end of what the contact law can carry, not a water bridge.
//!
//! **Moisture law.** Every effect's magnitude follows a threshold-linear law
//! in the moisture content `w` (% wet basis):
//!
//! `m(w) = min(1, max(0, rate_per_pct * (w - threshold_pct)))`,
//!
//! zero below the threshold (the paper's error is small below 13.4 %) and
//! growing linearly above it. Both parameters are fitted by
//! `fertibond diagnose`.

use serde::{Deserialize, Serialize};

use crate::dem::{CompressionConfig, CompressionResult, CompressionTest, DemError, Progress};

pub mod mapping;

pub use mapping::{Inputs, Mapping};

/// Largest cohesion energy density, reached at magnitude 1 (J/m^3).
pub const COHESION_K_MAX_J_PER_M3: f64 = 1.0e7;
/// Fraction of bond stiffness (A, B) removed at magnitude 1 (-).
pub const SOFTENING_MAX: f64 = 0.6;
/// Fraction of bond strength (C, D) removed at magnitude 1 (-).
pub const WEAKENING_MAX: f64 = 0.6;
/// Fraction of bonds missing at formation at magnitude 1 (-).
pub const PRE_DAMAGE_MAX: f64 = 0.5;
/// Linear swelling strain at magnitude 1 (-).
pub const SWELLING_MAX: f64 = 0.1;
/// Bond damping ratio at magnitude 1 (-).
pub const RATE_ZETA_MAX: f64 = 1.0;

/// Errors of the effect library.
#[derive(Debug, thiserror::Error)]
pub enum EffectError {
    /// A bad parameter, named.
    #[error("effect parameter `{name}` = {value}: {why}")]
    Invalid {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong.
        why: &'static str,
    },
    /// An unknown effect name.
    #[error("unknown effect `{0}` (known: cohesion, bond_softening, bond_weakening, pre_damage, swelling, rate; partial mappings bond_softening_a, bond_softening_b, bond_weakening_c, bond_weakening_d)")]
    Unknown(String),
    /// A mapping onto an input the effect does not act on.
    #[error(
        "effect `{effect}` has no input `{inputs}` (bond_softening: a, b; bond_weakening: c, d)"
    )]
    BadMapping {
        /// The effect.
        effect: &'static str,
        /// The input asked for.
        inputs: &'static str,
    },
    /// The DEM run failed.
    #[error("DEM run with effect {effect} at magnitude {magnitude}: {source}")]
    Dem {
        /// The effect.
        effect: &'static str,
        /// The magnitude.
        magnitude: f64,
        /// The engine's error.
        source: DemError,
    },
}

/// The candidate effects.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
#[value(rename_all = "snake_case")]
pub enum EffectKind {
    /// Cohesion between touching spheres (liquid bridge / JKR-type).
    Cohesion,
    /// Moisture softening of bond stiffness (A, B).
    BondSoftening,
    /// Moisture weakening of bond strength (C, D).
    BondWeakening,
    /// Bonds missing at formation (loosened structure).
    PreDamage,
    /// Swelling of the spheres after their bonds formed (the pellet grows as
    /// its bonds let it, mass conserved, density following).
    Swelling,
    /// Viscous bond damping (rate effect).
    Rate,
}

impl EffectKind {
    /// Every effect, in a fixed order.
    pub const ALL: [EffectKind; 6] = [
        EffectKind::Cohesion,
        EffectKind::BondSoftening,
        EffectKind::BondWeakening,
        EffectKind::PreDamage,
        EffectKind::Swelling,
        EffectKind::Rate,
    ];

    /// The CLI / JSON name.
    pub fn name(self) -> &'static str {
        match self {
            EffectKind::Cohesion => "cohesion",
            EffectKind::BondSoftening => "bond_softening",
            EffectKind::BondWeakening => "bond_weakening",
            EffectKind::PreDamage => "pre_damage",
            EffectKind::Swelling => "swelling",
            EffectKind::Rate => "rate",
        }
    }

    /// Parses a CLI / JSON name.
    pub fn parse(s: &str) -> Result<Self, EffectError> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| EffectError::Unknown(s.to_string()))
    }
}

impl std::fmt::Display for EffectKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The threshold-linear moisture law `m(w) = min(1, max(0, rate (w - w0)))`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoistureLaw {
    /// Moisture content below which the effect is off, `w0` (% w.b.) (default: 13.9).
    pub threshold_pct: f64,
    /// Growth of the magnitude per percent of moisture above `w0` (1/%) (default: 0.1).
    pub rate_per_pct: f64,
}

impl Default for MoistureLaw {
    fn default() -> Self {
        MoistureLaw {
            threshold_pct: 13.9,
            rate_per_pct: 0.1,
        }
    }
}

impl MoistureLaw {
    /// Checks the parameters (finite, rate >= 0).
    pub fn validate(&self) -> Result<(), EffectError> {
        if !self.threshold_pct.is_finite() {
            return Err(EffectError::Invalid {
                name: "threshold_pct",
                value: self.threshold_pct,
                why: "must be finite",
            });
        }
        if !(self.rate_per_pct.is_finite() && self.rate_per_pct >= 0.0) {
            return Err(EffectError::Invalid {
                name: "rate_per_pct",
                value: self.rate_per_pct,
                why: "must be finite and >= 0",
            });
        }
        Ok(())
    }

    /// The magnitude at moisture `w` (% w.b.), in [0, 1].
    pub fn magnitude(&self, w_pct: f64) -> f64 {
        (self.rate_per_pct * (w_pct - self.threshold_pct)).clamp(0.0, 1.0)
    }
}

/// An effect with its moisture law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Effect {
    /// Which effect.
    pub kind: EffectKind,
    /// The inputs it scales (default: all, the library's mapping).
    #[serde(default, skip_serializing_if = "Inputs::is_all")]
    pub inputs: Inputs,
    /// Its moisture law.
    pub law: MoistureLaw,
}

impl Effect {
    /// Its mapping.
    pub fn mapping(&self) -> Mapping {
        Mapping {
            kind: self.kind,
            inputs: self.inputs,
        }
    }
}

pub(crate) fn check_magnitude(m: f64) -> Result<(), EffectError> {
    if !(m.is_finite() && (0.0..=1.0).contains(&m)) {
        return Err(EffectError::Invalid {
            name: "magnitude",
            value: m,
            why: "must lie in [0, 1]",
        });
    }
    Ok(())
}

/// Applies `kind` at magnitude `m` to the parts of a run configuration that
/// a config can express (bond parameters, geometry, density, damping).
/// Cohesion, pre-damage and swelling act on the prepared test instead: use
/// [`run_with_effect`].
pub fn apply_to_config(
    kind: EffectKind,
    m: f64,
    cfg: &mut CompressionConfig,
) -> Result<(), EffectError> {
    check_magnitude(m)?;
    match kind {
        EffectKind::BondSoftening => {
            let f = 1.0 - SOFTENING_MAX * m;
            cfg.bond.normal_stiffness_n_per_m3 *= f;
            cfg.bond.shear_stiffness_n_per_m3 *= f;
        }
        EffectKind::BondWeakening => {
            let f = 1.0 - WEAKENING_MAX * m;
            cfg.bond.critical_normal_stress_pa *= f;
            cfg.bond.critical_shear_stress_pa *= f;
        }
        EffectKind::Rate => {
            cfg.bond.damping_ratio = RATE_ZETA_MAX * m;
        }
        EffectKind::Cohesion | EffectKind::PreDamage | EffectKind::Swelling => {}
    }
    Ok(())
}

/// Removes the fraction `fraction` of bonds from a bond list, chosen by a
/// seeded shuffle (deterministic for a seed), keeping the order of the rest.
pub fn remove_bonds(bonds: &mut Vec<(u32, u32)>, fraction: f64, seed: u64) {
    use rand::seq::SliceRandom;
    use rand::SeedableRng;
    let n = bonds.len();
    let k = ((fraction.clamp(0.0, 1.0)) * n as f64).round() as usize;
    let mut idx: Vec<usize> = (0..n).collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_da4a_9e00_0001);
    idx.shuffle(&mut rng);
    let mut drop = vec![false; n];
    for &i in &idx[..k] {
        drop[i] = true;
    }
    let mut it = drop.iter();
    bonds.retain(|_| !*it.next().unwrap_or(&false));
}

/// Runs a compression test with `kind` at magnitude `m` on `base` (the
/// pellet seed of `base` also seeds the pre-damage choice).
pub fn run_with_effect(
    base: &CompressionConfig,
    kind: Option<EffectKind>,
    m: f64,
    progress: &mut dyn Progress,
) -> Result<CompressionResult, EffectError> {
    run_with_mapping(base, kind.map(Mapping::from), m, progress)
}

/// Runs a compression test with the mapping `mapping` at magnitude `m` on
/// `base` ([`run_with_effect`] for a partial [`Mapping`]).
pub fn run_with_mapping(
    base: &CompressionConfig,
    mapping: Option<Mapping>,
    m: f64,
    progress: &mut dyn Progress,
) -> Result<CompressionResult, EffectError> {
    let kind = mapping.map(|x| x.kind);
    let name = kind.map(|k| k.name()).unwrap_or("none");
    let dem = |source| EffectError::Dem {
        effect: name,
        magnitude: m,
        source,
    };
    check_magnitude(m)?;
    let mut cfg = base.clone();
    if let Some(x) = mapping {
        x.apply_to_config(m, &mut cfg)?;
    }
    let mut pellet = cfg.pellet.build().map_err(dem)?;
    if kind == Some(EffectKind::PreDamage) {
        remove_bonds(&mut pellet.bonds, PRE_DAMAGE_MAX * m, cfg.pellet.seed);
        let n = pellet.stats.spheres.max(1) as f64;
        pellet.stats.bonds = pellet.bonds.len();
        pellet.stats.coordination_number = 2.0 * pellet.bonds.len() as f64 / n;
    }
    let mut test = CompressionTest::with_pellet(cfg, pellet).map_err(dem)?;
    if kind == Some(EffectKind::Cohesion) {
        test = test.with_cohesion(COHESION_K_MAX_J_PER_M3 * m);
    }
    if kind == Some(EffectKind::Swelling) {
        test = test.with_swelling(SWELLING_MAX * m).map_err(dem)?;
    }
    test.run(progress).map_err(dem)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn law_is_zero_below_threshold_linear_above_and_capped() {
        let l = MoistureLaw {
            threshold_pct: 14.0,
            rate_per_pct: 0.2,
        };
        assert_eq!(l.magnitude(10.0), 0.0);
        assert_eq!(l.magnitude(14.0), 0.0);
        assert!((l.magnitude(16.5) - 0.5).abs() < 1e-12);
        assert_eq!(l.magnitude(30.0), 1.0);
    }

    #[test]
    fn names_round_trip_and_unknown_is_named() {
        for k in EffectKind::ALL {
            assert_eq!(EffectKind::parse(k.name()).unwrap(), k);
        }
        let e = EffectKind::parse("glue").unwrap_err().to_string();
        assert!(e.contains("glue"), "{e}");
    }

    #[test]
    fn config_mapping_scales_the_right_inputs() {
        let base = CompressionConfig::default();
        let mut c = base.clone();
        apply_to_config(EffectKind::BondSoftening, 0.5, &mut c).unwrap();
        let f = 1.0 - 0.5 * SOFTENING_MAX;
        assert!(
            (c.bond.normal_stiffness_n_per_m3 / base.bond.normal_stiffness_n_per_m3 - f).abs()
                < 1e-12
        );
        assert_eq!(
            c.bond.critical_normal_stress_pa,
            base.bond.critical_normal_stress_pa
        );
        let mut c = base.clone();
        // swelling acts on the prepared test (after bond formation)
        apply_to_config(EffectKind::Swelling, 1.0, &mut c).unwrap();
        assert_eq!(c, base);
        assert!(apply_to_config(EffectKind::Rate, 1.5, &mut c).is_err());
    }

    #[test]
    fn bond_removal_is_seeded_and_exact() {
        let bonds: Vec<(u32, u32)> = (0..1000).map(|i| (i, i + 1)).collect();
        let mut a = bonds.clone();
        let mut b = bonds.clone();
        remove_bonds(&mut a, 0.3, 7);
        remove_bonds(&mut b, 0.3, 7);
        assert_eq!(a, b);
        assert_eq!(a.len(), 700);
        let mut c = bonds.clone();
        remove_bonds(&mut c, 0.3, 8);
        assert_ne!(a, c);
    }
}
