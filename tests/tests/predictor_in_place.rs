//! The in-place APIs (for firmware with a small stack) give exactly what the
//! by-value ones give: `builtin::paper_into`, `Predictor::compile_into`,
//! `Predictor::compile_blob_into`, `Predictor::set_mode`,
//! `Predictor::copy_from`, and an
//! `unloaded` predictor rejects every moisture.

use fertibond_predictor::{
    builtin, CoefficientSet, Error, InverseMode, Predictor, ReferencePredictor, SpreaderGeometry,
    MAX_BLOB_LEN,
};

fn blob(set: &CoefficientSet) -> Vec<u8> {
    let mut buf = vec![0u8; MAX_BLOB_LEN];
    let n = set.to_blob(&mut buf).expect("fits");
    buf.truncate(n);
    buf
}

const GEOMETRY: SpreaderGeometry = SpreaderGeometry {
    vane_entry_radius_m: 0.1,
    safety_factor: 1.5,
};

/// A set unlike the paper's in every block, so that a stale field left over
/// from a previous compile would show.
fn other_set() -> CoefficientSet {
    let mut s = builtin::paper();
    s.name.clear();
    s.name.push_str("other").expect("fits");
    s.pellet.density_kg_per_m3 *= 1.1;
    s.fixed_c_pa = 2.5e7;
    s.inverse.anchor_coded = [0.2, -0.1, 0.3, 0.0];
    s.inverse.default_mode = InverseMode::Table9;
    s.geometry_limits.entry_radius_m.max = 0.5;
    s.table.pop();
    s.table.pop();
    s.table.pop();
    // Still spans the range: end at the old last knot's moisture.
    let last = *builtin::paper().table.last().expect("knots");
    s.table.push(last).expect("capacity");
    s
}

#[test]
fn paper_into_equals_paper_whatever_was_there() {
    let mut out = CoefficientSet::empty();
    builtin::paper_into(&mut out);
    assert_eq!(out, builtin::paper());
    let mut out = other_set();
    builtin::paper_into(&mut out);
    assert_eq!(out, builtin::paper());
}

#[test]
fn empty_set_is_rejected() {
    assert!(matches!(
        Predictor::new(&CoefficientSet::empty()),
        Err(Error::InvalidModel(_))
    ));
}

#[test]
fn compile_into_equals_new_over_a_previous_set() {
    for set in [builtin::paper(), other_set()] {
        let expected = Predictor::new(&set).expect("valid set");
        let mut p = Predictor::unloaded();
        p.compile_into(&set).expect("valid set");
        assert_eq!(p, expected);
        // Over a predictor compiled from a different set.
        let mut q = Predictor::new(&other_set()).expect("valid");
        q.compile_into(&set).expect("valid set");
        assert_eq!(q, expected);
        let mut r = ReferencePredictor::new(&builtin::paper()).expect("valid");
        r.compile_into(&set).expect("valid set");
        assert_eq!(r, ReferencePredictor::new(&set).expect("valid"));
    }
}

#[test]
fn compile_into_reports_the_same_errors_as_new() {
    let mut bad = builtin::paper();
    bad.moisture_range_pct.min = 30.0;
    let mut p = Predictor::unloaded();
    assert_eq!(p.compile_into(&bad), Predictor::new(&bad).map(|_| ()));
    assert!(p.compile_into(&bad).is_err());
    let mut bad = builtin::paper();
    bad.fixed_c_pa = f64::NAN;
    assert_eq!(p.compile_into(&bad), Predictor::new(&bad).map(|_| ()));
    assert!(p.compile_into(&bad).is_err());
}

#[test]
fn compile_blob_into_equals_from_blob_into_and_rejects_corruption() {
    for set in [builtin::paper(), other_set()] {
        let b = blob(&set);
        let mut scratch = CoefficientSet::empty();
        let expected = Predictor::from_blob_into(&b, &mut scratch).expect("valid blob");
        let mut scratch = CoefficientSet::empty();
        let mut p = Predictor::unloaded();
        p.compile_blob_into(&b, &mut scratch).expect("valid blob");
        assert_eq!(p, expected);
        assert_eq!(scratch, set);
        // Every bit flip in the header and the first payload bytes fails.
        for byte in 0..40 {
            for bit in 0..8 {
                let mut c = b.clone();
                c[byte] ^= 1 << bit;
                let r = p.compile_blob_into(&c, &mut scratch);
                assert!(r.is_err(), "flip of byte {byte} bit {bit} accepted");
                assert_eq!(
                    r,
                    Predictor::from_blob_into(&c, &mut CoefficientSet::empty()).map(|_| ())
                );
            }
        }
    }
}

#[test]
fn unloaded_rejects_every_moisture() {
    let p = Predictor::unloaded();
    for m in [-1e30f32, 0.0, 7.4, 12.0, 18.9, 1e30] {
        assert!(matches!(
            p.predict(m, &GEOMETRY),
            Err(Error::OutOfRange { .. })
        ));
        assert!(p.max_load_n(m).is_err());
        let (pred, _) = p.predict_saturating(m, &GEOMETRY);
        assert_eq!(pred.disc_speed_limit_rpm, 0.0);
    }
    for m in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert!(matches!(p.predict(m, &GEOMETRY), Err(Error::NonFinite(_))));
    }
}

#[test]
fn copy_from_copies_everything() {
    let p = Predictor::new(&other_set()).expect("valid");
    let mut q = Predictor::new(&builtin::paper()).expect("valid");
    q.set_mode(InverseMode::Table9).expect("table");
    assert_ne!(q, p);
    q.copy_from(&p);
    assert_eq!(q, p);
    let mut u = ReferencePredictor::unloaded();
    let r = ReferencePredictor::new(&other_set()).expect("valid");
    u.copy_from(&r);
    assert_eq!(u, r);
}

#[test]
fn set_mode_equals_with_mode() {
    let p = Predictor::new(&builtin::paper()).expect("valid");
    let mut q = p.clone();
    q.set_mode(InverseMode::Table9).expect("paper has a table");
    assert_eq!(q, p.clone().with_mode(InverseMode::Table9).expect("table"));
    let mut no_table = builtin::paper();
    no_table.table.clear();
    let mut r = Predictor::new(&no_table).expect("valid without a table");
    assert!(r.set_mode(InverseMode::Table9).is_err());
    assert_eq!(r.mode(), InverseMode::MinimumDistance);
}
