//! What a regeneration starts from, read and checked before any run: the
//! measured loads and the steepest-ascent target among them, the material
//! and its contact coefficients, and Table 3's factor levels
//! ([`super::levels`]).

use std::path::{Path, PathBuf};

use super::error::RegenError;
use super::levels::{read_levels, FactorLevels};
use super::options::{RegenOptions, TARGET_MOISTURE_TOL_PCT};
use crate::measured::{ContactChoice, MaterialFile, MeasuredSet, MoistureLevel};

/// The inputs of a regeneration, read and checked before any simulation.
pub(crate) struct Sources {
    /// The measured-data file.
    pub measured_path: PathBuf,
    /// The measured samples.
    pub measured: MeasuredSet,
    /// Their moisture levels (mean load per moisture), in the reader's order.
    pub moisture_levels: Vec<MoistureLevel>,
    /// The level whose mean load is the steepest-ascent target.
    pub target: MoistureLevel,
    /// The pellet material.
    pub material: MaterialFile,
    /// Its name in the report (file, or the default tables).
    pub material_file: String,
    /// The contact coefficients of every run.
    pub choice: ContactChoice,
    /// Table 3's levels.
    pub levels: FactorLevels,
}

impl Sources {
    /// Reads the measured data, the material and Table 3, and checks the
    /// target moisture and the sphere radius against them.
    pub fn load(opts: &RegenOptions) -> Result<Self, RegenError> {
        let measured_path = opts.measured_path();
        let measured = MeasuredSet::read(&measured_path)?;
        let moisture_levels = measured.levels();
        let target = target_level(&moisture_levels, opts.target_moisture_pct, &measured_path)?;
        let (material, material_file) = load_material(&opts.data_dir, opts.material.as_deref())?;
        let choice = material.choice(Path::new(&material_file))?;
        let levels = read_levels(&opts.data_dir)?;
        if levels.hi[4] > opts.resolution.sphere_radius_mm {
            return Err(RegenError::Setting {
                name: "sphere_radius_mm",
                value: opts.resolution.sphere_radius_mm.to_string(),
                why: "must be at least the largest bond radius E of Table 3".into(),
            });
        }
        Ok(Sources {
            measured_path,
            measured,
            moisture_levels,
            target,
            material,
            material_file,
            choice,
            levels,
        })
    }
}

/// The measured level nearest `target_pct` (`--target-moisture`), which
/// must lie within [`TARGET_MOISTURE_TOL_PCT`] of it.
fn target_level(
    levels: &[MoistureLevel],
    target_pct: f64,
    measured_path: &Path,
) -> Result<MoistureLevel, RegenError> {
    let nearest = levels.iter().min_by(|a, b| {
        (a.moisture_content_pct - target_pct)
            .abs()
            .total_cmp(&(b.moisture_content_pct - target_pct).abs())
    });
    // (written so that a NaN target fails too)
    if let Some(l) =
        nearest.filter(|l| (l.moisture_content_pct - target_pct).abs() <= TARGET_MOISTURE_TOL_PCT)
    {
        return Ok(*l);
    }
    let listed: Vec<String> = levels
        .iter()
        .map(|l| format!("{}", l.moisture_content_pct))
        .collect();
    Err(RegenError::Setting {
        name: "target_moisture",
        value: target_pct.to_string(),
        why: format!(
            "must name a measured moisture level of {} to {TARGET_MOISTURE_TOL_PCT} % (levels: {} %)",
            measured_path.display(),
            listed.join(", ")
        ),
    })
}

/// The material: `--material`, else Tables 1 and 2 under `data/`; with the
/// name the report gives it.
pub(crate) fn load_material(
    data_dir: &Path,
    material: Option<&Path>,
) -> Result<(MaterialFile, String), RegenError> {
    Ok(match material {
        Some(p) => (MaterialFile::read(p)?, p.display().to_string()),
        None => (
            MaterialFile::from_data_dir(data_dir)?,
            "data/measured/table1_intrinsic.csv + table2_contact_ranges.csv".into(),
        ),
    })
}
