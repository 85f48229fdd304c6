//! Floats in exponent form (`d.ddde±x`, like `{:e}`) with a small stack.
//!
//! `core::fmt`'s float formatting falls back to the Dragon4 algorithm,
//! whose frames alone take about 2.5 KB of stack on the Cortex-M4F: more
//! than the whole controller. The demo prints hundreds of floats, so it uses
//! these formatters instead (a few hundred bytes of stack):
//!
//! - [`Sci32`]: the shortest digit string, 1 to 9 significant digits, that
//!   reads back (decimal → `f64` → `f32`) as the same `f32`. For `f32`
//!   values this is what `{:e}` prints, except in rare double-rounding
//!   ties, where it may print one more digit; it always round-trips.
//! - [`Sci64`]: 1 to 17 significant digits: the shortest whose read-back,
//!   computed in `f64` as digits × 10^k, equals the value, else 17 digits.
//!   That read-back and the scaling round, so a value may print with 17
//!   digits where `{:e}` prints fewer, and the 17th digit may be off by one
//!   (within a few ulp: e.g. 6.1921966552734376e1 for 61.921966552734375).
//!   Every digit string is computed by the same IEEE operations on the
//!   target and on the host, so both print identical text. Magnitudes outside
//!   `[1e-280, 1e280]` (none in the demo) go to core's `{:e}`.
//!
//! The scaling `a / 10^k` runs in `f64` (exact powers up to 1e22, correctly
//! rounded division), so each candidate is within one ulp of `f64`, far
//! below an `f32` ulp.

use core::fmt;

/// `10^k` in `f64`, `0 <= k`; exact for `k <= 22`.
fn pow10(k: u32) -> f64 {
    let mut p = 1.0f64;
    for _ in 0..k {
        p *= 10.0;
    }
    p
}

/// `v × 10^k` in `f64`, in steps of at most `10^22` (each exact), so no
/// intermediate overflows when the result is moderate: one rounding per
/// step.
fn times_pow10(mut v: f64, mut k: i32) -> f64 {
    const STEP: f64 = 1e22;
    while k > 22 {
        v *= STEP;
        k -= 22;
    }
    while k < -22 {
        v /= STEP;
        k += 22;
    }
    if k >= 0 {
        v * pow10(k.unsigned_abs())
    } else {
        v / pow10(k.unsigned_abs())
    }
}

/// `digits × 10^k` in `f64`.
fn scale_up(digits: u64, k: i32) -> f64 {
    times_pow10(digits as f64, k)
}

/// `a / 10^k` in `f64`.
fn scale_down(a: f64, k: i32) -> f64 {
    times_pow10(a, -k)
}

/// Rounds a non-negative `f64` below 2^63 to the nearest integer, ties
/// away from zero (no `libm` needed).
fn round_u64(v: f64) -> u64 {
    let t = v as u64; // truncation, saturating
    if v - t as f64 >= 0.5 {
        t + 1
    } else {
        t
    }
}

/// The decimal exponent of a finite `a > 0`: `10^e <= a < 10^(e+1)`, up to
/// one off at exact powers (fixed by the caller's renormalisation).
fn exponent(a: f64) -> i32 {
    let mut e = 0i32;
    let mut m = a;
    while m >= 10.0 {
        m /= 10.0;
        e += 1;
    }
    while m < 1.0 {
        m *= 10.0;
        e -= 1;
    }
    e
}

/// Writes `a` (finite, non-negative) with the fewest digits, up to
/// `max_digits`, for which `same(readback)` holds.
fn write_sci(
    f: &mut fmt::Formatter<'_>,
    v: f64,
    max_digits: u32,
    same: impl Fn(f64) -> bool,
) -> fmt::Result {
    if v.is_nan() {
        return f.write_str("NaN");
    }
    if v.is_sign_negative() {
        f.write_str("-")?;
    }
    let a = if v < 0.0 { -v } else { v };
    if a == f64::INFINITY {
        return f.write_str("inf");
    }
    if a == 0.0 {
        return f.write_str("0e0");
    }
    let mut e = exponent(a);
    let mut digits = 0u64;
    let mut p = 1u32;
    // Each exponent fix-up moves the estimate by one; a few suffice.
    let mut fixups = 0u32;
    while p <= max_digits && fixups < 8 {
        let k = e - p as i32 + 1;
        let d = round_u64(scale_down(a, k));
        if d >= 10u64.pow(p) {
            // Rounded up to the next power of ten: one more exponent.
            e += 1;
            fixups += 1;
            continue;
        }
        if d < 10u64.pow(p - 1) {
            // The exponent estimate was one too high.
            e -= 1;
            fixups += 1;
            continue;
        }
        digits = d;
        if same(scale_up(d, k)) {
            break;
        }
        p += 1;
    }
    let p = p.min(max_digits);
    // Digits, most significant first, without trailing zeros.
    let mut buf = [0u8; 20];
    let mut n = 0usize;
    let mut d = digits;
    for slot in buf.iter_mut().take(p as usize) {
        *slot = b'0' + (d % 10) as u8;
        d /= 10;
        n += 1;
    }
    let digits = buf.get(..n).unwrap_or(&[]);
    let first_nonzero = digits.iter().position(|&c| c != b'0').unwrap_or(0);
    let mut out = digits.iter().rev().take(n - first_nonzero);
    if let Some(lead) = out.next() {
        f.write_fmt(format_args!("{}", char::from(*lead)))?;
    }
    let mut dot = false;
    for c in out {
        if !dot {
            f.write_str(".")?;
            dot = true;
        }
        f.write_fmt(format_args!("{}", char::from(*c)))?;
    }
    f.write_fmt(format_args!("e{e}"))
}

/// An `f32` in shortest round-trip exponent form (see the module docs).
#[derive(Debug, Clone, Copy)]
pub struct Sci32(pub f32);

impl fmt::Display for Sci32 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        write_sci(f, f64::from(x), 9, |back| back as f32 == x.abs())
    }
}

/// An `f64` in exponent form, at most 17 significant digits (see the
/// module docs).
#[derive(Debug, Clone, Copy)]
pub struct Sci64(pub f64);

impl fmt::Display for Sci64 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let a = x.abs();
        if a.is_finite() && a != 0.0 && !(1e-280..=1e280).contains(&a) {
            // Far out, the chunked scaling loses ulps (f64::MAX could read
            // back as infinity): core's exact algorithm, big stack and all.
            return write!(f, "{x:e}");
        }
        write_sci(f, x, 17, |back| back == a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    extern crate std;
    use std::format;
    use std::string::String;

    fn s32(x: f32) -> String {
        format!("{}", Sci32(x))
    }

    #[test]
    fn special_values_print_like_core() {
        for x in [0.0f32, -0.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
            assert_eq!(s32(x), format!("{x:e}"));
        }
        assert_eq!(format!("{}", Sci64(f64::NAN)), "NaN");
    }

    #[test]
    fn every_f32_tried_round_trips_and_mostly_matches_core() {
        // A log-spaced sweep over the whole f32 range and the demo's values.
        let mut differ = 0usize;
        let mut total = 0usize;
        let mut x = f32::MIN_POSITIVE;
        while x.is_finite() {
            for v in [x, -x, x * 1.000_123, x * 3.7] {
                if !v.is_finite() {
                    continue;
                }
                let s = s32(v);
                let back: f32 = s.parse().expect("parses");
                assert_eq!(back, v, "{v:e} printed as {s}");
                total += 1;
                if s != format!("{v:e}") {
                    differ += 1;
                }
            }
            x *= 1.37;
        }
        for v in [
            7.4f32,
            18.9,
            12.0,
            2e7,
            3.3776002e6,
            0.1,
            1.5,
            359.3901,
            60.740242,
        ] {
            assert_eq!(s32(v), format!("{v:e}"));
        }
        // Shortest, like core, but for rare double-rounding ties.
        assert!(
            differ * 100 <= total,
            "{differ} of {total} differ from core"
        );
    }

    #[test]
    fn f64_values_are_close_and_short_where_exact() {
        // Within exact powers of ten: one rounding in the scaling and one in
        // the read-back, so 17 digits are within 2 ulp.
        for v in [4.3e-7f64, 1e-4, 63.2, -16.987352124734123, 7.4, 3.3776002e6] {
            let s = format!("{}", Sci64(v));
            let back: f64 = s.parse().expect("parses");
            assert!(
                (back - v).abs() <= 2.0 * f64::EPSILON * v.abs(),
                "{v:e} printed as {s}"
            );
        }
        // Far out, core's formatting.
        for v in [f64::MAX, f64::MIN_POSITIVE, -1.0e300, 5e-300] {
            assert_eq!(format!("{}", Sci64(v)), format!("{v:e}"));
        }
        // Near the edges of the own path: one rounding per 1e22 step.
        for v in [1e279f64, 3.3e-279] {
            let s = format!("{}", Sci64(v));
            let back: f64 = s.parse().expect("parses");
            assert!(
                (back - v).abs() <= 16.0 * f64::EPSILON * v.abs(),
                "{v:e} printed as {s}"
            );
        }
        assert_eq!(format!("{}", Sci64(1e-4)), "1e-4");
        assert_eq!(format!("{}", Sci64(63.2)), "6.32e1");
        assert_eq!(
            format!("{}", Sci64(f64::from(7.4f32))),
            format!("{:e}", f64::from(7.4f32))
        );
    }
}
