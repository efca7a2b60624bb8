//! A rendered frame: colour, per-pixel data, evaluation counts and timings.
#![forbid(unsafe_code)]

use std::borrow::Cow;

use bytemuck::{Pod, Zeroable};

use super::options::View;

/// One element of the `PixelData` buffer of glsl/include/outputs.glsl (std430).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Pixel {
    /// Distance along the ray; +inf for a miss.
    pub depth: f32,
    /// Tracer steps (summed over samples).
    pub steps: u32,
    /// Unit normal at the hit, x (0 for a miss).
    pub normal_x: f32,
    /// y.
    pub normal_y: f32,
    /// z.
    pub normal_z: f32,
    /// Material index at the hit.
    pub material: u32,
    /// map() evaluations tracing the camera rays.
    pub evals_primary: u32,
    /// map() evaluations for normals.
    pub evals_normal: u32,
    /// map() evaluations on shadow rays.
    pub evals_shadow: u32,
    /// map() evaluations for ambient occlusion.
    pub evals_ao: u32,
    /// Material lookups (one tree walk each) at hits.
    pub evals_material: u32,
    /// Primitive functions evaluated, for every purpose.
    pub primitive_evals: u32,
    /// Bound tests (a subtree's or a table node's box), for every purpose.
    pub bound_tests: u32,
    /// Bound tests that skipped their subtree or node.
    pub skips: u32,
    /// Skips in which every lane of the subgroup testing a box at that moment
    /// skipped too (on a SIMD device, the skips that save work).
    pub coherent_skips: u32,
    /// 1 where the driver's loop limit may have ended the pixel's loops early
    /// (llvmpipe: 65,535 loop iterations in all per SIMD vector of 8 pixels;
    /// glsl/include/store.glsl). [`crate::render::Renderer::render`] refuses
    /// such a frame.
    pub cut_short: u32,
}

impl Pixel {
    /// This pixel's data without `coherent_skips` and `cut_short`, which depend
    /// on which pixels share a subgroup (compute: `Lanes`; fragment: whichever
    /// quads the driver packs together), not on the pixel: what pipelines and
    /// lane layouts must agree on.
    #[must_use]
    pub fn own(self) -> Self {
        Self { coherent_skips: 0, cut_short: 0, ..self }
    }
}

/// Where the time of a frame went, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Timings {
    /// GLSL → SPIR-V (0 for a bundled scene: compiled at build time).
    pub compile: f64,
    /// Shader module and pipeline creation (0 when the pipeline was cached).
    pub pipeline: f64,
    /// The dispatch, from GPU timestamps.
    pub dispatch: f64,
    /// Copies to host-visible memory (GPU timestamps) and out of it (host clock).
    pub readback: f64,
}

/// A rendered frame: linear colour and per-pixel data, row 0 at the top.
#[derive(Clone)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear RGBA per pixel, row-major; empty where the frame holds
    /// [`Frame::srgb8`] instead.
    pub color: Vec<[f32; 4]>,
    /// sRGB 8-bit RGBA per pixel, row-major, as the shader rounded it, where
    /// [`RenderSettings::writes_srgb8`](crate::view::RenderSettings::writes_srgb8);
    /// empty otherwise.
    pub srgb8: Vec<[u8; 4]>,
    /// The per-pixel record (depth, normal, steps, material, counters),
    /// row-major; empty where [`RenderSettings::pixel_data`](crate::view::RenderSettings::pixel_data) was off, and then
    /// the accessors that read it ([`Frame::depth`], [`Frame::map_evals`], …)
    /// must not be called.
    pub pixels: Vec<Pixel>,
    /// The step cap the frame was marched with.
    pub max_steps: u32,
    /// What the colour shows (shaded colour is linear; the others are display values).
    pub view: View,
    /// The pixels each invocation rendered
    /// ([`RenderSettings::pixels_per_invocation`](crate::view::RenderSettings::pixels_per_invocation)
    /// as resolved; 1 for the fragment pipeline).
    pub pixels_per_invocation: u32,
    /// The rows filled on the host rather than rendered, where no ray could
    /// meet the scene ([`RenderSettings::skip_sky`](crate::view::RenderSettings::skip_sky)).
    pub sky_rows: u32,
    /// Where the time went.
    pub timings: Timings,
}

/// Shows the size, not a million pixels (`expect` on a result holding a frame prints it).
impl std::fmt::Debug for Frame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Frame")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("view", &self.view)
            .field("max_steps", &self.max_steps)
            .field("timings", &self.timings)
            .finish_non_exhaustive()
    }
}

/// map() evaluations of a frame, by purpose. Deterministic for a scene,
/// settings and device.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct MapEvals {
    /// Tracing the camera rays.
    pub primary: u64,
    /// Estimating normals.
    pub normal: u64,
    /// Shadow rays.
    pub shadow: u64,
    /// Ambient occlusion.
    pub ao: u64,
    /// Material lookups at hits (one tree walk each).
    pub material: u64,
    /// All of the above.
    pub total: u64,
}

/// Step statistics of a frame's primary rays.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StepStats {
    /// Sum over all pixels.
    pub total: u64,
    /// Mean per pixel.
    pub mean: f64,
    /// Largest per pixel.
    pub max: u32,
}

impl Frame {
    fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    /// Distance along the ray at pixel (x, y); +inf for a miss.
    #[must_use]
    pub fn depth(&self, x: u32, y: u32) -> f32 {
        self.pixels[self.index(x, y)].depth
    }

    /// Primary-ray march steps at pixel (x, y).
    #[must_use]
    pub fn steps(&self, x: u32, y: u32) -> u32 {
        self.pixels[self.index(x, y)].steps
    }

    /// Linear RGBA at pixel (x, y); not for a frame that holds
    /// [`Frame::srgb8`] instead (it panics there).
    #[must_use]
    pub fn color(&self, x: u32, y: u32) -> [f32; 4] {
        self.color[self.index(x, y)]
    }

    /// Step statistics.
    #[must_use]
    pub fn step_stats(&self) -> StepStats {
        let total: u64 = self.pixels.iter().map(|p| u64::from(p.steps)).sum();
        let max = self.pixels.iter().map(|p| p.steps).max().unwrap_or(0);
        #[allow(clippy::cast_precision_loss)]
        let mean = total as f64 / self.pixels.len().max(1) as f64;
        StepStats { total, mean, max }
    }

    /// map() evaluations, by purpose, summed over the frame.
    #[must_use]
    pub fn map_evals(&self) -> MapEvals {
        let mut e = MapEvals::default();
        for p in &self.pixels {
            e.primary += u64::from(p.evals_primary);
            e.normal += u64::from(p.evals_normal);
            e.shadow += u64::from(p.evals_shadow);
            e.ao += u64::from(p.evals_ao);
            e.material += u64::from(p.evals_material);
        }
        e.total = e.primary + e.normal + e.shadow + e.ao + e.material;
        e
    }

    /// Primitive functions evaluated over the frame, for every purpose (a table
    /// union evaluates only the children its bound tests do not skip).
    #[must_use]
    pub fn primitive_evals(&self) -> u64 {
        self.pixels.iter().map(|p| u64::from(p.primitive_evals)).sum()
    }

    /// Bound tests (a subtree's or a table node's box) over the frame, for every purpose.
    #[must_use]
    pub fn bound_tests(&self) -> u64 {
        self.pixels.iter().map(|p| u64::from(p.bound_tests)).sum()
    }

    /// Bound tests that skipped, and of those the ones in which every lane of the
    /// subgroup testing a box at that moment skipped too, over the frame.
    #[must_use]
    pub fn skips(&self) -> (u64, u64) {
        self.pixels.iter().fold((0, 0), |(a, b), p| (a + u64::from(p.skips), b + u64::from(p.coherent_skips)))
    }

    /// Pixels whose loops the driver's loop limit may have ended early
    /// (colour alpha 0; [`Pixel::cut_short`] in the record);
    /// [`crate::render::Renderer::render`] refuses such a frame, and
    /// [`crate::render::Renderer::render_marked`] returns it.
    #[must_use]
    pub fn cut_short(&self) -> usize {
        // The shaders mark such a pixel with colour alpha 0 (store.glsl), with
        // or without pixel data.
        if self.color.is_empty() {
            return self.srgb8.iter().filter(|c| c[3] == 0).count();
        }
        self.color.iter().filter(|c| c[3] == 0.0).count()
    }

    /// Rays that stopped at the step cap.
    #[must_use]
    pub fn capped(&self) -> u64 {
        self.pixels.iter().filter(|p| p.steps >= self.max_steps).count() as u64
    }

    /// Unit normal at pixel (x, y); zero for a miss.
    #[must_use]
    pub fn normal(&self, x: u32, y: u32) -> [f32; 3] {
        let p = &self.pixels[self.index(x, y)];
        [p.normal_x, p.normal_y, p.normal_z]
    }

    /// 8-bit RGBA, row-major, row 0 at the top: the shaded view sRGB-encoded
    /// from linear light, the other views (display values already) quantised;
    /// [`Frame::srgb8`] as it is where the shader wrote that.
    #[must_use]
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    pub fn to_srgb8(&self) -> Cow<'_, [u8]> {
        if self.color.is_empty() {
            return Cow::Borrowed(bytemuck::cast_slice(&self.srgb8));
        }
        let display = |v: f32| if v.is_nan() { 0 } else { (v.clamp(0.0, 1.0) * 255.0).round() as u8 };
        let linear = self.view == View::Shaded;
        let encode = |v: f32| if linear { srgb8(v) } else { display(v) };
        self.color.iter().flat_map(|c| [encode(c[0]), encode(c[1]), encode(c[2]), display(c[3])]).collect()
    }
}

/// A linear colour's r, g and b as [`srgb8`] rounds them, alpha 255.
#[must_use]
pub fn srgb8_rgba(linear: [f32; 4]) -> [u8; 4] {
    [srgb8(linear[0]), srgb8(linear[1]), srgb8(linear[2]), 255]
}

/// Linear → sRGB transfer function, quantised to 8 bits (rounded to nearest
/// from the curve in f64). NaN and values at or below 0 map to 0, values at or
/// above 1 to 255.
#[must_use]
pub fn srgb8(linear: f32) -> u8 {
    // A table walk: powf per channel would be most of a PNG's encode time.
    if linear.is_nan() || linear <= 0.0 {
        return 0;
    }
    if linear >= 1.0 {
        return 255;
    }
    let t = srgb_table();
    let bits = linear.to_bits();
    let mut code = t.start[(bits >> SRGB_BUCKET_SHIFT) as usize];
    while code < 255 && bits >= t.threshold[usize::from(code)] {
        code += 1;
    }
    code
}

/// The sRGB curve in f64 at linear c in [0, 1], scaled to 0..=255.
fn srgb_scaled(c: f64) -> f64 {
    255.0 * if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

/// Buckets of the f32 bit patterns in (0, 1): bits >> 16.
const SRGB_BUCKET_SHIFT: u32 = 16;

struct SrgbTable {
    /// threshold[k]: the bits of the least f32 that encodes to k + 1.
    threshold: [u32; 255],
    /// The code at the least value of each bucket.
    start: Vec<u8>,
}

#[allow(clippy::cast_possible_truncation)]
fn srgb_table() -> &'static SrgbTable {
    static TABLE: std::sync::OnceLock<SrgbTable> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let mut threshold = [0; 255];
        let one = 1.0_f32.to_bits();
        for (k, slot) in threshold.iter_mut().enumerate() {
            // The least bits b with srgb_scaled(b) ≥ k + 0.5 (round to nearest,
            // halves up): positive floats order as their bits.
            let target = k as f64 + 0.5;
            let (mut lo, mut hi) = (0_u32, one);
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if srgb_scaled(f64::from(f32::from_bits(mid))) >= target {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            *slot = lo;
        }
        let buckets = (one >> SRGB_BUCKET_SHIFT) as usize + 1;
        let start = (0..buckets)
            .map(|b| {
                let bits = (b as u32) << SRGB_BUCKET_SHIFT;
                threshold.partition_point(|&t| t <= bits) as u8
            })
            .collect();
        SrgbTable { threshold, start }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `expect` on a result holding a frame prints it with Debug: the frame
    /// shows its size, not its pixels.
    #[test]
    fn a_frame_debugs_as_its_size_not_its_pixels() {
        let n = 1280 * 720;
        let frame = Frame {
            width: 1280,
            height: 720,
            color: vec![[0.0; 4]; n],
            srgb8: Vec::new(),
            pixels: vec![Pixel { cut_short: 1, ..Pixel::default() }; n],
            max_steps: 256,
            view: View::Shaded,
            pixels_per_invocation: 1,
            sky_rows: 0,
            timings: Timings::default(),
        };
        assert_eq!(frame.cut_short(), n);
        let debug = format!("{frame:?}");
        assert!(debug.contains("width: 1280") && debug.len() < 400, "{debug}");
    }

    #[test]
    fn srgb_encoding_matches_the_standard_curve() {
        assert_eq!(srgb8(0.0), 0);
        assert_eq!(srgb8(1.0), 255);
        assert_eq!(srgb8(2.0), 255);
        assert_eq!(srgb8(f32::NAN), 0);
        // 18% grey encodes to about 118 of 255; the linear toe below 0.0031308.
        assert_eq!(srgb8(0.18), 118);
        assert_eq!(srgb8(0.002), (0.002_f32 * 12.92 * 255.0).round() as u8);
        assert_eq!(srgb8(-0.0), 0);
        assert_eq!(srgb8(f32::MIN_POSITIVE / 2.0), 0);
    }

    /// The table walk against the curve in f64, rounded, on 2 million values
    /// spread over (0, 1) by their bits and on both sides of every code's
    /// threshold.
    #[test]
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    fn srgb_table_walk_is_the_rounded_curve() {
        let exact = |v: f32| (srgb_scaled(f64::from(v)) + 0.5).floor() as u8;
        let one = 1.0_f32.to_bits();
        for i in 1..2_000_000_u32 {
            let v = f32::from_bits((u64::from(one) * u64::from(i) / 2_000_000) as u32);
            assert_eq!(srgb8(v), exact(v), "{v:e}");
        }
        for &t in &srgb_table().threshold {
            for bits in t.saturating_sub(2)..t + 2 {
                let v = f32::from_bits(bits);
                if v > 0.0 && v < 1.0 {
                    assert_eq!(srgb8(v), exact(v), "{v:e} at a threshold");
                }
            }
        }
    }

    #[test]
    fn step_statistics_and_capped_rays() {
        let pixels = [3, 5, 128, 0].map(|steps| Pixel { depth: 1.0, steps, ..Pixel::default() }).to_vec();
        let frame = Frame {
            width: 2,
            height: 2,
            color: vec![[0.0; 4]; 4],
            srgb8: Vec::new(),
            pixels,
            max_steps: 128,
            view: View::Shaded,
            pixels_per_invocation: 1,
            sky_rows: 0,
            timings: Timings::default(),
        };
        let s = frame.step_stats();
        assert_eq!((s.total, s.max), (136, 128));
        assert!((s.mean - 34.0).abs() < 1e-12);
        assert_eq!(frame.capped(), 1);
        assert_eq!(frame.steps(0, 1), 128, "row-major, row 1 starts at index 2");
    }
}
