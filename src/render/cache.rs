//! The run-time shader cache: SPIR-V of scene files, on disk, keyed by everything
//! the code depends on. A corrupt or unreadable entry is recompiled, never trusted.
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

use crate::util::{load_blob, store_blob};

/// Where compiled scene shaders are kept: `$MARCHER_CACHE_DIR`, else
/// `$XDG_CACHE_HOME/marcher`, else `~/.cache/marcher`; `None` if none is known.
#[must_use]
pub fn default_dir() -> Option<PathBuf> {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    var("MARCHER_CACHE_DIR")
        .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("marcher")))
        .or_else(|| var("HOME").map(|h| h.join(".cache").join("marcher")))
}

const MAGIC: &[u8; 8] = b"MRCHSPV1";

fn path_for(dir: &Path, key: u64, entry: &str) -> PathBuf {
    dir.join(format!("{key:016x}-{entry}.spv"))
}

/// The cached SPIR-V for `key`, if a whole, uncorrupted entry is there.
#[must_use]
pub fn load(dir: &Path, key: u64, entry: &str) -> Option<Vec<u32>> {
    let body = load_blob(&path_for(dir, key, entry), MAGIC, key)?;
    if body.len() % 4 != 0 {
        return None;
    }
    let words: Vec<u32> =
        body.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    (words.first() == Some(&0x0723_0203)).then_some(words)
}

/// Stores SPIR-V for `key`. Failing to write only costs a recompile next time.
pub fn store(dir: &Path, key: u64, entry: &str, words: &[u32]) {
    let body: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    store_blob(&path_for(dir, key, entry), MAGIC, key, &body);
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_corruption() {
        let dir = crate::testing::TempDir::new("cache-unit");
        let words = [0x0723_0203, 1, 2, 3];
        store(&dir, 42, "x.comp", &words);
        assert_eq!(load(&dir, 42, "x.comp").expect("hit"), words);
        assert!(load(&dir, 43, "x.comp").is_none(), "another key misses");
        let path = path_for(&dir, 42, "x.comp");
        let mut bytes = std::fs::read(&path).expect("read");
        bytes[30] ^= 0xff;
        std::fs::write(&path, &bytes).expect("corrupt");
        assert!(load(&dir, 42, "x.comp").is_none(), "a corrupt entry is not trusted");
        std::fs::write(&path, &bytes[..20]).expect("truncate");
        assert!(load(&dir, 42, "x.comp").is_none(), "a truncated entry is not trusted");
    }
}
