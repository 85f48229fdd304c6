//! fertibond's validation suite. The tests live in `tests/tests/`; this
//! library holds the small helpers they share: where the data directory is,
//! and named tolerances.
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
