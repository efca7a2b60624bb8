//! The warps: nodes of one child that evaluate it at a moved point, correct
//! its distance, or both (the transforms, twists and bends among them), one
//! entry each in [`WARPS`]: the name and fields a scene file writes and their
//! rules, exact or bound, the GLSL point map and distance correction with
//! their f64 twins, the numbers taken from the child, the box, reach and
//! Lipschitz divisor, and the affine frame where the map is one.
//!
//! Parsing, writing, lowering, code generation, the clip pieces and the f64
//! evaluator read this table (`Kind::Warp`, `Op::Warp`), so a new warp is one
//! [`WarpKind`] and one entry here, its GLSL functions
//! (`glsl/include/sdf_ops.glsl`) and twins ([`super::sdf`]), and its arm in
//! the interval oracle (`reference::interval`). A translation is also where
//! the camera-relative origin moves a subtree (`lower`'s sites) and what the
//! analytic tracer and the skipping tests see through; matrices (a block of
//! steps) and repetitions by a period keep nodes of their own.

use std::f64::consts::{PI, TAU};

use glam::{DMat3, DVec2, DVec3};

use super::aabb::Aabb;
use super::fields::{field, no_check, timed, Check, Field, Rule};
use super::sdf::{self, Label};

/// Which warp a node is: an index into [`WARPS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[allow(missing_docs)] // each variant is documented by its table entry
pub enum WarpKind {
    Mirror,
    Round,
    Onion,
    Elongate,
    Polar,
    Twist,
    Bend,
    Scale,
    Stretch,
    Translate,
    Rotate,
    Euler,
}

impl WarpKind {
    /// The warp's table entry.
    #[must_use]
    pub fn def(self) -> &'static WarpDef {
        &WARPS[self as usize]
    }

    /// The warp called `name` in scene files (the first, where two share
    /// the name: see [`WarpKind::by_fields`]).
    #[must_use]
    pub fn by_name(name: &str) -> Option<Self> {
        WARPS.iter().find(|d| d.name == name).map(|d| d.kind)
    }

    /// The warp called `name` whose fields take what is written: each field
    /// named by `written` (a name and whether its value is a vector) is one
    /// of the entry's, a vector where the entry's takes several numbers
    /// (`scale factor=2` and `scale factor=(1, 2, 1)` are two warps). Where
    /// none fits, the first whose fields have those names, else the first of
    /// that name, so that its own checks name the problem.
    #[must_use]
    pub fn by_fields(name: &str, written: &[(&str, bool)]) -> Option<Self> {
        let fits = |d: &&WarpDef, shape: bool| {
            written.iter().all(|(w, vector)| {
                d.fields.iter().any(|f| f.name == *w && (!shape || (f.len > 1) == *vector))
            })
        };
        let named = || WARPS.iter().filter(|d| d.name == name);
        let def =
            named().find(|d| fits(d, true)).or_else(|| named().find(|d| fits(d, false))).or(named().next());
        def.map(|d| d.kind)
    }
}

/// Everything about one warp.
#[derive(Debug)]
pub struct WarpDef {
    /// Which one (its index in [`WARPS`]).
    pub kind: WarpKind,
    /// Its name in scene files.
    pub name: &'static str,
    /// Its fields, in the order they are written and flattened.
    pub fields: &'static [Field],
    /// Whether it keeps an exact child exact.
    pub label: Label,
    /// Every GLSL library function its code calls; the first carries the label.
    pub glsl: &'static [&'static str],
    /// The point map, `vec3 f(vec3 p, args…[, extras…])`: where the child is
    /// evaluated (None: at the node's point).
    pub point: Option<&'static str>,
    /// Whether `point` takes the extras too.
    pub point_extras: bool,
    /// The distance correction, `float g(float d, [vec3 q,] args…, extras…)`
    /// (None: the child's distance).
    pub after: Option<&'static str>,
    /// Which point `after` takes as q, if any.
    pub after_point: AfterPoint,
    /// Whether it distorts space by a factor bounded over the child's extent
    /// (its value divided by an estimate, not bounded by construction: no
    /// graze test below it), which a bound test in front of it pays for.
    pub distorts: bool,
    /// Checks between fields, on the flattened values at time 0.
    pub check: Check,
    /// The GLSL arguments from the flattened values, one each.
    pub args: fn(&[f64]) -> Vec<f64>,
    /// Where `args` derives the GLSL arguments from all the fields together
    /// (a rotation's matrix from its axis and angle): what messages call
    /// them. They are passed as one vector or matrix, each changes with time
    /// where any field does, and a message about one points at the last
    /// field. None: one argument per number, grouped by field.
    pub derived: Option<&'static str>,
    /// Numbers the code takes from the child's box, after the arguments;
    /// Err(message) where the child does not suit the warp.
    pub extras: fn(&[f64], Aabb) -> Result<Vec<f64>, String>,
    /// What messages call each extra.
    pub extra_names: &'static [&'static str],
    /// The node's box from its arguments, extras, and the child's box and reach.
    pub bounds: fn(&[f64], &[f64], Aabb, [f64; 2]) -> Aabb,
    /// The node's reach (`LNode::reach`) from its arguments, extras and the child's reach.
    pub reach: Reach,
    /// Where the point map is affine, the frame it moves to: local' =
    /// m·local + t, the field times f, from the arguments; clip pieces are
    /// collected through it (`view::clip`).
    pub frame: Option<fn(&[f64]) -> Frame>,
    /// The node's Lipschitz divisor (`LNode::lipschitz`) from the extras.
    pub lipschitz: fn(&[f64]) -> f64,
    /// The f64 twin of `point` on (p, args, extras) (the identity where there is none).
    pub point_twin: fn(DVec3, &[f64], &[f64]) -> DVec3,
    /// The f64 twin of `after` on (d, q, args, extras) (d where there is none).
    pub after_twin: fn(f64, DVec3, &[f64], &[f64]) -> f64,
}

/// A node's reach from its arguments, extras and the child's reach.
pub type Reach = fn(&[f64], &[f64], [f64; 2]) -> [f64; 2];

/// An affine change of frame: local' = m·local + t, the field times f.
pub type Frame = (DMat3, DVec3, f64);

/// The point a warp's distance correction takes besides the child's distance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AfterPoint {
    /// None.
    No,
    /// The child's point, where the point map took it.
    Child,
    /// The node's own point.
    Node,
}

fn same(v: &[f64]) -> Vec<f64> {
    v.to_vec()
}

fn none(_: &[f64], _: Aabb) -> Result<Vec<f64>, String> {
    Ok(Vec::new())
}

fn child_reach(_: &[f64], _: &[f64], r: [f64; 2]) -> [f64; 2] {
    r
}

fn one(_: &[f64]) -> f64 {
    1.0
}

fn at_point(p: DVec3, _: &[f64], _: &[f64]) -> DVec3 {
    p
}

fn as_is(d: f64, _: DVec3, _: &[f64], _: &[f64]) -> f64 {
    d
}

fn v3(v: &[f64]) -> DVec3 {
    DVec3::new(v[0], v[1], v[2])
}

/// Where the child's value is r (rounded) or within r of 0 (a shell), the
/// child's is at most r: within α·r + β of its box.
fn dilated(a: &[f64], _: &[f64], child: Aabb, [alpha, beta]: [f64; 2]) -> Aabb {
    child.expand(alpha * a[0] + beta)
}

/// What an entry leaves unsaid: no point map and no correction, no checks
/// between fields, the field values as the GLSL arguments, nothing from the
/// child's box, the child's box, reach and divisor 1, no affine frame.
const PLAIN: WarpDef = WarpDef {
    kind: WarpKind::Mirror,
    name: "",
    fields: &[],
    label: Label::Bound,
    glsl: &[],
    point: None,
    point_extras: false,
    after: None,
    after_point: AfterPoint::No,
    distorts: false,
    check: no_check,
    args: same,
    derived: None,
    extras: none,
    extra_names: &[],
    bounds: |_, _, child, _| child,
    reach: child_reach,
    lipschitz: one,
    frame: None,
    point_twin: at_point,
    after_twin: as_is,
};

/// Every warp, in [`WarpKind`] order.
pub static WARPS: [WarpDef; 12] = [
    // Mirror symmetry about dot(p, n) + offset = 0: the child's part on the
    // side n points to, and its reflection on the other. Exact where the
    // child lies on the kept side.
    WarpDef {
        kind: WarpKind::Mirror,
        name: "mirror",
        fields: &[
            field("normal", 3, "normal", Rule::Any),
            Field {
                name: "offset",
                len: 1,
                what: "offset",
                rule: Rule::Any,
                default: Some(&[0.0]),
                timed: false,
            },
        ],
        label: Label::Bound,
        glsl: &["p_mirror"],
        point: Some("p_mirror"),
        check: |v| {
            if v[..3].iter().all(|x| *x == 0.0) {
                return Err((0, "the mirror's normal must not be zero".to_owned()));
            }
            Ok(())
        },
        args: |v| {
            let n = v3(v).try_normalize().unwrap_or(DVec3::X);
            vec![n.x, n.y, n.z, v[3]]
        },
        bounds: |a, _, child, _| {
            // The child's box and its reflection p ↦ (I − 2nnᵀ)p − 2hn.
            let (n, h) = (v3(a), a[3]);
            let reflect = DMat3::IDENTITY - 2.0 * DMat3::from_cols(n * n.x, n * n.y, n * n.z);
            child.union(child.transformed(reflect, -2.0 * h * n))
        },
        point_twin: |p, a, _| sdf::p_mirror(p, v3(a), a[3]),
        ..PLAIN
    },
    // Dilates the child by `radius`: its distance minus the radius.
    WarpDef {
        kind: WarpKind::Round,
        name: "round",
        fields: &[field("radius", 1, "radius", Rule::Positive)],
        label: Label::Bound,
        glsl: &["op_round"],
        after: Some("op_round"),
        bounds: dilated,
        reach: |_, _, [alpha, _]| [alpha, 0.0],
        after_twin: |d, _, a, _| sdf::op_round(d, a[0]),
        ..PLAIN
    },
    // A shell `thickness` either side of the child's surface: |d| − thickness.
    WarpDef {
        kind: WarpKind::Onion,
        name: "onion",
        fields: &[field("thickness", 1, "thickness", Rule::Positive)],
        label: Label::Bound,
        glsl: &["op_onion"],
        after: Some("op_onion"),
        bounds: dilated,
        reach: |_, _, [alpha, _]| [alpha, 0.0],
        after_twin: |d, _, a, _| sdf::op_onion(d, a[0]),
        ..PLAIN
    },
    // Stretches the child by inserting `by` along each axis at its centre.
    WarpDef {
        kind: WarpKind::Elongate,
        name: "elongate",
        fields: &[field("by", 3, "elongation", Rule::NonNegative)],
        label: Label::Bound,
        glsl: &["p_elongate"],
        point: Some("p_elongate"),
        bounds: |a, _, child, _| {
            let e = v3(a);
            Aabb { min: child.min - e, max: child.max + e }
        },
        point_twin: |p, a, _| sdf::p_elongate(p, v3(a)),
        ..PLAIN
    },
    // `count` copies of the child about the y axis, 360°/count apart; the
    // child as written is the copy in the sector within 180°/count of +x,
    // and must keep inside it. Exact where the own sector's copy is nearest.
    WarpDef {
        kind: WarpKind::Polar,
        name: "polar",
        fields: &[field("count", 1, "count", Rule::Count)],
        label: Label::Bound,
        glsl: &["p_polar", "op_polar_bound"],
        point: Some("p_polar"),
        after: Some("op_polar_bound"),
        after_point: AfterPoint::Child,
        extras: polar_extras,
        extra_names: &["polar's gap to its walls", "polar's radius", "polar's lowest y", "polar's highest y"],
        bounds: |_, e, child, _| {
            // Every copy lies within the copies' cylinder about y.
            let r = e[1];
            Aabb { min: DVec3::new(-r, child.min.y, -r), max: DVec3::new(r, child.max.y, r) }
        },
        point_twin: |p, a, _| sdf::p_polar(p, a[0]),
        after_twin: |d, q, a, e| sdf::op_polar_bound(d, q, a[0], e[0], e[1], e[2], e[3]),
        ..PLAIN
    },
    // The lecture's twist about y by the angle (y + offset)·rate, divided by
    // its Lipschitz factor within a cylinder about y that holds the child
    // (twist_guard_radius; outside it the point moves onto the cylinder first
    // and op_outside adds the distance moved).
    WarpDef {
        kind: WarpKind::Twist,
        name: "twist",
        fields: &[
            timed("rate", 1, "twist rate", Rule::Any),
            Field {
                name: "offset",
                len: 1,
                what: "twist offset",
                rule: Rule::Any,
                default: Some(&[0.0]),
                timed: true,
            },
        ],
        label: Label::Bound,
        glsl: &["p_twist_within", "op_twist_outside", "p_twist", "onto_circle", "op_outside"],
        point: Some("p_twist_within"),
        point_extras: true,
        after: Some("op_twist_outside"),
        after_point: AfterPoint::Node,
        distorts: true,
        extras: |a, child| {
            let r = child.radius_about_y();
            if !r.is_finite() {
                return Err("twist needs a shape bounded around the y axis (its Lipschitz factor grows with the radius)"
                    .to_owned());
            }
            let guard = twist_guard_radius(a[0], r);
            Ok(vec![twist_lipschitz(a[0], guard), guard])
        },
        extra_names: &["twist Lipschitz factor", "twist radius"],
        bounds: |_, _, child, _| {
            let r = child.radius_about_y();
            Aabb { min: DVec3::new(-r, child.min.y, -r), max: DVec3::new(r, child.max.y, r) }
        },
        reach: distorted_reach,
        lipschitz: |e| e[0],
        point_twin: |p, a, e| {
            let (xz, _) = sdf::onto_circle(DVec2::new(p.x, p.z), e[1]);
            sdf::p_twist(DVec3::new(xz.x, p.y, xz.y), a[0], a[1])
        },
        after_twin: |d, p, _, e| sdf::op_outside(d / e[0], sdf::onto_circle(DVec2::new(p.x, p.z), e[1]).1),
        ..PLAIN
    },
    // Quilez's bend: the xy plane rotated by the angle rate·x, divided by its
    // Lipschitz factor within the child's radius about z (outside it, as the
    // twist's guard).
    WarpDef {
        kind: WarpKind::Bend,
        name: "bend",
        fields: &[timed("rate", 1, "bend rate", Rule::Any)],
        label: Label::Bound,
        glsl: &["p_bend_within", "op_bend_outside", "p_bend", "onto_circle", "op_outside"],
        point: Some("p_bend_within"),
        point_extras: true,
        after: Some("op_bend_outside"),
        after_point: AfterPoint::Node,
        distorts: true,
        extras: |a, child| {
            let r = bend_radius(child);
            if !r.is_finite() {
                return Err("bend needs a shape bounded in x and y (its Lipschitz factor grows with the distance from the z axis)".to_owned());
            }
            Ok(vec![bend_lipschitz(a[0], r), r])
        },
        extra_names: &["bend Lipschitz factor", "bend radius"],
        bounds: |_, _, child, _| {
            // The bend rotates each point about z, so it stays within r of the axis.
            let r = bend_radius(child);
            Aabb { min: DVec3::new(-r, -r, child.min.z), max: DVec3::new(r, r, child.max.z) }
        },
        reach: distorted_reach,
        lipschitz: |e| e[0],
        point_twin: |p, a, e| {
            let (xy, _) = sdf::onto_circle(p.truncate(), e[1]);
            sdf::p_bend(xy.extend(p.z), a[0])
        },
        after_twin: |d, p, _, e| sdf::op_outside(d / e[0], sdf::onto_circle(p.truncate(), e[1]).1),
        ..PLAIN
    },
    // Uniform scale by `factor`: the child at p / factor, its distance times
    // the factor. Exact.
    WarpDef {
        kind: WarpKind::Scale,
        name: "scale",
        fields: &[timed("factor", 1, "the scale factor", Rule::Positive)],
        label: Label::Exact,
        glsl: &["p_scale", "op_scale"],
        point: Some("p_scale"),
        after: Some("op_scale"),
        bounds: |a, _, child, _| child.transformed(DMat3::from_diagonal(DVec3::splat(a[0])), DVec3::ZERO),
        // Its box already holds the child's box grown by α·r + β, scaled.
        reach: |a, _, [alpha, beta]| [alpha, beta * a[0]],
        frame: Some(|a| (DMat3::from_diagonal(DVec3::splat(1.0 / a[0])), DVec3::ZERO, a[0])),
        point_twin: |p, a, _| sdf::p_scale(p, a[0]),
        after_twin: |d, _, a, _| sdf::op_scale(d, a[0]),
        ..PLAIN
    },
    // Scale by `factor` per axis: the child at p / factor, its distance times
    // the smallest factor. A bound (exact when uniform), at least min/max of
    // the factors times the distance.
    WarpDef {
        kind: WarpKind::Stretch,
        name: "scale",
        fields: &[timed("factor", 3, "scale factor", Rule::Positive)],
        label: Label::Bound,
        glsl: &["op_stretch", "p_stretch"],
        point: Some("p_stretch"),
        after: Some("op_stretch"),
        bounds: |a, _, child, _| child.transformed(DMat3::from_diagonal(v3(a)), DVec3::ZERO),
        // The child is at most δ/min(s) at p/s, within α·δ/min(s) + β of its
        // box there; scaling back stretches that by at most max(s).
        reach: |a, _, [alpha, beta]| {
            let s = v3(a);
            [alpha * (s.max_element() / s.min_element()), beta * s.max_element()]
        },
        frame: Some(|a| (DMat3::from_diagonal(1.0 / v3(a)), DVec3::ZERO, v3(a).min_element())),
        point_twin: |p, a, _| sdf::p_stretch(p, v3(a)),
        after_twin: |d, _, a, _| sdf::op_stretch(d, v3(a)),
        ..PLAIN
    },
    // Moves the child by `by`. Exact.
    WarpDef {
        kind: WarpKind::Translate,
        name: "translate",
        fields: &[timed("by", 3, "offset", Rule::Any)],
        label: Label::Exact,
        glsl: &["p_translate"],
        point: Some("p_translate"),
        bounds: |a, _, child, _| child.transformed(DMat3::IDENTITY, v3(a)),
        frame: Some(|a| (DMat3::IDENTITY, -v3(a), 1.0)),
        point_twin: |p, a, _| sdf::p_translate(p, v3(a)),
        ..PLAIN
    },
    // Rotates the child by `angle` radians about `axis`. Exact.
    WarpDef {
        kind: WarpKind::Rotate,
        name: "rotate",
        fields: &[field("axis", 3, "rotation axis", Rule::Any), timed("angle", 1, "angle", Rule::Any)],
        label: Label::Exact,
        glsl: &["p_rotate"],
        point: Some("p_rotate"),
        check: |v| {
            if v[..3].iter().all(|x| *x == 0.0) {
                return Err((0, "the rotation axis must not be zero".to_owned()));
            }
            Ok(())
        },
        args: |v| world_to_object(DMat3::from_axis_angle(v3(v).normalize(), v[3])),
        derived: Some("rotation"),
        bounds: rotated,
        frame: Some(|a| (mat3(a), DVec3::ZERO, 1.0)),
        point_twin: |p, a, _| sdf::p_rotate(p, mat3(a)),
        ..PLAIN
    },
    // Rotates the child by Euler angles in radians: about x, then y, then z
    // (object → world, R = Rz·Ry·Rx). Exact.
    WarpDef {
        kind: WarpKind::Euler,
        name: "rotate",
        fields: &[timed("euler", 3, "Euler angles", Rule::Any)],
        label: Label::Exact,
        glsl: &["p_rotate"],
        point: Some("p_rotate"),
        args: |v| {
            world_to_object(
                DMat3::from_rotation_z(v[2]) * DMat3::from_rotation_y(v[1]) * DMat3::from_rotation_x(v[0]),
            )
        },
        derived: Some("rotation"),
        bounds: rotated,
        frame: Some(|a| (mat3(a), DVec3::ZERO, 1.0)),
        point_twin: |p, a, _| sdf::p_rotate(p, mat3(a)),
        ..PLAIN
    },
];

/// A rotation's GLSL arguments: the world → object matrix (the transpose of
/// object → world `r`), column-major.
fn world_to_object(r: DMat3) -> Vec<f64> {
    r.transpose().to_cols_array().to_vec()
}

/// The 3×3 matrix of nine column-major numbers.
fn mat3(a: &[f64]) -> DMat3 {
    DMat3::from_cols_slice(a)
}

/// A rotation's box: the child's, turned object → world.
fn rotated(a: &[f64], _: &[f64], child: Aabb, _: [f64; 2]) -> Aabb {
    child.transformed(mat3(a).transpose(), DVec3::ZERO)
}

/// A twist's or bend's reach: divided by L; the map keeps heights and
/// distances from the axis, which is what the node's box is made of. Outside
/// the guard cylinder the value is hypot(e, d) (op_outside), e the distance
/// moved onto it, and α·d + e is at most hypot(α, 1)·hypot(e, d).
fn distorted_reach(_: &[f64], e: &[f64], [alpha, beta]: [f64; 2]) -> [f64; 2] {
    [(e[0] * alpha).hypot(1.0), beta]
}

/// How far the child's box reaches from the z axis (a bend's radius).
fn bend_radius(child: Aabb) -> f64 {
    child.min.x.abs().max(child.max.x.abs()).hypot(child.min.y.abs().max(child.max.y.abs()))
}

/// A polar repetition's numbers from its child's box: how far the box keeps
/// from the walls of its sector (the planes through the y axis at ±180°/n
/// from +x; the walls are half-planes, so this is at most the distance to
/// them), the radius about y and the y range that hold every copy.
fn polar_extras(a: &[f64], child: Aabb) -> Result<Vec<f64>, String> {
    let half = PI / a[0];
    let (s, c) = half.sin_cos();
    // The outward normals (x, z) of the walls at +half and −half.
    let walls = [(-s, c), (-s, -c)];
    let corners =
        [child.min.x, child.max.x].into_iter().flat_map(|x| [child.min.z, child.max.z].map(move |z| (x, z)));
    let reach = corners.fold(f64::NEG_INFINITY, |acc, (x, z)| {
        walls.iter().fold(acc, |acc, (nx, nz)| acc.max(nx * x + nz * z))
    });
    let gap = -reach;
    if gap.is_nan() || gap < 0.0 || !child.min.y.is_finite() || !child.max.y.is_finite() {
        return Err(format!(
            "polar needs a bounded shape inside its sector of {}° about +x (the copies would overlap): \
             move it out along x",
            TAU.to_degrees() / a[0]
        ));
    }
    Ok(vec![gap, child.radius_about_y(), child.min.y, child.max.y])
}

/// The Lipschitz factor of the twist (x, z) rotated by k·(y + offset) within
/// radius r of the y axis: its Jacobian is a rotation times I + e_y·uᵀ, a shear
/// by u ⊥ e_y with |u| = |k|·ρ, whose largest singular value is
/// (u + √(u² + 4)) / 2 (not √(1 + u²): a gradient with parts both along u and
/// along y, as above the top edge of a radial fin, is stretched by more).
#[must_use]
pub fn twist_lipschitz(k: f64, r: f64) -> f64 {
    let u = k.abs() * r;
    0.5 * (u + (u * u + 4.0).sqrt())
}

/// The radius R ≥ r of the cylinder within which a twist of rate k divides its
/// child by the factor at R (outside it, `sdf::onto_circle` guards): as far as
/// 2r while that factor stays within 1/64 of the one at r. A slow twist (at
/// rate 0, the identity) is then its child's exact field out to 2r, past the
/// corners of its clip box, instead of the guard's weaker bound there.
#[must_use]
pub fn twist_guard_radius(k: f64, r: f64) -> f64 {
    let l = twist_lipschitz(k, r) * (1.0 + 1.0 / 64.0);
    // λ = (u + √(u² + 4))/2 solves λ² − u·λ − 1 = 0: u = λ − 1/λ.
    let u = l - 1.0 / l;
    // At rate 0, u / 0 = ∞: 2r.
    (u / k.abs()).clamp(r, 2.0 * r)
}

/// The Lipschitz factor of the bend q = R(k·x)·(x, y) within radius r of the z
/// axis: its Jacobian is R(k·x)·M with M's columns (1 − k·y, k·x) and (0, 1),
/// so it is the largest singular value of M, √((F + √(F² − 4a²)) / 2) with
/// F = a² + b² + 1, which grows with a = |1 − k·y| and b = |k·x|: at most
/// a = 1 + |k|·r, b = |k|·r.
#[must_use]
pub fn bend_lipschitz(k: f64, r: f64) -> f64 {
    let (a, b) = (1.0 + k.abs() * r, k.abs() * r);
    let f = a * a + b * b + 1.0;
    ((f + (f * f - 4.0 * a * a).max(0.0).sqrt()) / 2.0).sqrt()
}

/// The GLSL arguments grouped as the functions take them: a field of one
/// number as a float, of n as a vecn; derived arguments ([`WarpDef::derived`])
/// as one float, vector or matrix (9: mat3, 16: mat4).
#[must_use]
pub fn grouped(def: &WarpDef, args: &[String]) -> String {
    let group = |part: &[String]| {
        let joined = part.join(", ");
        match part.len() {
            1 => joined,
            9 => format!("mat3({joined})"),
            16 => format!("mat4({joined})"),
            n => format!("vec{n}({joined})"),
        }
    };
    if def.derived.is_some() {
        return group(args);
    }
    let mut out = Vec::with_capacity(def.fields.len());
    let mut at = 0;
    for f in def.fields {
        out.push(group(&args[at..at + f.len]));
        at += f.len;
    }
    out.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_in_kind_order_and_lists_what_it_calls() {
        for (i, d) in WARPS.iter().enumerate() {
            assert_eq!(d.kind as usize, i, "{} is out of order", d.name);
            let written: Vec<(&str, bool)> = d.fields.iter().map(|f| (f.name, f.len > 1)).collect();
            assert_eq!(WarpKind::by_fields(d.name, &written), Some(d.kind));
            for f in d.point.iter().chain(&d.after) {
                assert!(d.glsl.contains(f), "{}: {f} is not in its functions", d.name);
            }
            assert!(d.point.is_some() || d.after.is_some(), "{} does nothing", d.name);
            assert!(d.after_point == AfterPoint::No || d.after.is_some());
            assert_eq!(
                d.extra_names.len(),
                (d.extras)(&[6.0; 4], unit_box()).expect("fits").len(),
                "{}",
                d.name
            );
        }
    }

    fn unit_box() -> Aabb {
        Aabb { min: DVec3::new(1.0, -0.5, -0.5), max: DVec3::new(2.0, 0.5, 0.5) }
    }

    #[test]
    fn a_polar_child_must_keep_inside_its_sector() {
        let sphere_at =
            |x: f64, r: f64| Aabb { min: DVec3::new(x - r, -r, -r), max: DVec3::new(x + r, r, r) };
        // Six sectors of 60°: the box of a ball of radius 0.5 at x = 2 is
        // nearest the walls at its corners (1.5, ±0.5).
        let e = polar_extras(&[6.0], sphere_at(2.0, 0.5)).expect("fits");
        let (s, c) = (PI / 6.0).sin_cos();
        assert!((e[0] - (1.5 * s - 0.5 * c)).abs() < 1e-12, "{e:?}");
        assert!((e[1] - 2.5_f64.hypot(0.5)).abs() < 1e-12);
        assert_eq!((e[2], e[3]), (-0.5, 0.5));
        let err = polar_extras(&[6.0], sphere_at(0.5, 0.5)).expect_err("reaches the axis");
        assert!(err.contains("sector of 60°"), "{err}");
        assert!(polar_extras(&[2.0], sphere_at(0.0, 0.5)).is_err());
        assert!(polar_extras(&[6.0], Aabb::INFINITE).is_err());
    }

    #[test]
    fn arguments_group_by_field() {
        let args: Vec<String> = ["1", "0", "0", "0.5"].map(str::to_owned).to_vec();
        assert_eq!(grouped(WarpKind::Mirror.def(), &args), "vec3(1, 0, 0), 0.5");
    }
}
