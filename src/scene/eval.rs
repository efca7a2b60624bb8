//! The CPU evaluator: distance and material of a lowered scene at a point, in f64,
//! computed the way the generated GLSL computes them.

use glam::DVec3;

use super::blends::{BlendKind, Pick};
pub(crate) use super::kinds::matrix::mat4;
use super::kinds::{glsl, height_field, matrix, repeat};
use super::lower::{LNode, Op, Slot};
use super::warps::AfterPoint;

pub(crate) fn v3(s: &[Slot]) -> DVec3 {
    DVec3::new(s[0].value, s[1].value, s[2].value)
}

/// Signed distance (1-Lipschitz) of `node` at `p`, and the material index at the
/// nearest surface by the same rules as the generated `material_id()`.
#[must_use]
pub fn eval(node: &LNode, p: DVec3) -> (f64, u32) {
    let c = &node.children;
    let leaf = |d: f64| (d, node.material);
    match &node.op {
        Op::Shape(kind, args) => {
            let mut buf = [0.0; STACK];
            leaf((kind.def().distance)(p, &values(args, &mut buf)))
        }
        Op::HeightField(h) => leaf(height_field::distance(h, p)),
        Op::Glsl(_) => leaf(glsl::distance(p)),
        Op::Blend(kind, k) => {
            let k = k.first().map_or(0.0, |s| s.value);
            fold(c, p, |a, b| combine(*kind, k, a, b))
        }
        Op::Matrix(m, div) => matrix::eval(m, div, p, |q| eval(&c[0], q)),
        Op::Warp(kind, args, extras) => {
            let def = kind.def();
            let (mut abuf, mut ebuf) = ([0.0; STACK], [0.0; STACK]);
            let (a, e) = (values(args, &mut abuf), values(extras, &mut ebuf));
            let q = if def.point.is_some() { (def.point_twin)(p, &a, &e) } else { p };
            let (d, id) = eval(&c[0], q);
            if def.after.is_none() {
                return (d, id);
            }
            let at = if def.after_point == AfterPoint::Node { p } else { q };
            ((def.after_twin)(d, at, &a, &e), id)
        }
        Op::Repeat(r) => repeat::eval(r, p, |q| eval(&c[0], q)),
    }
}

/// One step of a blend's fold over (distance, material) pairs: the result so
/// far `a` and the next child `b`, the material of whichever decides.
pub(crate) fn combine(kind: BlendKind, k: f64, a: (f64, u32), b: (f64, u32)) -> (f64, u32) {
    let def = kind.def();
    let takes_b = match def.picks {
        Pick::Smaller => b.0 < a.0,
        Pick::Larger => b.0 > a.0,
        Pick::Cut => -b.0 > a.0,
    };
    ((def.twin)(a.0, b.0, k), if takes_b { b.1 } else { a.1 })
}

/// Numbers a node's slots hold on the stack (more go to the heap): the
/// evaluator runs per point, millions of times for a reference frame.
const STACK: usize = 16;

fn values<'a>(slots: &[Slot], buf: &'a mut [f64; STACK]) -> std::borrow::Cow<'a, [f64]> {
    if slots.len() > STACK {
        return slots.iter().map(|s| s.value).collect();
    }
    for (b, s) in buf.iter_mut().zip(slots) {
        *b = s.value;
    }
    std::borrow::Cow::Borrowed(&buf[..slots.len()])
}

fn fold(children: &[LNode], p: DVec3, f: impl Fn((f64, u32), (f64, u32)) -> (f64, u32)) -> (f64, u32) {
    let mut acc = eval(&children[0], p);
    for c in &children[1..] {
        acc = f(acc, eval(c, p));
    }
    acc
}

/// Signed distance of `node` at `p`.
#[must_use]
pub fn distance(node: &LNode, p: DVec3) -> f64 {
    eval(node, p).0
}
