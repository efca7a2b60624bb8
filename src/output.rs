//! Output files, written atomically, and the `--stats` JSON object.
#![forbid(unsafe_code)]

use std::io::Write as _;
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

/// The names of the float channels an EXR of `view` holds, sorted as EXR requires.
fn exr_channel_names(view: View) -> Result<&'static [&'static str]> {
    Ok(match view {
        View::Shaded => &["A", "B", "G", "R"],
        View::Depth => &["Z"],
        View::Normals => &["B", "G", "R"],
        View::Steps => &["Y"],
        View::Distance => return Err(Error::BadSetting("the distance view cannot be written as EXR".into())),
    })
}

/// The float channels of `frame`'s pixels, in [`exr_channel_names`]' order.
fn exr_channels(frame: &Frame) -> Result<Vec<Vec<f32>>> {
    let c = |k: usize| frame.color.iter().map(|p| p[k]).collect::<Vec<f32>>();
    #[allow(clippy::cast_precision_loss)]
    Ok(match frame.view {
        View::Shaded => vec![c(3), c(2), c(1), c(0)],
        View::Depth => vec![frame.pixels.iter().map(|p| p.depth).collect()],
        View::Normals => vec![
            frame.pixels.iter().map(|p| p.normal_z).collect(),
            frame.pixels.iter().map(|p| p.normal_y).collect(),
            frame.pixels.iter().map(|p| p.normal_x).collect(),
        ],
        View::Steps => vec![frame.pixels.iter().map(|p| p.steps as f32).collect()],
        View::Distance => return Err(Error::BadSetting("the distance view cannot be written as EXR".into())),
    })
}

/// The header and line offset table of an uncompressed single-part scanline
/// OpenEXR file of 32-bit float `channels`; the lines follow, each
/// [`exr_line_bytes`] long.
fn exr_header(width: u32, height: u32, channels: &[&str]) -> Vec<u8> {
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
    for name in channels {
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
    let line_bytes = exr_line_bytes(width, channels.len());
    let first_line = out.len() as u64 + 8 * u64::from(height);
    for y in 0..u64::from(height) {
        out.extend_from_slice(&(first_line + y * line_bytes).to_le_bytes());
    }
    out
}

/// Bytes of one line of the EXR [`exr_header`] describes: its row number, its
/// size and `channels` × `width` floats.
fn exr_line_bytes(width: u32, channels: usize) -> u64 {
    8 + u64::from(width) * 4 * channels as u64
}

/// Where an image's rows go as they are rendered: a PNG or EXR encoder
/// writing into a file or a buffer. Rows come band by band, top to bottom
/// ([`RowSink::push`]); the image is whole once all its rows are in.
pub struct RowSink<'w> {
    /// The PNG encoder's stream of rows, or the EXR file after its header.
    out: &'w mut (dyn std::io::Write + 'w),
    format: Format,
    view: View,
    width: u32,
    height: u32,
    next_row: u32,
    path: &'w Path,
}

impl std::fmt::Debug for RowSink<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RowSink")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("next_row", &self.next_row)
            .finish_non_exhaustive()
    }
}

impl RowSink<'_> {
    /// Adds `frame`'s rows (its colour; for an EXR of a data view, its
    /// record), the next rows of the image: `frame` must be as wide as the
    /// image and no taller than what is left of it.
    ///
    /// # Errors
    /// [`Error::BadSetting`] for a frame that does not fit, [`Error::Encode`]
    /// or [`Error::Io`] from the encoder.
    pub fn push(&mut self, frame: &Frame) -> Result<()> {
        if frame.width != self.width || frame.height > self.height - self.next_row || frame.view != self.view
        {
            return Err(Error::BadSetting(format!(
                "a {}×{} {:?} band does not fit rows {}.. of the {}×{} {:?} image {}",
                frame.width,
                frame.height,
                frame.view,
                self.next_row,
                self.width,
                self.height,
                self.view,
                self.path.display()
            )));
        }
        let io = |source| Error::Io { path: self.path.to_path_buf(), source };
        let w = &mut self.out;
        match self.format {
            Format::Png => {
                // Row by row, so the encoder sees the same writes however the
                // rows were split into bands (and writes the same bytes).
                let rgba = frame.to_srgb8();
                for row in rgba.chunks(4 * self.width as usize) {
                    w.write_all(row).map_err(io)?;
                }
            }
            Format::Exr => {
                if frame.color.is_empty() {
                    return Err(Error::BadSetting(format!(
                        "an EXR holds linear colour, and this frame holds sRGB 8-bit (RenderSettings::srgb8): {}",
                        self.path.display()
                    )));
                }
                if frame.view != View::Shaded && frame.pixels.len() != frame.color.len() {
                    return Err(Error::BadSetting(format!(
                        "an EXR of the {:?} view needs the frame's per-pixel data (RenderSettings::pixel_data)",
                        frame.view
                    )));
                }
                let channels = exr_channels(frame)?;
                let width = self.width as usize;
                let mut line = Vec::with_capacity(
                    usize::try_from(exr_line_bytes(self.width, channels.len())).unwrap_or(0),
                );
                for y in 0..frame.height {
                    line.clear();
                    line.extend_from_slice(&(self.next_row + y).to_le_bytes());
                    line.extend_from_slice(
                        &u32::try_from(width * 4 * channels.len()).unwrap_or(0).to_le_bytes(),
                    );
                    let row = y as usize * width;
                    for data in &channels {
                        for v in &data[row..row + width] {
                            line.extend_from_slice(&v.to_le_bytes());
                        }
                    }
                    w.write_all(&line).map_err(io)?;
                }
            }
        }
        self.next_row += frame.height;
        Ok(())
    }

    /// Adds whole rows of 8-bit RGBA (sRGB) to a PNG, as [`RowSink::push`]
    /// adds a frame's.
    ///
    /// # Errors
    /// [`Error::BadSetting`] for an EXR, a part of a row or more rows than are
    /// left; [`Error::Io`] from the encoder.
    pub fn push_rgba8(&mut self, rgba: &[u8]) -> Result<()> {
        let row_bytes = 4 * self.width as usize;
        let rows = rgba.len() / row_bytes.max(1);
        if self.format != Format::Png
            || rgba.len() % row_bytes.max(1) != 0
            || rows > (self.height - self.next_row) as usize
        {
            return Err(Error::BadSetting(format!(
                "{} bytes are not whole RGBA8 rows of the rest of the {}×{} PNG {}",
                rgba.len(),
                self.width,
                self.height,
                self.path.display()
            )));
        }
        for row in rgba.chunks(row_bytes) {
            self.out.write_all(row).map_err(|source| Error::Io { path: self.path.to_path_buf(), source })?;
        }
        self.next_row += u32::try_from(rows).unwrap_or(u32::MAX);
        Ok(())
    }
}

/// Encodes a `width`×`height` image of `view` in `format` into `out`, its
/// rows pushed by `fill`; a PNG carries the `text` chunks (keyword, text).
/// The same rows give the same bytes however they were split into bands.
///
/// # Errors
/// `fill`'s error; [`Error::Encode`] or [`Error::Io`] (naming `path`) from
/// the encoder; [`Error::BadSetting`] where `fill` left rows out.
pub fn encode_rows(
    out: &mut dyn std::io::Write,
    path: &Path,
    format: Format,
    (view, width, height): (View, u32, u32),
    text: &[(String, String)],
    fill: impl FnOnce(&mut RowSink<'_>) -> Result<()>,
) -> Result<()> {
    format.check_view(view)?;
    let encode = |e: png::EncodingError| Error::Encode { path: path.to_path_buf(), message: e.to_string() };
    let short = |next: u32| Error::BadSetting(format!("{} got {next} of its {height} rows", path.display()));
    match format {
        Format::Png => {
            let mut encoder = png::Encoder::new(out, width, height);
            encoder.set_color(png::ColorType::Rgba);
            encoder.set_depth(png::BitDepth::Eight);
            encoder.set_compression(png::Compression::Fast);
            for (k, t) in text {
                encoder.add_text_chunk(k.clone(), t.clone()).map_err(encode)?;
            }
            let mut writer = encoder.write_header().map_err(encode)?;
            let mut stream = writer.stream_writer().map_err(encode)?;
            let mut sink = RowSink { out: &mut stream, format, view, width, height, next_row: 0, path };
            fill(&mut sink)?;
            if sink.next_row != height {
                return Err(short(sink.next_row));
            }
            stream.finish().map_err(encode)?;
            writer.finish().map_err(encode)
        }
        Format::Exr => {
            let names = exr_channel_names(view)?;
            out.write_all(&exr_header(width, height, names))
                .map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
            let mut sink = RowSink { out, format, view, width, height, next_row: 0, path };
            fill(&mut sink)?;
            if sink.next_row != height {
                return Err(short(sink.next_row));
            }
            Ok(())
        }
    }
}

/// [`encode_rows`] into the file `path`, atomically: nothing is there until
/// every row is in, and a failure leaves no file (nor a temporary).
///
/// # Errors
/// As [`encode_rows`].
pub fn write_rows(
    path: &Path,
    format: Format,
    image: (View, u32, u32),
    text: &[(String, String)],
    fill: impl FnOnce(&mut RowSink<'_>) -> Result<()>,
) -> Result<()> {
    let failed = util::write_atomic_with(path, |file| {
        encode_rows(file, path, format, image, text, fill).map_err(Failed::Other)
    });
    failed.map_err(|f| match f {
        Failed::Io(source) => Error::Io { path: path.to_path_buf(), source },
        Failed::Other(e) => e,
    })
}

/// Why [`write_rows`] failed: the temporary file's I/O, or the encoding.
enum Failed {
    Io(std::io::Error),
    Other(Error),
}

impl From<std::io::Error> for Failed {
    fn from(e: std::io::Error) -> Self {
        Self::Io(e)
    }
}

/// Encodes `frame` in `format`.
///
/// # Errors
/// [`Error::Encode`], or [`Error::BadSetting`] for a view the format cannot hold.
pub fn encode(frame: &Frame, format: Format, path: &Path) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    encode_rows(&mut out, path, format, (frame.view, frame.width, frame.height), &[], |sink| {
        sink.push(frame)
    })?;
    Ok(out)
}

/// Encodes `width`×`height` RGBA8 pixels as a PNG (`path` names it in errors).
///
/// # Errors
/// [`Error::Encode`].
pub fn encode_png(width: u32, height: u32, rgba: &[u8], path: &Path) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    encode_rows(&mut out, path, Format::Png, (View::Shaded, width, height), &[], |sink| {
        sink.push_rgba8(rgba)
    })?;
    Ok(out)
}

/// Encodes `frame` and writes it atomically to `path`, format from the extension.
///
/// # Errors
/// [`Error::BadSetting`], [`Error::Encode`] or [`Error::Io`].
pub fn save(frame: &Frame, path: &Path) -> Result<()> {
    let format = Format::from_path(path)?;
    write_rows(path, format, (frame.view, frame.width, frame.height), &[], |sink| sink.push(frame))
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
    /// Device type: "discrete", "integrated", "virtual", "cpu" or "other".
    pub device_kind: &'static str,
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
    /// Whether the bound tests in front of union children ran too
    /// (`--inline-bound-tests`; by default on a GPU, not on a CPU device).
    pub inline_bound_tests: bool,
    /// Whether the cone pre-pass ran (`--cone`).
    pub cone: bool,
    /// Whether rays with no plane behind them were asked to take the finer
    /// threshold (`--coarse-silhouettes`: false; `relative` only, on fields
    /// that bound the distance).
    pub fine_silhouettes: bool,
    /// Rows of sky filled rather than marched (`--no-skip-sky`: 0).
    pub sky_rows: u32,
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
