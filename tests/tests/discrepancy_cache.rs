//! The committed sensitivity cache matches a fresh DEM regeneration of a
//! slice of it, run as the cache is built: planned, run and collected
//! through `fertibond::campaign` (two effect runs; the DEM engine is
//! deterministic, so any difference means the engine changed and the cache
//! must be rebuilt with `fertibond synth --build-cache data/discrepancy/model`).

use fertibond::discrepancy::sensitivity::{collect_runs, plan_runs, Response, SensitivityCache};
use fertibond::effects::EffectKind;
use fertibond_validation::data_dir;

/// Relative tolerance: round-off only (the engine is bitwise deterministic).
const TOL: f64 = 1e-9;

/// Reruns the cached run of `effect` at `magnitude` (its first seed) and
/// compares every response.
fn fresh_run_matches(effect: EffectKind, magnitude: f64) {
    let cache =
        SensitivityCache::read(&data_dir().join("discrepancy/model/sensitivity.json")).unwrap();
    let stored = cache
        .runs
        .iter()
        .find(|r| r.mapping() == Some(effect.into()) && (r.magnitude - magnitude).abs() < 1e-12)
        .unwrap_or_else(|| panic!("a {effect} run at magnitude {magnitude} in the cache"));
    let dir = tempfile::tempdir().unwrap();
    let run = (stored.mapping(), stored.magnitude, stored.seed);
    let c = plan_runs(dir.path(), &cache.spec, &[run], false).unwrap();
    assert_eq!(c.run_pending(1, true).unwrap(), 1);
    let fresh = collect_runs(&c).unwrap().remove(0);
    // bit for bit, the curve that synth samples included
    assert_eq!(
        fresh.curve, stored.curve,
        "{effect}: the stored curve differs"
    );
    assert_eq!(fresh.seed, stored.seed);
    assert_eq!(fresh.magnitude.to_bits(), stored.magnitude.to_bits());
    // a second run of the same campaign is resumed: nothing to do
    assert_eq!(c.run_pending(1, true).unwrap(), 0);
    for r in Response::ALL {
        match (stored.get(r), fresh.get(r)) {
            (Some(a), Some(b)) => assert!(
                (a / b - 1.0).abs() < TOL,
                "{effect} {}: cached {a}, fresh {b}: rebuild the cache",
                r.column()
            ),
            (a, b) => assert_eq!(a.is_some(), b.is_some(), "{}", r.column()),
        }
    }
}

#[test]
fn a_fresh_run_reproduces_the_cached_one() {
    fresh_run_matches(EffectKind::BondWeakening, 1.0);
}

/// The swelling runs go through the swelling stage before loading
/// (`dem::swelling`), a path no other cached run takes.
#[test]
fn a_fresh_swelling_run_reproduces_the_cached_one() {
    fresh_run_matches(EffectKind::Swelling, 1.0 / 3.0);
}

#[test]
fn every_effect_has_surfaces_and_the_fits_are_close_to_the_runs() {
    let cache =
        SensitivityCache::read(&data_dir().join("discrepancy/model/sensitivity.json")).unwrap();
    for e in EffectKind::ALL {
        let s = cache.surfaces(e).expect("surfaces");
        let peak = s.surfaces[0].expect("max-load surface");
        // the fit's residual is at most the packing scatter's order (log)
        assert!(peak.residual_sd < 0.15, "{e}: {peak:?}");
    }
}
