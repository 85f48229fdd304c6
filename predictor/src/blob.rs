//! The coefficient blob: a [`CoefficientSet`] postcard-encoded behind a
//! small header and a CRC-32, for storing in flash.
//!
//! ```text
//! offset  size  field
//! 0       4     magic b"FBCS"
//! 4       2     format version, u16 little-endian (1 or 2 = FORMAT_VERSION)
//! 6       2     reserved, 0
//! 8       4     payload length n, u32 little-endian
//! 12      n     payload: postcard encoding of the CoefficientSet
//! 12+n    4     CRC-32 (IEEE 802.3, reflected, poly 0xEDB88320,
//!               init and final xor 0xFFFFFFFF) of bytes [0, 12+n), LE
//! ```
//!
//! A format-1 payload is the format-2 encoding without its trailing
//! [`crate::CoefficientSet::uncertainty`] (format 2 appended that field
//! last): it is decoded as if followed by the encoding of "no intervals", so
//! one decoder reads both. [`CoefficientSet::to_blob`] writes the set's own
//! `format_version` (a format-1 set gives a format-1 blob).
//!
//! [`CoefficientSet::from_blob`] checks each field in that order, decodes
//! the payload (rejecting trailing bytes), validates the set and compiles it
//! once (so a surface that the inverse cannot use is rejected here too).
//! [`CoefficientSet::from_blob_into`] and [`crate::PredictorOf::from_blob_into`]
//! do the same into caller-owned storage, for firmware with a small stack;
//! [`crate::PredictorOf::compile_blob_into`] also compiles into
//! caller-owned storage.

use crate::real::Real;
use crate::set::{CoefficientSet, FORMAT_VERSION, OLDEST_FORMAT_VERSION};
use crate::uncertainty::NONE_ENCODING;
use crate::{BlobError, Error, Predictor, PredictorOf};

/// The blob's magic number.
pub const BLOB_MAGIC: [u8; 4] = *b"FBCS";
/// Header bytes before the payload.
pub const BLOB_HEADER_LEN: usize = 12;
/// Trailer bytes after the payload (the CRC-32).
pub const BLOB_TRAILER_LEN: usize = 4;
/// A buffer this large always holds the blob of a set within capacity.
pub const MAX_BLOB_LEN: usize = 8192;

/// CRC-32 (IEEE 802.3, the zlib/PNG one), bitwise: small code, no table.
/// `crc32(b"123456789") == 0xCBF4_3926`.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for b in bytes {
        crc ^= u32::from(*b);
        for _ in 0..8 {
            let mask = (crc & 1).wrapping_neg();
            crc = (crc >> 1) ^ (0xEDB8_8320 & mask);
        }
    }
    !crc
}

fn le_u16(b: &[u8], at: usize) -> Option<u16> {
    let s = b.get(at..at.checked_add(2)?)?;
    Some(u16::from_le_bytes([*s.first()?, *s.get(1)?]))
}

fn le_u32(b: &[u8], at: usize) -> Option<u32> {
    let s = b.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([
        *s.first()?,
        *s.get(1)?,
        *s.get(2)?,
        *s.get(3)?,
    ]))
}

fn blob(e: BlobError) -> Error {
    Error::Blob(e)
}

/// The bytes postcard decodes: the payload, then (format 1) the encoding of
/// "no intervals" that format 2 appends.
struct Payload<'de> {
    body: &'de [u8],
    tail: &'de [u8],
}

impl<'de> Payload<'de> {
    /// Where the next value is read from: a value lies wholly in the body
    /// or wholly in the tail (the tail starts a new field).
    #[inline]
    fn source(&mut self) -> &mut &'de [u8] {
        if self.body.is_empty() {
            &mut self.tail
        } else {
            &mut self.body
        }
    }
}

impl<'de> postcard::de_flavors::Flavor<'de> for Payload<'de> {
    type Remainder = usize;
    type Source = &'de [u8];

    #[inline]
    fn pop(&mut self) -> postcard::Result<u8> {
        let src = self.source();
        let (b, rest) = src
            .split_first()
            .ok_or(postcard::Error::DeserializeUnexpectedEnd)?;
        *src = rest;
        Ok(*b)
    }

    // Inlined, like postcard's own slice flavor: the caller then sees that
    // the slice has `ct` bytes, and its copy into a fixed array keeps no
    // length check (no panic path).
    #[inline]
    fn try_take_n(&mut self, ct: usize) -> postcard::Result<&'de [u8]> {
        let src = self.source();
        let (a, rest) = src
            .split_at_checked(ct)
            .ok_or(postcard::Error::DeserializeUnexpectedEnd)?;
        *src = rest;
        Ok(a)
    }

    fn finalize(self) -> postcard::Result<usize> {
        Ok(self.body.len() + self.tail.len())
    }
}

/// Checks magic, version, reserved bytes, length and CRC; returns the
/// payload as postcard should read it.
fn payload(bytes: &[u8]) -> Result<Payload<'_>, Error> {
    let min = BLOB_HEADER_LEN + BLOB_TRAILER_LEN;
    if bytes.len() < min {
        return Err(blob(BlobError::Truncated {
            needed: min,
            got: bytes.len(),
        }));
    }
    let mut magic = [0u8; 4];
    for (m, b) in magic.iter_mut().zip(bytes.iter()) {
        *m = *b;
    }
    if magic != BLOB_MAGIC {
        return Err(blob(BlobError::BadMagic(magic)));
    }
    let version = le_u16(bytes, 4).unwrap_or(0);
    if !(OLDEST_FORMAT_VERSION..=FORMAT_VERSION).contains(&version) {
        return Err(blob(BlobError::UnsupportedVersion {
            found: version,
            supported: FORMAT_VERSION,
        }));
    }
    if le_u16(bytes, 6) != Some(0) {
        return Err(blob(BlobError::Decode));
    }
    let n = le_u32(bytes, 8).unwrap_or(u32::MAX) as usize;
    let expected = n.saturating_add(min);
    if expected != bytes.len() {
        return Err(blob(BlobError::Length {
            expected,
            got: bytes.len(),
        }));
    }
    let body_end = BLOB_HEADER_LEN + n;
    let body = bytes.get(..body_end).ok_or(blob(BlobError::Decode))?;
    let stored = le_u32(bytes, body_end).ok_or(blob(BlobError::Decode))?;
    let computed = crc32(body);
    if stored != computed {
        return Err(blob(BlobError::Crc { stored, computed }));
    }
    let body = body.get(BLOB_HEADER_LEN..).ok_or(blob(BlobError::Decode))?;
    let tail: &[u8] = if version < 2 { &NONE_ENCODING } else { &[] };
    Ok(Payload { body, tail })
}

/// Header checks, then the payload decoded in place into `out` (no
/// validation). The set's `format_version` must equal the header's.
fn decode_into(bytes: &[u8], out: &mut CoefficientSet) -> Result<(), Error> {
    let payload = payload(bytes)?;
    let version = le_u16(bytes, 4);
    let mut de = postcard::Deserializer::from_flavor(payload);
    serde::Deserialize::deserialize_in_place(&mut de, out).map_err(|_| blob(BlobError::Decode))?;
    let rest = de.finalize().map_err(|_| blob(BlobError::Decode))?;
    if rest != 0 || version != Some(out.format_version) {
        return Err(blob(BlobError::Decode));
    }
    Ok(())
}

impl<T: Real> PredictorOf<T> {
    /// Loads a blob straight into a predictor: decodes it in place into
    /// `scratch` (see [`CoefficientSet::from_blob_into`]), validates and
    /// compiles it once. The lowest-stack way for firmware to accept a blob
    /// update: on `Err`, keep the old predictor (`scratch` then holds
    /// unspecified contents).
    pub fn from_blob_into(bytes: &[u8], scratch: &mut CoefficientSet) -> Result<Self, Error> {
        decode_into(bytes, scratch)?;
        Self::new(scratch)
    }

    /// [`PredictorOf::from_blob_into`] without returning the predictor by
    /// value: decodes the blob in place into `scratch`, validates it and
    /// compiles it into `self` ([`PredictorOf::compile_into`]). Nothing of
    /// the set's or the predictor's size is built on the stack. On `Ok`,
    /// `self` equals `PredictorOf::from_blob_into(bytes, scratch)?`. On
    /// `Err`, both `self` and `scratch` hold unspecified (memory-safe)
    /// contents: compile into a candidate and swap it in only on `Ok`
    /// (`core::mem::swap`).
    pub fn compile_blob_into(
        &mut self,
        bytes: &[u8],
        scratch: &mut CoefficientSet,
    ) -> Result<(), Error> {
        decode_into(bytes, scratch)?;
        self.compile_into(scratch)
    }
}

impl CoefficientSet {
    /// Decodes, validates and test-compiles a blob (layout in the module
    /// docs). Never panics, whatever the bytes.
    pub fn from_blob(bytes: &[u8]) -> Result<Self, Error> {
        let payload = payload(bytes)?;
        let mut de = postcard::Deserializer::from_flavor(payload);
        let set: CoefficientSet =
            serde::Deserialize::deserialize(&mut de).map_err(|_| blob(BlobError::Decode))?;
        let rest = de.finalize().map_err(|_| blob(BlobError::Decode))?;
        if rest != 0 || le_u16(bytes, 4) != Some(set.format_version) {
            return Err(blob(BlobError::Decode));
        }
        Predictor::new(&set)?;
        Ok(set)
    }

    /// [`CoefficientSet::from_blob`] into caller-owned storage: the payload
    /// is decoded field by field into `out` (serde's `deserialize_in_place`),
    /// so no second copy of the set lives on the stack. The same checks run.
    /// On `Err`, `out` holds unspecified (but valid, memory-safe) contents:
    /// decode into a scratch set and keep the old one until this succeeds.
    pub fn from_blob_into(bytes: &[u8], out: &mut CoefficientSet) -> Result<(), Error> {
        decode_into(bytes, out)?;
        Predictor::new(out)?;
        Ok(())
    }

    /// Writes the blob into `out` in the set's own `format_version`: the
    /// format-1 layout for version 1 (the set must carry no intervals, as
    /// [`CoefficientSet::validate`] also requires), the format-2 layout
    /// otherwise (a version this build does not read is written as given,
    /// and refused by the reader); returns its length in bytes.
    /// [`MAX_BLOB_LEN`] bytes always suffice.
    pub fn to_blob(&self, out: &mut [u8]) -> Result<usize, Error> {
        let capacity = out.len();
        let too_small = blob(BlobError::BufferTooSmall { capacity });
        let (head, tail) = out.split_at_mut_checked(BLOB_HEADER_LEN).ok_or(too_small)?;
        let encoded = postcard::to_slice(self, tail).map_err(|_| too_small)?;
        let mut n = encoded.len();
        if self.format_version < 2 {
            // format 1 ends before the intervals, which must be absent
            // (exactly the bytes a format-1 reader supplies)
            n = n.saturating_sub(NONE_ENCODING.len());
            if encoded.get(n..) != Some(&NONE_ENCODING[..]) {
                return Err(Error::InvalidModel(
                    "a format-1 set carries no prediction intervals",
                ));
            }
        }
        let total = BLOB_HEADER_LEN + n + BLOB_TRAILER_LEN;
        let len = u32::try_from(n).map_err(|_| too_small)?;
        let [m0, m1, m2, m3] = BLOB_MAGIC;
        let [v0, v1] = self.format_version.to_le_bytes();
        let [l0, l1, l2, l3] = len.to_le_bytes();
        let h = [m0, m1, m2, m3, v0, v1, 0, 0, l0, l1, l2, l3];
        head.copy_from_slice(&h);
        let crc = crc32(out.get(..BLOB_HEADER_LEN + n).ok_or(too_small)?).to_le_bytes();
        let trailer = out.get_mut(BLOB_HEADER_LEN + n..total).ok_or(too_small)?;
        trailer.copy_from_slice(&crc);
        Ok(total)
    }
}

#[cfg(test)]
mod tests {
    use super::crc32;

    #[test]
    fn crc32_check_value() {
        // The standard check value of CRC-32/ISO-HDLC.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }
}
