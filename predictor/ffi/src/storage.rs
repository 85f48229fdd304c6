//! The caller-owned storage behind [`crate::FbPredictor`] and
//! [`crate::FbScratch`]: the only unsafe code of the crate.
//!
//! C allocates the storage (a `static`, typically) as an opaque, 8-byte
//! aligned block of words; Rust keeps a [`Predictor`] (or a
//! [`CoefficientSet`]) in it. Before [`init_predictor`] / [`init_scratch`]
//! has written a valid value, the words are not a valid Rust value (a
//! zeroed `static` is not a valid `Predictor` in general: its enum fields
//! must hold a known discriminant), so every access first checks the
//! `state` word, which only the init functions set to [`INITIALIZED`].
//! Zeroed storage (a C `static`) reads as uninitialized; so does storage
//! whose `state` holds anything else, except with probability 2⁻³² for
//! uninitialized (garbage) stack memory, which the C API forbids.

use core::mem::{align_of, size_of};

use fertibond_predictor::{CoefficientSet, Predictor};

use crate::{FbPredictor, FbScratch, FB_PREDICTOR_WORDS, FB_SCRATCH_WORDS};

/// The `state` word of storage holding a valid value ("FBok").
pub(crate) const INITIALIZED: u32 = 0x6B6F_4246;

// The storage must hold the values on every target the crate builds for.
const _: () = assert!(size_of::<Predictor>() <= 8 * FB_PREDICTOR_WORDS);
const _: () = assert!(align_of::<Predictor>() <= 8);
const _: () = assert!(size_of::<CoefficientSet>() <= 8 * FB_SCRATCH_WORDS);
const _: () = assert!(align_of::<CoefficientSet>() <= 8);

/// Writes [`Predictor::unloaded`] into `p`'s storage and marks it
/// initialized.
pub(crate) fn init_predictor(p: &mut FbPredictor) {
    const UNLOADED: Predictor = Predictor::unloaded();
    let dst = p.storage.as_mut_ptr().cast::<Predictor>();
    // SAFETY: `dst` points to `8 * FB_PREDICTOR_WORDS` bytes owned by `p`
    // (borrowed mutably, so not aliased), aligned to 8 (an array of u64),
    // which the asserts above show hold a `Predictor` at its alignment.
    // `write` does not read or drop the old contents (possibly not a valid
    // `Predictor`; `Predictor` has no drop glue anyway).
    unsafe { dst.write(UNLOADED) };
    p.state = INITIALIZED;
}

/// The predictor in `p`'s storage, if [`init_predictor`] ran on it.
pub(crate) fn predictor(p: &FbPredictor) -> Option<&Predictor> {
    if p.state != INITIALIZED {
        return None;
    }
    let src = p.storage.as_ptr().cast::<Predictor>();
    // SAFETY: `state == INITIALIZED` only after `init_predictor` wrote a
    // valid `Predictor` there, and every later write goes through
    // `predictor_mut`, which keeps it valid (safe Rust on `&mut
    // Predictor`). Size and alignment: see `init_predictor`. The returned
    // borrow is tied to the shared borrow of `p`.
    Some(unsafe { &*src })
}

/// The predictor in `p`'s storage, mutably, if [`init_predictor`] ran on
/// it.
pub(crate) fn predictor_mut(p: &mut FbPredictor) -> Option<&mut Predictor> {
    if p.state != INITIALIZED {
        return None;
    }
    let dst = p.storage.as_mut_ptr().cast::<Predictor>();
    // SAFETY: as in `predictor`; the borrow is tied to the unique borrow
    // of `p`, so it is not aliased.
    Some(unsafe { &mut *dst })
}

/// Writes [`CoefficientSet::empty`] into `s`'s storage (if not yet
/// initialized) and returns the set.
pub(crate) fn scratch_set(s: &mut FbScratch) -> &mut CoefficientSet {
    const EMPTY: CoefficientSet = CoefficientSet::empty();
    let dst = s.storage.as_mut_ptr().cast::<CoefficientSet>();
    if s.state != INITIALIZED {
        // SAFETY: as in `init_predictor`, for `CoefficientSet` in
        // `8 * FB_SCRATCH_WORDS` bytes (asserted above); `write` neither
        // reads nor drops the old bytes.
        unsafe { dst.write(EMPTY) };
        s.state = INITIALIZED;
    }
    // SAFETY: the storage now holds a valid `CoefficientSet` (written
    // above, or earlier and kept valid by safe Rust through this same
    // function); the borrow is tied to the unique borrow of `s`.
    unsafe { &mut *dst }
}
