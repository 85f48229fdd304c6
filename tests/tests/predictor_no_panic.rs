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
//!
//! The same check runs on the C ABI (`predictor/ffi`, built as the
//! staticlib a C firmware links, with the `firmware` profile: fat LTO,
//! `panic = "abort"`).

use std::path::PathBuf;
use std::process::Command;

fn tool_ok(cmd: &str, arg: &str) -> bool {
    Command::new(cmd)
        .arg(arg)
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

fn cross_tools_present() -> bool {
    let installed = Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).contains("thumbv7em-none-eabihf"))
        .unwrap_or(false);
    if !installed || !tool_ok("arm-none-eabi-nm", "--version") {
        println!(
            "############ SKIPPED: thumbv7em-none-eabihf or arm-none-eabi-nm missing ############"
        );
        return false;
    }
    true
}

/// The symbols of the LTO'd crate object `member` in the archive `lib`
/// (compiler_builtins members are separate).
fn crate_symbols(lib: &std::path::Path, member: &str) -> Vec<String> {
    let nm = Command::new("arm-none-eabi-nm")
        .args(["-C", "-S", "--size-sort"])
        .arg(lib)
        .output()
        .expect("nm runs");
    let text = String::from_utf8_lossy(&nm.stdout);
    let mut ours = Vec::new();
    let mut in_ours = false;
    for line in text.lines() {
        if let Some(m) = line.strip_suffix(':') {
            in_ours = m.starts_with(member);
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
    ours
}

#[test]
fn the_c_abi_links_without_panics() {
    if !cross_tools_present() {
        return;
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let target_dir = root.join("target").join("no-panic-ffi");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(&root)
        .env("CARGO_TARGET_DIR", &target_dir)
        .env_remove("RUSTFLAGS")
        .args([
            "rustc",
            "--locked",
            "-p",
            "fertibond-predictor-ffi",
            "--target",
            "thumbv7em-none-eabihf",
            "--profile",
            "firmware",
            "--crate-type",
            "staticlib",
        ])
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "build failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lib = target_dir.join("thumbv7em-none-eabihf/firmware/libfertibond_predictor_ffi.a");
    let ours = crate_symbols(&lib, "fertibond_predictor_ffi");
    let panics: Vec<&String> = ours
        .iter()
        .filter(|l| l.contains("core::panicking"))
        .collect();
    assert!(panics.is_empty(), "panic paths are linked:\n{panics:#?}");
    for export in [
        "fb_init",
        "fb_load_builtin",
        "fb_load_blob",
        "fb_predict",
        "fb_predict_bounds",
        "fb_status_message",
    ] {
        assert!(
            ours.iter().any(|l| l.ends_with(&format!(" T {export}"))),
            "{export} is not exported"
        );
    }
    println!("C ABI staticlib: no core::panicking symbol");
}

#[test]
fn firmware_surface_links_without_panics() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    if !cross_tools_present() {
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
    let ours = crate_symbols(&lib, "fertibond_predictor_no_panic");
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
