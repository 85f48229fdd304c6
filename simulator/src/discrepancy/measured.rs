//! The measured-data reader (format: `data/README.md`, "Measured-data
//! format").
//!
//! CSV with a header. Required: `sample_id`, `moisture_content_pct`,
//! `max_load_N`. Optional: `displacement_at_max_mm`,
//! `initial_stiffness_N_per_mm`, `pre_peak_work_ratio`, `post_peak_load_ratio`,
//! `length_mm`, `loading_speed_mm_per_min`, `curve_csv` (a path, relative
//! to the file, to a force-displacement CSV with the columns
//! `displacement_mm,load_N`). Where a curve is given, the curve features
//! (pre-peak work ratio, post-peak ratio; [`super::campaign::curve_features`])
//! that the row leaves empty are computed from it, with the curve's largest
//! load as the peak; the curve's largest load must match the row's
//! `max_load_N` to 2 %, and a curve whose peak is its first row is an
//! error. A curve that ends before 0.1 mm past its peak (a test stopped at
//! the break), or whose load reaches zero by then, has no post-peak ratio:
//! that sample simply lacks the feature.
//! Other columns are ignored. Lines starting with `#` are comments; a UTF-8
//! byte-order mark is dropped. Every bad value is reported with its line
//! number and column: a column named twice, a `sample_id` used twice, and
//! values above a column's plausibility ceiling included.

use std::path::{Path, PathBuf};

use super::campaign::{curve_features, Response, NR};
use super::DiscrepancyError;

/// One measured sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Identifier.
    pub id: String,
    /// Moisture content (% w.b.).
    pub moisture_pct: f64,
    /// Responses in the order of [`Response::ALL`]: max load (N),
    /// displacement at max (mm), initial stiffness (N/mm), pre-peak work
    /// ratio (-), post-peak load ratio (-).
    pub y: [Option<f64>; NR],
    /// Pellet length (mm), if given.
    pub length_mm: Option<f64>,
    /// Loading speed (mm/min), if given.
    pub speed_mm_per_min: Option<f64>,
    /// The curve file, if given.
    pub curve: Option<PathBuf>,
    /// Line in the file (1-based).
    pub line: usize,
}

/// A measured data set.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// Where it came from.
    pub origin: String,
    /// The samples.
    pub samples: Vec<Sample>,
}

impl Measured {
    /// Whether any sample has response `r`.
    pub fn has(&self, r: Response) -> bool {
        self.samples.iter().any(|s| s.y[r.index()].is_some())
    }

    /// Reads a file.
    pub fn read(path: &Path) -> Result<Self, DiscrepancyError> {
        let text = std::fs::read_to_string(path).map_err(|e| DiscrepancyError::io(path, e))?;
        Self::parse(&text, &path.display().to_string(), path.parent())
    }

    /// Parses CSV text; `origin` names it in errors, `base` resolves curve paths.
    pub fn parse(text: &str, origin: &str, base: Option<&Path>) -> Result<Self, DiscrepancyError> {
        let row_err = |line: usize, why: String| DiscrepancyError::Row {
            path: origin.to_string(),
            line,
            why,
        };
        let mut lines = data_lines(text);
        let (hline, header) = lines.next().ok_or_else(|| DiscrepancyError::Format {
            path: origin.to_string(),
            why: "empty file (no header)".into(),
        })?;
        let cols: Vec<String> = fields(header).map_err(|why| row_err(hline, why))?;
        if let Some(d) = duplicate_column(&cols) {
            return Err(row_err(
                hline,
                format!("column `{d}` appears twice in the header ({header})"),
            ));
        }
        let find = |name: &str| cols.iter().position(|c| c == name);
        let need = |name: &str| {
            find(name).ok_or_else(|| {
                row_err(
                    hline,
                    format!("missing required column `{name}` (header: {header})"),
                )
            })
        };
        let c_id = need("sample_id")?;
        let c_w = need("moisture_content_pct")?;
        let c_y = need("max_load_N")?;
        let c_d = find("displacement_at_max_mm");
        let c_k = find("initial_stiffness_N_per_mm");
        let c_wk = find(Response::PrePeakWorkRatio.column());
        let c_pp = find(Response::PostPeakRatio.column());
        let c_l = find("length_mm");
        let c_v = find("loading_speed_mm_per_min");
        let c_c = find("curve_csv");
        let mut samples = Vec::new();
        for (line, l) in lines {
            let f = fields(l).map_err(|why| row_err(line, why))?;
            let f: Vec<&str> = f.iter().map(String::as_str).collect();
            if f.len() != cols.len() {
                return Err(row_err(
                    line,
                    format!("{} fields, header has {}", f.len(), cols.len()),
                ));
            }
            let num = |c: usize, positive: bool| -> Result<f64, DiscrepancyError> {
                let v: f64 = f[c].parse().map_err(|_| {
                    row_err(line, format!("`{}` = `{}` is not a number", cols[c], f[c]))
                })?;
                if !v.is_finite() || (positive && v <= 0.0) || v < 0.0 {
                    return Err(row_err(
                        line,
                        format!(
                            "`{}` = {v:e} must be finite and {}",
                            cols[c],
                            if positive { "> 0" } else { ">= 0" }
                        ),
                    ));
                }
                if let Some((limit, why)) = ceiling(&cols[c]) {
                    if v > limit {
                        return Err(row_err(
                            line,
                            format!("`{}` = {v:e} is above {limit:e}: {why}", cols[c]),
                        ));
                    }
                }
                Ok(v)
            };
            let opt = |c: Option<usize>| -> Result<Option<f64>, DiscrepancyError> {
                match c {
                    Some(c) if !f[c].is_empty() => num(c, true).map(Some),
                    _ => Ok(None),
                }
            };
            if f[c_id].is_empty() {
                return Err(row_err(line, "empty `sample_id`".into()));
            }
            let w = num(c_w, false)?;
            if w >= 100.0 {
                return Err(row_err(
                    line,
                    format!("`moisture_content_pct` = {w:e} must be below 100"),
                ));
            }
            let curve = c_c.and_then(|c| {
                (!f[c].is_empty()).then(|| match base {
                    Some(b) => b.join(f[c]),
                    None => PathBuf::from(f[c]),
                })
            });
            let mut y = [
                Some(num(c_y, true)?),
                opt(c_d)?,
                opt(c_k)?,
                opt(c_wk)?,
                opt(c_pp)?,
            ];
            if let Some(p) = &curve {
                if y[3].is_none() || y[4].is_none() {
                    let c = read_curve(p).map_err(|e| row_err(line, format!("curve_csv: {e}")))?;
                    let ipk = c
                        .iter()
                        .enumerate()
                        .fold(0, |k, (i, r)| if r[1] > c[k][1] { i } else { k });
                    let curve_err =
                        |why: String| row_err(line, format!("curve_csv `{}`: {why}", p.display()));
                    let (fpk, ymax) = (c[ipk][1], y[0].unwrap_or(f64::NAN));
                    if (fpk - ymax).abs() > CURVE_PEAK_TOL * ymax {
                        return Err(curve_err(format!(
                            "its largest load {fpk} N differs from the row's max_load_N = {ymax} N by more than {} %",
                            100.0 * CURVE_PEAK_TOL
                        )));
                    }
                    let (wk, pp) = curve_features(&c, ipk);
                    let xpk = c[ipk][0];
                    if y[3].is_none() && wk.is_none() {
                        return Err(curve_err(format!(
                            "gives no `{}`: its peak ({fpk} N at {xpk} mm) is its first row",
                            Response::PrePeakWorkRatio.column()
                        )));
                    }
                    y[3] = y[3].or(wk);
                    y[4] = y[4].or(pp);
                }
            }
            samples.push(Sample {
                id: f[c_id].to_string(),
                moisture_pct: w,
                y,
                length_mm: opt(c_l)?,
                speed_mm_per_min: opt(c_v)?,
                curve,
                line,
            });
        }
        if samples.is_empty() {
            return Err(DiscrepancyError::Format {
                path: origin.to_string(),
                why: "no data rows".into(),
            });
        }
        // (ids numbered per moisture level, 1..n at each, are common)
        let mut seen = std::collections::HashMap::new();
        for a in &samples {
            if let Some(first) = seen.insert((a.id.as_str(), moisture_key(a.moisture_pct)), a.line)
            {
                return Err(row_err(
                    a.line,
                    format!(
                        "sample_id `{}` at {} % already used on line {first}",
                        a.id, a.moisture_pct
                    ),
                ));
            }
        }
        Ok(Measured {
            origin: origin.to_string(),
            samples,
        })
    }

    /// The samples grouped by moisture (rounded to 0.01 %), sorted by
    /// moisture: `(moisture, indices)`.
    pub fn groups(&self) -> Vec<(f64, Vec<usize>)> {
        let mut g: Vec<(i64, Vec<usize>)> = Vec::new();
        for (i, s) in self.samples.iter().enumerate() {
            let key = moisture_key(s.moisture_pct);
            match g.iter_mut().find(|(k, _)| *k == key) {
                Some((_, v)) => v.push(i),
                None => g.push((key, vec![i])),
            }
        }
        g.sort_by_key(|(k, _)| *k);
        g.into_iter().map(|(k, v)| (k as f64 / 100.0, v)).collect()
    }
}

/// Reads a force-displacement curve CSV: a header naming
/// `displacement_mm` and `load_N` (other columns ignored), rows with travel
/// non-decreasing. Errors name the file and line.
pub fn read_curve(path: &Path) -> Result<Vec<[f64; 2]>, DiscrepancyError> {
    let text = std::fs::read_to_string(path).map_err(|e| DiscrepancyError::io(path, e))?;
    parse_curve(&text, &path.display().to_string())
}

/// The key of a moisture's group: samples whose moistures agree to 0.01 %
/// are replicates.
pub(crate) fn moisture_key(moisture_pct: f64) -> i64 {
    (moisture_pct * 100.0).round() as i64
}

/// The comma-separated fields of one CSV line, trimmed. A field may be
/// quoted (`"A, B"`, with `""` for a quote inside), as spreadsheets write
/// text with commas; an unclosed quote is an error.
fn fields(line: &str) -> Result<Vec<String>, String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', false) if cur.trim().is_empty() => {
                cur.clear();
                quoted = true;
            }
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                cur.push('"');
            }
            ('"', true) => quoted = false,
            (',', false) => out.push(std::mem::take(&mut cur).trim().to_string()),
            _ => cur.push(c),
        }
    }
    if quoted {
        return Err("a quoted field is not closed".into());
    }
    out.push(cur.trim().to_string());
    Ok(out)
}

/// The largest relative difference allowed between a curve's largest load
/// and its row's `max_load_N` (-): both come from the same record.
const CURVE_PEAK_TOL: f64 = 0.02;

/// The first non-empty column name that appears twice in `cols`, ignoring
/// case (`max_load_N` and `MAX_LOAD_N` would be one column to a reader);
/// empty names, as trailing commas make, may repeat.
fn duplicate_column(cols: &[String]) -> Option<&str> {
    cols.iter()
        .enumerate()
        .find(|(k, c)| !c.is_empty() && cols[..*k].iter().any(|d| d.eq_ignore_ascii_case(c)))
        .map(|(_, c)| c.as_str())
}

/// The plausibility ceiling of a measured column and why (a value above it
/// is a unit or typing error, not a pellet): `None` for columns without one.
fn ceiling(col: &str) -> Option<(f64, &'static str)> {
    Some(match col {
        "max_load_N" => (1e6, "a pellet's crushing load is newtons to kilonewtons"),
        "displacement_at_max_mm" => (1e3, "the travel to the peak is millimetres"),
        "initial_stiffness_N_per_mm" => (1e8, "not a pellet's stiffness"),
        "pre_peak_work_ratio" | "post_peak_load_ratio" => (
            1.0,
            "a ratio to the largest load (or its work) cannot exceed 1",
        ),
        "length_mm" => (1e3, "a pellet's length is millimetres"),
        "loading_speed_mm_per_min" => (1e6, "a compression test loads at mm/min"),
        _ => return None,
    })
}

/// The lines of CSV text that carry content, with their 1-based line
/// numbers: a UTF-8 byte-order mark (Excel's "CSV UTF-8") is dropped,
/// blank lines and `#` comments are skipped, `\r` is trimmed.
fn data_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.strip_prefix('\u{feff}')
        .unwrap_or(text)
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
}

/// Parses curve CSV text (see [`read_curve`]).
pub fn parse_curve(text: &str, origin: &str) -> Result<Vec<[f64; 2]>, DiscrepancyError> {
    let err = |line: usize, why: String| DiscrepancyError::Row {
        path: origin.to_string(),
        line,
        why,
    };
    let mut lines = data_lines(text);
    let (hl, header) = lines.next().ok_or_else(|| DiscrepancyError::Format {
        path: origin.to_string(),
        why: "empty curve file (no header)".into(),
    })?;
    let cols = fields(header).map_err(|why| err(hl, why))?;
    let cols: Vec<&str> = cols.iter().map(String::as_str).collect();
    let pos = |n: &str| {
        cols.iter()
            .position(|c| *c == n)
            .ok_or_else(|| err(hl, format!("missing column `{n}` (header: {header})")))
    };
    let (cx, cf) = (pos("displacement_mm")?, pos("load_N")?);
    let mut out: Vec<[f64; 2]> = Vec::new();
    for (line, l) in lines {
        let f = fields(l).map_err(|why| err(line, why))?;
        let f: Vec<&str> = f.iter().map(String::as_str).collect();
        if f.len() != cols.len() {
            return Err(err(
                line,
                format!("{} fields, header has {}", f.len(), cols.len()),
            ));
        }
        let num = |c: usize| -> Result<f64, DiscrepancyError> {
            f[c].parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    err(
                        line,
                        format!("`{}` = `{}` is not a finite number", cols[c], f[c]),
                    )
                })
        };
        let (x, y) = (num(cx)?, num(cf)?);
        if let Some(last) = out.last() {
            if x < last[0] {
                return Err(err(
                    line,
                    format!("displacement_mm = {x} decreases (previous {})", last[0]),
                ));
            }
        }
        out.push([x, y]);
    }
    if out.len() < 2 {
        return Err(DiscrepancyError::Format {
            path: origin.to_string(),
            why: format!("{} curve rows (need at least 2)", out.len()),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_split_at_commas_outside_quotes() {
        assert_eq!(fields("a, 7.4 ,90").unwrap(), ["a", "7.4", "90"]);
        assert_eq!(
            fields(r#""A, B","7.40",90,"say ""hi""""#).unwrap(),
            ["A, B", "7.40", "90", r#"say "hi""#]
        );
        assert_eq!(fields("a,,").unwrap(), ["a", "", ""]);
        assert!(fields(r#"a,"open"#).is_err());
    }

    #[test]
    fn bad_rows_name_the_line_and_column() {
        let t = "sample_id,moisture_content_pct,max_load_N\n# note\na,12.4,80.1\nb,13,abc\n";
        let e = Measured::parse(t, "x.csv", None).unwrap_err().to_string();
        assert!(
            e.contains("line 4") && e.contains("max_load_N") && e.contains("abc"),
            "{e}"
        );
        let t = "sample_id,moisture_content_pct,max_load_N\na,12.4,-3\n";
        let e = Measured::parse(t, "x.csv", None).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("-3"), "{e}");
        let t = "sample_id,max_load_N\na,3\n";
        let e = Measured::parse(t, "x.csv", None).unwrap_err().to_string();
        assert!(e.contains("moisture_content_pct"), "{e}");
        let t = "sample_id,moisture_content_pct,max_load_N\na,12.4\n";
        assert!(Measured::parse(t, "x.csv", None).is_err());
    }

    #[test]
    fn curve_files_give_the_curve_features_and_bad_curves_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let mut c = String::from("displacement_mm,load_N\n");
        for i in 0..=100 {
            c.push_str(&format!("{},{}\n", i as f64 * 0.01, i as f64));
        }
        for j in 1..=20 {
            c.push_str(&format!(
                "{},{}\n",
                1.0 + j as f64 * 0.01,
                100.0 - 3.0 * j as f64
            ));
        }
        std::fs::write(dir.path().join("a.csv"), c).unwrap();
        let t = "sample_id,moisture_content_pct,max_load_N,curve_csv\na,12.4,100,a.csv\n";
        let m = Measured::parse(t, "x.csv", Some(dir.path())).unwrap();
        let y = m.samples[0].y;
        assert!((y[3].unwrap() - 0.5).abs() < 1e-9 && (y[4].unwrap() - 0.7).abs() < 1e-9);
        std::fs::write(
            dir.path().join("b.csv"),
            "displacement_mm,load_N\n0,0\n0.1,x\n",
        )
        .unwrap();
        let t = "sample_id,moisture_content_pct,max_load_N,curve_csv\na,12.4,100,b.csv\n";
        let e = Measured::parse(t, "x.csv", Some(dir.path()))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 2") && e.contains("b.csv") && e.contains("line 3"),
            "{e}"
        );
    }

    #[test]
    fn optional_columns_and_groups() {
        let t = "sample_id,moisture_content_pct,max_load_N,length_mm,displacement_at_max_mm\na,12.4,80,10,\nb,7.4,90,9,1.2\nc,12.4,81,11,1.1\n";
        let m = Measured::parse(t, "x.csv", None).unwrap();
        assert_eq!(m.samples[0].y[1], None);
        assert_eq!(m.samples[1].y[1], Some(1.2));
        let g = m.groups();
        assert_eq!(g.len(), 2);
        assert_eq!(g[1].1, vec![0, 2]);
        assert!(m.has(Response::DisplacementAtMax));
        assert!(!m.has(Response::InitialStiffness));
    }
}
