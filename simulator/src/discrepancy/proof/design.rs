//! The proof's design: what is hidden, on which packings, and the DEM runs
//! that make it.

use serde::{Deserialize, Serialize};

use crate::campaign::{FactorValue, RunSpec};
use crate::dem::CompressionConfig;
use crate::discrepancy::sensitivity::SensitivityCache;
use crate::discrepancy::DiscrepancyError;
use crate::effects::{EffectKind, Mapping};

/// An effect outside the library: a DEM input the library has no effect
/// for, scaled with the magnitude `m` (the scales are choices of the
/// proof, large enough to move the responses).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutOfLibrary {
    /// Pellet-pellet static friction `mu <- (1 - 0.6 m) mu` (lubrication).
    Friction,
    /// Pellet-pellet restitution `e <- (1 - 0.6 m) e` (a wetter, more
    /// dissipative contact).
    Restitution,
    /// Pellet density `rho <- (1 + 0.3 m) rho` (water taken up).
    Density,
    /// Sphere radius `R <- (1 - 0.2 m) R` (finer particles: a pellet packed
    /// anew from smaller spheres; coarser ones, `1 + 0.2 m`, cannot be
    /// packed at the default solid fraction into the 6 mm cylinder for 8
    /// of 10 packings at m = 1).
    ParticleSize,
}

impl OutOfLibrary {
    /// Every kind, in a fixed order.
    pub const ALL: [OutOfLibrary; 4] = [
        OutOfLibrary::Friction,
        OutOfLibrary::Restitution,
        OutOfLibrary::Density,
        OutOfLibrary::ParticleSize,
    ];

    /// Its name (`friction`, ...).
    pub fn name(self) -> &'static str {
        match self {
            OutOfLibrary::Friction => "friction",
            OutOfLibrary::Restitution => "restitution",
            OutOfLibrary::Density => "density",
            OutOfLibrary::ParticleSize => "particle_size",
        }
    }

    /// The run factor's name (`ool_friction`, ...): not an effect of the
    /// library, so the campaign runs the configuration as it is.
    pub fn factor(self) -> String {
        format!("ool_{}", self.name())
    }

    /// Applies the kind at magnitude `m` to a configuration.
    pub fn apply(self, m: f64, c: &mut CompressionConfig) {
        match self {
            OutOfLibrary::Friction => c.contact.pellet_pellet.friction *= 1.0 - 0.6 * m,
            OutOfLibrary::Restitution => c.contact.pellet_pellet.restitution *= 1.0 - 0.6 * m,
            OutOfLibrary::Density => c.pellet.density_kg_per_m3 *= 1.0 + 0.3 * m,
            OutOfLibrary::ParticleSize => c.pellet.sphere_radius_mm *= 1.0 - 0.2 * m,
        }
    }
}

/// What a proof data set hides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "name")]
pub enum Hidden {
    /// Nothing: other packings and offsets only.
    None,
    /// A library effect through one of its mappings.
    Library(Mapping),
    /// An effect outside the library.
    OutOfLibrary(OutOfLibrary),
}

impl Hidden {
    /// The label of the confusion matrix's row (`none`,
    /// `bond_weakening_d`, `ool:friction`).
    pub fn label(&self) -> String {
        match self {
            Hidden::None => "none".into(),
            Hidden::Library(m) => m.name(),
            Hidden::OutOfLibrary(o) => format!("ool:{}", o.name()),
        }
    }

    /// The right answer: the library effect's name, `none`, or
    /// `out_of_library` (any answer but a library name is right then).
    pub fn expected(&self) -> String {
        match self {
            Hidden::None => "none".into(),
            Hidden::Library(m) => m.kind.name().into(),
            Hidden::OutOfLibrary(_) => "out_of_library".into(),
        }
    }

    /// The run factor's name (`None` for the no-effect runs).
    fn factor(&self) -> Option<String> {
        match self {
            Hidden::None => None,
            Hidden::Library(m) => Some(m.name()),
            Hidden::OutOfLibrary(o) => Some(o.factor()),
        }
    }
}

/// A moisture law of the proof's hidden effects (not only the library's
/// threshold-linear one). Each reaches the data set's strength `s` at the
/// wettest moisture `w1`; `w0` is the driest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawKind {
    /// The library's form: `s min(1, max(0, (w - t) / (w1 - t)))`, `t`
    /// uniform in 11.5-15.5 %.
    ThresholdLinear,
    /// Linear from a start below the measured range:
    /// `s (w - t) / (w1 - t)`, `t` uniform in 4-7.4 % (so the effect is
    /// already on at the driest moisture).
    LinearFromBelow,
    /// Convex: `s ((w - w0) / (w1 - w0))^2`.
    Quadratic,
    /// A smooth step that saturates inside the range:
    /// `s (g(w) - g(w0)) / (g(w1) - g(w0))`, `g` the logistic function of
    /// `(w - t) / 0.6 %`, `t` uniform in 11.5-15.5 %.
    Logistic,
}

impl LawKind {
    /// Every law, in a fixed order.
    pub const ALL: [LawKind; 4] = [
        LawKind::ThresholdLinear,
        LawKind::LinearFromBelow,
        LawKind::Quadratic,
        LawKind::Logistic,
    ];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            LawKind::ThresholdLinear => "threshold_linear",
            LawKind::LinearFromBelow => "linear_from_below",
            LawKind::Quadratic => "quadratic",
            LawKind::Logistic => "logistic",
        }
    }

    /// The magnitude at moisture `w` of the law with strength `s` and
    /// location `t` (unused by [`LawKind::Quadratic`]) over the range
    /// `w0..w1`.
    pub fn magnitude(self, w: f64, s: f64, t: f64, (w0, w1): (f64, f64)) -> f64 {
        let m = match self {
            LawKind::ThresholdLinear => ((w - t) / (w1 - t)).clamp(0.0, 1.0),
            LawKind::LinearFromBelow => ((w - t) / (w1 - t)).clamp(0.0, 1.0),
            LawKind::Quadratic => ((w - w0) / (w1 - w0)).clamp(0.0, 1.0).powi(2),
            LawKind::Logistic => {
                let g = |x: f64| 1.0 / (1.0 + (-(x - t) / 0.6).exp());
                ((g(w) - g(w0)) / (g(w1) - g(w0))).clamp(0.0, 1.0)
            }
        };
        (s * m).clamp(0.0, 1.0)
    }

    /// The range the location `t` is drawn from (%).
    pub fn location_range(self) -> (f64, f64) {
        match self {
            LawKind::LinearFromBelow => (4.0, 7.4),
            _ => (11.5, 15.5),
        }
    }
}

/// The proof's design. Everything that makes its data is here, so that a
/// design is rerun exactly (the DEM base configuration comes from the
/// model directory's cache, [`SensitivityCache::spec`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProofDesign {
    /// Packing seeds of the effect runs (none of them the cache's).
    pub packings: Vec<u64>,
    /// Further packing seeds with a no-effect run only (pools of the
    /// no-effect data sets).
    pub none_packings: Vec<u64>,
    /// Pellet lengths (mm), given to the packings in turn.
    pub lengths_mm: Vec<f64>,
    /// Magnitudes run per packing and hidden effect (the data interpolate
    /// between them, and 0, per packing).
    pub magnitudes: Vec<f64>,
    /// Library mappings hidden.
    pub mappings: Vec<Mapping>,
    /// Effects outside the library hidden.
    pub out_of_library: Vec<OutOfLibrary>,
    /// Moisture laws.
    pub laws: Vec<LawKind>,
    /// Strengths (magnitude at the wettest moisture).
    pub strengths: Vec<f64>,
    /// Noise levels, multiples of [`ProofDesign::noise_sd`].
    pub noise_levels: Vec<f64>,
    /// Log-normal measurement noise at level 1 per response (-).
    pub noise_sd: [f64; 5],
    /// Largest offset per response (fraction): each data set draws its own,
    /// uniform in `[-o, o]`.
    pub offsets: [f64; 5],
    /// Data sets per (hidden, law, strength, noise) cell.
    pub sets_per_cell: u64,
    /// No-effect data sets per noise level.
    pub none_sets: u64,
    /// Packings in each no-effect data set's pool, drawn from all of them.
    pub none_pool: usize,
    /// Moistures (%).
    pub moistures: Vec<f64>,
    /// Samples per moisture.
    pub replicates: usize,
    /// Seed of the data sets' scatter.
    pub data_seed: u64,
}

/// Default measurement noise per response at level 1: load, displacement,
/// stiffness as `synth` ([`crate::discrepancy::synth::MEASUREMENT_SD`]),
/// 3 % on the pre-peak work ratio and 5 % on the post-peak ratio.
pub const NOISE_SD: [f64; 5] = [0.03, 0.05, 0.06, 0.03, 0.05];
/// Default largest offsets: 8 % on the load (the issue's), 5 % on the
/// displacement, 8 % on the stiffness, 3 % on the two curve ratios.
pub const OFFSETS: [f64; 5] = [0.08, 0.05, 0.08, 0.03, 0.03];

impl ProofDesign {
    /// The full proof: `packings` effect packings from `first_packing`, twice
    /// as many no-effect-only packings after them, every library mapping but
    /// `bond_softening_b`, the four out-of-library kinds, four laws, two
    /// strengths, two noise levels.
    pub fn full(first_packing: u64, packings: u64, data_seed: u64) -> Self {
        let mut mappings: Vec<Mapping> = EffectKind::ALL.iter().map(|&k| k.into()).collect();
        mappings.extend(
            Mapping::PARTIAL
                .iter()
                .filter(|m| m.name() != "bond_softening_b"),
        );
        ProofDesign {
            packings: (first_packing..first_packing + packings).collect(),
            none_packings: (first_packing + packings..first_packing + 3 * packings).collect(),
            lengths_mm: vec![8.0, 10.0, 12.0],
            magnitudes: vec![0.25, 0.5, 1.0],
            mappings,
            out_of_library: OutOfLibrary::ALL.to_vec(),
            laws: LawKind::ALL.to_vec(),
            strengths: vec![0.5, 1.0],
            noise_levels: vec![1.0, 1.5],
            noise_sd: NOISE_SD,
            offsets: OFFSETS,
            sets_per_cell: 2,
            none_sets: 20,
            none_pool: packings as usize,
            moistures: crate::discrepancy::synth::MOISTURES.to_vec(),
            replicates: crate::discrepancy::synth::DEFAULT_REPLICATES,
            data_seed,
        }
    }

    /// Checks the design's values.
    pub fn validate(&self) -> Result<(), DiscrepancyError> {
        let bad = |name: &'static str, value: String, why: &str| {
            Err(DiscrepancyError::Invalid {
                name,
                value,
                why: why.into(),
            })
        };
        if self.packings.is_empty() {
            return bad("packings", "[]".into(), "give at least one packing seed");
        }
        if self.lengths_mm.is_empty()
            || self.lengths_mm.iter().any(|l| !(l.is_finite() && *l > 0.0))
        {
            return bad(
                "lengths_mm",
                format!("{:?}", self.lengths_mm),
                "give at least one length > 0",
            );
        }
        if self.magnitudes.is_empty()
            || self
                .magnitudes
                .iter()
                .any(|m| !(m.is_finite() && *m > 0.0 && *m <= 1.0))
        {
            return bad(
                "magnitudes",
                format!("{:?}", self.magnitudes),
                "give magnitudes in (0, 1]",
            );
        }
        if self.strengths.iter().any(|s| !(*s > 0.0 && *s <= 1.0)) {
            return bad(
                "strengths",
                format!("{:?}", self.strengths),
                "must lie in (0, 1]",
            );
        }
        if self.moistures.len() < 3 || self.replicates < 2 {
            return bad(
                "moistures/replicates",
                format!("{} / {}", self.moistures.len(), self.replicates),
                "need 3 moistures and 2 replicates or more",
            );
        }
        for m in &self.mappings {
            m.validate()?;
        }
        Ok(())
    }

    /// The length (mm) of the pellets of packing `seed`.
    pub fn length_of(&self, seed: u64) -> f64 {
        let all: Vec<u64> = self
            .packings
            .iter()
            .chain(&self.none_packings)
            .copied()
            .collect();
        let i = all.iter().position(|&s| s == seed).unwrap_or(0);
        self.lengths_mm[i % self.lengths_mm.len()]
    }

    /// Every hidden effect with runs (`None` excluded).
    pub fn hidden_effects(&self) -> Vec<Hidden> {
        self.mappings
            .iter()
            .map(|&m| Hidden::Library(m))
            .chain(self.out_of_library.iter().map(|&o| Hidden::OutOfLibrary(o)))
            .collect()
    }

    /// The id of the run of `hidden` at magnitude `m` on packing `seed`.
    pub fn run_id(hidden: &Hidden, m: f64, seed: u64) -> String {
        match hidden.factor() {
            None => format!("none-s{seed}"),
            Some(f) => format!("{f}-m{:04}-s{seed}", (m * 1000.0).round()),
        }
    }

    /// Every DEM run of the design, on the cache's base configuration: the
    /// no-effect run of every packing, then every hidden effect on the
    /// effect packings, magnitude by magnitude in the design's order.
    pub fn runs(&self, cache: &SensitivityCache) -> Vec<RunSpec> {
        let base = |seed: u64| {
            let mut c = cache.spec.base_config(seed);
            c.pellet.length_mm = self.length_of(seed);
            c
        };
        let mut out: Vec<RunSpec> = self
            .packings
            .iter()
            .chain(&self.none_packings)
            .map(|&s| RunSpec {
                id: Self::run_id(&Hidden::None, 0.0, s),
                factors: Vec::new(),
                config: base(s),
            })
            .collect();
        // magnitude outermost: a campaign cut short holds every hidden
        // effect at the first magnitudes
        for &m in &self.magnitudes {
            for h in self.hidden_effects() {
                for &s in &self.packings {
                    let mut config = base(s);
                    if let Hidden::OutOfLibrary(o) = h {
                        o.apply(m, &mut config);
                    }
                    out.push(RunSpec {
                        id: Self::run_id(&h, m, s),
                        factors: vec![FactorValue {
                            name: h.factor().unwrap_or_default(),
                            coded: None,
                            actual: m,
                        }],
                        config,
                    });
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laws_start_at_zero_or_below_and_reach_the_strength() {
        let r = (7.4, 18.9);
        for law in LawKind::ALL {
            let (lo, hi) = law.location_range();
            let t = 0.5 * (lo + hi);
            let top = law.magnitude(18.9, 0.5, t, r);
            assert!((top - 0.5).abs() < 1e-12, "{law:?}: {top}");
            let dry = law.magnitude(7.4, 0.5, t, r);
            match law {
                LawKind::LinearFromBelow => assert!(dry > 0.0),
                _ => assert!(dry.abs() < 1e-12, "{law:?}: {dry}"),
            }
        }
    }

    #[test]
    fn a_library_run_is_an_effect_run_and_an_outside_one_is_not() {
        let cache_spec = crate::discrepancy::sensitivity::SensitivitySpec::default();
        let cache = SensitivityCache::from_runs(cache_spec, Vec::new(), 0.0);
        let d = ProofDesign::full(5001, 2, 1);
        let runs = d.runs(&cache);
        let lib = runs
            .iter()
            .find(|r| r.id.starts_with("bond_weakening_d-"))
            .unwrap();
        assert_eq!(lib.effect().unwrap().0.name(), "bond_weakening_d");
        let ool = runs
            .iter()
            .find(|r| r.id.starts_with("ool_friction-m1000"))
            .unwrap();
        assert!(ool.effect().is_none());
        let base = cache.spec.base_config(ool.config.pellet.seed);
        let f = ool.config.contact.pellet_pellet.friction / base.contact.pellet_pellet.friction;
        assert!((f - 0.4).abs() < 1e-12, "{f}");
        assert_eq!(runs.iter().filter(|r| r.id.starts_with("none-")).count(), 6);
    }
}
