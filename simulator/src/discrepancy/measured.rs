//! The measured-data reader (format: `data/README.md`, "Measured-data
//! format").
//!
//! CSV with a header. Required: `sample_id`, `moisture_content_pct`,
//! `max_load_N`. Optional: `displacement_at_max_mm`,
//! `initial_stiffness_N_per_mm`, `length_mm`, `loading_speed_mm_per_min`,
//! `curve_csv` (a path, relative to the file, to a force-displacement CSV).
//! Other columns are ignored. Lines starting with `#` are comments. Every
//! bad value is reported with its line number and column.

use std::path::{Path, PathBuf};

use super::campaign::Response;
use super::DiscrepancyError;

/// One measured sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Identifier.
    pub id: String,
    /// Moisture content (% w.b.).
    pub moisture_pct: f64,
    /// Max load (N), displacement at max (mm), initial stiffness (N/mm).
    pub y: [Option<f64>; 3],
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
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let (hline, header) = lines.next().ok_or_else(|| DiscrepancyError::Format {
            path: origin.to_string(),
            why: "empty file (no header)".into(),
        })?;
        let cols: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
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
        let c_l = find("length_mm");
        let c_v = find("loading_speed_mm_per_min");
        let c_c = find("curve_csv");
        let mut samples = Vec::new();
        for (line, l) in lines {
            let f: Vec<&str> = l.split(',').map(|x| x.trim()).collect();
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
                            "`{}` = {v} must be finite and {}",
                            cols[c],
                            if positive { "> 0" } else { ">= 0" }
                        ),
                    ));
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
                    format!("`moisture_content_pct` = {w} must be below 100"),
                ));
            }
            samples.push(Sample {
                id: f[c_id].to_string(),
                moisture_pct: w,
                y: [Some(num(c_y, true)?), opt(c_d)?, opt(c_k)?],
                length_mm: opt(c_l)?,
                speed_mm_per_min: opt(c_v)?,
                curve: c_c.and_then(|c| {
                    (!f[c].is_empty()).then(|| match base {
                        Some(b) => b.join(f[c]),
                        None => PathBuf::from(f[c]),
                    })
                }),
                line,
            });
        }
        if samples.is_empty() {
            return Err(DiscrepancyError::Format {
                path: origin.to_string(),
                why: "no data rows".into(),
            });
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
            let key = (s.moisture_pct * 100.0).round() as i64;
            match g.iter_mut().find(|(k, _)| *k == key) {
                Some((_, v)) => v.push(i),
                None => g.push((key, vec![i])),
            }
        }
        g.sort_by_key(|(k, _)| *k);
        g.into_iter().map(|(k, v)| (k as f64 / 100.0, v)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
