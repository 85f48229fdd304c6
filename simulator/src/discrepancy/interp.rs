//! Piecewise-linear interpolation of a response over an effect's
//! magnitude, the last segment extrapolated beyond the largest magnitude:
//! the one rule that `synth`, the proof's data and the DEM reruns share.

/// `y(m)` on the points `(x, y)` of `pts` (sorted here by `x`); `None`
/// with fewer than two points.
pub(crate) fn piecewise_linear(pts: &mut [(f64, f64)], m: f64) -> Option<f64> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    if pts.len() < 2 {
        return None;
    }
    for w in pts.windows(2) {
        if m <= w[1].0 {
            let t = (m - w[0].0) / (w[1].0 - w[0].0).max(1e-12);
            return Some(w[0].1 + t * (w[1].1 - w[0].1));
        }
    }
    let (a, b) = (pts[pts.len() - 2], pts[pts.len() - 1]);
    Some(b.1 + (m - b.0) * (b.1 - a.1) / (b.0 - a.0).max(1e-12))
}

#[cfg(test)]
mod tests {
    use super::piecewise_linear;

    #[test]
    fn interpolates_inside_and_extrapolates_the_last_segment() {
        let mut p = [(1.0, 2.0), (0.0, 0.0), (2.0, 3.0)];
        assert_eq!(piecewise_linear(&mut p, 0.5), Some(1.0));
        assert_eq!(piecewise_linear(&mut p, 1.5), Some(2.5));
        assert_eq!(piecewise_linear(&mut p, 3.0), Some(4.0));
        assert_eq!(piecewise_linear(&mut [(0.0, 1.0)], 0.5), None);
    }
}
