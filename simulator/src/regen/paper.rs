//! The paper's side of the report's comparison, from
//! `data/paper-simulation/`: its Table 4 and Table 7 runs refitted with the
//! same fit engine (so signs and R² are compared like with like: the
//! first-order model of Y2 on A..E, and the full quadratic of Y2 on A, B, D,
//! E), Table 5's printed p values, and Tables 6 and 9 as printed. A table
//! that is missing or does not parse leaves its cells empty (`-`) in the
//! report.

use std::path::Path;

use fertibond_predictor::Term;

use super::result::FACTORS;
use crate::fit::{self, FitSettings, FittedModel, ModelKind};

/// The paper's significant factors for Y2 (Table 5).
pub const PAPER_SIGNIFICANT_Y2: [&str; 4] = ["A", "B", "D", "E"];
/// The paper's mean validation error (Fig. 11), %.
pub const PAPER_MEAN_ERROR_PCT: f64 = 1.98;

pub use crate::paper::PrintedTable;

/// The paper's numbers the report sets beside ours.
#[derive(Debug, Clone)]
pub struct PaperTables {
    /// Table 4 refitted: the coded first-order coefficient of Y2 per factor
    /// A..E (N per coded unit).
    pub screening_y2_coded: Option<[f64; 5]>,
    /// Table 5 as printed: the p value of Y2 per factor A..E.
    pub screening_y2_p: [Option<String>; 5],
    /// Table 6 as printed.
    pub ascent: Option<PrintedTable>,
    /// Table 7 refitted: the full quadratic of Y2 in A, B, D, E.
    pub bbd_y2_full: Option<FittedModel>,
    /// Table 9 as printed (the solver's parameters per moisture).
    pub parameters: Option<PrintedTable>,
}

impl PaperTables {
    /// Reads and refits the tables under `data_dir/paper-simulation/`.
    pub fn read(data_dir: &Path) -> Self {
        let dir = data_dir.join("paper-simulation");
        let pb = fit::fit_csv_full(
            &dir.join("table4_pb_runs.csv"),
            "Y2",
            &FACTORS,
            &FitSettings::new(ModelKind::Linear),
        )
        .ok();
        let t5 = PrintedTable::read(&dir.join("table5_pb_anova_paper.csv"));
        let screening_y2_p = FACTORS.map(|name| {
            let t5 = t5.as_ref()?;
            let row = t5
                .rows
                .iter()
                .find(|r| r.first().map(String::as_str) == Some(name))?;
            t5.cell(row, "Y2_p").map(str::to_string)
        });
        PaperTables {
            screening_y2_coded: pb.map(|m| std::array::from_fn(|i| m.coded(Term::Linear(i as u8)))),
            screening_y2_p,
            ascent: PrintedTable::read(&dir.join("table6_steepest_ascent.csv")),
            bbd_y2_full: fit::fit_csv_full(
                &dir.join("table7_bbd_runs.csv"),
                "Y2",
                &["A", "B", "D", "E"],
                &FitSettings::new(ModelKind::Quadratic),
            )
            .ok(),
            parameters: PrintedTable::read(&dir.join("table9_solver_parameters.csv")),
        }
    }

    /// Table 9's A, B, D, E as printed at `moisture_pct` (`-` for a missing
    /// cell), if the table has that moisture.
    pub fn parameters_at(&self, moisture_pct: f64) -> Option<[String; 4]> {
        let t9 = self.parameters.as_ref()?;
        let row = t9.rows.iter().find(|r| {
            t9.cell(r, "moisture_content_pct")
                .and_then(|s| s.parse::<f64>().ok())
                == Some(moisture_pct)
        })?;
        Some(
            ["A_N_per_m3", "B_N_per_m3", "D_Pa", "E_mm"]
                .map(|c| t9.cell(row, c).unwrap_or("-").to_string()),
        )
    }
}
