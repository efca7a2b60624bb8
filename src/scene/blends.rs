//! The blends: nodes that fold their children's distances two at a time
//! (union, intersection, difference and the smooth and pow blends), one entry each
//! in [`BLENDS`]: the name and fields a scene file writes, the GLSL function
//! that folds and its f64 twin, whose material the result takes, the box and
//! the reach.
//!
//! Parsing, writing, lowering, code generation and the f64 evaluator read
//! this table (`Kind::Blend`, `Op::Blend`); the interval oracle
//! (`reference::interval`) keeps its own arm per kind. The union is an entry
//! too, which the scene table, the skipping tests, the clip pieces and the
//! analytic tracer also look for (`Op::is_union`).

use std::f64::consts::LN_2;

use super::aabb::Aabb;
use super::fields::{field, Field, Rule};
use super::sdf::{self, Label};

/// Which blend a node is: an index into [`BLENDS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[allow(missing_docs)] // each variant is documented by its table entry
pub enum BlendKind {
    Intersection,
    Difference,
    SmoothUnion,
    SmoothIntersection,
    SmoothDifference,
    ExpSmoothUnion,
    PowBlend,
    Union,
}

impl BlendKind {
    /// The blend's table entry.
    #[must_use]
    pub fn def(self) -> &'static BlendDef {
        &BLENDS[self as usize]
    }

    /// The blend called `name` in scene files.
    #[must_use]
    pub fn by_name(name: &str) -> Option<Self> {
        BLENDS.iter().find(|d| d.name == name).map(|d| d.kind)
    }
}

/// Whose material the fold of the result so far `a` with a child `b` takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pick {
    /// The child's where it is below (b < a).
    Smaller,
    /// The child's where it is above (b > a).
    Larger,
    /// The child's where its complement is above (−b > a).
    Cut,
}

/// A child's box and reach, what a blend's box and reach are made of.
pub type ChildBox = (Aabb, [f64; 2]);

/// Everything about one blend.
#[derive(Debug)]
pub struct BlendDef {
    /// Which one (its index in [`BLENDS`]).
    pub kind: BlendKind,
    /// Its name in scene files.
    pub name: &'static str,
    /// Its fields (`k`, or none).
    pub fields: &'static [Field],
    /// Whether its value is the exact distance, given exact children.
    pub label: Label,
    /// Every GLSL library function its code calls; the first folds.
    pub glsl: &'static [&'static str],
    /// Whose material the result takes.
    pub picks: Pick,
    /// The fewest children it takes.
    pub min_children: usize,
    /// Whether a union's bound test may skip a far child (with margin `k`):
    /// where the child's box is at least `k` past the result so far, the fold
    /// leaves it alone.
    pub skips_far: bool,
    /// The fold's f64 twin: (result so far, child, k).
    pub twin: fn(f64, f64, f64) -> f64,
    /// The node's box from its children's (`k` its number, 0 without).
    pub bounds: fn(&[ChildBox], f64) -> Aabb,
    /// The node's reach (`LNode::reach`) from its children's.
    pub reach: fn(&[ChildBox], f64) -> [f64; 2],
}

/// The largest (α, β) of the children's reaches, at least (1, 0).
#[must_use]
pub fn widest(reaches: impl Iterator<Item = [f64; 2]>) -> [f64; 2] {
    reaches.fold([1.0, 0.0], |acc, r| [acc[0].max(r[0]), acc[1].max(r[1])])
}

fn widest_of(c: &[ChildBox]) -> [f64; 2] {
    widest(c.iter().map(|(_, r)| *r))
}

/// The union of the children's boxes.
fn union_box(c: &[ChildBox]) -> Aabb {
    c.iter().fold(c[0].0, |acc, (b, _)| acc.union(*b))
}

/// The intersection of the children's boxes.
fn intersection_box(c: &[ChildBox], _: f64) -> Aabb {
    c.iter().fold(c[0].0, |acc, (b, _)| acc.intersection(*b))
}

/// The first child's box: what is cut from it lies inside it.
fn first_box(c: &[ChildBox], _: f64) -> Aabb {
    c[0].0
}

/// Where the value is at most δ, every child's is: within ρ of every box is
/// within ρ of their intersection in each axis, so within √3·ρ of it.
fn every_childs(c: &[ChildBox], _: f64) -> [f64; 2] {
    widest_of(c).map(|x| x * 3.0_f64.sqrt())
}

/// Where the value is at most δ, the first child's is.
fn first_childs(c: &[ChildBox], _: f64) -> [f64; 2] {
    c[0].1
}

/// The boxes already hold the moved surface; a child is at most δ + what the blend lowers.
fn blended(c: &[ChildBox], _: f64) -> [f64; 2] {
    [widest_of(c)[0], 0.0]
}

const K: Field = field("k", 1, "k", Rule::Positive);

/// Every blend, in [`BlendKind`] order.
pub static BLENDS: [BlendDef; 8] = [
    // max of the children.
    BlendDef {
        kind: BlendKind::Intersection,
        name: "intersection",
        fields: &[],
        label: Label::Bound,
        glsl: &["op_intersection"],
        picks: Pick::Larger,
        min_children: 1,
        skips_far: false,
        twin: |a, b, _| if b > a { b } else { a },
        bounds: intersection_box,
        reach: every_childs,
    },
    // The first child minus the others: max(a, −b).
    BlendDef {
        kind: BlendKind::Difference,
        name: "difference",
        fields: &[],
        label: Label::Bound,
        glsl: &["op_difference"],
        picks: Pick::Cut,
        min_children: 2,
        skips_far: false,
        twin: |a, b, _| if -b > a { -b } else { a },
        bounds: first_box,
        reach: first_childs,
    },
    // Polynomial smooth minimum with blend radius k: it lowers the field by at
    // most k/4, so its surface lies within α·k/4 + β of the children's boxes.
    BlendDef {
        kind: BlendKind::SmoothUnion,
        name: "smooth_union",
        fields: &[K],
        label: Label::Bound,
        glsl: &["op_smooth_union"],
        picks: Pick::Smaller,
        min_children: 1,
        skips_far: true,
        twin: sdf::op_smooth_union,
        bounds: |c, k| {
            let [alpha, beta] = widest_of(c);
            union_box(c).expand(beta + alpha * k * 0.25)
        },
        reach: blended,
    },
    // Polynomial smooth maximum: at least the maximum, so inside the intersection.
    BlendDef {
        kind: BlendKind::SmoothIntersection,
        name: "smooth_intersection",
        fields: &[K],
        label: Label::Bound,
        glsl: &["op_smooth_intersection"],
        picks: Pick::Larger,
        min_children: 1,
        skips_far: false,
        twin: sdf::op_smooth_intersection,
        bounds: intersection_box,
        reach: every_childs,
    },
    // The first child minus the others with blended seams.
    BlendDef {
        kind: BlendKind::SmoothDifference,
        name: "smooth_difference",
        fields: &[K],
        label: Label::Bound,
        glsl: &["op_smooth_difference", "op_smooth_intersection"],
        picks: Pick::Cut,
        min_children: 1,
        skips_far: false,
        twin: sdf::op_smooth_difference,
        bounds: first_box,
        reach: first_childs,
    },
    // Exponential smooth minimum: it lowers the field by at most k·ln 2.
    BlendDef {
        kind: BlendKind::ExpSmoothUnion,
        name: "exp_smooth_union",
        fields: &[K],
        label: Label::Bound,
        glsl: &["op_exp_smooth_union"],
        picks: Pick::Smaller,
        min_children: 1,
        skips_far: false,
        twin: sdf::op_exp_smooth_union,
        bounds: |c, k| {
            let [alpha, beta] = widest_of(c);
            union_box(c).expand(beta + alpha * k * LN_2)
        },
        reach: blended,
    },
    // The lecture's pow((a^k·b^k)/(a^k + b^k), 1/k), at least 2^(−1/k) of the
    // smaller child's value.
    BlendDef {
        kind: BlendKind::PowBlend,
        name: "pow_blend",
        fields: &[K],
        label: Label::Bound,
        glsl: &["op_pow_blend"],
        picks: Pick::Smaller,
        min_children: 1,
        skips_far: false,
        twin: sdf::op_pow_blend,
        bounds: |c, _| union_box(c),
        reach: |c, k| {
            let [alpha, beta] = widest_of(c);
            [alpha * 2.0_f64.powf(1.0 / k), beta]
        },
    },
    // min of the children. Exact outside, a bound inside. The scene table
    // holds a union's many children with finite boxes (`codegen`), a bound
    // test may skip a far child, and a union of planes and spheres is what
    // the analytic tracer renders.
    BlendDef {
        kind: BlendKind::Union,
        name: "union",
        fields: &[],
        label: Label::Bound,
        glsl: &["op_union"],
        picks: Pick::Smaller,
        min_children: 1,
        skips_far: true,
        twin: |a, b, _| if b < a { b } else { a },
        bounds: |c, _| union_box(c),
        reach: |c, _| widest_of(c),
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_in_kind_order() {
        for (i, d) in BLENDS.iter().enumerate() {
            assert_eq!(d.kind as usize, i, "{} is out of order", d.name);
            assert_eq!(BlendKind::by_name(d.name), Some(d.kind));
            assert!(d.glsl[0].starts_with("op_"), "{}", d.name);
        }
    }
}
