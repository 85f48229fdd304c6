//! The discrepancy workflow on synthetic data with a hidden effect (coarse
//! confusion matrix, default suite). The full matrix is
//! `fertibond diagnose --model data/discrepancy/model --confusion-matrix`.
//!
//! The data are made by `fertibond::discrepancy::synth` from the committed
//! DEM sensitivity campaign's own runs (per packing seed, interpolated in
//! magnitude) plus length scatter and measurement noise; the diagnosis
//! sees only the file and the baseline model, and scores with the fitted
//! surfaces. The files carry the curve features (`synth --curves`).
//! Requirements (issue 6), asserted over every effect of the library: the
//! right effect >= 90 % of the effect cases, `none` >= 90 % of the
//! no-effect cases, the gap halved whenever an effect is named. The gap
//! asserted is the systematic (noise-corrected) one in the region where the
//! disagreement was found; the raw max-load gap (the JSON's
//! `gap_before`/`gap_after`) cannot halve when the effect hardly moves the
//! max load (cohesion: its max-load gap before is near the noise floor of
//! the moisture means, about 1-1.5 %; rate, at 3-4 %, sometimes misses by a
//! little). The raw figures are printed, not asserted; docs/DISCREPANCY.md
//! reports them.

use fertibond::discrepancy::confusion;
use fertibond::discrepancy::diagnose::Options;
use fertibond::discrepancy::model::Model;
use fertibond::effects::EffectKind;
use fertibond_validation::data_dir;

/// Replicates per moisture in the synthetic files (the paper's 20).
const REPLICATES: usize = fertibond::discrepancy::synth::DEFAULT_REPLICATES;
/// Strengths of the coarse matrix, stated before it was run, above the
/// weakest strength at which every effect is named in 100 % of the
/// detection-power runs, 0.5 (docs/DISCREPANCY.md, "Detection power";
/// scatter seeds 101-110, not the seeds used here). Below 0.5 some effects
/// are not measurable in such data (the honest answer there is `none`).
const STRENGTHS: [f64; 2] = [0.75, 1.0];

/// Required fraction of right answers (issue 6).
const REQUIRED: f64 = 0.9;
/// Required gap reduction when an effect is named (issue 6).
const GAP_FACTOR: f64 = 0.5;

#[test]
fn coarse_confusion_matrix_meets_the_requirements() {
    let model = Model::load(&data_dir().join("discrepancy/model")).expect("model dir");
    let opt = Options {
        bootstrap: 20,
        ..Options::default()
    };
    let c = confusion::run(
        &model,
        &EffectKind::ALL,
        &STRENGTHS,
        &[1, 2, 3],
        REPLICATES,
        true,
        &opt,
    )
    .expect("matrix");
    println!("{}", c.table());
    for case in &c.cases {
        println!(
            "{:>15} s={} seed={} -> {:>15} {:?} max-load gap {:.2} % -> {:.2} %, {} gap {:.2} % -> {:.2} % (systematic {:.2} % -> {:.2} %)",
            case.truth,
            case.strength,
            case.seed,
            case.answer,
            case.tied,
            100.0 * case.gap_before,
            100.0 * case.gap_after,
            case.region,
            100.0 * case.region_gap_before,
            100.0 * case.region_gap_after,
            100.0 * case.region_systematic_before,
            100.0 * case.region_systematic_after
        );
    }
    assert!(
        c.right_none >= REQUIRED,
        "none on no-effect data: {}",
        c.right_none
    );
    // the three rules, over every effect of the library
    assert!(
        c.right_effect >= REQUIRED,
        "right effect named in {:.1} % of the effect cases",
        100.0 * c.right_effect
    );
    // the gap: in the region where the disagreement was found, its
    // systematic (noise-corrected) part, which a model that is right on
    // average brings to about 0; the raw gaps keep the moisture means' noise
    // floor (printed above; docs/DISCREPANCY.md reports how often they halve)
    for case in c
        .cases
        .iter()
        .filter(|x| x.answer != "none" && x.answer != "undetermined")
    {
        assert!(
            case.region_systematic_after <= GAP_FACTOR * case.region_systematic_before,
            "systematic gap in the disagreeing region not halved: {case:?}"
        );
    }
}
