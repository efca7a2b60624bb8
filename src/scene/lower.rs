//! Analysis: a scene at one time, with every number resolved, a conservative
//! bounding box and a Lipschitz bound per node, and the per-frame parameters that
//! reach the shader through the `SceneParams` uniform block.
//!
//! Codegen and the CPU evaluator both read this tree, so the GPU and the CPU
//! compute from the same numbers.

use std::sync::Arc;

use glam::{DVec2, DVec3};

pub use super::aabb::Aabb;
use super::fields;
pub use super::kinds::glsl::GlslLeaf;
pub use super::kinds::height_field::HeightLeaf;
pub use super::kinds::matrix::matrix_of;
pub use super::kinds::matrix::spectral_norm;
pub use super::kinds::repeat::{Repetition, CELL_MATERIAL};
use super::kinds::{glsl, height_field, matrix, repeat, ChildBox, Resolve, Resolved};
use super::model::{BlendKind, HeightMap, Kind, Node, Param, Scene, Shape, ShapeKind, Span, WarpKind};
pub use super::param::Slot;
use super::SceneError;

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
    /// See [`LNode::reach`].
    reach: [f64; 2],
}

/// The node being lowered as a kind's module in [`super::kinds`] sees it;
/// its lowered child kept for the node.
struct KindCx<'h, 'c, 'f> {
    here: &'h Here<'h>,
    cx: &'c mut Ctx<'f>,
    children: Vec<LNode>,
}

impl Resolve for KindCx<'_, '_, '_> {
    fn time(&self) -> f64 {
        self.cx.time
    }

    fn span(&self) -> Span {
        self.here.node.span
    }

    fn err(&self, span: Span, message: impl Into<String>) -> SceneError {
        self.cx.err(span, message)
    }

    fn slot(&mut self, value: f64, dynamic: bool, span: Span, what: &str) -> Result<Slot, SceneError> {
        self.cx.slot(value, dynamic, span, what)
    }

    fn param(&mut self, p: &Param, what: &str) -> Result<Slot, SceneError> {
        self.cx.param(p, what)
    }

    fn child(&mut self, material: Option<u32>) -> Result<ChildBox, SceneError> {
        let node = self.here.node.children()[0];
        let n = lower_node(node, self.here.scene, material.unwrap_or(self.here.material), self.cx)?;
        let child = ChildBox { bounds: n.bounds, reach: n.reach, dynamic: n.dynamic };
        self.children.push(n);
        Ok(child)
    }

    fn material_index(&self, name: &str) -> Option<u32> {
        self.here.scene.material_index(name).and_then(|i| u32::try_from(i).ok())
    }

    fn map_row(&mut self, map: &Arc<HeightMap>) -> u32 {
        let maps = &mut self.cx.maps;
        match maps.iter().position(|m| Arc::ptr_eq(m, map)) {
            Some(k) => maps[..k].iter().map(|m| m.depth).sum(),
            None => {
                let row = maps.iter().map(|m| m.depth).sum();
                maps.push(Arc::clone(map));
                row
            }
        }
    }

    fn file_of(&self, span: Span) -> String {
        self.cx.included.name(span, self.cx.file)
    }
}

/// Lowers a node of a kind in [`super::kinds`] with `lower`, its numbers
/// becoming the operation `op` makes of them.
fn lower_kind<T>(
    here: &Here<'_>,
    cx: &mut Ctx<'_>,
    lower: impl FnOnce(&mut KindCx<'_, '_, '_>) -> Result<Resolved<T>, SceneError>,
    op: impl FnOnce(T) -> Op,
) -> Result<Lowering, SceneError> {
    let mut k = KindCx { here, cx, children: Vec::new() };
    let r = lower(&mut k)?;
    Ok(Lowering {
        op: op(r.op),
        children: k.children,
        bounds: r.bounds,
        lipschitz: r.lipschitz,
        reach: r.reach,
    })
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
        Kind::HeightField(h) => lower_kind(&here, cx, |k| height_field::lower(h, k), Op::HeightField)?,
        Kind::Glsl(g) => lower_kind(&here, cx, |k| glsl::lower(g, k), Op::Glsl)?,
        Kind::Blend { kind, args, .. } => lower_blend(&here, *kind, args, cx)?,
        Kind::Warp { kind, args, .. } => lower_warp(&here, kind, args, cx)?,
        Kind::Matrix { ops, .. } => {
            lower_kind(&here, cx, |k| matrix::lower(ops, k), |(m, d)| Op::Matrix(m, d))?
        }
        Kind::Repeat { period, options, .. } => {
            lower_kind(&here, cx, |k| repeat::lower(period, options, k), Op::Repeat)?
        }
    };
    let dynamic = cx.params.len() > params_before;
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

fn lower_shape(shape: &Shape, cx: &mut Ctx<'_>) -> Result<Lowering, SceneError> {
    let t = cx.time;
    let def = shape.kind.def();
    let values: Vec<f64> = shape.args.iter().map(|a| a.at(t)).collect();
    let mut slots = Vec::with_capacity(values.len() + 1);
    for (value, i) in def.args(&values) {
        let a = &shape.args[i];
        slots.push(cx.slot(value, a.expr.uses_time(), a.span, def.field_of(i).what)?);
    }
    let reach = (def.reach)(&values);
    Ok(Lowering {
        op: Op::Shape(shape.kind, slots),
        children: Vec::new(),
        bounds: (def.bounds)(&values),
        lipschitz: 1.0,
        reach,
    })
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
    let reach = (def.reach)(&boxes, k);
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
    let reach = (def.reach)(&arg_values, &extra_values, c[0].reach);
    let b = (def.bounds)(&arg_values, &extra_values, c[0].bounds, c[0].reach);
    let lipschitz = (def.lipschitz)(&extra_values);
    Ok(Lowering { op: Op::Warp(*kind, slots, extras), children: c, bounds: b, lipschitz, reach })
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
