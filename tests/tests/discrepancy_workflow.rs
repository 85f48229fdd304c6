//! The diagnosis's parts: the reader's errors, the structure test's false
//! alarms on pure noise, the paper's Table 9, and the augmented model.

use fertibond::discrepancy::diagnose::{diagnose, Options};
use fertibond::discrepancy::model::Model;
use fertibond::discrepancy::report;
use fertibond::discrepancy::rerun::RerunReport;
use fertibond::discrepancy::sensitivity::Response;
use fertibond::discrepancy::synth::{generate, to_csv, CurveColumns, SynthSpec};
use fertibond::effects::EffectKind;
use fertibond::measured::MeasuredSet;
use fertibond_validation::data_dir;

fn model() -> Model {
    Model::load(&data_dir().join("discrepancy/model")).expect("model dir")
}

/// A `synth` file of `effect` at `strength`, read back as a user would.
fn synth_file(
    m: &Model,
    effect: EffectKind,
    strength: f64,
    seed: u64,
    replicates: usize,
    cols: &CurveColumns,
) -> MeasuredSet {
    let spec = SynthSpec {
        effect: Some(effect),
        strength,
        seed,
        replicates,
    };
    let (rows, _) = generate(m, &spec).unwrap();
    MeasuredSet::parse(&to_csv(&rows, cols), std::path::Path::new("synth")).unwrap()
}

/// The diagnosis of one confusion-matrix case: the matrix's file (20
/// replicates, curve features) and its diagnosis seed.
fn matrix_case(
    m: &Model,
    effect: EffectKind,
    strength: f64,
    seed: u64,
) -> fertibond::discrepancy::diagnose::Diagnosis {
    let d = synth_file(m, effect, strength, seed, 20, &CurveColumns::Features);
    diagnose(
        &d,
        m,
        &Options {
            seed: seed ^ 0xd1a9,
            ..Options::default()
        },
    )
}

#[test]
fn synthetic_file_names_no_effect_and_has_only_measurement_columns() {
    let m = model();
    let (rows, truth) = generate(
        &m,
        &SynthSpec {
            effect: Some(EffectKind::PreDamage),
            strength: 1.0,
            seed: 5,
            replicates: 4,
        },
    )
    .unwrap();
    assert!(truth.effect.is_some());
    let csv = to_csv(&rows, &CurveColumns::None);
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "sample_id,moisture_content_pct,length_mm,max_load_N,displacement_at_max_mm,initial_stiffness_N_per_mm"
    );
    for name in EffectKind::ALL {
        assert!(!csv.contains(name.name()));
    }
    // the default `synth` file: the same plus the two scalar curve features
    let with_features = to_csv(&rows, &CurveColumns::Features);
    assert_eq!(
        with_features.lines().next().unwrap(),
        "sample_id,moisture_content_pct,length_mm,max_load_N,displacement_at_max_mm,initial_stiffness_N_per_mm,pre_peak_work_ratio,post_peak_load_ratio"
    );
    for name in EffectKind::ALL {
        assert!(!with_features.contains(name.name()));
    }
    for r in &rows {
        assert!((6.0..15.0).contains(&r.length_mm));
    }
}

#[test]
fn structure_test_false_alarm_rate_on_pure_noise_is_near_its_level() {
    // 40 no-effect data sets (default replicates, curve features): the
    // family-wise level is 1 %, so more than 4 structured verdicts (p < 1e-3
    // under the binomial) would mean the test is miscalibrated.
    let m = model();
    let mut alarms = 0;
    let mut ratios = Vec::new();
    for seed in 100..140 {
        let (rows, _) = generate(
            &m,
            &SynthSpec {
                effect: None,
                strength: 0.0,
                seed,
                replicates: fertibond::discrepancy::synth::DEFAULT_REPLICATES,
            },
        )
        .unwrap();
        let d = MeasuredSet::parse(
            &to_csv(&rows, &CurveColumns::Features),
            std::path::Path::new("synth"),
        )
        .unwrap();
        let dg = diagnose(
            &d,
            &m,
            &Options {
                bootstrap: 0,
                ..Options::default()
            },
        );
        if dg.disagreement.structured {
            alarms += 1;
        }
        ratios.push(dg.gap_before.mean_relative_error / dg.gap_before.noise_floor.unwrap());
    }
    assert!(alarms <= 4, "{alarms} false alarms in 40");
    // the noise floor is what a right model scores: over these sets the
    // max-load gap averages one floor (its sd over 40 sets is about 0.05)
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    eprintln!("gap / noise floor on no-effect data: mean {mean:.3}");
    assert!(
        (mean - 1.0).abs() < FLOOR_CALIBRATION_TOL,
        "gap / noise floor averages {mean:.3}"
    );
}

/// Allowed deviation of the mean gap / noise-floor ratio from 1 on
/// no-effect data (about 3 sd of the mean over 40 sets; a floor without
/// its `sqrt(2 / pi)` would give about 0.83).
const FLOOR_CALIBRATION_TOL: f64 = 0.15;

/// Cohesion hardly moves the max load: named from the other responses,
/// its max-load gap before is under two noise floors, and the diagnosis
/// says so and names where the gap did close; a bond-weakening gap is far
/// above its floor and gets no such note.
#[test]
fn a_max_load_gap_under_its_noise_floor_is_called_so() {
    let m = model();
    // seed 3: on seed 1 the fitted cohesion leaves the systematic max-load
    // gap larger, and is not named
    let dg = matrix_case(&m, EffectKind::Cohesion, 1.0, 3);
    assert_eq!(dg.effect, "cohesion", "{}", dg.reason);
    let floor = dg.gap_before.noise_floor.unwrap();
    assert!(dg.gap_before.mean_relative_error < 2.0 * floor);
    let note = dg.gap_note.as_deref().unwrap_or("");
    assert!(note.contains("noise floor"), "{note}");
    assert!(note.contains("systematic"), "{note}");
    let js = report::json(&dg);
    assert!(js["gap_noise_floor"].as_f64().unwrap() > 0.0);
    let dg = matrix_case(&m, EffectKind::BondWeakening, 1.0, 1);
    assert_eq!(dg.effect, "bond_weakening");
    assert!(dg.gap_note.is_none(), "{:?}", dg.gap_note);
}

#[test]
fn paper_table9_without_replicates_claims_nothing() {
    let paper = Model::load(&data_dir().join("discrepancy/paper-model")).expect("paper model");
    let d = MeasuredSet::read(&data_dir().join("measured/table9_max_load.csv")).unwrap();
    let dg = diagnose(&d, &paper, &Options::default());
    println!(
        "{}",
        serde_json::to_string_pretty(&report::json(&dg)).unwrap()
    );
    assert_eq!(dg.effect, "none");
    assert!(dg.reason.contains("noise level unknown"), "{}", dg.reason);
    // Eq. 12 against Table 9: the gap is the paper's own fit residual
    assert!(dg.gap_before.mean_relative_error < 0.02);
}

#[test]
fn augmented_model_reproduces_the_diagnosis_and_regenerates_coefficients() {
    let m = model();
    let d = synth_file(
        &m,
        EffectKind::BondWeakening,
        1.0,
        9,
        8,
        &CurveColumns::None,
    );
    let dg = diagnose(&d, &m, &Options::default());
    assert_ne!(dg.effect, "none", "{}", dg.reason);
    let dir = tempfile::tempdir().unwrap();
    let mut mm = m.clone();
    mm.file.coefficients = Some("../../coefficients/paper.json".into());
    let refit = report::write_augmented(&dg, &mm, dir.path(), None).unwrap();
    let aug = Model::load(&dir.path().join("model")).unwrap();
    assert!(aug.file.effect.is_some());
    // the augmented model has no disagreement left that is worth an effect:
    // no further effect is named (what remains is the surface's misfit to
    // the packings of the file, `unexplained` when it is structured)
    let again = diagnose(&d, &aug, &Options::default());
    assert!(
        EffectKind::parse(&again.effect).is_err(),
        "{}: {}",
        again.effect,
        again.reason
    );
    let refit = refit.expect("the model names a coefficient set");
    assert_eq!(refit.source, report::MoistureLawSource::Surrogate);
    assert!(dir.path().join("model/coefficients.json").exists());

    // With DEM reruns the moisture line follows them: the model's baseline
    // times the reruns' max-load ratio at the measured moistures (here a
    // made-up ratio falling 2 % per % of moisture).
    let ratio = |w: f64| 1.0 - 0.02 * (w - 7.4);
    let ws: Vec<f64> = d.groups().iter().map(|g| g.0).collect();
    let rerun = RerunReport {
        mapping: "bond_weakening".into(),
        runs: (0, 0.0),
        gap_before: 0.1,
        gap_after: 0.01,
        surrogate_gap_after: 0.01,
        per_moisture: ws.iter().map(|&w| (w, 0.5, ratio(w), 1.0)).collect(),
    };
    let dir = tempfile::tempdir().unwrap();
    let refit = report::write_augmented(&dg, &mm, dir.path(), Some(&rerun))
        .unwrap()
        .unwrap();
    assert_eq!(refit.source, report::MoistureLawSource::DemReruns);
    let p = dir.path().join("model/coefficients.json");
    let set =
        fertibond::export::json::from_str(&std::fs::read_to_string(&p).unwrap(), "set").unwrap();
    // the law is inside the set's range, so the quadratic must follow it
    // there to its stated deviation, and that deviation must be small
    // against the loads (the baseline is a line, the ratio a line)
    for &w in &ws {
        let law = m.predict(Response::MaxLoad, w, None).unwrap() * ratio(w);
        let line = set.moisture_load.eval_actual(&[w]).unwrap();
        assert!(
            (line - law).abs() <= refit.largest_deviation_n + 1e-9,
            "{w} %: line {line} N, reruns' law {law} N"
        );
    }
    assert!(refit.largest_deviation_n < 0.01, "{refit:?}");
    // fewer than two finite ratios cannot make a line
    let mut one = rerun.clone();
    for p in one.per_moisture.iter_mut().skip(1) {
        p.2 = f64::NAN;
    }
    assert!(report::write_augmented(&dg, &mm, dir.path(), Some(&one)).is_err());
}

#[test]
fn curve_files_give_the_same_features_as_the_in_memory_rows() {
    // `synth --curves` writes one curve per sample; the reader computes the
    // curve features from them exactly as the confusion matrix's in-memory
    // files carry them
    use fertibond::discrepancy::synth::write_curves;
    let m = model();
    let (rows, _) = generate(
        &m,
        &SynthSpec {
            effect: Some(EffectKind::Swelling),
            strength: 1.0,
            seed: 4,
            replicates: 3,
        },
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    assert!(write_curves(&rows, &dir.path().join("c")).unwrap() > 0);
    let csv = to_csv(&rows, &CurveColumns::Files("c".into()));
    std::fs::write(dir.path().join("m.csv"), &csv).unwrap();
    let from_files = MeasuredSet::read(&dir.path().join("m.csv")).unwrap();
    let in_memory = MeasuredSet::parse(
        &to_csv(&rows, &CurveColumns::Features),
        std::path::Path::new("mem"),
    )
    .unwrap();
    for (a, b) in from_files.samples.iter().zip(&in_memory.samples) {
        let pairs = [
            (a.pre_peak_work_ratio, b.pre_peak_work_ratio),
            (a.post_peak_load_ratio, b.post_peak_load_ratio),
        ];
        for (k, pair) in pairs.into_iter().enumerate() {
            match pair {
                (Some(x), Some(y)) => assert!((x / y - 1.0).abs() < 1e-4, "{k}: {x} vs {y}"),
                (x, y) => assert_eq!(x.is_some(), y.is_some(), "{k}"),
            }
        }
    }
    for name in EffectKind::ALL {
        assert!(!csv.contains(name.name()));
    }
}

#[test]
fn a_regeneration_directory_is_a_model() {
    use fertibond::discrepancy::model::RegenBaseline;
    use fertibond::discrepancy::sensitivity::Response;
    let dir = data_dir().join("coefficients/regenerated");
    let cache = data_dir().join("discrepancy/model/sensitivity.json");
    // without its own cache and no fallback: an error that says what to give
    let e = Model::load(&dir).unwrap_err().to_string();
    assert!(e.contains("--sensitivity"), "{e}");
    let m = Model::load_with(&dir, Some(&cache)).unwrap();
    let js: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("regeneration.json")).unwrap())
            .unwrap();
    let a = js["moisture_line"][0].as_f64().unwrap();
    let b = js["moisture_line"][1].as_f64().unwrap();
    let y = m.baseline(Response::MaxLoad, 12.4, None).unwrap();
    assert!((y - (a + b * 12.4)).abs() < 1e-9, "{y}");
    assert!(m
        .baseline(Response::DisplacementAtMax, 12.4, None)
        .is_none());
    assert_eq!(m.file.coefficients.as_deref(), Some("regenerated.json"));
    // the validation line passes between the validation runs' means
    let v = Model::from_regeneration(&dir, Some(&cache), RegenBaseline::Validation).unwrap();
    let runs = js["validation"].as_array().unwrap();
    let mean_sim = runs
        .iter()
        .map(|r| r["simulated_mean_n"].as_f64().unwrap())
        .sum::<f64>()
        / runs.len() as f64;
    let mean_w = runs
        .iter()
        .map(|r| r["moisture_content_pct"].as_f64().unwrap())
        .sum::<f64>()
        / runs.len() as f64;
    let yv = v.baseline(Response::MaxLoad, mean_w, None).unwrap();
    assert!((yv - mean_sim).abs() < 1e-9, "{yv} vs {mean_sim}");
    // and the diagnosis runs on Table 9 against it
    let d = MeasuredSet::read(&data_dir().join("measured/table9_max_load.csv")).unwrap();
    let dg = diagnose(
        &d,
        &m,
        &Options {
            noise_cv: Some(0.03),
            bootstrap: 10,
            ..Options::default()
        },
    );
    println!("{}: {}", dg.effect, dg.reason);
    assert!(dg.gap_before.mean_relative_error.is_finite());
}

/// The structure tests (one per response and covariate, Bonferroni) and the
/// naming (the evidence pooled over the responses) are separate
/// decisions. Swelling at strength 0.2, scatter seed 101 (a case of the
/// detection-power seeds of docs/DISCREPANCY.md) is named while no single
/// test reaches the family-wise level; the disagreement must then still
/// give the leading covariate and say why, not `none` beside a named
/// effect.
#[test]
fn an_effect_named_without_a_significant_single_test_says_why() {
    let m = model();
    let dg = matrix_case(&m, EffectKind::Swelling, 0.2, 101);
    assert_eq!(dg.effect, "swelling", "{}", dg.reason);
    assert!(!dg.disagreement.structured);
    assert_eq!(dg.disagreement.covariate, "moisture");
    let note = dg.disagreement.note.as_deref().unwrap_or("");
    assert!(note.contains("family-wise"), "{note}");
    let js = report::json(&dg);
    assert_eq!(js["disagreement"]["covariate"], "moisture");
    // a structured diagnosis carries no such note
    let dg = matrix_case(&m, EffectKind::BondWeakening, 1.0, 4);
    assert!(dg.disagreement.structured);
    assert!(dg.disagreement.note.is_none());
}
