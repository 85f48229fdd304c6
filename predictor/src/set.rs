//! The coefficient set: one versioned, serializable struct holding every
//! model's coefficients, codings and validity ranges, and the material data
//! that the spreader guidance needs.
//!
//! A set is plain data (`f64`, as the host fit produced it). It is checked by
//! [`CoefficientSet::validate`] and compiled to `f32` by
//! [`crate::Predictor::new`]; [`CoefficientSet::from_blob`] does both, so a
//! blob that loads is a blob that evaluates.

use serde::{Deserialize, Serialize};

use crate::uncertainty::PredictionUncertainty;
use crate::{CodedQuadratic, Error, FactorName, Term};

/// The format version of [`CoefficientSet`] and of the blobs this build
/// writes. Bump it whenever a field is added, removed or reordered (postcard
/// is not self-describing).
///
/// - 1: everything up to [`CoefficientSet::geometry_limits`];
/// - 2: adds [`CoefficientSet::uncertainty`] (the prediction intervals),
///   the last field, so a format-1 payload is a format-2 payload without
///   its trailing bytes.
pub const FORMAT_VERSION: u16 = 2;
/// The oldest format version this build still reads (blobs, JSON, sets).
pub const OLDEST_FORMAT_VERSION: u16 = 1;
// the version-mismatch message of `CoefficientSet::validate` quotes both
const _: () = assert!(FORMAT_VERSION == 2 && OLDEST_FORMAT_VERSION == 1);

/// The most knots the Table-9 interpolation table holds.
pub const MAX_KNOTS: usize = 12;

/// The number of bonding-parameter factors of the surfaces: A, B, D, E.
pub const N_PARAMS: usize = 4;

/// A closed validity interval `[min, max]` in the unit its owner names.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    /// Smallest valid value.
    pub min: f64,
    /// Largest valid value.
    pub max: f64,
}

impl Range {
    /// Checks that both ends are finite and `min < max`.
    pub fn validate(&self, what: &'static str) -> Result<(), Error> {
        if !(self.min.is_finite() && self.max.is_finite()) {
            return Err(Error::NonFinite(what));
        }
        if self.min >= self.max {
            return Err(Error::OutOfRange {
                what,
                value: self.min,
                min: f64::NEG_INFINITY,
                max: self.max,
            });
        }
        Ok(())
    }

    /// Whether `v` lies in `[min, max]` (false for NaN).
    pub fn contains(&self, v: f64) -> bool {
        v >= self.min && v <= self.max
    }
}

/// How [`crate::Predictor`] turns a target maximum load into bonding
/// parameters (see the crate docs for the math).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum InverseMode {
    /// The clamped-gradient path from the anchor: deterministic, continuous
    /// in moisture, inside the design box, and exact on the Y2 level set.
    MinimumDistance,
    /// Shape-preserving (Fritsch-Carlson / PCHIP) interpolation of the
    /// Table-9 knots in moisture. Reproduces Table 9 at its moistures; does
    /// not, in general, satisfy Y2(parameters) = Y(moisture).
    Table9,
}

/// Settings of the moisture-to-parameters inverse.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InverseSettings {
    /// The anchor point in coded (A, B, D, E), each in `[-1, +1]`
    /// (default: the design centre, all zeros).
    pub anchor_coded: [f64; N_PARAMS],
    /// The mode [`crate::Predictor::new`] starts in (default:
    /// [`InverseMode::MinimumDistance`]).
    pub default_mode: InverseMode,
}

/// One knot of the Table-9 table: a moisture and its bonding parameters in
/// actual units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterKnot {
    /// Moisture content, % (wet basis, as the paper prints it).
    pub moisture_pct: f64,
    /// Bonding parameters (A N/m³, B N/m³, D Pa, E mm), actual units.
    pub params: [f64; N_PARAMS],
}

/// The pellet of Table 1 (and the paper's text, p. 50 and Conclusion 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PelletProperties {
    /// Diameter, m (default: 6e-3).
    pub diameter_m: f64,
    /// Length, m (default: 10e-3).
    pub length_m: f64,
    /// Particle density, kg/m³ (default: 1000.32, Table 1).
    pub density_kg_per_m3: f64,
    /// Young's modulus, Pa (default: 2.60e8, Table 1).
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio, - (default: 0.30, Table 1).
    pub poisson_ratio: f64,
}

/// The vane's material (the paper's steel plate, p. 51).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VaneMaterial {
    /// Shear modulus, Pa (default: 7.9e10).
    pub shear_modulus_pa: f64,
    /// Poisson's ratio, - (default: 0.3).
    pub poisson_ratio: f64,
}

impl VaneMaterial {
    /// Young's modulus `E = 2 G (1 + ν)`, Pa.
    pub fn youngs_modulus_pa(&self) -> f64 {
        2.0 * self.shear_modulus_pa * (1.0 + self.poisson_ratio)
    }
}

/// Validity ranges of the spreader geometry accepted by the guidance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometryLimits {
    /// Vane entry radius, m (default: [0.01, 1.0]).
    pub entry_radius_m: Range,
    /// Safety factor on the impact speed, - (default: [1.0, 10.0]).
    pub safety_factor: Range,
}

/// Every coefficient, coding and validity range the predictor evaluates.
///
/// The surfaces [`CoefficientSet::max_load`] (Y2, N) and
/// [`CoefficientSet::displacement`] (Y1, mm) are in the factors A (N/m³),
/// B (N/m³), D (Pa), E (mm), in that order, with the same codings; the design
/// box is coded `[-1, +1]` in each. C is fixed at
/// [`CoefficientSet::fixed_c_pa`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoefficientSet {
    /// Must equal [`FORMAT_VERSION`].
    pub format_version: u16,
    /// A short name (`paper`, `simulation`, ...).
    pub name: FactorName,
    /// Moisture content validity range, % (paper: [7.4, 18.9]).
    pub moisture_range_pct: Range,
    /// Maximum load, N, linear in moisture, % (Eq. 12 form): one factor,
    /// intercept and linear term only.
    pub moisture_load: CodedQuadratic,
    /// Y2, maximum load, N: coded quadratic in (A, B, D, E).
    pub max_load: CodedQuadratic,
    /// Y1, displacement at peak, mm: coded quadratic in (A, B, D, E).
    pub displacement: CodedQuadratic,
    /// The critical normal stress C held fixed, Pa (paper: 2.0e7).
    pub fixed_c_pa: f64,
    /// Inverse settings.
    pub inverse: InverseSettings,
    /// Table-9 knots for [`InverseMode::Table9`], increasing in moisture and
    /// spanning [`CoefficientSet::moisture_range_pct`]; may be empty.
    pub table: heapless::Vec<ParameterKnot, MAX_KNOTS>,
    /// The pellet.
    pub pellet: PelletProperties,
    /// The vane.
    pub vane: VaneMaterial,
    /// Accepted spreader geometry.
    pub geometry_limits: GeometryLimits,
    /// What the prediction intervals need (format 2; absent in a format-1
    /// set, and may be absent in a format-2 one). Must stay the last field:
    /// see [`FORMAT_VERSION`]. (No `#[serde(default)]`: in-place decoding
    /// would reserve a 1 KB default on the firmware's stack; a format-1
    /// JSON file, which lacks the key, is read by `fertibond`'s
    /// `export::json`, which supplies it.)
    pub uncertainty: PredictionUncertainty,
}

fn positive(v: f64, what: &'static str) -> Result<(), Error> {
    if !v.is_finite() {
        return Err(Error::NonFinite(what));
    }
    if v <= 0.0 {
        return Err(Error::OutOfRange {
            what,
            value: v,
            min: f64::MIN_POSITIVE,
            max: f64::MAX,
        });
    }
    Ok(())
}

fn poisson(v: f64, what: &'static str) -> Result<(), Error> {
    if !v.is_finite() {
        return Err(Error::NonFinite(what));
    }
    if !(-1.0..0.5).contains(&v) {
        return Err(Error::OutOfRange {
            what,
            value: v,
            min: -1.0,
            max: 0.5,
        });
    }
    Ok(())
}

impl CoefficientSet {
    /// A placeholder set: format version 0, no name, empty models and table,
    /// all numbers zero. It is storage, not a model: [`CoefficientSet::validate`]
    /// and [`crate::Predictor::new`] reject it (wrong format version). A
    /// `const fn`, so firmware can put scratch storage for
    /// [`CoefficientSet::from_blob_into`] or [`crate::builtin::paper_into`]
    /// in a `static` without building a 3 KB value on the stack.
    pub const fn empty() -> Self {
        let zero = Range { min: 0.0, max: 0.0 };
        Self {
            format_version: 0,
            name: FactorName::new(),
            moisture_range_pct: zero,
            moisture_load: CodedQuadratic::empty(),
            max_load: CodedQuadratic::empty(),
            displacement: CodedQuadratic::empty(),
            fixed_c_pa: 0.0,
            inverse: InverseSettings {
                anchor_coded: [0.0; N_PARAMS],
                default_mode: InverseMode::MinimumDistance,
            },
            table: heapless::Vec::new(),
            pellet: PelletProperties {
                diameter_m: 0.0,
                length_m: 0.0,
                density_kg_per_m3: 0.0,
                youngs_modulus_pa: 0.0,
                poisson_ratio: 0.0,
            },
            vane: VaneMaterial {
                shear_modulus_pa: 0.0,
                poisson_ratio: 0.0,
            },
            geometry_limits: GeometryLimits {
                entry_radius_m: zero,
                safety_factor: zero,
            },
            uncertainty: PredictionUncertainty::none(),
        }
    }

    /// Checks the structure: format version, finite values, ordered ranges,
    /// positive material data, a linear one-factor moisture model, two
    /// four-factor surfaces with identical codings, a well-formed knot
    /// table, and no intervals in a format-1 set (the intervals themselves
    /// are checked where they are compiled, by [`crate::Predictor::new`]). Only comparisons: no `f64` arithmetic, which is soft-float on
    /// the Cortex-M4F. (Knots inside the design box and a usable inverse
    /// path are checked by [`crate::Predictor::new`], which
    /// [`CoefficientSet::from_blob`] also runs.)
    pub fn validate(&self) -> Result<(), Error> {
        if !(OLDEST_FORMAT_VERSION..=FORMAT_VERSION).contains(&self.format_version) {
            return Err(Error::InvalidModel(
                "format_version is not one this build reads (1 or 2)",
            ));
        }
        if self.format_version < 2 && self.uncertainty.is_present() {
            return Err(Error::InvalidModel(
                "a format-1 set carries no prediction intervals",
            ));
        }
        self.moisture_range_pct.validate("moisture range")?;
        self.moisture_load.validate()?;
        if self.moisture_load.factors().len() != 1 {
            return Err(Error::Arity {
                expected: 1,
                got: self.moisture_load.factors().len(),
            });
        }
        if self
            .moisture_load
            .terms()
            .iter()
            .any(|t| !matches!(t.term, Term::Intercept | Term::Linear(0) | Term::Square(0)))
        {
            return Err(Error::InvalidModel(
                "moisture model must be linear or quadratic in moisture (intercept, slope, square)",
            ));
        }
        for q in [&self.max_load, &self.displacement] {
            q.validate()?;
            if q.factors().len() != N_PARAMS {
                return Err(Error::Arity {
                    expected: N_PARAMS,
                    got: q.factors().len(),
                });
            }
        }
        let same = self
            .max_load
            .factors()
            .iter()
            .zip(self.displacement.factors())
            .all(|(a, b)| a.coding == b.coding);
        if !same {
            return Err(Error::InvalidModel(
                "Y1 and Y2 surfaces must share their factor codings",
            ));
        }
        positive(self.fixed_c_pa, "fixed C")?;
        for a in self.inverse.anchor_coded {
            if !a.is_finite() {
                return Err(Error::NonFinite("inverse anchor"));
            }
            if !(-1.0..=1.0).contains(&a) {
                return Err(Error::OutOfRange {
                    what: "inverse anchor (coded)",
                    value: a,
                    min: -1.0,
                    max: 1.0,
                });
            }
        }
        self.validate_table()?;
        let p = &self.pellet;
        positive(p.diameter_m, "pellet diameter")?;
        positive(p.length_m, "pellet length")?;
        positive(p.density_kg_per_m3, "pellet density")?;
        positive(p.youngs_modulus_pa, "pellet Young's modulus")?;
        poisson(p.poisson_ratio, "pellet Poisson's ratio")?;
        positive(self.vane.shear_modulus_pa, "vane shear modulus")?;
        poisson(self.vane.poisson_ratio, "vane Poisson's ratio")?;
        let g = &self.geometry_limits;
        g.entry_radius_m.validate("entry radius range")?;
        g.safety_factor.validate("safety factor range")?;

        positive(g.entry_radius_m.min, "smallest entry radius")?;
        if g.safety_factor.min < 1.0 {
            return Err(Error::OutOfRange {
                what: "smallest safety factor",
                value: g.safety_factor.min,
                min: 1.0,
                max: f64::MAX,
            });
        }
        Ok(())
    }

    fn validate_table(&self) -> Result<(), Error> {
        if self.table.is_empty() {
            return Ok(());
        }
        if self.table.len() < 2 {
            return Err(Error::InvalidModel("Table-9 mode needs at least two knots"));
        }
        let mut prev = f64::NEG_INFINITY;
        for k in &self.table {
            if !k.moisture_pct.is_finite() || k.params.iter().any(|v| !v.is_finite()) {
                return Err(Error::NonFinite("table knot"));
            }
            if k.moisture_pct <= prev {
                return Err(Error::InvalidModel(
                    "table knots must increase strictly in moisture",
                ));
            }
            prev = k.moisture_pct;
        }
        let first = self.table.first().map_or(f64::NAN, |k| k.moisture_pct);
        let last = self.table.last().map_or(f64::NAN, |k| k.moisture_pct);
        let r = self.moisture_range_pct;
        if first > r.min || last < r.max {
            return Err(Error::InvalidModel(
                "table knots must span the moisture validity range",
            ));
        }
        Ok(())
    }
}
