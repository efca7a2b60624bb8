//! The primitive shapes, one entry each in [`SHAPES`]: the name and fields a
//! scene file writes, how each field is checked, whether the distance is exact
//! or a bound, the box around the shape and how far a value below δ may lie
//! from it, the GLSL function that evaluates it and its f64 twin.
//!
//! Parsing, writing, lowering, code generation and the f64 evaluator all read
//! this table, so a new primitive is one [`ShapeKind`] and one entry here, its
//! GLSL function (`glsl/include/sdf_primitives.glsl`) and f64 twin
//! ([`super::sdf`]), and its arm in the independent interval oracle
//! (`reference::interval`, which the compiler asks for). The plane is also a
//! world-space site the camera-relative origin moves, and a clip piece; the
//! height field (an image) is a node of its own.
//!
//! Values are handled flattened: every field's numbers in field order (a
//! vector field gives its components), as the shape's `args` hold them.

use std::f64::consts::FRAC_PI_2;

use glam::{DVec2, DVec3, DVec4};

use super::aabb::Aabb;
use super::fields::{self, field, no_check, Check, Field};
use super::sdf::{self, Label};

/// Which primitive a shape is: an index into [`SHAPES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[allow(missing_docs)] // each variant is documented by its table entry
pub enum ShapeKind {
    Sphere,
    Box,
    Cylinder,
    Torus,
    Capsule,
    RoundBox,
    Ellipsoid,
    CappedCylinder,
    Octahedron,
    BoxFrame,
    CappedCone,
    RoundCone,
    HexPrism,
    TriPrism,
    CappedTorus,
    Link,
    SolidAngle,
    Plane,
}

impl ShapeKind {
    /// The shape's table entry.
    #[must_use]
    pub fn def(self) -> &'static ShapeDef {
        &SHAPES[self as usize]
    }

    /// The shape called `name` in scene files (or by one of its aliases).
    #[must_use]
    pub fn by_name(name: &str) -> Option<Self> {
        SHAPES.iter().find(|d| d.name == name || d.aliases.contains(&name)).map(|d| d.kind)
    }
}

/// Everything about one primitive.
#[derive(Debug)]
pub struct ShapeDef {
    /// Which one (its index in [`SHAPES`]).
    pub kind: ShapeKind,
    /// Its name in scene files.
    pub name: &'static str,
    /// Other names scene files may use.
    pub aliases: &'static [&'static str],
    /// Its fields, in the order they are written and flattened.
    pub fields: &'static [Field],
    /// Whether its value is the exact distance.
    pub label: Label,
    /// The GLSL library functions it calls; the first is its distance
    /// function, `float f(vec3 p, floatN args)` with the arguments of [`Self::args`].
    pub glsl: &'static [&'static str],
    /// Checks between fields beyond each field's rule, on the flattened values
    /// at time 0: the index of the value to point at and the message.
    pub check: Check,
    /// The box holding the surface, from the flattened values.
    pub bounds: fn(&[f64]) -> Aabb,
    /// (α, β) of `LNode::reach`: where the value is at most δ the point lies
    /// within α·δ + β of the box. (1, 0) for exact distances.
    pub reach: fn(&[f64]) -> [f64; 2],
    /// The f64 twin of the GLSL distance function, on the GLSL arguments.
    pub distance: fn(DVec3, &[f64]) -> f64,
}

impl ShapeDef {
    /// The GLSL function's arguments from the flattened values: each value
    /// as it is, but an angle becomes its sine and cosine. Each argument
    /// comes with the index of the value it was made from.
    #[must_use]
    pub fn args(&self, values: &[f64]) -> Vec<(f64, usize)> {
        let mut out = Vec::with_capacity(values.len() + 1);
        let mut at = 0;
        for f in self.fields {
            if f.rule == Rule::Direction {
                let n = unit(&values[at..at + f.len]);
                out.extend(n.iter().enumerate().map(|(k, x)| (*x, at + k)));
                at += f.len;
                continue;
            }
            for (i, v) in values.iter().enumerate().skip(at).take(f.len) {
                if matches!(f.rule, Rule::Angle { .. }) {
                    out.push((v.sin(), i));
                    out.push((v.cos(), i));
                } else {
                    out.push((*v, i));
                }
            }
            at += f.len;
        }
        out
    }

    /// The field a flattened value belongs to.
    #[must_use]
    pub fn field_of(&self, value: usize) -> &Field {
        fields::field_of(self.fields, value)
    }
}

/// The unit vector along `v` (the zero vector stays zero: its check refuses it).
fn unit(v: &[f64]) -> Vec<f64> {
    let n = DVec3::new(v[0], v[1], v[2]).try_normalize().unwrap_or(DVec3::ZERO);
    vec![n.x, n.y, n.z]
}

fn exact(_: &[f64]) -> [f64; 2] {
    [1.0, 0.0]
}

fn v3(v: &[f64]) -> DVec3 {
    DVec3::new(v[0], v[1], v[2])
}

fn v2(v: &[f64]) -> DVec2 {
    DVec2::new(v[0], v[1])
}

/// `v[at]` at most the smallest of the half-extents `v[0..3]`.
fn within_half(v: &[f64], at: usize, what: &str) -> Result<(), (usize, String)> {
    let smallest = v[..3].iter().copied().fold(f64::INFINITY, f64::min);
    if v[at] > smallest {
        return Err((at, format!("{what} {} is more than the smallest half-extent {smallest}", v[at])));
    }
    Ok(())
}

/// A cone's radii `v[1]` (bottom) and `v[2]` (top) not both 0.
fn some_radius(v: &[f64]) -> Result<(), (usize, String)> {
    if v[1] + v[2] <= 0.0 {
        return Err((2, "the bottom and top radii cannot both be 0".to_owned()));
    }
    Ok(())
}

use super::fields::Rule::{self, Any, NonNegative, Positive};

/// Every primitive, in [`ShapeKind`] order.
pub static SHAPES: [ShapeDef; 18] = [
    // Sphere of `radius` at the origin.
    ShapeDef {
        kind: ShapeKind::Sphere,
        name: "sphere",
        aliases: &[],
        fields: &[field("radius", 1, "radius", Positive)],
        label: Label::Exact,
        glsl: &["sd_sphere"],
        check: no_check,
        bounds: |v| Aabb::centred(DVec3::splat(v[0])),
        reach: exact,
        distance: |p, s| sdf::sd_sphere(p, s[0]),
    },
    // Box with half-extents `half` (the lecture's cube).
    ShapeDef {
        kind: ShapeKind::Box,
        name: "box",
        aliases: &["cube"],
        fields: &[field("half", 3, "half-extent", Positive)],
        label: Label::Exact,
        glsl: &["sd_box"],
        check: no_check,
        bounds: |v| Aabb::centred(v3(v)),
        reach: exact,
        distance: |p, s| sdf::sd_box(p, v3(s)),
    },
    // The lecture's infinite cylinder along y through (center.x, ·, center.z).
    ShapeDef {
        kind: ShapeKind::Cylinder,
        name: "cylinder",
        aliases: &[],
        fields: &[
            Field {
                name: "center",
                len: 2,
                what: "centre",
                rule: Any,
                default: Some(&[0.0, 0.0]),
                timed: false,
            },
            field("radius", 1, "radius", Positive),
        ],
        label: Label::Exact,
        glsl: &["sd_cylinder"],
        check: no_check,
        bounds: |v| {
            let (x, z, r) = (v[0], v[1], v[2]);
            Aabb {
                min: DVec3::new(x - r, f64::NEG_INFINITY, z - r),
                max: DVec3::new(x + r, f64::INFINITY, z + r),
            }
        },
        reach: exact,
        distance: |p, s| sdf::sd_cylinder(p, v3(s)),
    },
    // Torus in the xz plane.
    ShapeDef {
        kind: ShapeKind::Torus,
        name: "torus",
        aliases: &[],
        fields: &[field("major", 1, "major radius", Positive), field("minor", 1, "minor radius", Positive)],
        label: Label::Exact,
        glsl: &["sd_torus"],
        check: no_check,
        bounds: |v| {
            let e = v[0] + v[1];
            Aabb::centred(DVec3::new(e, v[1], e))
        },
        reach: exact,
        distance: |p, s| sdf::sd_torus(p, v2(s)),
    },
    // Capsule along y: within `radius` of the segment of length `height`.
    ShapeDef {
        kind: ShapeKind::Capsule,
        name: "capsule",
        aliases: &[],
        fields: &[field("height", 1, "height", NonNegative), field("radius", 1, "radius", Positive)],
        label: Label::Exact,
        glsl: &["sd_capsule"],
        check: no_check,
        bounds: |v| Aabb::centred(DVec3::new(v[1], 0.5 * v[0] + v[1], v[1])),
        reach: exact,
        distance: |p, s| sdf::sd_capsule(p, v2(s)),
    },
    // Box with half-extents `half` and edges rounded by `radius` (inside them).
    ShapeDef {
        kind: ShapeKind::RoundBox,
        name: "round_box",
        aliases: &[],
        fields: &[
            field("half", 3, "half-extent", Positive),
            field("radius", 1, "rounding radius", NonNegative),
        ],
        label: Label::Exact,
        glsl: &["sd_round_box"],
        check: |v| within_half(v, 3, "rounding radius"),
        bounds: |v| Aabb::centred(v3(v)),
        reach: exact,
        distance: |p, s| sdf::sd_round_box(p, v3(s), s[3]),
    },
    // Ellipsoid with semi-axes `radii`: at least min/max of the radii times the distance.
    ShapeDef {
        kind: ShapeKind::Ellipsoid,
        name: "ellipsoid",
        aliases: &[],
        fields: &[field("radii", 3, "semi-axis", Positive)],
        label: Label::Bound,
        glsl: &["sd_ellipsoid"],
        check: no_check,
        bounds: |v| Aabb::centred(v3(v)),
        reach: |v| [v3(v).max_element() / v3(v).min_element(), 0.0],
        distance: |p, s| sdf::sd_ellipsoid(p, v3(s)),
    },
    // Cylinder along y with flat caps, `height` tall.
    ShapeDef {
        kind: ShapeKind::CappedCylinder,
        name: "capped_cylinder",
        aliases: &[],
        fields: &[field("height", 1, "height", Positive), field("radius", 1, "radius", Positive)],
        label: Label::Exact,
        glsl: &["sd_capped_cylinder"],
        check: no_check,
        bounds: |v| Aabb::centred(DVec3::new(v[1], 0.5 * v[0], v[1])),
        reach: exact,
        distance: |p, s| sdf::sd_capped_cylinder(p, v2(s)),
    },
    // Octahedron |x| + |y| + |z| ≤ size: at least 1/√3 of the distance.
    ShapeDef {
        kind: ShapeKind::Octahedron,
        name: "octahedron",
        aliases: &[],
        fields: &[field("size", 1, "size", Positive)],
        label: Label::Bound,
        glsl: &["sd_octahedron"],
        check: no_check,
        bounds: |v| Aabb::centred(DVec3::splat(v[0])),
        reach: |_| [3.0_f64.sqrt(), 0.0],
        distance: |p, s| sdf::sd_octahedron(p, s[0]),
    },
    // The twelve edges of a box as bars `width` wide inside `half`: exact
    // outside (what the reach counts), a bound inside.
    ShapeDef {
        kind: ShapeKind::BoxFrame,
        name: "box_frame",
        aliases: &[],
        fields: &[field("half", 3, "half-extent", Positive), field("width", 1, "bar width", Positive)],
        label: Label::Bound,
        glsl: &["sd_box_frame"],
        check: |v| within_half(v, 3, "bar width"),
        bounds: |v| Aabb::centred(v3(v)),
        reach: exact,
        distance: |p, s| sdf::sd_box_frame(p, v3(s), s[3]),
    },
    // Cone along y cut at y = ±height/2, radius `bottom` below and `top` above.
    ShapeDef {
        kind: ShapeKind::CappedCone,
        name: "capped_cone",
        aliases: &[],
        fields: &[
            field("height", 1, "height", Positive),
            field("bottom", 1, "bottom radius", NonNegative),
            field("top", 1, "top radius", NonNegative),
        ],
        label: Label::Exact,
        glsl: &["sd_capped_cone"],
        check: some_radius,
        bounds: |v| {
            let r = v[1].max(v[2]);
            Aabb::centred(DVec3::new(r, 0.5 * v[0], r))
        },
        reach: exact,
        distance: |p, s| sdf::sd_capped_cone(p, v3(s)),
    },
    // The hull of two spheres on the y axis `height` apart, radius `bottom`
    // below and `top` above.
    ShapeDef {
        kind: ShapeKind::RoundCone,
        name: "round_cone",
        aliases: &[],
        fields: &[
            field("height", 1, "height", Positive),
            field("bottom", 1, "bottom radius", NonNegative),
            field("top", 1, "top radius", NonNegative),
        ],
        label: Label::Exact,
        glsl: &["sd_round_cone"],
        check: |v| {
            some_radius(v)?;
            let gap = (v[1] - v[2]).abs();
            if gap >= v[0] {
                return Err((
                    0,
                    format!(
                        "height {} must exceed the difference of the radii {gap} (one sphere would hold the other)",
                        v[0]
                    ),
                ));
            }
            Ok(())
        },
        bounds: |v| {
            let r = v[1].max(v[2]);
            Aabb { min: DVec3::new(-r, -0.5 * v[0] - v[1], -r), max: DVec3::new(r, 0.5 * v[0] + v[2], r) }
        },
        reach: exact,
        distance: |p, s| sdf::sd_round_cone(p, v3(s)),
    },
    // Prism along y over a regular hexagon with its sides `radius` from the
    // centre (vertices on the x axis, 2r/√3 out).
    ShapeDef {
        kind: ShapeKind::HexPrism,
        name: "hex_prism",
        aliases: &[],
        fields: &[field("radius", 1, "radius", Positive), field("height", 1, "height", Positive)],
        label: Label::Exact,
        glsl: &["sd_hex_prism", "polygon_edge", "op_extrude"],
        check: no_check,
        bounds: |v| Aabb::centred(DVec3::new(2.0 * v[0] / 3.0_f64.sqrt(), 0.5 * v[1], v[0])),
        reach: exact,
        distance: |p, s| sdf::sd_hex_prism(p, v2(s)),
    },
    // Prism along y over an equilateral triangle with its sides `radius` from
    // the centre (a vertex at z = 2r, the others at x = ±√3·r, z = −r).
    ShapeDef {
        kind: ShapeKind::TriPrism,
        name: "tri_prism",
        aliases: &[],
        fields: &[field("radius", 1, "radius", Positive), field("height", 1, "height", Positive)],
        label: Label::Exact,
        glsl: &["sd_tri_prism", "polygon_edge", "op_extrude"],
        check: no_check,
        bounds: |v| {
            let (x, y) = (3.0_f64.sqrt() * v[0], 0.5 * v[1]);
            Aabb { min: DVec3::new(-x, -y, -v[0]), max: DVec3::new(x, y, 2.0 * v[0]) }
        },
        reach: exact,
        distance: |p, s| sdf::sd_tri_prism(p, v2(s)),
    },
    // A torus in the xz plane kept within `angle` of +z either way, its ends rounded.
    ShapeDef {
        kind: ShapeKind::CappedTorus,
        name: "capped_torus",
        aliases: &[],
        fields: &[
            field("major", 1, "major radius", Positive),
            field("minor", 1, "minor radius", Positive),
            field("angle", 1, "angle", Rule::Angle { inclusive: true }),
        ],
        label: Label::Exact,
        glsl: &["sd_capped_torus"],
        check: no_check,
        bounds: |v| {
            // The arc runs through angles within θ of +z in xz.
            let (ra, rb, theta) = (v[0], v[1], v[2]);
            let x = if theta >= FRAC_PI_2 { ra } else { ra * theta.sin() };
            Aabb {
                min: DVec3::new(-x - rb, -rb, ra * theta.cos() - rb),
                max: DVec3::new(x + rb, rb, ra + rb),
            }
        },
        reach: exact,
        distance: |p, s| sdf::sd_capped_torus(p, DVec4::new(s[0], s[1], s[2], s[3])),
    },
    // A chain link in xz: a torus cut at x = 0, its halves `length` apart
    // along x, joined by straight tubes.
    ShapeDef {
        kind: ShapeKind::Link,
        name: "link",
        aliases: &[],
        fields: &[
            field("length", 1, "length", NonNegative),
            field("major", 1, "major radius", Positive),
            field("minor", 1, "minor radius", Positive),
        ],
        label: Label::Exact,
        glsl: &["sd_link"],
        check: no_check,
        bounds: |v| {
            let e = v[1] + v[2];
            Aabb::centred(DVec3::new(0.5 * v[0] + e, v[2], e))
        },
        reach: exact,
        distance: |p, s| sdf::sd_link(p, v3(s)),
    },
    // The part of the ball of `radius` within `angle` of +y: a cone with a
    // spherical cap, apex at the origin.
    ShapeDef {
        kind: ShapeKind::SolidAngle,
        name: "solid_angle",
        aliases: &[],
        fields: &[
            field("angle", 1, "angle", Rule::Angle { inclusive: false }),
            field("radius", 1, "radius", Positive),
        ],
        label: Label::Exact,
        glsl: &["sd_solid_angle"],
        check: no_check,
        bounds: |v| {
            // Apex at the origin, the cap up to y = r, the rim at y = r·cos θ.
            let (theta, r) = (v[0], v[1]);
            let side = if theta >= FRAC_PI_2 { r } else { r * theta.sin() };
            Aabb { min: DVec3::new(-side, (r * theta.cos()).min(0.0), -side), max: DVec3::new(side, r, side) }
        },
        reach: exact,
        distance: |p, s| sdf::sd_solid_angle(p, v3(s)),
    },
    // The half-space dot(p, n) + offset ≤ 0, n the normal made unit. Its
    // offset is a world-space site the camera-relative origin moves, and a
    // plane among a union's children becomes a clip piece (`view::clip`).
    ShapeDef {
        kind: ShapeKind::Plane,
        name: "plane",
        aliases: &[],
        fields: &[
            field("normal", 3, "normal", Rule::Direction),
            Field { name: "offset", len: 1, what: "offset", rule: Any, default: Some(&[0.0]), timed: false },
        ],
        label: Label::Exact,
        glsl: &["sd_half_space", "sd_plane"],
        check: |v| {
            if v[..3].iter().all(|x| *x == 0.0) {
                return Err((0, "the normal must not be zero".to_owned()));
            }
            Ok(())
        },
        bounds: |v| {
            // dot(p, n) + h ≤ 0 is bounded on one side only where n is an axis.
            let (n, h) = (v3(&unit(v)), v[3]);
            let mut b = Aabb::INFINITE;
            for i in 0..3 {
                if (n[i].abs() - 1.0).abs() < 1e-12 {
                    if n[i] > 0.0 {
                        b.max[i] = -h;
                    } else {
                        b.min[i] = h;
                    }
                }
            }
            b
        },
        reach: exact,
        distance: |p, s| sdf::sd_plane(p, v3(s), s[3]),
    },
];

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use crate::scene::fields::rule_broken;

    #[test]
    fn the_table_is_in_kind_order_and_names_are_unique() {
        let mut names = std::collections::HashSet::new();
        for (i, d) in SHAPES.iter().enumerate() {
            assert_eq!(d.kind as usize, i, "{} is out of order", d.name);
            assert_eq!(ShapeKind::by_name(d.name), Some(d.kind));
            for n in std::iter::once(&d.name).chain(d.aliases) {
                assert!(names.insert(*n), "{n} twice");
            }
            assert!(d.glsl[0].starts_with("sd_"), "{}: the distance function comes first", d.name);
        }
    }

    #[test]
    fn an_angle_becomes_its_sine_and_cosine() {
        let d = ShapeKind::CappedTorus.def();
        let args = d.args(&[1.0, 0.25, 0.5]);
        assert_eq!(args, vec![(1.0, 0), (0.25, 1), (0.5_f64.sin(), 2), (0.5_f64.cos(), 2)]);
        assert_eq!(d.field_of(2).name, "angle");
        assert_eq!(ShapeKind::Box.def().field_of(2).name, "half");
    }

    #[test]
    fn rules_name_the_field_and_the_value() {
        let half = ShapeKind::Box.def().fields[0];
        assert_eq!(rule_broken(&half, -1.0).as_deref(), Some("each half-extent must be > 0, found -1"));
        assert_eq!(rule_broken(&half, 0.5), None);
        let angle = ShapeKind::SolidAngle.def().fields[0];
        assert!(rule_broken(&angle, PI).is_some_and(|m| m.contains("< π")));
        assert_eq!(rule_broken(&ShapeKind::CappedTorus.def().fields[2], PI), None);
    }
}
