//! A force-displacement curve and its two curve features.
//!
//! **File.** CSV with a header naming `displacement_mm` (plate travel, mm)
//! and `load_N` (load, N); other columns are ignored, the table rules of
//! [`super`] apply, values must be finite, the travel must not decrease
//! and there must be at least two rows. Errors name the file and the line.
//!
//! **Features** of a curve `[travel, load]` whose peak (its largest load,
//! the first row of it) is `(x_pk, F_pk)`:
//!
//! - pre-peak work ratio `W / (F_pk (x_pk - x_0))`, `W` the work from the
//!   first row to the peak by the trapezoid rule: the fullness of the
//!   rising curve (1/2 for a straight rise, 2/3 for `F ~ x^(1/2)`), a
//!   shape carried without the peak's scatter a second time; none when
//!   the peak is the first row;
//! - post-peak load ratio `F(x_pk + 0.1 mm) / F_pk` (linear interpolation):
//!   how much load the fractured pellet keeps; none when the curve ends
//!   before 0.1 mm past the peak (a test stopped at the break) or the load
//!   there is not positive.
//!
//! The measured-data reader computes them from a sample's `curve_csv`, the
//! sensitivity campaign from each DEM run's stored curve
//! (`discrepancy::sensitivity`), and `synth` from its synthetic curves.

use std::path::Path;

use super::error::{field_error, read_text, MeasuredError};
use super::table::Table;

/// Travel past the peak at which the post-peak load is read (mm). The DEM
/// run stops `stop_past_peak_mm` = 0.2 mm after fracture, so 0.1 mm lies
/// inside every fractured run's curve.
pub const POST_PEAK_OFFSET_MM: f64 = 0.1;

/// The largest relative difference allowed between a curve's largest load
/// and its row's `max_load_N` (-): both come from the same record.
pub const CURVE_PEAK_TOL: f64 = 0.02;

/// Reads a force-displacement curve CSV (see the module docs).
pub fn read_curve(path: &Path) -> Result<Vec<[f64; 2]>, MeasuredError> {
    parse_curve(&read_text(path)?, path)
}

/// Parses curve CSV text (`path` names it in errors).
pub fn parse_curve(text: &str, path: &Path) -> Result<Vec<[f64; 2]>, MeasuredError> {
    let t = Table::parse(path, text)?;
    let (cx, cf) = (
        t.required(path, "displacement_mm")?,
        t.required(path, "load_N")?,
    );
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(t.rows.len());
    for r in &t.rows {
        let num = |c: usize| -> Result<f64, MeasuredError> {
            let s = &r.fields[c];
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    field_error(
                        path,
                        r.line,
                        &t.header[c],
                        format!("{s:?} is not a finite number"),
                    )
                })
        };
        let (x, y) = (num(cx)?, num(cf)?);
        if let Some(last) = out.last() {
            if x < last[0] {
                return Err(field_error(
                    path,
                    r.line,
                    "displacement_mm",
                    format!("{x} decreases (previous row {})", last[0]),
                ));
            }
        }
        out.push([x, y]);
    }
    if out.len() < 2 {
        return Err(field_error(
            path,
            0,
            "",
            format!("{} curve rows (at least 2 are needed)", out.len()),
        ));
    }
    Ok(out)
}

/// The row of a curve's peak: the first row of its largest load.
pub fn peak_row(curve: &[[f64; 2]]) -> usize {
    curve
        .iter()
        .enumerate()
        .fold(0, |k, (i, r)| if r[1] > curve[k][1] { i } else { k })
}

/// The curve features (pre-peak work ratio, post-peak load ratio; see the
/// module docs) of `curve` (travel increasing) whose peak is row `ipk`;
/// both `None` for a row outside the curve.
pub fn curve_features(curve: &[[f64; 2]], ipk: usize) -> (Option<f64>, Option<f64>) {
    if ipk >= curve.len() {
        return (None, None);
    }
    let work: f64 = curve[..=ipk]
        .windows(2)
        .map(|w| 0.5 * (w[0][1] + w[1][1]) * (w[1][0] - w[0][0]))
        .sum();
    let [xp, fp] = curve[ipk];
    let target = xp + POST_PEAK_OFFSET_MM;
    let mut ratio = None;
    for w in curve[ipk..].windows(2) {
        if w[1][0] >= target - 1e-12 {
            let t = ((target - w[0][0]) / (w[1][0] - w[0][0]).max(1e-15)).clamp(0.0, 1.0);
            let f = w[0][1] + t * (w[1][1] - w[0][1]);
            ratio = (f > 0.0 && fp > 0.0).then_some(f / fp);
            break;
        }
    }
    let wr = work / (fp * (xp - curve[0][0]));
    ((wr.is_finite() && wr > 0.0 && ipk > 0).then_some(wr), ratio)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curve_features_of_known_shapes() {
        // straight rise to 100 N at 1 mm, then a linear drop to 40 N at 1.2 mm
        let mut c: Vec<[f64; 2]> = (0..=100).map(|i| [i as f64 * 0.01, i as f64]).collect();
        for j in 1..=20 {
            c.push([1.0 + j as f64 * 0.01, 100.0 - 3.0 * j as f64]);
        }
        assert_eq!(peak_row(&c), 100);
        let (w, p) = curve_features(&c, 100);
        assert!((w.unwrap() - 0.5).abs() < 1e-12, "{w:?}");
        assert!((p.unwrap() - 0.7).abs() < 1e-12, "{p:?}");
        // a curve that stops at the peak has no post-peak ratio
        let (w, p) = curve_features(&c[..=100], 100);
        assert!(w.is_some() && p.is_none());
        assert_eq!(curve_features(&c, 500), (None, None));
    }

    #[test]
    fn bad_curves_name_file_line_and_column() {
        let p = Path::new("c.csv");
        let e = parse_curve("displacement_mm,load_N\r\n0,0\r\n0.1,x\r\n", p)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("c.csv, line 3, column `load_N`") && e.contains("\"x\""),
            "{e}"
        );
        let e = parse_curve("displacement_mm,load_N\n0,0\n-1,2\n", p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3") && e.contains("decreases"), "{e}");
        let e = parse_curve("travel,load_N\n0,0\n", p)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("displacement_mm") && e.contains("missing"),
            "{e}"
        );
        let e = parse_curve("displacement_mm,load_N\n0,0\n", p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("1 curve rows"), "{e}");
        let c = parse_curve("time_s,displacement_mm,load_N\n0,0,0\n1,0.1,5\n", p).unwrap();
        assert_eq!(c, vec![[0.0, 0.0], [0.1, 5.0]]);
    }
}
