//! The parity figures (module docs of [`super`]): per point, per table, and
//! the paper's screening and Box-Behnken analyses redone on our runs.

use fertibond_predictor::Term;
use serde::Serialize;

use super::plan::run_id;
use super::{ParityOptions, ALPHA};
use crate::campaign::{RunRecord, RunSpec};
use crate::fit::{FitSettings, FittedModel, ModelKind, RunData};
use crate::paper::EdemRun;
use crate::stats::mean_sd;

/// One EDEM point and our runs at it.
#[derive(Debug, Clone, Serialize)]
pub struct PointResult {
    /// `t4-01`.
    pub label: String,
    /// Table (4, 6, 7).
    pub table: u8,
    /// Run number in the table.
    pub run: u32,
    /// A, B (N/m^3), C, D (Pa), E (mm).
    pub factors: [f64; 5],
    /// EDEM's Y1 (mm).
    pub y1_edem_mm: f64,
    /// EDEM's Y2 (N).
    pub y2_edem_n: f64,
    /// Our mean Y1 over the packings that gave a result (mm).
    pub y1_mm: Option<f64>,
    /// Our mean Y2 (N).
    pub y2_n: Option<f64>,
    /// The sample standard deviation of our Y2 over the packings (N).
    pub y2_sd_n: Option<f64>,
    /// `100 (Y2 / Y2_EDEM - 1)`, %.
    pub y2_error_pct: Option<f64>,
    /// `100 (Y1 / Y1_EDEM - 1)`, %.
    pub y1_error_pct: Option<f64>,
    /// Packings that gave a result.
    pub runs_ok: usize,
    /// Of those, runs that reached the travel cap without a peak (their Y2
    /// is a lower bound).
    pub runs_without_peak: usize,
    /// Runs that failed or have no result yet.
    pub runs_missing: usize,
}

/// The errors of one table (or of all runs, `table` 0).
#[derive(Debug, Clone, Serialize)]
pub struct TableSummary {
    /// 4, 6, 7, or 0 for all the tables run.
    pub table: u8,
    /// Points with a result.
    pub points: usize,
    /// Mean `|Y2 error|`, %.
    pub mean_abs_y2_error_pct: f64,
    /// Largest `|Y2 error|`, %, and its point.
    pub max_abs_y2_error_pct: f64,
    /// The point of the largest Y2 error.
    pub worst_y2: String,
    /// Mean signed Y2 error (bias), %.
    pub y2_bias_pct: f64,
    /// Mean `|Y1 error|`, %.
    pub mean_abs_y1_error_pct: f64,
    /// Largest `|Y1 error|`, %.
    pub max_abs_y1_error_pct: f64,
    /// Mean signed Y1 error, %.
    pub y1_bias_pct: f64,
    /// Pearson's r of our Y2 against EDEM's.
    pub y2_pearson_r: Option<f64>,
}

impl TableSummary {
    /// The table's number, or `all` for all the tables run.
    pub fn label(&self) -> String {
        if self.table == 0 {
            "all".to_string()
        } else {
            self.table.to_string()
        }
    }
}

/// One factor of the Plackett-Burman comparison.
#[derive(Debug, Clone, Serialize)]
pub struct ScreeningRow {
    /// A..E.
    pub factor: String,
    /// Our coded first-order coefficient of Y2 (N per coded unit).
    pub ours_coefficient: f64,
    /// Its p value.
    pub ours_p: Option<f64>,
    /// EDEM's (Table 4 refitted).
    pub edem_coefficient: f64,
    /// Its p value.
    pub edem_p: Option<f64>,
    /// Table 5's printed p value.
    pub table5_p: Option<String>,
    /// Whether both are significant at [`ALPHA`] or both not.
    pub same_significance: bool,
    /// Whether the coefficients have the same sign.
    pub same_sign: bool,
}

/// One term of the Box-Behnken comparison.
#[derive(Debug, Clone, Serialize)]
pub struct SurfaceRow {
    /// `A`, `A*B`, `A^2`, ...
    pub term: String,
    /// Our coded coefficient (N).
    pub ours_coefficient: f64,
    /// Its p value.
    pub ours_p: Option<f64>,
    /// EDEM's (Table 7 refitted).
    pub edem_coefficient: f64,
    /// Its p value.
    pub edem_p: Option<f64>,
}

/// Everything a parity study found.
#[derive(Debug, Clone, Serialize)]
pub struct Parity {
    /// The construction's name.
    pub construction: String,
    /// Packing seeds per point.
    pub seeds: Vec<u64>,
    /// Per point.
    pub points: Vec<PointResult>,
    /// Per table, then all together (table 0).
    pub tables: Vec<TableSummary>,
    /// The screening comparison (Table 4 run in full), by factor.
    pub screening: Option<Vec<ScreeningRow>>,
    /// Our screening model's R^2 and EDEM's.
    pub screening_r2: Option<(f64, f64)>,
    /// The Box-Behnken comparison (Table 7 run in full), by term.
    pub surface: Option<Vec<SurfaceRow>>,
    /// Our surface's R^2 and EDEM's.
    pub surface_r2: Option<(f64, f64)>,
}

/// The study's figures from the campaign's records.
pub(super) fn analyse(
    points: &[EdemRun],
    records: &[(RunSpec, Option<RunRecord>)],
    opts: &ParityOptions,
) -> Parity {
    let results: Vec<PointResult> = points
        .iter()
        .map(|p| point(p, records, &opts.seeds))
        .collect();
    let mut tables: Vec<TableSummary> = opts
        .tables
        .iter()
        .filter_map(|&t| summary(t, results.iter().filter(|r| r.table == t)))
        .collect();
    if let Some(all) = summary(0, results.iter()) {
        tables.push(all);
    }
    let (screening, screening_r2) = match screening(&results, opts) {
        Some((rows, r2)) => (Some(rows), Some(r2)),
        None => (None, None),
    };
    let (surface, surface_r2) = match surface(&results) {
        Some((rows, r2)) => (Some(rows), Some(r2)),
        None => (None, None),
    };
    Parity {
        construction: opts.base_name.clone(),
        seeds: opts.seeds.clone(),
        points: results,
        tables,
        screening,
        screening_r2,
        surface,
        surface_r2,
    }
}

/// Our runs at point `p`.
fn point(p: &EdemRun, records: &[(RunSpec, Option<RunRecord>)], seeds: &[u64]) -> PointResult {
    let ids: Vec<String> = seeds.iter().map(|&s| run_id(p, s)).collect();
    let mine: Vec<&RunRecord> = records
        .iter()
        .filter(|(s, _)| ids.contains(&s.id))
        .filter_map(|(_, r)| r.as_ref())
        .filter(|r| r.y2().is_some() && r.y1().is_some())
        .collect();
    let y2: Vec<f64> = mine.iter().filter_map(|r| r.y2()).collect();
    let y1: Vec<f64> = mine.iter().filter_map(|r| r.y1()).collect();
    let (m2, sd2) = mean_sd(&y2);
    let (m1, _) = mean_sd(&y1);
    let ok = !y2.is_empty();
    PointResult {
        label: p.label(),
        table: p.table,
        run: p.run,
        factors: p.factors,
        y1_edem_mm: p.y1_mm,
        y2_edem_n: p.y2_n,
        y1_mm: ok.then_some(m1),
        y2_n: ok.then_some(m2),
        y2_sd_n: sd2,
        y2_error_pct: ok.then(|| 100.0 * (m2 / p.y2_n - 1.0)),
        y1_error_pct: ok.then(|| 100.0 * (m1 / p.y1_mm - 1.0)),
        runs_ok: y2.len(),
        runs_without_peak: mine
            .iter()
            .filter(|r| r.peak_reached == Some(false))
            .count(),
        runs_missing: seeds.len() - y2.len(),
    }
}

/// The summary of the points of one table (`None` when none has a result).
fn summary<'a>(table: u8, pts: impl Iterator<Item = &'a PointResult>) -> Option<TableSummary> {
    let pts: Vec<&PointResult> = pts.filter(|p| p.y2_error_pct.is_some()).collect();
    if pts.is_empty() {
        return None;
    }
    let e2: Vec<f64> = pts.iter().filter_map(|p| p.y2_error_pct).collect();
    let e1: Vec<f64> = pts.iter().filter_map(|p| p.y1_error_pct).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let mean_abs = |v: &[f64]| v.iter().map(|x| x.abs()).sum::<f64>() / v.len() as f64;
    let max_abs = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let worst = pts
        .iter()
        .max_by(|a, b| {
            a.y2_error_pct
                .unwrap_or(0.0)
                .abs()
                .total_cmp(&b.y2_error_pct.unwrap_or(0.0).abs())
        })
        .map(|p| p.label.clone())
        .unwrap_or_default();
    let xs: Vec<f64> = pts.iter().filter_map(|p| p.y2_n).collect();
    let ys: Vec<f64> = pts.iter().map(|p| p.y2_edem_n).collect();
    Some(TableSummary {
        table,
        points: pts.len(),
        mean_abs_y2_error_pct: mean_abs(&e2),
        max_abs_y2_error_pct: max_abs(&e2),
        worst_y2: worst,
        y2_bias_pct: mean(&e2),
        mean_abs_y1_error_pct: mean_abs(&e1),
        max_abs_y1_error_pct: max_abs(&e1),
        y1_bias_pct: mean(&e1),
        y2_pearson_r: pearson(&xs, &ys),
    })
}

/// Pearson's correlation (`None` for fewer than 3 points or no spread).
fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len() as f64;
    if x.len() < 3 {
        return None;
    }
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// Fits `kind` to the points of `table` (factors `idx` of A..E named
/// `names`), responses ours or EDEM's; `None` unless every point of the
/// table has a result.
fn fit_table(
    pts: &[PointResult],
    table: u8,
    idx: &[usize],
    names: &[&str],
    kind: ModelKind,
    edem: bool,
) -> Option<FittedModel> {
    let rows: Vec<&PointResult> = pts.iter().filter(|p| p.table == table).collect();
    if rows.is_empty() || rows.iter().any(|p| p.y2_n.is_none()) {
        return None;
    }
    let x = rows
        .iter()
        .map(|p| idx.iter().map(|&i| p.factors[i]).collect())
        .collect();
    let y = rows
        .iter()
        .map(|p| {
            if edem {
                p.y2_edem_n
            } else {
                p.y2_n.unwrap_or(f64::NAN)
            }
        })
        .collect();
    let data = RunData::from_rows(names, "Y2", x, y).ok()?;
    FitSettings::new(kind).fit(&data).ok()
}

/// The coefficient and p value of `term`.
fn coef(m: &FittedModel, term: Term) -> (f64, Option<f64>) {
    m.coefficients
        .iter()
        .find(|c| c.term == term)
        .map_or((f64::NAN, None), |c| (c.estimate, c.p))
}

/// The Plackett-Burman comparison (needs all of Table 4).
fn screening(pts: &[PointResult], opts: &ParityOptions) -> Option<(Vec<ScreeningRow>, (f64, f64))> {
    let names = ["A", "B", "C", "D", "E"];
    let idx = [0, 1, 2, 3, 4];
    let ours = fit_table(pts, 4, &idx, &names, ModelKind::Linear, false)?;
    let edem = fit_table(pts, 4, &idx, &names, ModelKind::Linear, true)?;
    let t5 = crate::paper::PrintedTable::read(
        &opts
            .data_dir
            .join("paper-simulation/table5_pb_anova_paper.csv"),
    );
    let rows = names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let t = Term::Linear(i as u8);
            let (oc, op) = coef(&ours, t);
            let (ec, ep) = coef(&edem, t);
            let sig = |p: Option<f64>| p.is_some_and(|p| p < ALPHA);
            let table5_p = t5.as_ref().and_then(|t5| {
                let row = t5
                    .rows
                    .iter()
                    .find(|r| r.first().map(String::as_str) == Some(*n))?;
                t5.cell(row, "Y2_p").map(str::to_string)
            });
            ScreeningRow {
                factor: (*n).to_string(),
                ours_coefficient: oc,
                ours_p: op,
                edem_coefficient: ec,
                edem_p: ep,
                table5_p,
                same_significance: sig(op) == sig(ep),
                same_sign: oc.signum() == ec.signum(),
            }
        })
        .collect();
    Some((rows, (ours.stats.r2, edem.stats.r2)))
}

/// The Box-Behnken comparison (needs all of Table 7).
fn surface(pts: &[PointResult]) -> Option<(Vec<SurfaceRow>, (f64, f64))> {
    let names = ["A", "B", "D", "E"];
    let idx = [0, 1, 3, 4];
    let ours = fit_table(pts, 7, &idx, &names, ModelKind::Quadratic, false)?;
    let edem = fit_table(pts, 7, &idx, &names, ModelKind::Quadratic, true)?;
    let rows = ours
        .coefficients
        .iter()
        .filter(|c| c.term != Term::Intercept)
        .map(|c| {
            let (ec, ep) = coef(&edem, c.term);
            SurfaceRow {
                term: c.name.clone(),
                ours_coefficient: c.estimate,
                ours_p: c.p,
                edem_coefficient: ec,
                edem_p: ep,
            }
        })
        .collect();
    Some((rows, (ours.stats.r2, edem.stats.r2)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::{FactorValue, RunStatus};
    use crate::dem::CompressionConfig;

    fn record(id: &str, y2: f64, y1: f64) -> RunRecord {
        RunRecord {
            id: id.into(),
            spec_hash: String::new(),
            status: RunStatus::Ok,
            error: None,
            peak_load_n: Some(y2),
            displacement_at_peak_mm: Some(y1),
            initial_stiffness_n_per_mm: None,
            first_break_mm: None,
            stop_reason: None,
            peak_reached: Some(true),
            steps: None,
            dt_s: None,
            spheres: None,
            bonds: None,
            state_hash: None,
            wall_time_s: 0.0,
            threads: None,
        }
    }

    /// Our runs are EDEM's loads times 1.1 (seed 1) and 1.3 (seed 2): the
    /// mean error is +20 % everywhere, the screening model is EDEM's scaled
    /// by 1.2 (same signs, same significance), and a failed run is counted.
    #[test]
    fn scaled_loads_give_their_scale_as_the_error() {
        let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data");
        let points = crate::paper::edem_runs(&data, &[4, 6]).unwrap();
        let opts = ParityOptions {
            out: "unused".into(),
            data_dir: data,
            base: CompressionConfig::default(),
            base_name: "test".into(),
            seeds: vec![1, 2, 3],
            tables: vec![4, 6],
            threads: 1,
            plan_only: false,
            force: false,
            quiet: true,
        };
        let mut recs = Vec::new();
        for p in &points {
            for (s, k) in [(1u64, 1.1), (2, 1.3)] {
                let id = run_id(p, s);
                let spec = RunSpec {
                    id: id.clone(),
                    factors: vec![FactorValue {
                        name: "A".into(),
                        coded: None,
                        actual: p.factors[0],
                    }],
                    config: CompressionConfig::default(),
                };
                recs.push((spec, Some(record(&id, k * p.y2_n, p.y1_mm))));
            }
            let spec = RunSpec {
                id: run_id(p, 3),
                factors: vec![],
                config: CompressionConfig::default(),
            };
            recs.push((spec, None));
        }
        let par = analyse(&points, &recs, &opts);
        const TOL: f64 = 1e-9;
        for t in &par.tables {
            assert!((t.mean_abs_y2_error_pct - 20.0).abs() < TOL, "{t:?}");
            assert!((t.y2_bias_pct - 20.0).abs() < TOL);
            assert!(t.mean_abs_y1_error_pct.abs() < TOL);
            assert!((t.y2_pearson_r.unwrap() - 1.0).abs() < TOL);
        }
        assert_eq!(par.tables.last().unwrap().points, 18);
        assert!(par
            .points
            .iter()
            .all(|p| p.runs_ok == 2 && p.runs_missing == 1));
        let rows = par.screening.unwrap();
        for r in &rows {
            assert!(
                (r.ours_coefficient - 1.2 * r.edem_coefficient).abs()
                    < 1e-9 * r.edem_coefficient.abs().max(1.0)
            );
            assert!(r.same_sign && r.same_significance, "{r:?}");
        }
        assert!(par.surface.is_none(), "Table 7 was not run");
    }
}
