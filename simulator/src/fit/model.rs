//! The fit settings ([`FitSettings`]) and the fitted model ([`FittedModel`]):
//! settings are checked once, at the boundary; the fit's running state
//! (the QR solve) lives in `ols`; the result is plain data.

use std::path::PathBuf;

use fertibond_predictor::uncertainty::{basis_len, canonical_index};
use fertibond_predictor::{
    CodedFactor, CodedQuadratic, FactorCoding, ModelUncertainty, Term, TermCoefficient,
};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::anova::{
    model_row, pure_error_rows, statistics, term_rows, AnovaRow, Coefficient, FitStatistics,
    Residual,
};
use super::error::FitError;
use super::ols::LeastSquares;
use super::table::RunData;
use super::terms::ModelKind;
use super::terms::{sort_canonical, term_name};

/// How actual factor values map to coded units.
#[derive(Debug, Clone, PartialEq)]
pub enum Coding {
    /// Each factor's observed minimum maps to -1 and its maximum to +1.
    Auto,
    /// A declared coding per factor, matched by factor name. Every value must
    /// then satisfy `|coded| <= coded_limit`.
    Given(Vec<NamedCoding>),
}

/// A factor name with its declared coding.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NamedCoding {
    /// The factor's name (as in `--factors`).
    pub name: String,
    /// Actual value at coded 0 (the factor's unit).
    pub center: f64,
    /// Actual units per coded unit (> 0).
    pub half_range: f64,
}

/// The settings of a response-surface fit. Build with [`FitSettings::new`]
/// and the fallible `with_*` setters; every value is checked when set.
#[derive(Debug, Clone, PartialEq)]
pub struct FitSettings {
    model: ModelKind,
    coding: Coding,
    coded_limit: f64,
    rank_tolerance: f64,
    replicate_tolerance: f64,
}

impl FitSettings {
    /// Settings for `model` with automatic coding (default: `|coded| <= 1`
    /// allowed, rank tolerance 1e-9, replicate tolerance 1e-6 coded units).
    pub fn new(model: ModelKind) -> Self {
        Self {
            model,
            coding: Coding::Auto,
            coded_limit: 1.0,
            rank_tolerance: 1e-9,
            replicate_tolerance: 1e-6,
        }
    }

    /// The model.
    pub fn model(&self) -> &ModelKind {
        &self.model
    }

    /// Uses `coding` (default: [`Coding::Auto`]). A given coding must have a
    /// finite centre and a finite, positive half range per factor.
    pub fn with_coding(mut self, coding: Coding) -> Result<Self, FitError> {
        if let Coding::Given(list) = &coding {
            for c in list {
                FactorCoding::new(c.center, c.half_range).map_err(|e| {
                    FitError::InvalidCoding(format!(
                        "factor `{}`: centre {} half range {}: {e}",
                        c.name, c.center, c.half_range
                    ))
                })?;
            }
        }
        self.coding = coding;
        Ok(self)
    }

    /// The largest `|coded|` value a declared coding admits (default 1; set
    /// it to the axial distance α for a central-composite design).
    pub fn with_coded_limit(mut self, limit: f64) -> Result<Self, FitError> {
        if !(limit.is_finite() && limit >= 1.0) {
            return Err(FitError::InvalidSetting(format!(
                "coded limit {limit} must be finite and >= 1"
            )));
        }
        self.coded_limit = limit;
        Ok(self)
    }

    /// The relative QR pivot below which a term is declared aliased
    /// (default 1e-9; must lie in (0, 1)).
    pub fn with_rank_tolerance(mut self, tol: f64) -> Result<Self, FitError> {
        if !(tol > 0.0 && tol < 1.0) {
            return Err(FitError::InvalidSetting(format!(
                "rank tolerance {tol} must lie in (0, 1)"
            )));
        }
        self.rank_tolerance = tol;
        Ok(self)
    }

    /// Runs whose coded settings agree within this distance (max norm, coded
    /// units) count as replicates for pure error (default 1e-6; in (0, 0.5)).
    pub fn with_replicate_tolerance(mut self, tol: f64) -> Result<Self, FitError> {
        if !(tol > 0.0 && tol < 0.5) {
            return Err(FitError::InvalidSetting(format!(
                "replicate tolerance {tol} must lie in (0, 0.5)"
            )));
        }
        self.replicate_tolerance = tol;
        Ok(self)
    }

    /// The factor codings for `data` under these settings.
    pub fn codings(&self, data: &RunData) -> Result<Vec<Factor>, FitError> {
        data.validate()?;
        let k = data.factor_names.len();
        let mut out = Vec::with_capacity(k);
        for f in 0..k {
            let name = &data.factor_names[f];
            let column = &data.factor_columns[f];
            let coding = match &self.coding {
                Coding::Auto => {
                    let (lo, hi) = data
                        .x
                        .iter()
                        .map(|r| r[f])
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                            (a.min(v), b.max(v))
                        });
                    if hi <= lo {
                        return Err(FitError::ConstantFactor {
                            path: data.source.clone(),
                            factor: name.clone(),
                            column: column.clone(),
                            value: lo,
                        });
                    }
                    let c = FactorCoding::from_range(lo, hi).map_err(|e| {
                        FitError::InvalidCoding(format!(
                            "factor `{name}`: range [{lo}, {hi}] gives no usable coding: {e}"
                        ))
                    })?;
                    if c.half_range <= 0.0 || !c.half_range.is_finite() {
                        return Err(FitError::InvalidCoding(format!(
                            "factor `{name}`: range [{lo}, {hi}] gives no usable coding"
                        )));
                    }
                    c
                }
                Coding::Given(list) => {
                    let nc = list.iter().find(|c| &c.name == name).ok_or_else(|| {
                        FitError::InvalidCoding(format!(
                            "no coding is declared for factor `{name}` (declared: {})",
                            list.iter()
                                .map(|c| c.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ))
                    })?;
                    let c = FactorCoding::new(nc.center, nc.half_range)
                        .map_err(|e| FitError::InvalidCoding(format!("factor `{name}`: {e}")))?;
                    for (r, row) in data.x.iter().enumerate() {
                        let coded = c.code(row[f]);
                        if !coded.is_finite()
                            || coded.abs() > self.coded_limit * (1.0 + 1e-9) + 1e-12
                        {
                            return Err(FitError::OutsideCoding {
                                path: data.source.clone(),
                                line: data.lines.get(r).copied().unwrap_or(0),
                                column: column.clone(),
                                factor: name.clone(),
                                value: row[f],
                                coded,
                                limit: self.coded_limit,
                                low: c.decode(-self.coded_limit),
                                high: c.decode(self.coded_limit),
                            });
                        }
                    }
                    c
                }
            };
            out.push(Factor {
                name: name.clone(),
                column: column.clone(),
                coding,
            });
        }
        Ok(out)
    }

    /// Fits the model to `data`.
    pub fn fit(&self, data: &RunData) -> Result<FittedModel, FitError> {
        let k = data.factor_names.len();
        let terms = self.model.terms(k)?;
        check_runs(data, terms.len())?;
        let factors = self.codings(data)?;
        fit_terms(
            data,
            factors,
            terms,
            self.rank_tolerance,
            self.replicate_tolerance,
        )
    }

    /// Fits the model with an explicit term list, keeping this coding and
    /// these tolerances (used by the reduction).
    pub(crate) fn fit_with_terms(
        &self,
        data: &RunData,
        terms: Vec<Term>,
    ) -> Result<FittedModel, FitError> {
        check_runs(
            data,
            terms.len() + usize::from(!terms.contains(&Term::Intercept)),
        )?;
        let factors = self.codings(data)?;
        fit_terms(
            data,
            factors,
            terms,
            self.rank_tolerance,
            self.replicate_tolerance,
        )
    }
}

/// At least one residual degree of freedom: `runs >= terms + 1`.
fn check_runs(data: &RunData, terms: usize) -> Result<(), FitError> {
    let n = data.runs();
    if n < terms + 1 {
        return Err(FitError::TooFewRuns {
            path: data.source.clone(),
            runs: n,
            terms,
            needed: terms + 1,
        });
    }
    Ok(())
}

/// A factor of a fitted model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Factor {
    /// The factor's name (e.g. `A`).
    pub name: String,
    /// The column it was read from (e.g. `A_N_per_m3`).
    pub column: String,
    /// Its coding.
    #[serde(flatten)]
    pub coding: FactorCoding,
}

/// A fitted response surface with its ANOVA, statistics and diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedModel {
    /// Where the data came from.
    pub source: PathBuf,
    /// The response column.
    pub response: String,
    /// The factors with their codings, in model order.
    pub factors: Vec<Factor>,
    /// The coefficients in coded units, in canonical term order.
    pub coefficients: Vec<Coefficient>,
    /// The ANOVA: one row per non-intercept term, then `model`, `residual`,
    /// `lack_of_fit` and `pure_error` (where replicates allow), `total`.
    pub anova: Vec<AnovaRow>,
    /// The fit statistics.
    pub stats: FitStatistics,
    /// The coded settings of each run.
    pub coded_runs: Vec<Vec<f64>>,
    /// The observed response per run.
    pub observed: Vec<f64>,
    /// The fitted response per run.
    pub fitted: Vec<f64>,
    /// The leverage `h_ii` per run.
    pub leverage: Vec<f64>,
    /// `(XᵀX)⁻¹` of the coded model matrix, row-major, rows and columns in
    /// the order of [`FittedModel::coefficients`] (for prediction
    /// intervals: [`FittedModel::to_model_uncertainty`]).
    pub xtx_inv: Vec<f64>,
}

/// The fit of `terms` (the intercept added, canonical order) to `data`
/// with the codings of `factors`: the least-squares solve, the coefficient
/// table, the ANOVA and the fit statistics (formulas in the module docs).
fn fit_terms(
    data: &RunData,
    factors: Vec<Factor>,
    mut terms: Vec<Term>,
    rank_tol: f64,
    rep_tol: f64,
) -> Result<FittedModel, FitError> {
    sort_canonical(&mut terms);
    if terms.first() != Some(&Term::Intercept) {
        terms.insert(0, Term::Intercept);
    }
    let names: Vec<String> = factors.iter().map(|f| f.name.clone()).collect();
    let n = data.runs();
    let p = terms.len();
    if n < p + 1 {
        return Err(FitError::TooFewRuns {
            path: data.source.clone(),
            runs: n,
            terms: p,
            needed: p + 1,
        });
    }
    let (mean, sst) = response_moments(data)?;
    let coded: Vec<Vec<f64>> = data
        .x
        .iter()
        .map(|row| {
            row.iter()
                .zip(&factors)
                .map(|(v, f)| f.coding.code(*v))
                .collect()
        })
        .collect();
    let x = DMatrix::from_fn(n, p, |r, c| terms[c].basis(&coded[r]));
    let y = DVector::from_column_slice(&data.y);
    let ls = LeastSquares::solve(&x, &y, rank_tol).map_err(|a| FitError::Aliased {
        path: data.source.clone(),
        term: term_name(terms[a.column], &names),
        pivot: a.pivot,
        tolerance: rank_tol,
    })?;
    let fit = Residual::of(&ls, sst, n - p);
    let (coefficients, mut anova) = term_rows(&terms, &names, &x, &ls, &fit);
    anova.insert(0, model_row(sst, p, &fit));
    anova.push(AnovaRow {
        term: "residual".into(),
        ss: fit.sse,
        df: fit.df,
        ms: Some(fit.mse),
        f: None,
        p: None,
    });
    anova.extend(pure_error_rows(&coded, &data.y, rep_tol, &fit));
    anova.push(AnovaRow {
        term: "total".into(),
        ss: sst,
        df: n - 1,
        ms: None,
        f: None,
        p: None,
    });
    let stats = statistics(&ls, &fit, n, p, mean, sst);
    Ok(FittedModel {
        source: data.source.clone(),
        response: data.response_column.clone(),
        factors,
        coefficients,
        anova,
        stats,
        coded_runs: coded,
        observed: data.y.clone(),
        fitted: ls.fitted.iter().copied().collect(),
        leverage: ls.leverage,
        xtx_inv: (0..p)
            .flat_map(|r| (0..p).map(move |c| (r, c)))
            .map(|(r, c)| ls.xtx_inv[(r, c)])
            .collect(),
    })
}

/// The response's mean and total sum of squares about it; an error for a
/// response whose squares overflow or that is constant.
fn response_moments(data: &RunData) -> Result<(f64, f64), FitError> {
    let n = data.runs();
    let mean = data.y.iter().sum::<f64>() / n as f64;
    let sst: f64 = data.y.iter().map(|v| (v - mean) * (v - mean)).sum();
    let scale: f64 = data.y.iter().map(|v| v * v).sum::<f64>();
    if !sst.is_finite() || !scale.is_finite() {
        return Err(FitError::InvalidModel(format!(
            "{}: response `{}` is too large in magnitude: its sum of squares overflows",
            data.source.display(),
            data.response_column
        )));
    }
    if sst <= 1e-24 * scale.max(f64::MIN_POSITIVE) {
        return Err(FitError::ConstantResponse {
            path: data.source.clone(),
            column: data.response_column.clone(),
            value: data.y.first().copied().unwrap_or(0.0),
            runs: n,
        });
    }
    Ok((mean, sst))
}

impl FittedModel {
    /// The factor names, in model order.
    pub fn factor_names(&self) -> Vec<String> {
        self.factors.iter().map(|f| f.name.clone()).collect()
    }

    /// The model's terms, in canonical order.
    pub fn terms(&self) -> Vec<Term> {
        self.coefficients.iter().map(|c| c.term).collect()
    }

    /// The ANOVA row named `term` (`A*B`, `model`, `residual`, ...).
    pub fn anova_row(&self, term: &str) -> Option<&AnovaRow> {
        self.anova.iter().find(|r| r.term == term)
    }

    /// The coded coefficient of `term` (0 if the model lacks it).
    pub fn coded(&self, term: Term) -> f64 {
        self.coefficients
            .iter()
            .find(|c| c.term == term)
            .map_or(0.0, |c| c.estimate)
    }

    /// Evaluates the model at coded `x`.
    pub fn predict_coded(&self, x: &[f64]) -> f64 {
        self.coefficients
            .iter()
            .map(|c| c.estimate * c.term.basis(x))
            .sum()
    }

    /// Evaluates the model at actual `a` (one value per factor).
    pub fn predict_actual(&self, a: &[f64]) -> f64 {
        let x: Vec<f64> = a
            .iter()
            .zip(&self.factors)
            .map(|(v, f)| f.coding.code(*v))
            .collect();
        self.predict_coded(&x)
    }

    /// Gradient of the model with respect to the coded inputs at `x`.
    pub fn gradient_coded(&self, x: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; self.factors.len()];
        for c in &self.coefficients {
            match c.term {
                Term::Intercept => {}
                Term::Linear(i) => g[i as usize] += c.estimate,
                Term::Interaction(i, j) => {
                    g[i as usize] += c.estimate * x[j as usize];
                    g[j as usize] += c.estimate * x[i as usize];
                }
                Term::Square(i) => g[i as usize] += 2.0 * c.estimate * x[i as usize],
            }
        }
        g
    }

    /// The equation in actual units: each coded term expanded through
    /// `x = (a − center) / half_range`. A non-hierarchical model yields
    /// lower-order actual terms it does not hold in coded form. Returned in
    /// canonical order, with exact zeros from the expansion dropped.
    pub fn actual_coefficients(&self) -> Vec<(Term, f64)> {
        let mut acc: std::collections::BTreeMap<Term, f64> = Default::default();
        let cod = |i: u8| self.factors[i as usize].coding;
        for c in &self.coefficients {
            let b = c.estimate;
            match c.term {
                Term::Intercept => *acc.entry(Term::Intercept).or_default() += b,
                Term::Linear(i) => {
                    let (m, h) = (cod(i).center, cod(i).half_range);
                    *acc.entry(Term::Linear(i)).or_default() += b / h;
                    *acc.entry(Term::Intercept).or_default() -= b * m / h;
                }
                Term::Interaction(i, j) => {
                    let (mi, hi) = (cod(i).center, cod(i).half_range);
                    let (mj, hj) = (cod(j).center, cod(j).half_range);
                    let s = b / (hi * hj);
                    *acc.entry(Term::Interaction(i, j)).or_default() += s;
                    *acc.entry(Term::Linear(i)).or_default() -= s * mj;
                    *acc.entry(Term::Linear(j)).or_default() -= s * mi;
                    *acc.entry(Term::Intercept).or_default() += s * mi * mj;
                }
                Term::Square(i) => {
                    let (m, h) = (cod(i).center, cod(i).half_range);
                    let s = b / (h * h);
                    *acc.entry(Term::Square(i)).or_default() += s;
                    *acc.entry(Term::Linear(i)).or_default() -= 2.0 * s * m;
                    *acc.entry(Term::Intercept).or_default() += s * m * m;
                }
            }
        }
        acc.into_iter().collect()
    }

    /// Residuals `observed − fitted`.
    pub fn residuals(&self) -> Vec<f64> {
        self.observed
            .iter()
            .zip(&self.fitted)
            .map(|(o, f)| o - f)
            .collect()
    }

    /// Internally studentized residuals `e_i / sqrt(MSE (1 − h_ii))`
    /// (None for a run with leverage 1 or a perfect fit).
    pub fn studentized_residuals(&self) -> Vec<Option<f64>> {
        let mse = self.stats.mse;
        self.residuals()
            .iter()
            .zip(&self.leverage)
            .map(|(e, h)| {
                let d = mse * (1.0 - h);
                if d > 0.0 {
                    Some(e / d.sqrt())
                } else {
                    None
                }
            })
            .collect()
    }

    /// Externally studentized residuals (deleted-residual t values),
    /// `t_i = r_i sqrt((n − p − 1) / (n − p − r_i²))` from the internally
    /// studentized `r_i`: Design-Expert's default for its residual plots.
    /// None where `r_i` is undefined or the denominator vanishes.
    pub fn externally_studentized_residuals(&self) -> Vec<Option<f64>> {
        let df = self.stats.df_residual as f64;
        self.studentized_residuals()
            .into_iter()
            .map(|r| {
                r.and_then(|r| {
                    let d = df - r * r;
                    if df > 1.0 && d > 0.0 {
                        Some(r * ((df - 1.0) / d).sqrt())
                    } else {
                        None
                    }
                })
            })
            .collect()
    }

    /// The two-sided critical t value at significance `alpha` on the residual
    /// degrees of freedom (the Pareto chart's limit line).
    pub fn t_critical(&self, alpha: f64) -> Option<f64> {
        crate::stats::t_critical(alpha, self.stats.df_residual as f64)
    }

    /// What the predictor's prediction interval of this fit needs: the
    /// residual degrees of freedom, the residual mean square and the upper
    /// triangle of `(XᵀX)⁻¹` over the canonical quadratic basis of the
    /// model's factors ([`fertibond_predictor::uncertainty::canonical_index`];
    /// at most 4 factors, 15 terms).
    pub fn to_model_uncertainty(&self) -> Result<ModelUncertainty, FitError> {
        let p = self.coefficients.len();
        let k = self.factors.len();
        let n = basis_len(k);
        let too_big = || {
            FitError::InvalidModel(format!(
                "a prediction interval holds a quadratic in at most 4 factors; this model has {k}"
            ))
        };
        // (X'X)^-1 over the canonical basis: each term's row and column at
        // its canonical index, zeros for the terms the model lacks.
        let mut idx = Vec::with_capacity(p);
        for c in &self.coefficients {
            idx.push(canonical_index(c.term, k).ok_or_else(too_big)?);
        }
        let mut dense = vec![0.0; n * n];
        for (a, ia) in idx.iter().enumerate() {
            for (b, ib) in idx.iter().enumerate() {
                dense[ia * n + ib] = self.xtx_inv[a * p + b];
            }
        }
        let mut tri = heapless::Vec::new();
        for r in 0..n {
            for c in r..n {
                // f32: the stored precision (see `ModelUncertainty::xtx_inv`)
                tri.push(dense[r * n + c] as f32).map_err(|_| too_big())?;
            }
        }
        Ok(ModelUncertainty {
            df_residual: u32::try_from(self.stats.df_residual).map_err(|_| {
                FitError::InvalidModel("too many residual degrees of freedom".into())
            })?,
            mse: self.stats.mse,
            xtx_inv: fertibond_predictor::Triangle(tri),
        })
    }

    /// The fit in the predictor's exchange type (at most 7 factors, names of
    /// at most 16 bytes).
    pub fn to_coded_quadratic(&self) -> Result<CodedQuadratic, FitError> {
        let factors = self
            .factors
            .iter()
            .map(|f| CodedFactor::new(&f.name, f.coding))
            .collect::<Result<Vec<_>, _>>()?;
        let terms: Vec<TermCoefficient> = self
            .coefficients
            .iter()
            .map(|c| TermCoefficient {
                term: c.term,
                value: c.estimate,
            })
            .collect();
        Ok(CodedQuadratic::new(&factors, &terms)?)
    }
}
