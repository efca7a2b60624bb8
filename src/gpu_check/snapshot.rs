//! A frame reduced to what a device check compares, small enough to carry to
//! another machine: the whole hit mask, a digest of the whole frame, and depth
//! and colour on a lattice of pixels.
#![forbid(unsafe_code)]

use std::io::{Read as _, Write as _};

use serde::Serialize;

use crate::reference::metrics::{percentile, psnr};
use crate::render::{srgb8, Frame};
use crate::util::Fnv;

const MAGIC: &[u8; 8] = b"MRCHSNP1";
/// The most lattice pixels a snapshot keeps: about 0.4 MB before compression.
pub const MAX_LATTICE: u32 = 65_536;
/// Decoded payloads larger than this are refused (a 16k × 16k frame's mask and
/// a full lattice fit well inside it).
const MAX_PAYLOAD: u64 = 64 << 20;

/// What a check keeps of a frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// Frame width.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// Lattice spacing in pixels: pixel (i·stride + stride/2, j·stride + stride/2), clamped.
    pub stride: u32,
    /// FNV-1a of every pixel's sRGB8 colour and depth bits: equal digests, identical frames.
    pub digest: u64,
    /// One bit a pixel, row-major, least significant bit first: the ray hit.
    pub hits: Vec<u8>,
    /// Depth at each lattice pixel (+inf for a miss).
    pub depth: Vec<f32>,
    /// sRGB8 colour at each lattice pixel.
    pub color: Vec<[u8; 3]>,
}

/// The lattice spacing that keeps a `width`×`height` frame's lattice within
/// [`MAX_LATTICE`] pixels.
#[must_use]
pub fn stride_for(width: u32, height: u32) -> u32 {
    let mut stride = 1;
    while width.div_ceil(stride) * height.div_ceil(stride) > MAX_LATTICE {
        stride += 1;
    }
    stride
}

/// The lattice's pixel coordinates along an axis of `len` pixels.
fn lattice_axis(len: u32, stride: u32) -> impl Iterator<Item = u32> {
    (0..len.div_ceil(stride)).map(move |i| (i * stride + stride / 2).min(len - 1))
}

impl Snapshot {
    /// The snapshot of a shaded `frame` with its pixel data.
    ///
    /// # Panics
    /// If the frame carries no pixel data (`RenderSettings::pixel_data` off).
    #[must_use]
    pub fn of(frame: &Frame) -> Self {
        assert_eq!(frame.pixels.len(), frame.color.len(), "a snapshot needs the frame's pixel data");
        let (width, height) = (frame.width, frame.height);
        let stride = stride_for(width, height);
        let mut hits = vec![0u8; frame.pixels.len().div_ceil(8)];
        let mut fnv = Fnv::default();
        for (i, (p, c)) in frame.pixels.iter().zip(&frame.color).enumerate() {
            if p.depth.is_finite() {
                hits[i / 8] |= 1 << (i % 8);
            }
            fnv.feed(&[srgb8(c[0]), srgb8(c[1]), srgb8(c[2])]).feed(&p.depth.to_bits().to_le_bytes());
        }
        let (mut depth, mut color) = (Vec::new(), Vec::new());
        for y in lattice_axis(height, stride) {
            for x in lattice_axis(width, stride) {
                depth.push(frame.depth(x, y));
                let c = frame.color(x, y);
                color.push([srgb8(c[0]), srgb8(c[1]), srgb8(c[2])]);
            }
        }
        Self { width, height, stride, digest: fnv.finish(), hits, depth, color }
    }

    /// Whether pixel `i` (row-major) is a hit.
    fn hit(&self, i: usize) -> bool {
        self.hits[i / 8] >> (i % 8) & 1 == 1
    }

    /// The file form: magic, size, stride and digest, then the mask, depths and
    /// colours deflated.
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        for v in [self.width, self.height, self.stride] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&self.digest.to_le_bytes());
        let mut payload = self.hits.clone();
        payload.extend(self.depth.iter().flat_map(|d| d.to_le_bytes()));
        payload.extend(self.color.iter().flatten());
        let mut z = flate2::write::ZlibEncoder::new(out, flate2::Compression::best());
        // Writing into a Vec cannot fail.
        let _ = z.write_all(&payload);
        z.finish().unwrap_or_default()
    }

    /// Reads [`Snapshot::encode`]'s form back.
    ///
    /// # Errors
    /// A message saying what is wrong with `bytes`.
    pub fn decode(bytes: &[u8]) -> Result<Self, String> {
        let header = MAGIC.len() + 12 + 8;
        if bytes.len() < header || &bytes[..8] != MAGIC {
            return Err("not a marcher snapshot (no MRCHSNP1 header)".into());
        }
        let word = |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        let (width, height, stride) = (word(8), word(12), word(16));
        let mut digest = [0u8; 8];
        digest.copy_from_slice(&bytes[20..28]);
        if width == 0 || height == 0 || stride != stride_for(width, height) {
            return Err(format!("bad size {width}x{height} or lattice stride {stride}"));
        }
        let pixels = u64::from(width) * u64::from(height);
        let lattice = u64::from(width.div_ceil(stride)) * u64::from(height.div_ceil(stride));
        let expected = pixels.div_ceil(8) + lattice * 7;
        if expected > MAX_PAYLOAD {
            return Err(format!("{width}x{height} is too large for a snapshot"));
        }
        let mut payload = Vec::new();
        flate2::read::ZlibDecoder::new(&bytes[header..])
            .take(expected + 1)
            .read_to_end(&mut payload)
            .map_err(|e| format!("corrupt data: {e}"))?;
        if payload.len() as u64 != expected {
            return Err(format!("{} bytes of data where {width}x{height} needs {expected}", payload.len()));
        }
        #[allow(clippy::cast_possible_truncation)] // below MAX_PAYLOAD
        let (mask, lattice) = (pixels.div_ceil(8) as usize, lattice as usize);
        let (hits, rest) = payload.split_at(mask);
        let (depth, color) = rest.split_at(lattice * 4);
        Ok(Self {
            width,
            height,
            stride,
            digest: u64::from_le_bytes(digest),
            hits: hits.to_vec(),
            depth: depth.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect(),
            color: color.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        })
    }
}

/// How far two snapshots of one scene and setting differ. What counts as
/// "close" is [`Verdict::of`]'s thresholds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ImageDiff {
    /// Every pixel's colour and depth bits equal (equal digests and masks).
    pub identical: bool,
    /// Pixels, of the whole frame, that one snapshot hits and the other misses.
    pub hit_mismatches: u64,
    /// `hit_mismatches` over the frame's pixel count.
    pub hit_mismatch_fraction: f64,
    /// Lattice pixels both hit, whose depths were compared.
    pub depth_compared: u64,
    /// The median relative depth difference |a − b| / b over those pixels.
    pub depth_rel_p50: f64,
    /// Its 99th percentile.
    pub depth_rel_p99: f64,
    /// Its largest value.
    pub depth_rel_max: f64,
    /// PSNR of the lattice's sRGB8 colours in dB (JSON `null`: no difference).
    pub color_psnr_db: f64,
    /// The largest difference of one sRGB8 channel on the lattice, in levels of 255.
    pub color_max_levels: u8,
    /// Lattice pixels with a channel more than 8 levels apart, as a fraction.
    pub color_over_8_levels: f64,
    /// identical, close or differs.
    pub verdict: Verdict,
}

/// A comparison's outcome.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// Every pixel the same.
    Identical,
    /// Within the thresholds a different device's arithmetic explains.
    Close,
    /// Past them.
    Differs,
}

impl Verdict {
    /// At most 0.5% of pixels' hits flipped, the 99th-percentile relative depth
    /// difference at most 1e-3, colour PSNR at least 30 dB and at most 1% of
    /// lattice pixels more than 8 levels apart: silhouette pixels and
    /// rounding, not a wrong surface, shadow or material.
    #[must_use]
    pub fn of(d: &ImageDiff) -> Self {
        if d.identical {
            Self::Identical
        } else if d.hit_mismatch_fraction <= 5e-3
            && d.depth_rel_p99 <= 1e-3
            && d.color_psnr_db >= 30.0
            && d.color_over_8_levels <= 1e-2
        {
            Self::Close
        } else {
            Self::Differs
        }
    }
}

/// Compares `a` with `b` (its reference).
///
/// # Errors
/// A message where the sizes differ.
#[allow(clippy::cast_precision_loss)]
pub fn diff(a: &Snapshot, b: &Snapshot) -> Result<ImageDiff, String> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(format!("sizes differ: {}x{} against {}x{}", a.width, a.height, b.width, b.height));
    }
    let pixels = u64::from(a.width) * u64::from(a.height);
    #[allow(clippy::cast_possible_truncation)] // a frame in memory
    let hit_mismatches = (0..pixels as usize).filter(|&i| a.hit(i) != b.hit(i)).count() as u64;
    let mut rel: Vec<f64> = a
        .depth
        .iter()
        .zip(&b.depth)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| (f64::from(*x) - f64::from(*y)).abs() / f64::from(*y).abs().max(1e-9))
        .collect();
    rel.sort_by(f64::total_cmp);
    let mut squared = 0.0;
    let (mut max_levels, mut over) = (0u8, 0u64);
    for (x, y) in a.color.iter().zip(&b.color) {
        let mut worst = 0;
        for c in 0..3 {
            let e = x[c].abs_diff(y[c]);
            worst = worst.max(e);
            squared += f64::from(e) * f64::from(e);
        }
        max_levels = max_levels.max(worst);
        over += u64::from(worst > 8);
    }
    let mut d = ImageDiff {
        identical: a.digest == b.digest && a.hits == b.hits,
        hit_mismatches,
        hit_mismatch_fraction: hit_mismatches as f64 / pixels as f64,
        depth_compared: rel.len() as u64,
        depth_rel_p50: percentile(&rel, 0.5),
        depth_rel_p99: percentile(&rel, 0.99),
        depth_rel_max: rel.last().copied().unwrap_or(0.0),
        color_psnr_db: psnr(squared, a.color.len() as u64),
        color_max_levels: max_levels,
        color_over_8_levels: over as f64 / a.color.len().max(1) as f64,
        verdict: Verdict::Identical,
    };
    d.verdict = Verdict::of(&d);
    Ok(d)
}

/// A picture of where `a` and `b` differ on the lattice: RGBA8, one pixel a
/// lattice pixel; grey the reference, red a flipped hit, yellow a colour
/// difference (brighter for more), as [`diff`] counts them.
#[must_use]
pub fn diff_picture(a: &Snapshot, b: &Snapshot) -> (u32, u32, Vec<u8>) {
    let (lw, lh) = (a.width.div_ceil(a.stride), a.height.div_ceil(a.stride));
    let mut out = Vec::with_capacity(a.color.len() * 4);
    for (i, (x, y)) in a.color.iter().zip(&b.color).enumerate() {
        let flipped = a.depth[i].is_finite() != b.depth[i].is_finite();
        let levels = (0..3).map(|c| x[c].abs_diff(y[c])).max().unwrap_or(0);
        let grey = y.iter().map(|&v| u16::from(v)).sum::<u16>() / 12;
        #[allow(clippy::cast_possible_truncation)] // at most 255 / 4
        let px = if flipped {
            [255, 0, 0]
        } else if levels > 0 {
            [255, 255.min(64 + u16::from(levels) * 16) as u8, 0]
        } else {
            [grey as u8; 3]
        };
        out.extend_from_slice(&[px[0], px[1], px[2], 255]);
    }
    (lw, lh, out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{Pixel, Timings, View};

    fn frame(width: u32, height: u32, depth: impl Fn(u32, u32) -> f32) -> Frame {
        let (mut color, mut pixels) = (Vec::new(), Vec::new());
        for y in 0..height {
            for x in 0..width {
                let d = depth(x, y);
                #[allow(clippy::cast_precision_loss)]
                let v = if d.is_finite() { 0.2 + 0.0002 * x as f32 } else { 0.7 };
                color.push([v, v, v, 1.0]);
                pixels.push(Pixel { depth: d, ..Pixel::default() });
            }
        }
        Frame {
            width,
            height,
            color,
            srgb8: Vec::new(),
            pixels,
            max_steps: 1,
            view: View::Shaded,
            pixels_per_invocation: 1,
            sky_rows: 0,
            timings: Timings::default(),
        }
    }

    fn disc(x: u32, y: u32) -> f32 {
        let (dx, dy) = (f64::from(x) - 400.0, f64::from(y) - 240.0);
        #[allow(clippy::cast_possible_truncation)]
        if dx * dx + dy * dy < 180.0 * 180.0 {
            (3.0 + 0.001 * dx) as f32
        } else {
            f32::INFINITY
        }
    }

    #[test]
    fn a_snapshot_survives_its_file_form_and_stays_small() {
        let s = Snapshot::of(&frame(400, 240, disc));
        assert_eq!(s.stride, 2, "400x240 needs stride 2 to stay within 65,536 lattice pixels");
        assert_eq!(s.depth.len(), 200 * 120);
        let bytes = s.encode();
        assert!(bytes.len() < 200 * 120 * 7 / 2, "{} bytes", bytes.len());
        assert_eq!(Snapshot::decode(&bytes), Ok(s));
    }

    #[test]
    fn bad_files_are_refused_with_a_reason() {
        let bytes = Snapshot::of(&frame(64, 36, disc)).encode();
        assert!(Snapshot::decode(b"PNG").unwrap_err().contains("not a marcher snapshot"));
        assert!(Snapshot::decode(&bytes[..bytes.len() - 9]).is_err(), "a cut file");
        let mut wrong = bytes.clone();
        wrong[8] = 65; // width 65: the payload no longer fits
        assert!(Snapshot::decode(&wrong).unwrap_err().contains("needs"));
        let mut huge = bytes;
        huge[8..16].copy_from_slice(&[0, 0, 1, 0, 0, 0, 1, 0]);
        huge[16..20].copy_from_slice(&stride_for(65_536, 65_536).to_le_bytes());
        assert!(Snapshot::decode(&huge).unwrap_err().contains("too large"));
    }

    #[test]
    fn the_same_frame_is_identical() {
        let s = Snapshot::of(&frame(320, 180, disc));
        let d = diff(&s, &s).expect("same size");
        assert!(d.identical);
        assert_eq!((d.hit_mismatches, d.color_max_levels, d.depth_rel_max), (0, 0, 0.0));
        assert!(d.color_psnr_db.is_infinite());
        assert_eq!(d.verdict, Verdict::Identical);
    }

    #[test]
    fn differences_are_measured_and_judged() {
        let reference = Snapshot::of(&frame(800, 480, disc));
        // A disc one pixel wider: a ring of flipped hits, depths 1e-5 apart.
        let wider = |x, y| {
            let (dx, dy) = (f64::from(x) - 400.0, f64::from(y) - 240.0);
            #[allow(clippy::cast_possible_truncation)]
            if dx * dx + dy * dy < 181.0 * 181.0 {
                (3.0 + 0.001 * dx) as f32 * 1.000_01
            } else {
                f32::INFINITY
            }
        };
        let d = diff(&Snapshot::of(&frame(800, 480, wider)), &reference).expect("same size");
        // 2π·180.5 ring pixels, give or take the digitisation.
        assert!((1000..1270).contains(&d.hit_mismatches), "{}", d.hit_mismatches);
        assert!((d.depth_rel_p50 - 1e-5).abs() < 2e-6, "{}", d.depth_rel_p50);
        assert_eq!(d.verdict, Verdict::Close, "{d:?}");
        // The same disc 10% deeper: the depth test fails it.
        let deeper =
            diff(&Snapshot::of(&frame(800, 480, |x, y| disc(x, y) * 1.1)), &reference).expect("size");
        assert_eq!((deeper.hit_mismatches, deeper.verdict), (0, Verdict::Differs));
        assert!((deeper.depth_rel_max - 0.1).abs() < 1e-6);
        // A missing half: hits and colours fail it.
        let half = diff(
            &Snapshot::of(&frame(800, 480, |x, y| if x < 400 { disc(x, y) } else { f32::INFINITY })),
            &reference,
        )
        .expect("size");
        assert_eq!(half.verdict, Verdict::Differs);
        assert!(half.color_over_8_levels > 0.05 && half.color_psnr_db < 30.0, "{half:?}");
        assert!(diff(&Snapshot::of(&frame(40, 24, disc)), &reference).is_err());
    }

    #[test]
    fn the_lattice_stays_inside_the_frame() {
        for (w, h) in [(1, 1), (7, 3), (1920, 1080), (3840, 2160), (257, 255)] {
            let stride = stride_for(w, h);
            assert!(w.div_ceil(stride) * h.div_ceil(stride) <= MAX_LATTICE);
            assert!(stride == 1 || w.div_ceil(stride - 1) * h.div_ceil(stride - 1) > MAX_LATTICE);
            assert!(lattice_axis(w, stride).all(|x| x < w) && lattice_axis(h, stride).all(|y| y < h));
        }
        assert_eq!(stride_for(1920, 1080), 6);
    }
}
