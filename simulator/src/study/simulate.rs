//! One compression run as `fertibond simulate` makes it, beyond the
//! engine's own test: the seeded perturbation of a sensitivity study, the
//! check that the loading is quasi-static, and the run's output files.

use std::path::{Path, PathBuf};

use super::curve_figures;
use crate::dem::{CompressionConfig, CompressionResult, DemError, Pellet};

/// Above this fraction of the pellet's bar-wave speed the plate speed is
/// warned about (a rule of thumb: quasi-static loading keeps the plate far
/// slower than the waves that equilibrate the pellet).
pub const QUASI_STATIC_WAVE_FRACTION: f64 = 0.01;

/// The largest perturbation amplitude, as a fraction of the smallest
/// sphere radius.
pub const MAX_PERTURBATION_OF_RADIUS: f64 = 1e-3;

/// Errors of a run's extras and outputs.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// The perturbation amplitude is out of range.
    #[error("--perturb-positions-m = {amp}: must lie in [0, {limit:e}] m (1e-3 of the smallest sphere radius)")]
    Perturbation {
        /// The amplitude given (m).
        amp: f64,
        /// The largest allowed (m).
        limit: f64,
    },
    /// The engine could not write its curve.
    #[error(transparent)]
    Dem(#[from] DemError),
    /// An output file could not be written.
    #[error("writing {}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The summary could not be serialised.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

/// Adds a seeded uniform displacement in `[-amp, amp]` (m) to each
/// coordinate of each sphere centre (ChaCha8 stream of `seed`), before the
/// bonds and plates are set up; `amp` may be at most
/// [`MAX_PERTURBATION_OF_RADIUS`] of the smallest sphere radius.
pub fn perturb_positions(pellet: &mut Pellet, amp: f64, seed: u64) -> Result<(), SimulateError> {
    use rand::{Rng, SeedableRng};
    let rmin = pellet.particles.min_radius();
    let limit = MAX_PERTURBATION_OF_RADIUS * rmin;
    if !(amp.is_finite() && amp >= 0.0 && amp <= limit) {
        return Err(SimulateError::Perturbation { amp, limit });
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for x in pellet.particles.pos.iter_mut() {
        for c in x.iter_mut() {
            *c += rng.gen_range(-amp..=amp);
        }
    }
    Ok(())
}

/// The warning for a plate speed above [`QUASI_STATIC_WAVE_FRACTION`] of
/// the pellet's bar-wave speed `sqrt(E / rho)` (`rho` the particle density,
/// kg/m^3), at which the test is an impact, not quasi-static; `None` below.
pub fn impact_warning(cfg: &CompressionConfig, particle_density_kg_per_m3: f64) -> Option<String> {
    let wave_m_per_s = (cfg.contact.pellet.youngs_modulus_pa / particle_density_kg_per_m3).sqrt();
    let plate_m_per_s = 1e-3 * cfg.loading.plate_speed_mm_per_s;
    if plate_m_per_s <= QUASI_STATIC_WAVE_FRACTION * wave_m_per_s {
        return None;
    }
    let default_speed = CompressionConfig::default().loading.plate_speed_mm_per_s;
    Some(format!(
        "loading.plate_speed_mm_per_s = {} is {:.1} % of the pellet's bar-wave speed ({:.0} m/s): above {} % the test is an impact, not quasi-static (the default {default_speed} mm/s is {:.3} %)",
        cfg.loading.plate_speed_mm_per_s,
        100.0 * plate_m_per_s / wave_m_per_s,
        wave_m_per_s,
        100.0 * QUASI_STATIC_WAVE_FRACTION,
        100.0 * 1e-3 * default_speed / wave_m_per_s
    ))
}

/// Writes a run's files into `dir`: `curve.csv`, the figures `curve.svg`,
/// `bonds.svg` and `energy.svg` ([`curve_figures`]) and `summary.json`
/// (of the run's configuration `cfg`).
pub fn write_outputs(
    dir: &Path,
    result: &CompressionResult,
    cfg: &CompressionConfig,
) -> Result<(), SimulateError> {
    result.write_curve_csv(&dir.join("curve.csv"))?;
    for (name, svg) in [
        ("curve.svg", curve_figures::load_svg(result)),
        ("bonds.svg", curve_figures::bonds_svg(result)),
        ("energy.svg", curve_figures::energy_svg(result)),
    ] {
        let path = dir.join(name);
        crate::plot::save(&path, &svg).map_err(|source| SimulateError::Write { path, source })?;
    }
    let summary = serde_json::to_string_pretty(&result.summary_json(cfg))?;
    let path = dir.join("summary.json");
    std::fs::write(&path, summary).map_err(|source| SimulateError::Write { path, source })
}
