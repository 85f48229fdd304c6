//! The command-line interface: one file per subcommand.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod campaign;
mod convergence;
mod design;
mod diagnose;
mod edem_calibrate;
mod edem_parity;
mod fit;
mod predict;
mod regenerate;
mod simulate;
mod synth;

/// fertibond: moisture-aware bonded-DEM models of columnar organic-fertilizer pellets.
#[derive(Debug, Parser)]
#[command(name = "fertibond", version, about, propagate_version = true)]
pub struct Opts {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Write a design (Plackett-Burman, Box-Behnken, central composite, steepest ascent) as CSV.
    Design(design::DesignArgs),
    /// Fit a response surface to a run table and print a Design-Expert-style ANOVA.
    Fit(fit::FitArgs),
    /// Run one bonded-DEM uniaxial compression simulation.
    Simulate(simulate::SimulateArgs),
    /// Print DEM engine speed figures (particle-steps/s, bond-steps/s).
    Bench(bench::BenchArgs),
    /// Evaluate the predictor chain (moisture to load, parameters, spreader limit).
    Predict(predict::PredictArgs),
    /// Write a coefficient blob and a generated Rust module for the predictor.
    Export(predict::ExportArgs),
    /// Make "measured" data with a hidden effect (or build the sensitivity cache).
    Synth(Box<synth::SynthArgs>),
    /// Find where measurement and model disagree and name the missing effect.
    Diagnose(Box<diagnose::DiagnoseArgs>),
    /// Regenerate the paper's models from our own simulations, end to end.
    Regenerate(regenerate::RegenerateArgs),
    /// Plan, run, collect or script campaigns of simulations.
    Campaign(campaign::CampaignArgs),
    /// Paired, multi-packing time-step and plate-speed convergence study.
    Convergence(convergence::ConvergenceArgs),
    /// Run our engine at every EDEM run of the paper (Tables 4, 6, 7) and compare.
    EdemParity(edem_parity::EdemParityArgs),
    /// Calibrate the pellet construction to the paper's EDEM runs (fit tables, hold-out tables).
    EdemCalibrate(edem_calibrate::EdemCalibrateArgs),
}

/// Runs the parsed command line.
pub fn run(opts: Opts) -> anyhow::Result<ExitCode> {
    match opts.command {
        Command::Design(a) => design::run(a),
        Command::Fit(a) => fit::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Predict(a) => predict::run(a),
        Command::Export(a) => predict::export(a),
        Command::Synth(a) => synth::run(*a),
        Command::Diagnose(a) => diagnose::run(*a),
        Command::Regenerate(a) => regenerate::run(a),
        Command::Campaign(a) => campaign::run(a),
        Command::Convergence(a) => convergence::run(a),
        Command::EdemParity(a) => edem_parity::run(a),
        Command::EdemCalibrate(a) => edem_calibrate::run(a),
    }
}

/// A relative data path that does not exist here (e.g. a default such as
/// `data/discrepancy/model` when run outside the checkout) is looked up in
/// the checkout this binary was built from; anything else is kept as given.
fn shipped_fallback(dir: &std::path::Path) -> std::path::PathBuf {
    if dir.is_relative() && !dir.exists() {
        let shipped = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join(dir);
        if shipped.exists() {
            return shipped;
        }
    }
    dir.to_path_buf()
}

/// Refuses an output path (`flag` = `output`) that is one of the command's
/// input files (`inputs`: flag and path), so that a typo cannot replace
/// the data with the results. Paths are compared after resolving links and
/// `..` (an output that does not exist yet cannot be an input).
fn refuse_overwrite(
    flag: &str,
    output: &std::path::Path,
    inputs: &[(&str, &std::path::Path)],
) -> anyhow::Result<()> {
    let Ok(out) = output.canonicalize() else {
        return Ok(());
    };
    for (in_flag, input) in inputs {
        if input.canonicalize().is_ok_and(|i| i == out) {
            anyhow::bail!(
                "{flag} {} is the file given as {in_flag}: writing there would replace it; choose another path",
                output.display()
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        super::Opts::command().debug_assert();
    }
}
