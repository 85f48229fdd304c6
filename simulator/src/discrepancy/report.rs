//! The diagnosis's outputs: the console summary, the report directory
//! (`--out DIR`: `report.md`, `residuals.svg`, `diagnosis.json` and the
//! augmented model `DIR/model/` with its regenerated predictor
//! coefficients) and the JSON summary.

use std::path::{Path, PathBuf};

use fertibond_predictor::{CodedQuadratic, CoefficientSet, Term, TermCoefficient};

use super::diagnose::{Diagnosis, Gap};
use super::model::Model;
use super::rerun::RerunReport;
use super::sensitivity::Response;
use super::DiscrepancyError;
use crate::measured::MeasuredSet;
use crate::plot::{Chart, RefLine, Series};

/// The after-residuals are drawn this far (moisture %) right of the
/// before-residuals, so that the two clouds do not hide each other.
const AFTER_OFFSET_PCT: f64 = 0.12;

/// The residual plot: relative max-load residual against moisture, before
/// and after, each sample and each moisture group's mean.
pub fn residual_svg(d: &Diagnosis) -> String {
    let before: Vec<(f64, f64)> = d
        .residual_points
        .iter()
        .map(|p| (p.0, 100.0 * p.1))
        .collect();
    let after: Vec<(f64, f64)> = d
        .residual_points
        .iter()
        .map(|p| (p.0 + AFTER_OFFSET_PCT, 100.0 * p.2))
        .collect();
    let mut c = Chart::new(
        &format!("Max-load residuals before / after ({})", d.effect),
        "moisture content (%)",
        "relative residual (measured/model - 1, %)",
    )
    .with(Series::markers("before (current model)", before).with_colour(0))
    .with(Series::markers("after (augmented model)", after).with_colour(1))
    .with(
        Series::line(
            "before: moisture-group mean",
            group_means(&d.residual_points, |p| p.1),
        )
        .with_colour(0),
    )
    .with(
        Series::line(
            "after: moisture-group mean",
            group_means(&d.residual_points, |p| p.2)
                .into_iter()
                .map(|(w, r)| (w + AFTER_OFFSET_PCT, r))
                .collect(),
        )
        .with_colour(1),
    )
    .with_ref(RefLine::Horizontal(0.0, "0".into()));
    if let Some(w) = d.disagreement.change_point_pct {
        if d.disagreement.structured {
            c = c.with_ref(RefLine::Vertical(w, format!("change point {w:.2} %")));
        }
    }
    c.render()
}

/// The mean residual (%) of each moisture group (moistures equal to 0.01 %,
/// as the diagnosis groups them) of the max-load residual points `pts`
/// (moisture, before, after), the residual picked by `pick`, in moisture
/// order.
fn group_means(pts: &[(f64, f64, f64)], pick: fn(&(f64, f64, f64)) -> f64) -> Vec<(f64, f64)> {
    let mut g: Vec<(i64, f64, usize)> = Vec::new();
    for p in pts {
        let key = crate::measured::moisture_key(p.0);
        match g.iter_mut().find(|(k, _, _)| *k == key) {
            Some(e) => {
                e.1 += pick(p);
                e.2 += 1;
            }
            None => g.push((key, pick(p), 1)),
        }
    }
    g.sort_by_key(|e| e.0);
    g.into_iter()
        .map(|(k, sum, n)| (k as f64 / 100.0, 100.0 * sum / n as f64))
        .collect()
}

fn gap_rows(g: &Gap) -> String {
    let mut s = format!(
        "| mean relative error, max load | {:.2} % |\n| RMSE, max load | {:.2} N |\n",
        100.0 * g.mean_relative_error,
        g.rmse_n
    );
    if let Some(f) = g.noise_floor {
        s.push_str(&format!(
            "| noise floor of the mean relative error, max load (a right model's expected score) | {:.2} % |\n",
            100.0 * f
        ));
    }
    for (r, v) in &g.per_region {
        s.push_str(&format!(
            "| mean relative error, `{r}` | {:.2} % |\n",
            100.0 * v
        ));
    }
    for (r, v) in &g.systematic_per_region {
        s.push_str(&format!(
            "| systematic (noise-corrected) relative error, `{r}` | {:.2} % |\n",
            100.0 * v
        ));
    }
    s
}

/// The markdown report.
pub fn markdown(d: &Diagnosis, data_origin: &str, model: &Model) -> String {
    let mut s = format!(
        "# Discrepancy diagnosis\n\nData: `{data_origin}`. Model: `{}` ({}).\n\n## Answer: `{}`\n\n{}\n\n",
        model.dir.display(),
        model.file.name,
        d.effect,
        d.reason
    );
    if !d.tied.is_empty() {
        s.push_str(&format!(
            "Tied candidates: {}. Separating measurement: {}.\n\n",
            d.tied.join(", "),
            d.separating_measurement.as_deref().unwrap_or("-")
        ));
    }
    s.push_str(
        "## Noise (log sd: pooled replicate scatter, or `--noise-cv` without replicates)\n\n",
    );
    for (r, v) in &d.noise {
        s.push_str(&format!(
            "- `{r}`: {}\n",
            v.map(|x| format!("{:.2} %", 100.0 * x))
                .unwrap_or_else(|| "unknown".into())
        ));
    }
    let g = &d.disagreement;
    s.push_str(&format!(
        "\n## Where they disagree\n\nStructured beyond noise: **{}** (family-wise level {}). Covariate: {}; region: {}; change point: {}; size at the wettest moisture: {:+.1} %.\n\n| covariate | response | region | statistic | p |\n| --- | --- | --- | --- | --- |\n",
        g.structured,
        super::diagnose::STRUCTURE_ALPHA,
        g.covariate,
        g.region,
        g.change_point_pct
            .map(|w| format!("above {w:.2} %"))
            .unwrap_or_else(|| "-".into()),
        100.0 * g.size
    ));
    if let Some(n) = &g.note {
        s.push_str(&format!("Note: {n}.\n\n"));
    }
    for t in &g.tests {
        s.push_str(&format!(
            "| {} | `{}` | {} | {:.3} | {:.3e} |\n",
            t.covariate, t.response, t.region, t.statistic, t.p_value
        ));
    }
    s.push_str(
        "\n## Nuisance baseline: offsets per response (fitted before any effect is scored)\n\n| response | offset | log s.e. |\n| --- | --- | --- |\n",
    );
    for o in &d.offsets {
        s.push_str(&format!(
            "| `{}` | {:+.2} % | {:.4} |\n",
            o.response,
            100.0 * o.estimate,
            o.log_se
        ));
    }
    s.push_str(&format!(
        "\n## Candidates (evidence against the offsets on the 2 ln scale, BIC penalty; threshold {}; slope alternative {:.1})\n\n| effect | mapping | threshold (%) | wettest magnitude | Q | -2 ln L | evidence | share of the structure | share of the max-load gap |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
        super::diagnose::EVIDENCE_THRESHOLD,
        d.slope_evidence
    ));
    for c in &d.candidates {
        s.push_str(&format!(
            "| {} | {} ({}) | {:.2} | {:.3} | {:.1} | {:.1} | {:.1} | {:.0} % | {:.0} % |\n",
            c.effect,
            c.mapping,
            c.inputs,
            c.law.threshold_pct,
            c.wettest_magnitude,
            c.q,
            c.minus_2_ln_l,
            c.evidence,
            100.0 * c.share_explained,
            100.0 * c.max_load_gap_share
        ));
    }
    s.push_str("\n## Lack of fit against the replicate noise\n\n| model | Q / df | df | p |\n| --- | --- | --- | --- |\n");
    for l in &d.lack_of_fit {
        s.push_str(&format!(
            "| {} | {:.2} | {:.0} | {:.2e} |\n",
            l.model, l.statistic, l.df, l.p_value
        ));
    }
    if !d.rival_tests.is_empty() {
        s.push_str(&format!(
            "\n## Rival tests (parametric bootstrap from the rival's fit with its misfit; rejected at p < {})\n\n| rival | leader's advantage | p | resamples |\n| --- | --- | --- | --- |\n",
            super::diagnose::RIVAL_ALPHA
        ));
        for t in &d.rival_tests {
            s.push_str(&format!(
                "| {} | {:.1} | {:.3} | {} |\n",
                t.rival, t.statistic, t.p_value, t.resamples
            ));
        }
    }
    if let Some(p) = &d.parameters {
        s.push_str(&format!(
            "\n## Parameters (bootstrap, {} resamples, 95 %)\n\n- threshold: {:.2} % [{:.2}, {:.2}]\n- rate: {:.4} /% [{:.4}, {:.4}]\n- magnitude at the wettest moisture: {:.3} [{:.3}, {:.3}]\n",
            p.resamples,
            p.threshold_pct.estimate,
            p.threshold_pct.lo,
            p.threshold_pct.hi,
            p.rate_per_pct.estimate,
            p.rate_per_pct.lo,
            p.rate_per_pct.hi,
            p.wettest_magnitude.estimate,
            p.wettest_magnitude.lo,
            p.wettest_magnitude.hi
        ));
    }
    s.push_str(&format!(
        "\n## Gap before\n\n| measure | value |\n| --- | --- |\n{}\n## Gap after\n\n| measure | value |\n| --- | --- |\n{}\n## Per moisture (max load, mean relative error)\n\n| moisture (%) | before | after |\n| --- | --- | --- |\n",
        gap_rows(&d.gap_before),
        gap_rows(&d.gap_after)
    ));
    if let Some(n) = &d.gap_note {
        s.push_str(&format!("Note: {n}.\n\n"));
    }
    for (b, a) in d
        .gap_before
        .per_moisture
        .iter()
        .zip(&d.gap_after.per_moisture)
    {
        s.push_str(&format!(
            "| {:.2} | {:.2} % | {:.2} % |\n",
            b.0,
            100.0 * b.1,
            100.0 * a.1
        ));
    }
    s.push_str("\n![residuals](residuals.svg)\n");
    s
}

/// The JSON summary (keys `effect`, `evidence`, `parameters`, `gap_before`,
/// `gap_after`, `disagreement` and more).
pub fn json(d: &Diagnosis) -> serde_json::Value {
    let mut v = serde_json::to_value(d).unwrap_or(serde_json::Value::Null);
    if let Some(o) = v.as_object_mut() {
        // gap_before / gap_after as the mean relative error of the max load
        // (fractions), the full gaps beside them
        o.insert("gap_before_detail".into(), o["gap_before"].clone());
        o.insert("gap_after_detail".into(), o["gap_after"].clone());
        o.insert(
            "gap_before".into(),
            serde_json::json!(d.gap_before.mean_relative_error),
        );
        o.insert(
            "gap_after".into(),
            serde_json::json!(d.gap_after.mean_relative_error),
        );
        o.insert(
            "gap_noise_floor".into(),
            serde_json::json!(d.gap_before.noise_floor),
        );
        if d.parameters.is_none() {
            o.insert("parameters".into(), serde_json::json!({}));
        }
    }
    v
}

/// Where the augmented coefficient set's moisture line comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MoistureLawSource {
    /// The surrogate's augmented maximum-load law (no DEM reruns).
    Surrogate,
    /// The DEM reruns: the model's baseline times the reruns' max-load
    /// ratio at each measured moisture, piecewise linear between them.
    DemReruns,
}

impl std::fmt::Display for MoistureLawSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            MoistureLawSource::Surrogate => "the surrogate's augmented law",
            MoistureLawSource::DemReruns => "the DEM reruns",
        })
    }
}

/// The regenerated moisture line of an augmented coefficient set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoistureRefit {
    /// The law it was fitted to.
    pub source: MoistureLawSource,
    /// The quadratic's largest deviation from that law over the set's
    /// moisture range (N).
    pub largest_deviation_n: f64,
}

/// Writes the augmented model directory `out/model` (the effect and its
/// fitted law; the same sensitivity cache, copied) and, when the model
/// names a coefficient set, regenerates its `moisture_load` from the
/// augmented maximum-load law (a quadratic in coded moisture fitted by
/// least squares at 61 points over the set's moisture range): with `rerun`,
/// the law of the DEM reruns (the model's baseline times the reruns'
/// max-load ratio, piecewise linear between the measured moistures, the
/// last segment extended), otherwise the surrogate's. Returns the refit,
/// if a set was regenerated.
pub fn write_augmented(
    d: &Diagnosis,
    model: &Model,
    out: &Path,
    rerun: Option<&RerunReport>,
) -> Result<Option<MoistureRefit>, DiscrepancyError> {
    let Some(e) = d.augmented else {
        return Ok(None);
    };
    let dir = out.join("model");
    let mut file = model.file.clone();
    file.effect = Some(e);
    file.name = format!("{} + {}", model.file.name, e.kind);
    file.sensitivity = "sensitivity.json".into();
    model.cache.write(&dir.join("sensitivity.json"))?;
    let mut refit = None;
    if let Some(cpath) = &model.file.coefficients {
        let src = model.dir.join(cpath);
        let text = std::fs::read_to_string(&src).map_err(|e| DiscrepancyError::io(&src, e))?;
        let mut set = crate::export::json::from_str(&text, &src.display().to_string())
            .map_err(|e| DiscrepancyError::Export(e.to_string()))?;
        let aug = Model {
            dir: model.dir.clone(),
            file: file.clone(),
            cache: model.cache.clone(),
        };
        let surrogate = |w: f64| aug.predict(Response::MaxLoad, w, None);
        let (source, (line, dev)) = match rerun {
            Some(r) => {
                let ratios: Vec<(f64, f64)> = r
                    .per_moisture
                    .iter()
                    .filter(|p| p.2.is_finite())
                    .map(|p| (p.0, p.2))
                    .collect();
                if ratios.len() < 2 {
                    return Err(DiscrepancyError::Export(format!(
                        "the DEM reruns give a max-load ratio at {} measured moisture(s); the moisture line needs two",
                        ratios.len()
                    )));
                }
                let reruns = |w: f64| {
                    let ratio = super::interp::piecewise_linear(&mut ratios.clone(), w)?;
                    Some(model.predict(Response::MaxLoad, w, None)? * ratio)
                };
                (MoistureLawSource::DemReruns, moisture_line(&set, &reruns)?)
            }
            None => (
                MoistureLawSource::Surrogate,
                moisture_line(&set, &surrogate)?,
            ),
        };
        set.moisture_load = line;
        let text = crate::export::json::to_string(&set)
            .map_err(|e| DiscrepancyError::Export(e.to_string()))?;
        super::write_atomic(&dir.join("coefficients.json"), text.as_bytes())?;
        file.coefficients = Some("coefficients.json".into());
        refit = Some(MoistureRefit {
            source,
            largest_deviation_n: dev,
        });
    }
    Model::write_file(&file, &dir)?;
    Ok(refit)
}

/// The least-squares quadratic in `set`'s coded moisture through `law` at
/// 61 points over the set's moisture range, and its largest deviation from
/// the law there (N).
fn moisture_line(
    set: &CoefficientSet,
    law: &dyn Fn(f64) -> Option<f64>,
) -> Result<(CodedQuadratic, f64), DiscrepancyError> {
    let factors = set.moisture_load.factors().to_vec();
    let coding = factors
        .first()
        .map(|f| f.coding)
        .ok_or_else(|| DiscrepancyError::Export("moisture_load has no factor".into()))?;
    let (lo, hi) = (set.moisture_range_pct.min, set.moisture_range_pct.max);
    let pts: Vec<(f64, f64)> = (0..61)
        .filter_map(|i| {
            let w = lo + (hi - lo) * i as f64 / 60.0;
            Some(((w - coding.center) / coding.half_range, law(w)?))
        })
        .collect();
    // normal equations of y = c0 + c1 x + c2 x^2
    let mut a = nalgebra::Matrix3::<f64>::zeros();
    let mut b = nalgebra::Vector3::<f64>::zeros();
    for &(x, y) in &pts {
        let f = nalgebra::Vector3::new(1.0, x, x * x);
        a += f * f.transpose();
        b += f * y;
    }
    let c = a
        .lu()
        .solve(&b)
        .ok_or_else(|| DiscrepancyError::Export("singular moisture fit".into()))?;
    let dev = pts
        .iter()
        .map(|&(x, y)| (c[0] + c[1] * x + c[2] * x * x - y).abs())
        .fold(0.0, f64::max);
    let terms = [
        TermCoefficient {
            term: Term::Intercept,
            value: c[0],
        },
        TermCoefficient {
            term: Term::Linear(0),
            value: c[1],
        },
        TermCoefficient {
            term: Term::Square(0),
            value: c[2],
        },
    ];
    let q = CodedQuadratic::new(&factors, &terms)
        .map_err(|e| DiscrepancyError::Export(format!("{e:?}")))?;
    Ok((q, dev))
}

/// What the augmented model carries when the answer names no effect: `""`
/// for a named effect, else a note that it is the leader of an
/// `undetermined` or `unexplained` answer (the augmented model is written
/// for those too, so that the leader can be inspected and rerun).
pub fn carried_note(d: &Diagnosis) -> String {
    match d.augmented {
        Some(e) if crate::effects::EffectKind::parse(&d.effect).is_err() => format!(
            ", carrying the leader {} of an `{}` answer, not a named effect",
            e.mapping().name(),
            d.effect
        ),
        _ => String::new(),
    }
}

/// The files a diagnosis of `data` against `model` (given as the model
/// directory `model_arg`) reads, each with the option it came from: an
/// output must not replace one of them.
pub fn input_files(
    data: &MeasuredSet,
    model: &Model,
    model_arg: &Path,
) -> Vec<(&'static str, PathBuf)> {
    let mut v = vec![("--measured", data.path.clone())];
    for f in [
        model_arg.join("model.json"),
        model_arg.join("regeneration.json"),
        model.dir.join(&model.file.sensitivity),
    ] {
        v.push(("--model", f));
    }
    v.extend(
        data.samples
            .iter()
            .filter_map(|s| s.curve_csv.clone())
            .map(|c| ("a curve_csv of --measured", c)),
    );
    v
}

/// Readies the report directory `out` for a diagnosis against the model
/// directory `model_dir`: refuses an `out` that lies in the model directory
/// or whose `out/model` (the augmented model) would be written on or above
/// it, and removes the files an earlier diagnosis wrote into `out/model`,
/// so that its augmented model cannot outlive this diagnosis's answer.
pub fn prepare_out(out: &Path, model_dir: &Path) -> Result<(), DiscrepancyError> {
    let m = model_dir.canonicalize().ok();
    let canon = |x: &Path| x.canonicalize().ok().zip(m.clone());
    let report_in_model = canon(out).is_some_and(|(x, m)| x.starts_with(&m));
    let model_over_model =
        canon(&out.join("model")).is_some_and(|(x, m)| x == m || m.starts_with(&x));
    if report_in_model || model_over_model {
        return Err(DiscrepancyError::OutOverlapsModel {
            out: out.display().to_string(),
            model: model_dir.display().to_string(),
        });
    }
    let stale = out.join("model");
    for f in AUGMENTED_FILES {
        let p = stale.join(f);
        if p.exists() {
            std::fs::remove_file(&p).map_err(|e| DiscrepancyError::io(&p, e))?;
        }
    }
    let _ = std::fs::remove_dir(&stale); // only if now empty
    Ok(())
}

/// The files of the augmented model that [`write_augmented`] writes.
const AUGMENTED_FILES: [&str; 4] = [
    "model.json",
    "sensitivity.json",
    "coefficients.json",
    "dem.json",
];

/// Writes the report directory `out` (after [`prepare_out`]): the
/// markdown report, the residual plot, the JSON summary and the augmented
/// model. Returns the largest deviation of the regenerated moisture model
/// (N), if a coefficient set was regenerated.
pub fn write_out(
    out: &Path,
    d: &Diagnosis,
    data: &MeasuredSet,
    model: &Model,
    rerun: Option<&RerunReport>,
) -> Result<Option<MoistureRefit>, DiscrepancyError> {
    std::fs::create_dir_all(out).map_err(|e| DiscrepancyError::io(out, e))?;
    let write = |name: &str, text: &str| {
        let p = out.join(name);
        std::fs::write(&p, text).map_err(|e| DiscrepancyError::io(&p, e))
    };
    let mut md = markdown(d, &data.path.display().to_string(), model);
    if let Some(r) = rerun {
        md.push_str(&rerun_markdown(r));
        let text = serde_json::to_string_pretty(r).unwrap_or_else(|_| "null".into());
        write("rerun.json", &text)?;
    }
    let refit = write_augmented(d, model, out, rerun)?;
    if let Some(r) = &refit {
        md.push_str(&format!(
            "\nThe augmented coefficient set `model/coefficients.json` has its `moisture_load` refitted to {}{} (a quadratic in coded moisture; largest deviation {:.3} N).\n",
            r.source,
            carried_note(d),
            r.largest_deviation_n
        ));
    }
    write("report.md", &md)?;
    if let Some(e) = &d.augmented {
        let ws: Vec<f64> = data.groups().iter().map(|g| g.0).collect();
        let pts = crate::discrepancy::rerun::augmented_points(model, e, &ws)?;
        let text = serde_json::to_string_pretty(&pts).unwrap_or_else(|_| "null".into());
        super::write_atomic(&out.join("model").join("dem.json"), text.as_bytes())?;
    }
    let svg = out.join("residuals.svg");
    crate::plot::save(&svg, &residual_svg(d)).map_err(|e| DiscrepancyError::io(&svg, e))?;
    write("diagnosis.json", &json_text(d))?;
    Ok(refit)
}

/// The report's section on the DEM reruns of the augmented model.
pub fn rerun_markdown(r: &RerunReport) -> String {
    let mut s = format!(
        "\n## The named effect put back into the simulation (DEM reruns)\n\n{} runs ({:.0} s summed run time) of the model's validation packings with `{}` at each measured moisture's magnitude (the augmented DEM model: `model/dem.json`).\n\n| max-load gap (offsets fitted) | value |\n| --- | --- |\n| before, the model's runs | {:.2} % |\n| after, the DEM reruns | {:.2} % |\n| after, the surrogate's estimate | {:.2} % |\n\n| moisture (%) | magnitude | max-load ratio, reruns | max-load ratio, surrogate |\n| --- | --- | --- | --- |\n",
        r.runs.0,
        r.runs.1,
        r.mapping,
        100.0 * r.gap_before,
        100.0 * r.gap_after,
        100.0 * r.surrogate_gap_after
    );
    for (w, m, a, b) in &r.per_moisture {
        s.push_str(&format!("| {w:.2} | {m:.3} | {a:.4} | {b:.4} |\n"));
    }
    s
}

/// The JSON summary as text ([`json`], pretty-printed).
pub fn json_text(d: &Diagnosis) -> String {
    serde_json::to_string_pretty(&json(d)).unwrap_or_else(|_| "null".into())
}

/// The console summary: the answer, the disagreement, every candidate and
/// the gap before and after.
pub fn summary(d: &Diagnosis) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "effect: {}{}  ({})",
        d.effect,
        d.mapping
            .as_ref()
            .map(|m| format!(" [{m}]"))
            .unwrap_or_default(),
        d.reason
    );
    if !d.tied.is_empty() {
        let _ = writeln!(
            s,
            "tied: {}; would separate them: {}",
            d.tied.join(", "),
            d.separating_measurement.as_deref().unwrap_or("-")
        );
    }
    let g = &d.disagreement;
    let _ = writeln!(
        s,
        "disagreement: structured = {}, covariate {}, region {}, change point {}, size at the wettest moisture {:+.1} %",
        g.structured,
        g.covariate,
        g.region,
        g.change_point_pct
            .map(|w| format!("{w:.2} %"))
            .unwrap_or_else(|| "-".into()),
        100.0 * g.size
    );
    if let Some(n) = &g.note {
        let _ = writeln!(s, "note: {n}");
    }
    let offs: Vec<String> = d
        .offsets
        .iter()
        .map(|o| format!("{} {:+.1} %", o.response, 100.0 * o.estimate))
        .collect();
    let _ = writeln!(s, "offsets (nuisance): {}", offs.join(", "));
    for c in &d.candidates {
        let _ = writeln!(
            s,
            "  {:>15}: evidence {:8.1}  {:<17} threshold {:6.2} %  wettest magnitude {:.3}  explains {:3.0} % of the structure",
            c.effect,
            c.evidence,
            c.mapping,
            c.law.threshold_pct,
            c.wettest_magnitude,
            100.0 * c.share_explained
        );
    }
    for t in &d.rival_tests {
        let _ = writeln!(
            s,
            "  rival {:>15}: leader's advantage {:8.1}, parametric bootstrap p = {:.3}",
            t.rival, t.statistic, t.p_value
        );
    }
    let floor = d
        .gap_before
        .noise_floor
        .map(|f| format!(" (noise floor of the moisture means {:.2} %)", 100.0 * f))
        .unwrap_or_default();
    let _ = writeln!(
        s,
        "gap (mean relative error of max load, offsets fitted): before {:.2} %, after {:.2} %{floor}",
        100.0 * d.gap_before.mean_relative_error,
        100.0 * d.gap_after.mean_relative_error
    );
    if let Some(n) = &d.gap_note {
        let _ = writeln!(s, "note: {n}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::group_means;

    #[test]
    fn group_means_average_each_moisture_in_order() {
        // two groups, given out of order; 12.4 and 12.401 are one group
        let pts = [
            (15.3, 0.10, -0.02),
            (12.4, -0.04, 0.01),
            (15.3, 0.30, 0.04),
            (12.401, -0.02, 0.03),
        ];
        let before = group_means(&pts, |p| p.1);
        let after = group_means(&pts, |p| p.2);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert_eq!(before.len(), 2);
        assert!(
            close(before[0].0, 12.4) && close(before[0].1, -3.0),
            "{before:?}"
        );
        assert!(
            close(before[1].0, 15.3) && close(before[1].1, 20.0),
            "{before:?}"
        );
        assert!(
            close(after[0].1, 2.0) && close(after[1].1, 1.0),
            "{after:?}"
        );
    }
}
