//! `fertibond`: the command-line front end.
#![forbid(unsafe_code)]

mod cli;

use std::process::ExitCode;

use clap::Parser;

/// Exit status of a process whose output pipe was closed (128 + SIGPIPE, as
/// a shell reports a process killed by SIGPIPE).
const BROKEN_PIPE_STATUS: i32 = 141;

/// `println!` panics when its reader has gone away (`fertibond ... | head`).
/// Rust ignores SIGPIPE, so that shows up as a panic with a backtrace;
/// this hook turns it into the quiet exit a Unix tool gives, and leaves
/// every other panic to the default hook.
fn quiet_on_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(BROKEN_PIPE_STATUS);
        }
        default(info);
    }));
}

fn main() -> ExitCode {
    quiet_on_broken_pipe();
    let opts = cli::Opts::parse();
    match cli::run(opts) {
        Ok(code) => code,
        Err(err) => {
            eprintln!(
                "error: {}",
                fertibond::error_chain::error_chain(err.as_ref())
            );
            ExitCode::FAILURE
        }
    }
}
