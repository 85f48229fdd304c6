//! The diagnosis's options, thresholds and results.

use serde::Serialize;

use crate::effects::{Effect, MoistureLaw};

/// Evidence to name a candidate (2 ln scale; "very strong", Kass &
/// Raftery 1995).
pub const EVIDENCE_THRESHOLD: f64 = 10.0;
/// Level of the structure tests and of the lack-of-fit tests.
pub const STRUCTURE_ALPHA: f64 = 0.01;
/// Level of the rival tests: a rival of the leader is rejected when its
/// parametric bootstrap gives `p` under this.
pub const RIVAL_ALPHA: f64 = 0.05;
/// Most rival effects tested against the leader (the best by evidence).
pub const MAX_RIVALS: usize = 3;
/// Share of the systematic structure a leader that fails its lack of fit
/// must explain to be named (else `unexplained`).
pub const SHARE_MIN: f64 = 0.8;

/// Options of a diagnosis.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Bootstrap resamples (default 200).
    pub bootstrap: usize,
    /// Seed of the bootstraps (default 1).
    pub seed: u64,
    /// Relative noise level for data without replicates (-).
    pub noise_cv: Option<f64>,
    /// Resamples of each rival test of the decision (default 99).
    pub decision_resamples: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            bootstrap: 200,
            seed: 1,
            noise_cv: None,
            decision_resamples: 99,
        }
    }
}

/// A lack-of-fit test against the replicate noise.
#[derive(Debug, Clone, Serialize)]
pub struct LackOfFit {
    /// `none` (the offsets) or the candidate's mapping.
    pub model: String,
    /// `Q / df`.
    pub statistic: f64,
    /// Its degrees of freedom.
    pub df: f64,
    /// p-value.
    pub p_value: f64,
}

/// A rival test of the decision (parametric bootstrap from the rival's fit).
#[derive(Debug, Clone, Serialize)]
pub struct RivalTest {
    /// `none` or the rival effect.
    pub rival: String,
    /// The observed statistic (the leader's evidence over the rival).
    pub statistic: f64,
    /// p-value.
    pub p_value: f64,
    /// Resamples.
    pub resamples: usize,
}

/// A fitted per-response offset (the nuisance baseline).
#[derive(Debug, Clone, Serialize)]
pub struct Offset {
    /// The response's column.
    pub response: String,
    /// The offset as a fraction (`exp(c) - 1`).
    pub estimate: f64,
    /// Its standard error on the log scale.
    pub log_se: f64,
}

/// One structure test.
#[derive(Debug, Clone, Serialize)]
pub struct StructureTest {
    /// `moisture` or `length`.
    pub covariate: String,
    /// The response's column.
    pub response: String,
    /// The curve region.
    pub region: String,
    /// Test statistic.
    pub statistic: f64,
    /// p-value.
    pub p_value: f64,
}

/// Where and how much they disagree.
#[derive(Debug, Clone, Serialize)]
pub struct Disagreement {
    /// Whether the residuals are structured beyond noise.
    pub structured: bool,
    /// The covariate of the most significant test (`none` if unstructured).
    pub covariate: String,
    /// Its curve region.
    pub region: String,
    /// Its response column.
    pub response: String,
    /// The change point (% moisture): disagreement grows above it.
    pub change_point_pct: Option<f64>,
    /// Size: the mean relative residual at the wettest moisture over the
    /// hinge's offset (fraction).
    pub size: f64,
    /// The hinge slope (relative residual per % above the change point).
    pub slope_per_pct: Option<f64>,
    /// All tests.
    pub tests: Vec<StructureTest>,
    /// Set when an effect is named although no single structure test
    /// reaches the family-wise level: the two decisions are separate tests
    /// (the evidence pools every response), and this says so.
    pub note: Option<String>,
}

/// One candidate's fit and score (an effect, through its best mapping).
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    /// Effect name.
    pub effect: String,
    /// Its best mapping's name (`bond_weakening_d`, ...).
    pub mapping: String,
    /// What that mapping scales (`C and D`, `D only`, ...).
    pub inputs: String,
    /// Fitted law on all data.
    pub law: MoistureLaw,
    /// Magnitude at the wettest moisture of the data.
    pub wettest_magnitude: f64,
    /// The quadratic form `Q` of its fit (the lack of fit).
    pub q: f64,
    /// `-2 ln L` (the quadratic form and the surface-error Occam term).
    pub minus_2_ln_l: f64,
    /// Law parameters (2).
    pub parameters: usize,
    /// Evidence against the offsets-only baseline (2 ln scale).
    pub evidence: f64,
    /// Share of the systematic (noise-corrected) structure it explains,
    /// `(Q_N - Q) / (Q_N - df_N)`.
    pub share_explained: f64,
    /// Share of the max-load gap (with offsets) it closes, `1 - after /
    /// before` (negative: it widens the gap).
    pub max_load_gap_share: f64,
}

/// The gap between model and data. As in the paper (Figure 11), the
/// relative error is that of the mean at each measured moisture,
/// `|mean_i(y_i / Y_i) - 1|` (the ratio absorbs each sample's length),
/// averaged over the moistures.
#[derive(Debug, Clone, Serialize, Default)]
pub struct Gap {
    /// Mean over moistures of the relative error of the mean max load (fraction).
    pub mean_relative_error: f64,
    /// Mean over samples of `|y / Y - 1|` of the max load (fraction; includes the scatter).
    pub per_sample_mean_relative_error: f64,
    /// RMSE of the max load (N).
    pub rmse_n: f64,
    /// Mean relative error (of the moisture means) per response column (fraction).
    pub per_region: Vec<(String, f64)>,
    /// Systematic (noise-corrected) relative error per response column
    /// (fraction): `sqrt(max(0, mean_g[(m_g - 1)^2 - s_g^2 / n_g]))` over the
    /// moistures with at least two samples, `m_g` the mean of `y / Y`, `s_g`
    /// its sample sd. `(m_g - 1)^2` overstates the model's own error by the
    /// mean's variance `s_g^2 / n_g` on average; this removes it, so a model
    /// that is right on average scores about 0 rather than the noise floor.
    pub systematic_per_region: Vec<(String, f64)>,
    /// Mean relative error of the max load per moisture (%, fraction).
    pub per_moisture: Vec<(f64, f64)>,
    /// Noise floor of [`Gap::mean_relative_error`] (fraction): what a model
    /// that is right on average scores from the scatter of the moisture
    /// means alone, `mean_g[sqrt(2 / pi) s_g / sqrt(n_g)]` (the mean of
    /// `|N(0, s^2 / n)|`) over the moistures with at least two samples;
    /// `None` without replicates.
    pub noise_floor: Option<f64>,
}

/// A gap before that is under this many noise floors is not a gap the data
/// can show closing (see [`Diagnosis::gap_note`]).
pub const GAP_FLOORS: f64 = 2.0;

/// A 95 % interval.
#[derive(Debug, Clone, Serialize)]
pub struct Interval {
    /// Point estimate.
    pub estimate: f64,
    /// 2.5 percentile.
    pub lo: f64,
    /// 97.5 percentile.
    pub hi: f64,
}

/// The winner's parameters with bootstrap intervals.
#[derive(Debug, Clone, Serialize)]
pub struct Parameters {
    /// Threshold w0 (%).
    pub threshold_pct: Interval,
    /// Rate (1/%).
    pub rate_per_pct: Interval,
    /// Magnitude at the wettest moisture (-).
    pub wettest_magnitude: Interval,
    /// Bootstrap resamples used.
    pub resamples: usize,
}

/// The diagnosis.
#[derive(Debug, Clone, Serialize)]
pub struct Diagnosis {
    /// A library name, `none` or `undetermined`.
    pub effect: String,
    /// The named effect's mapping (`bond_weakening_d`, ...), if one is named.
    pub mapping: Option<String>,
    /// Tied candidates (for `undetermined`).
    pub tied: Vec<String>,
    /// The measurement that would separate the tied candidates.
    pub separating_measurement: Option<String>,
    /// Why (one line).
    pub reason: String,
    /// Best evidence, thresholds.
    pub evidence: serde_json::Value,
    /// The nuisance baseline: the fitted per-response offsets.
    pub offsets: Vec<Offset>,
    /// Lack of fit of the offsets-only baseline and of the leader.
    pub lack_of_fit: Vec<LackOfFit>,
    /// The rival tests of the decision.
    pub rival_tests: Vec<RivalTest>,
    /// Evidence of the slope alternative (a per-response linear moisture
    /// trend, 2 ln scale).
    pub slope_evidence: f64,
    /// Ranked candidates.
    pub candidates: Vec<Candidate>,
    /// The named effect's parameters.
    pub parameters: Option<Parameters>,
    /// Noise level per response (log sd), `null` if unknown.
    pub noise: Vec<(String, Option<f64>)>,
    /// Where they disagree.
    pub disagreement: Disagreement,
    /// Gap of the current model.
    pub gap_before: Gap,
    /// Gap of the augmented model (the named effect, or for `undetermined`
    /// the best tied candidate; equal to before for `none`).
    pub gap_after: Gap,
    /// Set when an effect is named but the max-load gap before is under
    /// [`GAP_FLOORS`] times its noise floor: the data then show no max-load
    /// gap to close, and the note names the response whose gap did close.
    pub gap_note: Option<String>,
    /// The effect the augmented model carries (the named one; for
    /// `undetermined` and `unexplained`, the leader).
    #[serde(skip)]
    pub augmented: Option<Effect>,
    /// The fitted log offset per response of the augmented model (0 where
    /// not fitted).
    #[serde(skip)]
    pub augmented_offsets: [f64; crate::discrepancy::sensitivity::NR],
    /// Per-sample residuals before/after of the max load (moisture, before, after).
    #[serde(skip)]
    pub residual_points: Vec<(f64, f64, f64)>,
}
