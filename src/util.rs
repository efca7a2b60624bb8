//! The pieces every layer may use: a stable hash, checked blobs on disk, and
//! atomic file writes. Nothing here knows about scenes, frames or Vulkan.
#![forbid(unsafe_code)]

use std::fs;
use std::io::Write as _;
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

/// The body of a checked entry at `path`: magic, key, length, body, checksum.
/// `None` unless the whole entry is there and uncorrupted.
#[must_use]
pub fn load_blob(path: &Path, magic: &[u8; 8], key: u64) -> Option<Vec<u8>> {
    let bytes = fs::read(path).ok()?;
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
    if path.parent().map_or(true, |d| fs::create_dir_all(d).is_ok()) {
        let _ = write_atomic(path, &bytes);
    }
}

/// The folder a file at `path` lies in (`.` for a bare name).
#[must_use]
pub fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// How many temporaries [`write_atomic`] has named in this process.
static TEMP_CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Writes `bytes` to `path` atomically: to a temporary file beside it, flushed to
/// disk, then renamed over `path`. A failure leaves no partial file behind. The
/// temporary's name is new for every call (process id and a counter), and it
/// is created only where no file of that name exists, so writers in other
/// threads or processes, or a temporary left by a crash, never share it.
///
/// # Errors
/// The I/O error of creating, writing, syncing or renaming.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// [`write_atomic`] for a file written piece by piece: `write` fills the
/// temporary through a buffer; only when it succeeds is the file flushed,
/// synced and renamed over `path`. On any error the temporary is removed.
///
/// # Errors
/// `write`'s error, or the I/O error of creating, syncing or renaming.
pub fn write_atomic_with<E: From<std::io::Error>>(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<fs::File>) -> Result<(), E>,
) -> Result<(), E> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    // A name already taken (a temporary a crashed process with this id left)
    // is passed over for the next.
    let (tmp, file) = (|| loop {
        let call = TEMP_CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tmp = parent_dir(path).join(format!(".{name}.{}-{call}.tmp", std::process::id()));
        match fs::File::options().write(true).create_new(true).open(&tmp) {
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            opened => return opened.map(|f| (tmp, f)),
        }
    })()?;
    let mut out = std::io::BufWriter::with_capacity(1 << 20, file);
    let written = write(&mut out).and_then(|()| {
        let file = out.into_inner().map_err(std::io::IntoInnerError::into_error)?;
        file.sync_all()?;
        drop(file);
        Ok(fs::rename(&tmp, path)?)
    });
    if written.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    written
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;

    fn temp(name: &str) -> crate::testing::TempDir {
        crate::testing::TempDir::new(&format!("output-{name}"))
    }

    fn names(dir: &Path) -> Vec<std::ffi::OsString> {
        fs::read_dir(dir).expect("dir").filter_map(Result::ok).map(|e| e.file_name()).collect()
    }

    #[test]
    fn writers_in_many_threads_never_share_a_temporary() {
        let dir = temp("threads");
        let path = dir.join("out.bin");
        let contents: Vec<Vec<u8>> = (0..4u8).map(|k| vec![k; 64 * 1024]).collect();
        std::thread::scope(|s| {
            for c in &contents {
                let path = &path;
                s.spawn(move || {
                    for _ in 0..25 {
                        write_atomic(path, c).expect("every write succeeds");
                    }
                });
            }
        });
        // The file is one writer's whole content, and nothing else is left.
        assert!(contents.contains(&fs::read(&path).expect("read")), "a torn file");
        assert_eq!(names(&dir), [std::ffi::OsString::from("out.bin")]);
    }

    #[test]
    fn a_temporary_left_by_a_crash_is_not_in_the_way() {
        let dir = temp("crash");
        let path = dir.join("out.png");
        // What writers with this process's id killed before their renames would
        // leave: temporaries at the next counter values (and a few more, for
        // the other tests' writes in between).
        let pid = std::process::id();
        let next = TEMP_CALLS.load(std::sync::atomic::Ordering::Relaxed);
        let stale: Vec<PathBuf> =
            (next..next + 64).map(|c| dir.join(format!(".out.png.{pid}-{c}.tmp"))).collect();
        for p in &stale {
            fs::write(p, b"stale").expect("stale");
        }
        write_atomic(&path, b"fresh").expect("written past the stale names");
        assert_eq!(fs::read(&path).expect("read"), b"fresh");
        assert!(stale.iter().all(|p| fs::read(p).expect("left alone") == b"stale"));
    }

    #[test]
    fn atomic_write_replaces_whole_files_and_leaves_no_temporary() {
        let dir = temp("replace");
        let path = dir.join("out.png");
        write_atomic(&path, b"first").expect("write");
        write_atomic(&path, b"second").expect("write");
        assert_eq!(fs::read(&path).expect("read"), b"second");
        assert_eq!(names(&dir), [std::ffi::OsString::from("out.png")]);
    }

    #[test]
    fn a_failed_write_leaves_nothing() {
        let dir = temp("fail");
        // The target is an existing directory: the rename fails after the data
        // was written, and the temporary file must be gone.
        let target = dir.join("taken.png");
        fs::create_dir_all(target.join("inner")).expect("dir");
        write_atomic(&target, b"data").expect_err("cannot replace a directory");
        assert_eq!(names(&dir), [std::ffi::OsString::from("taken.png")]);
    }
}
