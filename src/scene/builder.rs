//! Building scenes in Rust, in the spirit of glam:
//!
//! ```
//! use glam::{vec3, Vec3};
//! use marcher::scene::builder::*;
//! let shape = sphere(1.0).translate(vec3(0.0, 3.0, 0.0)).smooth_union(cube(Vec3::ONE), 0.3);
//! let scene = marcher::scene::Scene::new(shape.union(ground()));
//! ```

use glam::{Mat4, Vec2, Vec3};

use super::blends::BlendKind;
use super::model::{
    Glsl, HeightField, HeightMap, Kind, MatrixOp, Node, Param, RepeatOptions, Shape, ShapeKind, WarpKind,
};

fn p3(v: Vec3) -> [Param; 3] {
    v.to_array().map(Param::from)
}

/// The primitive `kind` with its fields' numbers `args`, flattened in the
/// order of its table entry's fields ([`super::shapes::SHAPES`]).
///
/// # Panics
/// If `args` holds another number of values than the shape has.
#[must_use]
pub fn shape(kind: ShapeKind, args: Vec<Param>) -> Node {
    let n = super::fields::count(kind.def().fields);
    assert_eq!(args.len(), n, "{} takes {n} numbers", kind.def().name);
    Node::new(Kind::Shape(Shape { kind, args }))
}

/// A sphere of radius `r` at the origin.
#[must_use]
pub fn sphere(r: impl Into<Param>) -> Node {
    shape(ShapeKind::Sphere, vec![r.into()])
}

/// A box with half-extents `half` (the lecture's cube).
#[must_use]
pub fn cube(half: Vec3) -> Node {
    shape(ShapeKind::Box, p3(half).to_vec())
}

/// The lecture's infinite cylinder along y, axis through (center.x, ·, center.y).
#[must_use]
pub fn cylinder(center: Vec2, radius: impl Into<Param>) -> Node {
    shape(ShapeKind::Cylinder, vec![center.x.into(), center.y.into(), radius.into()])
}

/// A torus in the xz plane.
#[must_use]
pub fn torus(major: impl Into<Param>, minor: impl Into<Param>) -> Node {
    shape(ShapeKind::Torus, vec![major.into(), minor.into()])
}

/// A capsule along y: within `radius` of the segment of length `height` centred
/// on the origin.
#[must_use]
pub fn capsule(height: impl Into<Param>, radius: impl Into<Param>) -> Node {
    shape(ShapeKind::Capsule, vec![height.into(), radius.into()])
}

/// A box with half-extents `half` whose edges are rounded by `radius`.
#[must_use]
pub fn round_box(half: Vec3, radius: impl Into<Param>) -> Node {
    shape(ShapeKind::RoundBox, [p3(half).to_vec(), vec![radius.into()]].concat())
}

/// An ellipsoid with semi-axes `radii`.
#[must_use]
pub fn ellipsoid(radii: Vec3) -> Node {
    shape(ShapeKind::Ellipsoid, p3(radii).to_vec())
}

/// A cylinder along y with flat caps, `height` tall, centred on the origin.
#[must_use]
pub fn capped_cylinder(height: impl Into<Param>, radius: impl Into<Param>) -> Node {
    shape(ShapeKind::CappedCylinder, vec![height.into(), radius.into()])
}

/// The octahedron |x| + |y| + |z| ≤ size.
#[must_use]
pub fn octahedron(size: impl Into<Param>) -> Node {
    shape(ShapeKind::Octahedron, vec![size.into()])
}

/// A cone along y cut flat at y = ±height/2, radius `bottom` below and `top` above.
#[must_use]
pub fn capped_cone(height: impl Into<Param>, bottom: impl Into<Param>, top: impl Into<Param>) -> Node {
    shape(ShapeKind::CappedCone, vec![height.into(), bottom.into(), top.into()])
}

/// The hull of two spheres on the y axis `height` apart, radius `bottom` below and `top` above.
#[must_use]
pub fn round_cone(height: impl Into<Param>, bottom: impl Into<Param>, top: impl Into<Param>) -> Node {
    shape(ShapeKind::RoundCone, vec![height.into(), bottom.into(), top.into()])
}

/// A prism along y over the regular hexagon in xz with sides `radius` from the centre.
#[must_use]
pub fn hex_prism(radius: impl Into<Param>, height: impl Into<Param>) -> Node {
    shape(ShapeKind::HexPrism, vec![radius.into(), height.into()])
}

/// A prism along y over the equilateral triangle in xz with sides `radius` from the centre.
#[must_use]
pub fn tri_prism(radius: impl Into<Param>, height: impl Into<Param>) -> Node {
    shape(ShapeKind::TriPrism, vec![radius.into(), height.into()])
}

/// A torus in the xz plane kept within `angle` radians of +z either way, ends rounded.
#[must_use]
pub fn capped_torus(major: impl Into<Param>, minor: impl Into<Param>, angle: impl Into<Param>) -> Node {
    shape(ShapeKind::CappedTorus, vec![major.into(), minor.into(), angle.into()])
}

/// A chain link in the xz plane: straight tubes `length` long between rounded ends.
#[must_use]
pub fn link(length: impl Into<Param>, major: impl Into<Param>, minor: impl Into<Param>) -> Node {
    shape(ShapeKind::Link, vec![length.into(), major.into(), minor.into()])
}

/// The part of the ball of `radius` within `angle` radians of +y, apex at the origin.
#[must_use]
pub fn solid_angle(angle: impl Into<Param>, radius: impl Into<Param>) -> Node {
    shape(ShapeKind::SolidAngle, vec![angle.into(), radius.into()])
}

/// A height field over the block of `size` (x, z), `height` tall, its terrain
/// the bilinear surface of `map`'s samples (made in code: it has no file, so
/// [`to_text`](crate::scene::to_text) writes an empty image name).
#[must_use]
pub fn height_field(map: HeightMap, size: Vec2, height: impl Into<Param>) -> Node {
    Node::new(Kind::HeightField(HeightField {
        image: String::new(),
        function: None,
        image_span: super::model::Span::default(),
        map: Some(std::sync::Arc::new(map)),
        size: [size.x.into(), size.y.into()],
        height: height.into(),
    }))
}

/// A distance function of your own in GLSL: `source` holds `float
/// function(vec3 p)` (and any helpers), its surface inside the box `min`…`max`
/// and its value changing by at most `lipschitz` per unit (made in code: it
/// has no file, so [`to_text`](crate::scene::to_text) writes an empty name).
#[must_use]
pub fn glsl(source: &str, function: &str, min: Vec3, max: Vec3, lipschitz: impl Into<Param>) -> Node {
    let b = [min.to_array(), max.to_array()].concat();
    Node::new(Kind::Glsl(Glsl {
        file: String::new(),
        file_span: super::model::Span::default(),
        function: function.to_owned(),
        source: source.into(),
        bounds: Box::new([0, 1, 2, 3, 4, 5].map(|i| Param::from(b[i]))),
        lipschitz: lipschitz.into(),
    }))
}

/// The twelve edges of the box of half-extents `half` as square bars `width` wide.
#[must_use]
pub fn box_frame(half: Vec3, width: impl Into<Param>) -> Node {
    shape(ShapeKind::BoxFrame, [p3(half).to_vec(), vec![width.into()]].concat())
}

/// The half-space dot(p, normal) + offset ≤ 0.
#[must_use]
pub fn plane(normal: Vec3, offset: impl Into<Param>) -> Node {
    shape(ShapeKind::Plane, [p3(normal).to_vec(), vec![offset.into()]].concat())
}

/// The ground: the half-space y ≤ 0.
#[must_use]
pub fn ground() -> Node {
    plane(Vec3::Y, 0.0)
}

fn boxed(n: Node) -> Box<Node> {
    Box::new(n)
}

/// The children of `a` and `b` as one list, each taken apart where `flat`
/// takes its children out (and it names no material).
fn flatten(flat: fn(&mut Kind) -> Option<Vec<Node>>, a: Node, b: Node) -> Vec<Node> {
    let mut children = Vec::new();
    for mut n in [a, b] {
        if n.material.is_none() {
            if let Some(c) = flat(&mut n.kind) {
                children.extend(c);
                continue;
            }
        }
        children.push(n);
    }
    children
}

fn blend(kind: BlendKind, args: Vec<Param>, children: Vec<Node>) -> Node {
    Node::new(Kind::Blend { kind, args, children })
}

impl Node {
    /// Moves the shape by `by`.
    #[must_use]
    pub fn translate(self, by: Vec3) -> Node {
        self.warp(WarpKind::Translate, p3(by).to_vec())
    }

    /// Moves the shape by per-axis parameters (which may depend on time).
    #[must_use]
    pub fn translate_by(self, by: [Param; 3]) -> Node {
        self.warp(WarpKind::Translate, by.into())
    }

    /// Rotates by `angle` radians (or an expression of time) about `axis`.
    #[must_use]
    pub fn rotate(self, axis: Vec3, angle: impl Into<Param>) -> Node {
        self.warp(WarpKind::Rotate, [p3(axis).to_vec(), vec![angle.into()]].concat())
    }

    /// Scales uniformly by `factor`.
    #[must_use]
    pub fn scale(self, factor: impl Into<Param>) -> Node {
        self.warp(WarpKind::Scale, vec![factor.into()])
    }

    /// Rotates by Euler angles (radians) about x, then y, then z.
    #[must_use]
    pub fn rotate_euler(self, angles: Vec3) -> Node {
        self.warp(WarpKind::Euler, p3(angles).to_vec())
    }

    /// Scales by `factor` per axis (a bound unless uniform).
    #[must_use]
    pub fn scale_xyz(self, factor: Vec3) -> Node {
        self.warp(WarpKind::Stretch, p3(factor).to_vec())
    }

    /// Mirror symmetry about dot(p, normal) + offset = 0, keeping the side `normal` points to.
    #[must_use]
    pub fn mirror(self, normal: Vec3, offset: impl Into<Param>) -> Node {
        self.warp(WarpKind::Mirror, [p3(normal).to_vec(), vec![offset.into()]].concat())
    }

    /// Dilates by `radius` (rounds edges and corners, grows the shape).
    #[must_use]
    pub fn round(self, radius: impl Into<Param>) -> Node {
        self.warp(WarpKind::Round, vec![radius.into()])
    }

    /// A shell of half-thickness `thickness` about the surface.
    #[must_use]
    pub fn onion(self, thickness: impl Into<Param>) -> Node {
        self.warp(WarpKind::Onion, vec![thickness.into()])
    }

    /// Inserts `by` (half-lengths) along each axis at the shape's centre.
    #[must_use]
    pub fn elongate(self, by: Vec3) -> Node {
        self.warp(WarpKind::Elongate, p3(by).to_vec())
    }

    /// `count` copies about the y axis, 360°/count apart (polar repetition);
    /// the shape is the copy on the +x side and must keep within 180°/count of +x.
    #[must_use]
    pub fn polar(self, count: u32) -> Node {
        self.warp(WarpKind::Polar, vec![f64::from(count).into()])
    }

    /// The warp `kind` of this node with its fields' numbers `args`, flattened
    /// in the order of its table entry's fields ([`super::warps::WARPS`]).
    ///
    /// # Panics
    /// If `args` holds another number of values than the warp has.
    #[must_use]
    pub fn warp(self, kind: WarpKind, args: Vec<Param>) -> Node {
        let n = super::fields::count(kind.def().fields);
        assert_eq!(args.len(), n, "{} takes {n} numbers", kind.def().name);
        Node::new(Kind::Warp { kind, args, child: boxed(self) })
    }

    /// Applies an object → world matrix (its inverse is applied to the point).
    #[must_use]
    pub fn transform(self, object_to_world: Mat4) -> Node {
        let rows = object_to_world.transpose().to_cols_array().map(Param::from);
        Node::new(Kind::Matrix { ops: vec![MatrixOp::Rows(Box::new(rows))], child: boxed(self) })
    }

    /// Applies matrix steps in order (object → world), e.g. the lecture's S·R·T.
    #[must_use]
    pub fn matrix(self, ops: Vec<MatrixOp>) -> Node {
        Node::new(Kind::Matrix { ops, child: boxed(self) })
    }

    /// The lecture's twist about y: angle (y + offset)·rate.
    #[must_use]
    pub fn twist(self, rate: impl Into<Param>, offset: impl Into<Param>) -> Node {
        self.warp(WarpKind::Twist, vec![rate.into(), offset.into()])
    }

    /// Quilez's bend: the xy plane rotated by the angle rate·x.
    #[must_use]
    pub fn bend(self, rate: impl Into<Param>) -> Node {
        self.warp(WarpKind::Bend, vec![rate.into()])
    }

    /// The lecture's repetition by mod; a zero component leaves that axis alone.
    #[must_use]
    pub fn repeat(self, period: Vec3) -> Node {
        Node::new(Kind::Repeat { period: p3(period), options: RepeatOptions::default(), child: boxed(self) })
    }

    /// Repetition with counted copies or copies that differ by cell (see [`RepeatOptions`]).
    #[must_use]
    pub fn repeat_with(self, period: Vec3, options: RepeatOptions) -> Node {
        Node::new(Kind::Repeat { period: p3(period), options, child: boxed(self) })
    }

    /// Union (min).
    #[must_use]
    pub fn union(self, other: Node) -> Node {
        let flat = |k: &mut Kind| match k {
            Kind::Blend { kind: BlendKind::Union, children, .. } => Some(std::mem::take(children)),
            _ => None,
        };
        Node::new(Kind::union(flatten(flat, self, other)))
    }

    /// Intersection (max).
    #[must_use]
    pub fn intersection(self, other: Node) -> Node {
        let flat = |k: &mut Kind| match k {
            Kind::Blend { kind: BlendKind::Intersection, children, .. } => Some(std::mem::take(children)),
            _ => None,
        };
        blend(BlendKind::Intersection, Vec::new(), flatten(flat, self, other))
    }

    /// self minus other.
    #[must_use]
    pub fn difference(self, other: Node) -> Node {
        blend(BlendKind::Difference, Vec::new(), vec![self, other])
    }

    /// Polynomial smooth union with blend radius `k` (distance units).
    #[must_use]
    pub fn smooth_union(self, other: Node, k: impl Into<Param>) -> Node {
        blend(BlendKind::SmoothUnion, vec![k.into()], vec![self, other])
    }

    /// Polynomial smooth intersection with blend radius `k` (distance units).
    #[must_use]
    pub fn smooth_intersection(self, other: Node, k: impl Into<Param>) -> Node {
        blend(BlendKind::SmoothIntersection, vec![k.into()], vec![self, other])
    }

    /// `self` minus `other` with a seam blended over `k` (distance units).
    #[must_use]
    pub fn smooth_difference(self, other: Node, k: impl Into<Param>) -> Node {
        blend(BlendKind::SmoothDifference, vec![k.into()], vec![self, other])
    }

    /// Exponential smooth union with blend radius `k` (distance units).
    #[must_use]
    pub fn exp_smooth_union(self, other: Node, k: impl Into<Param>) -> Node {
        blend(BlendKind::ExpSmoothUnion, vec![k.into()], vec![self, other])
    }

    /// The lecture's pow blend with exponent `k`.
    #[must_use]
    pub fn pow_blend(self, other: Node, k: impl Into<Param>) -> Node {
        blend(BlendKind::PowBlend, vec![k.into()], vec![self, other])
    }

    /// Gives this subtree the material called `name`.
    #[must_use]
    pub fn material(mut self, name: &str) -> Node {
        self.material = Some(name.to_owned());
        self
    }
}

/// A benchmark scene of `n` primitives, spheres and boxes in turn, on a square
/// grid of spacing 1.5 over the ground (rows of ⌈√n⌉, the last one partial),
/// like the bundled `many`. The camera and light scale with the grid, so every
/// primitive is in view and the density of primitives across the image stays
/// the same from 10 to 10,000.
#[must_use]
pub fn grid_scene(n: usize) -> super::Scene {
    #[allow(clippy::cast_precision_loss, clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let cols = (n as f64).sqrt().ceil().max(1.0) as usize;
    let rows = n.div_ceil(cols).max(1);
    let spacing = 1.5;
    #[allow(clippy::cast_precision_loss)]
    let (w, d) = ((cols - 1) as f64 * spacing, (rows - 1) as f64 * spacing);
    let mut children = vec![ground().material("floor")];
    for i in 0..n {
        let (c, r) = (i % cols, i / cols);
        #[allow(clippy::cast_precision_loss, clippy::cast_possible_truncation)]
        let (x, z) = ((c as f64 * spacing - w / 2.0) as f32, (r as f64 * spacing - d / 2.0) as f32);
        children.push(if (c + r) % 2 == 0 {
            sphere(0.5).translate(Vec3::new(x, 0.5, z)).material("a")
        } else {
            cube(Vec3::splat(0.4)).translate(Vec3::new(x, 0.4, z)).material("b")
        });
    }
    // `many` frames a half-width of 10.5 from (0, 17, 15): the same angles.
    let h = (w.max(d) / 2.0 + 0.5) / 10.5;
    super::Scene::new(Node::new(Kind::union(children)))
        .with_camera([0.0, 17.0 * h, 15.0 * h], [0.0, 0.0, 0.6 * h], 55.0)
        .with_light([6.0 * h, 18.0 * h, 10.0 * h], 16.0)
        .with_material("floor", [0.5, 0.5, 0.5], 0.0)
        .with_material("a", [0.85, 0.35, 0.25], 0.3)
        .with_material("b", [0.25, 0.55, 0.85], 0.3)
        .with_max_dist(100.0 * h.max(1.0))
}
