//! A coarse but real independent proof of the discrepancy workflow (the
//! full one is `fertibond diagnose --proof`, docs/DISCREPANCY.md): fresh
//! DEM runs on packings 4001-4003, none of them the cache's or the full
//! proof's; two library effects (bond_weakening, pre_damage) and one
//! outside the library (pellet friction) hidden with the threshold-linear
//! law at strength 1, two data sets each, three no-effect sets with load
//! offsets up to +-8 %; the named effects rerun in DEM. Held to issue 16's
//! bars at this size: every library set named right, no out-of-library or
//! no-effect set given a library name, and every named case's max-load gap
//! from the DEM reruns at most half its gap before.

use fertibond::discrepancy::diagnose::Options;
use fertibond::discrepancy::model::Model;
use fertibond::discrepancy::proof::design::{LawKind, OutOfLibrary, ProofDesign};
use fertibond::discrepancy::proof::matrix::Summary;
use fertibond::discrepancy::proof::{self, RunOptions};
use fertibond::effects::{EffectKind, Mapping};
use fertibond_validation::data_dir;

#[test]
fn coarse_proof_on_fresh_packings() {
    let model = Model::load(&data_dir().join("discrepancy/model")).expect("model");
    let mut design = ProofDesign::full(4001, 2, 1);
    design.none_packings = vec![4003];
    design.lengths_mm = vec![10.0];
    design.magnitudes = vec![1.0];
    design.mappings = vec![
        Mapping::from(EffectKind::BondWeakening),
        Mapping::from(EffectKind::PreDamage),
    ];
    design.out_of_library = vec![OutOfLibrary::Friction];
    design.laws = vec![LawKind::ThresholdLinear];
    design.strengths = vec![1.0];
    design.noise_levels = vec![1.0];
    design.sets_per_cell = 2;
    design.none_sets = 3;
    design.none_pool = 2;
    design.validate().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let ro = RunOptions {
        threads: 0,
        force: false,
        plan_only: false,
        rerun: true,
    };
    let res = proof::run(dir.path(), &design, &model, &Options::default(), ro)
        .unwrap()
        .expect("ran, not only planned");
    print!("{}", proof::matrix::text(&res.cases));
    for c in &res.cases {
        println!(
            "{}: {} ({}); gap {:.2} % -> {:.2} % (surrogate), reruns {:?}",
            c.hidden,
            c.answer,
            c.reason,
            100.0 * c.gap_before,
            100.0 * c.gap_after,
            c.rerun_gap
        );
    }
    assert!(res.failed_runs.is_empty(), "{:?}", res.failed_runs);
    assert!(res.skipped_sets.is_empty(), "{:?}", res.skipped_sets);
    assert_eq!(res.cases.len(), 4 + 2 + 3);
    let s = Summary::of(&res.cases);
    assert_eq!((s.library, s.out_of_library, s.none), (4, 2, 3));
    assert_eq!(s.library_right, s.library, "library sets named right");
    assert_eq!(
        s.ool_not_named, s.out_of_library,
        "friction given a library name"
    );
    assert_eq!(
        s.none_not_named, s.none,
        "an effect named on no-effect data"
    );
    assert_eq!(s.named_rerun, s.named, "every named case rerun in DEM");
    assert_eq!(
        s.rerun_halved, s.named,
        "a named case's gap did not halve in DEM"
    );
}
