//! A height field's samples: a grid of heights in [0, 1].

use super::sdf;

/// A grid of heights in [0, 1]: `width` samples along x by `depth` along z,
/// row by row (z outer), spread corner to corner over a height field's block.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightMap {
    /// Samples along x, ≥ 2.
    pub width: u32,
    /// Samples along z, ≥ 2.
    pub depth: u32,
    /// `width × depth` heights in [0, 1].
    pub heights: Vec<f32>,
}

impl sdf::Heights for HeightMap {
    fn size(&self) -> (u32, u32) {
        (self.width, self.depth)
    }

    fn at(&self, i: u32, j: u32) -> f64 {
        HeightMap::at(self, i, j)
    }
}

impl HeightMap {
    /// The largest maps accepted, per side.
    pub const MAX_SIDE: u32 = 4096;

    /// A map of `width × depth` samples from `h(u, v)` at u, v in [0, 1]
    /// (clamped to [0, 1]).
    ///
    /// # Errors
    /// Fewer than 2 or more than [`Self::MAX_SIDE`] samples along a side.
    pub fn from_fn(width: u32, depth: u32, h: impl Fn(f64, f64) -> f64) -> Result<Self, String> {
        let mut heights = Vec::with_capacity(width as usize * depth as usize);
        for j in 0..depth {
            for i in 0..width {
                let (u, v) =
                    (f64::from(i) / f64::from(width.max(2) - 1), f64::from(j) / f64::from(depth.max(2) - 1));
                #[allow(clippy::cast_possible_truncation)]
                heights.push(h(u, v).clamp(0.0, 1.0) as f32);
            }
        }
        Self::new(width, depth, heights)
    }

    /// Whether a map may have `width × depth` samples.
    ///
    /// # Errors
    /// A side of fewer than 2 or more than [`Self::MAX_SIDE`] samples.
    pub fn check_sides(width: u32, depth: u32) -> Result<(), String> {
        let sides = 2..=Self::MAX_SIDE;
        if sides.contains(&width) && sides.contains(&depth) {
            Ok(())
        } else {
            Err(format!("a height map needs 2 to {} samples a side, found {width} × {depth}", Self::MAX_SIDE))
        }
    }

    /// A map from its samples.
    ///
    /// # Errors
    /// A side of fewer than 2 or more than [`Self::MAX_SIDE`] samples, a sample
    /// count other than width × depth, or a sample outside [0, 1].
    pub fn new(width: u32, depth: u32, heights: Vec<f32>) -> Result<Self, String> {
        Self::check_sides(width, depth)?;
        if heights.len() != width as usize * depth as usize {
            return Err(format!("{} heights for a {width} × {depth} map", heights.len()));
        }
        if let Some(h) = heights.iter().find(|h| !(0.0..=1.0).contains(*h)) {
            return Err(format!("a height map's samples lie in [0, 1], found {h}"));
        }
        Ok(Self { width, depth, heights })
    }

    /// The sample at column i (x), row j (z).
    #[must_use]
    pub fn at(&self, i: u32, j: u32) -> f64 {
        f64::from(self.heights[(j * self.width + i) as usize])
    }

    /// The largest change between neighbouring samples along x and along z.
    #[must_use]
    pub fn steepest_steps(&self) -> (f64, f64) {
        let (mut x, mut z) = (0.0_f64, 0.0_f64);
        for j in 0..self.depth {
            for i in 0..self.width {
                if i + 1 < self.width {
                    x = x.max((self.at(i + 1, j) - self.at(i, j)).abs());
                }
                if j + 1 < self.depth {
                    z = z.max((self.at(i, j + 1) - self.at(i, j)).abs());
                }
            }
        }
        (x, z)
    }
}
