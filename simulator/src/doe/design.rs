//! The [`Design`] type: coded points, named factors, randomised run order and
//! CSV output.

use std::io::Write;

use fertibond_predictor::FactorCoding;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Errors while building or writing a design.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DesignError {
    /// No generator exists for this size or factor count.
    #[error("{kind}: {why}")]
    Unsupported {
        /// The design family.
        kind: &'static str,
        /// Why.
        why: String,
    },
    /// A factor's range is unusable.
    #[error("factor `{name}`: range [{low}, {high}] needs finite low < high")]
    BadRange {
        /// The factor.
        name: String,
        /// Its low level.
        low: f64,
        /// Its high level.
        high: f64,
    },
    /// A factor name or column cannot be written as a CSV header field.
    #[error("factor {name:?}: {why}")]
    BadName {
        /// The name or column as given.
        name: String,
        /// What is wrong with it.
        why: &'static str,
    },
    /// Two factors would write the same CSV column.
    #[error(
        "column {column:?} would be written twice (factor names must differ; a factor's \
         name is its column up to the first `_`, and `coded_<name>` is written per factor)"
    )]
    DuplicateColumn {
        /// The repeated column.
        column: String,
    },
    /// A design point decodes to a non-finite actual value.
    #[error(
        "factor `{name}`: coded value {} decodes to {actual}, which is not finite",
        format_value(*.coded)
    )]
    NotFinite {
        /// The factor.
        name: String,
        /// The coded value.
        coded: f64,
        /// Its decoded (actual) value.
        actual: f64,
    },
    /// A path's step or point is not finite.
    #[error(
        "factor #{factor} at step {step} of the path: coded {}, actual {} \
         (not finite: the step is too large)",
        format_value(*.coded),
        format_value(*.actual)
    )]
    PathNotFinite {
        /// The factor, 1-based in the order given.
        factor: usize,
        /// The path's step (0: the start).
        step: usize,
        /// The coded value there.
        coded: f64,
        /// The actual value there.
        actual: f64,
    },
    /// The factor list does not match the design.
    #[error("{0}")]
    Mismatch(String),
    /// Writing the CSV failed.
    #[error("writing the design: {0}")]
    Io(#[from] std::io::Error),
}

/// A factor of a design: its name, CSV column and actual range.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignFactor {
    /// Short name (e.g. `A`).
    pub name: String,
    /// The CSV column for actual values, with its unit (e.g. `A_N_per_m3`).
    pub column: String,
    /// The coding (actual value at −1 is `low`, at +1 is `high`).
    pub coding: FactorCoding,
}

impl DesignFactor {
    /// A factor named `name` with column `column` spanning `[low, high]`.
    ///
    /// The name and the column must be non-empty and free of `,`, `"` and
    /// control characters (they become CSV header fields, written unquoted).
    pub fn new(name: &str, column: &str, low: f64, high: f64) -> Result<Self, DesignError> {
        check_name(name)?;
        check_name(column)?;
        if !(low.is_finite() && high.is_finite() && low < high) {
            return Err(DesignError::BadRange {
                name: name.into(),
                low,
                high,
            });
        }
        let coding = FactorCoding::from_range(low, high).map_err(|_| DesignError::BadRange {
            name: name.into(),
            low,
            high,
        })?;
        Ok(Self {
            name: name.into(),
            column: column.into(),
            coding,
        })
    }

    /// Parses `COLUMN=LOW,HIGH` (e.g. `A_N_per_m3=2.24e10,3.36e10`); the
    /// factor name is the column up to its first `_`.
    pub fn parse(spec: &str) -> Result<Self, DesignError> {
        let bad =
            || DesignError::Mismatch(format!("factor spec `{spec}`: expected COLUMN=LOW,HIGH"));
        let (col, range) = spec.split_once('=').ok_or_else(bad)?;
        let (lo, hi) = range.split_once(',').ok_or_else(bad)?;
        let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
        let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
        let col = col.trim();
        let name = col.split('_').next().unwrap_or(col);
        Self::new(name, col, lo, hi)
    }
}

/// Refuses a name that cannot be written as an unquoted CSV header field.
fn check_name(name: &str) -> Result<(), DesignError> {
    let why = if name.trim().is_empty() {
        "the name is empty"
    } else if name.contains(',') {
        "the name contains `,` (the CSV separator)"
    } else if name.contains('"') {
        "the name contains `\"`"
    } else if name.chars().any(char::is_control) {
        "the name contains a control character (newline, tab, ...)"
    } else {
        return Ok(());
    };
    Err(DesignError::BadName {
        name: name.into(),
        why,
    })
}

/// Refuses a CSV header that names a column twice.
pub fn check_unique_columns(head: &[String]) -> Result<(), DesignError> {
    let mut seen = std::collections::HashSet::new();
    for c in head {
        if !seen.insert(c.as_str()) {
            return Err(DesignError::DuplicateColumn { column: c.clone() });
        }
    }
    Ok(())
}

/// A design: coded points in standard order and the order to run them in.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// The family, e.g. `plackett-burman-12`, `box-behnken`, `ccd-rotatable`.
    pub kind: String,
    /// Number of real factors (the first columns of each point).
    pub factors: usize,
    /// Number of dummy columns after them (Plackett-Burman only).
    pub dummies: usize,
    /// The coded points in standard order, `factors + dummies` values each.
    pub points: Vec<Vec<f64>>,
    /// `run_order[r]` is the standard-order index of the r-th run.
    pub run_order: Vec<usize>,
    /// The seed that produced `run_order` (None: standard order).
    pub seed: Option<u64>,
}

impl Design {
    /// Runs in standard order.
    pub(crate) fn new(kind: String, factors: usize, dummies: usize, points: Vec<Vec<f64>>) -> Self {
        let n = points.len();
        Self {
            kind,
            factors,
            dummies,
            points,
            run_order: (0..n).collect(),
            seed: None,
        }
    }

    /// The number of runs.
    pub fn runs(&self) -> usize {
        self.points.len()
    }

    /// The same design with its run order shuffled by `seed` (ChaCha8,
    /// Fisher-Yates; the same seed always gives the same order).
    pub fn randomized(mut self, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut order: Vec<usize> = (0..self.points.len()).collect();
        order.shuffle(&mut rng);
        self.run_order = order;
        self.seed = Some(seed);
        self
    }

    /// The real factors' coded settings of the r-th run (in run order).
    pub fn coded_run(&self, r: usize) -> &[f64] {
        &self.points[self.run_order[r]][..self.factors]
    }

    /// The real factors' actual settings of every run, in run order (the
    /// points to simulate), decoded through each factor's coding.
    pub fn actual_runs(&self, factors: &[DesignFactor]) -> Result<Vec<Vec<f64>>, DesignError> {
        if factors.len() != self.factors {
            return Err(DesignError::Mismatch(format!(
                "{} factors given for a {}-factor {} design",
                factors.len(),
                self.factors,
                self.kind
            )));
        }
        Ok((0..self.runs())
            .map(|r| {
                self.coded_run(r)
                    .iter()
                    .zip(factors)
                    .map(|(c, f)| tidy(f.coding.decode(*c)))
                    .collect()
            })
            .collect())
    }

    /// Codes actual settings (one row per run, one value per factor) with
    /// the factors' codings.
    pub fn code_rows(rows: &[Vec<f64>], factors: &[DesignFactor]) -> Vec<Vec<f64>> {
        rows.iter()
            .map(|r| {
                r.iter()
                    .zip(factors)
                    .map(|(a, f)| f.coding.code(*a))
                    .collect()
            })
            .collect()
    }

    /// The CSV header [`write_csv`](Self::write_csv) writes, after checking
    /// that `factors` match the design, that no column is named twice and
    /// that every point decodes to finite actual values.
    pub fn csv_header(&self, factors: &[DesignFactor]) -> Result<Vec<String>, DesignError> {
        if factors.len() != self.factors {
            return Err(DesignError::Mismatch(format!(
                "{} factors given for a {}-factor {} design",
                factors.len(),
                self.factors,
                self.kind
            )));
        }
        let mut head = vec![
            "run".to_string(),
            "std_order".to_string(),
            "seed".to_string(),
        ];
        head.extend(factors.iter().map(|f| format!("coded_{}", f.name)));
        head.extend((1..=self.dummies).map(|k| format!("coded_dummy{k}")));
        head.extend(factors.iter().map(|f| f.column.clone()));
        check_unique_columns(&head)?;
        for p in &self.points {
            for (f, c) in factors.iter().zip(p) {
                let actual = f.coding.decode(*c);
                if !actual.is_finite() {
                    return Err(DesignError::NotFinite {
                        name: f.name.clone(),
                        coded: *c,
                        actual,
                    });
                }
            }
        }
        Ok(head)
    }

    /// Writes the design as CSV, in run order: `run`, `std_order`
    /// (1-based), `seed` (the randomisation seed on every row, empty for
    /// standard order), then `coded_<name>` per factor (and
    /// `coded_dummy<k>`), then the actual value in each factor's column.
    /// Nothing is written when [`csv_header`](Self::csv_header) refuses.
    pub fn write_csv<W: Write>(
        &self,
        mut w: W,
        factors: &[DesignFactor],
    ) -> Result<(), DesignError> {
        let head = self.csv_header(factors)?;
        let seed = self.seed.map_or(String::new(), |s| s.to_string());
        writeln!(w, "{}", head.join(","))?;
        for r in 0..self.runs() {
            let s = self.run_order[r];
            let p = &self.points[s];
            let mut row = vec![(r + 1).to_string(), (s + 1).to_string(), seed.clone()];
            row.extend(p.iter().map(|v| fmt_coded(*v)));
            row.extend(
                factors
                    .iter()
                    .zip(p)
                    .map(|(f, v)| format_value(tidy(f.coding.decode(*v)))),
            );
            writeln!(w, "{}", row.join(","))?;
        }
        Ok(())
    }
}

/// `v` rounded to 12 significant digits, so that decoded levels print as the
/// decimals they stand for (0.33, not 0.32999999999999996).
pub fn tidy(v: f64) -> f64 {
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// Magnitudes from which values are written in scientific notation.
const SCIENTIFIC_FROM: f64 = 1e15;

/// `v` for a CSV cell: plain decimal (`{}`), or scientific notation from a
/// magnitude of 10^15 on (so a huge value is not written as hundreds of
/// digits).
pub fn format_value(v: f64) -> String {
    if v.abs() >= SCIENTIFIC_FROM {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A coded value: an integer as such, else six decimals; scientific from a
/// magnitude of 10^15 on (an integer there would not fit the `i64` it was
/// once cast to).
fn fmt_coded(v: f64) -> String {
    if v.abs() >= SCIENTIFIC_FROM {
        format!("{v:e}")
    } else if v == v.round() {
        format!("{}", v as i64)
    } else {
        format!("{v:.6}")
    }
}
