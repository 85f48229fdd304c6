//! fertibond's validation suite. The tests live in `tests/tests/`; this
//! library holds the small helpers they share: where the data directory is,
//! named tolerances, the small test pellet and the paper's Y2 fit.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::path::PathBuf;

/// The repository's `data/` directory.
pub fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("data")
}

/// The paper's tables as shipped in `../shared/paper-tables/` (beside the
/// checkout), if present; the copies under `data/` are what tests rely on.
pub fn data_file(rel: &str) -> PathBuf {
    data_dir().join(rel)
}

/// A small pellet (4 mm, packing fraction 0.45) that breaks bonds within
/// its 1.5 mm of travel.
pub fn small_pellet() -> fertibond::dem::CompressionConfig {
    let mut c = fertibond::dem::CompressionConfig::default();
    c.pellet.diameter_mm = 4.0;
    c.pellet.length_mm = 4.0;
    c.pellet.packing_fraction = 0.45;
    c.loading.max_travel_mm = 1.5;
    c
}

/// The full quadratic of Y2 fitted to the paper's Box-Behnken runs
/// (Table 7).
pub fn paper_bbd_y2() -> fertibond::fit::FittedModel {
    use fertibond::fit::{fit_csv_full, FitSettings, ModelKind};
    fit_csv_full(
        &data_file("paper-simulation/table7_bbd_runs.csv"),
        "Y2",
        &["A", "B", "D", "E"],
        &FitSettings::new(ModelKind::Quadratic),
    )
    .unwrap()
}
