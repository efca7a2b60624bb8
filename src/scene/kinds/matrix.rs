//! `matrix`: a general affine transform written as a block of steps. Its
//! inverse is applied to the point, as the lecture does, and the result divided
//! by the inverse's largest singular value where that exceeds 1. Exact for
//! rigid motions, a bound otherwise.

use glam::{DMat3, DMat4, DVec3, DVec4};

use super::{Emit, Fields, Resolve, Resolved, Want};
use crate::scene::error::SceneError;
use crate::scene::param::{expr_text, params_text, uses_time3, values3, Param, Slot, Vec3Param};
use crate::scene::sdf::{self, Label};

/// The kind's name in scene files.
pub const NAME: &str = "matrix";
/// A bound, exact for rigid motions.
pub const LABEL: Label = Label::Bound;
/// The GLSL library functions its code calls.
pub const GLSL: &[&str] = &["p_matrix"];

/// One step of a `matrix` node, applied to the object in the order listed
/// (object → world), as the lecture's row-vector product `S * R * T` reads.
#[derive(Clone, Debug, PartialEq)]
pub enum MatrixOp {
    /// Scale by (x, y, z).
    Scale(Vec3Param),
    /// Rotate by `angle` radians about `axis` (right-handed).
    Rotate {
        /// The axis (normalised on use).
        axis: Vec3Param,
        /// The angle in radians.
        angle: Param,
    },
    /// Translate by (x, y, z).
    Translate(Vec3Param),
    /// A general object → world matrix, 16 numbers row by row (column vectors).
    Rows(Box<[Param; 16]>),
}

/// The steps in the node's block, then its one shape.
///
/// # Errors
/// A field besides `material`, no block, a step after the shape or a second
/// shape, a step's problem (a zero scale, a zero axis), or no shape.
pub fn parse<F: Fields>(f: &F) -> Result<(Vec<MatrixOp>, F::Node), SceneError> {
    f.check(&["material"], &[])?;
    let Some(block) = f.block() else {
        return Err(
            f.err(f.span(), "matrix needs a block of steps (scale, rotate, translate, rows) and one shape")
        );
    };
    let mut ops = Vec::new();
    let mut child = None;
    for (i, has_block) in &block {
        let is_op = !has_block && matches!(i.name(), "scale" | "rotate" | "translate" | "rows");
        if !is_op {
            if child.is_some() {
                return Err(i.err(i.span(), "matrix takes exactly one shape"));
            }
            child = Some(i.node()?);
            continue;
        }
        if child.is_some() {
            return Err(i.err(i.span(), "matrix steps come before its shape"));
        }
        ops.push(match i.name() {
            "scale" => {
                i.check(&["by"], &["by"])?;
                let by = i.req_vec3("by", Want::Vector(3))?;
                for p in &by {
                    if p.at(0.0) == 0.0 {
                        return Err(i.err(p.span, "a matrix scale must not be zero"));
                    }
                }
                MatrixOp::Scale(by)
            }
            "rotate" => {
                i.check(&["axis", "angle"], &["axis", "angle"])?;
                let axis = i.req_vec3("axis", Want::ConstVector(3))?;
                i.nonzero3(&axis, "the rotation axis")?;
                MatrixOp::Rotate { axis, angle: i.req_param("angle", Want::Scalar)? }
            }
            "translate" => {
                i.check(&["by"], &["by"])?;
                MatrixOp::Translate(i.req_vec3("by", Want::Vector(3))?)
            }
            _ => {
                i.check(&["m"], &["m"])?;
                let (v, span) = i.exprs("m", Want::Vector(16))?.unwrap_or_default();
                let mut it = v.into_iter().map(|expr| Param { expr, span });
                MatrixOp::Rows(Box::new([(); 16].map(|()| it.next().unwrap_or_else(|| Param::num(0.0)))))
            }
        });
    }
    let Some(child) = child else {
        return Err(f.err(f.span(), "matrix needs a shape after its steps"));
    };
    Ok((ops, child))
}

/// The steps as the lines of the node's block.
pub fn steps(ops: &[MatrixOp]) -> Vec<String> {
    ops.iter()
        .map(|op| match op {
            MatrixOp::Scale(v) => format!("scale by={}", params_text(v)),
            MatrixOp::Rotate { axis, angle } => {
                format!("rotate axis={} angle={}", params_text(axis), expr_text(&angle.expr))
            }
            MatrixOp::Translate(v) => format!("translate by={}", params_text(v)),
            MatrixOp::Rows(m) => format!("rows m={}", params_text(&m[..])),
        })
        .collect()
}

/// The object → world matrix of a `matrix` node's steps at `time`.
#[must_use]
pub fn matrix_of(ops: &[MatrixOp], time: f64) -> DMat4 {
    let mut m = DMat4::IDENTITY;
    for op in ops {
        let step = match op {
            MatrixOp::Scale(s) => DMat4::from_scale(values3(s, time)),
            MatrixOp::Rotate { axis, angle } => {
                DMat4::from_axis_angle(values3(axis, time).normalize(), angle.at(time))
            }
            MatrixOp::Translate(t) => DMat4::from_translation(values3(t, time)),
            MatrixOp::Rows(rows) => {
                let r = |i: usize| {
                    DVec4::new(
                        rows[i].at(time),
                        rows[i + 1].at(time),
                        rows[i + 2].at(time),
                        rows[i + 3].at(time),
                    )
                };
                DMat4::from_cols(r(0), r(4), r(8), r(12)).transpose()
            }
        };
        // Each step applies after the ones before it.
        m = step * m;
    }
    m
}

fn uses_time(ops: &[MatrixOp]) -> bool {
    ops.iter().any(|op| match op {
        MatrixOp::Scale(v) | MatrixOp::Translate(v) => uses_time3(v),
        MatrixOp::Rotate { axis, angle } => uses_time3(axis) || angle.expr.uses_time(),
        MatrixOp::Rows(r) => r.iter().any(|p| p.expr.uses_time()),
    })
}

/// The world → object matrix (16 slots, column-major) and the divisor.
pub type Inverse = (Box<[Slot; 16]>, Slot);

/// The inverse of the steps' matrix at the time, divided by its largest
/// singular value where that exceeds 1; the child's box carried forward.
///
/// # Errors
/// A singular matrix, or a number beyond f32.
pub fn lower(ops: &[MatrixOp], cx: &mut impl Resolve) -> Result<Resolved<Inverse>, SceneError> {
    let t = cx.time();
    let m = matrix_of(ops, t);
    let linear = DMat3::from_mat4(m);
    if linear.determinant().abs() < 1e-12 {
        return Err(cx.err(cx.span(), format!("the matrix is singular at time {t}: it has no inverse")));
    }
    let inv = m.inverse();
    let norm = spectral_norm(DMat3::from_mat4(inv));
    let dynamic = uses_time(ops);
    let mut s = [Slot { value: 0.0, index: None, site: false }; 16];
    for (i, v) in inv.to_cols_array().iter().enumerate() {
        s[i] = cx.slot(*v, dynamic, cx.span(), "matrix")?;
    }
    let div = cx.slot(norm.max(1.0), dynamic, cx.span(), "matrix norm")?;
    let c = cx.child(None)?;
    let bounds = c.bounds.transformed(linear, m.w_axis.truncate());
    // The child is at most div·δ at the point mapped back, within α·div·δ + β
    // of its box there; the forward map stretches that by at most its norm.
    let stretch = spectral_norm(DMat3::from_mat4(mat4(&s).inverse()));
    let reach = [stretch * div.value * c.reach[0], stretch * c.reach[1]];
    Ok(Resolved { op: (Box::new(s), div), bounds, lipschitz: norm, reach })
}

/// `vec3 p<k>`, the point in the child's frame, the child there, its distance divided.
pub fn emit(m: &[Slot; 16], div: &Slot, e: &mut impl Emit, k: u32, p: &str) -> u32 {
    let f = e.call("p_matrix");
    let a = e.slots(&m[..]);
    e.line(&format!("vec3 p{k} = {f}({p}, mat4({a}));"));
    let c = e.child(&format!("p{k}"));
    e.divide(k, c, div)
}

/// The f64 twin of the generated code, `child` the child's distance and material.
pub fn eval(m: &[Slot; 16], div: &Slot, p: DVec3, child: impl Fn(DVec3) -> (f64, u32)) -> (f64, u32) {
    let (d, id) = child(sdf::p_matrix(p, mat4(m)));
    (d / div.value, id)
}

/// The world → object matrix of 16 slots (column-major).
#[must_use]
pub fn mat4(s: &[Slot; 16]) -> DMat4 {
    DMat4::from_cols_array(&s.map(|x| x.value))
}

/// Largest singular value of `m`, from the largest eigenvalue of mᵀm by power
/// iteration, rounded up slightly so the division it feeds stays conservative.
#[must_use]
pub fn spectral_norm(m: DMat3) -> f64 {
    let ata = m.transpose() * m;
    let mut v = DVec3::new(0.577, 0.578, 0.579);
    let mut lambda = 0.0;
    for _ in 0..100 {
        let w = ata * v;
        let len = w.length();
        if len == 0.0 {
            return 0.0;
        }
        lambda = len;
        v = w / len;
    }
    // Power iteration approaches from below; the Frobenius norm is an upper bound.
    let frobenius =
        (m.x_axis.length_squared() + m.y_axis.length_squared() + m.z_axis.length_squared()).sqrt();
    (lambda.sqrt() * (1.0 + 1e-9)).min(frobenius)
}
