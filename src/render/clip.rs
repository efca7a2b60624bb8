//! Ray clipping: the scene's bounds as a few pieces the shader intersects each
//! ray with, so marching starts where a ray enters the scene and stops where it
//! leaves. A ground plane is a half-space, not an infinite box, so a scene with a
//! tilted floor still clips the rays that go to the sky.
#![forbid(unsafe_code)]

use glam::DVec3;

use crate::scene::lower::{Aabb, LNode, Op};

/// The most pieces the `Frame` block holds.
pub const MAX_PIECES: usize = 8;

/// One piece of the clip region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ClipPiece {
    /// An axis-aligned box (sides may be infinite).
    Box(Aabb),
    /// The half-space dot(p, n) + h ≤ 0.
    HalfSpace(DVec3, f64),
}

/// The pieces whose union holds every surface of `root`: boxes grown by the hit
/// threshold `threshold(t)` at the farthest distance t (at most `far`) from `eye`
/// they reach, since a ray stops that close to a surface; half-spaces as they
/// are (the shader grows them by the threshold along each ray). Empty when
/// nothing bounds the scene (rays are then not clipped).
#[must_use]
pub fn clip_pieces(root: &LNode, eye: DVec3, far: f64, threshold: impl Fn(f64) -> f64) -> Vec<ClipPiece> {
    let parts: Vec<&LNode> = if root.op == Op::Union { root.children.iter().collect() } else { vec![root] };
    let mut boxes: Vec<Aabb> = Vec::new();
    let mut planes = Vec::new();
    for part in parts {
        match &part.op {
            Op::Plane(n, h) => planes.push((DVec3::new(n[0].value, n[1].value, n[2].value), h.value)),
            _ => boxes.push(part.bounds),
        }
    }
    if boxes.len() + planes.len() > MAX_PIECES {
        boxes = boxes.into_iter().reduce(Aabb::union).into_iter().collect();
    }
    if boxes.len() + planes.len() > MAX_PIECES {
        boxes = vec![root.bounds];
        planes.clear();
    }
    if boxes.contains(&Aabb::INFINITE) {
        return Vec::new();
    }
    let reach = |b: &Aabb| {
        let corner = DVec3::select((eye - b.min).abs().cmpgt((eye - b.max).abs()), b.min, b.max);
        (corner - eye).length().min(far)
    };
    boxes
        .into_iter()
        .map(|b| ClipPiece::Box(b.expand(threshold(reach(&b)))))
        .chain(planes.into_iter().map(|(n, h)| ClipPiece::HalfSpace(n, h)))
        .collect()
}

impl ClipPiece {
    /// The piece in coordinates relative to `origin` (camera-relative evaluation).
    #[must_use]
    pub fn relative_to(self, origin: DVec3) -> Self {
        match self {
            Self::Box(b) => Self::Box(Aabb { min: b.min - origin, max: b.max - origin }),
            // dot(q + origin, n) + h = dot(q, n) + (h + n·origin).
            Self::HalfSpace(n, h) => Self::HalfSpace(n, h + n.dot(origin)),
        }
    }
}

/// The pieces as the `Frame` block's `clip` array and count.
#[must_use]
#[allow(clippy::cast_possible_truncation)]
pub fn clip_uniforms(pieces: &[ClipPiece]) -> ([[f32; 4]; 16], u32) {
    let f = |v: f64| v.clamp(-1e30, 1e30) as f32;
    let mut out = [[0.0; 4]; 16];
    for (i, p) in pieces.iter().take(MAX_PIECES).enumerate() {
        let (a, b) = match p {
            ClipPiece::Box(b) => {
                ([f(b.min.x), f(b.min.y), f(b.min.z), 0.0], [f(b.max.x), f(b.max.y), f(b.max.z), 0.0])
            }
            ClipPiece::HalfSpace(n, h) => ([f(n.x), f(n.y), f(n.z), 1.0], [f(*h), 0.0, 0.0, 0.0]),
        };
        out[2 * i] = a;
        out[2 * i + 1] = b;
    }
    (out, pieces.len().min(MAX_PIECES) as u32)
}

/// The f64 twin of the shader's clip_ray with a zero hit threshold: [t0, t1]
/// within [0, far], or `None`.
#[must_use]
pub fn clip_ray(pieces: &[ClipPiece], ro: DVec3, rd: DVec3, far: f64) -> Option<(f64, f64)> {
    if pieces.is_empty() {
        return Some((0.0, far));
    }
    let mut span: Option<(f64, f64)> = None;
    for p in pieces {
        let (mut lo, mut hi) = (0.0_f64, far);
        match p {
            ClipPiece::Box(b) => {
                for k in 0..3 {
                    if rd[k].abs() < 1e-12 {
                        if ro[k] < b.min[k] || ro[k] > b.max[k] {
                            hi = -1.0;
                        }
                    } else {
                        let (ta, tb) = ((b.min[k] - ro[k]) / rd[k], (b.max[k] - ro[k]) / rd[k]);
                        lo = lo.max(ta.min(tb));
                        hi = hi.min(ta.max(tb));
                    }
                }
            }
            ClipPiece::HalfSpace(n, h) => {
                let (s, along) = (ro.dot(*n) + h, rd.dot(*n));
                if s <= 0.0 {
                    if along > 0.0 {
                        hi = hi.min(-s / along);
                    }
                } else if along < 0.0 {
                    lo = lo.max(-s / along);
                } else {
                    hi = -1.0;
                }
            }
        }
        if lo <= hi {
            span = Some(span.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
        }
    }
    span
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;
    use crate::scene::builder::{cylinder, ground, plane, sphere};
    use crate::scene::lower::lower;
    use crate::scene::Scene;
    use glam::{vec2, vec3, Vec3};

    #[test]
    fn a_floor_and_a_sphere_clip_the_sky() {
        let scene = Scene::new(ground().union(sphere(1.0).translate(vec3(0.0, 1.0, 0.0))));
        let root = lower(&scene, 0.0, "test").expect("lower").root;
        let pieces = clip_pieces(&root, DVec3::ZERO, 100.0, |_| 0.0);
        assert_eq!(pieces.len(), 2);
        let eye = DVec3::new(0.0, 3.0, 8.0);
        assert!(clip_ray(&pieces, eye, DVec3::Y, 100.0).is_none(), "a ray to the sky meets nothing");
        let (t0, _) = clip_ray(&pieces, eye, (DVec3::new(0.0, 1.0, 0.0) - eye).normalize(), 100.0)
            .expect("a ray at the sphere enters its box");
        assert!(t0 > 6.0 && t0 < 8.0, "{t0}");
        // A ray downwards enters the floor's half-space at y = 0.
        let (t0, t1) = clip_ray(&pieces, eye, -DVec3::Y, 100.0).expect("floor");
        assert!((t0 - 3.0).abs() < 1e-12 && t1 == 100.0, "{t0} {t1}");
    }

    #[test]
    fn a_tilted_floor_is_a_half_space_and_an_unbounded_shape_turns_clipping_off() {
        let scene = Scene::new(plane(Vec3::new(0.0, 1.0, 0.2).normalize(), 0.0).union(sphere(1.0)));
        let root = lower(&scene, 0.0, "test").expect("lower").root;
        assert_eq!(root.bounds, Aabb::INFINITE, "the tilted floor's box is all of space");
        let pieces = clip_pieces(&root, DVec3::ZERO, 100.0, |_| 0.0);
        assert!(clip_ray(&pieces, DVec3::new(0.0, 3.0, 0.0), DVec3::Y, 100.0).is_none());
        let lone = Scene::new(cylinder(vec2(0.0, 0.0), 1.0));
        let root = lower(&lone, 0.0, "test").expect("lower").root;
        assert!(
            !clip_pieces(&root, DVec3::ZERO, 100.0, |_| 0.0).is_empty(),
            "a cylinder is bounded in x and z"
        );
    }
}
