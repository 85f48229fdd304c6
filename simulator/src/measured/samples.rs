//! The measured-data CSV: one row per compression test (format and rules in
//! the docs of [`super`]).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::curve::{curve_features, peak_row, read_curve, CURVE_PEAK_TOL};
use super::error::{field_error, read_text, MeasuredError};
use super::table::{Row, Table};
use crate::error_chain::error_chain;

/// One measured sample: one row of the file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeasuredSample {
    /// Sample id.
    pub sample_id: String,
    /// Moisture content (% wet basis).
    pub moisture_content_pct: f64,
    /// Maximum load (N).
    pub max_load_n: f64,
    /// Plate travel at the maximum load (mm), if measured.
    pub displacement_at_max_mm: Option<f64>,
    /// Initial stiffness (N/mm), if measured.
    pub initial_stiffness_n_per_mm: Option<f64>,
    /// Pre-peak work ratio (-), given or computed from the curve.
    pub pre_peak_work_ratio: Option<f64>,
    /// Post-peak load ratio (-), given or computed from the curve.
    pub post_peak_load_ratio: Option<f64>,
    /// Pellet length (mm), if measured.
    pub length_mm: Option<f64>,
    /// Loading speed (mm/min), if given.
    pub loading_speed_mm_per_min: Option<f64>,
    /// The force-displacement curve file (resolved against the file's
    /// directory), if given.
    pub curve_csv: Option<PathBuf>,
    /// 1-based line in the file.
    pub line: u64,
}

/// A measured data set: the samples of one file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeasuredSet {
    /// The file (for data made in memory, the name given to
    /// [`MeasuredSet::parse`]).
    pub path: PathBuf,
    /// The samples in file order.
    pub samples: Vec<MeasuredSample>,
}

/// The samples of one moisture level.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MoistureLevel {
    /// Moisture content (%), to 0.01 %.
    pub moisture_content_pct: f64,
    /// Mean maximum load (N).
    pub mean_load_n: f64,
    /// Sample standard deviation of the load (N), with 2 or more samples.
    pub sd_load_n: Option<f64>,
    /// Number of samples.
    pub n: usize,
}

/// The fewest moisture levels [`MeasuredSet::read`] accepts: a
/// load-moisture law needs two.
pub const MIN_LEVELS: usize = 2;

/// A numeric column: its name, whether > 0 (else only >= 0), its
/// plausibility ceiling and why.
struct Numeric {
    name: &'static str,
    ceiling: f64,
    why: &'static str,
}

const MOISTURE: &str = "moisture_content_pct";
const MAX_LOAD: Numeric = Numeric {
    name: "max_load_N",
    ceiling: 1e6,
    why: "a pellet's crushing load is newtons to kilonewtons",
};
/// The optional numeric columns, in [`MeasuredSample`]'s field order.
const OPTIONAL: [Numeric; 6] = [
    Numeric {
        name: "displacement_at_max_mm",
        ceiling: 1e3,
        why: "the travel to the peak is millimetres",
    },
    Numeric {
        name: "initial_stiffness_N_per_mm",
        ceiling: 1e8,
        why: "not a pellet's stiffness",
    },
    Numeric {
        name: "pre_peak_work_ratio",
        ceiling: 1.0,
        why: "a ratio to the largest load (or its work) cannot exceed 1",
    },
    Numeric {
        name: "post_peak_load_ratio",
        ceiling: 1.0,
        why: "a ratio to the largest load (or its work) cannot exceed 1",
    },
    Numeric {
        name: "length_mm",
        ceiling: 1e3,
        why: "a pellet's length is millimetres",
    },
    Numeric {
        name: "loading_speed_mm_per_min",
        ceiling: 1e6,
        why: "a compression test loads at mm/min",
    },
];
/// The curve column and its alias.
const CURVE: [&str; 2] = ["curve_csv", "curve"];

/// Every column the format defines.
fn known_columns() -> Vec<&'static str> {
    let mut v = vec!["sample_id", MOISTURE, MAX_LOAD.name];
    v.extend(OPTIONAL.iter().map(|c| c.name));
    v.extend(CURVE);
    v
}

/// The key of a moisture level: samples whose moistures agree to 0.01 %
/// are replicates.
pub fn moisture_key(moisture_pct: f64) -> i64 {
    (moisture_pct * 100.0).round() as i64
}

/// Where each column of the format sits in a file's header.
struct Columns {
    id: usize,
    moisture: usize,
    max_load: usize,
    optional: [Option<usize>; 6],
    curve: Option<usize>,
}

impl Columns {
    /// Finds the format's columns in `t`'s header, refusing unknown ones.
    fn find(path: &Path, t: &Table) -> Result<Self, MeasuredError> {
        let known = known_columns();
        for h in t.header.iter().filter(|h| !h.is_empty()) {
            if !known.contains(&h.as_str()) {
                let hint = known
                    .iter()
                    .find(|k| k.eq_ignore_ascii_case(h))
                    .map(|k| format!("; did you mean `{k}`? (names are case-sensitive)"))
                    .unwrap_or_default();
                return Err(field_error(
                    path,
                    t.header_line,
                    h,
                    format!(
                        "unknown column (the format's columns: {}){hint}",
                        known.join(", ")
                    ),
                ));
            }
        }
        if t.column(CURVE[0]).is_some() && t.column(CURVE[1]).is_some() {
            return Err(field_error(
                path,
                t.header_line,
                CURVE[1],
                "both `curve_csv` and its alias `curve` are given",
            ));
        }
        Ok(Columns {
            id: t.required(path, "sample_id")?,
            moisture: t.required(path, MOISTURE)?,
            max_load: t.required(path, MAX_LOAD.name)?,
            optional: OPTIONAL.each_ref().map(|c| t.column(c.name)),
            curve: t.column(CURVE[0]).or_else(|| t.column(CURVE[1])),
        })
    }
}

/// A field as a number of column `name`: finite, > 0 and at most
/// `ceiling`.
fn positive(path: &Path, row: &Row, c: usize, col: &Numeric) -> Result<f64, MeasuredError> {
    let s = &row.fields[c];
    let err = |m: String| field_error(path, row.line, col.name, m);
    let v: f64 = s
        .parse()
        .map_err(|_| err(format!("{s:?} is not a number")))?;
    if !v.is_finite() {
        return Err(err(format!("{s} is not finite")));
    }
    if v <= 0.0 {
        return Err(err(format!("{v:e} must be > 0")));
    }
    if v > col.ceiling {
        return Err(err(format!(
            "{v:e} is above {:e}: {}",
            col.ceiling, col.why
        )));
    }
    Ok(v)
}

impl MeasuredSet {
    /// Reads and checks a measured-data file, with at least [`MIN_LEVELS`]
    /// moisture levels.
    pub fn read(path: &Path) -> Result<Self, MeasuredError> {
        Self::read_with_levels(path, MIN_LEVELS, "fitting load against moisture")
    }

    /// Reads and checks a measured-data file with at least `min_levels`
    /// moisture levels (`purpose` says what needs them, in the error).
    pub fn read_with_levels(
        path: &Path,
        min_levels: usize,
        purpose: &str,
    ) -> Result<Self, MeasuredError> {
        let m = Self::parse(&read_text(path)?, path)?;
        m.require_levels(min_levels, purpose)?;
        Ok(m)
    }

    /// Parses measured-data CSV text. `path` names it in errors, and curve
    /// paths are resolved against its directory.
    pub fn parse(text: &str, path: &Path) -> Result<Self, MeasuredError> {
        let t = Table::parse(path, text)?;
        let cols = Columns::find(path, &t)?;
        let base = path.parent().unwrap_or(Path::new(""));
        let samples = t
            .rows
            .iter()
            .map(|r| sample(path, base, r, &cols))
            .collect::<Result<Vec<_>, _>>()?;
        if samples.is_empty() {
            return Err(field_error(path, 0, "", "no data rows"));
        }
        let mut seen = HashMap::new();
        for s in &samples {
            let key = (s.sample_id.as_str(), moisture_key(s.moisture_content_pct));
            if let Some(first) = seen.insert(key, s.line) {
                return Err(field_error(
                    path,
                    s.line,
                    "sample_id",
                    format!(
                        "`{}` at {} % is already used on line {first}",
                        s.sample_id, s.moisture_content_pct
                    ),
                ));
            }
        }
        Ok(MeasuredSet {
            path: path.to_path_buf(),
            samples,
        })
    }

    /// An error unless the set has at least `min` moisture levels
    /// (`purpose` says what needs them).
    pub fn require_levels(&self, min: usize, purpose: &str) -> Result<(), MeasuredError> {
        let groups = self.groups();
        if groups.len() >= min {
            return Ok(());
        }
        let levels: Vec<String> = groups.iter().map(|g| g.0.to_string()).collect();
        Err(field_error(
            &self.path,
            0,
            MOISTURE,
            format!(
                "{} moisture level(s) ({} %): {purpose} needs at least {min}",
                groups.len(),
                levels.join(", ")
            ),
        ))
    }

    /// The samples grouped by moisture level (moistures equal to 0.01 %),
    /// in increasing moisture: `(moisture to 0.01 %, sample indices in file
    /// order)`.
    pub fn groups(&self) -> Vec<(f64, Vec<usize>)> {
        let mut g: Vec<(i64, Vec<usize>)> = Vec::new();
        for (i, s) in self.samples.iter().enumerate() {
            let key = moisture_key(s.moisture_content_pct);
            match g.iter_mut().find(|(k, _)| *k == key) {
                Some((_, v)) => v.push(i),
                None => g.push((key, vec![i])),
            }
        }
        g.sort_by_key(|(k, _)| *k);
        g.into_iter().map(|(k, v)| (k as f64 / 100.0, v)).collect()
    }

    /// The mean and scatter of the maximum load at each moisture level, in
    /// increasing moisture.
    pub fn levels(&self) -> Vec<MoistureLevel> {
        self.groups()
            .into_iter()
            .map(|(w, idx)| {
                let y: Vec<f64> = idx.iter().map(|&i| self.samples[i].max_load_n).collect();
                let (mean, sd) = crate::stats::mean_sd(&y);
                MoistureLevel {
                    moisture_content_pct: w,
                    mean_load_n: mean,
                    sd_load_n: sd,
                    n: y.len(),
                }
            })
            .collect()
    }
}

/// One row as a sample.
fn sample(
    path: &Path,
    base: &Path,
    r: &Row,
    cols: &Columns,
) -> Result<MeasuredSample, MeasuredError> {
    let id = r.fields[cols.id].clone();
    if id.is_empty() {
        return Err(field_error(path, r.line, "sample_id", "empty"));
    }
    let moisture = moisture(path, r, cols.moisture)?;
    let max_load = positive(path, r, cols.max_load, &MAX_LOAD)?;
    let mut opt = [None; 6];
    for ((v, c), col) in opt.iter_mut().zip(cols.optional).zip(&OPTIONAL) {
        if let Some(c) = c.filter(|&c| !r.fields[c].is_empty()) {
            *v = Some(positive(path, r, c, col)?);
        }
    }
    let curve_csv = cols
        .curve
        .map(|c| &r.fields[c])
        .filter(|s| !s.is_empty())
        .map(|s| base.join(s));
    let [displacement, stiffness, mut work, mut post, length, speed] = opt;
    if let Some(p) = &curve_csv {
        if work.is_none() || post.is_none() {
            let (w, pp) = features_of_curve(path, r.line, p, max_load)?;
            work = work.or(w);
            post = post.or(pp);
        }
    }
    Ok(MeasuredSample {
        sample_id: id,
        moisture_content_pct: moisture,
        max_load_n: max_load,
        displacement_at_max_mm: displacement,
        initial_stiffness_n_per_mm: stiffness,
        pre_peak_work_ratio: work,
        post_peak_load_ratio: post,
        length_mm: length,
        loading_speed_mm_per_min: speed,
        curve_csv,
        line: r.line,
    })
}

/// The moisture field: a number in (0, 100).
fn moisture(path: &Path, r: &Row, c: usize) -> Result<f64, MeasuredError> {
    let s = &r.fields[c];
    let err = |m: String| field_error(path, r.line, MOISTURE, m);
    let w: f64 = s
        .parse()
        .map_err(|_| err(format!("{s:?} is not a number")))?;
    if !(w.is_finite() && w > 0.0 && w < 100.0) {
        return Err(err(format!(
            "{s} is outside (0, 100): a moisture content in % wet basis"
        )));
    }
    Ok(w)
}

/// The curve features of the sample on `line` from its curve file `p`,
/// checked against the row's max load.
fn features_of_curve(
    path: &Path,
    line: u64,
    p: &Path,
    max_load: f64,
) -> Result<(Option<f64>, Option<f64>), MeasuredError> {
    let err = |m: String| field_error(path, line, CURVE[0], m);
    let c = read_curve(p).map_err(|e| err(error_chain(&e)))?;
    let ipk = peak_row(&c);
    let [xpk, fpk] = c[ipk];
    if (fpk - max_load).abs() > CURVE_PEAK_TOL * max_load {
        return Err(err(format!(
            "{}: its largest load {fpk} N differs from the row's max_load_N = {max_load} N by more than {} %",
            p.display(),
            100.0 * CURVE_PEAK_TOL
        )));
    }
    let (w, pp) = curve_features(&c, ipk);
    if w.is_none() {
        return Err(err(format!(
            "{}: gives no `pre_peak_work_ratio`: its peak ({fpk} N at {xpk} mm) is its first row",
            p.display()
        )));
    }
    Ok((w, pp))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(t: &str) -> Result<MeasuredSet, MeasuredError> {
        MeasuredSet::parse(t, Path::new("m.csv"))
    }

    fn err(t: &str) -> String {
        parse(t).unwrap_err().to_string()
    }

    const H: &str = "sample_id,moisture_content_pct,max_load_N";

    #[test]
    fn bad_values_name_line_and_column() {
        let e = err(&format!("{H}\n# note\na,12.4,80.1\nb,13,abc\n"));
        assert!(
            e.contains("m.csv, line 4, column `max_load_N`") && e.contains("abc"),
            "{e}"
        );
        let e = err(&format!("{H}\na,7.4,-1\nb,9,2\n"));
        assert!(
            e.contains("line 2") && e.contains("max_load_N") && e.contains("-1"),
            "{e}"
        );
        let e = err(&format!("{H}\na,7.4,90\nb,12.x,80\n"));
        assert!(
            e.contains("line 3") && e.contains("moisture_content_pct"),
            "{e}"
        );
        for w in ["0", "100", "-1", "inf"] {
            let e = err(&format!("{H}\na,{w},90\n"));
            assert!(e.contains("outside (0, 100)"), "{w}: {e}");
        }
        let e = err(&format!("{H},length_mm\na,7.4,90,10\nb,12,80,1e300\n"));
        assert!(
            e.contains("line 3") && e.contains("length_mm") && e.contains("above"),
            "{e}"
        );
        let e = err(&format!("{H}\na,7.4,90\n,12,80\n"));
        assert!(e.contains("line 3") && e.contains("sample_id"), "{e}");
        let e = err(&format!("{H}\na,7.4\n"));
        assert!(
            e.contains("line 2") && e.contains("2 fields, the header has 3"),
            "{e}"
        );
        let e = err(&format!("{H},post_peak_load_ratio\na,7.4,90,1.5\n"));
        assert!(
            e.contains("post_peak_load_ratio") && e.contains("cannot exceed 1"),
            "{e}"
        );
    }

    #[test]
    fn column_rules() {
        let e = err("sample_id,max_load_N\na,3\n");
        assert!(
            e.contains("line 1") && e.contains("moisture_content_pct") && e.contains("missing"),
            "{e}"
        );
        let e = err("sample_id,moisture,max_load_N\na,7.4,1\n");
        assert!(
            e.contains("`moisture`") && e.contains("unknown column"),
            "{e}"
        );
        let e = err("sample_id,moisture_content_pct,Max_Load_N\na,7.4,1\n");
        assert!(e.contains("did you mean `max_load_N`"), "{e}");
        let e = err(&format!("{H},MAX_LOAD_N\na,7.4,1,2\n"));
        assert!(e.contains("line 1") && e.contains("appears twice"), "{e}");
        let e = err(&format!("{H},curve_csv,curve\na,7.4,90,,\n"));
        assert!(e.contains("both `curve_csv`"), "{e}");
        // a trailing comma on every line; the columns `synth` writes
        let m = parse(&format!("{H},\na,7.4,90,\nb,9,85,\n")).unwrap();
        assert_eq!(m.samples.len(), 2);
        let m = parse(
            "sample_id,moisture_content_pct,length_mm,max_load_N,displacement_at_max_mm,initial_stiffness_N_per_mm,pre_peak_work_ratio,post_peak_load_ratio,loading_speed_mm_per_min\n\
             a,7.4,10,90,1.2,80,0.5,0.9,30\nb,9,10,85,,75,0.5,0.9,30\n",
        )
        .unwrap();
        let s = &m.samples[1];
        assert_eq!(
            (
                s.displacement_at_max_mm,
                s.initial_stiffness_n_per_mm,
                s.length_mm
            ),
            (None, Some(75.0), Some(10.0))
        );
        assert_eq!(s.loading_speed_mm_per_min, Some(30.0));
    }

    #[test]
    fn sample_ids_repeat_only_across_levels() {
        let e = err(&format!("{H}\na,7.4,90\nb,9,85\na,7.401,91\n"));
        assert!(
            e.contains("line 4") && e.contains("`a`") && e.contains("line 2"),
            "{e}"
        );
        assert!(parse(&format!("{H}\na,7.4,90\na,9,85\n")).is_ok());
    }

    #[test]
    fn crlf_and_lf_files_give_the_same_lines() {
        let lf = format!("# lab A\n{H}\na,7.4,90\n\nb,9,85\nc,9,x\n");
        let crlf = lf.replace('\n', "\r\n");
        for t in [&lf, &crlf] {
            let e = err(t);
            assert!(e.contains("line 6, column `max_load_N`"), "{e}");
        }
        let m = parse(&crlf.replace("c,9,x", "c,9,84")).unwrap();
        let lines: Vec<u64> = m.samples.iter().map(|s| s.line).collect();
        assert_eq!(lines, [3, 5, 6]);
    }

    #[test]
    fn replicates_are_grouped_to_a_hundredth_of_a_percent() {
        let m = parse(&format!(
            "# comment\n{H},length_mm\na,7.4,90,10\nb,7.401,92,\nc,12,80,9\n"
        ))
        .unwrap();
        let l = m.levels();
        assert_eq!(l.len(), 2);
        assert_eq!((l[0].moisture_content_pct, l[0].n), (7.4, 2));
        assert!((l[0].mean_load_n - 91.0).abs() < 1e-12);
        assert!((l[0].sd_load_n.unwrap() - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(m.samples[2].line, 5);
        assert_eq!(m.groups()[1].1, vec![2]);
        let e = m.require_levels(3, "a diagnosis").unwrap_err().to_string();
        assert!(
            e.contains("2 moisture level(s) (7.4, 12 %)") && e.contains("at least 3"),
            "{e}"
        );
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
        let at = dir.path().join("m.csv");
        let m = MeasuredSet::parse(&format!("{H},curve_csv\na,12.4,100,a.csv\n"), &at).unwrap();
        let s = &m.samples[0];
        assert!((s.pre_peak_work_ratio.unwrap() - 0.5).abs() < 1e-9);
        assert!((s.post_peak_load_ratio.unwrap() - 0.7).abs() < 1e-9);
        // the alias
        let m = MeasuredSet::parse(&format!("{H},curve\na,12.4,100,a.csv\n"), &at).unwrap();
        assert_eq!(
            m.samples[0].curve_csv.as_deref(),
            Some(dir.path().join("a.csv").as_path())
        );
        let e = MeasuredSet::parse(&format!("{H},curve_csv\na,12.4,150,a.csv\n"), &at)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("differs"), "{e}");
        std::fs::write(
            dir.path().join("b.csv"),
            "displacement_mm,load_N\n0,0\n0.1,x\n",
        )
        .unwrap();
        let e = MeasuredSet::parse(&format!("{H},curve_csv\na,12.4,100,b.csv\n"), &at)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 2") && e.contains("b.csv") && e.contains("line 3"),
            "{e}"
        );
        let e = MeasuredSet::parse(&format!("{H},curve_csv\na,12.4,100,none.csv\n"), &at)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot read") && e.contains("none.csv"), "{e}");
    }
}
