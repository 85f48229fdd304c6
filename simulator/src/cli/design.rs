//! `fertibond design`.
use std::process::ExitCode;

/// Arguments of `fertibond design`.
#[derive(Debug, clap::Args)]
pub struct DesignArgs {}

pub fn run(_a: DesignArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`fertibond design` is not built yet")
}
