//! The ANOVA table, the coefficient table and the fit statistics of a
//! least-squares solve, as Design-Expert prints them (formulas in the docs
//! of [`super`]).

use fertibond_predictor::Term;
use nalgebra::DMatrix;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor};

use super::ols::LeastSquares;
use super::terms::term_name;

/// One coefficient (coded units) with its inference; serialized as a row
/// of the JSON report's `coefficient_table` (`term` the name).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Coefficient {
    /// The term.
    #[serde(skip)]
    pub term: Term,
    /// Its name (`intercept`, `A`, `A*B`, `A^2`).
    #[serde(rename = "term")]
    pub name: String,
    /// The estimate, coded units (the response's unit).
    pub estimate: f64,
    /// Its standard error `sqrt(MSE c_jj)`.
    pub std_error: f64,
    /// `estimate / std_error` (None for a perfect fit).
    pub t: Option<f64>,
    /// Two-sided p value of `t` on the residual degrees of freedom.
    pub p: Option<f64>,
    /// Variance inflation factor `c_jj Σ(x_j − x̄_j)²` (None for the intercept).
    pub vif: Option<f64>,
}

/// One ANOVA row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnovaRow {
    /// The term's name, or `model`, `residual`, `lack_of_fit`, `pure_error`, `total`.
    pub term: String,
    /// Sum of squares (Type III, partial, for a term).
    pub ss: f64,
    /// Degrees of freedom.
    pub df: usize,
    /// Mean square `ss / df` (None for `total`).
    pub ms: Option<f64>,
    /// F value (None where none is defined).
    pub f: Option<f64>,
    /// p value of `f` (None where none is defined).
    pub p: Option<f64>,
}

/// The fit statistics Design-Expert prints under the ANOVA.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitStatistics {
    /// Runs `n`.
    pub runs: usize,
    /// Terms `p`, intercept included.
    pub terms: usize,
    /// Mean of the response.
    pub mean: f64,
    /// Residual standard deviation `sqrt(MSE)`.
    pub std_dev: f64,
    /// Residual mean square.
    pub mse: f64,
    /// Residual degrees of freedom `n − p`.
    pub df_residual: usize,
    /// Coefficient of variation `100 sqrt(MSE) / mean`, % (None if the mean is 0).
    pub cv_percent: Option<f64>,
    /// `R² = 1 − SSE / SST`.
    pub r2: f64,
    /// `1 − (SSE / (n − p)) / (SST / (n − 1))`.
    pub adj_r2: f64,
    /// `1 − PRESS / SST` (None if some run has leverage 1).
    pub pred_r2: Option<f64>,
    /// `Σ (e_i / (1 − h_ii))²` (None if some run has leverage 1).
    pub press: Option<f64>,
    /// Stat-Ease's adequate precision `(max ŷ − min ŷ) / sqrt(p MSE / n)`
    /// over the design points (None for a perfect fit).
    pub adeq_precision: Option<f64>,
}

/// The upper-tail p value `P(F(d1, d2) > f)` (None for a non-finite `f`
/// or a zero degree of freedom).
pub fn f_test_p(f: f64, d1: usize, d2: usize) -> Option<f64> {
    f_p(f, d1, d2)
}

fn f_p(f: f64, d1: usize, d2: usize) -> Option<f64> {
    if !f.is_finite() || d1 == 0 || d2 == 0 {
        return None;
    }
    FisherSnedecor::new(d1 as f64, d2 as f64)
        .ok()
        .map(|d| d.sf(f.max(0.0)).clamp(0.0, 1.0))
}

/// The residual of a fit: its sum of squares, degrees of freedom, mean
/// square, and whether the fit is perfect (no F or t tests then).
pub(super) struct Residual {
    pub sse: f64,
    pub df: usize,
    pub mse: f64,
    pub perfect: bool,
}

impl Residual {
    pub fn of(ls: &LeastSquares, sst: f64, df: usize) -> Self {
        let mse = ls.sse / df as f64;
        Residual {
            sse: ls.sse,
            df,
            mse,
            perfect: mse <= 1e-28 * sst,
        }
    }
}

/// The coefficient table and the ANOVA row of every non-intercept term
/// (Type III: the rise in SSE when its column alone is dropped).
pub(super) fn term_rows(
    terms: &[Term],
    names: &[String],
    x: &DMatrix<f64>,
    ls: &LeastSquares,
    fit: &Residual,
) -> (Vec<Coefficient>, Vec<AnovaRow>) {
    let (mse, df_res, perfect) = (fit.mse, fit.df, fit.perfect);
    let mut coefficients = Vec::with_capacity(terms.len());
    let mut anova = Vec::with_capacity(terms.len() + 5);
    for (j, &term) in terms.iter().enumerate() {
        let est = ls.b[j];
        let se = (mse * ls.c_diag[j]).sqrt();
        let t = if perfect { None } else { Some(est / se) };
        let pv = t.and_then(|t| crate::stats::t_two_sided_p(t, df_res as f64));
        let vif = if term == Term::Intercept {
            None
        } else {
            let col = x.column(j);
            let m = col.mean();
            Some(ls.c_diag[j] * col.iter().map(|v| (v - m) * (v - m)).sum::<f64>())
        };
        let name = term_name(term, names);
        coefficients.push(Coefficient {
            term,
            name: name.clone(),
            estimate: est,
            std_error: se,
            t,
            p: pv,
            vif,
        });
        if term != Term::Intercept {
            // Type III (partial) SS of a one-df term: the rise in SSE when
            // its column alone is dropped, b_j² / c_jj.
            let ss = est * est / ls.c_diag[j];
            let f = if perfect { None } else { Some(ss / mse) };
            anova.push(AnovaRow {
                term: name,
                ss,
                df: 1,
                ms: Some(ss),
                f,
                p: f.and_then(|f| f_p(f, 1, df_res)),
            });
        }
    }
    (coefficients, anova)
}

/// The ANOVA's model row: `SST - SSE` on `p - 1` degrees of freedom.
pub(super) fn model_row(sst: f64, p: usize, fit: &Residual) -> AnovaRow {
    let ssm = (sst - fit.sse).max(0.0);
    let dfm = p - 1;
    let msm = ssm / dfm.max(1) as f64;
    let fm = if fit.perfect || dfm == 0 {
        None
    } else {
        Some(msm / fit.mse)
    };
    AnovaRow {
        term: "model".into(),
        ss: ssm,
        df: dfm,
        ms: Some(msm),
        f: fm,
        p: fm.and_then(|f| f_p(f, dfm, fit.df)),
    }
}

/// The lack-of-fit and pure-error rows from runs at the same coded settings
/// (to `rep_tol`), where there are replicates.
pub(super) fn pure_error_rows(
    coded: &[Vec<f64>],
    y: &[f64],
    rep_tol: f64,
    fit: &Residual,
) -> Vec<AnovaRow> {
    let n = coded.len();
    let mut group = vec![usize::MAX; n];
    let mut ngroups = 0;
    for i in 0..n {
        if group[i] != usize::MAX {
            continue;
        }
        group[i] = ngroups;
        for j in i + 1..n {
            if group[j] == usize::MAX
                && coded[i]
                    .iter()
                    .zip(&coded[j])
                    .all(|(a, b)| (a - b).abs() <= rep_tol)
            {
                group[j] = ngroups;
            }
        }
        ngroups += 1;
    }
    let df_pe = n - ngroups;
    let mut rows = Vec::new();
    if df_pe == 0 {
        return rows;
    }
    let mut sums = vec![(0.0f64, 0usize); ngroups];
    for i in 0..n {
        sums[group[i]].0 += y[i];
        sums[group[i]].1 += 1;
    }
    let sspe: f64 = (0..n)
        .map(|i| {
            let (s, c) = sums[group[i]];
            let d = y[i] - s / c as f64;
            d * d
        })
        .sum();
    let mspe = sspe / df_pe as f64;
    if fit.df > df_pe {
        let df_lof = fit.df - df_pe;
        let sslof = (fit.sse - sspe).max(0.0);
        let mslof = sslof / df_lof as f64;
        let f = if mspe > 0.0 { Some(mslof / mspe) } else { None };
        rows.push(AnovaRow {
            term: "lack_of_fit".into(),
            ss: sslof,
            df: df_lof,
            ms: Some(mslof),
            f,
            p: f.and_then(|f| f_p(f, df_lof, df_pe)),
        });
    }
    rows.push(AnovaRow {
        term: "pure_error".into(),
        ss: sspe,
        df: df_pe,
        ms: Some(mspe),
        f: None,
        p: None,
    });
    rows
}

/// The fit statistics (R², adjusted and predicted R², PRESS, C.V., adequate
/// precision).
pub(super) fn statistics(
    ls: &LeastSquares,
    fit: &Residual,
    n: usize,
    p: usize,
    mean: f64,
    sst: f64,
) -> FitStatistics {
    let (sse, mse, df_res) = (fit.sse, fit.mse, fit.df);
    let press = if ls.leverage.iter().all(|h| *h < 1.0 - 1e-10) {
        Some(
            ls.residuals
                .iter()
                .zip(&ls.leverage)
                .map(|(e, h)| (e / (1.0 - h)).powi(2))
                .sum::<f64>(),
        )
    } else {
        None
    };
    let (ymin, ymax) = ls
        .fitted
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    FitStatistics {
        runs: n,
        terms: p,
        mean,
        std_dev: mse.sqrt(),
        mse,
        df_residual: df_res,
        cv_percent: if mean != 0.0 {
            Some(100.0 * mse.sqrt() / mean.abs())
        } else {
            None
        },
        r2: 1.0 - sse / sst,
        adj_r2: 1.0 - (sse / df_res as f64) / (sst / (n - 1) as f64),
        pred_r2: press.map(|pr| 1.0 - pr / sst),
        press,
        adeq_precision: if fit.perfect {
            None
        } else {
            Some((ymax - ymin) / (p as f64 * mse / n as f64).sqrt())
        },
    }
}
