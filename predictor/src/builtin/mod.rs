//! Built-in coefficient sets, compiled into the binary.
//!
//! - [`paper`]: regenerated from the paper's tables under `data/` by
//!   `fertibond export --set paper` (the module `paper.rs` is generated, never
//!   edited by hand; a test in `tests/tests/export_regeneration.rs` proves it
//!   equals a fresh regeneration).
//! - [`simulation`]: the set regenerated from fertibond's own DEM campaigns
//!   by `fertibond regenerate --quick` (seed 1, the default `data/` inputs;
//!   its name inside is `regenerated`). The module `simulation.rs` is a
//!   verbatim copy of that run's `coefficients/regenerated.rs`, also kept as
//!   `data/coefficients/regenerated/regenerated.rs`; the CI step of
//!   `scripts/test.sh` regenerates it and `tests/tests/regen_quick.rs`
//!   proves the fresh set equals this one bit for bit.

use crate::set::{
    CoefficientSet, GeometryLimits, InverseSettings, ParameterKnot, PelletProperties, Range,
    VaneMaterial, FORMAT_VERSION,
};
use crate::uncertainty::{ModelUncertainty, PredictionUncertainty};
use crate::{CodedFactor, CodedQuadratic, FactorName, TermCoefficient};

#[rustfmt::skip]
mod paper;
#[rustfmt::skip]
mod simulation;

/// A set in the const-friendly shape the generated modules use.
#[doc(hidden)]
pub struct Generated {
    pub(crate) name: &'static str,
    pub(crate) moisture_range_pct: Range,
    /// (name, centre, half range) of the moisture factor.
    pub(crate) moisture_factor: (&'static str, f64, f64),
    pub(crate) moisture_terms: &'static [TermCoefficient],
    /// (name, centre, half range) of A, B, D, E.
    pub(crate) factors: [(&'static str, f64, f64); 4],
    pub(crate) max_load_terms: &'static [TermCoefficient],
    pub(crate) displacement_terms: &'static [TermCoefficient],
    pub(crate) fixed_c_pa: f64,
    pub(crate) inverse: InverseSettings,
    pub(crate) table: &'static [ParameterKnot],
    pub(crate) pellet: PelletProperties,
    pub(crate) vane: VaneMaterial,
    pub(crate) geometry_limits: GeometryLimits,
    /// The moisture line's interval: (ν, MSE, `(XᵀX)⁻¹` upper triangle).
    pub(crate) moisture_interval: GeneratedInterval,
    /// The Y2 surface's interval, likewise.
    pub(crate) max_load_interval: GeneratedInterval,
}

/// A [`ModelUncertainty`] in const-friendly shape: (ν, MSE, triangle);
/// `(0, 0.0, &[])` for none.
pub(crate) type GeneratedInterval = (u32, f64, &'static [f32]);

fn interval_into(g: &GeneratedInterval, out: &mut ModelUncertainty) {
    out.df_residual = g.0;
    out.mse = g.1;
    out.xtx_inv.clear();
    for v in g.2 {
        let _ = out.xtx_inv.push(*v);
    }
}

impl Generated {
    /// Writes the set into `out` field by field: no second copy of the
    /// 3 KB set on the stack (the firmware's start-up path).
    fn assemble_into(&self, out: &mut CoefficientSet) {
        let f: [CodedFactor; 4] = self
            .factors
            .map(|(n, c, h)| CodedFactor::from_trusted(n, c, h));
        let (mn, mc, mh) = self.moisture_factor;
        out.format_version = FORMAT_VERSION;
        out.name.clear();
        for c in self.name.chars() {
            if out.name.push(c).is_err() {
                break;
            }
        }
        out.moisture_range_pct = self.moisture_range_pct;
        out.moisture_load.set_trusted(
            &[CodedFactor::from_trusted(mn, mc, mh)],
            self.moisture_terms,
        );
        out.max_load.set_trusted(&f, self.max_load_terms);
        out.displacement.set_trusted(&f, self.displacement_terms);
        out.fixed_c_pa = self.fixed_c_pa;
        out.inverse = self.inverse;
        out.table.clear();
        for k in self.table {
            let _ = out.table.push(*k);
        }
        out.pellet = self.pellet;
        out.vane = self.vane;
        out.geometry_limits = self.geometry_limits;
        interval_into(&self.moisture_interval, &mut out.uncertainty.moisture_load);
        interval_into(&self.max_load_interval, &mut out.uncertainty.max_load);
    }

    fn assemble(&self) -> CoefficientSet {
        let f: [CodedFactor; 4] = self
            .factors
            .map(|(n, c, h)| CodedFactor::from_trusted(n, c, h));
        let (mn, mc, mh) = self.moisture_factor;
        let mut name = FactorName::new();
        for c in self.name.chars() {
            if name.push(c).is_err() {
                break;
            }
        }
        let mut table = heapless::Vec::new();
        for k in self.table {
            let _ = table.push(*k);
        }
        CoefficientSet {
            format_version: FORMAT_VERSION,
            name,
            moisture_range_pct: self.moisture_range_pct,
            moisture_load: CodedQuadratic::from_trusted(
                &[CodedFactor::from_trusted(mn, mc, mh)],
                self.moisture_terms,
            ),
            max_load: CodedQuadratic::from_trusted(&f, self.max_load_terms),
            displacement: CodedQuadratic::from_trusted(&f, self.displacement_terms),
            fixed_c_pa: self.fixed_c_pa,
            inverse: self.inverse,
            table,
            pellet: self.pellet,
            vane: self.vane,
            geometry_limits: self.geometry_limits,
            uncertainty: {
                let mut u = PredictionUncertainty::none();
                interval_into(&self.moisture_interval, &mut u.moisture_load);
                interval_into(&self.max_load_interval, &mut u.max_load);
                u
            },
        }
    }
}

/// The set regenerated from the paper's tables: Y2 and Y1 full quadratics
/// fitted to Table 7 (29 Box-Behnken runs, C = 20 MPa), the max-load line
/// fitted to the measured Table-9 loads, the Table-9 knots, the Table-1
/// pellet and the paper's steel.
pub fn paper() -> CoefficientSet {
    paper::PAPER.assemble()
}

/// [`paper`] written into caller-owned storage, field by field, so the
/// 3 KB set is never built on the stack (firmware start-up: keep `out` in a
/// `static`, e.g. initialised with [`CoefficientSet::empty`]). Afterwards
/// `*out == paper()`, whatever `out` held before.
pub fn paper_into(out: &mut CoefficientSet) {
    paper::PAPER.assemble_into(out);
}

/// The set regenerated from fertibond's own simulations (`fertibond
/// regenerate --quick`, seed 1): the Box-Behnken Y2 and Y1 quadratics of
/// its DEM campaign, the least-squares line of the measured loads and the
/// knots solved per moisture. Always `Some`; the `Option` is the slot's
/// historical signature.
pub fn simulation() -> Option<CoefficientSet> {
    Some(simulation::REGENERATED.assemble())
}

/// A built-in set by name (`paper`, `simulation`).
pub fn by_name(name: &str) -> Option<CoefficientSet> {
    match name {
        "paper" => Some(paper()),
        "simulation" => simulation(),
        _ => None,
    }
}
