//! Axis-aligned boxes: the bounds analysis gives every node.

use glam::{DMat3, DVec3};

/// An axis-aligned box, possibly infinite on any side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: DVec3,
    /// Upper corner.
    pub max: DVec3,
}

impl Aabb {
    /// All of space.
    pub const INFINITE: Self =
        Self { min: DVec3::splat(f64::NEG_INFINITY), max: DVec3::splat(f64::INFINITY) };

    /// The box ±half.
    #[must_use]
    pub fn centred(half: DVec3) -> Self {
        Self { min: -half, max: half }
    }

    /// The smallest box holding both.
    #[must_use]
    pub fn union(self, o: Self) -> Self {
        Self { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    /// The overlap of both (may be empty: min > max).
    #[must_use]
    pub fn intersection(self, o: Self) -> Self {
        Self { min: self.min.max(o.min), max: self.max.min(o.max) }
    }

    /// Grown by `r` on every side.
    #[must_use]
    pub fn expand(self, r: f64) -> Self {
        Self { min: self.min - r, max: self.max + r }
    }

    /// Whether `p` lies inside (with tolerance `tol`).
    #[must_use]
    pub fn contains(&self, p: DVec3, tol: f64) -> bool {
        p.cmpge(self.min - tol).all() && p.cmple(self.max + tol).all()
    }

    /// The image under p ↦ m·p + t, by interval arithmetic (infinite sides stay
    /// infinite only where the matrix mixes them in).
    #[must_use]
    pub fn transformed(self, m: DMat3, t: DVec3) -> Self {
        let mut min = t;
        let mut max = t;
        for i in 0..3 {
            for j in 0..3 {
                let a = m.col(j)[i];
                if a == 0.0 {
                    continue;
                }
                let (lo, hi) = (a * self.min[j], a * self.max[j]);
                min[i] += lo.min(hi);
                max[i] += lo.max(hi);
            }
        }
        Self { min, max }
    }

    /// The box in float32, grown by about ten ulps of its largest coordinate
    /// so that rounding never shrinks it (bound tests in generated code).
    #[must_use]
    #[allow(clippy::cast_possible_truncation)]
    pub fn outward_f32(self) -> ([f32; 3], [f32; 3]) {
        let m = self.min.abs().max(self.max.abs()).max_element() * 1e-6;
        let f = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32];
        (f(self.min - m), f(self.max + m))
    }

    /// Largest distance from the y axis of any point inside.
    #[must_use]
    pub fn radius_about_y(&self) -> f64 {
        let x = self.min.x.abs().max(self.max.x.abs());
        let z = self.min.z.abs().max(self.max.z.abs());
        x.hypot(z)
    }
}
