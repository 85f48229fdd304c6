//! The EDEM-equivalent preset against its committed calibration
//! (`data/edem/`, written by `fertibond edem-calibrate`): the preset is the
//! calibrated construction, and one hold-out run reproduces its committed
//! result bit for bit.

use fertibond::dem::{CompressionConfig, CompressionTest};
use fertibond_validation::data_file;

#[test]
fn preset_is_the_committed_calibrated_construction() {
    let text = std::fs::read_to_string(data_file("edem/best.toml")).unwrap();
    let best: CompressionConfig = toml::from_str(&text).unwrap();
    assert_eq!(best, CompressionConfig::edem_equivalent());
}

/// One row of the hold-out campaign's `results.csv`.
struct Row {
    id: String,
    factors: [f64; 5],
    seed: u64,
    y2_n: f64,
    steps: u64,
    state_hash: String,
}

fn holdout_rows() -> Vec<Row> {
    let path = data_file("edem/holdout/campaign/results.csv");
    let mut reader = csv::Reader::from_path(&path).unwrap();
    let header = reader.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (id, seed, y2, steps, hash) = (
        col("run_id"),
        col("packing_seed"),
        col("Y2_load_N"),
        col("steps"),
        col("state_hash"),
    );
    let factors = ["A_N_per_m3", "B_N_per_m3", "C_Pa", "D_Pa", "E_mm"].map(col);
    reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            let num = |i: usize| r[i].parse::<f64>().unwrap();
            Row {
                id: r[id].to_string(),
                factors: factors.map(num),
                seed: r[seed].parse().unwrap(),
                y2_n: num(y2),
                steps: r[steps].parse().unwrap(),
                state_hash: r[hash].to_string(),
            }
        })
        .collect()
}

#[test]
fn a_holdout_run_reproduces_its_committed_result() {
    let rows = holdout_rows();
    assert!(rows.len() >= 29, "{} hold-out runs", rows.len());
    // The shortest run keeps the test quick.
    let row = rows.iter().min_by_key(|r| r.steps).unwrap();
    let mut c = CompressionConfig::edem_equivalent();
    let [a, b, cc, d, e] = row.factors;
    c.bond.normal_stiffness_n_per_m3 = a;
    c.bond.shear_stiffness_n_per_m3 = b;
    c.bond.critical_normal_stress_pa = cc;
    c.bond.critical_shear_stress_pa = d;
    c.bond.bond_radius_mm = e;
    c.pellet.seed = row.seed;
    c.threads = 2;
    let r = CompressionTest::new(c).unwrap().run(&mut ()).unwrap();
    assert_eq!(
        format!("{:016x}", r.state_hash),
        row.state_hash,
        "{}: state hash",
        row.id
    );
    assert_eq!(r.peak_load_n, row.y2_n, "{}: Y2", row.id);
}
