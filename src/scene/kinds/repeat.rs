//! `repeat`: the lecture's repetition by mod along each axis with a non-zero
//! period, optionally a counted number of copies, and copies that differ by
//! cell (material, size). A bound, exact where the own cell's copy is nearest.

use glam::DVec3;

use super::{Emit, Fields, Resolve, Resolved, Want};
use crate::scene::aabb::Aabb;
use crate::scene::error::SceneError;
use crate::scene::param::{float_lit, params_text, values3, vec3_lit, Vec3Param};
use crate::scene::sdf::{self, Label};
use std::fmt::Write as _;

/// The kind's name in scene files.
pub const NAME: &str = "repeat";
/// A bound: exact where the own cell's copy is nearest.
pub const LABEL: Label = Label::Bound;

/// The GLSL library functions its code calls.
#[must_use]
pub fn glsl_functions(options: &RepeatOptions) -> &'static [&'static str] {
    if options.is_plain() {
        &["p_repeat", "op_repeat_bound"]
    } else {
        &["p_repeat_count", "op_repeat_bound"]
    }
}

/// How a repetition's copies are counted and told apart. Copies are numbered
/// along each repeated axis: 0 … count − 1 from the negative end where counted,
/// and 0 at the origin (negative below it) where not.
#[derive(Clone, Debug, PartialEq)]
pub struct RepeatOptions {
    /// Copies per axis, centred on the origin; 0 repeats without end.
    pub count: [u32; 3],
    /// Materials the copies take in turn by the sum of their cell numbers
    /// (parts of the child that name their own material keep it); empty: the
    /// child's own.
    pub materials: Vec<String>,
    /// Each copy is scaled by a factor from `sizes[0]` to `sizes[1]` picked by
    /// a hash of its cell numbers (1 to 1: all alike).
    pub sizes: [f64; 2],
}

impl Default for RepeatOptions {
    fn default() -> Self {
        Self { count: [0; 3], materials: Vec::new(), sizes: [1.0, 1.0] }
    }
}

impl RepeatOptions {
    /// Whether this is the lecture's plain repetition: endless, all copies alike.
    #[must_use]
    pub fn is_plain(&self) -> bool {
        plain(self.count, self.materials.is_empty(), self.sizes)
    }
}

/// The lecture's plain repetition: endless, no cell materials, every copy alike.
fn plain(count: [u32; 3], no_materials: bool, sizes: [f64; 2]) -> bool {
    count == [0; 3] && no_materials && sizes == [1.0, 1.0]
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
        plain(self.count, self.materials.is_empty(), self.sizes)
    }

    /// The counts as floats (for GLSL and the twins).
    #[must_use]
    pub fn counts(&self) -> DVec3 {
        DVec3::new(f64::from(self.count[0]), f64::from(self.count[1]), f64::from(self.count[2]))
    }
}

/// A repetition by period, with its counts, cell materials and sizes.
///
/// # Errors
/// A field's problem: no period, a negative or all-zero one, a count that is
/// not whole or lies along an axis without a period, sizes out of order.
pub fn parse<F: Fields>(f: &F) -> Result<(Vec3Param, RepeatOptions, F::Node), SceneError> {
    use Want::ConstVector;
    let m = "material";
    f.check(&["period", "count", "materials", "sizes", m], &["period"])?;
    let period = f.req_vec3("period", ConstVector(3))?;
    for p in &period {
        f.positive(p, "each period (0 leaves an axis alone)", true)?;
    }
    f.nonzero3(&period, "the period")?;
    let mut options = RepeatOptions::default();
    if let Some(count) = f.vec3("count", ConstVector(3))? {
        for (i, c) in count.iter().enumerate() {
            let n = c.at(0.0);
            if n < 0.0 || n.fract() != 0.0 || n > 1e6 {
                return Err(
                    f.err(c.span, format!("each count must be a whole number from 0 to 1000000, found {n}"))
                );
            }
            if n > 0.0 && period[i].at(0.0) == 0.0 {
                return Err(
                    f.err(c.span, format!("a count along {} needs a period along it", ["x", "y", "z"][i]))
                );
            }
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            {
                options.count[i] = n as u32;
            }
        }
    }
    if let Some(names) = f.words("materials")? {
        options.materials = names;
    }
    if let Some(sizes) = f.consts("sizes", 2)? {
        if !(sizes[0] > 0.0 && sizes[0] <= sizes[1]) {
            let span = f.spans("sizes").map_or(f.span(), |(_, s)| s);
            return Err(f.err(
                span,
                format!("sizes needs 0 < smallest ≤ largest, found ({}, {})", sizes[0], sizes[1]),
            ));
        }
        options.sizes = [sizes[0], sizes[1]];
    }
    Ok((period, options, f.one_child()?))
}

/// The node's fields after its name, as written.
pub fn write(out: &mut String, period: &Vec3Param, options: &RepeatOptions) {
    let _ = write!(out, " period={}", params_text(period));
    if options.count != [0; 3] {
        let [x, y, z] = options.count;
        let _ = write!(out, " count=({x}, {y}, {z})");
    }
    if !options.materials.is_empty() {
        let _ = write!(out, " materials=({})", options.materials.join(", "));
    }
    if options.sizes != [1.0, 1.0] {
        let [lo, hi] = options.sizes;
        let _ = write!(out, " sizes=({lo}, {hi})");
    }
}

/// The periods at the time, the child, the cells' materials, the gap to the
/// neighbours' copies and the row's box.
///
/// # Errors
/// A material that does not exist, or copies that would overlap.
pub fn lower(
    period: &Vec3Param,
    options: &RepeatOptions,
    cx: &mut impl Resolve,
) -> Result<Resolved<Box<Repetition>>, SceneError> {
    let t = cx.time();
    let p = values3(period, t);
    // Where the repetition picks materials by cell, the child's own
    // default is the cell's.
    let c = cx.child((!options.materials.is_empty()).then_some(CELL_MATERIAL))?;
    let materials = options
        .materials
        .iter()
        .map(|name| {
            cx.material_index(name).ok_or_else(|| cx.err(cx.span(), format!("no material called {name:?}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    // The child scaled by any factor in [lo, hi] lies in the union of its
    // box scaled by each end.
    let [lo, hi] = options.sizes;
    let cb = c.bounds;
    let cb = Aabb { min: cb.min * lo, max: cb.max * lo }.union(Aabb { min: cb.min * hi, max: cb.max * hi });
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
    let r = Repetition { period: p, gap, count: options.count, materials, sizes: options.sizes, copy: cb };
    let reach = reach(&r, c.reach);
    Ok(Resolved { op: Box::new(r), bounds: b, lipschitz: 1.0, reach })
}

/// Where the value is at most δ, the own copy's is (within α·δ + β·s of its
/// box, s its scale) or the distance to the row's box is.
fn reach(r: &Repetition, child: [f64; 2]) -> [f64; 2] {
    [child[0], child[1] * r.sizes[1].max(1.0)]
}

/// The repetition `r` of the child at point `p`: the lecture's mod where the
/// copies are alike and endless, else with its cells counted.
pub fn emit(r: &Repetition, e: &mut impl Emit, k: u32, p: &str) -> u32 {
    if !r.is_plain() {
        return emit_counted(r, e, k, p);
    }
    let f = e.call("p_repeat");
    e.line(&format!("vec3 p{k} = {p};"));
    e.line(&format!("{f}(p{k}, {});", vec3_lit(r.period)));
    let c = e.child(&format!("p{k}"));
    let bound = bound(r, e, c, k, "vec3(0.0)", "vec3(0.0)");
    e.line(&bound);
    e.pass_material(k, c);
    k
}

/// A repetition with counts, cell sizes or cell materials of `child` at
/// point `p`: the cell numbers, the child in its cell's frame (scaled by
/// the cell's size), the bound and the cell's material.
fn emit_counted(r: &Repetition, e: &mut impl Emit, k: u32, p: &str) -> u32 {
    let f = e.call("p_repeat_count");
    let (period, count) = (vec3_lit(r.period), vec3_lit(r.counts()));
    e.line(&format!("vec3 p{k} = {p};"));
    e.line(&format!("vec3 cell{k} = {f}(p{k}, {period}, {count});"));
    let scaled = r.sizes != [1.0, 1.0];
    let c = if scaled {
        let h = e.call("cell_hash");
        let (lo, hi) = (float_lit(r.sizes[0]), float_lit(r.sizes[1]));
        e.line(&format!("float s{k} = mix({lo}, {hi}, {h}(cell{k}));"));
        e.line(&format!("vec3 q{k} = p{k} / s{k};"));
        let c = e.child(&format!("q{k}"));
        e.line(&format!("d{c} *= s{k};"));
        c
    } else {
        e.child(&format!("p{k}"))
    };
    let bound = bound(r, e, c, k, &format!("cell{k}"), &count);
    e.line(&bound);
    if e.ids() && !r.materials.is_empty() {
        let pick = e.call("cell_pick");
        let list = r.materials.iter().map(u32::to_string).collect::<Vec<_>>().join(", ");
        let n = r.materials.len();
        e.line(&format!("int cm{k}[{n}] = int[{n}]({list});"));
        e.line(&format!("int m{k} = m{c} == {CELL_MATERIAL} ? cm{k}[{pick}(cell{k}, {n})] : m{c};"));
    } else {
        e.pass_material(k, c);
    }
    k
}

/// `float d<k> = op_repeat_bound(…)` for repetition `r` over child `c`.
fn bound(r: &Repetition, e: &mut impl Emit, c: u32, k: u32, cell: &str, count: &str) -> String {
    let g = e.call("op_repeat_bound");
    // Infinite sides of the copy's box as a large finite number GLSL can write.
    let clamp = |v: DVec3| vec3_lit(v.clamp(DVec3::splat(-1e30), DVec3::splat(1e30)));
    format!(
        "float d{k} = {g}(d{c}, p{k}, {cell}, {}, {count}, {}, {}, {});",
        vec3_lit(r.period),
        vec3_lit(r.gap),
        clamp(r.copy.min),
        clamp(r.copy.max)
    )
}

/// The f64 twin of the generated code, `child` the child's distance and material.
pub fn eval(r: &Repetition, p: DVec3, child: impl Fn(DVec3) -> (f64, u32)) -> (f64, u32) {
    if r.is_plain() {
        let (q, _) = sdf::p_repeat(p, r.period);
        let (d, id) = child(q);
        let zero = DVec3::ZERO;
        return (sdf::op_repeat_bound(d, q, zero, r.period, zero, r.gap, r.copy.min, r.copy.max), id);
    }
    let (q, cell) = sdf::p_repeat_count(p, r.period, r.counts());
    let s = r.sizes[0] + (r.sizes[1] - r.sizes[0]) * sdf::cell_hash(cell);
    let (d, id) = child(q / s);
    let d = sdf::op_repeat_bound(d * s, q, cell, r.period, r.counts(), r.gap, r.copy.min, r.copy.max);
    let id = if id == CELL_MATERIAL && !r.materials.is_empty() {
        r.materials[sdf::cell_pick(cell, r.materials.len())]
    } else {
        id
    };
    (d, id)
}
