//! Ray clipping: the scene's bounds as a few pieces the shader intersects each
//! ray with, so marching starts where a ray enters the scene and stops where it
//! leaves. A ground plane is a half-space, not an infinite box, so a scene with a
//! tilted floor still clips the rays that go to the sky.
#![forbid(unsafe_code)]

use glam::DVec3;

use glam::DMat3;

use crate::scene::eval::{mat4, v3 as v};
use crate::scene::lower::{Aabb, LNode, Op};
use crate::scene::{BlendKind, ShapeKind};

/// The most pieces the `Frame` block holds.
pub const MAX_PIECES: usize = 8;

/// One piece of the clip region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ClipPiece {
    /// An axis-aligned box (sides may be infinite), and the reach (α, β) of
    /// what it bounds: where that field is at most δ ≥ 0, the point lies within
    /// α·δ + β of the box along each axis ([`LNode::reach`] in world units, or
    /// less where that is Euclidean only to hold an intersection).
    Box(Aabb, [f64; 2]),
    /// The half-space dot(p, n) + h ≤ 0, where dot(p, n) + h is the field of a
    /// plane (n is not unit where a matrix scales the plane's distance).
    HalfSpace(DVec3, f64),
}

/// The pieces whose union holds every surface of `root`: boxes grown by the hit
/// threshold `threshold(t)` at the farthest distance t (at most `far`) from `eye`
/// they reach, since a ray stops that close to a surface; half-spaces as they
/// are (the shader grows them by the threshold along each ray). Empty when
/// nothing bounds the scene (rays are then not clipped).
#[must_use]
pub fn clip_pieces(root: &LNode, eye: DVec3, far: f64, threshold: impl Fn(f64) -> f64) -> Vec<ClipPiece> {
    let mut boxes: Vec<(Aabb, [f64; 2])> = Vec::new();
    let mut planes = Vec::new();
    collect(root, Local::WORLD, None, &mut boxes, &mut planes);
    if boxes.len() + planes.len() > MAX_PIECES {
        let widest = |a: [f64; 2], b: [f64; 2]| [a[0].max(b[0]), a[1].max(b[1])];
        boxes = boxes.into_iter().reduce(|a, b| (a.0.union(b.0), widest(a.1, b.1))).into_iter().collect();
    }
    if boxes.len() + planes.len() > MAX_PIECES {
        boxes = vec![(root.bounds, root.reach)];
        planes.clear();
    }
    if boxes.iter().any(|b| b.0 == Aabb::INFINITE) {
        return Vec::new();
    }
    let reach = |b: &Aabb| {
        let corner = DVec3::select((eye - b.min).abs().cmpgt((eye - b.max).abs()), b.min, b.max);
        (corner - eye).length().min(far)
    };
    // A box is cut to the outside of the half-spaces first, so its reach (and the
    // threshold it grows by) is that of the part that can hold a surface: a post
    // standing on the floor, unbounded below, would otherwise grow by the
    // threshold at max_dist.
    let within = |b: Aabb| {
        let cut = outside_planes(b, &planes, threshold(far));
        let m = threshold(reach(&cut));
        outside_planes(b, &planes, m).expand(m)
    };
    boxes
        .into_iter()
        .map(|(b, reach)| ClipPiece::Box(within(b), reach))
        .chain(planes.iter().map(|&(n, h)| ClipPiece::HalfSpace(n, h)))
        .collect()
}

/// The part of `b` where every axis-aligned half-space of `planes` is at least
/// `-margin`: a union's field is at most each member's, so where a ray stops
/// (|field| within the threshold `margin`) no plane's field is below −margin.
/// Tilted planes leave the box as it is.
fn outside_planes(mut b: Aabb, planes: &[(DVec3, f64)], margin: f64) -> Aabb {
    for (n, h) in planes {
        let axes: Vec<usize> = (0..3).filter(|&k| n[k] != 0.0).collect();
        if let [k] = axes[..] {
            // n_k·x_k + h ≥ −margin.
            let bound = (-margin - h) / n[k];
            if n[k] > 0.0 {
                b.min[k] = b.min[k].max(bound);
            } else {
                b.max[k] = b.max[k].min(bound);
            }
        }
    }
    b
}

/// The frame a node's field is evaluated in: local = a·world + b, and the
/// field in world units is `f` times the local one.
#[derive(Clone, Copy)]
struct Local {
    a: DMat3,
    b: DVec3,
    f: f64,
}

impl Local {
    const WORLD: Self = Self { a: DMat3::IDENTITY, b: DVec3::ZERO, f: 1.0 };

    /// This frame followed by local' = m·local + t, the field times `f`.
    fn then(self, m: DMat3, t: DVec3, f: f64) -> Self {
        Self { a: m * self.a, b: m * self.b + t, f: self.f * f }
    }
}

/// The pieces of `node`, seen in `frame`, in world coordinates: through unions
/// and the transforms above them, a plane is a half-space (its field as the
/// affine function it is) and anything else its bounding box. `top`: the first
/// node below the unions at the root on the way here, whose reach
/// (`LNode::reach`, composed through the transforms below it) holds for every
/// box under it.
fn collect<'a>(
    node: &'a LNode,
    frame: Local,
    top: Option<&'a LNode>,
    boxes: &mut Vec<(Aabb, [f64; 2])>,
    planes: &mut Vec<(DVec3, f64)>,
) {
    let top = top.or((!node.op.is_union()).then_some(node));
    // A warp whose point map is affine (a scale) is seen through, as the transforms are.
    let warp_frame = match &node.op {
        Op::Warp(kind, a, _) => kind.def().frame.map(|to| to(&a.iter().map(|s| s.value).collect::<Vec<_>>())),
        _ => None,
    };
    if let Some((m, t, f)) = warp_frame {
        collect(&node.children[0], frame.then(m, t, f), top, boxes, planes);
        return;
    }
    let inner = match &node.op {
        op if op.is_union() => {
            for c in &node.children {
                collect(c, frame, top, boxes, planes);
            }
            return;
        }
        Op::Matrix(m, div) => {
            let m = mat4(m);
            frame.then(DMat3::from_mat4(m), m.w_axis.truncate(), 1.0 / div.value)
        }
        Op::Shape(ShapeKind::Plane, s) => {
            // f·(dot(a·p + b, n) + h) = dot(p, f·aᵀ·n) + f·(dot(b, n) + h).
            let (n, h, f) = (v(&s[..3]), s[3].value, frame.f);
            planes.push((frame.a.transpose() * n * f, f * (frame.b.dot(n) + h)));
            return;
        }
        _ => {
            // p = a⁻¹·(local − b).
            let inv = frame.a.inverse();
            let mut reach = top.unwrap_or(node).reach;
            // Shadow rays grow a box along each axis (shade.glsl, shadow_span),
            // and within ρ of every child's box is within ρ of their
            // intersection along each axis: there an intersection's reach is its
            // children's, without the √3 that turns it Euclidean (`top`'s is at
            // least √3 times theirs). Only under translations alone, since a
            // rotated axis-aligned margin is not one.
            let translated = frame.a == DMat3::IDENTITY && frame.f == 1.0;
            if translated
                && matches!(node.op, Op::Blend(BlendKind::Intersection | BlendKind::SmoothIntersection, _))
            {
                reach = reach.map(|r| r / 3.0_f64.sqrt());
            }
            boxes.push((node.bounds.transformed(inv, -(inv * frame.b)), reach));
            return;
        }
    };
    collect(&node.children[0], inner, top, boxes, planes);
}

impl ClipPiece {
    /// Whether a point `p` where the field is `d` ≥ 0 lies in the piece grown
    /// as shadow rays grow it (shade.glsl, shadow_span): a box by its reach
    /// along each axis, a half-space on its own field (within 1e-9, for
    /// rounding). Every such point lies in some piece: the claim the shadow
    /// span rests on.
    #[must_use]
    pub fn holds(&self, p: DVec3, d: f64) -> bool {
        match self {
            Self::Box(b, [alpha, beta]) => {
                let gap = (b.min - p).max(p - b.max).max(DVec3::ZERO).max_element();
                gap <= alpha * d + beta + 1e-9
            }
            Self::HalfSpace(n, h) => p.dot(*n) + h <= d + 1e-9,
        }
    }

    /// The piece in coordinates relative to `origin` (camera-relative evaluation).
    #[must_use]
    pub fn relative_to(self, origin: DVec3) -> Self {
        match self {
            Self::Box(b, reach) => Self::Box(Aabb { min: b.min - origin, max: b.max - origin }, reach),
            // dot(q + origin, n) + h = dot(q, n) + (h + n·origin).
            Self::HalfSpace(n, h) => Self::HalfSpace(n, h + n.dot(origin)),
        }
    }
}

/// The pieces as the `Frame` block's `clip` array and count. The word after a
/// box's far corner holds its reach as one slope, α + β/`delta_min` (β/δ is
/// at most that for δ ≥ `delta_min`): shadow rays ask where the field can be
/// at most t/k, inside the box grown by that slope times t/k (shade.glsl,
/// shadow_span).
#[must_use]
#[allow(clippy::cast_possible_truncation)]
pub fn clip_uniforms(pieces: &[ClipPiece], delta_min: f64) -> ([[f32; 4]; 16], u32) {
    let f = |v: f64| v.clamp(-1e30, 1e30) as f32;
    let mut out = [[0.0; 4]; 16];
    for (i, p) in pieces.iter().take(MAX_PIECES).enumerate() {
        let (a, b) = match p {
            ClipPiece::Box(b, [alpha, beta]) => {
                let slope = alpha + beta / delta_min.max(1e-30);
                ([f(b.min.x), f(b.min.y), f(b.min.z), 0.0], [f(b.max.x), f(b.max.y), f(b.max.z), f(slope)])
            }
            ClipPiece::HalfSpace(n, h) => ([f(n.x), f(n.y), f(n.z), 1.0], [f(*h), 0.0, 0.0, 0.0]),
        };
        out[2 * i] = a;
        out[2 * i + 1] = b;
    }
    (out, pieces.len().min(MAX_PIECES) as u32)
}

/// How many box pieces and how many half-spaces the first `count` pieces of
/// `clip` (from [`clip_uniforms`]) are: render.comp's `CLIP_BOXES` and
/// `CLIP_PLANES`. The shader takes the boxes to come first, as
/// [`clip_pieces`] orders them.
#[must_use]
pub fn clip_kinds(clip: &[[f32; 4]; 16], count: u32) -> [u32; 2] {
    let pieces = (count as usize).min(MAX_PIECES);
    let boxes = (0..pieces).take_while(|&i| clip[2 * i][3] == 0.0).count();
    debug_assert!((boxes..pieces).all(|i| clip[2 * i][3] != 0.0), "a box after a half-space");
    [boxes as u32, (pieces - boxes) as u32]
}

/// What the shader's clip_ray finds along a ray (with a zero hit threshold).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayClip {
    /// [t0, t1] within [0, far] to march: the hull of the box pieces, and of the
    /// half-spaces the ray starts inside when `plane` is `None`; `None` where
    /// there is nothing to march.
    pub span: Option<(f64, f64)>,
    /// Where the ray meets a plane that is the hit unless `span` holds an
    /// earlier one: from outside every half-space, the nearest plane crossing
    /// (no surface lies beyond it; outside the boxes the plane is all there
    /// is); from inside some, where the ray has left them all, when that is
    /// outside the boxes (`span` is then `None`). Both are `None` where the ray
    /// stays inside half-spaces up to `far`.
    pub plane: Option<f64>,
}

/// The f64 twin of the shader's clip_ray with a zero hit threshold.
#[must_use]
pub fn clip_ray(pieces: &[ClipPiece], ro: DVec3, rd: DVec3, far: f64) -> RayClip {
    if pieces.is_empty() {
        return RayClip { span: Some((0.0, far)), plane: None };
    }
    let mut span: Option<(f64, f64)> = None;
    let (mut exit_inside, mut leave_inside, mut cross_outside) = (None::<f64>, 0.0_f64, f64::INFINITY);
    for p in pieces {
        match p {
            ClipPiece::Box(b, _) => {
                let (mut lo, mut hi) = (0.0_f64, far);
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
                if lo <= hi {
                    span = Some(span.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
                }
            }
            ClipPiece::HalfSpace(n, h) => {
                let (s, along) = (ro.dot(*n) + h, rd.dot(*n));
                let cross = if along == 0.0 { f64::INFINITY } else { -s / along };
                if s > 0.0 {
                    if along < 0.0 {
                        cross_outside = cross_outside.min(cross);
                    }
                } else {
                    let exit = if along > 0.0 { cross } else { f64::INFINITY };
                    exit_inside = Some(exit_inside.map_or(exit, |e| e.max(exit)));
                    leave_inside = leave_inside.max(exit.min(far));
                }
            }
        }
    }
    let Some(exit) = exit_inside else {
        return RayClip { span, plane: Some(cross_outside).filter(|&t| t <= far) };
    };
    if exit > far || cross_outside <= exit {
        return RayClip { span: None, plane: None };
    }
    if span.map_or(true, |(a, b)| exit < a || exit > b) {
        return RayClip { span: None, plane: Some(exit) };
    }
    RayClip { span: Some((0.0, span.map_or(leave_inside, |(_, b)| b.max(leave_inside)))), plane: None }
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;
    use crate::scene::builder::{cylinder, ground, plane, sphere};
    use crate::scene::lower::lower;
    use crate::scene::Scene;
    use glam::{vec2, vec3, Vec3};

    /// The reach each box piece carries holds: wherever the field is at most
    /// δ, the point lies within reach·δ of some box along each axis, or the
    /// half-space's field is at most δ (sampled around a capped cylinder, an
    /// intersection, alone and rotated, beside a sphere and a floor).
    #[test]
    fn box_reaches_bound_where_the_field_is_small() {
        use crate::scene::eval::distance;
        let capped = cylinder(vec2(0.0, 0.0), 0.6).intersection(plane(Vec3::Y, -2.0));
        let sphere_at = sphere(1.0).translate(vec3(-3.0, 1.0, 0.0));
        for (rotated, expected) in [(false, 1.0), (true, 3.0_f64.sqrt())] {
            let part = if rotated { capped.clone().rotate(Vec3::X, 0.4) } else { capped.clone() };
            let scene =
                Scene::new(ground().union(sphere_at.clone()).union(part.translate(vec3(1.2, 0.0, -0.4))));
            let root = lower(&scene, 0.0, "test").expect("lower").root;
            let pieces = clip_pieces(&root, DVec3::ZERO, 100.0, |_| 0.0);
            let reaches: Vec<f64> = pieces
                .iter()
                .filter_map(|p| if let ClipPiece::Box(_, r) = p { Some(r[0]) } else { None })
                .collect();
            assert_eq!(reaches, vec![1.0, expected], "{pieces:?}");
            let mut checked = 0;
            for i in 0..40_000_u32 {
                // A scrambled grid over [-6, 6]³.
                let u =
                    |k: u32| f64::from((i.wrapping_mul(2_654_435_761).rotate_left(k * 11)) % 1000) / 1000.0;
                let p = DVec3::new(12.0 * u(0) - 6.0, 12.0 * u(1) - 6.0, 12.0 * u(2) - 6.0);
                let d = distance(&root, p);
                if d <= 0.0 {
                    continue;
                }
                checked += 1;
                let held = pieces.iter().any(|piece| piece.holds(p, d));
                assert!(held, "rotated {rotated}: the field is {d} at {p}, beyond every grown piece");
            }
            assert!(checked > 10_000, "{checked}");
        }
    }

    #[test]
    fn a_floor_and_a_sphere_clip_the_sky() {
        let scene = Scene::new(ground().union(sphere(1.0).translate(vec3(0.0, 1.0, 0.0))));
        let root = lower(&scene, 0.0, "test").expect("lower").root;
        let pieces = clip_pieces(&root, DVec3::ZERO, 100.0, |_| 0.0);
        assert_eq!(pieces.len(), 2);
        let eye = DVec3::new(0.0, 3.0, 8.0);
        let sky = clip_ray(&pieces, eye, DVec3::Y, 100.0);
        assert_eq!(sky, RayClip { span: None, plane: None }, "a ray to the sky meets nothing");
        let at_sphere = clip_ray(&pieces, eye, (DVec3::new(0.0, 1.0, 0.0) - eye).normalize(), 100.0);
        let (t0, _) = at_sphere.span.expect("a ray at the sphere enters its box");
        assert!(t0 > 6.0 && t0 < 8.0, "{t0}");
        assert!(at_sphere.plane.is_some_and(|t| t > 12.0 && t < 13.0), "and crosses the floor behind it");
        // A ray downwards meets the floor at y = 0, and nothing else.
        let down = clip_ray(&pieces, eye, -DVec3::Y, 100.0);
        assert_eq!(down, RayClip { span: None, plane: Some(3.0) });
        // From under the floor, away from the sphere, the floor's plane is the hit.
        let below = clip_ray(&pieces, DVec3::new(5.0, -1.0, 0.0), DVec3::Y, 100.0);
        assert_eq!(below, RayClip { span: None, plane: Some(1.0) });
        // Under the sphere it is marched: the sphere may hold the ray past the plane.
        let under = clip_ray(&pieces, DVec3::new(0.0, -1.0, 0.0), DVec3::Y, 100.0);
        assert_eq!(under, RayClip { span: Some((0.0, 3.0)), plane: None });
        // Down from under the floor the ray never leaves it.
        let deeper = clip_ray(&pieces, DVec3::new(5.0, -1.0, 0.0), -DVec3::Y, 100.0);
        assert_eq!(deeper, RayClip { span: None, plane: None });
    }

    /// A plane under translations, rotations, scales and matrices, inside nested
    /// unions under a translation, is still a half-space piece, whose field is
    /// the plane's as the evaluator computes it; the shapes beside it are boxes.
    #[test]
    fn transformed_planes_in_nested_unions_are_half_spaces() {
        use crate::scene::eval::distance;
        use crate::scene::{Kind, MatrixOp, Node, Param};
        let tilted = plane(Vec3::new(0.3, 1.0, 0.2).normalize(), 0.4)
            .rotate(Vec3::new(1.0, 0.0, 1.0), 0.3)
            .scale(1.7)
            .translate(vec3(0.5, -0.2, 0.1))
            .matrix(vec![MatrixOp::Scale([1.3, 0.8, 1.1].map(Param::num))]);
        let inner = Node::new(Kind::union(vec![tilted.clone(), sphere(0.5).translate(vec3(3.0, 0.0, 0.0))]));
        let by = vec3(0.0, 2.0, -1.0);
        let scene = Scene::new(Node::new(Kind::union(vec![sphere(1.0), inner.translate(by)])));
        let root = lower(&scene, 0.0, "test").expect("lower").root;
        let pieces = clip_pieces(&root, DVec3::ZERO, 100.0, |_| 0.0);
        let halves: Vec<_> = pieces.iter().filter(|p| matches!(p, ClipPiece::HalfSpace(..))).collect();
        assert_eq!((pieces.len(), halves.len()), (3, 1), "{pieces:?}");
        let ClipPiece::HalfSpace(n, h) = *halves[0] else { unreachable!() };
        let field = lower(&Scene::new(tilted.translate(by)), 0.0, "test").expect("lower").root;
        for p in [DVec3::new(0.3, 2.0, -1.0), DVec3::new(-4.0, -3.0, 2.5), DVec3::new(7.0, 0.1, 0.0)] {
            let (affine, exact) = (p.dot(n) + h, distance(&field, p));
            assert!((affine - exact).abs() < 1e-12, "at {p}: {affine} against {exact}");
        }
        let moved = Aabb { min: DVec3::new(2.5, 1.5, -1.5), max: DVec3::new(3.5, 2.5, -0.5) };
        assert!(pieces.iter().any(|p| matches!(p, ClipPiece::Box(b, _) if (b.min - moved.min).length() < 1e-12 && (b.max - moved.max).length() < 1e-12)), "{pieces:?}");
    }

    /// A post unbounded below (a cylinder under a plane) standing on the floor:
    /// its box is cut at the floor less the threshold, and grows by the
    /// threshold at its own far corner, not at max_dist.
    #[test]
    fn a_post_on_the_floor_is_cut_at_the_floor() {
        let post = cylinder(vec2(-2.0, 0.0), 0.2).intersection(plane(Vec3::Y, -3.0));
        let root = lower(&Scene::new(ground().union(post)), 0.0, "test").expect("lower").root;
        let eye = DVec3::new(0.0, 5.0, 11.0);
        let pieces = clip_pieces(&root, eye, 100.0, |t| 1e-3 * t);
        let [ClipPiece::Box(b, _), ClipPiece::HalfSpace(..)] = pieces[..] else { panic!("{pieces:?}") };
        // The far corner of the box first cut with the threshold at max_dist.
        let reach = (DVec3::new(-2.2, -0.1, -0.2) - eye).length();
        let m = 1e-3 * reach;
        assert!(
            (b.min.y + 2.0 * m).abs() < 1e-4 * m,
            "{b:?}: cut at the floor less the threshold, and grown by it"
        );
        assert!((b.max.y - (3.0 + m)).abs() < 1e-12 && (b.min.x - (-2.2 - m)).abs() < 1e-12, "{b:?}");
        // Without the floor the post reaches max_dist downwards.
        let lone = lower(
            &Scene::new(cylinder(vec2(-2.0, 0.0), 0.2).intersection(plane(Vec3::Y, -3.0))),
            0.0,
            "test",
        );
        let pieces = clip_pieces(&lone.expect("lower").root, eye, 100.0, |t| 1e-3 * t);
        let [ClipPiece::Box(b, _)] = pieces[..] else { panic!("{pieces:?}") };
        assert!((b.min.x - (-2.2 - 0.1)).abs() < 1e-12, "{b:?}");
    }

    #[test]
    fn a_tilted_floor_is_a_half_space_and_an_unbounded_shape_turns_clipping_off() {
        let scene = Scene::new(plane(Vec3::new(0.0, 1.0, 0.2).normalize(), 0.0).union(sphere(1.0)));
        let root = lower(&scene, 0.0, "test").expect("lower").root;
        assert_eq!(root.bounds, Aabb::INFINITE, "the tilted floor's box is all of space");
        let pieces = clip_pieces(&root, DVec3::ZERO, 100.0, |_| 0.0);
        let up = clip_ray(&pieces, DVec3::new(0.0, 3.0, 0.0), DVec3::Y, 100.0);
        assert_eq!(up, RayClip { span: None, plane: None });
        let lone = Scene::new(cylinder(vec2(0.0, 0.0), 1.0));
        let root = lower(&lone, 0.0, "test").expect("lower").root;
        assert!(
            !clip_pieces(&root, DVec3::ZERO, 100.0, |_| 0.0).is_empty(),
            "a cylinder is bounded in x and z"
        );
    }
}
