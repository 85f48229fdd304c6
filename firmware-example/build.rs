//! Puts `memory.x` where cortex-m-rt's `link.x` finds it, and writes the
//! coefficient blobs that stand in for a flash sector (`$OUT_DIR/*.blob`):
//!
//! - `paper.blob`: the built-in paper set, encoded by the predictor's own
//!   `to_blob`, so the firmware's "flash" can never drift from the crate;
//! - `field.blob`: the same set as a field calibration would ship it, with a
//!   10 % denser pellet (a valid update that changes the disc limit);
//! - `invalid.blob`: a well-formed blob (right magic, length and CRC) whose
//!   moisture range is impossible (min > max): only validation can catch it;
//! - `paper-format1.blob`: the paper set in blob format 1 (no prediction
//!   intervals), which the predictor still reads.
use std::{
    env, fs,
    path::{Path, PathBuf},
};

use fertibond_predictor::{builtin, CoefficientSet, MAX_BLOB_LEN};

fn write_blob(out: &Path, name: &str, set: &CoefficientSet) {
    let mut buf = vec![0u8; MAX_BLOB_LEN];
    let n = set
        .to_blob(&mut buf)
        .unwrap_or_else(|e| panic!("encoding {name}: {e}"));
    fs::write(out.join(name), &buf[..n]).unwrap_or_else(|e| panic!("writing {name}: {e}"));
}

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::write(out.join("memory.x"), include_bytes!("memory.x"))
        .expect("write memory.x into OUT_DIR");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");

    let paper = builtin::paper();
    write_blob(&out, "paper.blob", &paper);
    let mut field = paper.clone();
    field.pellet.density_kg_per_m3 *= 1.1;
    write_blob(&out, "field.blob", &field);
    let mut format1 = paper.clone();
    format1.format_version = 1;
    format1.uncertainty = fertibond_predictor::PredictionUncertainty::none();
    write_blob(&out, "paper-format1.blob", &format1);
    let mut invalid = paper;
    invalid.moisture_range_pct.min = invalid.moisture_range_pct.max + 1.0;
    write_blob(&out, "invalid.blob", &invalid);
}
