//! # fertibond-predictor-ffi
//!
//! The C ABI of [`fertibond_predictor`], for spreader firmware written in C
//! or C++: a `staticlib` (`libfertibond_predictor_ffi.a`) and its header
//! `include/fertibond_predictor.h`, generated from this file by cbindgen
//! (`tests/header.rs` regenerates it and fails when the committed header
//! differs: the drift check `cargo test` runs in CI).
//!
//! ## Use
//!
//! ```c
//! static FbPredictor active, candidate;   /* caller-owned storage */
//! static FbScratch scratch;               /* the blob decoder's workspace */
//! fb_init(&active);
//! fb_load_builtin(&active, &scratch);     /* or fb_load_blob(&active, &scratch, bytes, len) */
//! FbGeometry g = { 0.10f, 1.5f };
//! float rpm;
//! FbStatus s = fb_disc_limit_rpm(&active, 12.4f, &g, &rpm);
//! if (s != FB_OK) puts(fb_status_message(s));
//! ```
//!
//! - **Storage.** [`FbPredictor`] (a compiled predictor) and [`FbScratch`]
//!   (a decoded coefficient set) are opaque blocks of
//!   [`FB_PREDICTOR_WORDS`] / [`FB_SCRATCH_WORDS`] 64-bit words that the
//!   caller owns, typically as `static`s. Zeroed storage (a C `static`)
//!   reads as "not initialized": [`fb_init`] must run on an `FbPredictor`
//!   once; an `FbScratch` initializes itself on first use. Never pass
//!   uninitialized stack memory.
//! - **Loading.** [`fb_load_builtin`] compiles the built-in paper set,
//!   [`fb_load_blob`] a coefficient blob (formats 1 and 2, CRC-checked).
//!   On failure the predictor is left unloaded (every prediction then
//!   returns [`FbStatus::FbErrNotLoaded`]): load updates into a second
//!   `FbPredictor` and switch pointers only on [`FbStatus::FbOk`].
//! - **Evaluating.** [`fb_predict`] (the whole chain), [`fb_disc_limit_rpm`],
//!   [`fb_conservative_disc_limit_rpm`] (the limit at the lower bound of
//!   the crushing load) and [`fb_predict_bounds`] (prediction bounds at a
//!   [`FbConfidence`] level). [`fb_set_mode`] picks the inverse rule.
//! - **Errors.** Every function returns an [`FbStatus`] (an `int32_t`;
//!   `FB_OK` is 0); [`fb_status_message`] gives its text. The out
//!   parameters are written only on `FB_OK`.
//!
//! ## Guarantees
//!
//! No allocation (the crate is `no_std` on the target and links no
//! allocator), and no panic path: the crate denies the panicking clippy
//! lints like the predictor, and `tests/tests/predictor_no_panic.rs` links
//! this staticlib for thumbv7em-none-eabihf with LTO and fails if any
//! `core::panicking` symbol survives. Pointers may be NULL (the functions
//! return [`FbStatus::FbErrNullPointer`]); non-NULL pointers must be valid
//! and aligned for their type, and `blob` must point to `len` readable
//! bytes.
//!
//! ## Unsafe code
//!
//! The workspace forbids `unsafe_code`; this crate cannot (`#[no_mangle]`,
//! raw pointers from C), so it has its own lint table (`Cargo.toml`). The
//! unsafe blocks are the storage casts in `storage.rs` and the blob slice in
//! [`fb_load_blob`], each with its SAFETY argument.
#![cfg_attr(target_os = "none", no_std)]
#![cfg_attr(
    not(test),
    deny(
        clippy::indexing_slicing,
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented
    )
)]

mod storage;

use core::ffi::c_char;

use fertibond_predictor::{
    builtin, BlobError, Confidence, Error, InverseMode, Prediction, Predictor, SpreaderGeometry,
};

/// 64-bit words of an [`FbPredictor`]'s storage (holds a compiled
/// predictor on every supported target; checked at compile time).
pub const FB_PREDICTOR_WORDS: usize = 400;
/// 64-bit words of an [`FbScratch`]'s storage (holds a decoded coefficient
/// set; checked at compile time).
pub const FB_SCRATCH_WORDS: usize = 576;
/// The newest coefficient-blob format version this library reads (it
/// reads every version from 1 up to this).
pub const FB_BLOB_FORMAT_VERSION: u32 = 2;
const _: () = assert!(FB_BLOB_FORMAT_VERSION == fertibond_predictor::FORMAT_VERSION as u32);

/// Caller-owned storage for one compiled predictor. Opaque: only the
/// library reads or writes it. Zero it (a `static`) or run [`fb_init`].
#[repr(C)]
pub struct FbPredictor {
    state: u32,
    storage: [u64; FB_PREDICTOR_WORDS],
}

/// Caller-owned workspace a blob is decoded into before it is compiled.
/// Opaque; zeroed storage (a `static`) initializes itself on first use.
#[repr(C)]
pub struct FbScratch {
    state: u32,
    storage: [u64; FB_SCRATCH_WORDS],
}

/// What every function returns (`int32_t`). 0 is success.
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FbStatus {
    /// Success.
    FbOk = 0,
    /// A required pointer was NULL.
    FbErrNullPointer = 1,
    /// The `FbPredictor` was never passed to `fb_init`.
    FbErrUninitialized = 2,
    /// The predictor holds no coefficient set (never loaded, or the last
    /// load failed).
    FbErrNotLoaded = 3,
    /// An input or coefficient is NaN or infinite.
    FbErrNonFinite = 4,
    /// An input or coefficient lies outside its valid range.
    FbErrOutOfRange = 5,
    /// A fixed-capacity list of the set is too long.
    FbErrCapacity = 6,
    /// A model has the wrong number of factors.
    FbErrArity = 7,
    /// The coefficient set breaks a structural rule.
    FbErrInvalidModel = 8,
    /// The moisture asks for a load no bonding parameters in the design box
    /// give (the disc limit, which needs only the load, is still defined).
    FbErrInfeasible = 9,
    /// Bounds were asked of a set without prediction intervals.
    FbErrNoBounds = 10,
    /// The confidence code is not an `FbConfidence` value.
    FbErrBadConfidence = 11,
    /// The mode code is not an `FbMode` value.
    FbErrBadMode = 12,
    /// The blob is shorter than its header and trailer.
    FbErrBlobTruncated = 13,
    /// The blob does not start with the magic `FBCS`.
    FbErrBlobMagic = 14,
    /// The blob's format version is not one this library reads.
    FbErrBlobVersion = 15,
    /// The blob's length disagrees with its header.
    FbErrBlobLength = 16,
    /// The blob's CRC-32 does not match.
    FbErrBlobCrc = 17,
    /// The blob's payload is not a coefficient set.
    FbErrBlobDecode = 18,
    /// Any other predictor error.
    FbErrOther = 19,
}

/// Confidence levels of two-sided prediction bounds (pass as `uint32_t`;
/// the values are the Rust `Confidence` levels in order).
///
/// cbindgen:prefix-with-name
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FbConfidence {
    /// 80 %.
    P80 = 0,
    /// 90 %.
    P90 = 1,
    /// 95 %.
    P95 = 2,
    /// 98 %.
    P98 = 3,
    /// 99 %.
    P99 = 4,
    /// 99.5 %.
    P995 = 5,
    /// 99.8 %.
    P998 = 6,
    /// 99.9 %.
    P999 = 7,
}

/// How bonding parameters are chosen (pass as `uint32_t`).
///
/// cbindgen:prefix-with-name
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FbMode {
    /// The minimum-distance rule on the Y2 surface (the set's default).
    MinimumDistance = 0,
    /// PCHIP interpolation of the set's Table-9 knots.
    Table9 = 1,
}

/// The spreader: vane entry radius (m) and safety factor on the impact
/// speed (-).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FbGeometry {
    /// Radius at which pellets meet the vanes, m.
    pub vane_entry_radius_m: f32,
    /// Safety factor on the impact speed, ≥ 1.
    pub safety_factor: f32,
}

/// One evaluation of the chain (the fields of the Rust `Prediction`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FbPrediction {
    /// Predicted crushing load, N.
    pub max_load_n: f32,
    /// Bond normal stiffness per unit area A, N/m³.
    pub a_n_per_m3: f32,
    /// Bond tangential stiffness per unit area B, N/m³.
    pub b_n_per_m3: f32,
    /// Critical normal stress C (fixed), Pa.
    pub c_pa: f32,
    /// Critical tangential stress D, Pa.
    pub d_pa: f32,
    /// Bond radius E, mm.
    pub e_mm: f32,
    /// Displacement at peak load (Y1), mm.
    pub displacement_at_peak_mm: f32,
    /// Y2 at the parameters, N.
    pub surface_load_n: f32,
    /// Hertz impact speed reaching the crushing load, m/s.
    pub impact_speed_limit_m_per_s: f32,
    /// The disc-speed limit, rpm.
    pub disc_speed_limit_rpm: f32,
}

/// Two-sided prediction bounds at one confidence level.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FbBounds {
    /// The level, an `FbConfidence` value.
    pub confidence: u32,
    /// Lower bound of a new pellet's crushing load, N.
    pub max_load_lower_n: f32,
    /// Upper bound of the same, N.
    pub max_load_upper_n: f32,
    /// The disc limit at the lower load bound (conservative), rpm.
    pub disc_speed_limit_lower_rpm: f32,
    /// The disc limit at the upper load bound, rpm.
    pub disc_speed_limit_upper_rpm: f32,
    /// Lower bound of a DEM run's Y2 at the parameters, N (NaN without a
    /// surface interval).
    pub surface_load_lower_n: f32,
    /// Upper bound of the same, N (NaN likewise).
    pub surface_load_upper_n: f32,
}

impl FbStatus {
    /// The status of a predictor error.
    pub fn of(e: Error) -> Self {
        match e {
            Error::NonFinite(_) => FbStatus::FbErrNonFinite,
            Error::OutOfRange { .. } => FbStatus::FbErrOutOfRange,
            Error::Capacity { .. } => FbStatus::FbErrCapacity,
            Error::Arity { .. } => FbStatus::FbErrArity,
            Error::InvalidModel(_) => FbStatus::FbErrInvalidModel,
            Error::Infeasible { .. } => FbStatus::FbErrInfeasible,
            Error::NoUncertainty(_) => FbStatus::FbErrNoBounds,
            Error::Blob(b) => match b {
                BlobError::Truncated { .. } => FbStatus::FbErrBlobTruncated,
                BlobError::BadMagic(_) => FbStatus::FbErrBlobMagic,
                BlobError::UnsupportedVersion { .. } => FbStatus::FbErrBlobVersion,
                BlobError::Length { .. } => FbStatus::FbErrBlobLength,
                BlobError::Crc { .. } => FbStatus::FbErrBlobCrc,
                BlobError::Decode => FbStatus::FbErrBlobDecode,
                _ => FbStatus::FbErrOther,
            },
            _ => FbStatus::FbErrOther,
        }
    }

    /// The message of [`fb_status_message`], without the NUL.
    pub fn message(self) -> &'static str {
        let m = self.message_nul();
        m.strip_suffix('\0').unwrap_or(m)
    }

    fn message_nul(self) -> &'static str {
        match self {
            FbStatus::FbOk => "ok\0",
            FbStatus::FbErrNullPointer => "a required pointer is NULL\0",
            FbStatus::FbErrUninitialized => "the predictor storage was not passed to fb_init\0",
            FbStatus::FbErrNotLoaded => "the predictor holds no coefficient set\0",
            FbStatus::FbErrNonFinite => "an input or coefficient is not finite\0",
            FbStatus::FbErrOutOfRange => "an input or coefficient is outside its valid range\0",
            FbStatus::FbErrCapacity => "a list of the coefficient set is too long\0",
            FbStatus::FbErrArity => "a model has the wrong number of factors\0",
            FbStatus::FbErrInvalidModel => "the coefficient set breaks a structural rule\0",
            FbStatus::FbErrInfeasible => {
                "no bonding parameters in the design box give the load this moisture needs\0"
            }
            FbStatus::FbErrNoBounds => "the coefficient set carries no prediction intervals\0",
            FbStatus::FbErrBadConfidence => "unknown confidence code (see FbConfidence)\0",
            FbStatus::FbErrBadMode => "unknown mode code (see FbMode)\0",
            FbStatus::FbErrBlobTruncated => "blob shorter than its header and trailer\0",
            FbStatus::FbErrBlobMagic => "blob does not start with FBCS\0",
            FbStatus::FbErrBlobVersion => "blob format version not supported\0",
            FbStatus::FbErrBlobLength => "blob length disagrees with its header\0",
            FbStatus::FbErrBlobCrc => "blob CRC-32 mismatch\0",
            FbStatus::FbErrBlobDecode => "blob payload is not a coefficient set\0",
            FbStatus::FbErrOther => "predictor error\0",
        }
    }
}

const UNKNOWN_STATUS: &str = "unknown status code\0";

fn status_from_code(code: i32) -> Option<FbStatus> {
    const ALL: [FbStatus; 20] = [
        FbStatus::FbOk,
        FbStatus::FbErrNullPointer,
        FbStatus::FbErrUninitialized,
        FbStatus::FbErrNotLoaded,
        FbStatus::FbErrNonFinite,
        FbStatus::FbErrOutOfRange,
        FbStatus::FbErrCapacity,
        FbStatus::FbErrArity,
        FbStatus::FbErrInvalidModel,
        FbStatus::FbErrInfeasible,
        FbStatus::FbErrNoBounds,
        FbStatus::FbErrBadConfidence,
        FbStatus::FbErrBadMode,
        FbStatus::FbErrBlobTruncated,
        FbStatus::FbErrBlobMagic,
        FbStatus::FbErrBlobVersion,
        FbStatus::FbErrBlobLength,
        FbStatus::FbErrBlobCrc,
        FbStatus::FbErrBlobDecode,
        FbStatus::FbErrOther,
    ];
    ALL.iter().copied().find(|s| *s as i32 == code)
}

impl From<Prediction> for FbPrediction {
    fn from(p: Prediction) -> Self {
        Self {
            max_load_n: p.max_load_n,
            a_n_per_m3: p.a_n_per_m3,
            b_n_per_m3: p.b_n_per_m3,
            c_pa: p.c_pa,
            d_pa: p.d_pa,
            e_mm: p.e_mm,
            displacement_at_peak_mm: p.displacement_at_peak_mm,
            surface_load_n: p.surface_load_n,
            impact_speed_limit_m_per_s: p.impact_speed_limit_m_per_s,
            disc_speed_limit_rpm: p.disc_speed_limit_rpm,
        }
    }
}

/// The loaded predictor behind `p`, or the status why there is none.
fn loaded(p: Option<&FbPredictor>) -> Result<&Predictor, FbStatus> {
    let p = p.ok_or(FbStatus::FbErrNullPointer)?;
    let pred = storage::predictor(p).ok_or(FbStatus::FbErrUninitialized)?;
    // An unloaded predictor has the empty moisture range (min = +inf).
    let (lo, hi) = pred.moisture_range_pct();
    if lo > hi {
        return Err(FbStatus::FbErrNotLoaded);
    }
    Ok(pred)
}

fn geometry(g: Option<&FbGeometry>) -> Result<SpreaderGeometry, FbStatus> {
    let g = g.ok_or(FbStatus::FbErrNullPointer)?;
    Ok(SpreaderGeometry {
        vane_entry_radius_m: g.vane_entry_radius_m,
        safety_factor: g.safety_factor,
    })
}

fn confidence(code: u32) -> Result<Confidence, FbStatus> {
    usize::try_from(code)
        .ok()
        .and_then(Confidence::from_index)
        .ok_or(FbStatus::FbErrBadConfidence)
}

fn status(r: Result<(), FbStatus>) -> FbStatus {
    match r {
        Ok(()) => FbStatus::FbOk,
        Err(s) => s,
    }
}

/// Compiles `load` into `p` (initialized), leaving it unloaded on failure.
fn load_into(
    p: Option<&mut FbPredictor>,
    scratch: Option<&mut FbScratch>,
    load: impl FnOnce(&mut Predictor, &mut fertibond_predictor::CoefficientSet) -> Result<(), Error>,
) -> Result<(), FbStatus> {
    let p = p.ok_or(FbStatus::FbErrNullPointer)?;
    let scratch = scratch.ok_or(FbStatus::FbErrNullPointer)?;
    let pred = storage::predictor_mut(p).ok_or(FbStatus::FbErrUninitialized)?;
    let set = storage::scratch_set(scratch);
    match load(pred, set) {
        Ok(()) => Ok(()),
        Err(e) => {
            // never leave a half-compiled predictor behind
            storage::init_predictor(p);
            Err(FbStatus::of(e))
        }
    }
}

/// Initializes `p`'s storage: the predictor holds no set until a load
/// succeeds. Run once per `FbPredictor` before any other call with it
/// (again to reset it).
#[no_mangle]
pub extern "C" fn fb_init(p: Option<&mut FbPredictor>) -> FbStatus {
    match p {
        Some(p) => {
            storage::init_predictor(p);
            FbStatus::FbOk
        }
        None => FbStatus::FbErrNullPointer,
    }
}

/// Loads the built-in paper coefficient set into `p` (built in `scratch`).
#[no_mangle]
pub extern "C" fn fb_load_builtin(
    p: Option<&mut FbPredictor>,
    scratch: Option<&mut FbScratch>,
) -> FbStatus {
    status(load_into(p, scratch, |pred, set| {
        builtin::paper_into(set);
        pred.compile_into(set)
    }))
}

/// Loads a coefficient blob (`len` bytes at `blob`; formats 1 and 2) into
/// `p`, decoding it in `scratch`: header, CRC-32, decoding and every check
/// of the set. On failure `p` is left unloaded.
///
/// # Safety
///
/// A non-NULL `blob` must point to `len` readable bytes that do not change
/// during the call (NULL returns `FB_ERR_NULL_POINTER`).
#[no_mangle]
pub unsafe extern "C" fn fb_load_blob(
    p: Option<&mut FbPredictor>,
    scratch: Option<&mut FbScratch>,
    blob: *const u8,
    len: usize,
) -> FbStatus {
    if blob.is_null() {
        return FbStatus::FbErrNullPointer;
    }
    // SAFETY: the caller guarantees that a non-NULL `blob` points to `len`
    // readable bytes that stay unchanged during the call (the documented
    // contract of this function); `u8` has no alignment or validity
    // requirements. The slice does not outlive the call.
    let bytes = unsafe { core::slice::from_raw_parts(blob, len) };
    status(load_into(p, scratch, |pred, set| {
        pred.compile_blob_into(bytes, set)
    }))
}

/// Sets the inverse rule (`mode`: an `FbMode` value). Table-9 mode needs a
/// set with knots.
#[no_mangle]
pub extern "C" fn fb_set_mode(p: Option<&mut FbPredictor>, mode: u32) -> FbStatus {
    let m = match mode {
        0 => InverseMode::MinimumDistance,
        1 => InverseMode::Table9,
        _ => return FbStatus::FbErrBadMode,
    };
    let Some(p) = p else {
        return FbStatus::FbErrNullPointer;
    };
    if let Err(s) = loaded(Some(&*p)) {
        return s;
    }
    match storage::predictor_mut(p).map(|pred| pred.set_mode(m)) {
        Some(Ok(())) => FbStatus::FbOk,
        Some(Err(e)) => FbStatus::of(e),
        None => FbStatus::FbErrUninitialized,
    }
}

/// Evaluates the whole chain at `moisture_pct`: load, bonding parameters,
/// displacement, impact speed and disc limit, into `out`.
#[no_mangle]
pub extern "C" fn fb_predict(
    p: Option<&FbPredictor>,
    moisture_pct: f32,
    g: Option<&FbGeometry>,
    out: Option<&mut FbPrediction>,
) -> FbStatus {
    status((|| {
        let pred = loaded(p)?;
        let g = geometry(g)?;
        let out = out.ok_or(FbStatus::FbErrNullPointer)?;
        *out = pred.predict(moisture_pct, &g).map_err(FbStatus::of)?.into();
        Ok(())
    })())
}

/// The disc-speed limit at `moisture_pct`, rpm, into `out_rpm`. It needs
/// only the load, so it is defined where the parameters are not (the wet
/// end beyond the design box): there it is the saturating chain's limit.
#[no_mangle]
pub extern "C" fn fb_disc_limit_rpm(
    p: Option<&FbPredictor>,
    moisture_pct: f32,
    g: Option<&FbGeometry>,
    out_rpm: Option<&mut f32>,
) -> FbStatus {
    status((|| {
        let pred = loaded(p)?;
        let g = geometry(g)?;
        let out = out_rpm.ok_or(FbStatus::FbErrNullPointer)?;
        *out = match pred.predict(moisture_pct, &g) {
            Ok(v) => v.disc_speed_limit_rpm,
            Err(Error::Infeasible { .. }) => {
                pred.predict_saturating(moisture_pct, &g)
                    .0
                    .disc_speed_limit_rpm
            }
            Err(e) => return Err(FbStatus::of(e)),
        };
        Ok(())
    })())
}

/// The conservative disc-speed limit, rpm: the limit at the lower bound of
/// a new pellet's crushing load at `moisture_pct` (`confidence`: an
/// `FbConfidence` value), into `out_rpm`.
#[no_mangle]
pub extern "C" fn fb_conservative_disc_limit_rpm(
    p: Option<&FbPredictor>,
    moisture_pct: f32,
    g: Option<&FbGeometry>,
    confidence: u32,
    out_rpm: Option<&mut f32>,
) -> FbStatus {
    status((|| {
        let pred = loaded(p)?;
        let g = geometry(g)?;
        let c = self::confidence(confidence)?;
        let out = out_rpm.ok_or(FbStatus::FbErrNullPointer)?;
        *out = pred
            .conservative_disc_limit_rpm(moisture_pct, &g, c)
            .map_err(FbStatus::of)?;
        Ok(())
    })())
}

/// [`fb_predict`] with its two-sided prediction bounds at `confidence`
/// (an `FbConfidence` value): the crushing load's, the disc limits at
/// those loads, and the Y2 surface's at the parameters.
#[no_mangle]
pub extern "C" fn fb_predict_bounds(
    p: Option<&FbPredictor>,
    moisture_pct: f32,
    g: Option<&FbGeometry>,
    confidence: u32,
    out: Option<&mut FbPrediction>,
    bounds: Option<&mut FbBounds>,
) -> FbStatus {
    status((|| {
        let pred = loaded(p)?;
        let g = geometry(g)?;
        let c = self::confidence(confidence)?;
        let (out, bounds) = match (out, bounds) {
            (Some(o), Some(b)) => (o, b),
            _ => return Err(FbStatus::FbErrNullPointer),
        };
        let (v, b) = pred
            .predict_bounds(moisture_pct, &g, c)
            .map_err(FbStatus::of)?;
        *out = v.into();
        *bounds = FbBounds {
            confidence,
            max_load_lower_n: b.max_load_lower_n,
            max_load_upper_n: b.max_load_upper_n,
            disc_speed_limit_lower_rpm: b.disc_speed_limit_lower_rpm,
            disc_speed_limit_upper_rpm: b.disc_speed_limit_upper_rpm,
            surface_load_lower_n: b.surface_load_lower_n,
            surface_load_upper_n: b.surface_load_upper_n,
        };
        Ok(())
    })())
}

/// The text of a status code (a static, NUL-terminated string; never
/// NULL; "unknown status code" for a code that is not an `FbStatus`).
#[no_mangle]
pub extern "C" fn fb_status_message(status: i32) -> *const c_char {
    status_from_code(status)
        .map_or(UNKNOWN_STATUS, FbStatus::message_nul)
        .as_ptr()
        .cast()
}

/// The newest blob format version this library reads
/// ([`FB_BLOB_FORMAT_VERSION`]).
#[no_mangle]
pub extern "C" fn fb_blob_format_version() -> u32 {
    FB_BLOB_FORMAT_VERSION
}

/// Only reachable if an exported path can panic, which
/// `tests/tests/predictor_no_panic.rs` rules out (it fails on any
/// `core::panicking` symbol in this library's object).
#[cfg(target_os = "none")]
#[panic_handler]
fn on_panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use fertibond_predictor::{CoefficientSet, PredictionUncertainty, MAX_BLOB_LEN};

    fn zeroed() -> (Box<FbPredictor>, Box<FbScratch>) {
        (
            Box::new(FbPredictor {
                state: 0,
                storage: [0; FB_PREDICTOR_WORDS],
            }),
            Box::new(FbScratch {
                state: 0,
                storage: [0; FB_SCRATCH_WORDS],
            }),
        )
    }

    const G: FbGeometry = FbGeometry {
        vane_entry_radius_m: 0.1,
        safety_factor: 1.5,
    };

    fn blob_of(set: &CoefficientSet) -> Vec<u8> {
        let mut b = vec![0u8; MAX_BLOB_LEN];
        let n = set.to_blob(&mut b).expect("fits");
        b.truncate(n);
        b
    }

    fn load_blob(p: &mut FbPredictor, s: &mut FbScratch, b: &[u8]) -> FbStatus {
        // SAFETY: `b` is a live slice of `b.len()` bytes for the call.
        unsafe { fb_load_blob(Some(p), Some(s), b.as_ptr(), b.len()) }
    }

    #[test]
    fn the_c_abi_gives_the_rust_predictions_and_its_errors() {
        let (mut p, mut s) = zeroed();
        let mut out = FbPrediction::default();
        assert_eq!(
            fb_predict(Some(&p), 12.0, Some(&G), Some(&mut out)),
            FbStatus::FbErrUninitialized
        );
        assert_eq!(fb_init(Some(&mut p)), FbStatus::FbOk);
        assert_eq!(
            fb_predict(Some(&p), 12.0, Some(&G), Some(&mut out)),
            FbStatus::FbErrNotLoaded
        );
        assert_eq!(fb_init(None), FbStatus::FbErrNullPointer);
        assert_eq!(fb_load_builtin(Some(&mut p), Some(&mut s)), FbStatus::FbOk);
        let rust = Predictor::new(&builtin::paper()).expect("paper set");
        let g = SpreaderGeometry {
            vane_entry_radius_m: 0.1,
            safety_factor: 1.5,
        };
        for m in [7.4f32, 10.0, 12.4, 15.0, 18.0] {
            assert_eq!(
                fb_predict(Some(&p), m, Some(&G), Some(&mut out)),
                FbStatus::FbOk
            );
            assert_eq!(out, rust.predict(m, &g).expect("feasible").into());
            let mut b = FbBounds::default();
            assert_eq!(
                fb_predict_bounds(Some(&p), m, Some(&G), 2, Some(&mut out), Some(&mut b)),
                FbStatus::FbOk
            );
            let (_, rb) = rust.predict_bounds(m, &g, Confidence::P95).expect("bounds");
            assert_eq!(b.max_load_lower_n, rb.max_load_lower_n);
            assert_eq!(b.surface_load_upper_n, rb.surface_load_upper_n);
            let mut rpm = 0.0;
            assert_eq!(
                fb_conservative_disc_limit_rpm(Some(&p), m, Some(&G), 2, Some(&mut rpm)),
                FbStatus::FbOk
            );
            assert_eq!(rpm, rb.disc_speed_limit_lower_rpm);
        }
        // the wet end: parameters infeasible, the disc limit still defined
        let mut rpm = 0.0;
        assert_eq!(
            fb_predict(Some(&p), 18.9, Some(&G), Some(&mut out)),
            FbStatus::FbErrInfeasible
        );
        assert_eq!(
            fb_disc_limit_rpm(Some(&p), 18.9, Some(&G), Some(&mut rpm)),
            FbStatus::FbOk
        );
        assert_eq!(
            rpm,
            rust.predict_saturating(18.9, &g).0.disc_speed_limit_rpm
        );
        // bad inputs
        assert_eq!(
            fb_predict(Some(&p), f32::NAN, Some(&G), Some(&mut out)),
            FbStatus::FbErrNonFinite
        );
        assert_eq!(
            fb_predict(Some(&p), 30.0, Some(&G), Some(&mut out)),
            FbStatus::FbErrOutOfRange
        );
        assert_eq!(
            fb_predict(Some(&p), 12.0, None, Some(&mut out)),
            FbStatus::FbErrNullPointer
        );
        assert_eq!(
            fb_conservative_disc_limit_rpm(Some(&p), 12.0, Some(&G), 8, Some(&mut rpm)),
            FbStatus::FbErrBadConfidence
        );
        assert_eq!(fb_set_mode(Some(&mut p), 2), FbStatus::FbErrBadMode);
        assert_eq!(fb_set_mode(Some(&mut p), 1), FbStatus::FbOk);
        assert_eq!(
            fb_predict(Some(&p), 12.0, Some(&G), Some(&mut out)),
            FbStatus::FbOk
        );
        assert_eq!(
            out,
            rust.clone()
                .with_mode(InverseMode::Table9)
                .expect("table")
                .predict(12.0, &g)
                .expect("table9")
                .into()
        );
    }

    #[test]
    fn blobs_load_into_caller_storage_and_a_bad_one_leaves_it_unloaded() {
        let (mut p, mut s) = zeroed();
        fb_init(Some(&mut p));
        let paper = builtin::paper();
        let good = blob_of(&paper);
        assert_eq!(load_blob(&mut p, &mut s, &good), FbStatus::FbOk);
        let mut out = FbPrediction::default();
        assert_eq!(
            fb_predict(Some(&p), 12.0, Some(&G), Some(&mut out)),
            FbStatus::FbOk
        );
        let mut bad = good.clone();
        bad[good.len() / 2] ^= 0x10;
        assert_eq!(load_blob(&mut p, &mut s, &bad), FbStatus::FbErrBlobCrc);
        assert_eq!(
            fb_predict(Some(&p), 12.0, Some(&G), Some(&mut out)),
            FbStatus::FbErrNotLoaded
        );
        assert_eq!(
            load_blob(&mut p, &mut s, &good[..7]),
            FbStatus::FbErrBlobTruncated
        );
        // SAFETY: a NULL blob is refused before any read.
        let null = unsafe { fb_load_blob(Some(&mut p), Some(&mut s), core::ptr::null(), 10) };
        assert_eq!(null, FbStatus::FbErrNullPointer);
        // format 1 loads, without bounds
        let mut v1 = paper;
        v1.format_version = 1;
        v1.uncertainty = PredictionUncertainty::none();
        assert_eq!(load_blob(&mut p, &mut s, &blob_of(&v1)), FbStatus::FbOk);
        let mut b = FbBounds::default();
        assert_eq!(
            fb_predict_bounds(Some(&p), 12.0, Some(&G), 0, Some(&mut out), Some(&mut b)),
            FbStatus::FbErrNoBounds
        );
    }

    #[test]
    fn every_status_has_a_nul_terminated_message_and_round_trips() {
        for code in -1..25 {
            let m = status_from_code(code).map_or(UNKNOWN_STATUS, FbStatus::message_nul);
            assert!(m.ends_with('\0') && !m[..m.len() - 1].contains('\0'));
        }
        for code in 0..20 {
            assert_eq!(status_from_code(code).map(|s| s as i32), Some(code));
        }
        assert_eq!(status_from_code(20), None);
    }
}
