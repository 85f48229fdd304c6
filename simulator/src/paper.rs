//! The paper's own EDEM runs as data: the parameter points and responses
//! of Ke et al. (2026) Tables 4 (Plackett-Burman, A..E), 6 (steepest
//! ascent, A, B, D, E) and 7 (Box-Behnken, A, B, D, E), from
//! `data/paper-simulation/` (units in the column names).
//!
//! Tables 6 and 7 do not vary C: the paper holds it at 20 MPa (section 3.2,
//! "C is set to 20 MPa"), [`C_OF_TABLES_6_AND_7_PA`]. Files are read by the
//! crate's one CSV layer ([`crate::measured`]'s rules: columns by name,
//! line-numbered errors, any line ending).

use std::path::Path;

use crate::measured::error::{field_error, read_text};
use crate::measured::table::Table;
use crate::measured::MeasuredError;

/// C of Tables 6 and 7 (Pa): held at 20 MPa (section 3.2).
pub const C_OF_TABLES_6_AND_7_PA: f64 = 2.0e7;

/// The tables that hold EDEM runs.
pub const EDEM_TABLES: [u8; 3] = [4, 6, 7];

/// One EDEM run of the paper: its table, run number, bonding parameters
/// and the responses EDEM gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdemRun {
    /// Table 4, 6 or 7.
    pub table: u8,
    /// Run number within the table (1-based, as printed).
    pub run: u32,
    /// A, B (N/m^3), C, D (Pa), E (mm).
    pub factors: [f64; 5],
    /// Y1, EDEM's displacement at the maximum load (mm).
    pub y1_mm: f64,
    /// Y2, EDEM's maximum load (N).
    pub y2_n: f64,
}

impl EdemRun {
    /// A short label, `t4-01`.
    pub fn label(&self) -> String {
        format!("t{}-{:02}", self.table, self.run)
    }
}

/// The file of table `t` under `data_dir/paper-simulation/`.
fn file_of(t: u8) -> Option<&'static str> {
    match t {
        4 => Some("table4_pb_runs.csv"),
        6 => Some("table6_steepest_ascent.csv"),
        7 => Some("table7_bbd_runs.csv"),
        _ => None,
    }
}

/// Reads the EDEM runs of `tables` (each of [`EDEM_TABLES`]) from
/// `data_dir/paper-simulation/`, in table then run order.
pub fn edem_runs(data_dir: &Path, tables: &[u8]) -> Result<Vec<EdemRun>, MeasuredError> {
    let mut out = Vec::new();
    for &t in tables {
        let name = file_of(t).ok_or_else(|| {
            field_error(
                data_dir,
                0,
                "",
                format!("table {t} holds no EDEM runs (the paper's are Tables 4, 6 and 7)"),
            )
        })?;
        let path = data_dir.join("paper-simulation").join(name);
        out.extend(read_table(&path, t)?);
    }
    Ok(out)
}

/// The runs of one table file.
fn read_table(path: &Path, table: u8) -> Result<Vec<EdemRun>, MeasuredError> {
    let t = Table::parse(path, &read_text(path)?)?;
    let col = |name: &str| t.required(path, name);
    let cols = [
        col("A_N_per_m3")?,
        col("B_N_per_m3")?,
        t.column("C_Pa").unwrap_or(usize::MAX),
        col("D_Pa")?,
        col("E_mm")?,
    ];
    let (c_run, c_y1, c_y2) = (col("run")?, col("Y1_displacement_mm")?, col("Y2_load_N")?);
    let names = ["A_N_per_m3", "B_N_per_m3", "C_Pa", "D_Pa", "E_mm"];
    let mut out = Vec::new();
    for row in &t.rows {
        let num = |k: usize, name: &str| -> Result<f64, MeasuredError> {
            let s = row.fields.get(k).map(String::as_str).unwrap_or("");
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| {
                    field_error(
                        path,
                        row.line,
                        name,
                        format!("{s:?} is not a positive number"),
                    )
                })
        };
        let mut factors = [0.0; 5];
        for (i, (&k, name)) in cols.iter().zip(names).enumerate() {
            factors[i] = if k == usize::MAX {
                C_OF_TABLES_6_AND_7_PA
            } else {
                num(k, name)?
            };
        }
        let run = num(c_run, "run")?;
        if run.fract() != 0.0 || run > u32::MAX as f64 {
            return Err(field_error(
                path,
                row.line,
                "run",
                format!("{run} is not a run number"),
            ));
        }
        out.push(EdemRun {
            table,
            run: run as u32,
            factors,
            y1_mm: num(c_y1, "Y1_displacement_mm")?,
            y2_n: num(c_y2, "Y2_load_N")?,
        });
    }
    Ok(out)
}

/// A CSV table as printed: its header and its rows of trimmed cells.
#[derive(Debug, Clone, PartialEq)]
pub struct PrintedTable {
    /// Column names.
    pub header: Vec<String>,
    /// Rows (those that parse as CSV records).
    pub rows: Vec<Vec<String>>,
}

impl PrintedTable {
    /// Reads `path`; `None` if it cannot be read or has no header.
    pub fn read(path: &Path) -> Option<Self> {
        let text = std::fs::read_to_string(path).ok()?;
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header = rdr.headers().ok()?.iter().map(str::to_string).collect();
        let rows = rdr
            .records()
            .flatten()
            .map(|r| r.iter().map(str::to_string).collect())
            .collect();
        Some(PrintedTable { header, rows })
    }

    /// The cell of `row` in column `name`.
    pub fn cell<'a>(&self, row: &'a [String], name: &str) -> Option<&'a str> {
        let i = self.header.iter().position(|c| c == name)?;
        row.get(i).map(String::as_str)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_tables_hold_47_runs() {
        let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data");
        let runs = edem_runs(&data, &EDEM_TABLES).unwrap();
        assert_eq!(runs.len(), 12 + 6 + 29);
        let first = runs[0];
        assert_eq!(
            (first.table, first.run, first.label()),
            (4, 1, "t4-01".into())
        );
        assert_eq!(first.factors, [2.24e10, 3.20e10, 2.40e7, 3.60e6, 0.36]);
        let t6 = runs.iter().find(|r| r.table == 6).unwrap();
        assert_eq!(t6.factors[2], C_OF_TABLES_6_AND_7_PA);
        assert!(edem_runs(&data, &[5]).is_err());
    }
}
