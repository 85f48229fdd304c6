//! `fertibond regenerate`: the paper's calibration chain, end to end, from
//! our own simulations.
//!
//! # Stages (each a resumable [`crate::campaign`] under `DIR/campaigns/`)
//!
//! 1. **Screening.** The 12-run Plackett-Burman design over A..E at Table 3's
//!    levels (`data/paper-simulation/table3_pb_levels.csv`), one compression
//!    simulation per run giving Y1 (travel at peak, mm) and Y2 (peak load,
//!    N). First-order fit `Y = b0 + Σ b_i x_i` on coded factors, its ANOVA,
//!    and the factors with `p < alpha` (default 0.05) are significant.
//! 2. **Steepest ascent.** The centre of the screening design is simulated
//!    first (campaign `steepest-centre`, response `y_0`); the target `y_T`
//!    is the measured load nearest `--target-moisture` (default 12.4 %:
//!    80.1 N for the paper's data), which must lie within 0.5 % of a
//!    measured level (checked before any run). The path starts at the centre and moves
//!    along the first-order gradient of the significant factors (the others
//!    stay at their centre): `Δx_i = ± s b_i / |b_j|` coded units per step,
//!    `j` the largest |b|, `+` (ascent) if `y_T > y_0`, `−` (descent)
//!    otherwise. The step is chosen from the fitted model so that its
//!    prediction, shifted through the simulated centre,
//!    `ŷ_k = y_0 ± k s G` with `G = Σ b_i² / |b_j|`, reaches the target in
//!    `n = ASCENT_TARGET_STEPS` (4) steps: `s = |y_T − y_0| / (n G)`, capped
//!    at `ASCENT_MAX_BASE_STEP` (1 coded unit) ([`crate::doe::steepest::step_to_target`]).
//!    Step `k` lies `t_k` base steps from the centre: `t_k = k` up to `n`,
//!    then `t_k = n 2^(k−n)` (`pipeline::ascent_position`), so that a model
//!    that overestimates the local slope (curvature) still brackets the
//!    target in a few runs. The steps are simulated `ASCENT_BATCH` (2) at a
//!    time (campaigns
//!    `steepest-ascent-1`, `-2`, ...; fixed batches, so the steps simulated
//!    do not depend on the thread count) until a simulated step reaches or
//!    passes the target, or `ASCENT_MAX_STEPS` (12) steps, or a step would
//!    set a factor non-positive or E above the sphere radius. If the first
//!    step that passed lies 3 or more base steps beyond the last step short
//!    of the target (the doubling phase), the two points at the thirds of
//!    that bracket are simulated, up to `ASCENT_REFINE_ROUNDS` (2) times.
//!    The simulated step nearest the target is kept (the centre included). The first-order
//!    model only sets the direction and the step size; where the path
//!    stops is decided by the simulations, so a curved response, another
//!    design, target or `--measured` file only changes how many steps are
//!    run.
//! 3. **Box-Behnken** in A, B, D, E (the predictor's four parameters, which
//!    are the paper's significant factors) around that step, with half
//!    ranges equal to the textbook path's step at `ASCENT_BASE_STEP` (0.5
//!    coded units of the largest-effect factor: `0.5 |b_i| / |b_j|` coded
//!    units of factor i; a factor that did not move gets half its screening
//!    half range; the ascent's own step, sized for the target, can be much
//!    smaller), C held at the step's value, and 5
//!    centre points. The centre points use 5 different packing seeds (`seed`,
//!    then `seed + 102 ..= seed + 105`), so the
//!    pure error is the packing scatter; every other run uses the design
//!    pellet. Full quadratic, backward-reduced model (alpha out 0.1,
//!    hierarchical), ANOVA and fit statistics.
//! 4. **Moisture model.** `max_load = c0 + c1 M` by least squares on every
//!    measured sample (the paper's Eq. 12, `Y = -2.9 M + 116.193`).
//! 5. **Parameters per moisture** by the predictor's inverse rule
//!    (`fertibond_predictor`, minimum-distance path from the box centre) on
//!    the full quadratic Y2 surface, at each measured moisture's mean load
//!    (as the paper's Table 9). Targets outside the surface's reach are
//!    clamped and flagged.
//! 6. **Validation.** Each moisture's parameters simulated on `replicates`
//!    pellets with packing seeds `seed + 1 ..= seed + n` (none of them the
//!    calibration pellet). Relative error `|Ȳ_sim − Ȳ_meas| / Ȳ_meas` per
//!    moisture and its mean (paper Fig. 11: 1.98 %). The run also states its
//!    own uncertainty per moisture: `U = t_{0.975, n−1} · sqrt(s²/n + MSE_BBD)`
//!    (replicate scatter of the mean plus the response surface's residual
//!    variance), and checks whether the measured load lies within `Ȳ_sim ± U`.
//! 7. **Export.** The regenerated coefficient set (name `regenerated`) as
//!    JSON, blob and generated Rust module under `DIR/coefficients/`.
//!
//! `DIR/report.md` and the SVG figures are written by [`report`];
//! `DIR/regeneration.json` holds every number of the report.
//!
//! # Resolutions
//!
//! See [`Resolution`]: `quick` (CI; coarse but real), `full` and `smoke`
//! (the campaign machinery's tests only: not physical).

mod pipeline;
pub mod report;

use serde::{Deserialize, Serialize};

pub use pipeline::{
    plan_screening, regenerate, AscentStep, AscentSummary, BbdSummary, Factor5, PbSummary,
    RegenError, RegenOptions, Regeneration, RunRow, ScreeningFactor, StageTime, ValidationRow,
};

/// Numerical resolution of every simulation of a regeneration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    /// Name (`quick`, `full`, `smoke`).
    pub name: String,
    /// Sphere radius (mm). Must be at least the largest bond radius E.
    pub sphere_radius_mm: f64,
    /// Top-plate speed (mm/s).
    pub plate_speed_mm_per_s: f64,
    /// Largest plate travel (mm).
    pub max_travel_mm: f64,
    /// Curve sampling interval (mm).
    pub output_every_mm: f64,
    /// Time step as a fraction of the critical time (-).
    pub timestep_fraction: f64,
    /// Pellet length (mm).
    pub length_mm: f64,
    /// Validation replicates per moisture (different packing seeds).
    pub replicates: usize,
}

impl Resolution {
    /// `--quick`: the DEM engine's default pellet (R = 0.5 mm, about 300
    /// spheres, 6 mm x 10 mm), the plate at 100 mm/s instead of 50 (the
    /// engine's convergence study: halving 50 mm/s moves the peak by < 2 %;
    /// measured here: default pellet at the BBD centre 102.8 N at 50 mm/s,
    /// 100.2 N at 100 mm/s, -2.5 %), travel capped at 3.5 mm, the paper's
    /// 10 % time step, 3 validation replicates. About 6 s per run on one
    /// core. The cap: the paper's peaks lie at 1.0-2.1 mm, but at 2.5 mm
    /// the strongest screening run (pb-08: A low, B low, C, D, E high) was
    /// still loading (259.6 N at the cap); with the 3.5 mm cap it fractures
    /// at 2.78 mm (328.3 N). A run stops 0.2 mm past
    /// its peak, so the higher cap costs only the runs that would otherwise
    /// be truncated (pb-08: 44 520 steps against 34 540, x1.29; every other
    /// screening run is bit-identical to its 2.5 mm result). A run
    /// that still has not peaked is flagged (`peak_reached` false).
    pub fn quick() -> Self {
        Resolution {
            name: "quick".into(),
            sphere_radius_mm: 0.5,
            plate_speed_mm_per_s: 100.0,
            max_travel_mm: 3.5,
            output_every_mm: 0.0025,
            timestep_fraction: 0.1,
            length_mm: 10.0,
            replicates: 3,
        }
    }

    /// `--full`: R = 0.4 mm spheres (about 580, twice the quick count; the
    /// finest radius that still admits every bond radius of the paper's
    /// Tables 3 and 6, E <= 0.39 mm, with E at most the sphere radius), the
    /// engine's quasi-static 50 mm/s, 5 mm travel, 5 validation
    /// replicates. The cap: a partial `--full` screening with a 3.5 mm cap
    /// left pb-08 and pb-09 still loading at the cap (675.5 and 641.1 N);
    /// the travel at peak grows about 1.3 times from R = 0.5 to 0.4 mm at
    /// the BBD centre (resolution study), and pb-08 peaks at 3.02 mm in
    /// `quick`, so about 4 mm is expected; 5 mm leaves a margin, and costs
    /// only the runs that need it. Not a refinement of `quick` but its own calibration: with
    /// E an absolute bond radius, the load a parameter set carries grows as
    /// the spheres shrink (docs/REGENERATION.md, resolution study), so the
    /// parameters found absorb the resolution.
    pub fn full() -> Self {
        Resolution {
            name: "full".into(),
            sphere_radius_mm: 0.4,
            plate_speed_mm_per_s: 50.0,
            max_travel_mm: 5.0,
            output_every_mm: 0.0025,
            timestep_fraction: 0.1,
            length_mm: 10.0,
            replicates: 5,
        }
    }

    /// `smoke`: for testing the campaign machinery only (the default pellet,
    /// the plate at 400 mm/s, 0.3 mm travel, about a second per run). Its
    /// loads are not physical results.
    pub fn smoke() -> Self {
        Resolution {
            name: "smoke".into(),
            sphere_radius_mm: 0.5,
            plate_speed_mm_per_s: 400.0,
            max_travel_mm: 0.3,
            output_every_mm: 0.01,
            timestep_fraction: 0.1,
            length_mm: 10.0,
            replicates: 2,
        }
    }

    /// By name.
    pub fn named(name: &str) -> Option<Self> {
        match name {
            "quick" => Some(Self::quick()),
            "full" => Some(Self::full()),
            "smoke" => Some(Self::smoke()),
            _ => None,
        }
    }
}
