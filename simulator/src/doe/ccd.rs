//! Central-composite designs.

use super::{Design, DesignError};

/// The axial distance of a central-composite design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CcdAlpha {
    /// α = 1: axial points on the faces of the cube (three levels).
    FaceCentred,
    /// α = F^(1/4), F = 2^k: the design is rotatable.
    Rotatable,
    /// A given α > 0.
    Custom(f64),
}

/// The central-composite design for `k` factors (2 to 7): the full 2^k
/// factorial (standard order, first factor alternating fastest), then the
/// axial points (−α, +α) per factor, then `center_points` centre runs.
/// Returns the design and its α.
pub fn central_composite(
    k: usize,
    alpha: CcdAlpha,
    center_points: usize,
) -> Result<(Design, f64), DesignError> {
    super::check_centre("central-composite", center_points)?;
    if !(2..=7).contains(&k) {
        return Err(DesignError::Unsupported {
            kind: "central-composite",
            why: format!("{k} factors: supported are 2 to 7"),
        });
    }
    let f = (1usize << k) as f64;
    let (a, name) = match alpha {
        CcdAlpha::FaceCentred => (1.0, "ccd-face-centred"),
        CcdAlpha::Rotatable => (f.powf(0.25), "ccd-rotatable"),
        CcdAlpha::Custom(a) => {
            if !(a.is_finite() && a > 0.0) {
                return Err(DesignError::Unsupported {
                    kind: "central-composite",
                    why: format!("alpha {a} must be finite and > 0"),
                });
            }
            (a, "ccd")
        }
    };
    let mut points = Vec::new();
    for s in 0..(1usize << k) {
        points.push(
            (0..k)
                .map(|i| if (s >> i) & 1 == 1 { 1.0 } else { -1.0 })
                .collect(),
        );
    }
    for i in 0..k {
        for sign in [-1.0, 1.0] {
            let mut p = vec![0.0; k];
            p[i] = sign * a;
            points.push(p);
        }
    }
    points.extend((0..center_points).map(|_| vec![0.0; k]));
    Ok((Design::new(name.into(), k, 0, points), a))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotatable_moment_condition() {
        // Rotatability: Σ x_i⁴ = 3 Σ x_i² x_j² over the design.
        for k in 2..=7 {
            let (d, a) = central_composite(k, CcdAlpha::Rotatable, 4).unwrap();
            assert_eq!(d.runs(), (1 << k) + 2 * k + 4);
            let m4: f64 = d.points.iter().map(|p| p[0].powi(4)).sum();
            let m22: f64 = d.points.iter().map(|p| p[0] * p[0] * p[1] * p[1]).sum();
            assert!((m4 - 3.0 * m22).abs() < 1e-9 * m4, "k={k} alpha={a}");
        }
        let (_, a) = central_composite(3, CcdAlpha::FaceCentred, 1).unwrap();
        assert_eq!(a, 1.0);
    }
}
