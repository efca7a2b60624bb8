//! `height_field`: the block |x| ≤ size.x/2, |z| ≤ size.y/2, 0 ≤ y ≤ height
//! below the terrain y = height·h(x, z), h bilinear between the samples of a
//! height map (corner to corner over the block), from an image or a function
//! of x and z sampled at parse time. A bound: the terrain's vertical distance
//! divided by √(1 + L²), L its steepest slope, and the block's distance, the
//! larger; at least 1/√(2 + L²) of the distance.

use std::fmt::Write as _;
use std::sync::Arc;

use glam::{DVec3, DVec4};

use super::{Emit, Fields, Resolve, Resolved, Want};
use crate::scene::aabb::Aabb;
use crate::scene::error::SceneError;
use crate::scene::expr::Expr;
use crate::scene::height_map::HeightMap;
use crate::scene::param::{expr_text, params_text, Param, Slot, Span};
use crate::scene::sdf::{self, Label};

/// The kind's name in scene files.
pub const NAME: &str = "height_field";
/// A bound, through the slope read from its samples.
pub const LABEL: Label = Label::Bound;
/// The GLSL library functions its code calls.
pub const GLSL: &[&str] = &["sd_height_field", "sd_box"];

/// What the generated code declares where a height field is in the scene.
pub const GLSL_DECLARATIONS: &str =
    "// The scene's height maps, stacked along z (texel (i, row + j): column i,
// row j of a map), read texel by texel.
layout(set = 0, binding = BINDING_HEIGHT_MAPS) uniform sampler2D height_maps;

";

/// A height field as written: its map (from an image, or sampled from a
/// function of x and z), its extent and its height.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightField {
    /// The image file the map came from, as written (relative to the scene
    /// file); empty for a map made in code or from `function`.
    pub image: String,
    /// The function of x and z the map was sampled from, if any, and
    /// the samples along x and z.
    pub function: Option<(Expr, [u32; 2])>,
    /// Where the file name was written, for its errors.
    pub image_span: Span,
    /// The samples, once loaded.
    pub map: Option<Arc<HeightMap>>,
    /// Extent along x and z, each > 0.
    pub size: [Param; 2],
    /// Height of a sample of 1, > 0.
    pub height: Param,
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

/// A height field from an image (loaded later, beside the scene file) or a
/// function of x and z, sampled here.
///
/// # Errors
/// A field's problem: no size or height, both an image and a function or
/// neither, samples out of range, a function not finite somewhere.
pub fn parse(f: &impl Fields) -> Result<HeightField, SceneError> {
    use Want::{Const, ConstVector};
    f.check(&["image", "function", "samples", "size", "height", "material"], &["size", "height"])?;
    f.no_block()?;
    let size = f.exprs("size", ConstVector(2))?.map(|(v, span)| {
        let mut it = v.into_iter().map(|expr| Param { expr, span });
        [(); 2].map(|()| it.next().unwrap_or_else(|| Param::num(1.0)))
    });
    let size = size.ok_or_else(|| f.err(f.span(), "height_field needs \"size\""))?;
    for s in &size {
        f.positive(s, "each size", false)?;
    }
    let height = f.req_param("height", Const)?;
    f.positive(&height, "height", false)?;
    match (f.spans("image"), f.spans("function")) {
        (Some(_), Some((key_span, _))) => {
            Err(f.err(key_span, "a height field takes an image or a function, not both"))
        }
        (None, None) => Err(f.err(f.span(), "height_field needs \"image\" or \"function\"")),
        (Some((_, image_span)), None) => {
            let Some(Some(image)) = f.text("image").filter(|t| t.is_some_and(|s| !s.is_empty())) else {
                return Err(f.err(image_span, "image needs a file name in quotes, like \"terrain.png\""));
            };
            if f.spans("samples").is_some() {
                return Err(f.err(f.span(), "samples belongs with a function, not an image"));
            }
            Ok(HeightField { image: image.to_owned(), function: None, image_span, map: None, size, height })
        }
        (None, Some((_, function_span))) => {
            let function = f.req_param("function", Const)?;
            let mut samples = [129_u32; 2];
            if let Some(n) = f.consts("samples", 2)? {
                let span = f.spans("samples").map_or(f.span(), |(_, s)| s);
                for (k, v) in n.iter().enumerate() {
                    if v.fract() != 0.0 || !(2.0..=f64::from(HeightMap::MAX_SIDE)).contains(v) {
                        return Err(f.err(
                            span,
                            format!(
                                "samples must be whole numbers from 2 to {}, found {v}",
                                HeightMap::MAX_SIDE
                            ),
                        ));
                    }
                    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                    {
                        samples[k] = *v as u32;
                    }
                }
            }
            // Sampled once, here: x and z across the block, the value
            // the fraction of the height (clamped to [0, 1]).
            let (sx, sz) = (size[0].at(0.0), size[1].at(0.0));
            let e = &function.expr;
            let bad = std::cell::Cell::new(None);
            let map = HeightMap::from_fn(samples[0], samples[1], |u, v| {
                let (x, z) = ((u - 0.5) * sx, (v - 0.5) * sz);
                let h = e.eval_at(0.0, x, z);
                if !h.is_finite() && bad.get().is_none() {
                    bad.set(Some((x, z, h)));
                }
                h
            });
            if let Some((x, z, h)) = bad.get() {
                return Err(f.err(function_span, format!("the function is {h} at x = {x}, z = {z}")));
            }
            let map = map.map_err(|e| f.err(function_span, e))?;
            Ok(HeightField {
                image: String::new(),
                function: Some((function.expr, samples)),
                image_span: function_span,
                map: Some(Arc::new(map)),
                size,
                height,
            })
        }
    }
}

/// The node's fields after its name, as written.
pub fn write(out: &mut String, h: &HeightField) {
    match &h.function {
        Some((f, [n, m])) => {
            let _ = write!(out, " function={} samples=({n}, {m})", expr_text(f));
        }
        None => {
            let _ = write!(out, " image=\"{}\"", h.image);
        }
    }
    let _ = write!(out, " size={} height={}", params_text(&h.size), expr_text(&h.height.expr));
}

/// The block's numbers and the slope bound of its map.
///
/// # Errors
/// A map not loaded yet, or a number beyond f32.
pub fn lower(hf: &HeightField, cx: &mut impl Resolve) -> Result<Resolved<Box<HeightLeaf>>, SceneError> {
    let HeightField { image, image_span, map, size, height, .. } = hf;
    let Some(map) = map else {
        return Err(cx.err(*image_span, format!("the height map {image:?} is not loaded")));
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
    let row = cx.map_row(map);
    let bounds = Aabb {
        min: DVec3::new(-0.5 * sx.value, 0.0, -0.5 * sz.value),
        max: DVec3::new(0.5 * sx.value, h.value, 0.5 * sz.value),
    };
    let leaf = HeightLeaf { map: Arc::clone(map), row, s: [sx, sz, h, inv] };
    Ok(Resolved { op: Box::new(leaf), bounds, lipschitz: 1.0, reach: [1.0, 0.0] })
}

/// The distance to the terrain of the map's rows in the height-map texture.
pub fn emit(h: &HeightLeaf, e: &mut impl Emit, k: u32, p: &str) -> u32 {
    let s = e.slots(&h.s);
    let f = e.call("sd_height_field");
    e.leaf(k, &format!("{f}({p}, vec4({s}), ivec3({}, {}, {}))", h.map.width, h.map.depth, h.row))
}

/// The f64 twin of the generated code.
#[must_use]
pub fn distance(h: &HeightLeaf, p: DVec3) -> f64 {
    let s = DVec4::new(h.s[0].value, h.s[1].value, h.s[2].value, h.s[3].value);
    sdf::sd_height_field(p, &*h.map, s)
}
