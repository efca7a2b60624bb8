//! `glsl`: a distance function written in GLSL by the scene's author, `float
//! function(vec3 p)`, trusted to keep its surface inside a box and to change by
//! at most its declared Lipschitz factor per unit. Its value is divided by
//! that factor and never less than the distance to the box. A bound; the
//! renderer samples it against both claims before its first frame.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use glam::DVec3;

use super::{Emit, Fields, Resolve, Resolved, Want};
use crate::scene::aabb::Aabb;
use crate::scene::error::SceneError;
use crate::scene::files::{beside, read_text};
use crate::scene::param::{expr_text, params_text, Param, Slot, Span};
use crate::scene::sdf::Label;

/// The kind's name in scene files.
pub const NAME: &str = "glsl";
/// A bound: the author's claims, checked by sampling.
pub const LABEL: Label = Label::Bound;
/// The GLSL library functions its code calls.
pub const GLSL: &[&str] = &["sd_box"];

/// The most bytes a `glsl` node's file may hold.
pub const MAX_GLSL_BYTES: u64 = 1 << 20;

/// Whether `source` defines `float name(vec3 …)`: the words in that order,
/// comments aside (the compiler checks the rest).
fn defines_function(source: &str, name: &str) -> bool {
    let mut tokens: Vec<String> = Vec::new();
    for line in source.lines() {
        let code = line.split("//").next().unwrap_or_default();
        let mut word = String::new();
        for c in code.chars().chain([' ']) {
            if c.is_alphanumeric() || c == '_' {
                word.push(c);
                continue;
            }
            if !word.is_empty() {
                tokens.push(std::mem::take(&mut word));
            }
            if c == '(' {
                tokens.push("(".into());
            }
        }
    }
    tokens.windows(4).any(|w| w[0] == "float" && w[1] == name && w[2] == "(" && w[3] == "vec3")
}

/// A `glsl` node as written: the author's function, its box and its Lipschitz factor.
#[derive(Clone, Debug, PartialEq)]
pub struct Glsl {
    /// The file the source came from, as written (relative to the file that
    /// names it); empty for source given in code.
    pub file: String,
    /// Where the file name was written, for its errors.
    pub file_span: Span,
    /// The function's name.
    pub function: String,
    /// The GLSL source: the function and any helpers it calls.
    pub source: Arc<str>,
    /// The box holding the surface: its lower corner, then its upper.
    pub bounds: Box<[Param; 6]>,
    /// How much the function's value changes per unit of distance, at most; > 0.
    pub lipschitz: Param,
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

/// A node of the author's GLSL: the file read (relative to the file that
/// names it, at most [`MAX_GLSL_BYTES`]), the function found in it, the box
/// and the Lipschitz factor checked.
///
/// # Errors
/// A field's problem, or a file that cannot be read or does not define the function.
pub fn parse(f: &impl Fields) -> Result<Glsl, SceneError> {
    let keys = ["file", "function", "bounds", "lipschitz"];
    f.check(&["file", "function", "bounds", "lipschitz", "material"], &keys)?;
    f.no_block()?;
    let file_span = f.spans("file").map_or(f.span(), |(_, s)| s);
    let Some(Some(file)) = f.text("file").filter(|t| t.is_some_and(|s| !s.is_empty())) else {
        return Err(f.err(file_span, "file needs a file name in quotes, like \"twirl.glsl\""));
    };
    let function = f
        .word("function")?
        .ok_or_else(|| f.err(f.span(), "function needs the GLSL function's name, like function=sd_twirl"))?;
    let function_span = f.spans("function").map_or(f.span(), |(_, s)| s);
    let (b, bounds_span) =
        f.exprs("bounds", Want::ConstVector(6))?.ok_or_else(|| f.err(f.span(), "glsl needs \"bounds\""))?;
    let bounds: [Param; 6] = [0, 1, 2, 3, 4, 5].map(|i| Param { expr: b[i].clone(), span: bounds_span });
    for i in 0..3 {
        let (lo, hi) = (bounds[i].at(0.0), bounds[i + 3].at(0.0));
        if lo >= hi {
            return Err(f.err(
                bounds_span,
                format!(
                    "bounds are (min x, min y, min z, max x, max y, max z): min {} {lo} is not below max {hi}",
                    ["x", "y", "z"][i]
                ),
            ));
        }
    }
    let lipschitz = f.req_param("lipschitz", Want::Const)?;
    f.positive(&lipschitz, "lipschitz", false)?;
    // Relative to the file that names it: the scene file, or an included one.
    let path = beside(Path::new(&f.file_of(file_span)), file);
    let source = read_text(&path, MAX_GLSL_BYTES)
        .map_err(|why| f.err(file_span, format!("cannot read {}: {why}", path.display())))?;
    if !defines_function(&source, &function) {
        return Err(f.err(
            function_span,
            format!("{} defines no function `float {function}(vec3 p)`", path.display()),
        ));
    }
    Ok(Glsl {
        file: file.to_owned(),
        file_span,
        function,
        source: source.into(),
        bounds: Box::new(bounds),
        lipschitz,
    })
}

/// The node's fields after its name, as written.
pub fn write(out: &mut String, g: &Glsl) {
    let _ = write!(
        out,
        " file=\"{}\" function={} bounds={} lipschitz={}",
        g.file,
        g.function,
        params_text(&g.bounds[..]),
        expr_text(&g.lipschitz.expr)
    );
}

/// The author's function at the box's numbers; the value divided by the
/// declared factor and kept at least the distance to the box, so where it is
/// at most δ the point is within δ of the box (reach (1, 0)).
///
/// # Errors
/// A number beyond f32.
pub fn lower(g: &Glsl, cx: &mut impl Resolve) -> Result<Resolved<Box<GlslLeaf>>, SceneError> {
    let Glsl { file, file_span, function, source, bounds, lipschitz } = g;
    let t = cx.time();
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
        beside(Path::new(&cx.file_of(*file_span)), file).display().to_string()
    };
    let leaf =
        GlslLeaf { function: function.clone(), source: Arc::clone(source), file, centre, half, lipschitz };
    Ok(Resolved { op: Box::new(leaf), bounds: Aabb { min: lo, max: hi }, lipschitz: 1.0, reach: [1.0, 0.0] })
}

/// The author's value over its factor, never below the distance to its box.
pub fn emit(g: &GlslLeaf, e: &mut impl Emit, k: u32, p: &str) -> u32 {
    let sd = e.call("sd_box");
    let (c, h, l) = (e.slots(&g.centre), e.slots(&g.half), e.slot(&g.lipschitz));
    let f = &g.function;
    e.leaf(k, &format!("max({f}({p}) / {l}, {sd}({p} - vec3({c}), vec3({h})))"))
}

/// The functions of the `glsl` leaves (name, source, file), each once.
///
/// # Errors
/// Two sources for one name.
pub fn authored_functions<'a>(
    leaves: impl IntoIterator<Item = &'a GlslLeaf>,
) -> Result<Vec<(String, Arc<str>, String)>, String> {
    let mut out: Vec<(String, Arc<str>, String)> = Vec::new();
    for g in leaves {
        match out.iter().find(|(f, ..)| *f == g.function) {
            Some((_, source, _)) if **source != *g.source => {
                return Err(format!("two glsl nodes define {} with different sources", g.function));
            }
            Some(_) => {}
            None => out.push((g.function.clone(), Arc::clone(&g.source), g.file.clone())),
        }
    }
    Ok(out)
}

/// The author's GLSL has no f64 twin: NaN, which the CPU reference refuses beforehand.
#[must_use]
pub fn distance(_p: DVec3) -> f64 {
    f64::NAN
}
