//! `fertibond design`: write a run table (Plackett-Burman, Box-Behnken,
//! central composite) or a steepest-ascent path as CSV.
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use fertibond::doe::{self, steepest, CcdAlpha, Design, DesignFactor};
use fertibond_predictor::FactorCoding;

/// Arguments of `fertibond design`.
#[derive(Debug, clap::Args)]
pub struct DesignArgs {
    #[command(subcommand)]
    kind: DesignKind,
}

/// Options shared by the run-table designs.
#[derive(Debug, clap::Args)]
struct Common {
    /// A factor: `COLUMN=LOW,HIGH` (e.g. `A_N_per_m3=2.24e10,3.36e10`; the
    /// factor's name is the column up to its first `_`), or a bare name for a
    /// coded-only factor. Repeat per factor, in order.
    #[arg(long = "factor", required = true)]
    factors: Vec<String>,
    /// Randomise the run order with this seed (recorded in the CSV);
    /// without it the runs are in standard order.
    #[arg(long)]
    seed: Option<u64>,
    /// Write here instead of standard output.
    #[arg(long, short)]
    output: Option<PathBuf>,
}

#[derive(Debug, clap::Subcommand)]
enum DesignKind {
    /// Plackett-Burman screening design; unused columns are dummies.
    Pb {
        /// Runs: 8, 12, 16, 20 or 24.
        #[arg(long, default_value_t = 12)]
        runs: usize,
        #[command(flatten)]
        common: Common,
    },
    /// Box-Behnken design (3 to 7 factors).
    Bbd {
        /// Centre points.
        #[arg(long, default_value_t = 5)]
        center_points: usize,
        #[command(flatten)]
        common: Common,
    },
    /// Central-composite design (2 to 7 factors).
    Ccd {
        /// `face` (α = 1), `rotatable` (α = (2^k)^(1/4)) or a number.
        #[arg(long, default_value = "rotatable")]
        alpha: String,
        /// Centre points.
        #[arg(long, default_value_t = 5)]
        center_points: usize,
        #[command(flatten)]
        common: Common,
    },
    /// A steepest-ascent path: textbook (from a first-order fit report) or
    /// with a chosen step per factor (the paper's Table 6 style).
    Steepest {
        /// A `fertibond fit --json` report of a first-order fit: the path
        /// follows its coded linear coefficients (textbook path).
        #[arg(long, conflicts_with_all = ["start", "step"])]
        from_fit: Option<PathBuf>,
        /// Textbook path: the base factor's name (default: largest |coefficient|).
        #[arg(long, requires = "from_fit")]
        base: Option<String>,
        /// Textbook path: the base factor's step in coded units.
        #[arg(long, default_value_t = 1.0)]
        base_step: f64,
        /// Textbook path: follow the path of steepest descent instead.
        #[arg(long)]
        descent: bool,
        /// Chosen steps: the start, actual units, one per `--factor`, comma separated.
        #[arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            requires = "step"
        )]
        start: Option<Vec<f64>>,
        /// Chosen steps: the step, actual units, one per `--factor`, comma separated.
        #[arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            requires = "start"
        )]
        step: Option<Vec<f64>>,
        /// Chosen steps: the factors and their coding (`COLUMN=LOW,HIGH`).
        #[arg(long = "factor")]
        factors: Vec<String>,
        /// Steps after the start.
        #[arg(long, default_value_t = 5)]
        steps: usize,
        /// Write here instead of standard output.
        #[arg(long, short)]
        output: Option<PathBuf>,
    },
}

fn parse_factors(specs: &[String]) -> anyhow::Result<Vec<DesignFactor>> {
    specs
        .iter()
        .map(|s| {
            if s.contains('=') {
                DesignFactor::parse(s)
            } else {
                DesignFactor::new(s.trim(), s.trim(), -1.0, 1.0)
            }
            .with_context(|| format!("--factor {s:?}"))
        })
        .collect()
}

fn sink(output: &Option<PathBuf>) -> anyhow::Result<Box<dyn Write>> {
    Ok(match output {
        Some(p) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?,
        )),
        None => Box::new(std::io::stdout().lock()),
    })
}

fn write_design(d: Design, common: &Common, factors: &[DesignFactor]) -> anyhow::Result<ExitCode> {
    let d = match common.seed {
        Some(s) => d.randomized(s),
        None => d,
    };
    d.csv_header(factors)
        .with_context(|| format!("--factor {}", quoted_list(&common.factors)))?;
    let mut w = sink(&common.output)?;
    d.write_csv(&mut w, factors)?;
    w.flush()?;
    Ok(ExitCode::SUCCESS)
}

/// The factor specs as given, each quoted (`"A=1,2", "B"`).
fn quoted_list(specs: &[String]) -> String {
    specs
        .iter()
        .map(|s| format!("{s:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The CSV header of a path, checked for repeated columns.
fn path_header(factors: &[DesignFactor]) -> Result<Vec<String>, doe::DesignError> {
    let mut head = vec!["step".to_string()];
    head.extend(factors.iter().map(|f| format!("coded_{}", f.name)));
    head.extend(factors.iter().map(|f| f.column.clone()));
    doe::check_unique_columns(&head)?;
    Ok(head)
}

fn write_path(
    p: &steepest::Path,
    head: &[String],
    output: &Option<PathBuf>,
) -> anyhow::Result<ExitCode> {
    let mut w = sink(output)?;
    writeln!(w, "{}", head.join(","))?;
    for (k, (c, a)) in p.coded.iter().zip(&p.actual).enumerate() {
        let mut row = vec![k.to_string()];
        row.extend(c.iter().map(|v| {
            if v.abs() >= 1e15 {
                format!("{v:e}")
            } else {
                format!("{v:.6}")
            }
        }));
        row.extend(a.iter().map(|v| doe::format_value(doe::tidy(*v))));
        writeln!(w, "{}", row.join(","))?;
    }
    w.flush()?;
    Ok(ExitCode::SUCCESS)
}

/// Reads the factors and coded linear coefficients of a fit report.
fn read_fit_report(path: &std::path::Path) -> anyhow::Result<(Vec<DesignFactor>, Vec<f64>)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    let factors = v["factors"]
        .as_array()
        .with_context(|| format!("{}: no `factors` list", path.display()))?;
    let mut out = Vec::new();
    let mut coefs = Vec::new();
    for f in factors {
        let name = f["name"]
            .as_str()
            .with_context(|| format!("{}: factor without name", path.display()))?;
        let column = f["column"].as_str().unwrap_or(name);
        let c = f["center"]
            .as_f64()
            .with_context(|| format!("{}: factor `{name}` without center", path.display()))?;
        let h = f["half_range"]
            .as_f64()
            .with_context(|| format!("{}: factor `{name}` without half_range", path.display()))?;
        out.push(DesignFactor::new(name, column, c - h, c + h)?);
        coefs.push(
            v["coefficients_coded"][name].as_f64().with_context(|| {
                format!("{}: no coded coefficient for `{name}`", path.display())
            })?,
        );
    }
    Ok((out, coefs))
}

/// Runs `fertibond design`.
pub fn run(a: DesignArgs) -> anyhow::Result<ExitCode> {
    match a.kind {
        DesignKind::Pb { runs, common } => {
            let f = parse_factors(&common.factors)?;
            write_design(doe::plackett_burman(runs, f.len())?, &common, &f)
        }
        DesignKind::Bbd {
            center_points,
            common,
        } => {
            let f = parse_factors(&common.factors)?;
            write_design(doe::box_behnken(f.len(), center_points)?, &common, &f)
        }
        DesignKind::Ccd {
            alpha,
            center_points,
            common,
        } => {
            let f = parse_factors(&common.factors)?;
            let al = match alpha.as_str() {
                "face" | "face-centred" | "face-centered" => CcdAlpha::FaceCentred,
                "rotatable" => CcdAlpha::Rotatable,
                s => CcdAlpha::Custom(s.parse().with_context(|| {
                    format!("--alpha `{s}`: expected face, rotatable or a number")
                })?),
            };
            let (d, _) = doe::central_composite(f.len(), al, center_points)
                .with_context(|| format!("--alpha {alpha}"))?;
            if let Err(e @ doe::DesignError::NotFinite { .. }) = d.csv_header(&f) {
                return Err(anyhow::Error::from(e)
                    .context(format!("--alpha {alpha}: the axial points are too far out")));
            }
            write_design(d, &common, &f)
        }
        DesignKind::Steepest {
            from_fit,
            base,
            base_step,
            descent,
            start,
            step,
            factors,
            steps,
            output,
        } => {
            if let Some(path) = from_fit {
                let (f, coefs) = read_fit_report(&path)?;
                let base_idx = match base {
                    Some(b) => Some(f.iter().position(|x| x.name == b).with_context(|| {
                        format!("--base `{b}` is not a factor of {}", path.display())
                    })?),
                    None => None,
                };
                let head = path_header(&f).with_context(|| format!("{}", path.display()))?;
                let codings: Vec<FactorCoding> = f.iter().map(|x| x.coding).collect();
                let p = steepest::textbook(
                    &coefs, &codings, base_idx, base_step, None, steps, !descent,
                )
                .with_context(|| format!("--base-step {base_step} --steps {steps}"))?;
                write_path(&p, &head, &output)
            } else {
                let (Some(start), Some(step)) = (start, step) else {
                    anyhow::bail!(
                        "give either --from-fit REPORT.json, or --start, --step and --factor"
                    );
                };
                let f = parse_factors(&factors)?;
                let head = path_header(&f)
                    .with_context(|| format!("--factor {}", quoted_list(&factors)))?;
                let codings: Vec<FactorCoding> = f.iter().map(|x| x.coding).collect();
                let list = |v: &[f64]| {
                    v.iter()
                        .map(|x| doe::format_value(*x))
                        .collect::<Vec<_>>()
                        .join(",")
                };
                let p =
                    steepest::chosen_steps(&start, &step, &codings, steps).with_context(|| {
                        format!(
                            "--start {} --step {} --steps {steps}",
                            list(&start),
                            list(&step)
                        )
                    })?;
                write_path(&p, &head, &output)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    fn run(args: &[&str]) -> anyhow::Result<std::process::ExitCode> {
        let mut v = vec!["fertibond", "design"];
        v.extend_from_slice(args);
        crate::cli::run(crate::cli::Opts::try_parse_from(v)?)
    }

    #[test]
    fn designs_are_written_and_fit_back() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("bbd.csv");
        run(&[
            "bbd",
            "--center-points",
            "5",
            "--factor",
            "A_N_per_m3=2.8e10,3.92e10",
            "--factor",
            "B_N_per_m3=1.76e10,2.72e10",
            "--factor",
            "D_Pa=3.0e6,4.2e6",
            "--factor",
            "E_mm=0.27,0.33",
            "--seed",
            "42",
            "-o",
            out.to_str().unwrap(),
        ])
        .unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.starts_with("run,std_order,seed,coded_A"));
        assert!(text.lines().nth(1).unwrap().split(',').nth(2) == Some("42"));
        assert_eq!(text.lines().count(), 30);
        // The run table reads back (factor columns found by prefix), and
        // auto-coding its actual values gives back its coded column.
        let d = fertibond::fit::RunData::read_csv(&out, "coded_A", &["A", "B", "D", "E"]).unwrap();
        let settings = fertibond::fit::FitSettings::new(fertibond::fit::ModelKind::Linear);
        let codings = settings.codings(&d).unwrap();
        for (row, coded_a) in d.x.iter().zip(&d.y) {
            assert!((codings[0].coding.code(row[0]) - coded_a).abs() < 1e-9);
        }
        let pb = dir.path().join("pb.csv");
        run(&[
            "pb",
            "--runs",
            "12",
            "--factor",
            "A",
            "--factor",
            "B",
            "-o",
            pb.to_str().unwrap(),
        ])
        .unwrap();
        assert!(std::fs::read_to_string(&pb)
            .unwrap()
            .contains("coded_dummy9"));
        for alpha in ["face", "rotatable", "1.5"] {
            run(&[
                "ccd",
                "--alpha",
                alpha,
                "--factor",
                "x1",
                "--factor",
                "x2",
                "-o",
                dir.path().join("c.csv").to_str().unwrap(),
            ])
            .unwrap();
        }
        run(&[
            "steepest",
            "--start",
            "2.24e10,3.2e10",
            "--step",
            "5.6e9,-4.8e9",
            "--factor",
            "A_N_per_m3=2.24e10,3.36e10",
            "--factor",
            "B_N_per_m3=1.28e10,3.2e10",
            "--steps",
            "5",
            "-o",
            dir.path().join("s.csv").to_str().unwrap(),
        ])
        .unwrap();
        let s = std::fs::read_to_string(dir.path().join("s.csv")).unwrap();
        assert!(s.contains("50400000000,8000000000"), "{s}");
    }

    /// The error chain of a refused `design` run, as one string.
    fn refused(args: &[&str]) -> String {
        format!("{:#}", run(args).unwrap_err())
    }

    #[test]
    fn factor_names_that_break_the_csv_are_refused() {
        for (spec, why) in [
            ("A,B=1,2", "`,`"),
            ("A\nB=1,2", "control character"),
            ("A\"q=1,2", "`\"`"),
            ("=1,2", "empty"),
            ("_x=1,2", "empty"),
            ("A\tB", "control character"),
        ] {
            let e = refused(&["pb", "--factor", spec, "--factor", "B"]);
            assert!(e.contains("--factor") && e.contains(why), "{spec:?}: {e}");
            assert!(e.contains(&format!("{spec:?}")), "{spec:?}: {e}");
        }
        let e = refused(&["pb", "--factor", ""]);
        assert!(e.contains("empty"), "{e}");
        // Two factors with one name, or a factor named like a fixed column.
        let e = refused(&[
            "bbd", "--factor", "A_x=1,2", "--factor", "A_y=1,2", "--factor", "C",
        ]);
        assert!(e.contains("--factor") && e.contains("\"coded_A\""), "{e}");
        let e = refused(&["pb", "--factor", "run"]);
        assert!(e.contains("\"run\""), "{e}");
        let e = refused(&["pb", "--factor", "dummy3", "--factor", "B"]);
        assert!(e.contains("coded_dummy3"), "{e}");
        let e = refused(&[
            "steepest", "--start", "1,1", "--step", "1,1", "--factor", "A_x=1,2", "--factor",
            "A_y=1,2",
        ]);
        assert!(e.contains("--factor") && e.contains("coded_A"), "{e}");
        // Nothing was written for a refused design.
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("d.csv");
        assert!(run(&["pb", "--factor", "A,B=1,2", "-o", out.to_str().unwrap()]).is_err());
        assert!(!out.exists());
    }

    /// Every line of `path` has the header's number of fields.
    fn assert_rectangular(path: &std::path::Path) -> String {
        let text = std::fs::read_to_string(path).unwrap();
        let n = text.lines().next().unwrap().split(',').count();
        for l in text.lines() {
            assert_eq!(l.split(',').count(), n, "{l}\n{text}");
        }
        text
    }

    #[test]
    fn huge_axial_distances_and_steps_are_refused_or_written_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("c.csv");
        let o = out.to_str().unwrap();
        let e = refused(&[
            "ccd", "--factor", "A=0,10", "--factor", "B=1,2", "--alpha", "1e308",
        ]);
        assert!(e.contains("--alpha 1e308") && e.contains("inf"), "{e}");
        // A huge finite alpha: the coded column is not saturated to i64.
        run(&[
            "ccd", "--factor", "A=1,2", "--factor", "B=1,2", "--alpha", "1e308", "-o", o,
        ])
        .unwrap();
        let text = assert_rectangular(&out);
        assert!(!text.contains("9223372036854775"), "{text}");
        assert!(text.contains(",-1e308,0,"), "{text}");
        let e = refused(&[
            "steepest", "--factor", "A_x=1,2", "--factor", "B_y=1,2", "--start", "1,1", "--step",
            "1e308,1", "--steps", "3",
        ]);
        assert!(
            e.contains("--step 1e308,1") && e.contains("factor #1"),
            "{e}"
        );
        let e = refused(&[
            "steepest", "--factor", "A_x=1,2", "--factor", "B_y=1,2", "--start", "1,1", "--step",
            "0,0",
        ]);
        assert!(
            e.contains("--step 0,0") && e.contains("every step is 0"),
            "{e}"
        );
        // A large finite step: the start row is exactly the start.
        run(&[
            "steepest", "--factor", "A_x=1,2", "--factor", "B_y=1,2", "--start", "1,1", "--step",
            "1e300,1", "--steps", "2", "-o", o,
        ])
        .unwrap();
        let text = assert_rectangular(&out);
        assert_eq!(
            text.lines().nth(1),
            Some("0,-1.000000,-1.000000,1,1"),
            "{text}"
        );
        assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
    }

    #[test]
    fn bad_designs_are_errors() {
        assert!(run(&["pb", "--runs", "10", "--factor", "A"]).is_err());
        assert!(run(&["bbd", "--factor", "A", "--factor", "B"]).is_err());
        assert!(run(&["ccd", "--alpha", "wide", "--factor", "A", "--factor", "B"]).is_err());
        assert!(run(&["pb", "--factor", "A_mm=3,1"]).is_err());
        assert!(run(&["steepest", "--steps", "3"]).is_err());
        assert!(run(&[
            "bbd",
            "--center-points",
            "99999999999",
            "--factor",
            "A",
            "--factor",
            "B",
            "--factor",
            "C"
        ])
        .is_err());
        assert!(run(&[
            "steepest",
            "--start",
            "0",
            "--step",
            "1",
            "--factor",
            "A",
            "--steps",
            "999999999999"
        ])
        .is_err());
    }
}
