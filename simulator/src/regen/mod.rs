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
//!    then `t_k = n 2^(k−n)` (`ascent::ascent_position`), so that a model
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
//!    clamped and flagged. Stage 5 also writes the tables the set is fitted from,
//!    `DIR/model/bbd_runs.csv` and `DIR/model/measured.csv`.
//! 6. **Validation.** Each moisture's parameters simulated on `replicates`
//!    pellets with packing seeds `seed + 1 ..= seed + n` (none of them the
//!    calibration pellet). Relative error `|Ȳ_sim − Ȳ_meas| / Ȳ_meas` per
//!    moisture and its mean (paper Fig. 11: 1.98 %). The run also states its
//!    own uncertainty per moisture: `U = t_{0.975, n−1} · sqrt(s²/n + MSE_BBD)`
//!    (replicate scatter of the mean plus the response surface's residual
//!    variance), and checks whether the measured load lies within `Ȳ_sim ± U`.
//! 7. **Bootstrap** ([`bootstrap`]): 95 % intervals of A, B, D, E at each
//!    moisture and of the moisture line, by resampling the packings (the
//!    Box-Behnken centre points and the validation replicates), the surface
//!    fit's residuals and the measured samples: no extra DEM run.
//! 8. **Export.** The regenerated coefficient set (name `regenerated`) as
//!    JSON (with the bootstrap intervals under `calibration_intervals`),
//!    blob and generated Rust module under `DIR/coefficients/` (JSON only
//!    when the predictor refuses the set).
//!
//! `DIR/report.md` and the SVG figures are written by [`report`], next to
//! the paper's tables as [`paper`] reads and refits them;
//! `DIR/regeneration.json` holds every number of the report.
//!
//! # Code layout
//!
//! [`regenerate`] (`pipeline.rs`) is the eight stage calls in order, then
//! the report. Each stage lives in its own file and returns its part of the
//! result:
//!
//! | file | holds |
//! | --- | --- |
//! | `options.rs` | [`RegenOptions`], [`Resolution`], the chain's fixed settings (`ASCENT_*`, `BBD_CENTRE_POINTS`, ...) |
//! | `error.rs` | [`RegenError`] |
//! | `result.rs` | the result types ([`Regeneration`], [`PbSummary`], [`AscentSummary`], [`BbdSummary`], [`ValidationRow`], ...) |
//! | `sources.rs` | the measured data, material and Table 3's levels, read and checked before any run |
//! | `levels.rs` | the reader of Table 3's factor levels |
//! | `context.rs` | the run builder and the campaign runner every stage uses (stage times, failed runs) |
//! | `screening.rs`, `ascent.rs`, `box_behnken.rs`, `moisture.rs`, `inverse.rs`, `validation.rs`, `bootstrap.rs`, `export.rs` | stages 1-8 |
//! | `paper.rs` | the paper's tables for the comparison (Tables 4 and 7 refitted, 5, 6 and 9 as printed) |
//! | `report/` | `markdown.rs` (`report.md`), `svg.rs` (figures), `json.rs` (`regeneration.json`) |
//!
//! # Resolutions
//!
//! See [`Resolution`]: `quick` (CI; coarse but real), `full` and `smoke`
//! (the campaign machinery's tests only: not physical).

pub mod paper;
pub mod report;

mod ascent;
pub mod bootstrap;
mod box_behnken;
mod context;
mod error;
mod export;
mod inverse;
mod levels;
mod moisture;
mod options;
mod pipeline;
mod result;
mod screening;
mod sources;
mod validation;

pub use error::RegenError;
pub use options::{
    RegenOptions, Resolution, DEFAULT_ALPHA, DEFAULT_SEED, DEFAULT_TARGET_MOISTURE_PCT,
};
pub use pipeline::regenerate;
pub use result::{
    AscentStep, AscentSummary, BbdSummary, Factor5, PbSummary, Regeneration, RunRow,
    ScreeningFactor, StageTime, ValidationRow,
};
pub use screening::plan_screening;
