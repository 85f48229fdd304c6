//! The coefficient blob: round trip, every header check, CRC detection of
//! every single-bit error, non-finite coefficients and impossible ranges
//! rejected, and arbitrary bytes never panic.

use fertibond_predictor::{
    builtin, crc32, BlobError, CoefficientSet, Error, BLOB_HEADER_LEN, BLOB_TRAILER_LEN,
    FORMAT_VERSION, MAX_BLOB_LEN,
};
use proptest::prelude::*;

fn blob(set: &CoefficientSet) -> Vec<u8> {
    let mut buf = vec![0u8; MAX_BLOB_LEN];
    let n = set.to_blob(&mut buf).expect("fits");
    buf.truncate(n);
    buf
}

/// Re-seals `b` (a blob whose payload was edited) with a fresh length and CRC.
fn reseal(mut b: Vec<u8>) -> Vec<u8> {
    let n = b.len() - BLOB_HEADER_LEN - BLOB_TRAILER_LEN;
    b[8..12].copy_from_slice(&(n as u32).to_le_bytes());
    let end = b.len() - BLOB_TRAILER_LEN;
    let crc = crc32(&b[..end]);
    b[end..].copy_from_slice(&crc.to_le_bytes());
    b
}

#[test]
fn round_trip_and_committed_blob() {
    let set = builtin::paper();
    let b = blob(&set);
    assert_eq!(CoefficientSet::from_blob(&b), Ok(set.clone()));
    let committed = std::fs::read(fertibond_validation::data_file("coefficients/paper.blob"))
        .expect("committed blob");
    assert_eq!(CoefficientSet::from_blob(&committed), Ok(set));
    println!("paper blob: {} bytes", b.len());
}

#[test]
fn header_checks_name_what_is_wrong() {
    let b = blob(&builtin::paper());
    assert!(matches!(
        CoefficientSet::from_blob(&b[..10]),
        Err(Error::Blob(BlobError::Truncated {
            needed: 16,
            got: 10
        }))
    ));
    let mut m = b.clone();
    m[0] = b'X';
    assert!(matches!(
        CoefficientSet::from_blob(&m),
        Err(Error::Blob(BlobError::BadMagic(_)))
    ));
    let mut v = b.clone();
    v[4..6].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    assert_eq!(
        CoefficientSet::from_blob(&v),
        Err(Error::Blob(BlobError::UnsupportedVersion {
            found: FORMAT_VERSION + 1,
            supported: FORMAT_VERSION
        }))
    );
    let mut long = b.clone();
    long.push(0);
    assert!(matches!(
        CoefficientSet::from_blob(&long),
        Err(Error::Blob(BlobError::Length { .. }))
    ));
    assert!(matches!(
        CoefficientSet::from_blob(&b[..b.len() - 1]),
        Err(Error::Blob(BlobError::Length { .. }))
    ));
    let mut c = b.clone();
    let mid = b.len() / 2;
    c[mid] ^= 0x10;
    assert!(matches!(
        CoefficientSet::from_blob(&c),
        Err(Error::Blob(BlobError::Crc { .. }))
    ));
    let mut small = [0u8; 64];
    assert_eq!(
        builtin::paper().to_blob(&mut small),
        Err(Error::Blob(BlobError::BufferTooSmall { capacity: 64 }))
    );
}

#[test]
fn every_single_bit_flip_is_rejected() {
    let b = blob(&builtin::paper());
    for i in 0..b.len() {
        for bit in 0..8 {
            let mut c = b.clone();
            c[i] ^= 1 << bit;
            assert!(
                CoefficientSet::from_blob(&c).is_err(),
                "flip of bit {bit} of byte {i} accepted"
            );
        }
    }
}

#[test]
fn non_finite_coefficients_and_impossible_ranges_are_rejected() {
    let set = builtin::paper();
    let b = blob(&set);
    // Replace Y2's intercept (an f64 in the payload) by NaN and by +inf.
    let needle = set.max_load.terms()[0].value.to_le_bytes();
    let at = b
        .windows(8)
        .position(|w| w == needle)
        .expect("intercept bytes in the payload");
    for bad in [f64::NAN, f64::INFINITY] {
        let mut c = b.clone();
        c[at..at + 8].copy_from_slice(&bad.to_le_bytes());
        assert_eq!(
            CoefficientSet::from_blob(&reseal(c)),
            Err(Error::NonFinite("coefficient"))
        );
    }
    // Impossible ranges: min >= max, and a negative pellet diameter.
    let mut r = set.clone();
    r.moisture_range_pct.min = 20.0;
    assert!(
        matches!(CoefficientSet::from_blob(&blob(&r)), Err(Error::OutOfRange { value, .. }) if value == 20.0)
    );
    let mut d = set.clone();
    d.pellet.diameter_m = -1.0;
    assert!(
        matches!(CoefficientSet::from_blob(&blob(&d)), Err(Error::OutOfRange { value, .. }) if value == -1.0)
    );
    let mut a = set.clone();
    a.inverse.anchor_coded[2] = 1.5;
    assert!(
        matches!(CoefficientSet::from_blob(&blob(&a)), Err(Error::OutOfRange { value, .. }) if value == 1.5)
    );
    let mut v = set;
    v.format_version = FORMAT_VERSION + 7;
    assert!(matches!(v.validate(), Err(Error::InvalidModel(_))));
    assert_eq!(
        CoefficientSet::from_blob(&blob(&v)),
        Err(Error::Blob(BlobError::UnsupportedVersion {
            found: FORMAT_VERSION + 7,
            supported: FORMAT_VERSION
        }))
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    /// Arbitrary bytes: an error or a valid set, never a panic.
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..1200)) {
        let _ = CoefficientSet::from_blob(&bytes);
    }

    /// Arbitrary payloads behind a valid header and CRC, so the decoder and
    /// the validator see them.
    #[test]
    fn sealed_arbitrary_payloads_never_panic(payload in proptest::collection::vec(any::<u8>(), 0..1200)) {
        let mut b = b"FBCS".to_vec();
        b.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        b.extend_from_slice(&[0, 0, 0, 0, 0, 0]);
        b.extend_from_slice(&payload);
        b.extend_from_slice(&[0; 4]);
        let _ = CoefficientSet::from_blob(&reseal(b));
    }

    /// The real blob with a few bytes mutated and re-sealed: deep decoder and
    /// validator paths.
    #[test]
    fn mutated_real_blobs_never_panic(edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6)) {
        let mut b = blob(&builtin::paper());
        let n = b.len() - BLOB_HEADER_LEN - BLOB_TRAILER_LEN;
        for (i, v) in edits {
            let k = BLOB_HEADER_LEN + i.index(n);
            b[k] = v;
        }
        if let Ok(s) = CoefficientSet::from_blob(&reseal(b)) {
            prop_assert!(s.validate().is_ok());
        }
    }
}

#[test]
fn in_place_decoding_agrees_with_from_blob() {
    let set = builtin::paper();
    let b = blob(&set);
    // Start from a different set, so every field must be overwritten.
    let mut other = set.clone();
    other.fixed_c_pa = 1.0;
    other.table.clear();
    other.pellet.length_m = 1.0;
    CoefficientSet::from_blob_into(&b, &mut other).expect("valid blob");
    assert_eq!(other, set);
    // Straight into a predictor: the same one `new` compiles.
    let mut scratch2 = builtin::paper();
    scratch2.name.clear();
    let p = fertibond_predictor::Predictor::from_blob_into(&b, &mut scratch2).expect("valid blob");
    assert_eq!(
        p,
        fertibond_predictor::Predictor::new(&set).expect("compiles")
    );
    assert_eq!(scratch2, set);
    let mut c = b.clone();
    c[20] ^= 4;
    let mut scratch = set.clone();
    assert!(fertibond_predictor::Predictor::from_blob_into(&c, &mut scratch).is_err());
    assert_eq!(
        CoefficientSet::from_blob_into(&c, &mut scratch),
        CoefficientSet::from_blob(&c).map(|_| ())
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1500))]

    /// In-place decoding of mutated, re-sealed blobs: never a panic, and the
    /// same verdict and set as `from_blob`.
    #[test]
    fn in_place_decoding_of_mutated_blobs(edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6)) {
        let mut b = blob(&builtin::paper());
        let n = b.len() - BLOB_HEADER_LEN - BLOB_TRAILER_LEN;
        for (i, v) in edits {
            b[BLOB_HEADER_LEN + i.index(n)] = v;
        }
        let b = reseal(b);
        let mut scratch = builtin::paper();
        let into = CoefficientSet::from_blob_into(&b, &mut scratch);
        match CoefficientSet::from_blob(&b) {
            Ok(s) => {
                prop_assert!(into.is_ok());
                prop_assert_eq!(scratch, s);
            }
            Err(e) => prop_assert_eq!(into, Err(e)),
        }
    }
}
