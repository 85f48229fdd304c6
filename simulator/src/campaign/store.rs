//! On-disk primitives: atomic writes and the settings hash.
//!
//! **Atomic write.** The bytes go to a temporary file in the same directory
//! (`.NAME.tmp-PID-N`), which is flushed to disk (`fsync`) and then renamed
//! over `NAME`. On POSIX file systems `rename(2)` within a directory is
//! atomic, so a reader (or a resumed campaign) sees either the old file or
//! the whole new one, never a torn one, whenever the process is killed.
//! Leftover temporaries from a killed process are ignored and removed by the
//! next plan.
//!
//! **Hash.** 64-bit FNV-1a (Fowler-Noll-Vo; offset basis
//! 0xcbf29ce484222325, prime 0x100000001b3) over the canonical JSON text
//! (serde_json's, whose key order is the struct's field order). It detects
//! changed settings; it is not a cryptographic digest, and it need not be:
//! nobody is trying to forge a campaign.

use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use super::CampaignError;

static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` atomically (temp file, fsync, rename).
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<(), CampaignError> {
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "file".into());
    let n = TMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.tmp-{}-{n}", std::process::id()));
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        Ok(())
    };
    if let Err(e) = write() {
        let _ = std::fs::remove_file(&tmp);
        return Err(CampaignError::io(&tmp, e));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        CampaignError::io(path, e)
    })
}

/// Removes leftover temporaries (`.NAME.tmp-*`) of killed writers in `dir`.
pub fn remove_temporaries(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        if name.starts_with('.') && name.contains(".tmp-") {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// 64-bit FNV-1a of `bytes`.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The hash of a value's canonical JSON, as 16 hex digits.
pub fn hash_json<T: serde::Serialize>(value: &T) -> Result<String, serde_json::Error> {
    let text = serde_json::to_string(value)?;
    Ok(format!("{:016x}", fnv1a64(text.as_bytes())))
}

/// Reads and parses a JSON file, naming it in the error.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, CampaignError> {
    let text = std::fs::read(path).map_err(|e| CampaignError::io(path, e))?;
    serde_json::from_slice(&text).map_err(|source| CampaignError::Json {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes a value as pretty JSON, atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), CampaignError> {
    let mut text = serde_json::to_vec_pretty(value).map_err(|source| CampaignError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    text.push(b'\n');
    atomic_write(path, &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_matches_reference_vectors() {
        // Reference values of the FNV-1a 64 specification (draft-eastlake-fnv).
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.json");
        atomic_write(&p, b"one").unwrap();
        atomic_write(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }
}
