//! `parity.csv`: one row per EDEM point (units in the column names; opens
//! in a spreadsheet or a plotting tool).

use super::Parity;

/// The header of `parity.csv`.
pub const HEADER: &str = "point,table,run,A_N_per_m3,B_N_per_m3,C_Pa,D_Pa,E_mm,Y1_edem_mm,Y1_ours_mm,Y1_error_pct,Y2_edem_N,Y2_ours_N,Y2_ours_sd_N,Y2_error_pct,runs_ok,runs_without_peak,runs_missing";

/// The file's text.
pub(super) fn render(p: &Parity) -> String {
    let opt = |v: Option<f64>, d: usize| v.map_or(String::new(), |v| format!("{v:.d$}"));
    let mut s = String::from(HEADER);
    s.push('\n');
    for r in &p.points {
        let f = r.factors;
        s.push_str(&format!(
            "{},{},{},{:e},{:e},{:e},{:e},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.label,
            r.table,
            r.run,
            f[0],
            f[1],
            f[2],
            f[3],
            f[4],
            r.y1_edem_mm,
            opt(r.y1_mm, 4),
            opt(r.y1_error_pct, 2),
            r.y2_edem_n,
            opt(r.y2_n, 3),
            opt(r.y2_sd_n, 3),
            opt(r.y2_error_pct, 2),
            r.runs_ok,
            r.runs_without_peak,
            r.runs_missing
        ));
    }
    s
}
