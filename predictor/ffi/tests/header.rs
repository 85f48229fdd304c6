//! The header drift check: regenerates `include/fertibond_predictor.h`
//! from the crate's source with cbindgen (settings in `cbindgen.toml`) and
//! fails when it differs from the committed file, so a changed signature,
//! type or constant cannot ship with a stale header.
//! `FERTIBOND_BLESS=1` writes the fresh header instead (then commit it).

use std::path::PathBuf;

#[test]
fn committed_header_matches_the_source() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(root.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut fresh = Vec::new();
    cbindgen::Builder::new()
        .with_crate(&root)
        .with_config(config)
        .generate()
        .expect("cbindgen parses the crate")
        .write(&mut fresh);
    let fresh = String::from_utf8(fresh).expect("UTF-8 header");
    let path = root.join("include/fertibond_predictor.h");
    if std::env::var_os("FERTIBOND_BLESS").is_some() {
        std::fs::write(&path, &fresh).expect("write the header");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    if committed != fresh {
        let first = committed
            .lines()
            .zip(fresh.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| committed.lines().count().min(fresh.lines().count()));
        panic!(
            "{} is out of date with predictor/ffi/src (first difference at line {}:\n  committed: {:?}\n  generated: {:?}).\nRegenerate: FERTIBOND_BLESS=1 cargo test -p fertibond-predictor-ffi --test header, and commit it.",
            path.display(),
            first + 1,
            committed.lines().nth(first).unwrap_or("<end of file>"),
            fresh.lines().nth(first).unwrap_or("<end of file>"),
        );
    }
}
