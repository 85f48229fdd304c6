//! Host tests of the controller: start-up, fallback, faults, blob updates,
//! no-panic sweeps.

use super::*;
use crate::demo::BLOBS;
use crate::sensor::ScriptedSensor;

extern crate std;
use std::vec::Vec;

/// Relative agreement expected between two f32 evaluations of the same
/// formula that differ only in rounding (a few ulp).
const F32_RTOL: f32 = 1e-5;

fn close(a: f32, b: f32, rtol: f32) -> bool {
    (a - b).abs() <= rtol * a.abs().max(b.abs())
}

#[derive(Default)]
struct Drive(Vec<f32>);

impl DiscDrive for Drive {
    fn set_speed_limit_rpm(&mut self, rpm: f32) {
        self.0.push(rpm);
    }
}

fn controller() -> Controller {
    Controller::with_builtin(ControllerConfig::default())
        .expect("built-in set and defaults are valid")
}

#[test]
fn in_place_start_up_equals_by_value() {
    let by_value = controller();
    let mut c = Controller::unloaded();
    let mut scratch = CoefficientSet::empty();
    c.init_builtin(ControllerConfig::default(), &mut scratch)
        .expect("built-in set and defaults are valid");
    assert_eq!(scratch, builtin::paper());
    assert_eq!(c.predictor(), by_value.predictor());
    assert_eq!(c.fallback_rpm(), by_value.fallback_rpm());
    assert_eq!(c.source(), SetSource::Builtin);
    let mut d = Controller::unloaded();
    d.init(&builtin::paper(), ControllerConfig::default())
        .expect("valid");
    assert_eq!(d.predictor(), by_value.predictor());
    assert_eq!(d.source(), SetSource::Blob);
}

#[test]
fn unloaded_controller_stops_the_disc_on_every_reading() {
    let mut c = Controller::unloaded();
    for m in [f32::NAN, 5.0, 7.4, 12.0, 12.0, 12.0, 12.0, 18.9, 30.0] {
        let st = c.evaluate(m);
        assert!(st.fault_flag(), "reading {m}: {st:?}");
        assert_eq!(st.disc_speed_limit_rpm, 0.0);
    }
}

#[test]
fn failed_init_keeps_the_active_set_and_configuration() {
    let mut c = controller();
    let before = c.predictor().clone();
    let fallback = c.fallback_rpm();
    let mut bad = builtin::paper();
    bad.moisture_range_pct.min = 30.0;
    assert!(matches!(
        c.init(&bad, ControllerConfig::default()),
        Err(ControllerError::Coefficients(_))
    ));
    let unsafe_fallback = ControllerConfig {
        fallback_disc_speed_rpm: Some(fallback * 2.0),
        ..ControllerConfig::default()
    };
    assert!(matches!(
        c.init(&builtin::paper(), unsafe_fallback),
        Err(ControllerError::UnsafeFallback { .. })
    ));
    assert_eq!(c.predictor(), &before);
    assert_eq!(c.fallback_rpm(), fallback);
    assert_eq!(c.source(), SetSource::Builtin);
}

/// A controller past its power-up recovery window.
fn warmed_up(m: f32) -> Controller {
    let mut c = controller();
    for k in 0..c.monitor.config().recovery_samples {
        // Distinct values, so the warm-up cannot look stuck.
        c.evaluate(m + 0.01 * k as f32);
    }
    c
}

fn moisture_grid(c: &Controller, n: usize) -> impl Iterator<Item = f32> {
    let (lo, hi) = c.predictor().moisture_range_pct();
    (0..=n).map(move |i| lo + (hi - lo) * i as f32 / n as f32)
}

#[test]
fn the_fallback_is_the_smallest_limit_over_the_whole_moisture_range() {
    let c = controller();
    let g = ControllerConfig::default().geometry;
    let mut min = f32::INFINITY;
    for m in moisture_grid(&c, 1000) {
        let (p, sat) = c.predictor().predict_saturating(m, &g);
        assert!(
            !sat.moisture_clamped && !sat.geometry_clamped,
            "moisture {m}"
        );
        assert!(
            p.disc_speed_limit_rpm >= c.fallback_rpm(),
            "moisture {m}: {} rpm",
            p.disc_speed_limit_rpm
        );
        min = min.min(p.disc_speed_limit_rpm);
    }
    // The grid contains both ends, where the minimum of a linear set lies.
    assert_eq!(min, c.fallback_rpm());
}

/// A moisture model with a square term whose vertex lies inside the
/// range (convex, as `diagnose` can write): the smallest load, and so the
/// smallest safe disc speed, is at the vertex, below both ends'.
#[test]
fn the_fallback_of_a_convex_moisture_model_is_the_limit_at_its_vertex() {
    use fertibond_predictor::{CodedQuadratic, Term, TermCoefficient};
    let mut set = builtin::paper();
    let factors = [set.moisture_load.factors()[0].clone()];
    // loads 80 N and 76 N at the coded ends, 69.875 N at the vertex x = 0.125
    let (c0, c1, c2) = (70.0, -2.0, 8.0);
    let terms = [
        (Term::Intercept, c0),
        (Term::Linear(0), c1),
        (Term::Square(0), c2),
    ]
    .map(|(term, value)| TermCoefficient { term, value });
    set.moisture_load = CodedQuadratic::new(&factors, &terms).expect("a quadratic in M");
    let c = Controller::new(&set, ControllerConfig::default()).expect("a valid set");
    let g = ControllerConfig::default().geometry;
    let coding = factors[0].coding;
    let vertex = (coding.center - c1 / (2.0 * c2) * coding.half_range) as f32;
    let limit = |m: f32| {
        c.predictor()
            .predict_saturating(m, &g)
            .0
            .disc_speed_limit_rpm
    };
    let (lo, hi) = c.predictor().moisture_range_pct();
    assert!(lo < vertex && vertex < hi);
    assert!(limit(vertex) < limit(lo).min(limit(hi)) * (1.0 - 0.01));
    // the fallback is the limit at the vertex, and no moisture of the
    // range has a lower one
    assert!(
        close(c.fallback_rpm(), limit(vertex), F32_RTOL),
        "fallback {} rpm, limit at the vertex {vertex} %: {} rpm",
        c.fallback_rpm(),
        limit(vertex)
    );
    for m in moisture_grid(&c, 1000) {
        assert!(
            limit(m) >= c.fallback_rpm() * (1.0 - F32_RTOL),
            "moisture {m}: {} rpm below the fallback {} rpm",
            limit(m),
            c.fallback_rpm()
        );
    }
}

#[test]
fn an_operator_may_lower_the_fallback_but_not_raise_it() {
    let safe = controller().fallback_rpm();
    let with = |rpm| {
        Controller::with_builtin(ControllerConfig {
            fallback_disc_speed_rpm: Some(rpm),
            ..ControllerConfig::default()
        })
    };
    assert_eq!(with(0.5 * safe).map(|c| c.fallback_rpm()), Ok(0.5 * safe));
    assert_eq!(with(safe).map(|c| c.fallback_rpm()), Ok(safe));
    for bad in [safe * 1.001, f32::NAN, f32::INFINITY, 0.0, -10.0] {
        match with(bad) {
            Err(ControllerError::UnsafeFallback {
                configured_rpm,
                safe_max_rpm,
            }) => {
                assert!(configured_rpm.to_bits() == bad.to_bits());
                assert_eq!(safe_max_rpm, safe);
            }
            other => panic!("fallback {bad}: {other:?}"),
        }
    }
}

#[test]
fn bad_geometry_and_monitor_settings_are_rejected_with_the_value() {
    let radius = |r| ControllerConfig {
        geometry: SpreaderGeometry {
            vane_entry_radius_m: r,
            safety_factor: 1.5,
        },
        ..ControllerConfig::default()
    };
    match Controller::with_builtin(radius(5.0)) {
        Err(ControllerError::Geometry(Error::OutOfRange { value, .. })) => {
            assert_eq!(value, 5.0)
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        Controller::with_builtin(radius(f32::NAN)),
        Err(ControllerError::Geometry(Error::NonFinite(_)))
    ));
    let monitor = ControllerConfig {
        monitor: MonitorConfig {
            stuck_samples: 0,
            ..MonitorConfig::default()
        },
        ..ControllerConfig::default()
    };
    assert!(matches!(
        Controller::with_builtin(monitor),
        Err(ControllerError::Monitor(InvalidMonitorConfig {
            field: "stuck_samples",
            ..
        }))
    ));
}

#[test]
fn a_trusted_reading_commands_the_predicted_limit() {
    let mut c = warmed_up(12.0);
    let g = ControllerConfig::default().geometry;
    let mut drive = Drive::default();
    for m in [8.0f32, 10.5, 12.0, 15.5, 18.0] {
        let st = c.step(&mut ScriptedSensor::new(&[m]), &mut drive);
        let expected = c.predictor().predict(m, &g).expect("feasible moisture");
        assert_eq!(st.fault, None, "moisture {m}");
        assert!(!st.fault_flag());
        assert_eq!(st.prediction, Some(expected));
        assert_eq!(st.disc_speed_limit_rpm, expected.disc_speed_limit_rpm);
        assert_eq!(drive.0.last().copied(), Some(expected.disc_speed_limit_rpm));
        assert!(!st.parameters_clamped);
    }
    // Wetter pellets are weaker (Eq. 12 slope < 0): the limit falls.
    let limits: Vec<f32> = moisture_grid(&c, 50)
        .map(|m| {
            c.predictor()
                .predict_saturating(m, &g)
                .0
                .disc_speed_limit_rpm
        })
        .collect();
    assert!(limits.windows(2).all(|w| w[1] < w[0]), "{limits:?}");
}

#[test]
fn every_sensor_fault_commands_the_fallback_and_raises_the_flag() {
    for bad in [
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        7.3,
        19.0,
        -1.0,
        1e30,
    ] {
        let mut c = warmed_up(12.0);
        let mut drive = Drive::default();
        let st = c.step(&mut ScriptedSensor::new(&[bad]), &mut drive);
        assert!(st.fault_flag(), "reading {bad}");
        assert!(
            matches!(st.fault, Some(Fault::Sensor(_))),
            "reading {bad}: {:?}",
            st.fault
        );
        assert_eq!(st.disc_speed_limit_rpm, c.fallback_rpm());
        assert_eq!(drive.0, [c.fallback_rpm()]);
        assert_eq!(st.prediction, None);
    }
    // A frozen value: stuck after `stuck_samples` identical readings.
    let mut c = warmed_up(12.0);
    let n = c.monitor.config().stuck_samples;
    let mut last = None;
    for _ in 0..n {
        last = Some(c.evaluate(13.3));
    }
    let st = last.expect("n >= 2");
    assert!(
        matches!(st.fault, Some(Fault::Sensor(SensorFault::Stuck { samples, .. })) if samples == n)
    );
    assert_eq!(st.disc_speed_limit_rpm, c.fallback_rpm());
}

#[test]
fn the_wet_end_beyond_the_inverse_keeps_a_valid_disc_limit() {
    let mut c = warmed_up(17.0);
    let g = ControllerConfig::default().geometry;
    let (_, hi) = c.predictor().moisture_range_pct();
    assert!(matches!(
        c.predictor().predict(hi, &g),
        Err(Error::Infeasible { .. })
    ));
    let st = c.evaluate(hi);
    assert_eq!(st.fault, None);
    assert!(st.parameters_clamped);
    // The disc limit depends on the load only: the saturating chain's
    // limit at the unclamped load (the fallback is exactly this one).
    assert_eq!(st.disc_speed_limit_rpm, c.fallback_rpm());
    // Continuous across the feasibility edge: a fine moisture scan
    // shows no jump larger than the smooth slope allows.
    let mut prev: Option<f32> = None;
    let mut m = 17.5f32;
    while m <= hi {
        let rpm = c.evaluate(m).disc_speed_limit_rpm;
        if let Some(p) = prev {
            assert!((rpm - p).abs() < 0.5, "jump at {m} %: {p} -> {rpm} rpm");
        }
        prev = Some(rpm);
        m += 0.01;
    }
}

#[test]
fn every_single_bit_flip_of_the_blob_is_rejected_and_the_set_kept() {
    let mut scratch = builtin::paper();
    let mut c = controller();
    let g = ControllerConfig::default().geometry;
    let before = c.predictor().predict(12.0, &g);
    let mut blob = BLOBS.paper.to_vec();
    for bit in 0..blob.len() * 8 {
        blob[bit / 8] ^= 1 << (bit % 8);
        assert!(
            c.load_coefficients(&blob, &mut scratch).is_err(),
            "bit {bit} flipped was accepted"
        );
        blob[bit / 8] ^= 1 << (bit % 8);
    }
    assert_eq!(c.source(), SetSource::Builtin);
    assert_eq!(c.predictor().predict(12.0, &g), before);
    assert!(c.load_coefficients(BLOBS.invalid, &mut scratch).is_err());
    assert!(c.load_coefficients(&[], &mut scratch).is_err());
    assert_eq!(c.source(), SetSource::Builtin);
}

#[test]
fn a_valid_blob_is_installed_and_changes_the_limit_as_hertz_says() {
    let mut scratch = builtin::paper();
    let mut c = controller();
    let g = ControllerConfig::default().geometry;
    let paper = c.predictor().predict(12.0, &g).expect("feasible");
    c.load_coefficients(BLOBS.paper, &mut scratch)
        .expect("the paper blob is valid");
    assert_eq!(c.source(), SetSource::Blob);
    assert_eq!(
        c.predictor().predict(12.0, &g),
        Ok(paper),
        "blob of the built-in set"
    );
    c.load_coefficients(BLOBS.field, &mut scratch)
        .expect("the field blob is valid");
    let field = c.predictor().predict(12.0, &g).expect("feasible");
    // v_c = K F^(5/6) with K ∝ m^(-1/2): a 10 % heavier pellet at the
    // same crushing load is 1.1^(-1/2) slower, and so is the disc.
    let ratio = 1.1f32.powf(-0.5);
    assert_eq!(field.max_load_n, paper.max_load_n);
    assert!(close(
        field.impact_speed_limit_m_per_s,
        paper.impact_speed_limit_m_per_s * ratio,
        F32_RTOL
    ));
    assert!(close(
        field.disc_speed_limit_rpm,
        paper.disc_speed_limit_rpm * ratio,
        F32_RTOL
    ));
    assert!(close(
        c.fallback_rpm(),
        controller().fallback_rpm() * ratio,
        F32_RTOL
    ));
}

/// A small deterministic generator (xorshift32) for the no-panic sweeps.
fn xorshift(state: &mut u32) -> u32 {
    *state ^= *state << 13;
    *state ^= *state >> 17;
    *state ^= *state << 5;
    *state
}

#[test]
fn any_f32_reading_gives_a_positive_finite_command_and_never_panics() {
    let mut c = warmed_up(12.0);
    let (lo, hi) = c.predictor().moisture_range_pct();
    let mut state = 0x1234_5678;
    let special = [
        f32::NAN,
        -f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        0.0,
        -0.0,
        f32::MIN_POSITIVE,
        f32::MAX,
        f32::MIN,
        lo,
        hi,
    ];
    for k in 0..200_000u32 {
        let x = match special.get(k as usize) {
            Some(&x) => x,
            // Alternate raw bit patterns with plausible readings, so the
            // monitor also leaves its faults and runs the predictor.
            None if k % 2 == 0 => f32::from_bits(xorshift(&mut state)),
            None => lo + (hi - lo) * (xorshift(&mut state) as f32 / u32::MAX as f32),
        };
        let st = c.evaluate(x);
        assert!(
            st.disc_speed_limit_rpm.is_finite() && st.disc_speed_limit_rpm > 0.0,
            "reading {x:e}: {st:?}"
        );
        assert!(st.disc_speed_limit_rpm >= c.fallback_rpm(), "reading {x:e}");
        assert_eq!(st.fault.is_some(), st.prediction.is_none(), "reading {x:e}");
        if !(x >= lo && x <= hi) {
            assert!(st.fault_flag(), "implausible reading {x:e} was trusted");
        }
    }
}

#[test]
fn arbitrary_bytes_and_every_truncation_are_rejected_without_panic() {
    let mut scratch = builtin::paper();
    let mut c = controller();
    let mut state = 0x9E37_79B9;
    for _ in 0..2_000 {
        let len = (xorshift(&mut state) % 1200) as usize;
        let bytes: Vec<u8> = (0..len).map(|_| xorshift(&mut state) as u8).collect();
        assert!(c.load_coefficients(&bytes, &mut scratch).is_err());
    }
    // Random payloads behind a valid header and under a correct CRC-32,
    // so the postcard decoder and the validation see garbage too.
    let header = &BLOBS.paper[..12];
    for _ in 0..2_000 {
        let mut bytes = header.to_vec();
        bytes.extend((0..BLOBS.paper.len() - 16).map(|_| xorshift(&mut state) as u8));
        let crc = fertibond_predictor::crc32(&bytes);
        bytes.extend_from_slice(&crc.to_le_bytes());
        assert_eq!(bytes.len(), BLOBS.paper.len());
        match c.load_coefficients(&bytes, &mut scratch) {
            Err(ControllerError::Coefficients(Error::Blob(
                fertibond_predictor::BlobError::Crc { .. },
            ))) => {
                panic!("the CRC was meant to match: the decoder was not reached")
            }
            Err(_) => {}
            Ok(()) => panic!("random payload accepted"),
        }
    }
    for n in 0..BLOBS.paper.len() {
        assert!(
            c.load_coefficients(&BLOBS.paper[..n], &mut scratch)
                .is_err(),
            "truncated to {n} bytes"
        );
    }
    assert_eq!(c.source(), SetSource::Builtin);
}

#[test]
fn the_lower_bound_basis_commands_the_conservative_limit_and_a_fallback_below_it() {
    let config = ControllerConfig {
        limit_basis: LimitBasis::LowerBound(Confidence::P95),
        ..ControllerConfig::default()
    };
    let mut c = Controller::with_builtin(config).expect("the paper set has intervals");
    let point = controller();
    assert!(c.fallback_rpm() < point.fallback_rpm());
    let g = config.geometry;
    for _ in 0..3 {
        c.evaluate(12.0);
    }
    let (lo, hi) = c.predictor().moisture_range_pct();
    for k in 0..=200 {
        let m = lo + (hi - lo) * k as f32 / 200.0;
        let st = c.evaluate(m);
        assert!(!st.fault_flag(), "{m}: {st:?}");
        let want = c
            .predictor()
            .conservative_disc_limit_rpm(m, &g, Confidence::P95)
            .expect("in range");
        assert_eq!(st.disc_speed_limit_rpm, want);
        let p = st.prediction.expect("a prediction");
        assert!(want < p.disc_speed_limit_rpm);
        assert!(c.fallback_rpm() <= want, "{m}: fallback above the limit");
    }
    assert_eq!(c.limit_basis(), LimitBasis::LowerBound(Confidence::P95));
    // a set without intervals cannot give the limit: refused, kept
    let before = c.predictor().clone();
    let mut scratch = CoefficientSet::empty();
    assert!(matches!(
        c.load_coefficients(BLOBS.paper_format1, &mut scratch),
        Err(ControllerError::Coefficients(Error::NoUncertainty(_)))
    ));
    assert_eq!(c.predictor(), &before);
    // ... but a controller on the predicted load takes it
    let mut d = controller();
    d.load_coefficients(BLOBS.paper_format1, &mut scratch)
        .expect("format 1 still reads");
    assert_eq!(d.source(), SetSource::Blob);
}
