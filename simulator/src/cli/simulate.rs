//! `fertibond simulate` and `fertibond bench`.
use std::process::ExitCode;

/// Arguments of `fertibond simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {}

/// Arguments of `fertibond bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {}

pub fn run(_a: SimulateArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`fertibond simulate` is not built yet")
}

pub fn bench(_a: BenchArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`fertibond bench` is not built yet")
}
