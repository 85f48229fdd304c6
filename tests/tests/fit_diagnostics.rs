//! Regression diagnostics against their definitions: leverages sum to p,
//! PRESS residuals equal leave-one-out prediction errors, externally
//! studentised residuals use the leave-one-out residual variance.

use fertibond::fit::{fit_csv_full, FitSettings, ModelKind, RunData};
use fertibond_validation::data_file;

/// Agreement between closed forms and brute-force refits (round-off only).
const LOO_TOL: f64 = 1e-8;

#[test]
fn closed_forms_match_leave_one_out_refits() {
    let path = data_file("paper-simulation/table7_bbd_runs.csv");
    let factors = ["A", "B", "D", "E"];
    let s = FitSettings::new(ModelKind::Quadratic);
    let m = fit_csv_full(&path, "Y2", &factors, &s).unwrap();
    let d = RunData::read_csv(&path, "Y2", &factors).unwrap();
    let p = m.coefficients.len() as f64;
    assert!(
        (m.leverage.iter().sum::<f64>() - p).abs() < 1e-10,
        "trace of the hat matrix is p"
    );
    let ext = m.externally_studentized_residuals();
    let mut press = 0.0;
    for (i, ext_i) in ext.iter().enumerate() {
        // Refit without run i, keeping the full data's coding.
        let mut x = d.x.clone();
        let mut y = d.y.clone();
        x.remove(i);
        y.remove(i);
        let loo = RunData::from_rows(&factors, "Y2", x, y).unwrap();
        let coding = fertibond::fit::Coding::Given(
            m.factors
                .iter()
                .map(|f| fertibond::fit::NamedCoding {
                    name: f.name.clone(),
                    center: f.coding.center,
                    half_range: f.coding.half_range,
                })
                .collect(),
        );
        let mi = FitSettings::new(ModelKind::Quadratic)
            .with_coding(coding)
            .unwrap()
            .fit(&loo)
            .unwrap();
        let e_loo = d.y[i] - mi.predict_actual(&d.x[i]);
        let e = m.observed[i] - m.fitted[i];
        let h = m.leverage[i];
        assert!(
            (e / (1.0 - h) - e_loo).abs() < LOO_TOL,
            "PRESS residual of run {}",
            i + 1
        );
        press += e_loo * e_loo;
        let t = e / (mi.stats.std_dev * (1.0 - h).sqrt());
        assert!(
            (ext_i.unwrap() - t).abs() < LOO_TOL,
            "external t of run {}",
            i + 1
        );
    }
    assert!((m.stats.press.unwrap() - press).abs() < LOO_TOL * press);
}
