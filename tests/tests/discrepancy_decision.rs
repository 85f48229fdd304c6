//! The diagnosis's decision on data that differ from the model in ways no
//! library effect explains: offsets (another batch, machine or packing
//! ensemble), a moisture law that does not change inside the measured
//! range, a pattern no effect makes, and candidates the measured responses
//! cannot tell apart.
//!
//! The files are `synth` no-effect (or bond-weakening) files of the
//! committed cache, changed after the fact as stated in each test.

use fertibond::discrepancy::diagnose::{diagnose, Diagnosis, Options, SHARE_MIN, STRUCTURE_ALPHA};
use fertibond::discrepancy::model::Model;
use fertibond::discrepancy::sensitivity::{Response, NR};
use fertibond::discrepancy::synth::{generate, to_csv, CurveColumns, SynthRow, SynthSpec};
use fertibond::effects::EffectKind;
use fertibond::measured::MeasuredSet;
use fertibond_validation::data_dir;

fn model() -> Model {
    Model::load(&data_dir().join("discrepancy/model")).expect("model dir")
}

/// The rows of a `synth` file (20 replicates, curve features).
fn rows(m: &Model, effect: Option<EffectKind>, seed: u64) -> Vec<SynthRow> {
    let spec = SynthSpec {
        effect,
        strength: 1.0,
        seed,
        replicates: 20,
    };
    generate(m, &spec).expect("synth").0
}

/// Reads rows back as a user's file and diagnoses them.
fn diagnose_rows(m: &Model, rows: &[SynthRow], seed: u64) -> Diagnosis {
    let d = MeasuredSet::parse(
        &to_csv(rows, &CurveColumns::Features),
        std::path::Path::new("t"),
    )
    .expect("parse");
    diagnose(
        &d,
        m,
        &Options {
            seed,
            ..Options::default()
        },
    )
}

/// Scatter seeds of the no-effect files (used by no other test).
const SEEDS: [u64; 5] = [301, 302, 303, 304, 305];

/// Largest offsets put on the files (fraction; the issue's +-8 % on the
/// load), per response.
const OFFSETS: [f64; NR] = [0.08, -0.05, 0.08, 0.03, -0.03];

/// A recovered offset must lie within this many standard deviations of the
/// file's mean log residual, `sqrt(packing_sd^2 + noise_sd^2 / n)`-scaled
/// over the file's `n` samples: the file's samples come from the cache's
/// packings (their scatter, `packing_sd`, is not noise the offset can see
/// through), plus the measurement noise.
const OFFSET_SDS: f64 = 3.0;

#[test]
fn offsets_alone_are_no_effect_and_are_recovered() {
    let m = model();
    for (i, &seed) in SEEDS.iter().enumerate() {
        // the sign pattern alternates with the seed, so both signs are seen
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        let mut r = rows(&m, None, seed);
        for row in &mut r {
            for (k, y) in row.y.iter_mut().enumerate() {
                if let Some(v) = y {
                    let f = 1.0 + sign * OFFSETS[k];
                    *v = if Response::ALL[k].from_curve() {
                        (*v * f).min(1.0)
                    } else {
                        *v * f
                    };
                }
            }
        }
        let d = diagnose_rows(&m, &r, seed);
        assert_eq!(d.effect, "none", "seed {seed}: {}", d.reason);
        let n = r.len() as f64;
        for o in &d.offsets {
            let resp = Response::ALL
                .iter()
                .find(|x| x.column() == o.response)
                .expect("response");
            let k = resp.index();
            if resp.from_curve() {
                // capped at 1: the offset of a ratio near 1 is not a plain factor
                continue;
            }
            let psd = m.cache.packing_sd[k].unwrap_or(0.0);
            let nsd = d
                .noise
                .iter()
                .find(|x| x.0 == o.response)
                .and_then(|x| x.1)
                .unwrap_or(0.0);
            let tol = OFFSET_SDS * (psd * psd + nsd * nsd).sqrt() / n.sqrt();
            let err = (1.0 + o.estimate).ln() - (1.0 + sign * OFFSETS[k]).ln();
            assert!(
                err.abs() <= tol,
                "seed {seed}: {} offset {:.4} against {:.4} (tolerance {tol:.4} in log)",
                o.response,
                o.estimate,
                sign * OFFSETS[k]
            );
        }
    }
}

/// Magnitude of the flat law (the same at every moisture).
const FLAT_MAGNITUDE: f64 = 0.5;

/// An effect at one magnitude at every measured moisture moves every
/// response by a constant factor: the data cannot tell it from an offset,
/// so no effect is named. The factors are the cached bond-weakening
/// surfaces at [`FLAT_MAGNITUDE`] (max load -42 %).
#[test]
fn a_moisture_law_flat_across_the_measured_range_is_an_offset() {
    let m = model();
    let s = m
        .cache
        .surfaces(EffectKind::BondWeakening)
        .expect("surfaces");
    for &seed in &SEEDS {
        let mut r = rows(&m, None, seed);
        for row in &mut r {
            for (k, y) in row.y.iter_mut().enumerate() {
                if let (Some(v), Some(sk)) = (y.as_mut(), s.surfaces[k]) {
                    *v = (*v * sk.eval(FLAT_MAGNITUDE).exp()).min(
                        if Response::ALL[k].from_curve() {
                            1.0
                        } else {
                            f64::INFINITY
                        },
                    );
                }
            }
        }
        let d = diagnose_rows(&m, &r, seed);
        assert_eq!(d.effect, "none", "seed {seed}: {}", d.reason);
        let load = &d.offsets[0];
        assert!(
            load.estimate < -0.3,
            "seed {seed}: load offset {}",
            load.estimate
        );
    }
}

/// Size of the zigzag put on the max load: `+ZIGZAG` at 10.7, 13.9 and
/// 17.0 %, nothing at the other moistures. No monotone moisture law of any
/// library effect follows it. (A single bump, +12 % over 12.4-15.3 %, is
/// not always refused: `rate`, whose max-load surface peaks at `m` = 0.76,
/// explains 82 % of it on scatter seed 302 and is then named with its
/// lack of fit reported; docs/DISCREPANCY.md.)
const ZIGZAG: f64 = 0.08;

#[test]
fn a_pattern_no_effect_makes_is_unexplained() {
    let m = model();
    for &seed in &SEEDS[..3] {
        let mut r = rows(&m, None, seed);
        for row in &mut r {
            let up = [10.7, 13.9, 17.0]
                .iter()
                .any(|w| (row.moisture_pct - w).abs() < 0.05);
            if up {
                if let Some(v) = row.y[0].as_mut() {
                    *v *= 1.0 + ZIGZAG;
                }
            }
        }
        let d = diagnose_rows(&m, &r, seed);
        assert_eq!(d.effect, "unexplained", "seed {seed}: {}", d.reason);
        assert!(d.mapping.is_none());
        // the structure is reported: the offsets fail their lack of fit
        let lof = d
            .lack_of_fit
            .iter()
            .find(|l| l.model == "none")
            .expect("the offsets' lack of fit");
        assert!(lof.p_value < STRUCTURE_ALPHA, "seed {seed}: {lof:?}");
        // and no candidate explains most of it
        let best = &d.candidates[0];
        assert!(best.share_explained < SHARE_MIN, "seed {seed}: {best:?}");
    }
}

/// With the max load alone, bond weakening and pre-damage both lower the
/// load along moisture in nearly the same way; the other responses tell
/// them apart (bond weakening lowers the displacement at the peak, pre-
/// damage raises it). The diagnosis must not pick one: `undetermined`,
/// naming a response it did not see as the measurement that separates them.
#[test]
fn tied_candidates_are_undetermined_and_a_separating_measurement_is_named() {
    let m = model();
    for &seed in &[11u64, 12, 13] {
        let mut r = rows(&m, Some(EffectKind::BondWeakening), seed);
        for row in &mut r {
            for y in row.y.iter_mut().skip(1) {
                *y = None;
            }
        }
        let d = diagnose_rows(&m, &r, seed);
        assert_eq!(d.effect, "undetermined", "seed {seed}: {}", d.reason);
        assert!(
            d.tied.iter().any(|t| t == "bond_weakening"),
            "seed {seed}: {:?}",
            d.tied
        );
        let sep = d.separating_measurement.as_deref().unwrap_or("");
        assert!(
            Response::ALL[1..]
                .iter()
                .any(|x| sep.starts_with(x.column())),
            "seed {seed}: {sep}"
        );
    }
}
