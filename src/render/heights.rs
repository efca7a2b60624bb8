//! The scene's height maps as one texture (binding 6): each map's rows follow
//! the previous map's (`Lowered::height_maps` gives the order, and generated
//! code each map's first row), all as wide as the widest map.
#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use ash::vk;

use crate::error::{Error, Result};
use crate::scene::{HeightField, HeightMap, Kind, Node, SceneError};
use crate::vk::{upload_sampled_r32f, Binding, Device, Image, Sampler};

/// The height-map texture and its sampler.
pub(crate) struct HeightTexture {
    image: Image,
    sampler: Sampler,
}

impl HeightTexture {
    /// The texture of `maps`; a 2 × 2 texture of zeros when there are none, so
    /// the binding is never empty.
    ///
    /// # Errors
    /// Maps that stack higher or wider than the device's largest 2D image, or
    /// a Vulkan error.
    pub(crate) fn new(device: &Arc<Device>, maps: &[Arc<HeightMap>]) -> Result<Self> {
        let width = maps.iter().map(|m| m.width).max().unwrap_or(2);
        let rows = maps.iter().map(|m| u64::from(m.depth)).sum::<u64>().max(2);
        let limit = device.limits().max_image_dimension_2d;
        let height = u32::try_from(rows).ok().filter(|&r| r <= limit && width <= limit).ok_or_else(|| {
            Error::BadSetting(format!(
                "the scene's height maps need a {width} × {rows} texture; {} allows at most {limit} a side",
                device.info().name
            ))
        })?;
        let mut texels = vec![0.0_f32; width as usize * height as usize];
        let mut row = 0_usize;
        for m in maps {
            for j in 0..m.depth as usize {
                let from = &m.heights[j * m.width as usize..(j + 1) * m.width as usize];
                let at = (row + j) * width as usize;
                texels[at..at + from.len()].copy_from_slice(from);
            }
            row += m.depth as usize;
        }
        let image = upload_sampled_r32f(device, vk::Extent2D { width, height }, &texels, "height maps")?;
        Ok(Self { image, sampler: Sampler::nearest(device, "height maps sampler")? })
    }

    /// Its binding.
    pub(crate) fn binding(&self) -> Binding<'_> {
        Binding::Sampled(&self.image, &self.sampler)
    }
}

/// Loads every height map of the tree below `node` that is not loaded yet,
/// from its image file relative to the folder of `file` (the scene file): a
/// grayscale (or colour, taken as luminance) 8- or 16-bit image, its samples
/// scaled to [0, 1]. One file named twice is read once.
///
/// # Errors
/// A file that cannot be read or decoded, or an image too small or too large
/// for a height map, at the place its name was written.
pub fn load_height_maps(node: &mut Node, file: &str) -> Result<()> {
    let mut loaded = HashMap::new();
    load_below(node, file, &scene_dir(file), &mut loaded)
}

/// The image files the height fields below `node` read, relative to the
/// folder of `file` as [`load_height_maps`] takes them, each once.
#[must_use]
pub fn height_map_paths(node: &Node, file: &str) -> Vec<PathBuf> {
    fn walk(node: &Node, dir: &Path, out: &mut Vec<PathBuf>) {
        if let Kind::HeightField(HeightField { image, .. }) = &node.kind {
            let path = dir.join(image);
            if !image.is_empty() && !out.contains(&path) {
                out.push(path);
            }
        }
        for c in node.children() {
            walk(c, dir, out);
        }
    }
    let mut out = Vec::new();
    walk(node, &scene_dir(file), &mut out);
    out
}

fn scene_dir(file: &str) -> PathBuf {
    Path::new(file).parent().map(Path::to_path_buf).unwrap_or_default()
}

fn load_below(
    node: &mut Node,
    file: &str,
    dir: &Path,
    loaded: &mut HashMap<PathBuf, Arc<HeightMap>>,
) -> Result<()> {
    if let Kind::HeightField(HeightField { image, image_span, map: map @ None, .. }) = &mut node.kind {
        let path = dir.join(&*image);
        let fail =
            |message: String| Error::Scene(SceneError { file: file.to_owned(), span: *image_span, message });
        let m = match loaded.get(&path) {
            Some(m) => Arc::clone(m),
            None => {
                let bytes = std::fs::read(&path)
                    .map_err(|e| fail(format!("cannot read the height map {image:?}: {e}")))?;
                let m =
                    decode_height_map(&bytes).map_err(|e| fail(format!("the height map {image:?}: {e}")))?;
                let m = Arc::new(m);
                loaded.insert(path, Arc::clone(&m));
                m
            }
        };
        *map = Some(m);
    }
    for c in node.children_mut() {
        load_below(c, file, dir, loaded)?;
    }
    Ok(())
}

/// A height map from an image file's bytes (PNG, the format the crate is built
/// with): grayscale or colour (taken as luminance), 8 or 16 bits, samples scaled
/// to [0, 1]. The size is read from the header first, so a file that claims a
/// huge image is refused before anything is allocated for it.
///
/// # Errors
/// Bytes that are not such an image, or an image with a side of fewer than 2 or
/// more than [`HeightMap::MAX_SIDE`] pixels.
pub fn decode_height_map(bytes: &[u8]) -> std::result::Result<HeightMap, String> {
    use image::ImageDecoder as _;
    let not_an_image = |e: image::ImageError| format!("not an image: {e}");
    let mut decoder = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| format!("not an image: {e}"))?
        .into_decoder()
        .map_err(not_an_image)?;
    let (width, depth) = decoder.dimensions();
    HeightMap::check_sides(width, depth)?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(HeightMap::MAX_SIDE);
    limits.max_image_height = Some(HeightMap::MAX_SIDE);
    decoder.set_limits(limits).map_err(not_an_image)?;
    let gray = image::DynamicImage::from_decoder(decoder).map_err(not_an_image)?.into_luma16();
    let heights = gray.pixels().map(|p| f32::from(p.0[0]) / 65535.0).collect();
    HeightMap::new(gray.width(), gray.height(), heights)
}
