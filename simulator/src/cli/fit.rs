//! `fertibond fit`.
use std::process::ExitCode;

/// Arguments of `fertibond fit`.
#[derive(Debug, clap::Args)]
pub struct FitArgs {}

pub fn run(_a: FitArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`fertibond fit` is not built yet")
}
