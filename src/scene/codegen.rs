//! Scene → GLSL: a straight-line `map()`, the material at a hit, the uniform block
//! for time-dependent numbers, and only the library functions these call.
//!
//! The library (glsl/include/sdf_primitives.glsl and sdf_ops.glsl) is read as
//! text and cut into functions, so the generated code holds exactly the
//! functions the scene uses, copied from the one shared source.

use std::collections::BTreeSet;
use std::fmt::Write as _;

use super::lower::{LNode, Lowered, Op, Slot};
use super::model::Scene;

/// Bumped whenever the generated code changes for the same scene (part of the
/// run-time cache key).
pub const GENERATOR_VERSION: u32 = 3;

/// The library files generated code draws its functions from, in order.
pub const LIBRARY_FILES: [&str; 2] = ["sdf_primitives.glsl", "sdf_ops.glsl"];

/// Generated GLSL for one scene.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Generated {
    /// The text to splice in as "scene.glsl".
    pub glsl: String,
    /// Names of the library functions it contains.
    pub functions: Vec<String>,
    /// Number of `SceneParams` slots (time-dependent numbers).
    pub param_count: usize,
    /// Whether the scene is made only of spheres and planes (under unions and
    /// translations), so the analytic tracer can render it.
    pub analytic: bool,
}

/// The spheres and planes of a scene the analytic tracer can render, as GLSL
/// expressions: spheres (centre, radius) and planes (normal, offset).
#[derive(Debug, Default)]
struct Analytic {
    spheres: Vec<(String, String)>,
    planes: Vec<(String, String)>,
}

/// Collects the spheres and planes under `n`, with `offset` the sum of the
/// translations above it; None if anything else is in the way.
fn analytic_parts(n: &LNode, offset: &[String], out: &mut Analytic) -> Option<()> {
    let shift = || if offset.is_empty() { "vec3(0.0)".to_owned() } else { offset.join(" + ") };
    match &n.op {
        Op::Union => n.children.iter().try_for_each(|c| analytic_parts(c, offset, out)),
        Op::Translate(t) => {
            let mut o = offset.to_vec();
            o.push(format!("vec3({})", slots(t)));
            analytic_parts(&n.children[0], &o, out)
        }
        Op::Sphere(r) => {
            out.spheres.push((shift(), slot(r)));
            Some(())
        }
        Op::Plane(nrm, h) => {
            // dot(p − T, n) + h = dot(p, n) + (h − dot(T, n)).
            let normal = format!("vec3({})", slots(nrm));
            out.planes.push((normal.clone(), format!("{} - dot({}, {normal})", slot(h), shift())));
            Some(())
        }
        _ => None,
    }
}

/// Whether the analytic tracer can render the scene `root`.
#[must_use]
pub fn is_analytic(root: &LNode) -> bool {
    analytic_parts(root, &[], &mut Analytic::default()).is_some()
}

fn analytic_glsl(root: &LNode) -> Option<String> {
    let mut parts = Analytic::default();
    analytic_parts(root, &[], &mut parts)?;
    let mut g = String::from(
        "// The scene is spheres and planes only: the analytic tracer can render it.
         #define SCENE_ANALYTIC 1
         Hit trace_scene_analytic(vec3 ro, vec3 rd) {
    Hit best = Hit(vec3(0.0), vec3(0.0), -1.0);
    Hit h;
",
    );
    let keep = "    if (h.t >= 0.0 && (best.t < 0.0 || h.t < best.t)) {
        best = h;
    }
";
    for (c, r) in &parts.spheres {
        let _ = writeln!(g, "    h = trace_sphere(ro, rd, {c}, {r});");
        g.push_str(keep);
    }
    for (n, h) in &parts.planes {
        let _ = writeln!(g, "    h = trace_plane(ro, rd, {n}, {h});");
        g.push_str(keep);
    }
    g.push_str(
        "    return best;
}
",
    );
    Some(g)
}

/// A function cut out of the library: its name and text (with its comment).
#[derive(Clone, Debug)]
struct LibFn {
    name: String,
    text: String,
}

/// Cuts library text into top-level functions: a line at column 0 of the form
/// `TYPE NAME(…) {`, the `//` comment lines just above it, through the `}` at
/// column 0 that closes it.
fn library_functions(library: &str) -> Vec<LibFn> {
    let lines: Vec<&str> = library.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        let starts_fn = !line.starts_with([' ', '\t', '/', '#', '}'])
            && line.contains('(')
            && line.trim_end().ends_with('{')
            && !line.starts_with("layout");
        if !starts_fn {
            i += 1;
            continue;
        }
        let name = line
            .split('(')
            .next()
            .and_then(|head| head.split_whitespace().last())
            .unwrap_or_default()
            .to_owned();
        let mut start = i;
        while start > 0 && lines[start - 1].starts_with("//") {
            start -= 1;
        }
        let mut end = i;
        while end < lines.len() && lines[end] != "}" {
            end += 1;
        }
        let text = lines[start..=end.min(lines.len() - 1)].join("\n");
        out.push(LibFn { name, text });
        i = end + 1;
    }
    out
}

/// A float literal GLSL reads back as the same f32.
#[must_use]
#[allow(clippy::cast_possible_truncation)]
pub fn float_lit(v: f64) -> String {
    let f = v as f32;
    let s = format!("{f:?}");
    if s.contains(['.', 'e']) {
        s
    } else {
        format!("{s}.0")
    }
}

fn slot(s: &Slot) -> String {
    match s.index {
        Some(i) => format!("scene_params[{}].{}", i / 4, ["x", "y", "z", "w"][(i % 4) as usize]),
        None => float_lit(s.value),
    }
}

fn slots(s: &[Slot]) -> String {
    s.iter().map(slot).collect::<Vec<_>>().join(", ")
}

fn vec3_lit(v: glam::DVec3) -> String {
    format!("vec3({}, {}, {})", float_lit(v.x), float_lit(v.y), float_lit(v.z))
}

struct Emitter {
    out: String,
    next: u32,
    used: BTreeSet<&'static str>,
    ids: bool,
}

impl Emitter {
    fn fresh(&mut self) -> u32 {
        self.next += 1;
        self.next
    }

    fn call(&mut self, f: &'static str) -> &'static str {
        self.used.insert(f);
        f
    }

    fn line(&mut self, s: &str) {
        self.out.push_str("    ");
        self.out.push_str(s);
        self.out.push('\n');
    }

    /// Emits `node` evaluated at point variable `p`; returns the id of the
    /// variables d<id> (distance) and, with ids, m<id> (material).
    fn node(&mut self, n: &LNode, p: &str) -> u32 {
        let k = self.fresh();
        let leaf = |e: &mut Self, f: &'static str, args: String| {
            let f = e.call(f);
            e.line(&format!("float d{k} = {f}({p}, {args});"));
            if e.ids {
                e.line(&format!("int m{k} = {};", n.material));
            }
            k
        };
        match &n.op {
            Op::Sphere(r) => leaf(self, "sd_sphere", slot(r)),
            Op::Box(h) => leaf(self, "sd_box", format!("vec3({})", slots(h))),
            Op::Cylinder(c) => leaf(self, "sd_cylinder", format!("vec3({})", slots(c))),
            Op::Torus(t) => leaf(self, "sd_torus", format!("vec2({})", slots(t))),
            Op::Plane(nrm, h) => leaf(self, "sd_plane", format!("vec3({}), {}", slots(nrm), slot(h))),
            Op::Union | Op::Intersection | Op::Difference | Op::SmoothUnion(_) | Op::PowBlend(_) => {
                let first = self.node(&n.children[0], p);
                self.line(&format!("float d{k} = d{first};"));
                if self.ids {
                    self.line(&format!("int m{k} = m{first};"));
                }
                for c in &n.children[1..] {
                    let b = self.node(c, p);
                    self.combine(&n.op, k, b);
                }
                k
            }
            Op::Translate(t) => {
                let f = self.call("p_translate");
                self.line(&format!("vec3 p{k} = {f}({p}, vec3({}));", slots(t)));
                self.node(&n.children[0], &format!("p{k}"))
            }
            Op::Rotate(m) => {
                let f = self.call("p_rotate");
                self.line(&format!("vec3 p{k} = {f}({p}, mat3({}));", slots(m)));
                self.node(&n.children[0], &format!("p{k}"))
            }
            Op::Scale(s) => {
                let f = self.call("p_scale");
                self.line(&format!("vec3 p{k} = {f}({p}, {});", slot(s)));
                let c = self.node(&n.children[0], &format!("p{k}"));
                let g = self.call("op_scale");
                self.line(&format!("float d{k} = {g}(d{c}, {});", slot(s)));
                self.pass_material(k, c);
                k
            }
            Op::Matrix(m, div) => {
                let f = self.call("p_matrix");
                self.line(&format!("vec3 p{k} = {f}({p}, mat4({}));", slots(m)));
                let c = self.node(&n.children[0], &format!("p{k}"));
                self.divide(k, c, div)
            }
            Op::Twist(rate, offset, div, radius) => {
                self.onto_cylinder(k, p, "xz", radius);
                let f = self.call("p_twist");
                self.line(&format!("p{k} = {f}(p{k}, {}, {});", slot(rate), slot(offset)));
                let c = self.node(&n.children[0], &format!("p{k}"));
                self.outside(k, c, div)
            }
            Op::Bend(rate, div, radius) => {
                self.onto_cylinder(k, p, "xy", radius);
                let f = self.call("p_bend");
                self.line(&format!("p{k} = {f}(p{k}, {});", slot(rate)));
                let c = self.node(&n.children[0], &format!("p{k}"));
                self.outside(k, c, div)
            }
            Op::Repeat(period, gap) => {
                let f = self.call("p_repeat");
                self.line(&format!("vec3 p{k} = {p};"));
                self.line(&format!("{f}(p{k}, {});", vec3_lit(*period)));
                let c = self.node(&n.children[0], &format!("p{k}"));
                let g = self.call("op_repeat_bound");
                self.line(&format!(
                    "float d{k} = {g}(d{c}, p{k}, {}, {});",
                    vec3_lit(*period),
                    vec3_lit(*gap)
                ));
                self.pass_material(k, c);
                k
            }
        }
    }

    fn pass_material(&mut self, k: u32, c: u32) {
        if self.ids {
            self.line(&format!("int m{k} = m{c};"));
        }
    }

    /// d<k> = d<c> / divisor, where the divisor may exceed 1.
    fn divide(&mut self, k: u32, c: u32, div: &Slot) -> u32 {
        if div.index.is_none() && div.value <= 1.0 {
            return c;
        }
        self.line(&format!("float d{k} = d{c} / {};", slot(div)));
        self.pass_material(k, c);
        k
    }

    /// p{k}: `p` moved onto the cylinder of `radius` about the axis across
    /// the coordinates `across` ("xz": y), e{k}: how far.
    fn onto_cylinder(&mut self, k: u32, p: &str, across: &str, radius: &Slot) {
        let f = self.call("onto_circle");
        self.line(&format!("vec3 p{k} = {p};"));
        self.line(&format!("float e{k} = {f}(p{k}.{across}, {});", slot(radius)));
    }

    /// d{k}: child c's result divided by `div`, combined with e{k} outside the cylinder.
    fn outside(&mut self, k: u32, c: u32, div: &Slot) -> u32 {
        let o = self.call("op_outside");
        self.line(&format!("float d{k} = {o}(d{c} / {}, e{k});", slot(div)));
        self.pass_material(k, c);
        k
    }

    /// Folds child b into accumulator k.
    fn combine(&mut self, op: &Op, k: u32, b: u32) {
        let (f, arg) = match op {
            Op::Union => ("op_union", None),
            Op::Intersection => ("op_intersection", None),
            Op::Difference => ("op_difference", None),
            Op::SmoothUnion(s) => ("op_smooth_union", Some(slot(s))),
            Op::PowBlend(s) => ("op_pow_blend", Some(slot(s))),
            _ => unreachable!("not a combination"),
        };
        if self.ids {
            // The material follows whichever input decides the result.
            let cond = match op {
                Op::Intersection => format!("d{b} > d{k}"),
                Op::Difference => format!("-d{b} > d{k}"),
                _ => format!("d{b} < d{k}"),
            };
            self.line(&format!("m{k} = ({cond}) ? m{b} : m{k};"));
        }
        let f = self.call(f);
        match arg {
            Some(a) => self.line(&format!("d{k} = {f}(d{k}, d{b}, {a});")),
            None => self.line(&format!("d{k} = {f}(d{k}, d{b});")),
        }
    }
}

/// Generates the scene GLSL; `library` is the text of [`LIBRARY_FILES`], in order.
///
/// # Errors
/// A library function the code needs is missing from `library`.
pub fn generate(scene: &Scene, lowered: &Lowered, library: &str, name: &str) -> Result<Generated, String> {
    let mut body = Emitter { out: String::new(), next: 0, used: BTreeSet::new(), ids: false };
    let root = body.node(&lowered.root, "p");
    let map_body = std::mem::take(&mut body.out);
    let material_body = if scene.materials.len() > 1 {
        body.ids = true;
        body.next = 0;
        let r = body.node(&lowered.root, "p");
        Some((std::mem::take(&mut body.out), r))
    } else {
        None
    };

    let lib = library_functions(library);
    let mut functions = Vec::new();
    let mut fn_text = String::new();
    for f in &lib {
        if body.used.contains(f.name.as_str()) {
            functions.push(f.name.clone());
            fn_text.push_str(&f.text);
            fn_text.push_str("\n\n");
        }
    }
    if let Some(missing) = body.used.iter().find(|u| !functions.iter().any(|f| f == *u)) {
        return Err(format!("the GLSL library has no function {missing}"));
    }

    let param_count = lowered.params.len();
    let mut g = String::new();
    let _ = writeln!(
        g,
        "// Generated by marcher (generator {GENERATOR_VERSION}) from scene {name:?}. Do not edit."
    );
    let _ = writeln!(
        g,
        "// Needs material.glsl and trace.glsl; defines map(), material_id() and scene_material().\n"
    );
    let _ = writeln!(
        g,
        "// Time-dependent numbers, refilled by the host every frame.\n\
         layout(std140, set = 0, binding = 3) uniform SceneParams {{\n    vec4 scene_params[{}];\n}};\n",
        param_count.div_ceil(4).max(1)
    );
    g.push_str(&fn_text);
    let m = scene.materials.len();
    let colors: Vec<String> =
        scene.materials.iter().map(|x| vec3_lit(glam::DVec3::from_array(x.color))).collect();
    let spec: Vec<String> = scene.materials.iter().map(|x| float_lit(x.specular)).collect();
    let _ = writeln!(g, "const vec3 MATERIAL_COLOR[{m}] = vec3[{m}]({});", colors.join(", "));
    let _ = writeln!(g, "const float MATERIAL_SPECULAR[{m}] = float[{m}]({});\n", spec.join(", "));
    let _ = writeln!(g, "float map(vec3 p) {{\n{map_body}    return d{root};\n}}\n");
    match material_body {
        Some((text, r)) => {
            let _ = writeln!(g, "int material_id(vec3 p) {{\n{text}    return m{r};\n}}\n");
        }
        None => {
            let _ = writeln!(g, "int material_id(vec3 p) {{\n    return 0;\n}}\n");
        }
    }
    g.push_str(
        "Material scene_material(vec3 p) {\n    int id = material_id(p);\n    \
         return Material(MATERIAL_COLOR[id], MATERIAL_SPECULAR[id]);\n}\n",
    );
    let analytic = analytic_glsl(&lowered.root);
    if let Some(a) = &analytic {
        g.push('\n');
        g.push_str(a);
    }
    Ok(Generated { glsl: g, functions, param_count, analytic: analytic.is_some() })
}
