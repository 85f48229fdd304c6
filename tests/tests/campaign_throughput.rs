//! `fertibond bench --campaign`'s measurement on the smoke regeneration
//! (the machinery, not the figure): every campaign stage is read back with
//! one time per run, the ideal and the schedule model bound the measured
//! wall time as they must, and a used directory is refused, not timed.

use fertibond::regen::Resolution;
use fertibond::study::campaign_bench::{self, CampaignBenchError, CampaignBenchPlan};
use fertibond_validation::data_dir;

#[test]
fn smoke_campaigns_are_timed_and_modelled() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = CampaignBenchPlan {
        out: tmp.path().join("regen"),
        data_dir: data_dir(),
        cores: 2,
        model_cores: vec![1, 32],
        resolution: Resolution::smoke(),
    };
    let b = campaign_bench::run(&plan).unwrap();
    let names: Vec<&str> = b.stages.iter().map(|s| s.stage.as_str()).collect();
    for stage in ["screening", "box-behnken", "validation"] {
        assert!(names.contains(&stage), "{names:?}");
    }
    let screening = &b.stages[0];
    assert_eq!(screening.runs(), 12, "the Plackett-Burman design");
    for s in &b.stages {
        assert!(s.run_s().iter().all(|&t| t > 0.0), "{}", s.stage);
        // no schedule beats the ideal or the longest run
        assert!(s.longest_s() <= b.model_campaign_s(2) + 1e-9);
    }
    assert!(b.model_campaign_s(32) <= b.model_campaign_s(2));
    assert!(b.model_campaign_s(2) >= b.ideal_s() - 1e-9);
    assert!((b.model_campaign_s(1) - b.run_sum_s()).abs() < 1e-9 * b.run_sum_s());
    assert!(b.campaign_wall_s() <= b.regeneration_wall_s + 1e-9);
    let lines = campaign_bench::lines(&b, &plan.model_cores);
    for figure in [
        "wall_over_ideal",
        "runs_per_hour",
        "predicted_regeneration_s_32_cores",
    ] {
        assert!(
            lines
                .iter()
                .any(|l| l.starts_with(&format!("campaign_summary,{figure},"))),
            "{figure}: {lines:?}"
        );
    }
    // the directory now holds a regeneration: timing it again is refused
    let again = campaign_bench::run(&plan).unwrap_err();
    assert!(matches!(again, CampaignBenchError::NotEmpty(_)), "{again}");
}
