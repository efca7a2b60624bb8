//! Images in bands of rows. Past the memory cap a frame renders band by band,
//! each band's rows streamed into the PNG or EXR encoder ([`render_to_file`]),
//! so the whole image is never in memory. A batch job renders one tile (a band
//! of a still) per task (`marcher --tile I/N`, [`Tile`]) and [`merge`]
//! assembles the tiles into the image one process would have written, byte
//! for byte.
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::output::{self, Format};
use crate::render::{
    check_size, CompiledScene, Frame, RenderSettings, Renderer, Rows, View, BAND_ALIGN, BYTES_PER_PIXEL,
    COLOR_BYTES_PER_PIXEL,
};
use crate::util::Fnv;

/// The PNG text chunk's keyword that holds a tile's [`TileInfo`].
pub const TILE_KEYWORD: &str = "marcher-tile";

/// The most device memory a band takes when an image must be split: small
/// enough that a band, its read-back copy and its encoded rows stay well under
/// a GiB of host memory on a CPU device, large enough that bands stay few.
pub const BAND_BYTES: u64 = 128 << 20;

/// One of `count` tiles of a still: band `index` of its rows, each tile but
/// the last a whole number of [`BAND_ALIGN`] rows, so the tiles together
/// render what one process renders, bit for bit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    /// Which tile, from 0.
    pub index: u32,
    /// How many tiles.
    pub count: u32,
}

impl Tile {
    /// The rows of an image `height` tall that this tile renders.
    ///
    /// # Errors
    /// [`Error::BadSetting`] for an index past the count, or more tiles than
    /// the image has bands of [`BAND_ALIGN`] rows (some would have none).
    pub fn rows(self, height: u32) -> Result<Rows> {
        if self.count == 0 || self.index >= self.count {
            return Err(Error::BadSetting(format!(
                "tile {}/{} does not exist: tiles are numbered 0 to count − 1",
                self.index, self.count
            )));
        }
        let bands = height.div_ceil(BAND_ALIGN);
        if self.count > bands {
            return Err(Error::BadSetting(format!(
                "{} tiles of an image {height} rows tall leave some empty: tiles are whole bands of {BAND_ALIGN} rows, so at most {bands}",
                self.count
            )));
        }
        // Tile i takes bands ⌊i·bands/count⌋ up to the next tile's first.
        let band =
            |i: u32| u32::try_from(u64::from(i) * u64::from(bands) / u64::from(self.count)).unwrap_or(bands);
        let first = band(self.index) * BAND_ALIGN;
        let end = (band(self.index + 1) * BAND_ALIGN).min(height);
        Ok(Rows { first, count: end - first })
    }
}

/// What a tile file says about itself (its PNG text chunk [`TILE_KEYWORD`]).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TileInfo {
    /// Which tile.
    pub index: u32,
    /// Of how many.
    pub count: u32,
    /// The whole image's width.
    pub width: u32,
    /// The whole image's height.
    pub height: u32,
    /// The first row the tile holds.
    pub first_row: u32,
    /// The rows it holds.
    pub rows: u32,
    /// A hash of the scene, the settings but the rows, and marcher's version:
    /// tiles of different renders do not merge.
    pub render: String,
}

/// The hash [`TileInfo::render`] holds for `scene` rendered with `settings`.
#[must_use]
pub fn render_key(scene: &CompiledScene, settings: &RenderSettings) -> String {
    let whole = RenderSettings { rows: None, ..settings.clone() };
    let mut h = Fnv::default();
    h.feed(env!("CARGO_PKG_VERSION").as_bytes())
        .feed(crate::scene::to_text(&scene.scene).as_bytes())
        .feed(format!("{:?}", scene.code_key()).as_bytes())
        .feed(format!("{whole:?}").as_bytes());
    format!("{:016x}", h.finish())
}

/// The bands `settings`' rows render in: all at once where they take at most
/// `cap` bytes of device memory and fit the device, as one frame would; else
/// bands of whole multiples of [`BAND_ALIGN`] rows taking at most `cap` and
/// [`BAND_BYTES`] each. The command line's cap is [`crate::render::FRAME_MEMORY_CAP`].
///
/// # Errors
/// [`Error::BadSize`] where not even [`BAND_ALIGN`] rows fit.
pub fn bands(settings: &RenderSettings, renderer: &Renderer, cap: u64) -> Result<Vec<Rows>> {
    let rows = settings.band();
    let device = renderer.device();
    let bytes_per_row =
        u64::from(settings.width) * if settings.pixel_data { BYTES_PER_PIXEL } else { COLOR_BYTES_PER_PIXEL };
    if bytes_per_row * u64::from(rows.count) <= cap
        && check_size(settings.width, rows.count, settings.pixel_data, device).is_ok()
    {
        return Ok(vec![rows]);
    }
    let strips = (cap.min(BAND_BYTES) / bytes_per_row.max(1) / u64::from(BAND_ALIGN)).max(1);
    let per = u32::try_from(strips * u64::from(BAND_ALIGN)).unwrap_or(u32::MAX);
    // A band that does not fit names the image it is part of.
    check_size(settings.width, per.min(rows.count), settings.pixel_data, device).map_err(|e| match e {
        Error::BadSize { reason, .. } => {
            Error::BadSize { width: settings.width, height: settings.height, reason }
        }
        e => e,
    })?;
    let mut out = Vec::new();
    let mut first = rows.first;
    let end = rows.first + rows.count;
    while first < end {
        // A tile starts on a multiple of BAND_ALIGN, and so does every band after its first.
        let stop = first.saturating_add(per).min(end);
        out.push(Rows { first, count: stop - first });
        first = stop;
    }
    Ok(out)
}

/// What [`render_to_file`] rendered.
#[derive(Debug)]
pub struct Rendered {
    /// The bands it took.
    pub bands: usize,
    /// The whole frame, where it took one band (for `--stats` and
    /// `--error`); None where the image was split.
    pub frame: Option<Frame>,
    /// Milliseconds encoding and writing took, besides the rendering.
    pub encode_ms: f64,
}

/// Renders `settings`' image (or its rows, [`RenderSettings::rows`]) into the
/// file `path` band by band ([`bands`] under `cap`), each band's rows
/// encoded as it comes; a PNG carries the `text` chunks. Nothing is at `path`
/// until the last row is in.
///
/// # Errors
/// Any band's render error; [`Error::Encode`], [`Error::Io`] or
/// [`Error::BadSetting`] from the encoder.
pub fn render_to_file(
    renderer: &Renderer,
    scene: &CompiledScene,
    settings: &RenderSettings,
    path: &Path,
    cap: u64,
    text: &[(String, String)],
) -> Result<Rendered> {
    let format = Format::from_path(path)?;
    let rows = settings.band();
    let bands = bands(settings, renderer, cap)?;
    let mut whole = None;
    let mut encode_ms = 0.0;
    output::write_rows(path, format, (settings.view, settings.width, rows.count), text, |sink| {
        for band in &bands {
            let frame = renderer.render(scene, &RenderSettings { rows: Some(*band), ..settings.clone() })?;
            let start = std::time::Instant::now();
            sink.push(&frame)?;
            encode_ms += start.elapsed().as_secs_f64() * 1e3;
            if bands.len() == 1 {
                whole = Some(frame);
            }
        }
        Ok(())
    })?;
    Ok(Rendered { bands: bands.len(), frame: whole, encode_ms })
}

/// The text chunk a tile's PNG carries.
#[must_use]
pub fn tile_text(info: &TileInfo) -> Vec<(String, String)> {
    vec![(TILE_KEYWORD.to_owned(), serde_json::to_string(info).unwrap_or_default())]
}

/// A tile file's [`TileInfo`], read from its PNG text chunk.
///
/// # Errors
/// [`Error::BadSetting`] for a file that is not a marcher tile, or
/// [`Error::Io`] / [`Error::Encode`] reading it.
pub fn read_tile_info(path: &Path) -> Result<TileInfo> {
    let reader = open_png(path)?;
    tile_info_of(&reader, path)
}

fn open_png(path: &Path) -> Result<png::Reader<std::io::BufReader<std::fs::File>>> {
    let file = std::fs::File::open(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(|e| Error::Encode { path: path.to_path_buf(), message: e.to_string() })
}

fn tile_info_of(reader: &png::Reader<std::io::BufReader<std::fs::File>>, path: &Path) -> Result<TileInfo> {
    let not_a_tile = || Error::BadSetting(format!("{} is not a tile of `marcher --tile`", path.display()));
    let info = reader.info();
    let text =
        info.uncompressed_latin1_text.iter().find(|t| t.keyword == TILE_KEYWORD).ok_or_else(not_a_tile)?;
    let tile: TileInfo = serde_json::from_str(&text.text).map_err(|_| not_a_tile())?;
    if info.width != tile.width
        || info.height != tile.rows
        || info.color_type != png::ColorType::Rgba
        || info.bit_depth != png::BitDepth::Eight
    {
        return Err(Error::BadSetting(format!(
            "{} says it is {}×{} RGBA8 rows of tile {}/{}, but holds {}×{} {:?}",
            path.display(),
            tile.width,
            tile.rows,
            tile.index,
            tile.count,
            info.width,
            info.height,
            info.color_type
        )));
    }
    Ok(tile)
}

/// Assembles the tiles `paths` of one render (`marcher --tile I/N` each) into
/// `out`, a PNG holding what one process writes for the whole image, byte for
/// byte. Refused, with nothing written: a file that is not a tile, tiles of
/// different renders or sizes, a tile given twice, a missing tile. Reads one
/// row at a time.
///
/// # Errors
/// [`Error::BadSetting`] naming the problem, or [`Error::Io`] /
/// [`Error::Encode`] reading or writing.
pub fn merge(out: &Path, paths: &[PathBuf]) -> Result<TileInfo> {
    if Format::from_path(out)? != Format::Png {
        return Err(Error::BadSetting(format!("{}: tiles merge into a .png", out.display())));
    }
    let mut tiles: Vec<(TileInfo, &PathBuf)> = Vec::with_capacity(paths.len());
    for p in paths {
        let info = read_tile_info(p)?;
        if let Some((first, at)) = tiles.first() {
            if (info.count, info.width, info.height, &info.render)
                != (first.count, first.width, first.height, &first.render)
            {
                return Err(Error::BadSetting(format!(
                    "{} is a tile of another render than {} (tiles of {}×{} in {}, key {}; this one {}×{} in {}, key {})",
                    p.display(),
                    at.display(),
                    first.width,
                    first.height,
                    first.count,
                    first.render,
                    info.width,
                    info.height,
                    info.count,
                    info.render
                )));
            }
        }
        if let Some((_, twice)) = tiles.iter().find(|(t, _)| t.index == info.index) {
            return Err(Error::BadSetting(format!(
                "tile {}/{} is given twice: {} and {}",
                info.index,
                info.count,
                twice.display(),
                p.display()
            )));
        }
        let expected = Tile { index: info.index, count: info.count }.rows(info.height)?;
        if (expected.first, expected.count) != (info.first_row, info.rows) {
            return Err(Error::BadSetting(format!(
                "{} holds rows {}..{} but tile {}/{} is rows {}..{}",
                p.display(),
                info.first_row,
                info.first_row + info.rows,
                info.index,
                info.count,
                expected.first,
                expected.first + expected.count
            )));
        }
        tiles.push((info, p));
    }
    let Some((first, _)) = tiles.first().cloned() else {
        return Err(Error::BadSetting("merge needs the tiles' files".into()));
    };
    let missing: Vec<String> = (0..first.count)
        .filter(|i| !tiles.iter().any(|(t, _)| t.index == *i))
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(Error::BadSetting(format!(
            "tile{} {} of {} missing",
            if missing.len() == 1 { "" } else { "s" },
            missing.join(", "),
            first.count
        )));
    }
    tiles.sort_by_key(|(t, _)| t.index);
    output::write_rows(out, Format::Png, (View::Shaded, first.width, first.height), &[], |sink| {
        for (_, p) in &tiles {
            let mut reader = open_png(p)?;
            let decode =
                |e: png::DecodingError| Error::Encode { path: p.to_path_buf(), message: e.to_string() };
            while let Some(row) = reader.next_row().map_err(decode)? {
                sink.push_rgba8(row.data())?;
            }
        }
        Ok(())
    })?;
    Ok(first)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_split_an_image_into_whole_bands() {
        let rows = |i, n, h| Tile { index: i, count: n }.rows(h).map(|r| (r.first, r.count));
        // 1080 rows are 9 bands of 128 (the last 56 rows): 4 tiles of 2, 2, 2 and 3 bands.
        assert_eq!(rows(0, 4, 1080).ok(), Some((0, 256)));
        assert_eq!(rows(2, 4, 1080).ok(), Some((512, 256)));
        assert_eq!(rows(3, 4, 1080).ok(), Some((768, 312)));
        assert_eq!(rows(0, 1, 100).ok(), Some((0, 100)));
        assert!(rows(4, 4, 1080).is_err());
        assert!(rows(0, 10, 1080).is_err_and(|e| e.to_string().contains("at most 9")));
        // Every row in exactly one tile.
        for (n, h) in [(3, 1000), (5, 4096), (7, 2000), (16, 2048)] {
            let mut next = 0;
            for i in 0..n {
                let (first, count) = rows(i, n, h).expect("a tile");
                assert_eq!(first, next);
                assert!(first % BAND_ALIGN == 0 && count > 0);
                next = first + count;
            }
            assert_eq!(next, h, "{n} tiles of {h}");
        }
    }
}
