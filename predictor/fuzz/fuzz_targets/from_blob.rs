//! Fuzzes `CoefficientSet::from_blob`: any bytes give an error or a valid
//! set, never a panic. Raw inputs mostly stop at the header checks, so each
//! input is also tried re-sealed (valid magic, version, length and CRC around
//! the fuzzer's bytes) to reach the postcard decoder and the validator; a set
//! that loads must also re-encode to the same blob and compile.
#![no_main]

use fertibond_predictor::{crc32, CoefficientSet, Predictor, FORMAT_VERSION, MAX_BLOB_LEN};
use libfuzzer_sys::fuzz_target;

fn check(bytes: &[u8]) {
    if let Ok(set) = CoefficientSet::from_blob(bytes) {
        assert!(set.validate().is_ok());
        assert!(Predictor::new(&set).is_ok());
        let mut out = [0u8; MAX_BLOB_LEN];
        let n = set.to_blob(&mut out).expect("a loaded set re-encodes");
        assert_eq!(CoefficientSet::from_blob(&out[..n]).as_ref(), Ok(&set));
    }
}

fuzz_target!(|data: &[u8]| {
    check(data);
    let mut sealed = Vec::with_capacity(data.len() + 16);
    sealed.extend_from_slice(b"FBCS");
    sealed.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    sealed.extend_from_slice(&[0, 0]);
    sealed.extend_from_slice(&(data.len() as u32).to_le_bytes());
    sealed.extend_from_slice(data);
    let crc = crc32(&sealed);
    sealed.extend_from_slice(&crc.to_le_bytes());
    check(&sealed);
});
