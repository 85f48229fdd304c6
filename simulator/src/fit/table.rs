//! Reading a run table: a CSV file with a header row, one run per line.
//!
//! A requested name `N` matches the column named exactly `N`, or else the
//! single column whose name starts with `N_` (so factor `A` finds
//! `A_N_per_m3` and response `Y2` finds `Y2_load_N`). Cells are trimmed and
//! parsed as `f64`; empty, non-numeric and non-finite cells are errors that
//! name the file, the 1-based line and the column. Other columns are ignored.
//! Lines that start with `#` are comments (a design's seed line) and are
//! skipped; line numbers count every line, comments and blank lines
//! included, for LF and CRLF files alike ([`crate::csv_lines`]).

use std::path::{Path, PathBuf};

use super::error::FitError;
use crate::csv_lines::LineIndex;

/// The runs of an experiment: factor settings in actual units and one
/// response, with where each value came from.
#[derive(Debug, Clone, PartialEq)]
pub struct RunData {
    /// Where the data came from (`<memory>` for in-memory data).
    pub source: PathBuf,
    /// The factor names, as requested (e.g. `A`).
    pub factor_names: Vec<String>,
    /// The column each factor was read from (e.g. `A_N_per_m3`).
    pub factor_columns: Vec<String>,
    /// The response column (e.g. `Y2_load_N`).
    pub response_column: String,
    /// Factor settings, one row per run, actual units.
    pub x: Vec<Vec<f64>>,
    /// The response, one value per run.
    pub y: Vec<f64>,
    /// The 1-based file line of each run (0 for in-memory data).
    pub lines: Vec<u64>,
}

impl RunData {
    /// In-memory runs: `x[run][factor]` in actual units, `y[run]`. The
    /// factor columns are named after the factors.
    pub fn from_rows(
        factor_names: &[&str],
        response: &str,
        x: Vec<Vec<f64>>,
        y: Vec<f64>,
    ) -> Result<Self, FitError> {
        if x.len() != y.len() {
            return Err(FitError::InvalidModel(format!(
                "{} factor rows but {} responses",
                x.len(),
                y.len()
            )));
        }
        for (r, row) in x.iter().enumerate() {
            if row.len() != factor_names.len() {
                return Err(FitError::InvalidModel(format!(
                    "run {} has {} factor values, expected {}",
                    r + 1,
                    row.len(),
                    factor_names.len()
                )));
            }
            for (v, name) in row.iter().zip(factor_names) {
                if !v.is_finite() {
                    return Err(FitError::NonFinite {
                        path: PathBuf::from("<memory>"),
                        line: r as u64 + 1,
                        column: (*name).to_string(),
                        value: v.to_string(),
                    });
                }
            }
            if !y[r].is_finite() {
                return Err(FitError::NonFinite {
                    path: PathBuf::from("<memory>"),
                    line: r as u64 + 1,
                    column: response.to_string(),
                    value: y[r].to_string(),
                });
            }
        }
        Ok(Self {
            source: PathBuf::from("<memory>"),
            factor_names: factor_names.iter().map(|s| s.to_string()).collect(),
            factor_columns: factor_names.iter().map(|s| s.to_string()).collect(),
            response_column: response.to_string(),
            lines: (1..=y.len() as u64).collect(),
            x,
            y,
        })
    }

    /// Checks the invariants that the constructors establish (the fields are
    /// public, so a hand-built value may break them): one column name per
    /// factor, one row of factor values per response, one line per run, all
    /// values finite.
    pub fn validate(&self) -> Result<(), FitError> {
        let k = self.factor_names.len();
        let bad = |m: String| {
            Err(FitError::InvalidModel(format!(
                "{}: {m}",
                self.source.display()
            )))
        };
        if self.factor_columns.len() != k {
            return bad(format!(
                "{} factor names but {} factor columns",
                k,
                self.factor_columns.len()
            ));
        }
        if self.x.len() != self.y.len() || self.lines.len() != self.y.len() {
            return bad(format!(
                "{} factor rows, {} responses and {} line numbers",
                self.x.len(),
                self.y.len(),
                self.lines.len()
            ));
        }
        for (r, row) in self.x.iter().enumerate() {
            let line = self.lines[r];
            if row.len() != k {
                return bad(format!(
                    "line {line}: {} factor values, expected {k}",
                    row.len()
                ));
            }
            if let Some((f, v)) = row.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(FitError::NonFinite {
                    path: self.source.clone(),
                    line,
                    column: self.factor_columns[f].clone(),
                    value: v.to_string(),
                });
            }
            if !self.y[r].is_finite() {
                return Err(FitError::NonFinite {
                    path: self.source.clone(),
                    line,
                    column: self.response_column.clone(),
                    value: self.y[r].to_string(),
                });
            }
        }
        Ok(())
    }

    /// The number of runs.
    pub fn runs(&self) -> usize {
        self.y.len()
    }

    /// Reads `factors` and `response` from the CSV file at `path`.
    pub fn read_csv(path: &Path, response: &str, factors: &[&str]) -> Result<Self, FitError> {
        let text = std::fs::read(path).map_err(|source| FitError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse_csv(path, &text, response, factors)
    }

    /// Parses CSV `bytes` (reported as coming from `path`).
    pub fn parse_csv(
        path: &Path,
        bytes: &[u8],
        response: &str,
        factors: &[&str],
    ) -> Result<Self, FitError> {
        // Line numbers from the records' byte offsets: `csv`'s own line
        // count is one short on CRLF files and skips blank lines.
        let index = LineIndex::new(bytes, Some(b'#'));
        let csv_err = |e: csv::Error| FitError::Csv {
            path: path.to_path_buf(),
            line: index.error_line(&e),
            message: crate::csv_lines::error_message(&e),
        };
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(bytes);
        let header: Vec<String> = rdr
            .headers()
            .map_err(csv_err)?
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut wanted: Vec<(usize, String)> = Vec::with_capacity(factors.len() + 1);
        let mut cols = Vec::with_capacity(factors.len());
        for f in factors {
            let c = match_column(path, &header, f, "factor")?;
            push_unique(&mut wanted, c, format!("factor `{f}`"), &header)?;
            cols.push(c);
        }
        let rc = match_column(path, &header, response, "response")?;
        push_unique(
            &mut wanted,
            rc,
            format!("the response `{response}`"),
            &header,
        )?;

        let mut x = Vec::new();
        let mut y = Vec::new();
        let mut lines = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(csv_err)?;
            let line = rec.position().map_or(0, |p| index.line(p));
            if rec.iter().all(|c| c.is_empty()) {
                continue;
            }
            let cell = |c: usize| -> Result<f64, FitError> {
                let s = rec.get(c).unwrap_or("");
                let v: f64 = s.parse().map_err(|_| FitError::NonNumeric {
                    path: path.to_path_buf(),
                    line,
                    column: header[c].clone(),
                    value: s.to_string(),
                })?;
                if !v.is_finite() {
                    return Err(FitError::NonFinite {
                        path: path.to_path_buf(),
                        line,
                        column: header[c].clone(),
                        value: s.to_string(),
                    });
                }
                Ok(v)
            };
            let row = cols
                .iter()
                .map(|&c| cell(c))
                .collect::<Result<Vec<_>, _>>()?;
            y.push(cell(rc)?);
            x.push(row);
            lines.push(line);
        }
        Ok(Self {
            source: path.to_path_buf(),
            factor_names: factors.iter().map(|s| s.to_string()).collect(),
            factor_columns: cols.iter().map(|&c| header[c].clone()).collect(),
            response_column: header[rc].clone(),
            x,
            y,
            lines,
        })
    }
}

/// Records that column `c` is wanted as `what` (`factor `A``, `the response
/// `Y``), refusing a column wanted twice.
fn push_unique(
    wanted: &mut Vec<(usize, String)>,
    c: usize,
    what: String,
    header: &[String],
) -> Result<(), FitError> {
    if let Some((_, first)) = wanted.iter().find(|(k, _)| *k == c) {
        return Err(FitError::DuplicateColumn {
            column: header[c].clone(),
            first: first.clone(),
            second: what,
        });
    }
    wanted.push((c, what));
    Ok(())
}

/// The index of the column that `name` designates (see the module docs).
fn match_column(
    path: &Path,
    header: &[String],
    name: &str,
    role: &'static str,
) -> Result<usize, FitError> {
    if name.is_empty() {
        return Err(FitError::InvalidModel(format!("empty {role} name")));
    }
    if let Some(i) = header.iter().position(|h| h == name) {
        return Ok(i);
    }
    let prefix = format!("{name}_");
    let hits: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.starts_with(&prefix))
        .map(|(i, _)| i)
        .collect();
    match hits.as_slice() {
        [i] => Ok(*i),
        [] => Err(FitError::MissingColumn {
            path: path.to_path_buf(),
            role,
            name: name.to_string(),
            available: header.join(", "),
        }),
        _ => Err(FitError::AmbiguousColumn {
            path: path.to_path_buf(),
            role,
            name: name.to_string(),
            matches: hits
                .iter()
                .map(|&i| header[i].as_str())
                .collect::<Vec<_>>()
                .join(", "),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefix_and_exact_matching() {
        let csv = b"run,A_N_per_m3,AB_x,Y2_load_N\n1,1.0,5,2.0\n2,3.0,6,4.5\n";
        let d = RunData::parse_csv(Path::new("t.csv"), csv, "Y2", &["A", "AB"]).unwrap();
        assert_eq!(d.factor_columns, vec!["A_N_per_m3", "AB_x"]);
        assert_eq!(d.response_column, "Y2_load_N");
        assert_eq!(d.x, vec![vec![1.0, 5.0], vec![3.0, 6.0]]);
        assert_eq!(d.lines, vec![2, 3]);
    }

    #[test]
    fn bad_cell_names_line_and_column() {
        let csv = b"A_mm,Y\n1,2\n2,abc\n";
        let e = RunData::parse_csv(Path::new("t.csv"), csv, "Y", &["A"]).unwrap_err();
        let s = e.to_string();
        assert!(
            s.contains("t.csv:3") && s.contains("`Y`") && s.contains("abc"),
            "{s}"
        );
        let csv = b"A_mm,Y\n1,2\ninf,3\n";
        let e = RunData::parse_csv(Path::new("t.csv"), csv, "Y", &["A"]).unwrap_err();
        assert!(matches!(e, FitError::NonFinite { line: 3, .. }), "{e}");
    }

    #[test]
    fn crlf_and_lf_files_name_the_same_line() {
        let lf = b"# design\nA_mm,Y\n1,2\n\n3,4\n2,abc\n".to_vec();
        let crlf: Vec<u8> = String::from_utf8(lf.clone())
            .unwrap()
            .replace('\n', "\r\n")
            .into_bytes();
        for csv in [&lf, &crlf] {
            let e = RunData::parse_csv(Path::new("t.csv"), csv, "Y", &["A"]).unwrap_err();
            assert!(matches!(e, FitError::NonNumeric { line: 6, .. }), "{e}");
        }
        let crlf_ok = String::from_utf8(crlf).unwrap().replace("abc", "5");
        let d = RunData::parse_csv(Path::new("t.csv"), crlf_ok.as_bytes(), "Y", &["A"]).unwrap();
        assert_eq!(d.lines, vec![3, 5, 6]);
        // a row of the wrong length (csv's own error) too
        let e = RunData::parse_csv(Path::new("t.csv"), b"A_mm,Y\r\n1,2\r\n3\r\n", "Y", &["A"])
            .unwrap_err();
        assert!(matches!(e, FitError::Csv { line: 3, .. }), "{e}");
    }

    #[test]
    fn comment_lines_are_skipped_and_still_counted() {
        let csv = b"# design = x\nA_mm,Y\n1,2\n# note\n2,x\n";
        let e = RunData::parse_csv(Path::new("t.csv"), csv, "Y", &["A"]).unwrap_err();
        assert!(matches!(e, FitError::NonNumeric { line: 5, .. }), "{e}");
    }

    #[test]
    fn missing_and_ambiguous_columns() {
        let csv = b"A_mm,A_pa,Y\n1,2,3\n";
        let e = RunData::parse_csv(Path::new("t.csv"), csv, "Y", &["A"]).unwrap_err();
        assert!(matches!(e, FitError::AmbiguousColumn { .. }), "{e}");
        let e = RunData::parse_csv(Path::new("t.csv"), csv, "Y", &["Q"]).unwrap_err();
        assert!(e.to_string().contains("`Q`"), "{e}");
        let e = RunData::parse_csv(Path::new("t.csv"), csv, "Y", &["A_mm", "A_mm"]).unwrap_err();
        assert!(matches!(e, FitError::DuplicateColumn { .. }), "{e}");
        assert!(
            e.to_string()
                .contains("(as factor `A_mm` and as factor `A_mm`)"),
            "{e}"
        );
        // The response listed among the factors says so.
        let e = RunData::parse_csv(Path::new("t.csv"), csv, "A_mm", &["A_mm", "Y"]).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("(as factor `A_mm` and as the response `A_mm`)")
                && text.contains("the response cannot also be a factor"),
            "{text}"
        );
    }
}
