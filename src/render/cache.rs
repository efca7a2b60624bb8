//! The run-time shader cache: SPIR-V of scene files, on disk, keyed by everything
//! the code depends on. A corrupt or unreadable entry is recompiled, never trusted.
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

/// 64-bit FNV-1a, stable across Rust versions (std's hashers are not).
#[derive(Clone, Copy, Debug)]
pub struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    /// Feeds bytes, then a separator so ("ab", "c") and ("a", "bc") differ.
    pub fn feed(&mut self, bytes: &[u8]) -> &mut Self {
        for b in bytes.iter().chain(&(bytes.len() as u64).to_le_bytes()) {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
        self
    }

    /// The hash so far.
    #[must_use]
    pub fn finish(&self) -> u64 {
        self.0
    }
}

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

/// The body of a checked entry at `path`: magic, key, length, body, checksum.
/// `None` unless the whole entry is there and uncorrupted.
#[must_use]
pub fn load_blob(path: &Path, magic: &[u8; 8], key: u64) -> Option<Vec<u8>> {
    let bytes = std::fs::read(path).ok()?;
    let header = bytes.get(..24)?;
    if &header[..8] != magic || header[8..16] != key.to_le_bytes() {
        return None;
    }
    let count = usize::try_from(u64::from_le_bytes(header[16..24].try_into().ok()?)).ok()?;
    let body = bytes.get(24..24usize.checked_add(count)?)?;
    let check = bytes.get(24 + count..)?;
    if check.len() != 8 || Fnv::default().feed(body).finish().to_le_bytes() != check {
        return None;
    }
    Some(body.to_vec())
}

/// Writes a checked entry (atomically). Failing to write only costs recomputing.
pub fn store_blob(path: &Path, magic: &[u8; 8], key: u64, body: &[u8]) {
    let mut bytes = Vec::with_capacity(body.len() + 32);
    bytes.extend_from_slice(magic);
    bytes.extend_from_slice(&key.to_le_bytes());
    bytes.extend_from_slice(&(body.len() as u64).to_le_bytes());
    bytes.extend_from_slice(body);
    bytes.extend_from_slice(&Fnv::default().feed(body).finish().to_le_bytes());
    if path.parent().map_or(true, |d| std::fs::create_dir_all(d).is_ok()) {
        let _ = crate::output::write_atomic(path, &bytes);
    }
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
