//! The small statistics every study shares: sample moments and Student's t.
//!
//! One home for each, so that the regeneration, the convergence study, the
//! fit engine and the discrepancy workflow compute them the same way. The
//! distributions are statrs's; these wrappers only guard its arguments
//! (statrs panics on a non-finite argument and refuses non-positive degrees
//! of freedom) and return `None` where no value exists.

use statrs::distribution::{ContinuousCDF, StudentsT};

/// The sample mean and the sample standard deviation (divisor `n - 1`) of
/// `v`; the deviation is `None` with fewer than two values, the mean NaN
/// with none.
pub fn mean_sd(v: &[f64]) -> (f64, Option<f64>) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd =
        (v.len() > 1).then(|| (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt());
    (m, sd)
}

/// The quantile `t_{p, df}` of Student's t distribution (`p` in (0, 1),
/// `df > 0`); `None` for arguments outside those ranges.
pub fn t_quantile(p: f64, df: f64) -> Option<f64> {
    if !(p > 0.0 && p < 1.0 && df.is_finite() && df > 0.0) {
        return None;
    }
    StudentsT::new(0.0, 1.0, df).ok().map(|t| t.inverse_cdf(p))
}

/// The two-sided critical value `t_{1 - alpha/2, df}`; `None` unless
/// `alpha` lies in (0, 1) and `df > 0`.
pub fn t_critical(alpha: f64, df: f64) -> Option<f64> {
    if !(alpha > 0.0 && alpha < 1.0) {
        return None;
    }
    t_quantile(1.0 - alpha / 2.0, df)
}

/// The two-sided p value `2 S(|t|)` (S the survival function, accurate
/// for small p) of a t statistic on `df` degrees of freedom, clamped to
/// [0, 1]; `None` for a non-finite `t` or `df <= 0`.
pub fn t_two_sided_p(t: f64, df: f64) -> Option<f64> {
    if !(t.is_finite() && df.is_finite() && df > 0.0) {
        return None;
    }
    StudentsT::new(0.0, 1.0, df)
        .ok()
        .map(|d| (2.0 * d.sf(t.abs())).clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values from scipy.stats.t (ppf, sf).
    #[test]
    fn t_quantiles_and_p_values_match_scipy() {
        const TOL: f64 = 1e-9;
        let q = t_quantile(0.975, 2.0).unwrap();
        assert!((q - 4.302652729911275).abs() < TOL, "{q}");
        let q = t_critical(0.05, 14.0).unwrap();
        assert!((q - 2.1447866879169273).abs() < TOL, "{q}");
        let p = t_two_sided_p(2.0, 10.0).unwrap();
        assert!((p - 0.07338803477074489).abs() < TOL, "{p}");
        assert!(t_quantile(0.975, 0.0).is_none());
        assert!(t_quantile(1.0, 3.0).is_none());
        assert!(t_two_sided_p(f64::NAN, 3.0).is_none());
        assert!(t_critical(0.0, 3.0).is_none());
    }

    #[test]
    fn moments_of_a_small_sample() {
        let (m, sd) = mean_sd(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        assert!((sd.unwrap() - 1.2909944487358056).abs() < 1e-15);
        assert_eq!(mean_sd(&[5.0]).1, None);
    }
}
