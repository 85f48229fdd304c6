//! The firmware-facing surface of `fertibond-predictor`, exported so that
//! LTO keeps exactly what a spreader controller links (see `Cargo.toml`).
//!
//! `CoefficientSet::to_blob` is deliberately not exported: it is host-side
//! (the firmware only reads blobs), and postcard's varint encoder keeps slice
//! bounds checks that cannot fire (the index is below the varint's maximum
//! length) but that LLVM does not remove, so the check would flag them.
#![no_std]

use fertibond_predictor::{builtin, CoefficientSet, Prediction, Predictor, SpreaderGeometry};

/// Only reachable if some exported path can panic; the check then finds the
/// `core::panicking` symbols that lead here.
#[panic_handler]
fn on_panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}

/// Compiles the built-in set.
#[no_mangle]
pub extern "C" fn fbnp_new(out: &mut Option<Predictor>) -> bool {
    *out = Predictor::new(&builtin::paper()).ok();
    out.is_some()
}

/// Decodes, validates and compiles the first `len` bytes of a flash page.
#[no_mangle]
pub extern "C" fn fbnp_load(
    ptr: &[u8; 4096],
    len: usize,
    set: &mut Option<CoefficientSet>,
    out: &mut Option<Predictor>,
) -> bool {
    *set = ptr
        .get(..len)
        .and_then(|b| CoefficientSet::from_blob(b).ok());
    *out = set.as_ref().and_then(|s| Predictor::new(s).ok());
    out.is_some()
}

/// Loads a blob through caller-owned scratch storage (the low-stack path).
#[no_mangle]
pub extern "C" fn fbnp_load_into(
    page: &[u8; 4096],
    len: usize,
    scratch: &mut CoefficientSet,
    out: &mut Option<Predictor>,
) -> bool {
    *out = page
        .get(..len)
        .and_then(|b| Predictor::from_blob_into(b, scratch).ok());
    out.is_some()
}

/// The strict chain.
#[no_mangle]
pub extern "C" fn fbnp_predict(
    p: &Predictor,
    moisture: f32,
    radius: f32,
    safety: f32,
    out: &mut Prediction,
) -> bool {
    let g = SpreaderGeometry {
        vane_entry_radius_m: radius,
        safety_factor: safety,
    };
    match p.predict(moisture, &g) {
        Ok(v) => {
            *out = v;
            true
        }
        Err(_) => false,
    }
}

/// The saturating chain.
#[no_mangle]
pub extern "C" fn fbnp_predict_saturating(
    p: &Predictor,
    moisture: f32,
    radius: f32,
    safety: f32,
    out: &mut Prediction,
) -> bool {
    let g = SpreaderGeometry {
        vane_entry_radius_m: radius,
        safety_factor: safety,
    };
    let (v, s) = p.predict_saturating(moisture, &g);
    *out = v;
    s.any()
}
