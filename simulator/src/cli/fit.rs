//! `fertibond fit`: fit a response surface to a CSV run table and print a
//! Design-Expert-style ANOVA; optionally reduce it, write the JSON report
//! (schema: `simulator/src/fit/SCHEMA.md`), the diagnostic plots, and solve
//! for a target response.
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use fertibond::fit::{
    self, anova_text, parse_term, plots, read_coding_file, removed_text, target_text, Coding,
    FitReport, FitSettings, FittedModel, ModelKind, Removed, RunData, TargetOptions,
};

/// The model family on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// Main effects.
    Linear,
    /// Main effects and two-factor interactions.
    Interactions,
    /// Full second order.
    Quadratic,
}

/// Arguments of `fertibond fit`.
#[derive(Debug, clap::Args)]
pub struct FitArgs {
    /// The run table (CSV with a header row).
    #[arg(long)]
    input: PathBuf,
    /// The response column (exact name or prefix before `_`, e.g. `Y2`).
    #[arg(long)]
    response: String,
    /// The factors, comma separated (exact column names or prefixes, e.g. `A,B,D,E`).
    #[arg(long, value_delimiter = ',', required = true)]
    factors: Vec<String>,
    /// The model.
    #[arg(long, value_enum, default_value = "quadratic")]
    model: ModelArg,
    /// An explicit term list instead of `--model`, comma separated
    /// (`A,B,A*B,A^2`; the intercept is always included).
    #[arg(long, value_delimiter = ',')]
    terms: Option<Vec<String>>,
    /// `auto` (each factor's min..max maps to -1..+1) or a JSON coding file
    /// (a list of {name, center, half_range}, or a previous fit report).
    #[arg(long, default_value = "auto")]
    coding: String,
    /// With a coding file: the largest |coded| value allowed (α for a CCD).
    #[arg(long, default_value_t = 1.0)]
    coded_limit: f64,
    /// Reduce the model by backward elimination with this alpha-out (e.g. 0.05).
    #[arg(long)]
    reduce: Option<f64>,
    /// During reduction, allow dropping a term that a remaining term contains.
    #[arg(long)]
    no_hierarchy: bool,
    /// Write the JSON report here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write the diagnostic SVG plots into this directory.
    #[arg(long)]
    plots: Option<PathBuf>,
    /// Solve for factor settings predicting this response value (closest to
    /// the design centre inside the box).
    #[arg(long, allow_negative_numbers = true)]
    target: Option<f64>,
}

/// The checked configuration.
struct Config {
    input: PathBuf,
    response: String,
    factors: Vec<String>,
    model: ModelKind,
    model_label: String,
    settings_coding: Coding,
    coded_limit: f64,
    reduce: Option<(f64, bool)>,
    json: Option<PathBuf>,
    plots: Option<PathBuf>,
    target: Option<f64>,
}

impl TryFrom<FitArgs> for Config {
    type Error = anyhow::Error;
    fn try_from(a: FitArgs) -> anyhow::Result<Self> {
        let factors: Vec<String> = a.factors.iter().map(|s| s.trim().to_string()).collect();
        let (model, model_label) = match &a.terms {
            Some(list) => {
                let terms = list
                    .iter()
                    .map(|t| parse_term(t, &factors))
                    .collect::<Result<Vec<_>, _>>()
                    .context("--terms")?;
                (ModelKind::Terms(terms), "custom".to_string())
            }
            None => match a.model {
                ModelArg::Linear => (ModelKind::Linear, "linear".into()),
                ModelArg::Interactions => (ModelKind::Interactions, "2FI".into()),
                ModelArg::Quadratic => (ModelKind::Quadratic, "quadratic".into()),
            },
        };
        let settings_coding = if a.coding == "auto" {
            Coding::Auto
        } else {
            Coding::Given(read_coding_file(std::path::Path::new(&a.coding)).context("--coding")?)
        };
        if let Some(p) = a.reduce {
            anyhow::ensure!(
                p > 0.0 && p < 1.0,
                "--reduce {p}: alpha out must lie in (0, 1)"
            );
        }
        Ok(Self {
            input: a.input,
            response: a.response,
            factors,
            model,
            model_label,
            settings_coding,
            coded_limit: a.coded_limit,
            reduce: a.reduce.map(|p| (p, !a.no_hierarchy)),
            json: a.json,
            plots: a.plots,
            target: a.target,
        })
    }
}

/// Runs `fertibond fit`.
pub fn run(a: FitArgs) -> anyhow::Result<ExitCode> {
    let cfg = Config::try_from(a)?;
    let factors: Vec<&str> = cfg.factors.iter().map(String::as_str).collect();
    if let Some(j) = &cfg.json {
        super::refuse_overwrite("--json", j, &[("--input", &cfg.input)])?;
    }
    let data = RunData::read_csv(&cfg.input, &cfg.response, &factors)?;
    let settings = FitSettings::new(cfg.model.clone())
        .with_coding(cfg.settings_coding.clone())?
        .with_coded_limit(cfg.coded_limit)?;
    let (model, removed): (FittedModel, Vec<Removed>) = match cfg.reduce {
        Some((alpha, hierarchy)) => fit::reduce(&settings, &data, alpha, hierarchy)?,
        None => (settings.fit(&data)?, Vec::new()),
    };
    let label = if removed.is_empty() {
        cfg.model_label.clone()
    } else {
        format!("reduced {}", cfg.model_label)
    };
    print!("{}", anova_text(&model, &label));
    if !removed.is_empty() {
        print!(
            "{}",
            removed_text(&removed, cfg.reduce.map_or(0.0, |r| r.0))
        );
    }
    if let Some(t) = cfg.target {
        let sol = fit::solve_target(&model, t, &TargetOptions::default())?;
        print!("{}", target_text(&model, t, &sol));
    }
    if let Some(p) = &cfg.json {
        let report = FitReport::new(&model, &removed);
        if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        std::fs::write(p, report.to_json()).with_context(|| format!("writing {}", p.display()))?;
        eprintln!("wrote {}", p.display());
    }
    if let Some(dir) = &cfg.plots {
        let stem = model.response.clone();
        let files = plots::write_all(&model, dir, &stem)
            .with_context(|| format!("writing plots into {}", dir.display()))?;
        for f in files {
            eprintln!("wrote {}", f.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    fn table7() -> String {
        format!(
            "{}/../data/paper-simulation/table7_bbd_runs.csv",
            env!("CARGO_MANIFEST_DIR")
        )
    }

    fn run(args: &[&str]) -> anyhow::Result<std::process::ExitCode> {
        let mut v = vec!["fertibond", "fit"];
        v.extend_from_slice(args);
        crate::cli::run(crate::cli::Opts::try_parse_from(v)?)
    }

    #[test]
    fn fit_writes_json_and_plots_and_reduces() {
        let dir = tempfile::tempdir().unwrap();
        let json = dir.path().join("out/fit.json");
        let plots = dir.path().join("plots");
        let t = table7();
        run(&[
            "--input",
            &t,
            "--response",
            "Y2",
            "--factors",
            "A,B,D,E",
            "--model",
            "quadratic",
            "--reduce",
            "0.05",
            "--json",
            json.to_str().unwrap(),
            "--plots",
            plots.to_str().unwrap(),
            "--target",
            "80.1",
        ])
        .unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert!(!v["removed"].as_array().unwrap().is_empty());
        let svgs = std::fs::read_dir(&plots)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "svg"))
            })
            .count();
        assert_eq!(svgs, 4);
        // The report works as a coding file for the next fit.
        run(&[
            "--input",
            &t,
            "--response",
            "Y1",
            "--factors",
            "A,B,D,E",
            "--coding",
            json.to_str().unwrap(),
        ])
        .unwrap();
        // An explicit term list.
        run(&[
            "--input",
            &t,
            "--response",
            "Y1",
            "--factors",
            "A,B,D,E",
            "--terms",
            "A,B,D,E,D^2",
        ])
        .unwrap();
    }

    #[test]
    fn bad_arguments_are_errors_not_panics() {
        let t = table7();
        assert!(run(&["--input", &t, "--response", "Y2", "--factors", "A,C"]).is_err());
        assert!(run(&[
            "--input",
            &t,
            "--response",
            "Y2",
            "--factors",
            "A,B",
            "--reduce",
            "2"
        ])
        .is_err());
        assert!(run(&[
            "--input",
            &t,
            "--response",
            "Y2",
            "--factors",
            "A,B",
            "--terms",
            "A*Q"
        ])
        .is_err());
        assert!(run(&[
            "--input",
            &t,
            "--response",
            "Y2",
            "--factors",
            "A,B",
            "--coding",
            "/nonexistent.json"
        ])
        .is_err());
        assert!(run(&[
            "--input",
            &t,
            "--response",
            "Y2",
            "--factors",
            "A,B",
            "--target",
            "1e6"
        ])
        .is_err());
    }
}
