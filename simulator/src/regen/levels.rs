//! Table 3's levels of the five screening factors,
//! `data/paper-simulation/table3_pb_levels.csv`: one row per level with
//! columns `level` (-1 or +1), `A_N_per_m3`, `B_N_per_m3`, `C_Pa`, `D_Pa`,
//! `E_mm` (more columns are ignored). Every factor needs a -1 and a +1 row
//! with `0 < low < high`; errors name the file, the column and, for a bad
//! cell, its line.

use std::path::Path;

use super::error::{bad_field, RegenError};
use super::result::Factor5;
use crate::measured::MeasuredError as InputError;

/// Table 3's levels of the screening factors A..E.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FactorLevels {
    /// Low (-1) level of each factor.
    pub lo: Factor5,
    /// High (+1) level of each factor.
    pub hi: Factor5,
}

impl FactorLevels {
    /// The centre of the screening box.
    pub fn mid(&self) -> Factor5 {
        std::array::from_fn(|k| 0.5 * (self.lo[k] + self.hi[k]))
    }
}

/// Reads Table 3's low (-1) and high (+1) levels of A..E from
/// `data/paper-simulation/table3_pb_levels.csv`.
pub(crate) fn read_levels(data_dir: &Path) -> Result<FactorLevels, RegenError> {
    let path = data_dir.join("paper-simulation/table3_pb_levels.csv");
    let text = std::fs::read_to_string(&path).map_err(|source| InputError::Io {
        path: path.clone(),
        source,
    })?;
    let mut lo = [f64::NAN; 5];
    let mut hi = [f64::NAN; 5];
    let cols = ["A_N_per_m3", "B_N_per_m3", "C_Pa", "D_Pa", "E_mm"];
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let lines = crate::csv_lines::LineIndex::new(text.as_bytes(), None);
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| bad_field(&path, 1, "header", &e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let msg = crate::csv_lines::error_message(&e);
            bad_field(&path, lines.error_line(&e), "row", &msg)
        })?;
        let line = rec.position().map_or(0, |p| lines.line(p));
        let get = |name: &str| -> Result<f64, RegenError> {
            let i = header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| bad_field(&path, 1, name, "missing column"))?;
            let s = rec.get(i).unwrap_or("");
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad_field(&path, line, name, &format!("{s:?} is not a number")))
        };
        let level = get("level")?;
        let target = if level < 0.0 { &mut lo } else { &mut hi };
        for (k, c) in cols.iter().enumerate() {
            target[k] = get(c)?;
        }
    }
    for k in 0..5 {
        if !(lo[k].is_finite() && hi[k].is_finite() && lo[k] > 0.0 && hi[k] > lo[k]) {
            return Err(bad_field(
                &path,
                0,
                cols[k],
                "needs a -1 and a +1 row with 0 < low < high",
            ));
        }
    }
    Ok(FactorLevels { lo, hi })
}
