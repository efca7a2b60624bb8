//! Analysis: a scene at one time, with every number resolved, a conservative
//! bounding box and a Lipschitz bound per node, and the per-frame parameters that
//! reach the shader through the `SceneParams` uniform block.
//!
//! Codegen and the CPU evaluator both read this tree, so the GPU and the CPU
//! compute from the same numbers.

use std::sync::Arc;

use glam::{DMat3, DMat4, DVec2, DVec3, DVec4};

pub use super::aabb::Aabb;
use super::fields;
use super::model::{
    BlendKind, HeightMap, Kind, MatrixOp, Node, Param, RepeatOptions, Scene, Shape, ShapeKind, Span,
    Vec3Param, WarpKind,
};
use super::SceneError;

/// A number that is either a literal in the generated code, or (when it depends
/// on time, or is a world-frame offset that camera-relative evaluation moves) a
/// slot of the `SceneParams` block, refilled every frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slot {
    /// The value at the time lowered.
    pub value: f64,
    /// Index into `scene_params` when it depends on time or is a site.
    pub index: Option<u32>,
    /// A slot only because it is a site (see [`Site`]): constant in time, so
    /// where the frame's origin is the world's the generated code takes
    /// `value` as a literal (the `REBASED` specialisation constant).
    pub site: bool,
}

/// A node with every number resolved.
#[derive(Clone, Debug, PartialEq)]
pub enum Op {
    /// A primitive and its GLSL function's arguments ([`super::shapes::ShapeDef::args`]).
    Shape(ShapeKind, Vec<Slot>),
    /// A warp, its GLSL arguments (one per field number, or those
    /// [`super::warps::WarpDef::derived`] from them) and the numbers it takes
    /// from its child's box ([`super::warps::WarpDef::extras`]).
    Warp(WarpKind, Vec<Slot>, Vec<Slot>),
    /// A height field.
    HeightField(Box<HeightLeaf>),
    /// The author's GLSL function, its box and its Lipschitz factor.
    Glsl(Box<GlslLeaf>),
    /// A blend and its number (`k`, or none) ([`super::blends::BLENDS`]).
    Blend(BlendKind, Vec<Slot>),
    /// world → object affine matrix (column-major 4×4, last row 0 0 0 1) and the
    /// divisor: the largest singular value of its linear part, at least 1.
    Matrix(Box<[Slot; 16]>, Slot),
    /// Period per axis (0: not repeated) and the gap to the neighbours' copies.
    Repeat(Box<Repetition>),
}

impl Op {
    /// Whether the node combines its children's distances (union, intersection,
    /// difference and the blends), with no transform of the point.
    #[must_use]
    pub fn is_combination(&self) -> bool {
        matches!(self, Self::Blend(..))
    }

    /// Whether the node is a union (min of its children).
    #[must_use]
    pub fn is_union(&self) -> bool {
        matches!(self, Self::Blend(BlendKind::Union, _))
    }

    /// Whether the node is a primitive (a leaf).
    #[must_use]
    pub fn is_primitive(&self) -> bool {
        matches!(self, Self::Shape(..) | Self::HeightField(_))
    }
}

/// The material index a repetition's child takes where the repetition picks
/// its materials by cell: the repetition replaces it with the cell's.
pub const CELL_MATERIAL: u32 = 0x7fff_fff0;

/// A repetition's resolved numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Repetition {
    /// Cell size per axis (0: not repeated).
    pub period: DVec3,
    /// How far past a cell wall the nearest other copy lies, at least.
    pub gap: DVec3,
    /// Copies per axis (0: without end).
    pub count: [u32; 3],
    /// Material indices the copies take in turn (empty: the child's).
    pub materials: Vec<u32>,
    /// The least and greatest scale of a copy.
    pub sizes: [f64; 2],
    /// Every copy's box in its cell's frame (the child's, over all sizes),
    /// for the bound's distance out of the row: it keeps the field at least
    /// the distance to the row's box, which gives the repetition a reach
    /// (shadow spans) and lets steps above a plain lattice grow.
    pub copy: Aabb,
}

impl Repetition {
    /// Whether this is the lecture's plain repetition (endless, copies alike).
    #[must_use]
    pub fn is_plain(&self) -> bool {
        self.count == [0; 3] && self.materials.is_empty() && self.sizes == [1.0, 1.0]
    }

    /// The counts as floats (for GLSL and the twins).
    #[must_use]
    pub fn counts(&self) -> DVec3 {
        DVec3::new(f64::from(self.count[0]), f64::from(self.count[1]), f64::from(self.count[2]))
    }
}

/// A `glsl` node's function and numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct GlslLeaf {
    /// The function's name.
    pub function: String,
    /// Its source, spliced into the generated code.
    pub source: Arc<str>,
    /// The file it came from (for the compiler's messages; empty: made in code).
    pub file: String,
    /// The box's centre and half-extents.
    pub centre: [Slot; 3],
    /// Half-extents.
    pub half: [Slot; 3],
    /// The declared Lipschitz factor, the divisor.
    pub lipschitz: Slot,
}

/// A height field's resolved numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightLeaf {
    /// Its samples.
    pub map: Arc<HeightMap>,
    /// Its first row in the height-map texture.
    pub row: u32,
    /// (size x, size z, height, 1/√(1 + L²)).
    pub s: [Slot; 4],
}

/// A resolved node.
#[derive(Clone, Debug, PartialEq)]
pub struct LNode {
    /// What it computes.
    pub op: Op,
    /// Children.
    pub children: Vec<LNode>,
    /// Index into the scene's materials, inherited from the nearest ancestor.
    pub material: u32,
    /// Conservative bounds of the node's surface, in its parent's frame.
    pub bounds: Aabb,
    /// Lipschitz bound of the node's own value before it divides by its divisor
    /// (1 for nodes that need none); after dividing, every node is 1-Lipschitz.
    pub lipschitz: f64,
    /// Whether anything in the subtree reads a `SceneParams` slot (depends on
    /// time), so its bounds change from frame to frame.
    pub dynamic: bool,
    /// (α, β): wherever the node's value is at most δ ≥ 0, the point lies
    /// within α·δ + β (Euclidean) of `bounds`. Exact fields have (1, 0); a
    /// bound that reports less than the distance needs α > 1. Blends use it to
    /// place the surface they move outward.
    pub reach: [f64; 2],
    /// Where the node was written.
    pub span: Span,
    /// The node kind's name.
    pub name: &'static str,
}

impl LNode {
    /// Whether the field bounds the distance by construction, not through an
    /// estimated divisor: no twist or bend (divided by a factor bounded over the
    /// scene's extent) and no height field (a slope bound read from its image)
    /// in the subtree.
    #[must_use]
    pub fn exact_bound(&self) -> bool {
        let distorts = matches!(&self.op, Op::Warp(kind, ..) if kind.def().distorts);
        !distorts
            && !matches!(self.op, Op::HeightField(_) | Op::Glsl(_))
            && self.children.iter().all(LNode::exact_bound)
    }
}

/// Where a world-space offset lands in the tree: the first node below the root
/// that is not a combination (union, intersection, difference, blend). Moving
/// the scene by a vector changes only the `SceneParams` slots of these sites,
/// so the host can evaluate the scene relative to the camera in f64 without
/// recompiling ([`Lowered::rebased_params`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Site {
    /// A translation by `offset` (slots `index`), explicit or inserted (offset 0)
    /// above a site of another kind; `periods` are the repetition periods of
    /// the node below it when that is a repetition (0: none on that axis).
    Shift {
        /// Slots of the offset.
        index: [u32; 3],
        /// The offset at this time.
        offset: DVec3,
        /// Periods of a repetition directly below (0: none).
        periods: DVec3,
    },
    /// A plane dot(p, normal) + h, h in slot `index`.
    Plane {
        /// Slot of h.
        index: u32,
        /// The unit normal.
        normal: DVec3,
        /// The offset at this time.
        h: f64,
    },
}

/// A scene at one time.
#[derive(Clone, Debug, PartialEq)]
pub struct Lowered {
    /// The root.
    pub root: LNode,
    /// Values of the `SceneParams` slots at this time, in slot order.
    pub params: Vec<f32>,
    /// The world-space sites (empty for hand-written GLSL, which has none).
    pub sites: Vec<Site>,
    /// The scene's distinct height maps, stacked in this order (rows along z)
    /// in the height-map texture (binding 6).
    pub height_maps: Vec<Arc<HeightMap>>,
}

impl Lowered {
    /// The `SceneParams` values with the scene seen from `origin`: the shader
    /// then evaluates map() at points relative to `origin` (the ray origin
    /// becomes 0), and each site's offset is moved by −origin here, in f64, so
    /// far from the world's origin float32 sees only small numbers. An offset
    /// above a repetition moves by −origin modulo the periods (exact, since the
    /// repetition does not change under whole periods).
    #[must_use]
    #[allow(clippy::cast_possible_truncation)]
    pub fn rebased_params(&self, origin: DVec3) -> Vec<f32> {
        let mut out = self.params.clone();
        for site in &self.sites {
            match *site {
                Site::Shift { index, offset, periods } => {
                    // The child needs p_rel + origin − offset = p_rel − (offset − origin).
                    let mut d = origin - offset;
                    for i in 0..3 {
                        if periods[i] > 0.0 {
                            d[i] -= periods[i] * (d[i] / periods[i]).round();
                        }
                        out[index[i] as usize] = (-d[i]) as f32;
                    }
                }
                Site::Plane { index, normal, h } => out[index as usize] = (h + normal.dot(origin)) as f32,
            }
        }
        out
    }
}

/// Marks the world-space sites below `node` (see [`Site`]): their offsets become
/// `SceneParams` slots, and a node of another kind gets a translation by 0 above it.
fn mark_sites(node: &mut LNode, params: &mut Vec<f32>, sites: &mut Vec<Site>) {
    // A slot made for the site alone is a literal too where the origin is the
    // world's (Slot::site), but for a shift above a plain repetition: as a
    // literal (0 for the bundled `repeat`) it made that scene's frames 19–24%
    // slower on lavapipe (640×360, medians of 5, the same image), where every
    // other site sped its scene up. (Its buffer value is the shift reduced
    // modulo the periods, not the literal, though the two draw the same.)
    let dynamic = |s: &mut Slot, params: &mut Vec<f32>, literal: bool| -> u32 {
        let i = match s.index {
            Some(i) => i,
            None => {
                s.site = literal;
                push_param(params, s.value)
            }
        };
        s.index = Some(i);
        i
    };
    let shift = |t: &mut [Slot], params: &mut Vec<f32>, periods: DVec3| -> [u32; 3] {
        let literal = periods == DVec3::ZERO;
        [
            dynamic(&mut t[0], params, literal),
            dynamic(&mut t[1], params, literal),
            dynamic(&mut t[2], params, literal),
        ]
    };
    // A shift by whole periods leaves only a plain repetition unchanged.
    let periods = |n: &LNode| match &n.op {
        Op::Repeat(r) if r.is_plain() => r.period,
        _ => DVec3::ZERO,
    };
    match &mut node.op {
        op if op.is_combination() => {
            for c in &mut node.children {
                mark_sites(c, params, sites);
            }
        }
        Op::Warp(WarpKind::Translate, t, _) => {
            let offset = DVec3::new(t[0].value, t[1].value, t[2].value);
            let periods = periods(&node.children[0]);
            let index = shift(t, params, periods);
            sites.push(Site::Shift { index, offset, periods });
        }
        Op::Shape(ShapeKind::Plane, s) => {
            let normal = DVec3::new(s[0].value, s[1].value, s[2].value);
            let h = &mut s[3];
            let h_value = h.value;
            sites.push(Site::Plane { index: dynamic(h, params, true), normal, h: h_value });
        }
        _ => {
            let zero = Slot { value: 0.0, index: None, site: false };
            let mut t = [zero; 3];
            let periods = periods(node);
            let index = shift(&mut t, params, periods);
            sites.push(Site::Shift { index, offset: DVec3::ZERO, periods });
            // The node moves under the new translation (no copy: lowering runs every frame).
            let wrapper = LNode {
                dynamic: true,
                reach: node.reach,
                op: Op::Warp(WarpKind::Translate, t.to_vec(), Vec::new()),
                material: node.material,
                bounds: node.bounds,
                lipschitz: 1.0,
                span: node.span,
                name: "translate",
                children: Vec::new(),
            };
            let inner = std::mem::replace(node, wrapper);
            node.children.push(inner);
        }
    }
}

/// Appends a `SceneParams` value; returns its slot.
#[allow(clippy::cast_possible_truncation)]
fn push_param(params: &mut Vec<f32>, value: f64) -> u32 {
    params.push(value as f32);
    u32::try_from(params.len() - 1).unwrap_or(u32::MAX)
}

struct Ctx<'a> {
    time: f64,
    params: Vec<f32>,
    file: &'a str,
    /// The files the scene included, for the names of errors in them.
    included: &'a super::model::Included,
    /// The distinct height maps met so far, in atlas order.
    maps: Vec<Arc<HeightMap>>,
    /// Nodes from the root down to the one being lowered.
    depth: usize,
}

impl Ctx<'_> {
    fn err(&self, span: Span, message: impl Into<String>) -> SceneError {
        SceneError { file: self.included.name(span, self.file), span, message: message.into() }
    }

    /// A slot for a value that depends on `dynamic` things; checks it is finite,
    /// also as the f32 the GPU evaluates it in.
    fn slot(&mut self, value: f64, dynamic: bool, span: Span, what: &str) -> Result<Slot, SceneError> {
        if !value.is_finite() {
            return Err(self.err(span, format!("{what} is {value} at time {}", self.time)));
        }
        if value.abs() > f64::from(f32::MAX) {
            return Err(self.err(
                span,
                format!(
                    "{what} is {value:e} at time {}, beyond the GPU's 32-bit floats (±{:e})",
                    self.time,
                    f32::MAX
                ),
            ));
        }
        let index = dynamic.then(|| push_param(&mut self.params, value));
        Ok(Slot { value, index, site: false })
    }

    fn param(&mut self, p: &Param, what: &str) -> Result<Slot, SceneError> {
        self.slot(p.at(self.time), p.expr.uses_time(), p.span, what)
    }
}

fn values3(v: &[Param; 3], time: f64) -> DVec3 {
    DVec3::new(v[0].at(time), v[1].at(time), v[2].at(time))
}

fn uses_time3(v: &[Param; 3]) -> bool {
    v.iter().any(|p| p.expr.uses_time())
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

fn matrix_uses_time(ops: &[MatrixOp]) -> bool {
    ops.iter().any(|op| match op {
        MatrixOp::Scale(v) | MatrixOp::Translate(v) => uses_time3(v),
        MatrixOp::Rotate { axis, angle } => uses_time3(axis) || angle.expr.uses_time(),
        MatrixOp::Rows(r) => r.iter().any(|p| p.expr.uses_time()),
    })
}

/// [`lower_node_here`] one level deeper, refusing a tree deeper than
/// [`MAX_TREE_DEPTH`] at its first node past it (so lowering, which runs every
/// frame, needs no walk of its own to check).
fn lower_node(node: &Node, scene: &Scene, inherited: u32, cx: &mut Ctx<'_>) -> Result<LNode, SceneError> {
    if cx.depth == MAX_TREE_DEPTH {
        return Err(depth_error(node, cx.file));
    }
    cx.depth += 1;
    let lowered = lower_node_here(node, scene, inherited, cx);
    cx.depth -= 1;
    lowered
}

/// The node being lowered, with what lowering its children needs.
struct Here<'a> {
    node: &'a Node,
    scene: &'a Scene,
    /// Its material index, which its children inherit.
    material: u32,
}

impl Here<'_> {
    fn kids(&self, cx: &mut Ctx<'_>) -> Result<Vec<LNode>, SceneError> {
        self.node.children().into_iter().map(|c| lower_node(c, self.scene, self.material, cx)).collect()
    }
}

/// What a node's kind lowers to, before what every node has is added.
struct Lowering {
    op: Op,
    children: Vec<LNode>,
    bounds: Aabb,
    /// See [`LNode::lipschitz`].
    lipschitz: f64,
    /// The node's reach where its kind knows it; else from its children ([`reach_of`]).
    reach: Option<[f64; 2]>,
}

impl Lowering {
    fn new(op: Op, children: Vec<LNode>, bounds: Aabb) -> Self {
        Self { op, children, bounds, lipschitz: 1.0, reach: None }
    }
}

fn lower_node_here(
    node: &Node,
    scene: &Scene,
    inherited: u32,
    cx: &mut Ctx<'_>,
) -> Result<LNode, SceneError> {
    let material = match &node.material {
        Some(name) => scene
            .material_index(name)
            .and_then(|i| u32::try_from(i).ok())
            .ok_or_else(|| cx.err(node.span, format!("no material called {name:?}")))?,
        None => inherited,
    };
    let params_before = cx.params.len();
    let here = Here { node, scene, material };
    let Lowering { op, children, bounds, lipschitz, reach } = match &node.kind {
        Kind::Shape(shape) => lower_shape(shape, cx)?,
        Kind::HeightField { image, image_span, map, size, height, .. } => {
            lower_height_field(image, *image_span, map.as_ref(), size, height, cx)?
        }
        Kind::Glsl { file, file_span, function, source, bounds, lipschitz } => {
            lower_glsl((file, *file_span), function, source, bounds, lipschitz, cx)?
        }
        Kind::Blend { kind, args, .. } => lower_blend(&here, *kind, args, cx)?,
        Kind::Warp { kind, args, .. } => lower_warp(&here, kind, args, cx)?,
        Kind::Matrix { ops, .. } => lower_matrix(&here, ops, cx)?,
        Kind::Repeat { period, options, child } => lower_repeat(&here, period, options, child, cx)?,
    };
    let dynamic = cx.params.len() > params_before;
    let reach = reach.unwrap_or_else(|| reach_of(&op, &children));
    Ok(LNode {
        op,
        children,
        material,
        bounds,
        lipschitz,
        dynamic,
        reach,
        span: node.span,
        name: node.kind_name(),
    })
}

/// The author's function at the box's numbers; the value divided by the
/// declared factor and kept at least the distance to the box, so where it is
/// at most δ the point is within δ of the box (reach (1, 0)).
fn lower_glsl(
    (file, file_span): (&str, Span),
    function: &str,
    source: &Arc<str>,
    bounds: &[Param; 6],
    lipschitz: &Param,
    cx: &mut Ctx<'_>,
) -> Result<Lowering, SceneError> {
    let t = cx.time;
    let lo = DVec3::new(bounds[0].at(t), bounds[1].at(t), bounds[2].at(t));
    let hi = DVec3::new(bounds[3].at(t), bounds[4].at(t), bounds[5].at(t));
    let (c, h) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
    let span = bounds[0].span;
    let centre = [
        cx.slot(c.x, false, span, "bounds")?,
        cx.slot(c.y, false, span, "bounds")?,
        cx.slot(c.z, false, span, "bounds")?,
    ];
    let half = [
        cx.slot(h.x, false, span, "bounds")?,
        cx.slot(h.y, false, span, "bounds")?,
        cx.slot(h.z, false, span, "bounds")?,
    ];
    let lipschitz = cx.param(lipschitz, "lipschitz")?;
    // The compiler's messages name the file as it was found: beside the file that names it.
    let file = if file.is_empty() {
        String::new()
    } else {
        super::parse::beside(std::path::Path::new(&cx.included.name(file_span, cx.file)), file)
            .display()
            .to_string()
    };
    let leaf =
        GlslLeaf { function: function.to_owned(), source: Arc::clone(source), file, centre, half, lipschitz };
    Ok(Lowering {
        op: Op::Glsl(Box::new(leaf)),
        children: Vec::new(),
        bounds: Aabb { min: lo, max: hi },
        lipschitz: 1.0,
        reach: Some([1.0, 0.0]),
    })
}

fn lower_shape(shape: &Shape, cx: &mut Ctx<'_>) -> Result<Lowering, SceneError> {
    let t = cx.time;
    let def = shape.kind.def();
    let values: Vec<f64> = shape.args.iter().map(|a| a.at(t)).collect();
    let mut slots = Vec::with_capacity(values.len() + 1);
    for (value, i) in def.args(&values) {
        let a = &shape.args[i];
        slots.push(cx.slot(value, a.expr.uses_time(), a.span, def.field_of(i).what)?);
    }
    let reach = Some((def.reach)(&values));
    Ok(Lowering {
        op: Op::Shape(shape.kind, slots),
        children: Vec::new(),
        bounds: (def.bounds)(&values),
        lipschitz: 1.0,
        reach,
    })
}

fn lower_height_field(
    image: &str,
    image_span: Span,
    map: Option<&Arc<HeightMap>>,
    size: &[Param; 2],
    height: &Param,
    cx: &mut Ctx<'_>,
) -> Result<Lowering, SceneError> {
    let (op, children, bounds) = {
        let Some(map) = map else {
            return Err(cx.err(image_span, format!("the height map {image:?} is not loaded")));
        };
        let (sx, sz) = (cx.param(&size[0], "size")?, cx.param(&size[1], "size")?);
        let h = cx.param(height, "height")?;
        // The bilinear surface's slope along x is at most the largest step
        // between neighbours over their spacing, and likewise along z.
        let (step_x, step_z) = map.steepest_steps();
        let lx = h.value * step_x * f64::from(map.width - 1) / sx.value;
        let lz = h.value * step_z * f64::from(map.depth - 1) / sz.value;
        let dynamic = size.iter().chain([height]).any(|p| p.expr.uses_time());
        let inv = cx.slot(1.0 / (1.0 + lx * lx + lz * lz).sqrt(), dynamic, height.span, "slope")?;
        let row = match cx.maps.iter().position(|m| Arc::ptr_eq(m, map)) {
            Some(k) => cx.maps[..k].iter().map(|m| m.depth).sum(),
            None => {
                let row = cx.maps.iter().map(|m| m.depth).sum();
                cx.maps.push(Arc::clone(map));
                row
            }
        };
        let b = Aabb {
            min: DVec3::new(-0.5 * sx.value, 0.0, -0.5 * sz.value),
            max: DVec3::new(0.5 * sx.value, h.value, 0.5 * sz.value),
        };
        (
            Op::HeightField(Box::new(HeightLeaf { map: Arc::clone(map), row, s: [sx, sz, h, inv] })),
            Vec::new(),
            b,
        )
    };
    Ok(Lowering::new(op, children, bounds))
}

/// A blend: its number, then its children, its box and reach from theirs.
fn lower_blend(
    here: &Here<'_>,
    kind: BlendKind,
    args: &[Param],
    cx: &mut Ctx<'_>,
) -> Result<Lowering, SceneError> {
    let def = kind.def();
    let slots = args.iter().map(|a| cx.param(a, "k")).collect::<Result<Vec<_>, _>>()?;
    let c = here.kids(cx)?;
    let k = slots.first().map_or(0.0, |s| s.value);
    let boxes: Vec<(Aabb, [f64; 2])> = c.iter().map(|n| (n.bounds, n.reach)).collect();
    let bounds = (def.bounds)(&boxes, k);
    let reach = Some((def.reach)(&boxes, k));
    Ok(Lowering { op: Op::Blend(kind, slots), children: c, bounds, lipschitz: 1.0, reach })
}

fn lower_warp(
    here: &Here<'_>,
    kind: &WarpKind,
    args: &[Param],
    cx: &mut Ctx<'_>,
) -> Result<Lowering, SceneError> {
    let t = cx.time;
    let def = kind.def();
    let values: Vec<f64> = args.iter().map(|a| a.at(t)).collect();
    // The parser checked the rules at time 0; a value that changes keeps its rule at every time.
    for (i, (a, v)) in args.iter().zip(&values).enumerate() {
        if let Some(message) = fields::rule_broken(fields::field_of(def.fields, i), *v) {
            if a.expr.uses_time() {
                return Err(cx.err(a.span, format!("{message} at time {t}")));
            }
        }
    }
    let timed = args.iter().any(|a| a.expr.uses_time());
    let arg_values = (def.args)(&values);
    let mut slots = Vec::with_capacity(arg_values.len());
    for (i, v) in arg_values.iter().enumerate() {
        let slot = match def.derived {
            None => {
                cx.slot(*v, args[i].expr.uses_time(), args[i].span, fields::field_of(def.fields, i).what)?
            }
            Some(what) => {
                let last = args.len() - def.fields.last().map_or(1, |f| f.len);
                cx.slot(*v, timed, args[last].span, what)?
            }
        };
        slots.push(slot);
    }
    let c = here.kids(cx)?;
    let extra_values = (def.extras)(&arg_values, c[0].bounds).map_err(|m| cx.err(here.node.span, m))?;
    // The extras follow the child's box and the arguments, either of which may change with time.
    let dynamic = c[0].dynamic || timed;
    let mut extras = Vec::with_capacity(extra_values.len());
    for (v, what) in extra_values.iter().zip(def.extra_names) {
        extras.push(cx.slot(*v, dynamic, here.node.span, what)?);
    }
    let reach = Some((def.reach)(&arg_values, &extra_values, c[0].reach));
    let b = (def.bounds)(&arg_values, &extra_values, c[0].bounds, c[0].reach);
    let lipschitz = (def.lipschitz)(&extra_values);
    Ok(Lowering { op: Op::Warp(*kind, slots, extras), children: c, bounds: b, lipschitz, reach })
}

fn lower_matrix(here: &Here<'_>, ops: &[MatrixOp], cx: &mut Ctx<'_>) -> Result<Lowering, SceneError> {
    let t = cx.time;
    let m = matrix_of(ops, t);
    let linear = DMat3::from_mat4(m);
    if linear.determinant().abs() < 1e-12 {
        return Err(cx.err(here.node.span, format!("the matrix is singular at time {t}: it has no inverse")));
    }
    let inv = m.inverse();
    let norm = spectral_norm(DMat3::from_mat4(inv));
    let lipschitz = norm;
    let dynamic = matrix_uses_time(ops);
    let mut s = [Slot { value: 0.0, index: None, site: false }; 16];
    for (i, v) in inv.to_cols_array().iter().enumerate() {
        s[i] = cx.slot(*v, dynamic, here.node.span, "matrix")?;
    }
    let div = cx.slot(norm.max(1.0), dynamic, here.node.span, "matrix norm")?;
    let c = here.kids(cx)?;
    let b = c[0].bounds.transformed(linear, m.w_axis.truncate());
    Ok(Lowering { op: Op::Matrix(Box::new(s), div), children: c, bounds: b, lipschitz, reach: None })
}

fn lower_repeat(
    here: &Here<'_>,
    period: &Vec3Param,
    options: &RepeatOptions,
    child: &Node,
    cx: &mut Ctx<'_>,
) -> Result<Lowering, SceneError> {
    let t = cx.time;
    let (op, children, bounds) = {
        let p = values3(period, t);
        // Where the repetition picks materials by cell, the child's own
        // default is the cell's.
        let inner = if options.materials.is_empty() { here.material } else { CELL_MATERIAL };
        let c = vec![lower_node(child, here.scene, inner, cx)?];
        let materials = options
            .materials
            .iter()
            .map(|name| {
                here.scene
                    .material_index(name)
                    .and_then(|i| u32::try_from(i).ok())
                    .ok_or_else(|| cx.err(here.node.span, format!("no material called {name:?}")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        // The child scaled by any factor in [lo, hi] lies in the union of its
        // box scaled by each end.
        let [lo, hi] = options.sizes;
        let cb = c[0].bounds;
        let cb =
            Aabb { min: cb.min * lo, max: cb.max * lo }.union(Aabb { min: cb.min * hi, max: cb.max * hi });
        let mut gap = DVec3::ZERO;
        let mut b = cb;
        for i in 0..3 {
            if p[i] > 0.0 {
                let extent = cb.min[i].abs().max(cb.max[i].abs());
                gap[i] = 0.5 * p[i] - extent;
                if gap[i].is_nan() || gap[i] < 0.0 {
                    return Err(cx.err(
                            period[i].span,
                            format!(
                                "the repeated shape reaches {extent} from its centre along {}, more than half the period {}: copies would overlap",
                                ["x", "y", "z"][i],
                                p[i]
                            ),
                        ));
                }
                if options.count[i] > 0 {
                    let reach = 0.5 * f64::from(options.count[i] - 1) * p[i];
                    b.min[i] = cb.min[i] - reach;
                    b.max[i] = cb.max[i] + reach;
                } else {
                    b.min[i] = f64::NEG_INFINITY;
                    b.max[i] = f64::INFINITY;
                }
            }
        }
        let r =
            Repetition { period: p, gap, count: options.count, materials, sizes: options.sizes, copy: cb };
        (Op::Repeat(Box::new(r)), c, b)
    };
    Ok(Lowering::new(op, children, bounds))
}

/// A node's (α, β) from its children's (see [`LNode::reach`]).
fn reach_of(op: &Op, c: &[LNode]) -> [f64; 2] {
    match op {
        // A shape's, a warp's and a blend's reach come from their table entries, when lowered.
        Op::Shape(..) | Op::Warp(..) | Op::Blend(..) | Op::HeightField(_) | Op::Glsl(_) => [1.0, 0.0],
        // Where the value is at most δ, the own copy's is (within α·δ + β·s of
        // its box, s its scale) or the distance to the row's box is.
        Op::Repeat(r) => [c[0].reach[0], c[0].reach[1] * r.sizes[1].max(1.0)],
        // The child is at most div·δ at the point mapped back, within α·div·δ + β
        // of its box there; the forward map stretches that by at most its norm.
        Op::Matrix(m, div) => {
            let inv = DMat4::from_cols_array(&m.map(|s| s.value));
            let stretch = spectral_norm(DMat3::from_mat4(inv.inverse()));
            [stretch * div.value * c[0].reach[0], stretch * c[0].reach[1]]
        }
    }
}

/// Resolves `scene` at `time`; `file` names it in errors.
///
/// # Errors
/// A value that is not finite at this time, a singular matrix, a twist of an
/// unbounded shape, or repeated copies that would overlap, each at its span.
pub fn lower(scene: &Scene, time: f64, file: &str) -> Result<Lowered, SceneError> {
    let mut cx =
        Ctx { time, params: Vec::new(), file, included: &scene.included, maps: Vec::new(), depth: 0 };
    let mut root = lower_node(&scene.root, scene, 0, &mut cx)?;
    let mut sites = Vec::new();
    mark_sites(&mut root, &mut cx.params, &mut sites);
    Ok(Lowered { root, params: cx.params, sites, height_maps: cx.maps })
}

/// How deep a scene's tree may be for [`lower`]: room for every scene file
/// (blocks nest at most [`super::parse::MAX_BLOCK_DEPTH`] deep, under one
/// top-level item, the leaf a level below) and within a 2 MiB thread stack for
/// the passes that recurse through it (lowering takes a few KiB a level).
pub const MAX_TREE_DEPTH: usize = super::parse::MAX_BLOCK_DEPTH + 4;

/// Refuses a tree deeper than [`MAX_TREE_DEPTH`] (one built in Rust: a scene
/// file cannot be), at a node past it, without recursing: for the passes
/// before lowering ([`lower`] checks as it goes).
///
/// # Errors
/// A [`SceneError`] at that node.
pub fn check_depth(scene: &Scene, file: &str) -> Result<(), SceneError> {
    scene.root.deeper_than(MAX_TREE_DEPTH).map_or(Ok(()), |n| Err(depth_error(n, file)))
}

fn depth_error(node: &Node, file: &str) -> SceneError {
    SceneError {
        file: file.to_owned(),
        span: node.span,
        message: format!("the scene's tree is deeper than {MAX_TREE_DEPTH} levels"),
    }
}

impl LNode {
    /// Visits this node and all below it, parents first.
    pub fn visit(&self, f: &mut impl FnMut(&LNode)) {
        f(self);
        for c in &self.children {
            c.visit(f);
        }
    }
}

/// A 2-vector helper for the evaluator.
#[must_use]
pub fn dvec2(a: &Slot, b: &Slot) -> DVec2 {
    DVec2::new(a.value, b.value)
}
