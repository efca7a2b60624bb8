//! Output files, written atomically, and the `--stats` JSON object.
#![forbid(unsafe_code)]

use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};
use crate::render::{Frame, StepStats};

/// Output formats, chosen by the file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// 8-bit sRGB PNG.
    Png,
}

impl Format {
    /// The format `path`'s extension names.
    ///
    /// # Errors
    /// [`Error::BadSetting`] for any other extension.
    pub fn from_path(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("png") => Ok(Self::Png),
            _ => Err(Error::BadSetting(format!(
                "cannot tell the output format of {}: use a .png file name",
                path.display()
            ))),
        }
    }
}

/// Checks before rendering that `path` can be written: a known format and an
/// existing directory.
///
/// # Errors
/// [`Error::BadSetting`] naming the problem.
pub fn check_output_path(path: &Path) -> Result<Format> {
    let format = Format::from_path(path)?;
    let dir = parent_dir(path);
    if !dir.is_dir() {
        return Err(Error::BadSetting(format!("the output directory {} does not exist", dir.display())));
    }
    if path.is_dir() {
        return Err(Error::BadSetting(format!("the output {} is a directory", path.display())));
    }
    Ok(format)
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Writes `bytes` to `path` atomically: to a temporary file beside it, flushed to
/// disk, then renamed over `path`. A failure leaves no partial file behind.
///
/// # Errors
/// [`Error::Io`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = parent_dir(path).join(format!(".{name}.tmp{}", std::process::id()));
    let io = |source| Error::Io { path: path.to_path_buf(), source };
    let written = (|| {
        let mut file = fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    written.map_err(io)
}

/// Encodes `frame` in `format`.
///
/// # Errors
/// [`Error::Encode`].
pub fn encode(frame: &Frame, format: Format, path: &Path) -> Result<Vec<u8>> {
    match format {
        Format::Png => {
            let mut out = Vec::new();
            let encoder = image::codecs::png::PngEncoder::new(&mut out);
            image::ImageEncoder::write_image(
                encoder,
                &frame.to_srgb8(),
                frame.width,
                frame.height,
                image::ExtendedColorType::Rgba8,
            )
            .map_err(|e| Error::Encode { path: path.to_path_buf(), message: e.to_string() })?;
            Ok(out)
        }
    }
}

/// Encodes `frame` and writes it atomically to `path`, format from the extension.
///
/// # Errors
/// [`Error::BadSetting`], [`Error::Encode`] or [`Error::Io`].
pub fn save(frame: &Frame, path: &Path) -> Result<()> {
    let format = Format::from_path(path)?;
    write_atomic(path, &encode(frame, format, path)?)
}

/// `timings_ms` of the stats object.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct TimingsMs {
    /// Instance and device creation.
    pub init: f64,
    /// GLSL → SPIR-V at run time (0 for bundled scenes).
    pub compile: f64,
    /// Shader module and pipeline creation.
    pub pipeline: f64,
    /// The dispatch, from GPU timestamps.
    pub dispatch: f64,
    /// Copies back to the host.
    pub readback: f64,
    /// Image encoding and writing.
    pub encode: f64,
    /// Wall time of the whole run.
    pub total: f64,
}

/// The `--stats` object (schema in DESIGN.md; later work adds fields).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stats {
    /// Scene name.
    pub scene: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Device name.
    pub device: String,
    /// "compute".
    pub pipeline: &'static str,
    /// What the picture shows.
    pub view: crate::render::View,
    /// How rays found the surface.
    pub tracer: crate::render::Tracer,
    /// "bundled" (compiled at build time), "hit" or "miss" (run-time cache).
    pub shader_cache: &'static str,
    /// Where the time went.
    pub timings_ms: TimingsMs,
    /// Primary-ray steps.
    pub steps: StepStats,
    /// map() evaluations by purpose.
    pub map_evals: crate::render::MapEvals,
    /// Primary rays that stopped at the step cap.
    pub capped: u64,
    /// The step cap.
    pub max_steps: u32,
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("marcher-output-{}-{name}", std::process::id()));
        fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    #[test]
    fn atomic_write_replaces_whole_files_and_leaves_no_temporary() {
        let dir = temp("replace");
        let path = dir.join("out.png");
        write_atomic(&path, b"first").expect("write");
        write_atomic(&path, b"second").expect("write");
        assert_eq!(fs::read(&path).expect("read"), b"second");
        let names: Vec<_> =
            fs::read_dir(&dir).expect("dir").filter_map(Result::ok).map(|e| e.file_name()).collect();
        assert_eq!(names, [std::ffi::OsString::from("out.png")]);
    }

    #[test]
    fn a_failed_write_leaves_nothing() {
        let dir = temp("fail");
        // The target is an existing directory: the rename fails after the data
        // was written, and the temporary file must be gone.
        let target = dir.join("taken.png");
        fs::create_dir_all(target.join("inner")).expect("dir");
        let err = write_atomic(&target, b"data").expect_err("cannot replace a directory");
        assert!(err.to_string().contains("taken.png"), "{err}");
        let names: Vec<_> =
            fs::read_dir(&dir).expect("dir").filter_map(Result::ok).map(|e| e.file_name()).collect();
        assert_eq!(names, [std::ffi::OsString::from("taken.png")]);
    }

    #[test]
    fn format_follows_the_extension() {
        assert_eq!(Format::from_path(Path::new("a/b.PNG")).expect("png"), Format::Png);
        assert!(Format::from_path(Path::new("a.jpg")).is_err());
        assert!(Format::from_path(Path::new("noext")).is_err());
    }
}
