//! `runs.csv`: one row per run of a study, its writer and its reader.
//!
//! The reader finds the columns by their header names (any order; extra
//! columns are ignored), so that the analysis can be redone from the file
//! (`fertibond convergence --from-runs`) and the runs of earlier studies
//! reused (`--reuse-runs`).

use serde::Serialize;

use super::error::ConvergenceError;

/// One run of the study as `runs.csv` holds it (failed runs included):
/// where it sits in the study, and its outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConvergenceRun {
    /// Packing seed.
    pub seed: u64,
    /// `base`, `dt` or `speed`.
    pub study: &'static str,
    /// Halvings applied (0: base).
    pub level: usize,
    /// Time step used (s); `None` if the run did not finish.
    pub dt_s: Option<f64>,
    /// Time-step fraction of the configuration (-).
    pub timestep_fraction: f64,
    /// Plate speed (mm/s).
    pub speed_mm_per_s: f64,
    /// Peak load Y2 (N).
    pub y2_n: Option<f64>,
    /// Travel at the peak Y1 (mm).
    pub y1_mm: Option<f64>,
    /// Whether Y2 is a peak (fracture or load drop), not the load at the cap.
    pub peak_reached: Option<bool>,
    /// Steps taken.
    pub steps: Option<u64>,
    /// Why the run stopped (`failed` for a run that errored).
    pub stop: String,
    /// Wall time (s).
    pub wall_s: f64,
    /// The error of a failed run.
    pub error: Option<String>,
}

/// The header line of `runs.csv` (with its newline).
pub const RUNS_CSV_HEADER: &str = "seed,study,level,dt_s,timestep_fraction,speed_mm_per_s,y2_n,y1_mm,peak_reached,steps,stop,wall_s,error\n";

/// The columns of `runs.csv`, in the order [`RUNS_CSV_HEADER`] writes them.
const RUNS_CSV_COLUMNS: [&str; 13] = [
    "seed",
    "study",
    "level",
    "dt_s",
    "timestep_fraction",
    "speed_mm_per_s",
    "y2_n",
    "y1_mm",
    "peak_reached",
    "steps",
    "stop",
    "wall_s",
    "error",
];

impl ConvergenceRun {
    /// This run as one `runs.csv` line (with its newline).
    pub fn csv_row(&self) -> String {
        let opt = |v: Option<f64>, p: usize| v.map_or(String::new(), |v| format!("{v:.p$e}"));
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{:.2},{}\n",
            self.seed,
            self.study,
            self.level,
            opt(self.dt_s, 6),
            self.timestep_fraction,
            self.speed_mm_per_s,
            self.y2_n.map_or(String::new(), |v| format!("{v}")),
            self.y1_mm.map_or(String::new(), |v| format!("{v}")),
            self.peak_reached.map_or(String::new(), |v| v.to_string()),
            self.steps.map_or(String::new(), |v| v.to_string()),
            self.stop,
            self.wall_s,
            self.error
                .as_deref()
                .map_or(String::new(), |e| format!("\"{}\"", e.replace('"', "'"))),
        )
    }
}

fn bad(line: usize, msg: String) -> ConvergenceError {
    ConvergenceError::RunsFile { line, msg }
}

/// The position of each of [`RUNS_CSV_COLUMNS`] in `header`; each must
/// appear once.
fn column_positions(header: &csv::StringRecord) -> Result<[usize; 13], ConvergenceError> {
    let names: Vec<&str> = header
        .iter()
        .map(|h| h.trim().trim_start_matches('\u{feff}'))
        .collect();
    let mut col = [0usize; 13];
    for (slot, want) in col.iter_mut().zip(RUNS_CSV_COLUMNS) {
        let mut at = names.iter().enumerate().filter(|(_, n)| **n == want);
        *slot = match (at.next(), at.next()) {
            (Some((i, _)), None) => i,
            (None, _) => {
                return Err(bad(
                    1,
                    format!(
                        "missing column `{want}` (header: {}; expected: {})",
                        names.join(","),
                        RUNS_CSV_COLUMNS.join(",")
                    ),
                ))
            }
            (Some(_), Some(_)) => return Err(bad(1, format!("column `{want}` appears twice"))),
        };
    }
    Ok(col)
}

/// The cells of one data row of `runs.csv`, by column name.
struct Row<'a> {
    rec: &'a csv::StringRecord,
    col: &'a [usize; 13],
    line: usize,
}

impl Row<'_> {
    /// The trimmed cell of column `name` (one of [`RUNS_CSV_COLUMNS`]).
    fn field(&self, name: &str) -> &str {
        let c = RUNS_CSV_COLUMNS.iter().position(|&n| n == name);
        c.and_then(|c| self.rec.get(self.col[c]))
            .unwrap_or("")
            .trim()
    }

    /// The cell of column `name` as a `T`; `None` when empty.
    fn num<T: std::str::FromStr>(&self, name: &str) -> Result<Option<T>, ConvergenceError> {
        let s = self.field(name);
        if s.is_empty() {
            return Ok(None);
        }
        s.parse()
            .map(Some)
            .map_err(|_| bad(self.line, format!("`{name}` = {s:?} is not a number")))
    }

    /// The cell of column `name` as a real number: finite, and > 0 where
    /// `positive`.
    fn real(&self, name: &str, positive: bool) -> Result<Option<f64>, ConvergenceError> {
        match self.num::<f64>(name)? {
            Some(x) if !x.is_finite() => Err(bad(
                self.line,
                format!("`{name}` = {:?} is not finite", self.field(name)),
            )),
            Some(x) if positive && x <= 0.0 => Err(bad(
                self.line,
                format!("`{name}` = {:?} must be > 0", self.field(name)),
            )),
            v => Ok(v),
        }
    }

    /// A cell of column `name` that must not be empty.
    fn need<T>(&self, v: Option<T>, name: &str) -> Result<T, ConvergenceError> {
        v.ok_or_else(|| bad(self.line, format!("`{name}` is empty")))
    }

    fn run(&self) -> Result<ConvergenceRun, ConvergenceError> {
        let study = match self.field("study") {
            "base" => "base",
            "dt" => "dt",
            "speed" => "speed",
            other => {
                return Err(bad(
                    self.line,
                    format!("`study` = {other:?}: base, dt or speed"),
                ))
            }
        };
        let peak_reached = match self.field("peak_reached") {
            "" => None,
            "true" => Some(true),
            "false" => Some(false),
            other => return Err(bad(self.line, format!("`peak_reached` = {other:?}"))),
        };
        Ok(ConvergenceRun {
            seed: self.need(self.num("seed")?, "seed")?,
            study,
            level: self.need(self.num("level")?, "level")?,
            dt_s: self.real("dt_s", true)?,
            timestep_fraction: self
                .need(self.real("timestep_fraction", true)?, "timestep_fraction")?,
            speed_mm_per_s: self.need(self.real("speed_mm_per_s", true)?, "speed_mm_per_s")?,
            y2_n: self.real("y2_n", true)?,
            y1_mm: self.real("y1_mm", false)?,
            peak_reached,
            steps: self.num("steps")?,
            stop: self.field("stop").to_string(),
            wall_s: self.real("wall_s", false)?.unwrap_or(0.0),
            error: Some(self.field("error").to_string()).filter(|e| !e.is_empty()),
        })
    }
}

/// Parses a `runs.csv` written by [`super::StudyResult::runs_csv`], whatever
/// study it came from (no check against a plan). Columns are found by their
/// header names (any order; extra columns are ignored; each of
/// [`RUNS_CSV_HEADER`]'s columns must appear once). Numbers must be finite;
/// a time step, time-step fraction or plate speed must be > 0, and so must a
/// peak load `y2_n` where one is given.
pub fn parse_runs_csv(text: &str) -> Result<Vec<ConvergenceRun>, ConvergenceError> {
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let header = rd.headers().map_err(|e| bad(1, e.to_string()))?.clone();
    let col = column_positions(&header)?;
    let mut out = Vec::new();
    let lines = crate::csv_lines::LineIndex::new(text.as_bytes(), None);
    for (k, row) in rd.records().enumerate() {
        let pos = match &row {
            Ok(r) => r.position(),
            Err(e) => e.position(),
        };
        let line = pos.map_or(k + 2, |p| lines.line(p) as usize);
        let rec = row.map_err(|e| bad(line, crate::csv_lines::error_message(&e)))?;
        out.push(
            Row {
                rec: &rec,
                col: &col,
                line,
            }
            .run()?,
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const RUNS: &str = "seed,study,level,dt_s,timestep_fraction,speed_mm_per_s,y2_n,y1_mm,peak_reached,steps,stop,wall_s,error
1,base,0,3.618991e-7,0.05,50,24.5,0.75,true,2763,fractured,1.09,
1,dt,1,1.809496e-7,0.025,50,,,,,failed,0.99,\"it broke\"
";

    /// `RUNS` with its columns in another order (and one extra column).
    fn reordered() -> String {
        let order = [12, 7, 6, 0, 1, 2, 3, 4, 5, 8, 9, 10, 11];
        let mut out = String::from("note,");
        for (k, line) in RUNS.lines().enumerate() {
            let mut rd = csv::ReaderBuilder::new()
                .has_headers(false)
                .from_reader(line.as_bytes());
            let rec = rd.records().next().unwrap().unwrap();
            let fields: Vec<String> = order
                .iter()
                .map(|&i| {
                    let f = rec.get(i).unwrap();
                    if f.contains(' ') {
                        format!("\"{f}\"")
                    } else {
                        f.to_string()
                    }
                })
                .collect();
            if k > 0 {
                out.push_str("x,");
            }
            out.push_str(&fields.join(","));
            out.push('\n');
        }
        out
    }

    fn refusal(text: &str) -> (usize, String) {
        match parse_runs_csv(text) {
            Err(ConvergenceError::RunsFile { line, msg }) => (line, msg),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn runs_csv_columns_are_read_by_name() {
        let a = parse_runs_csv(RUNS).unwrap();
        assert_eq!(a[0].y2_n, Some(24.5));
        assert_eq!(a[0].y1_mm, Some(0.75));
        assert_eq!(a[1].error.as_deref(), Some("it broke"));
        let text = reordered();
        assert!(text.starts_with("note,error,y1_mm,y2_n,seed"), "{text}");
        assert_eq!(parse_runs_csv(&text).unwrap(), a);
        // Swapped names are swapped values, not ignored.
        let swapped = RUNS.replacen("y2_n,y1_mm", "y1_mm,y2_n", 1);
        let s = parse_runs_csv(&swapped).unwrap();
        assert_eq!((s[0].y2_n, s[0].y1_mm), (Some(0.75), Some(24.5)));
    }

    #[test]
    fn runs_csv_refuses_missing_columns_and_bad_loads() {
        let (line, msg) = refusal(&RUNS.replacen("y2_n", "peak_n", 1));
        assert_eq!(line, 1);
        assert!(msg.contains("missing column `y2_n`"), "{msg}");
        let (line, msg) = refusal(&RUNS.replacen("y1_mm", "y2_n", 1));
        assert_eq!(line, 1);
        assert!(msg.contains("`y2_n` appears twice"), "{msg}");
        for (bad, why) in [
            ("NaN", "not finite"),
            ("inf", "not finite"),
            ("-5", "must be > 0"),
            ("0", "must be > 0"),
            ("-0", "must be > 0"),
        ] {
            let text = RUNS.replacen(",24.5,", &format!(",{bad},"), 1);
            let (line, msg) = refusal(&text);
            assert_eq!(line, 2, "{bad}");
            assert!(msg.contains("`y2_n`") && msg.contains(why), "{bad}: {msg}");
        }
        let (line, msg) = refusal(&RUNS.replacen(",50,,", ",NaN,,", 1));
        assert_eq!(line, 3);
        assert!(msg.contains("`speed_mm_per_s`"), "{msg}");
    }
}
