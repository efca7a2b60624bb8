//! The warps: nodes of one child that evaluate it at a moved point, correct
//! its distance, or both, one entry each in [`WARPS`]: the name and fields a
//! scene file writes and their rules, exact or bound, the GLSL point map and
//! distance correction with their f64 twins, the numbers taken from the
//! child, and the box and reach.
//!
//! Parsing, writing, lowering, code generation and the f64 evaluator read
//! this table (`Kind::Warp`, `Op::Warp`), so a new warp is one [`WarpKind`]
//! and one entry here, its GLSL functions (`glsl/include/sdf_ops.glsl`) and
//! twins ([`super::sdf`]), and its arm in the interval oracle
//! (`reference::interval`). Translations, rotations, scales, matrices,
//! twists, bends and repetitions by a period keep nodes of their own: the
//! camera-relative origin, the skipping tests and their guards reach into them.

use std::f64::consts::{PI, TAU};

use glam::{DMat3, DVec3};

use super::aabb::Aabb;
use super::fields::{field, no_check, Check, Field, Rule};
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
}

impl WarpKind {
    /// The warp's table entry.
    #[must_use]
    pub fn def(self) -> &'static WarpDef {
        &WARPS[self as usize]
    }

    /// The warp called `name` in scene files.
    #[must_use]
    pub fn by_name(name: &str) -> Option<Self> {
        WARPS.iter().find(|d| d.name == name).map(|d| d.kind)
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
    /// The point map, `vec3 f(vec3 p, args…)`: where the child is evaluated
    /// (None: at the node's point).
    pub point: Option<&'static str>,
    /// The distance correction, `float g(float d, [vec3 q,] args…, extras…)`
    /// with q the child's point where `after_point` (None: the child's distance).
    pub after: Option<&'static str>,
    /// Whether `after` takes the child's point.
    pub after_point: bool,
    /// Checks between fields, on the flattened values at time 0.
    pub check: Check,
    /// The GLSL arguments from the flattened values, one each.
    pub args: fn(&[f64]) -> Vec<f64>,
    /// Numbers the code takes from the child's box, after the arguments;
    /// Err(message) where the child does not suit the warp.
    pub extras: fn(&[f64], Aabb) -> Result<Vec<f64>, String>,
    /// The node's box from its arguments, extras, and the child's box and reach.
    pub bounds: fn(&[f64], &[f64], Aabb, [f64; 2]) -> Aabb,
    /// The node's reach (`LNode::reach`) from the child's.
    pub reach: fn([f64; 2]) -> [f64; 2],
    /// The f64 twin of `point` (the identity where there is none).
    pub point_twin: fn(DVec3, &[f64]) -> DVec3,
    /// The f64 twin of `after` on (d, q, args, extras) (d where there is none).
    pub after_twin: fn(f64, DVec3, &[f64], &[f64]) -> f64,
}

fn same(v: &[f64]) -> Vec<f64> {
    v.to_vec()
}

fn none(_: &[f64], _: Aabb) -> Result<Vec<f64>, String> {
    Ok(Vec::new())
}

fn child_reach(r: [f64; 2]) -> [f64; 2] {
    r
}

fn at_point(p: DVec3, _: &[f64]) -> DVec3 {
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

/// Every warp, in [`WarpKind`] order.
pub static WARPS: [WarpDef; 5] = [
    // Mirror symmetry about dot(p, n) + offset = 0: the child's part on the
    // side n points to, and its reflection on the other. Exact where the
    // child lies on the kept side.
    WarpDef {
        kind: WarpKind::Mirror,
        name: "mirror",
        fields: &[
            field("normal", 3, "normal", Rule::Any),
            Field { name: "offset", len: 1, what: "offset", rule: Rule::Any, default: Some(&[0.0]) },
        ],
        label: Label::Bound,
        glsl: &["p_mirror"],
        point: Some("p_mirror"),
        after: None,
        after_point: false,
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
        extras: none,
        bounds: |a, _, child, _| {
            // The child's box and its reflection p ↦ (I − 2nnᵀ)p − 2hn.
            let (n, h) = (v3(a), a[3]);
            let reflect = DMat3::IDENTITY - 2.0 * DMat3::from_cols(n * n.x, n * n.y, n * n.z);
            child.union(child.transformed(reflect, -2.0 * h * n))
        },
        reach: child_reach,
        point_twin: |p, a| sdf::p_mirror(p, v3(a), a[3]),
        after_twin: as_is,
    },
    // Dilates the child by `radius`: its distance minus the radius.
    WarpDef {
        kind: WarpKind::Round,
        name: "round",
        fields: &[field("radius", 1, "radius", Rule::Positive)],
        label: Label::Bound,
        glsl: &["op_round"],
        point: None,
        after: Some("op_round"),
        after_point: false,
        check: no_check,
        args: same,
        extras: none,
        bounds: dilated,
        reach: |[alpha, _]| [alpha, 0.0],
        point_twin: at_point,
        after_twin: |d, _, a, _| sdf::op_round(d, a[0]),
    },
    // A shell `thickness` either side of the child's surface: |d| − thickness.
    WarpDef {
        kind: WarpKind::Onion,
        name: "onion",
        fields: &[field("thickness", 1, "thickness", Rule::Positive)],
        label: Label::Bound,
        glsl: &["op_onion"],
        point: None,
        after: Some("op_onion"),
        after_point: false,
        check: no_check,
        args: same,
        extras: none,
        bounds: dilated,
        reach: |[alpha, _]| [alpha, 0.0],
        point_twin: at_point,
        after_twin: |d, _, a, _| sdf::op_onion(d, a[0]),
    },
    // Stretches the child by inserting `by` along each axis at its centre.
    WarpDef {
        kind: WarpKind::Elongate,
        name: "elongate",
        fields: &[field("by", 3, "elongation", Rule::NonNegative)],
        label: Label::Bound,
        glsl: &["p_elongate"],
        point: Some("p_elongate"),
        after: None,
        after_point: false,
        check: no_check,
        args: same,
        extras: none,
        bounds: |a, _, child, _| {
            let e = v3(a);
            Aabb { min: child.min - e, max: child.max + e }
        },
        reach: child_reach,
        point_twin: |p, a| sdf::p_elongate(p, v3(a)),
        after_twin: as_is,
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
        after_point: true,
        check: no_check,
        args: same,
        extras: polar_extras,
        bounds: |_, e, child, _| {
            // Every copy lies within the copies' cylinder about y.
            let r = e[1];
            Aabb { min: DVec3::new(-r, child.min.y, -r), max: DVec3::new(r, child.max.y, r) }
        },
        reach: child_reach,
        point_twin: |p, a| sdf::p_polar(p, a[0]),
        after_twin: |d, q, a, e| sdf::op_polar_bound(d, q, a[0], e[0], e[1], e[2], e[3]),
    },
];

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

/// The GLSL arguments grouped as the functions take them: a field of one
/// number as a float, of n as a vecn.
#[must_use]
pub fn grouped(fields_of: &[Field], args: &[String]) -> String {
    let mut out = Vec::with_capacity(fields_of.len());
    let mut at = 0;
    for f in fields_of {
        let part = args[at..at + f.len].join(", ");
        out.push(if f.len == 1 { part } else { format!("vec{}({part})", f.len) });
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
            assert_eq!(WarpKind::by_name(d.name), Some(d.kind));
            for f in d.point.iter().chain(&d.after) {
                assert!(d.glsl.contains(f), "{}: {f} is not in its functions", d.name);
            }
            assert!(d.point.is_some() || d.after.is_some(), "{} does nothing", d.name);
            assert!(!d.after_point || d.after.is_some());
        }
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
        assert_eq!(grouped(WarpKind::Mirror.def().fields, &args), "vec3(1, 0, 0), 0.5");
    }
}
