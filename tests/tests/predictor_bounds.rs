//! Prediction bounds: the on-device t quantile against statrs, the
//! predictor's `f32` bounds against an independent host `f64` reference
//! interval (statsmodels' `obs_ci_lower`/`obs_ci_upper`:
//! `ŷ ± t_{(1+c)/2, ν} sqrt(MSE (1 + x0ᵀ (XᵀX)⁻¹ x0))`), the conservative
//! disc limit, and both blob formats (format 1 still reads, without bounds).

use fertibond::stats::t_quantile;
use fertibond_predictor::{
    builtin, student, BlobError, CoefficientSet, Confidence, Error, ModelUncertainty,
    PredictionUncertainty, Predictor, ReferencePredictor, SpreaderGeometry, FORMAT_VERSION,
    MAX_BLOB_LEN,
};
use nalgebra::{DMatrix, DVector};

/// The bounds must match the f64 reference this closely, relative (issue 18).
const BOUNDS_REL_TOL: f64 = 1e-4;

fn geometry() -> SpreaderGeometry {
    SpreaderGeometry {
        vane_entry_radius_m: 0.1,
        safety_factor: 1.5,
    }
}

fn csv_rows(rel: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let path = fertibond_validation::data_file(rel);
    let mut r = csv::Reader::from_path(&path).expect("table");
    let head = r
        .headers()
        .expect("header")
        .iter()
        .map(str::to_string)
        .collect();
    let rows = r
        .records()
        .map(|rec| {
            rec.expect("row")
                .iter()
                .map(|v| v.trim().parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (head, rows)
}

fn col(head: &[String], prefix: &str) -> usize {
    head.iter()
        .position(|h| h.starts_with(prefix))
        .unwrap_or_else(|| panic!("column {prefix}"))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn t_quantile_table_and_expansion_match_statrs() {
    let mut worst_table = 0.0f64;
    let mut worst_cf = 0.0f64;
    for c in Confidence::ALL {
        let p = 0.5 + c.level() / 2.0;
        for df in 1..=2000u32 {
            let want = t_quantile(p, f64::from(df)).expect("statrs");
            let got = f64::from(student::t_quantile::<f32>(c, df).expect("df >= 1"));
            let e = rel(got, want);
            if df <= 17 {
                worst_table = worst_table.max(e);
            } else {
                worst_cf = worst_cf.max(e);
            }
        }
        assert_eq!(student::t_quantile::<f32>(c, 0), None);
        assert_eq!(Confidence::from_level(c.level()), Some(c));
    }
    println!("t quantile: table worst {worst_table:e}, expansion worst {worst_cf:e} (relative)");
    assert!(worst_table <= 6e-8, "table {worst_table:e}");
    assert!(worst_cf <= 7.5e-7, "expansion {worst_cf:e}");
    assert_eq!(Confidence::from_level(0.5), None);
}

/// The moisture line's interval from the closed-form simple regression
/// (`1 + 1/n + (M − M̄)²/Sxx`, independent of the fit engine and its coding).
struct LineReference {
    b0: f64,
    b1: f64,
    n: f64,
    mean: f64,
    sxx: f64,
    mse: f64,
    df: f64,
}

impl LineReference {
    fn new(pts: &[(f64, f64)]) -> Self {
        let n = pts.len() as f64;
        let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
        let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let b1 = sxy / sxx;
        let b0 = my - b1 * mx;
        let sse: f64 = pts.iter().map(|p| (p.1 - b0 - b1 * p.0).powi(2)).sum();
        let df = n - 2.0;
        Self {
            b0,
            b1,
            n,
            mean: mx,
            sxx,
            mse: sse / df,
            df,
        }
    }

    fn bounds(&self, m: f64, c: Confidence) -> (f64, f64) {
        let t = t_quantile(0.5 + c.level() / 2.0, self.df).expect("t");
        let h = t * (self.mse * (1.0 + 1.0 / self.n + (m - self.mean).powi(2) / self.sxx)).sqrt();
        let y = self.b0 + self.b1 * m;
        (y - h, y + h)
    }
}

/// The Y2 surface's interval with `(XᵀX)⁻¹` by inverting the normal
/// matrix of the coded Table-7 design (not the fit engine's QR).
struct SurfaceReference {
    coding: [(f64, f64); 4],
    c: DMatrix<f64>,
    beta: DVector<f64>,
    mse: f64,
    df: f64,
}

fn basis(x: &[f64; 4]) -> Vec<f64> {
    let mut b = vec![1.0, x[0], x[1], x[2], x[3]];
    for i in 0..4 {
        for j in i + 1..4 {
            b.push(x[i] * x[j]);
        }
    }
    b.extend(x.iter().map(|v| v * v));
    b
}

impl SurfaceReference {
    fn new() -> Self {
        let (head, rows) = csv_rows("paper-simulation/table7_bbd_runs.csv");
        let cols = ["A_", "B_", "D_", "E_"].map(|p| col(&head, p));
        let y2 = col(&head, "Y2");
        let coding = cols.map(|k| {
            let lo = rows.iter().map(|r| r[k]).fold(f64::INFINITY, f64::min);
            let hi = rows.iter().map(|r| r[k]).fold(f64::NEG_INFINITY, f64::max);
            (0.5 * (lo + hi), 0.5 * (hi - lo))
        });
        let n = rows.len();
        let mut x = DMatrix::zeros(n, 15);
        for (i, r) in rows.iter().enumerate() {
            let xc = [0, 1, 2, 3].map(|q| (r[cols[q]] - coding[q].0) / coding[q].1);
            for (j, v) in basis(&xc).into_iter().enumerate() {
                x[(i, j)] = v;
            }
        }
        let y = DVector::from_iterator(n, rows.iter().map(|r| r[y2]));
        let c = (x.transpose() * &x).try_inverse().expect("X'X invertible");
        let beta = &c * x.transpose() * &y;
        let e = &y - &x * &beta;
        let df = (n - 15) as f64;
        Self {
            coding,
            c,
            beta,
            mse: e.norm_squared() / df,
            df,
        }
    }

    fn bounds(&self, actual: [f64; 4], c: Confidence) -> (f64, f64) {
        let xc = [0, 1, 2, 3].map(|q| (actual[q] - self.coding[q].0) / self.coding[q].1);
        let b = DVector::from_vec(basis(&xc));
        let t = t_quantile(0.5 + c.level() / 2.0, self.df).expect("t");
        let h = t * (self.mse * (1.0 + (b.transpose() * &self.c * &b)[(0, 0)])).sqrt();
        let y = self.beta.dot(&b);
        (y - h, y + h)
    }
}

#[test]
fn bounds_match_the_f64_reference_interval_at_1e4() {
    let set = builtin::paper();
    let p32 = Predictor::new(&set).expect("paper set");
    let p64 = ReferencePredictor::new(&set).expect("paper set in f64");
    let (head, rows) = csv_rows("measured/table9_max_load.csv");
    let (mc, lc) = (col(&head, "moisture"), col(&head, "max_load"));
    let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r[mc], r[lc])).collect();
    let line = LineReference::new(&pts);
    let surface = SurfaceReference::new();
    let g = geometry();
    let (mut worst32, mut worst64) = (0.0f64, 0.0f64);
    let mut compared = 0;
    for c in Confidence::ALL {
        for k in 0..=46 {
            let m = 7.4 + 0.25 * f64::from(k);
            let m32 = m.min(18.9) as f32;
            let (lo, hi) = line.bounds(f64::from(m32), c);
            let (b32, b64) = (
                p32.load_bounds_n(m32, c).expect("bounds"),
                p64.load_bounds_n(f64::from(m32), c).expect("bounds"),
            );
            for (got, want) in [(b32.0, lo), (b32.1, hi)] {
                worst32 = worst32.max(rel(f64::from(got), want));
            }
            for (got, want) in [(b64.0, lo), (b64.1, hi)] {
                worst64 = worst64.max(rel(got, want));
            }
            compared += 2;
            // the surface interval where the inverse reaches the load
            if let Ok((pred, b)) = p32.predict_bounds(m32, &g, c) {
                let actual =
                    [pred.a_n_per_m3, pred.b_n_per_m3, pred.d_pa, pred.e_mm].map(f64::from);
                let (slo, shi) = surface.bounds(actual, c);
                for (got, want) in [(b.surface_load_lower_n, slo), (b.surface_load_upper_n, shi)] {
                    worst32 = worst32.max(rel(f64::from(got), want));
                }
                assert_eq!((b.max_load_lower_n, b.max_load_upper_n), b32);
                compared += 2;
            }
        }
    }
    println!(
        "prediction bounds vs the f64 reference: {compared} bounds, worst relative difference f32 {worst32:e}, f64 chain {worst64:e}"
    );
    assert!(compared > 600);
    assert!(worst32 <= BOUNDS_REL_TOL, "f32 {worst32:e}");
    assert!(worst64 <= BOUNDS_REL_TOL, "f64 {worst64:e}");
}

#[test]
fn the_conservative_disc_limit_is_the_limit_at_the_lower_load_bound() {
    let set = builtin::paper();
    let p = Predictor::new(&set).expect("paper set");
    let g = geometry();
    for c in Confidence::ALL {
        let mut last_width = f32::INFINITY;
        for m in [8.0f32, 10.0, 12.4, 15.0, 17.0] {
            let (v, b) = p.predict_bounds(m, &g, c).expect("feasible");
            assert!(b.max_load_lower_n < v.max_load_n && v.max_load_n < b.max_load_upper_n);
            assert!(b.disc_speed_limit_lower_rpm < v.disc_speed_limit_rpm);
            assert!(v.disc_speed_limit_rpm < b.disc_speed_limit_upper_rpm);
            assert_eq!(
                p.conservative_disc_limit_rpm(m, &g, c),
                Ok(b.disc_speed_limit_lower_rpm)
            );
            assert!(b.surface_load_lower_n < v.surface_load_n);
            last_width = last_width.min(b.max_load_upper_n - b.max_load_lower_n);
        }
        assert!(last_width > 0.0);
    }
    // wider at higher confidence
    let w = |c| {
        let (lo, hi) = p.load_bounds_n(12.0, c).expect("bounds");
        hi - lo
    };
    for pair in Confidence::ALL.windows(2) {
        assert!(w(pair[0]) < w(pair[1]), "{pair:?}");
    }
    // the lowest bound over the range lies at an end (the line is concave)
    let (low, at) = p.lowest_load_bound_n(Confidence::P95).expect("bounds");
    let (lo, hi) = p.moisture_range_pct();
    assert!(at == lo || at == hi);
    for k in 0..=100 {
        let m = lo + (hi - lo) * k as f32 / 100.0;
        assert!(p.load_bounds_n(m, Confidence::P95).expect("bounds").0 >= low);
    }
    assert!(matches!(
        p.load_bounds_n(25.0, Confidence::P95),
        Err(Error::OutOfRange { .. })
    ));
}

fn to_blob(set: &CoefficientSet) -> Vec<u8> {
    let mut buf = vec![0u8; MAX_BLOB_LEN];
    let n = set.to_blob(&mut buf).expect("fits");
    buf.truncate(n);
    buf
}

#[test]
fn format_1_blobs_and_json_still_read_and_carry_no_bounds() {
    let v1_bytes = std::fs::read(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/paper-format1.blob"),
    )
    .expect("the format-1 fixture");
    assert_eq!(u16::from_le_bytes([v1_bytes[4], v1_bytes[5]]), 1);
    let v1 = CoefficientSet::from_blob(&v1_bytes).expect("format 1 reads");
    assert_eq!(v1.format_version, 1);
    assert!(!v1.uncertainty.is_present());
    // the format-2 paper set is the format-1 one plus its intervals
    let v2 = builtin::paper();
    assert_eq!(v2.format_version, FORMAT_VERSION);
    assert!(v2.uncertainty.is_present());
    let mut stripped = v2.clone();
    stripped.format_version = 1;
    stripped.uncertainty = PredictionUncertainty::none();
    assert_eq!(stripped, v1);
    // ... and writing it as format 1 gives the fixture's bytes exactly
    assert_eq!(to_blob(&stripped), v1_bytes);
    // format 2 round-trips
    assert_eq!(CoefficientSet::from_blob(&to_blob(&v2)), Ok(v2.clone()));
    // same predictions, bounds only from format 2
    let (p1, p2) = (Predictor::new(&v1).unwrap(), Predictor::new(&v2).unwrap());
    let g = geometry();
    assert_eq!(p1.predict(12.0, &g), p2.predict(12.0, &g));
    assert_eq!(
        p1.predict_bounds(12.0, &g, Confidence::P95),
        Err(Error::NoUncertainty("moisture-line"))
    );
    assert!(p2.predict_bounds(12.0, &g, Confidence::P95).is_ok());
    // a format-1 set with intervals is refused, by the validator and the writer
    let mut bad = v2.clone();
    bad.format_version = 1;
    assert!(matches!(bad.validate(), Err(Error::InvalidModel(_))));
    assert!(bad.to_blob(&mut vec![0u8; MAX_BLOB_LEN]).is_err());
    // a format-2 header on a format-1 payload (and the reverse) is refused
    let mut relabelled = v1_bytes.clone();
    relabelled[4] = 2;
    let end = relabelled.len() - 4;
    let crc = fertibond_predictor::crc32(&relabelled[..end]);
    relabelled[end..].copy_from_slice(&crc.to_le_bytes());
    assert_eq!(
        CoefficientSet::from_blob(&relabelled),
        Err(Error::Blob(BlobError::Decode))
    );
    // the format-1 JSON reads too
    let json = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/paper-format1.json"),
    )
    .expect("format-1 JSON");
    let from_json =
        fertibond::export::json::from_str(&json, "paper-format1.json").expect("format-1 JSON");
    assert_eq!(from_json, v1);
}

#[test]
fn malformed_intervals_are_refused_by_name_when_compiled() {
    let set = builtin::paper();
    let mut short = set.clone();
    short.uncertainty.max_load.xtx_inv.pop();
    assert!(matches!(
        Predictor::new(&short),
        Err(Error::InvalidModel(_))
    ));
    let mut nan = set.clone();
    nan.uncertainty.moisture_load.mse = f64::NAN;
    assert!(matches!(
        Predictor::new(&nan),
        Err(Error::OutOfRange { .. })
    ));
    let mut neg = set.clone();
    neg.uncertainty.moisture_load.mse = -1.0;
    assert!(matches!(
        Predictor::new(&neg),
        Err(Error::OutOfRange { .. })
    ));
    let mut entry = set.clone();
    entry.uncertainty.moisture_load.xtx_inv[1] = f32::INFINITY;
    assert!(matches!(Predictor::new(&entry), Err(Error::NonFinite(_))));
    let mut df0 = set.clone();
    df0.uncertainty.max_load.df_residual = 0;
    assert!(matches!(Predictor::new(&df0), Err(Error::InvalidModel(_))));
    // a set with only the moisture line's interval: load bounds, NaN surface bounds
    let mut line_only = set;
    line_only.uncertainty.max_load = ModelUncertainty::none();
    let p = Predictor::new(&line_only).expect("valid");
    let (_, b) = p
        .predict_bounds(12.0, &geometry(), Confidence::P90)
        .expect("line interval present");
    assert!(b.surface_load_lower_n.is_nan() && b.max_load_lower_n.is_finite());
}
