//! The parity campaign: one run per EDEM point and packing seed.

use std::path::Path;

use serde::Serialize;

use super::{ParityError, ParityOptions};
use crate::campaign::{self, Campaign, FactorValue, RunSpec};
use crate::dem::CompressionConfig;
use crate::paper::EdemRun;

/// The factor names of a run's table row.
const NAMES: [&str; 5] = ["A", "B", "C", "D", "E"];

/// What the campaign's settings hash covers.
#[derive(Serialize)]
struct Settings<'a> {
    study: &'static str,
    base: &'a CompressionConfig,
    tables: &'a [u8],
    seeds: &'a [u64],
}

/// The run id of point `p` on seed `s`: `t4-01-s1`.
pub(super) fn run_id(p: &EdemRun, seed: u64) -> String {
    format!("{}-s{seed}", p.label())
}

/// The base configuration with the point's A..E and the seed.
fn config(base: &CompressionConfig, p: &EdemRun, seed: u64) -> CompressionConfig {
    let mut c = base.clone();
    let [a, b, cc, d, e] = p.factors;
    c.bond.normal_stiffness_n_per_m3 = a;
    c.bond.shear_stiffness_n_per_m3 = b;
    c.bond.critical_normal_stress_pa = cc;
    c.bond.critical_shear_stress_pa = d;
    c.bond.bond_radius_mm = e;
    c.pellet.seed = seed;
    c.threads = 0;
    c
}

/// Plans the campaign into `dir` (points in table order, then seeds).
pub(super) fn plan(
    dir: &Path,
    points: &[EdemRun],
    opts: &ParityOptions,
) -> Result<Campaign, ParityError> {
    let specs: Vec<RunSpec> = points
        .iter()
        .flat_map(|p| {
            opts.seeds.iter().map(move |&s| RunSpec {
                id: run_id(p, s),
                factors: NAMES
                    .iter()
                    .zip(p.factors)
                    .map(|(n, v)| FactorValue {
                        name: (*n).to_string(),
                        coded: None,
                        actual: v,
                    })
                    .collect(),
                config: config(&opts.base, p, s),
            })
        })
        .collect();
    let settings = Settings {
        study: "edem-parity",
        base: &opts.base,
        tables: &opts.tables,
        seeds: &opts.seeds,
    };
    Ok(campaign::plan_with(
        dir,
        "edem-parity",
        &settings,
        &specs,
        opts.force,
    )?)
}
