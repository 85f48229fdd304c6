//! The host reference for `scripts/firmware.sh`: runs the same demo as the
//! firmware, on the host's build of `fertibond-predictor`, and prints the
//! same `PRED`/`CTRL`/`BLOB` lines. Exits non-zero if a demo check fails.
//!
//! ```text
//! cargo run --release --example host_reference --target "$(rustc -vV | sed -n 's/^host: //p')"
//! ```

use std::process::ExitCode;

use spreader_firmware::demo;

fn main() -> ExitCode {
    let mut out = String::new();
    let result = demo::run(
        &mut out,
        &demo::BLOBS,
        &mut fertibond_predictor::builtin::paper(),
    );
    print!("{out}");
    match result {
        Ok(()) => {
            println!("HOST OK");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("host reference: {e}");
            ExitCode::FAILURE
        }
    }
}
