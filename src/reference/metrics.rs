//! Error of a rendered frame against the reference, in the units a user can judge:
//! pixels, pixel footprints, degrees and decibels.
#![forbid(unsafe_code)]

use serde::Serialize;

use super::{RefKind, Reference};
use crate::view::{srgb8, Frame};

/// How far a frame is from the reference.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ErrorReport {
    /// Pixels compared.
    pub pixels: u64,
    /// Pixels the reference calls grazing (left out of the hit/miss count).
    pub grazing: u64,
    /// Pixels where one says hit and the other miss.
    pub mismatches: u64,
    /// `mismatches / pixels`.
    pub mismatch_fraction: f64,
    /// Pixels where the frame's hit or miss differs from the pixel-centre
    /// ray's own answer, grazing pixels included.
    pub centre_mismatches: u64,
    /// `centre_mismatches / pixels`.
    pub centre_mismatch_fraction: f64,
    /// Grazing pixels whose centre ray comes closer to a surface than the f64
    /// search resolves (left out of `centre_mismatches`).
    pub centre_undecided: u64,
    /// Depth error in pixel footprints (|Δt| / (pixel_cone · t)) over pixels both
    /// call a hit: median, 99th percentile, maximum.
    pub depth_p50: f64,
    /// 99th percentile of the depth error in footprints.
    pub depth_p99: f64,
    /// Largest depth error in footprints.
    pub depth_max: f64,
    /// Normal angle error in degrees: median.
    pub normal_p50: f64,
    /// Normal angle error in degrees: 99th percentile.
    pub normal_p99: f64,
    /// PSNR of the sRGB 8-bit colours in dB (infinite when identical).
    pub psnr: f64,
}

/// The value below which a fraction `q` of the sorted `v` lies (nearest rank).
#[must_use]
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss, clippy::cast_precision_loss)]
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

/// Compares a shaded frame (any strategy) against `reference` of the same size.
///
/// # Panics
/// If the sizes differ.
#[must_use]
#[allow(clippy::cast_precision_loss)]
pub fn compare(frame: &Frame, reference: &Reference) -> ErrorReport {
    assert_eq!((frame.width, frame.height), (reference.width, reference.height), "sizes differ");
    let mut r = ErrorReport { pixels: reference.pixels.len() as u64, ..ErrorReport::default() };
    let mut depth = Vec::new();
    let mut angle = Vec::new();
    let mut squared = 0.0;
    let codes = frame.to_srgb8();
    for (i, rp) in reference.pixels.iter().enumerate() {
        let gp = &frame.pixels[i];
        let gpu_hit = gp.depth.is_finite();
        match rp.centre_hit() {
            Some(hit) if hit != gpu_hit => r.centre_mismatches += 1,
            None => r.centre_undecided += 1,
            Some(_) => {}
        }
        match rp.kind() {
            RefKind::Grazing => r.grazing += 1,
            RefKind::Hit if !gpu_hit => r.mismatches += 1,
            RefKind::Miss if gpu_hit => r.mismatches += 1,
            RefKind::Hit => {
                let footprint = reference.pixel_cone * rp.depth.max(1e-9);
                depth.push((f64::from(gp.depth) - rp.depth).abs() / footprint);
                let dot: f64 = [gp.normal_x, gp.normal_y, gp.normal_z]
                    .iter()
                    .zip(rp.normal)
                    .map(|(a, b)| f64::from(*a) * f64::from(b))
                    .sum();
                angle.push(dot.clamp(-1.0, 1.0).acos().to_degrees());
            }
            RefKind::Miss => {}
        }
        squared += squared_error(&codes[4 * i..4 * i + 3], rp.color.map(srgb8));
    }
    r.mismatch_fraction = r.mismatches as f64 / r.pixels.max(1) as f64;
    r.centre_mismatch_fraction = r.centre_mismatches as f64 / r.pixels.max(1) as f64;
    depth.sort_by(f64::total_cmp);
    angle.sort_by(f64::total_cmp);
    r.depth_p50 = percentile(&depth, 0.5);
    r.depth_p99 = percentile(&depth, 0.99);
    r.depth_max = depth.last().copied().unwrap_or(0.0);
    r.normal_p50 = percentile(&angle, 0.5);
    r.normal_p99 = percentile(&angle, 0.99);
    r.psnr = psnr(squared, r.pixels);
    r
}

/// The squared difference of two colours' sRGB 8-bit channels, summed over r, g, b.
fn squared_error(a: &[u8], b: [u8; 3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            let e = f64::from(*x) - f64::from(y);
            e * e
        })
        .sum()
}

/// PSNR in dB of `squared` (summed over the channels of `pixels` pixels); infinite for 0.
#[allow(clippy::cast_precision_loss)]
pub fn psnr(squared: f64, pixels: u64) -> f64 {
    let mse = squared / (3.0 * pixels.max(1) as f64);
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0_f64 * 255.0 / mse).log10()
    }
}

/// PSNR in dB of two shaded frames' sRGB 8-bit colours against each other.
///
/// # Panics
/// If the sizes differ.
#[must_use]
pub fn frame_psnr(a: &Frame, b: &Frame) -> f64 {
    assert_eq!((a.width, a.height), (b.width, b.height), "sizes differ");
    let (a, b) = (a.to_srgb8(), b.to_srgb8());
    let squared = a
        .chunks_exact(4)
        .zip(b.chunks_exact(4))
        .map(|(x, y)| squared_error(&x[..3], [y[0], y[1], y[2]]))
        .sum();
    psnr(squared, a.len() as u64 / 4)
}

/// The lower quartile, median and upper quartile of `v` (by sorted index
/// n/4, n/2, 3n/4), as the benches report a ratio over rounds.
///
/// # Panics
/// If `v` is empty.
#[must_use]
pub fn quartiles(v: &[f64]) -> (f64, f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    (s[n / 4], s[n / 2], s[3 * n / 4])
}

#[cfg(test)]
mod tests {
    use super::percentile;

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), 50.0);
        assert_eq!(percentile(&v, 0.99), 99.0);
        assert_eq!(percentile(&v, 1.0), 100.0);
        assert_eq!(percentile(&[], 0.5), 0.0);
    }
}
