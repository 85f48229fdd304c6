//! The user's inputs: measured compression results and the material file.
//!
//! # Measured data (`--measured FILE.csv`)
//!
//! CSV with a header row. Required columns: `sample_id`,
//! `moisture_content_pct` (%), `max_load_N` (N). Optional:
//! `displacement_at_max_mm` (mm), `length_mm` (mm) and `curve_csv` (or its
//! older name `curve`: a path to a force-displacement CSV). The format's
//! columns that only `diagnose` uses (stiffness, curve features, loading
//! speed) are accepted and ignored; other columns are refused, so a typo
//! does not pass silently. Lines starting with `#` are comments. Each row is one
//! sample; several rows may share a moisture (replicates), and the
//! moisture-level mean is what the validation compares with. Errors name
//! the file, the line and the column.
//!
//! # Material file (`--material FILE.toml`)
//!
//! Tables 1 and 2 of the paper as TOML (unknown keys refused; toml's errors
//! give line and column):
//!
//! ```toml
//! [pellet]                       # Table 1
//! youngs_modulus_pa = 2.6e8      # Pa
//! poisson_ratio = 0.30           # -
//! density_kg_per_m3 = 1000.32    # kg/m^3, the pellet's bulk density
//!
//! [[contact]]                    # Table 2, one table per moisture
//! moisture_content_pct = 7.40
//! ff_restitution = [0.25, 0.33]  # [min, max], fertilizer-fertilizer
//! ff_static_friction = [0.66, 0.92]
//! ff_rolling_friction = [0.10, 0.14]
//! fs_restitution = [0.22, 0.37]  # fertilizer-steel
//! fs_static_friction = [0.32, 0.41]
//! fs_rolling_friction = [0.11, 0.18]
//! ```
//!
//! The contact coefficients used in every run are, as in the paper
//! (section 2.3.3, "the median value common to each of their moisture
//! content determination ranges"), the midpoints of the intersection of the
//! rows' `[min, max]` ranges; an empty intersection is an error naming the
//! coefficient. Without `--material` the same is read from
//! `data/measured/table1_intrinsic.csv` and
//! `data/measured/table2_contact_ranges.csv`; `data/material/paper.toml` is
//! that default written in this format.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::dem::{InteractionCoefficients, Material};

/// Errors reading the user's files. Each names the file, the line and the
/// field.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The file cannot be read.
    #[error("cannot read {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A row or field is wrong.
    #[error("{}{}, field `{field}`: {message}", path.display(), line_of(*line))]
    Field {
        /// The file.
        path: PathBuf,
        /// 1-based line (0: the whole file).
        line: u64,
        /// The column or key.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The TOML is malformed (the message gives line and column).
    #[error("{path}: {message}")]
    Toml {
        /// The file.
        path: PathBuf,
        /// toml's message, with line, column and key.
        message: String,
    },
}

/// `, line N`, or nothing for line 0 (an error about the whole file, such
/// as a TOML key).
fn line_of(line: u64) -> String {
    if line == 0 {
        String::new()
    } else {
        format!(", line {line}")
    }
}

fn field(path: &Path, line: u64, field: &str, message: impl Into<String>) -> InputError {
    InputError::Field {
        path: path.to_path_buf(),
        line,
        field: field.to_string(),
        message: message.into(),
    }
}

/// One measured sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    /// Sample id.
    pub sample_id: String,
    /// Moisture content (%).
    pub moisture_content_pct: f64,
    /// Maximum load (N).
    pub max_load_n: f64,
    /// Displacement at the maximum (mm), if measured.
    pub displacement_at_max_mm: Option<f64>,
    /// Pellet length (mm), if measured.
    pub length_mm: Option<f64>,
    /// Path of the force-displacement curve, if given.
    pub curve: Option<PathBuf>,
    /// 1-based line in the file.
    pub line: u64,
}

/// Measured samples and where they came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measured {
    /// The file.
    pub path: PathBuf,
    /// The samples in file order.
    pub samples: Vec<Sample>,
}

/// The mean over the samples of one moisture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MoistureLevel {
    /// Moisture content (%).
    pub moisture_content_pct: f64,
    /// Mean maximum load (N).
    pub mean_load_n: f64,
    /// Sample standard deviation of the load (N), with 2 or more samples.
    pub sd_load_n: Option<f64>,
    /// Number of samples.
    pub n: usize,
}

/// The columns of the measured-data format (`data/README.md`) that the
/// regeneration reads (`curve` is the older name of `curve_csv`).
const MEASURED_COLUMNS: [&str; 7] = [
    "sample_id",
    "moisture_content_pct",
    "max_load_N",
    "displacement_at_max_mm",
    "length_mm",
    "curve_csv",
    "curve",
];

/// Columns of the same format that only the discrepancy workflow uses:
/// accepted and ignored here, so that one file serves both commands.
const IGNORED_COLUMNS: [&str; 4] = [
    "initial_stiffness_N_per_mm",
    "pre_peak_work_ratio",
    "post_peak_load_ratio",
    "loading_speed_mm_per_min",
];

impl Measured {
    /// Reads and checks a measured-data CSV.
    pub fn read(path: &Path) -> Result<Self, InputError> {
        let text = std::fs::read_to_string(path).map_err(|source| InputError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(path, &text)
    }

    /// Parses measured-data CSV text (`path` only names it in errors).
    pub fn parse(path: &Path, text: &str) -> Result<Self, InputError> {
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .flexible(false)
            .from_reader(text.as_bytes());
        let header: Vec<String> = rdr
            .headers()
            .map_err(|e| field(path, 1, "header", e.to_string()))?
            .iter()
            .map(str::to_string)
            .collect();
        for (i, h) in header.iter().enumerate() {
            if h.is_empty() {
                continue; // a trailing comma (spreadsheets write one on every line)
            }
            if !MEASURED_COLUMNS.contains(&h.as_str()) && !IGNORED_COLUMNS.contains(&h.as_str()) {
                return Err(field(
                    path,
                    1,
                    h,
                    format!(
                        "unknown column {} (accepted: {}; ignored: {})",
                        i + 1,
                        MEASURED_COLUMNS.join(", "),
                        IGNORED_COLUMNS.join(", ")
                    ),
                ));
            }
            if header[..i].contains(h) {
                return Err(field(path, 1, h, "column appears twice"));
            }
        }
        let col = |name: &str| header.iter().position(|h| h == name);
        let need = |name: &str| {
            col(name).ok_or_else(|| field(path, 1, name, "required column is missing"))
        };
        let (c_id, c_m, c_y) = (
            need("sample_id")?,
            need("moisture_content_pct")?,
            need("max_load_N")?,
        );
        let (c_d, c_l, c_c) = (
            col("displacement_at_max_mm"),
            col("length_mm"),
            col("curve_csv").or_else(|| col("curve")),
        );
        if col("curve_csv").is_some() && col("curve").is_some() {
            return Err(field(
                path,
                1,
                "curve",
                "both `curve_csv` and its older name `curve` are given",
            ));
        }
        let mut samples = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                field(path, line, "row", e.to_string())
            })?;
            let line = rec.position().map_or(0, |p| p.line());
            let get = |c: usize| rec.get(c).unwrap_or("");
            let num = |c: usize, name: &str, min_excl: f64, max: f64| -> Result<f64, InputError> {
                let s = get(c);
                let v: f64 = s
                    .parse()
                    .map_err(|_| field(path, line, name, format!("{s:?} is not a number")))?;
                if !(v.is_finite() && v > min_excl && v <= max) {
                    return Err(field(
                        path,
                        line,
                        name,
                        format!("{v} is outside ({min_excl}, {max}]"),
                    ));
                }
                Ok(v)
            };
            let opt = |c: Option<usize>, name: &str, max: f64| -> Result<Option<f64>, InputError> {
                match c {
                    Some(c) if !get(c).is_empty() => num(c, name, 0.0, max).map(Some),
                    _ => Ok(None),
                }
            };
            let id = get(c_id).to_string();
            if id.is_empty() {
                return Err(field(path, line, "sample_id", "empty"));
            }
            samples.push(Sample {
                sample_id: id,
                moisture_content_pct: num(c_m, "moisture_content_pct", 0.0, 100.0)?,
                max_load_n: num(c_y, "max_load_N", 0.0, 1e6)?,
                displacement_at_max_mm: opt(c_d, "displacement_at_max_mm", 1e3)?,
                length_mm: opt(c_l, "length_mm", 1e3)?,
                curve: c_c.map(get).filter(|s| !s.is_empty()).map(PathBuf::from),
                line,
            });
        }
        let m = Measured {
            path: path.to_path_buf(),
            samples,
        };
        if m.levels().len() < 2 {
            return Err(field(
                path,
                0,
                "moisture_content_pct",
                "at least two distinct moistures are needed to fit load against moisture",
            ));
        }
        Ok(m)
    }

    /// The samples grouped by moisture (exact value), in increasing moisture.
    pub fn levels(&self) -> Vec<MoistureLevel> {
        let mut ms: Vec<f64> = self
            .samples
            .iter()
            .map(|s| s.moisture_content_pct)
            .collect();
        ms.sort_by(f64::total_cmp);
        ms.dedup();
        ms.into_iter()
            .map(|m| {
                let y: Vec<f64> = self
                    .samples
                    .iter()
                    .filter(|s| s.moisture_content_pct == m)
                    .map(|s| s.max_load_n)
                    .collect();
                let n = y.len();
                let mean = y.iter().sum::<f64>() / n as f64;
                let sd = (n > 1).then(|| {
                    (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
                });
                MoistureLevel {
                    moisture_content_pct: m,
                    mean_load_n: mean,
                    sd_load_n: sd,
                    n,
                }
            })
            .collect()
    }
}

/// Table 1: the pellet's intrinsic properties.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PelletMaterial {
    /// Young's modulus (Pa).
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio (-).
    pub poisson_ratio: f64,
    /// Bulk density of the pellet (kg/m^3).
    pub density_kg_per_m3: f64,
}

/// Table 2: one moisture's measured ranges, each `[min, max]` (-).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactRanges {
    /// Moisture content (%).
    pub moisture_content_pct: f64,
    /// Fertilizer-fertilizer restitution.
    pub ff_restitution: [f64; 2],
    /// Fertilizer-fertilizer static friction.
    pub ff_static_friction: [f64; 2],
    /// Fertilizer-fertilizer rolling friction.
    pub ff_rolling_friction: [f64; 2],
    /// Fertilizer-steel restitution.
    pub fs_restitution: [f64; 2],
    /// Fertilizer-steel static friction.
    pub fs_static_friction: [f64; 2],
    /// Fertilizer-steel rolling friction.
    pub fs_rolling_friction: [f64; 2],
}

impl ContactRanges {
    fn named(&self) -> [(&'static str, [f64; 2]); 6] {
        [
            ("ff_restitution", self.ff_restitution),
            ("ff_static_friction", self.ff_static_friction),
            ("ff_rolling_friction", self.ff_rolling_friction),
            ("fs_restitution", self.fs_restitution),
            ("fs_static_friction", self.fs_static_friction),
            ("fs_rolling_friction", self.fs_rolling_friction),
        ]
    }
}

/// The material file: Tables 1 and 2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialFile {
    /// Table 1.
    pub pellet: PelletMaterial,
    /// Table 2, one entry per moisture.
    pub contact: Vec<ContactRanges>,
}

/// The contact coefficients used in the simulations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactChoice {
    /// Pellet-pellet.
    pub pellet_pellet: InteractionCoefficients,
    /// Pellet-steel.
    pub pellet_plate: InteractionCoefficients,
}

impl MaterialFile {
    /// Reads a TOML material file.
    pub fn read(path: &Path) -> Result<Self, InputError> {
        let text = std::fs::read_to_string(path).map_err(|source| InputError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let m: MaterialFile = toml::from_str(&text).map_err(|e| InputError::Toml {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        m.validate(path)?;
        Ok(m)
    }

    /// Reads the default from `data/measured/` (Tables 1 and 2 as CSV).
    pub fn from_data_dir(data: &Path) -> Result<Self, InputError> {
        let t1 = data.join("measured/table1_intrinsic.csv");
        let t2 = data.join("measured/table2_contact_ranges.csv");
        let rows1 = csv_rows(&t1)?;
        let (line, r) = rows1
            .first()
            .ok_or_else(|| field(&t1, 2, "row", "no data row"))?;
        let pellet = PelletMaterial {
            youngs_modulus_pa: r.num(&t1, *line, "elastic_modulus_Pa")?,
            poisson_ratio: r.num(&t1, *line, "poisson_ratio")?,
            density_kg_per_m3: r.num(&t1, *line, "density_kg_per_m3")?,
        };
        let mut contact = Vec::new();
        for (line, r) in csv_rows(&t2)? {
            let pair = |name: &str| -> Result<[f64; 2], InputError> {
                Ok([
                    r.num(&t2, line, &format!("{name}_min"))?,
                    r.num(&t2, line, &format!("{name}_max"))?,
                ])
            };
            contact.push(ContactRanges {
                moisture_content_pct: r.num(&t2, line, "moisture_content_pct")?,
                ff_restitution: pair("ff_restitution")?,
                ff_static_friction: pair("ff_static_friction")?,
                ff_rolling_friction: pair("ff_rolling_friction")?,
                fs_restitution: pair("fs_restitution")?,
                fs_static_friction: pair("fs_static_friction")?,
                fs_rolling_friction: pair("fs_rolling_friction")?,
            });
        }
        let m = MaterialFile { pellet, contact };
        m.validate(&t2)?;
        Ok(m)
    }

    fn validate(&self, path: &Path) -> Result<(), InputError> {
        let p = &self.pellet;
        let chk = |name: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && v > lo && v < hi {
                Ok(())
            } else {
                Err(field(path, 0, name, format!("{v} is outside ({lo}, {hi})")))
            }
        };
        chk("pellet.youngs_modulus_pa", p.youngs_modulus_pa, 0.0, 1e13)?;
        chk("pellet.poisson_ratio", p.poisson_ratio, -1.0, 0.5)?;
        chk("pellet.density_kg_per_m3", p.density_kg_per_m3, 0.0, 1e5)?;
        if self.contact.is_empty() {
            return Err(field(path, 0, "contact", "no Table 2 rows"));
        }
        for (i, c) in self.contact.iter().enumerate() {
            let w = c.moisture_content_pct;
            let key = format!("contact[{i}].moisture_content_pct");
            if !(w.is_finite() && (0.0..100.0).contains(&w)) {
                return Err(field(path, 0, &key, format!("{w} is outside [0, 100)")));
            }
            if let Some(j) = self.contact[..i]
                .iter()
                .position(|d| d.moisture_content_pct == w)
            {
                return Err(field(
                    path,
                    0,
                    &key,
                    format!("moisture {w} % already has a row (contact[{j}])"),
                ));
            }
            for (name, [lo, hi]) in c.named() {
                let key = format!("contact[{i}].{name}");
                if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo <= hi) {
                    return Err(field(path, 0, &key, format!("[{lo}, {hi}] is not a range")));
                }
                if name.ends_with("restitution") && hi > 1.0 {
                    return Err(field(path, 0, &key, format!("restitution {hi} exceeds 1")));
                }
            }
        }
        self.choice(path).map(|_| ())
    }

    /// The midpoints of the intersections of the rows' ranges, rounded to
    /// 1e-9 so that the paper's decimal tables give exactly the values of
    /// `dem::material`'s defaults (`fertibond simulate`'s contact values).
    pub fn choice(&self, path: &Path) -> Result<ContactChoice, InputError> {
        let mut mid = [0.0; 6];
        for (k, m) in mid.iter_mut().enumerate() {
            let mut lo = f64::NEG_INFINITY;
            let mut hi = f64::INFINITY;
            let mut name = "";
            for c in &self.contact {
                let (n, [a, b]) = c.named()[k];
                name = n;
                lo = lo.max(a);
                hi = hi.min(b);
            }
            if lo > hi {
                return Err(field(
                    path,
                    0,
                    name,
                    format!("the moisture rows' ranges do not overlap (largest min {lo} > smallest max {hi})"),
                ));
            }
            *m = decimal_midpoint(lo, hi);
        }
        Ok(ContactChoice {
            pellet_pellet: InteractionCoefficients {
                restitution: mid[0],
                friction: mid[1],
                rolling_friction: mid[2],
            },
            pellet_plate: InteractionCoefficients {
                restitution: mid[3],
                friction: mid[4],
                rolling_friction: mid[5],
            },
        })
    }

    /// The pellet as the DEM's material.
    pub fn dem_material(&self) -> Material {
        Material {
            youngs_modulus_pa: self.pellet.youngs_modulus_pa,
            poisson_ratio: self.pellet.poisson_ratio,
            density_kg_per_m3: self.pellet.density_kg_per_m3,
        }
    }
}

struct Row {
    header: Vec<String>,
    values: Vec<String>,
}

impl Row {
    fn num(&self, path: &Path, line: u64, name: &str) -> Result<f64, InputError> {
        let i = self
            .header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| field(path, 1, name, "required column is missing"))?;
        let s = self.values.get(i).map(String::as_str).unwrap_or("");
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| field(path, line, name, format!("{s:?} is not a finite number")))
    }
}

fn csv_rows(path: &Path) -> Result<Vec<(u64, Row)>, InputError> {
    let text = std::fs::read_to_string(path).map_err(|source| InputError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| field(path, 1, "header", e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut out = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            field(
                path,
                e.position().map_or(0, |p| p.line()),
                "row",
                e.to_string(),
            )
        })?;
        let line = rec.position().map_or(0, |p| p.line());
        out.push((
            line,
            Row {
                header: header.clone(),
                values: rec.iter().map(str::to_string).collect(),
            },
        ));
    }
    Ok(out)
}

/// `(lo + hi) / 2` rounded to 1e-9, so that decimal table entries give
/// their decimal midpoint. The plain `0.5 * (0.75 + 0.89)` is
/// `0.8200000000000001`, one ulp above the `0.82` that `fertibond simulate`
/// uses by default; a brittle run can be that sensitive: with that ulp (and
/// two like it) the quick screening run pb-08 peaked at 358.74 N, with the
/// decimal values at 328.28 N (measured 13 Dec 2026).
fn decimal_midpoint(lo: f64, hi: f64) -> f64 {
    const SCALE: f64 = 1e9;
    let m = 0.5 * (lo + hi);
    let r = (m * SCALE).round() / SCALE;
    // a midpoint with more digits than the scale keeps its exact value
    if (r - m).abs() <= 1e-12 * m.abs().max(1.0) {
        r
    } else {
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_measured_rows_name_line_and_field() {
        let p = Path::new("m.csv");
        let e = Measured::parse(
            p,
            "sample_id,moisture_content_pct,max_load_N\na,7.4,90\nb,x,80\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("line 3") && e.contains("moisture_content_pct"),
            "{e}"
        );
        let e = Measured::parse(
            p,
            "sample_id,moisture_content_pct,max_load_N\na,7.4,-1\nb,9,2\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 2") && e.contains("max_load_N"), "{e}");
        // the discrepancy workflow's columns (what `synth` writes) are
        // accepted and ignored; a typo still is not
        let m = Measured::parse(
            p,
            "sample_id,moisture_content_pct,length_mm,max_load_N,displacement_at_max_mm,initial_stiffness_N_per_mm,pre_peak_work_ratio,post_peak_load_ratio\n\
             a,7.4,10,90,1.2,80,0.5,0.9\nb,9,10,85,1.1,75,0.5,0.9\n",
        )
        .unwrap();
        assert_eq!(m.samples.len(), 2);
        let e = Measured::parse(
            p,
            "sample_id,moisture_content_pct,max_load_N,curve_csv,curve\na,7.4,90,,\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("both `curve_csv`"), "{e}");
        // a trailing comma on every line
        let m = Measured::parse(
            p,
            "sample_id,moisture_content_pct,max_load_N,\na,7.4,90,\nb,9,85,\n",
        )
        .unwrap();
        assert_eq!(m.samples.len(), 2);
        let e = Measured::parse(p, "sample_id,moisture,max_load_N\na,7.4,1\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("moisture") && e.contains("unknown column"),
            "{e}"
        );
        let e = Measured::parse(p, "sample_id,moisture_content_pct,max_load_N\na,7.4\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2"), "{e}");
    }

    #[test]
    fn replicates_are_grouped() {
        let m = Measured::parse(
            Path::new("m.csv"),
            "# comment\nsample_id,moisture_content_pct,max_load_N,length_mm\na,7.4,90,10\nb,7.4,92,\nc,12,80,9\n",
        )
        .unwrap();
        let l = m.levels();
        assert_eq!(l.len(), 2);
        assert_eq!(l[0].n, 2);
        assert!((l[0].mean_load_n - 91.0).abs() < 1e-12);
        assert!((l[0].sd_load_n.unwrap() - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(m.samples[2].line, 5);
    }
}
