//! `fertibond predict` and `fertibond export`.
use std::process::ExitCode;

/// Arguments of `fertibond predict`.
#[derive(Debug, clap::Args)]
pub struct PredictArgs {}

/// Arguments of `fertibond export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {}

pub fn run(_a: PredictArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`fertibond predict` is not built yet")
}

pub fn export(_a: ExportArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`fertibond export` is not built yet")
}
