//! Box-Behnken designs.

use super::{Design, DesignError};

/// The factor blocks that carry a two-level factorial, 0-based.
fn blocks(k: usize) -> Option<Vec<Vec<usize>>> {
    Some(match k {
        3..=5 => {
            let mut b = Vec::new();
            for i in 0..k {
                for j in i + 1..k {
                    b.push(vec![i, j]);
                }
            }
            b
        }
        // Box & Behnken (1960), six factors: a partially balanced design in
        // blocks of three.
        6 => vec![
            vec![0, 1, 3],
            vec![1, 2, 4],
            vec![2, 3, 5],
            vec![0, 3, 4],
            vec![1, 4, 5],
            vec![0, 2, 5],
        ],
        // Seven factors: the balanced incomplete block design (7, 3, 1).
        7 => vec![
            vec![3, 4, 5],
            vec![0, 5, 6],
            vec![1, 4, 6],
            vec![0, 1, 3],
            vec![2, 3, 6],
            vec![0, 2, 4],
            vec![1, 2, 5],
        ],
        _ => return None,
    })
}

/// The Box-Behnken design for `k` factors (3 to 7) with `center_points`
/// centre runs, in standard order: blocks in order, each block's factorial
/// with its last factor alternating fastest, centre points last.
pub fn box_behnken(k: usize, center_points: usize) -> Result<Design, DesignError> {
    super::check_centre("box-behnken", center_points)?;
    let b = blocks(k).ok_or_else(|| DesignError::Unsupported {
        kind: "box-behnken",
        why: format!("{k} factors: supported are 3 to 7"),
    })?;
    let mut points = Vec::new();
    for block in &b {
        let m = block.len();
        for s in 0..(1usize << m) {
            let mut p = vec![0.0; k];
            for (q, &f) in block.iter().enumerate() {
                let bit = (s >> (m - 1 - q)) & 1;
                p[f] = if bit == 1 { 1.0 } else { -1.0 };
            }
            points.push(p);
        }
    }
    points.extend((0..center_points).map(|_| vec![0.0; k]));
    Ok(Design::new("box-behnken".into(), k, 0, points))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_counts_and_balance() {
        for (k, n) in [(3, 12), (4, 24), (5, 40), (6, 48), (7, 56)] {
            let d = box_behnken(k, 3).unwrap();
            assert_eq!(d.runs(), n + 3, "k={k}");
            for f in 0..k {
                let s: f64 = d.points.iter().map(|p| p[f]).sum();
                assert_eq!(s, 0.0);
                let nz = d.points.iter().filter(|p| p[f] != 0.0).count();
                assert_eq!(
                    nz * k,
                    n * b_len(k),
                    "each factor carries the same number of ±1"
                );
            }
        }
        assert!(box_behnken(2, 1).is_err() && box_behnken(8, 1).is_err());
    }

    fn b_len(k: usize) -> usize {
        if k <= 5 {
            2
        } else {
            3
        }
    }
}
