//! Least squares by Householder QR of the coded model matrix.
//!
//! With `X = Q R` (thin, `Q` n×p orthonormal, `R` p×p upper triangular):
//! `b = R⁻¹ Qᵀ y`, `(XᵀX)⁻¹ = R⁻¹ R⁻ᵀ` (so `c_jj` is the squared norm of
//! row `j` of `R⁻¹`) and the leverages are `h_ii = ‖Q_i·‖²`. The normal
//! equations are never formed, so the condition number enters once, not
//! squared.
//!
//! Rank deficiency: without pivoting, `|R_jj|` is the distance of column `j`
//! from the span of the columns before it. A column whose relative pivot
//! `|R_jj| / ‖x_j‖` is below the rank tolerance is aliased with earlier
//! terms, and the fit is refused naming that term.

use nalgebra::{DMatrix, DVector};

/// The running state of one least-squares solve (kept apart from the
/// settings and from the fitted, reported model).
#[derive(Debug, Clone)]
pub(crate) struct LeastSquares {
    /// Coefficients, one per column.
    pub b: DVector<f64>,
    /// Fitted values.
    pub fitted: DVector<f64>,
    /// Residuals `y - fitted`.
    pub residuals: DVector<f64>,
    /// Diagonal of `(XᵀX)⁻¹`.
    pub c_diag: Vec<f64>,
    /// The whole `(XᵀX)⁻¹ = R⁻¹ R⁻ᵀ` (p×p), for prediction intervals.
    pub xtx_inv: DMatrix<f64>,
    /// Leverages `h_ii`.
    pub leverage: Vec<f64>,
    /// Residual sum of squares.
    pub sse: f64,
}

/// Why a solve failed: the index of the first aliased column and its
/// relative pivot.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Aliased {
    pub column: usize,
    pub pivot: f64,
}

impl LeastSquares {
    /// Solves `min ‖X b − y‖`; `x` must have at least as many rows as columns.
    pub fn solve(x: &DMatrix<f64>, y: &DVector<f64>, rank_tol: f64) -> Result<Self, Aliased> {
        let (n, p) = x.shape();
        debug_assert!(n >= p);
        let norms: Vec<f64> = (0..p).map(|j| x.column(j).norm()).collect();
        let qr = x.clone().qr();
        let r = qr.r();
        let q = qr.q();
        for j in 0..p {
            let rel = if norms[j] > 0.0 {
                r[(j, j)].abs() / norms[j]
            } else {
                0.0
            };
            if rel.is_nan() || rel < rank_tol {
                return Err(Aliased {
                    column: j,
                    pivot: rel,
                });
            }
        }
        let qty = q.transpose() * y;
        let b = r.solve_upper_triangular(&qty).ok_or(Aliased {
            column: p.saturating_sub(1),
            pivot: 0.0,
        })?;
        let rinv = r
            .solve_upper_triangular(&DMatrix::identity(p, p))
            .ok_or(Aliased {
                column: p.saturating_sub(1),
                pivot: 0.0,
            })?;
        let c_diag = (0..p).map(|j| rinv.row(j).norm_squared()).collect();
        let xtx_inv = &rinv * rinv.transpose();
        let leverage = (0..n).map(|i| q.row(i).norm_squared()).collect();
        let fitted = x * &b;
        let residuals = y - &fitted;
        let sse = residuals.norm_squared();
        Ok(Self {
            b,
            fitted,
            residuals,
            c_diag,
            xtx_inv,
            leverage,
            sse,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_line_and_alias_detection() {
        let x = DMatrix::from_row_slice(4, 2, &[1.0, -1.0, 1.0, 0.0, 1.0, 0.5, 1.0, 1.0]);
        let y = DVector::from_iterator(4, [-1.0, 0.0, 0.5, 1.0].iter().map(|v| 3.0 + 2.0 * v));
        let ls = LeastSquares::solve(&x, &y, 1e-10).unwrap();
        assert!((ls.b[0] - 3.0).abs() < 1e-12 && (ls.b[1] - 2.0).abs() < 1e-12);
        assert!(ls.sse < 1e-20);
        let s: f64 = ls.leverage.iter().sum();
        assert!((s - 2.0).abs() < 1e-12, "trace of the hat matrix is p");
        let x = DMatrix::from_row_slice(3, 3, &[1.0, 1.0, 2.0, 1.0, 2.0, 4.0, 1.0, 3.0, 6.0]);
        let e = LeastSquares::solve(&x, &DVector::from_element(3, 1.0), 1e-10).unwrap_err();
        assert_eq!(e.column, 2);
    }
}
