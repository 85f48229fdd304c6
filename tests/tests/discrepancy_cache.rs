//! The committed sensitivity cache matches a fresh DEM regeneration of a
//! slice of it (one effect run; the DEM engine is deterministic, so any
//! difference means the engine changed and the cache must be rebuilt with
//! `fertibond synth --build-cache data/discrepancy/model`).

use fertibond::discrepancy::campaign::{run_one, Response, SensitivityCache};
use fertibond::effects::EffectKind;
use fertibond_validation::data_dir;

/// Relative tolerance: round-off only (the engine is bitwise deterministic).
const TOL: f64 = 1e-9;

#[test]
fn a_fresh_run_reproduces_the_cached_one() {
    let cache =
        SensitivityCache::read(&data_dir().join("discrepancy/model/sensitivity.json")).unwrap();
    let stored = cache
        .runs
        .iter()
        .find(|r| r.effect == Some(EffectKind::BondWeakening) && r.magnitude == 1.0)
        .expect("a bond_weakening run at magnitude 1 in the cache");
    let fresh = run_one(&cache.spec, (stored.effect, stored.magnitude, stored.seed)).unwrap();
    for r in Response::ALL {
        match (stored.get(r), fresh.get(r)) {
            (Some(a), Some(b)) => assert!(
                (a / b - 1.0).abs() < TOL,
                "{}: cached {a}, fresh {b}: rebuild the cache",
                r.column()
            ),
            (a, b) => assert_eq!(a.is_some(), b.is_some(), "{}", r.column()),
        }
    }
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
