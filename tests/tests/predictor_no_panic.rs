//! Link-time proof that the predictor's firmware surface cannot panic, and
//! its size on the Cortex-M4F.
//!
//! Builds `predictor/no-panic` (a staticlib exporting compile, predict,
//! predict_saturating and from_blob, LTO, `panic = "abort"`) for
//! thumbv7em-none-eabihf and lists the symbols of its object: after LTO only
//! code reachable from the exports remains, so any possible panic shows up as
//! a `core::panicking` symbol. Prints SKIPPED (and passes) where the target or
//! `arm-none-eabi-nm` is missing, like scripts/test.sh does for cross builds.
//! Deliberately verified to fire: exporting `fn f(b: &[u8]) -> u8 { b[5] }`
//! makes it find `core::panicking::panic_bounds_check`.

use std::path::PathBuf;
use std::process::Command;

fn tool_ok(cmd: &str, arg: &str) -> bool {
    Command::new(cmd)
        .arg(arg)
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

#[test]
fn firmware_surface_links_without_panics() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let installed = Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).contains("thumbv7em-none-eabihf"))
        .unwrap_or(false);
    if !installed || !tool_ok("arm-none-eabi-nm", "--version") {
        println!(
            "############ SKIPPED: thumbv7em-none-eabihf or arm-none-eabi-nm missing ############"
        );
        return;
    }
    let target_dir = root.join("target").join("no-panic");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(root.join("predictor/no-panic"))
        .env("CARGO_TARGET_DIR", &target_dir)
        .env_remove("RUSTFLAGS")
        .args([
            "build",
            "--release",
            "--locked",
            "--target",
            "thumbv7em-none-eabihf",
        ])
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "build failed (after a dependency change of the predictor, refresh the lock: `cd predictor/no-panic && cargo update -w`):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lib = target_dir.join("thumbv7em-none-eabihf/release/libfertibond_predictor_no_panic.a");
    let nm = Command::new("arm-none-eabi-nm")
        .args(["-C", "-S", "--size-sort"])
        .arg(&lib)
        .output()
        .expect("nm runs");
    let text = String::from_utf8_lossy(&nm.stdout);
    // Only the LTO'd crate object (compiler_builtins members are separate).
    let mut ours = Vec::new();
    let mut in_ours = false;
    for line in text.lines() {
        if let Some(member) = line.strip_suffix(':') {
            in_ours = member.starts_with("fertibond_predictor_no_panic");
            continue;
        }
        if in_ours {
            ours.push(line.to_string());
        }
    }
    assert!(
        !ours.is_empty(),
        "no symbols found for the crate object in {}",
        lib.display()
    );
    let panics: Vec<&String> = ours
        .iter()
        .filter(|l| l.contains("core::panicking"))
        .collect();
    assert!(panics.is_empty(), "panic paths are linked:\n{panics:#?}");
    let code: u64 = ours
        .iter()
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (f.len() >= 4 && matches!(f[2], "t" | "T"))
                .then(|| u64::from_str_radix(f[1], 16).ok())?
        })
        .sum();
    println!("predictor firmware surface: {code} bytes of code (profile of predictor/no-panic/Cargo.toml), no core::panicking symbol");
}
