//! Experimental designs in coded units, factor coding, randomised run order
//! and steepest-ascent paths.
//!
//! - [`plackett_burman`]: two-level screening designs of N = 8, 12, 16, 20
//!   and 24 runs, built cyclically from the generators of Plackett & Burman
//!   (1946) (N − 1 cyclic shifts of the generator row plus a row of all −1).
//!   Columns beyond the named factors are dummies (the paper's 12-run design
//!   holds five factors and six dummies).
//! - [`box_behnken`]: three-level designs for 3 to 7 factors (Box & Behnken
//!   1960): a 2² factorial on every pair of factors (k = 3, 4, 5), a 2³
//!   factorial on the blocks of a balanced incomplete block design (k = 6,
//!   7), all other factors at 0, plus `n_c` centre points.
//! - [`central_composite`]: a full 2^k factorial, 2k axial points at ±α and
//!   `n_c` centre points; face-centred (α = 1) or rotatable (α = F^(1/4) with
//!   F = 2^k factorial runs, the condition for rotatability).
//! - [`steepest`]: the textbook path of steepest ascent (steps proportional
//!   to the first-order coefficients in coded units) and the paper's
//!   chosen-step-per-factor path, in coded and actual units.
//!
//! Coding is the predictor's [`FactorCoding`]: `coded = (actual − center) /
//! half_range` with `[low, high] ↦ [−1, +1]`.
//!
//! Sources: Montgomery, *Design and Analysis of Experiments*, 8th ed.,
//! §8.7.2 (Plackett-Burman), §11.2 (steepest ascent), §11.4 (CCD, BBD);
//! Box & Behnken (1960) *Technometrics* 2:455-475.
//!
//! [`FactorCoding`]: fertibond_predictor::FactorCoding

mod bbd;
mod ccd;
mod design;
mod pb;
pub mod steepest;

pub use bbd::box_behnken;
pub use ccd::{central_composite, CcdAlpha};
pub use design::{check_unique_columns, format_value, tidy, Design, DesignError, DesignFactor};
pub use pb::{plackett_burman, PB_RUNS};

/// The most centre points a design accepts (a guard against absurd sizes).
pub const MAX_CENTER_POINTS: usize = 10_000;

/// The most steps a steepest-ascent path accepts.
pub const MAX_PATH_STEPS: usize = 100_000;

fn check_centre(kind: &'static str, n: usize) -> Result<(), DesignError> {
    if n > MAX_CENTER_POINTS {
        return Err(DesignError::Unsupported {
            kind,
            why: format!("{n} centre points: at most {MAX_CENTER_POINTS}"),
        });
    }
    Ok(())
}
