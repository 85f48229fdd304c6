//! The paired, multi-packing convergence study (`fertibond convergence`):
//! pairing, statistics, verdicts, outputs, failures and determinism, on the
//! 4 x 4 mm pellet (43 spheres at seed 1) so the default suite stays fast.

use fertibond::dem::Packing;
use fertibond::study::convergence::{
    parse_runs_csv, parse_seeds, reuse_runs, run_study, ConvergenceError, ConvergenceRun, Ensemble,
    Factor, PlannedRun, StudyConfig, StudyResult, Verdict,
};
use fertibond_validation::small_pellet as small;

/// Three packings, both factors halved once. The base plate runs at
/// 100 mm/s so the halved-speed run costs what a default run does. (At
/// 100 mm/s seed 2's small pellet meets the fracture rule early, 13.56 N at
/// 0.60 mm against 24.22 N at 0.99 mm at 50 mm/s, so its speed change is
/// +79 %: the tests check the study's arithmetic, not convergence.)
fn study() -> StudyConfig {
    let mut c = small();
    c.loading.plate_speed_mm_per_s = 100.0;
    StudyConfig::new(c, vec![1, 2, 3], 2)
}

/// Runs every planned run of `cfg` through a campaign in `dir`.
fn run_all(
    cfg: &StudyConfig,
    specs: &[PlannedRun],
    dir: &std::path::Path,
    threads: usize,
) -> Vec<ConvergenceRun> {
    run_study(cfg, specs, vec![None; specs.len()], dir, threads, true).unwrap()
}

fn key_of(e: ConvergenceError) -> String {
    match e {
        ConvergenceError::InvalidParameter { key, .. } => key,
        other => panic!("expected an invalid-parameter error, got {other}"),
    }
}

#[test]
fn study_pairs_the_runs_and_writes_one_row_per_run() {
    let cfg = study();
    let specs = cfg.plan().unwrap();
    // Per seed: base, dt/2, V/2.
    assert_eq!(specs.len(), 9);
    let campaign = tempfile::tempdir().unwrap();
    let runs = run_all(&cfg, &specs, campaign.path(), 2);
    let res = StudyResult::analyse(&cfg, runs);
    assert!(res.failed().is_empty(), "{:?}", res.failed());
    let run = |seed: u64, study: &str| {
        res.runs
            .iter()
            .find(|r| r.seed == seed && r.study == study)
            .unwrap()
    };
    // The seeds are different packings: the base peaks differ.
    let y2: Vec<f64> = [1, 2, 3]
        .iter()
        .map(|&s| run(s, "base").y2_n.unwrap())
        .collect();
    assert!(y2[0] != y2[1] && y2[1] != y2[2], "{y2:?}");
    // The halved runs are what they say.
    let b = run(1, "base");
    let (d, v) = (run(1, "dt"), run(1, "speed"));
    assert!((d.dt_s.unwrap() / b.dt_s.unwrap() - 0.5).abs() < 1e-12);
    assert_eq!(v.dt_s, b.dt_s);
    assert_eq!(v.speed_mm_per_s, b.speed_mm_per_s / 2.0);
    assert!(d.steps.unwrap() > b.steps.unwrap() * 3 / 2);

    assert_eq!(res.halvings.len(), 2);
    for h in &res.halvings {
        let name = h.factor.name();
        assert_eq!(h.y2_changes.len(), 3);
        assert!(h.seeds_missing.is_empty());
        for &(seed, c) in &h.y2_changes {
            let want = run(seed, name).y2_n.unwrap() / run(seed, "base").y2_n.unwrap() - 1.0;
            assert_eq!(c, want, "seed {seed} {name}");
        }
        for &(seed, c) in &h.y1_changes {
            let want = run(seed, name).y1_mm.unwrap() / run(seed, "base").y1_mm.unwrap() - 1.0;
            assert_eq!(c, want, "seed {seed} {name} (Y1)");
        }
        let mean = h.y2_changes.iter().map(|c| c.1).sum::<f64>() / 3.0;
        assert!((h.y2.mean - mean).abs() < 1e-15);
        assert!(h.y2.ci_low < h.y2.mean && h.y2.mean < h.y2.ci_high);
        assert_eq!(h.verdict, h.y2.verdict(h.threshold));
        let largest = h.y2_changes.iter().map(|c| c.1.abs()).fold(0.0, f64::max);
        assert_eq!(h.y2.max_abs, largest);
        assert_eq!(
            h.single_packing_met,
            largest <= h.threshold,
            "{}",
            h.label()
        );
        eprintln!(
            "{}: changes {:?}, mean {:+.3} %, CI [{:+.3}, {:+.3}] %, {}",
            h.label(),
            h.y2_changes,
            100.0 * h.y2.mean,
            100.0 * h.y2.ci_low,
            100.0 * h.y2.ci_high,
            h.verdict.text()
        );
    }
    assert_eq!(res.halvings[0].factor, Factor::Dt);
    assert_eq!((res.halvings[1].from, res.halvings[1].to), (100.0, 50.0));

    // Outputs: one CSV row per run, the summary names the verdicts.
    let dir = tempfile::tempdir().unwrap();
    std::env::set_var("FERTIBOND_PNG", "0");
    res.write(&cfg, dir.path()).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("runs.csv")).unwrap();
    let mut rows = csv::Reader::from_reader(csv.as_bytes());
    let seeds: Vec<String> = rows
        .records()
        .map(|r| r.unwrap().get(0).unwrap().to_string())
        .collect();
    assert_eq!(seeds, ["1", "1", "1", "2", "2", "2", "3", "3", "3"]);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["runs"], 9);
    for (k, h) in res.halvings.iter().enumerate() {
        assert_eq!(summary["halvings"][k]["verdict"], h.verdict.text());
    }
    let svg = std::fs::read_to_string(dir.path().join("convergence.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("95 % CI"));
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(report.contains("dt 0.05 -> 0.025"));

    // The CSV reads back to the same analysis, bit for bit; a study with
    // other seeds refuses it.
    let back = StudyResult::read_runs_csv(&cfg, &csv).unwrap();
    let redone = StudyResult::analyse(&cfg, back);
    assert_eq!(redone.halvings, res.halvings);
    let mut other = study();
    other.seeds = vec![1, 2, 4];
    assert!(matches!(
        StudyResult::read_runs_csv(&other, &csv),
        Err(ConvergenceError::RunsFile { .. })
    ));

    // Reuse: a speed-only study over seeds 1-4 takes seeds 1-3's base and
    // halved-speed rows from the file and plans seed 4's two runs; the dt
    // rows match nothing of it. A study at another base speed reuses no row.
    let earlier = parse_runs_csv(&csv).unwrap();
    let mut more = study();
    more.seeds = vec![1, 2, 3, 4];
    more.dt_levels = 0;
    let plan = more.plan().unwrap();
    let reused = reuse_runs(&plan, &earlier);
    let fresh: Vec<(u64, &str)> = plan
        .iter()
        .zip(&reused)
        .filter(|(_, r)| r.is_none())
        .map(|(p, _)| (p.seed, p.factor.map_or("base", Factor::name)))
        .collect();
    assert_eq!(fresh, [(4, "base"), (4, "speed")]);
    for (p, r) in plan.iter().zip(&reused) {
        if let Some(r) = r {
            let orig = res
                .runs
                .iter()
                .find(|o| (o.seed, o.study, o.level) == (r.seed, r.study, r.level))
                .unwrap();
            assert_eq!(r.y2_n, orig.y2_n, "seed {} {}", p.seed, r.study);
        }
    }
    let mut slower = more.clone();
    slower.base.loading.plate_speed_mm_per_s = 50.0;
    assert!(reuse_runs(&slower.plan().unwrap(), &earlier)
        .iter()
        .all(Option::is_none));

    // Determinism: a run repeated alone, in a campaign of its own, gives
    // the study's record.
    let alone = tempfile::tempdir().unwrap();
    let again = run_study(&cfg, &specs[3..4], vec![None], alone.path(), 1, true).unwrap();
    let again = &again[0];
    let first = &res.runs[3];
    assert_eq!((again.seed, again.study), (2, "base"));
    assert_eq!(again.y2_n, first.y2_n);
    assert_eq!(again.y1_mm, first.y1_mm);
    assert_eq!(again.steps, first.steps);
}

#[test]
fn verdicts_on_synthetic_changes() {
    let t = 0.01;
    // Tight around +0.1 %: the whole interval inside +-1 %.
    let met = Ensemble::of(&[(1, 0.000), (2, 0.001), (3, 0.002), (4, 0.001)]);
    assert_eq!(met.verdict(t), Verdict::Met);
    // Mean +3 %, interval [+0.52, +5.48] % (below): the mean is outside
    // but the interval reaches inside +-1 %, so nothing is shown either way.
    let not_met = Ensemble::of(&[(1, 0.02), (2, 0.04), (3, 0.03)]);
    assert!(not_met.ci_low > 0.0 && not_met.ci_low < t);
    assert_eq!(not_met.verdict(t), Verdict::Undecided);
    // Tight around +-3 %: the whole interval outside.
    let shown = Ensemble::of(&[(1, 0.029), (2, 0.031), (3, 0.030)]);
    assert!(shown.ci_low > t);
    assert_eq!(shown.verdict(t), Verdict::NotMet);
    let shown_neg = Ensemble::of(&[(1, -0.029), (2, -0.031), (3, -0.030)]);
    assert_eq!(shown_neg.verdict(t), Verdict::NotMet);
    // Mean +0.5 %, spread of several per cent: straddles the threshold.
    let und = Ensemble::of(&[(1, -0.02), (2, 0.03), (3, 0.005)]);
    assert!(und.mean.abs() < t && und.ci_high > t);
    assert_eq!(und.verdict(t), Verdict::Undecided);
    // No pairs: undecided, not a verdict.
    assert_eq!(Ensemble::of(&[]).verdict(t), Verdict::Undecided);

    // The statistics: n = 3, mean 0.03, sd 0.01, se 0.01/sqrt(3),
    // t(0.975, 2) = 4.3027 (tables).
    let e = &not_met;
    assert_eq!(e.n, 3);
    assert!((e.mean - 0.03).abs() < 1e-15);
    assert!((e.sd - 0.01).abs() < 1e-15);
    assert!((e.se - 0.01 / 3f64.sqrt()).abs() < 1e-15);
    assert!((e.t_quantile - 4.3027).abs() < 1e-4, "{}", e.t_quantile);
    assert!((e.ci_high - e.mean - e.t_quantile * e.se).abs() < 1e-15);
    assert_eq!((e.max_abs, e.max_abs_seed), (0.04, Some(2)));
    // No number of packings brings a +3 % mean inside +-1 %; at mean
    // +0.5 % and sd 2.5 % it takes (1.96 * 2.5 / 0.5)^2 = 96.04 -> 97.
    assert_eq!(e.packings_for_met(t), None);
    let wide = Ensemble::of(&[(1, 0.005 - 0.025), (2, 0.005 + 0.025)]);
    assert!((wide.sd - 0.025 * 2f64.sqrt()).abs() < 1e-15);
    let want = (1.96 * wide.sd / 0.005f64).powi(2).ceil();
    assert_eq!(wide.packings_for_met(t), Some(want));
    // Single-packing vs ensemble: 16 packings at +-1.5 % alternating have a
    // zero mean well inside +-1 %, while every packing breaks 1 %.
    let alt: Vec<(u64, f64)> = (0..16)
        .map(|s| (s, if s % 2 == 0 { 0.015 } else { -0.015 }))
        .collect();
    let a = Ensemble::of(&alt);
    assert!(a.max_abs > t);
    assert!(a.ci_high - a.ci_low < 2.0 * t, "{a:?}");
    assert_eq!(a.verdict(t), Verdict::Met);
}

#[test]
fn bad_settings_name_the_key() {
    for bad in ["", "a", "5-3", "1,1", "1-3,2", "-4", "1-"] {
        assert_eq!(key_of(parse_seeds(bad).unwrap_err()), "seeds", "{bad:?}");
    }
    assert_eq!(parse_seeds("1-3, 7").unwrap(), [1, 2, 3, 7]);
    let check = |f: &dyn Fn(&mut StudyConfig), key: &str| {
        let mut c = study();
        f(&mut c);
        let e = c.plan().unwrap_err();
        assert!(e.to_string().contains(key), "{e}");
        assert_eq!(key_of(e), key);
    };
    check(&|c| c.seeds.clear(), "seeds");
    check(&|c| c.seeds = vec![4], "seeds");
    check(&|c| c.seeds = vec![4, 4], "seeds");
    check(&|c| c.dt_threshold = 0.0, "dt_threshold");
    check(&|c| c.speed_threshold = -0.02, "speed_threshold");
    check(&|c| c.speed_threshold = f64::NAN, "speed_threshold");
    check(&|c| c.dt_levels = 4, "dt_levels");
    check(&|c| c.speed_levels = 1, "speed_levels");
    check(
        &|c| {
            c.dt_levels = 0;
            c.speed_levels = 0
        },
        "study",
    );
    check(&|c| c.base.pellet.packing = Packing::Fcc, "pellet.packing");
    check(
        &|c| c.base.loading.plate_speed_mm_per_s = 0.0,
        "base configuration",
    );
}

#[test]
fn a_failed_run_is_reported_with_its_seed() {
    // A fixed step far above the critical time: every run refuses to start.
    let mut cfg = study();
    cfg.base.time.timestep_s = Some(1e-3);
    let specs = cfg.plan().unwrap();
    // The fixed step is what is halved.
    assert_eq!(specs[1].spec.config.time.timestep_s, Some(5e-4));
    let campaign = tempfile::tempdir().unwrap();
    let runs = run_all(&cfg, &specs, campaign.path(), 1);
    let res = StudyResult::analyse(&cfg, runs);
    let failed = res.failed();
    assert_eq!(failed.len(), 9);
    assert_eq!(failed[3].seed, 2);
    assert!(failed[0].error.as_deref().unwrap().contains("too large"));
    assert_eq!(failed[0].stop, "failed");
    for h in &res.halvings {
        assert_eq!(h.seeds_missing, [1, 2, 3]);
        assert_eq!(h.y2.n, 0);
        assert_eq!(h.verdict, Verdict::Undecided);
        assert!(!h.single_packing_met);
    }
    let csv = res.runs_csv();
    assert_eq!(csv.lines().count(), 10);
    assert!(csv.lines().nth(4).unwrap().starts_with("2,base,0,,"));
    let back = StudyResult::read_runs_csv(&cfg, &csv).unwrap();
    assert_eq!(
        back,
        res.runs
            .iter()
            .map(|r| {
                let mut r = r.clone();
                r.wall_s = (r.wall_s * 100.0).round() / 100.0;
                r
            })
            .collect::<Vec<_>>()
    );
    let dir = tempfile::tempdir().unwrap();
    std::env::set_var("FERTIBOND_PNG", "0");
    res.write(&cfg, dir.path()).unwrap();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["failed_runs"].as_array().unwrap().len(), 9);
    assert_eq!(s["failed_runs"][3]["seed"], 2);
}

/// A study runs through a campaign: started again after an interruption
/// (here: one run's result removed, as a kill before it was written
/// leaves it), it reruns only the runs without a result and gives the same
/// rows; the others keep their stored records.
#[test]
fn a_study_resumes_from_its_campaign() {
    let mut cfg = study();
    cfg.seeds = vec![1, 2];
    cfg.dt_levels = 0;
    let specs = cfg.plan().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let first = run_all(&cfg, &specs, dir.path(), 2);
    let runs = dir.path().join("runs");
    let result = |id: &str| std::fs::read_to_string(runs.join(id).join("result.json")).unwrap();
    let kept = result("seed-1-base");
    std::fs::remove_file(runs.join("seed-2-speed-1").join("result.json")).unwrap();
    let again = run_all(&cfg, &specs, dir.path(), 1);
    assert_eq!(result("seed-1-base"), kept, "a finished run ran again");
    let without_wall = |v: &[ConvergenceRun]| {
        v.iter()
            .map(|r| ConvergenceRun {
                wall_s: 0.0,
                ..r.clone()
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(without_wall(&again), without_wall(&first));
    assert_eq!(again[0].wall_s, first[0].wall_s);
    // The campaign's own table lists every run.
    let table = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
    assert_eq!(table.lines().count(), 1 + specs.len());
}
