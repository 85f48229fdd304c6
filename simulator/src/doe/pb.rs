//! Plackett-Burman designs.

use super::{Design, DesignError};

/// The run counts with a generator.
pub const PB_RUNS: [usize; 5] = [8, 12, 16, 20, 24];

/// The first rows (generators) of the cyclic Plackett-Burman designs
/// (Plackett & Burman 1946; Montgomery Table 8.23): `+` is +1.
fn generator(n: usize) -> Option<&'static str> {
    Some(match n {
        8 => "+++-+--",
        12 => "++-+++---+-",
        16 => "++++-+-++--+---",
        20 => "++--++++-+-+----++-",
        24 => "+++++-+-++--++--+-+----",
        _ => return None,
    })
}

/// The N-run Plackett-Burman design for `factors` factors (1 to N − 1); the
/// remaining N − 1 − factors columns are dummies. As in Plackett & Burman
/// (1946) and Montgomery's Table 8.23, the generator is the first column and
/// column j is it cyclically shifted down by j (row i, column j holds
/// generator element (i − j) mod (N − 1)); the last row is all −1.
pub fn plackett_burman(runs: usize, factors: usize) -> Result<Design, DesignError> {
    let g = generator(runs).ok_or_else(|| DesignError::Unsupported {
        kind: "plackett-burman",
        why: format!("{runs} runs: supported run counts are {PB_RUNS:?}"),
    })?;
    if factors == 0 || factors > runs - 1 {
        return Err(DesignError::Unsupported {
            kind: "plackett-burman",
            why: format!(
                "{factors} factors: a {runs}-run design holds 1 to {}",
                runs - 1
            ),
        });
    }
    let g: Vec<f64> = g
        .chars()
        .map(|c| if c == '+' { 1.0 } else { -1.0 })
        .collect();
    let m = runs - 1;
    let mut points: Vec<Vec<f64>> = (0..m)
        .map(|i| (0..m).map(|j| g[(i + m - j) % m]).collect())
        .collect();
    points.push(vec![-1.0; m]);
    Ok(Design::new(
        format!("plackett-burman-{runs}"),
        factors,
        m - factors,
        points,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_column_is_the_generator() {
        let d = plackett_burman(12, 11).unwrap();
        let col: String = d.points[..11]
            .iter()
            .map(|p| if p[0] > 0.0 { '+' } else { '-' })
            .collect();
        assert_eq!(col, "++-+++---+-");
        let col1: String = d.points[..11]
            .iter()
            .map(|p| if p[1] > 0.0 { '+' } else { '-' })
            .collect();
        assert_eq!(col1, "-++-+++---+", "shifted down by one");
    }

    #[test]
    fn columns_are_balanced_and_orthogonal() {
        for n in PB_RUNS {
            let d = plackett_burman(n, n - 1).unwrap();
            assert_eq!(d.runs(), n);
            for a in 0..n - 1 {
                let s: f64 = d.points.iter().map(|p| p[a]).sum();
                assert_eq!(s, 0.0, "N={n} column {a} unbalanced");
                for b in a + 1..n - 1 {
                    let dot: f64 = d.points.iter().map(|p| p[a] * p[b]).sum();
                    assert_eq!(dot, 0.0, "N={n} columns {a},{b} not orthogonal");
                }
            }
        }
        assert!(plackett_burman(10, 3).is_err());
        assert!(plackett_burman(12, 12).is_err());
    }
}
