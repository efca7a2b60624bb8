//! Output files, written atomically, and the `--stats` JSON object.
#![forbid(unsafe_code)]

use std::path::Path;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::render::{Frame, StepStats, View};
use crate::util;

/// Output formats, chosen by the file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// 8-bit PNG: the shaded view sRGB-encoded, the others as display values.
    Png,
    /// OpenEXR, uncompressed 32-bit float: shaded linear RGBA, depth as `Z`
    /// (+inf for misses), normals as RGB = xyz, steps as `Y`.
    Exr,
}

impl Format {
    /// The format `path`'s extension names.
    ///
    /// # Errors
    /// [`Error::BadSetting`] for any other extension.
    pub fn from_path(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("png") => Ok(Self::Png),
            Some("exr") => Ok(Self::Exr),
            _ => Err(Error::BadSetting(format!(
                "cannot tell the output format of {}: use a .png or .exr file name",
                path.display()
            ))),
        }
    }
}

impl Format {
    /// Refuses a view that makes no sense in this format.
    ///
    /// # Errors
    /// [`Error::BadSetting`] naming the pair.
    pub fn check_view(self, view: View) -> Result<()> {
        if self == Self::Exr && view == View::Distance {
            return Err(Error::BadSetting(
                "the distance view is a picture (colours and contour lines), not data: write it as .png"
                    .into(),
            ));
        }
        Ok(())
    }
}

/// Checks before rendering that `path` can be written: a known format and an
/// existing directory.
///
/// # Errors
/// [`Error::BadSetting`] naming the problem.
pub fn check_output_path(path: &Path) -> Result<Format> {
    let format = Format::from_path(path)?;
    let dir = util::parent_dir(path);
    if !dir.is_dir() {
        return Err(Error::BadSetting(format!("the output directory {} does not exist", dir.display())));
    }
    if path.is_dir() {
        return Err(Error::BadSetting(format!("the output {} is a directory", path.display())));
    }
    Ok(format)
}

/// Writes `bytes` to `path` atomically ([`crate::util::write_atomic`]).
///
/// # Errors
/// [`Error::Io`], naming `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    util::write_atomic(path, bytes).map_err(|source| Error::Io { path: path.to_path_buf(), source })
}

/// The float channels an EXR of `frame` holds, sorted by name as EXR requires.
fn exr_channels(frame: &Frame) -> Result<Vec<(&'static str, Vec<f32>)>> {
    let c = |k: usize| frame.color.iter().map(|p| p[k]).collect::<Vec<f32>>();
    #[allow(clippy::cast_precision_loss)]
    Ok(match frame.view {
        View::Shaded => vec![("A", c(3)), ("B", c(2)), ("G", c(1)), ("R", c(0))],
        View::Depth => vec![("Z", frame.pixels.iter().map(|p| p.depth).collect())],
        View::Normals => vec![
            ("B", frame.pixels.iter().map(|p| p.normal_z).collect()),
            ("G", frame.pixels.iter().map(|p| p.normal_y).collect()),
            ("R", frame.pixels.iter().map(|p| p.normal_x).collect()),
        ],
        View::Steps => vec![("Y", frame.pixels.iter().map(|p| p.steps as f32).collect())],
        View::Distance => return Err(Error::BadSetting("the distance view cannot be written as EXR".into())),
    })
}

/// An uncompressed single-part scanline OpenEXR file of 32-bit float channels.
fn encode_exr(width: u32, height: u32, channels: &[(&str, Vec<f32>)]) -> Vec<u8> {
    fn attr(out: &mut Vec<u8>, name: &str, kind: &str, value: &[u8]) {
        for s in [name, kind] {
            out.extend_from_slice(s.as_bytes());
            out.push(0);
        }
        out.extend_from_slice(&u32::try_from(value.len()).unwrap_or(0).to_le_bytes());
        out.extend_from_slice(value);
    }
    let i32s = |v: &[i32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let (w, h) = (i32::try_from(width).unwrap_or(0), i32::try_from(height).unwrap_or(0));
    let mut out = vec![0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0];
    let mut chlist = Vec::new();
    for (name, _) in channels {
        chlist.extend_from_slice(name.as_bytes());
        chlist.push(0);
        chlist.extend_from_slice(&i32s(&[2, 0, 1, 1])); // FLOAT, pLinear + reserved, x/y sampling
    }
    chlist.push(0);
    attr(&mut out, "channels", "chlist", &chlist);
    attr(&mut out, "compression", "compression", &[0]);
    attr(&mut out, "dataWindow", "box2i", &i32s(&[0, 0, w - 1, h - 1]));
    attr(&mut out, "displayWindow", "box2i", &i32s(&[0, 0, w - 1, h - 1]));
    attr(&mut out, "lineOrder", "lineOrder", &[0]);
    attr(&mut out, "pixelAspectRatio", "float", &1.0_f32.to_le_bytes());
    attr(&mut out, "screenWindowCenter", "v2f", &[0; 8]);
    attr(&mut out, "screenWindowWidth", "float", &1.0_f32.to_le_bytes());
    out.push(0);
    let width = width as usize;
    let line_bytes = 8 + width * 4 * channels.len();
    let table_start = out.len();
    let first_line = table_start + 8 * height as usize;
    for y in 0..height as usize {
        out.extend_from_slice(&((first_line + y * line_bytes) as u64).to_le_bytes());
    }
    for y in 0..height {
        out.extend_from_slice(&y.to_le_bytes());
        out.extend_from_slice(&u32::try_from(width * 4 * channels.len()).unwrap_or(0).to_le_bytes());
        let row = y as usize * width;
        for (_, data) in channels {
            for v in &data[row..row + width] {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    out
}

/// Encodes `frame` in `format`.
///
/// # Errors
/// [`Error::Encode`], or [`Error::BadSetting`] for a view the format cannot hold.
pub fn encode(frame: &Frame, format: Format, path: &Path) -> Result<Vec<u8>> {
    match format {
        Format::Exr => {
            format.check_view(frame.view)?;
            Ok(encode_exr(frame.width, frame.height, &exr_channels(frame)?))
        }
        Format::Png => encode_png(frame.width, frame.height, &frame.to_srgb8(), path),
    }
}

/// Encodes `width`×`height` RGBA8 pixels as a PNG (`path` names it in errors).
///
/// # Errors
/// [`Error::Encode`].
pub fn encode_png(width: u32, height: u32, rgba: &[u8], path: &Path) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new(&mut out);
    image::ImageEncoder::write_image(encoder, rgba, width, height, image::ExtendedColorType::Rgba8)
        .map_err(|e| Error::Encode { path: path.to_path_buf(), message: e.to_string() })?;
    Ok(out)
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
    /// Which pipeline ran the shaders.
    pub pipeline: crate::render::PipelineKind,
    /// The compute dispatch's workgroup order, resolved (`null` for the fragment pass).
    pub workgroup_order: Option<crate::render::WorkgroupOrder>,
    /// The compute dispatch's lanes (`null` for the fragment pass).
    pub lanes: Option<crate::render::Lanes>,
    /// The pixels each invocation rendered (1 for the fragment pass).
    pub pixels_per_invocation: u32,
    /// What the picture shows.
    pub view: View,
    /// How rays found the surface.
    pub tracer: crate::render::Tracer,
    /// Sphere-tracing strategy.
    pub strategy: crate::render::Strategy,
    /// Hit threshold (absolute for plain, pixel footprints otherwise).
    pub eps: f32,
    /// Relaxation factor ω.
    pub omega: f32,
    /// The far distance used.
    pub max_dist: f64,
    /// "bundled" (compiled at build time), "hit" or "miss" (run-time cache).
    pub shader_cache: &'static str,
    /// Where the time went.
    pub timings_ms: TimingsMs,
    /// Primary-ray steps.
    pub steps: StepStats,
    /// map() evaluations by purpose.
    pub map_evals: crate::render::MapEvals,
    /// Whether table unions skipped children by their bounds (`--no-skip`: false).
    pub skip: bool,
    /// Whether the cone pre-pass ran (`--cone`).
    pub cone: bool,
    /// Primitive functions evaluated, for every purpose.
    pub primitive_evals: u64,
    /// Bound tests (a subtree's or a table node's box), for every purpose.
    pub bound_tests: u64,
    /// Bound tests that skipped.
    pub skips: u64,
    /// Skips that every lane of the subgroup testing a box at that moment made
    /// too: on a SIMD device only those save work.
    pub coherent_skips: u64,
    /// Primary rays that stopped at the step cap.
    pub capped: u64,
    /// The step cap.
    pub max_steps: u32,
    /// Error against the CPU reference (`--error`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<crate::reference::ErrorReport>,
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_names_the_file() {
        let dir = crate::testing::TempDir::new("output-fail");
        let target = dir.join("taken.png");
        std::fs::create_dir_all(target.join("inner")).expect("dir");
        let err = write_atomic(&target, b"data").expect_err("cannot replace a directory");
        assert!(matches!(err, Error::Io { .. }) && err.to_string().contains("taken.png"), "{err}");
    }

    #[test]
    fn format_follows_the_extension() {
        assert_eq!(Format::from_path(Path::new("a/b.PNG")).expect("png"), Format::Png);
        assert!(Format::from_path(Path::new("a.jpg")).is_err());
        assert!(Format::from_path(Path::new("noext")).is_err());
    }
}
