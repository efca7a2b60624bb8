//! Scene → GLSL: a straight-line `map()`, the material at a hit, the uniform block
//! for time-dependent numbers, and only the library functions these call.
//!
//! The library (glsl/include/sdf_primitives.glsl and sdf_ops.glsl) is read as
//! text and cut into functions, so the generated code holds exactly the
//! functions the scene uses, copied from the one shared source.

use std::collections::BTreeSet;
use std::fmt::Write as _;

use super::blends::{BlendKind, Pick};
use super::kinds::{glsl, height_field, matrix, repeat, Emit};
use super::lower::{Aabb, LNode, Lowered, Op, Slot};
use super::model::{Scene, ShapeKind};
pub use super::param::float_lit;
use super::param::vec3_lit;
use super::warps::{self, AfterPoint, WarpDef, WarpKind};

/// Bumped whenever the generated code changes for the same scene (part of the
/// run-time cache key).
pub const GENERATOR_VERSION: u32 = 10;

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
        Op::Blend(BlendKind::Union, _) => n.children.iter().try_for_each(|c| analytic_parts(c, offset, out)),
        Op::Warp(WarpKind::Translate, t, _) => {
            let mut o = offset.to_vec();
            o.push(format!("vec3({})", slots(t)));
            analytic_parts(&n.children[0], &o, out)
        }
        Op::Shape(ShapeKind::Sphere, r) => {
            out.spheres.push((shift(), slot(&r[0])));
            Some(())
        }
        Op::Shape(ShapeKind::Plane, s) => {
            // dot(p − T, n) + h = dot(p, n) + (h − dot(T, n)).
            let normal = format!("vec3({})", slots(&s[..3]));
            out.planes.push((normal.clone(), format!("{} - dot({}, {normal})", slot(&s[3]), shift())));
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

/// Whether GLSL function text `text` calls `name` in its code (the name
/// followed by "(", not the tail of a longer name; comments do not count).
fn calls(text: &str, name: &str) -> bool {
    text.lines().map(|l| l.split("//").next().unwrap_or_default()).any(|code| {
        code.match_indices(name).any(|(i, _)| {
            let before = code[..i].chars().next_back();
            let starts = !before.is_some_and(|c| c.is_alphanumeric() || c == '_');
            starts && code[i + name.len()..].starts_with('(')
        })
    })
}

fn slot(s: &Slot) -> String {
    match s.index {
        Some(i) if s.site => format!("site_param({i}u, {})", float_lit(s.value)),
        Some(i) => format!("{PARAM_PREFIX}{}.{}", i / 4, ["x", "y", "z", "w"][(i % 4) as usize]),
        None => float_lit(s.value),
    }
}

/// The name of the global that holds `scene_params[K]` as `{PARAM_PREFIX}K`:
/// `load_scene_params()` copies each one the code reads once per invocation,
/// since llvmpipe reads a storage buffer lane by lane, with a bounds check, at
/// every read, and map() runs dozens of times a pixel.
const PARAM_PREFIX: &str = "scene_param_";

/// The globals for the `SceneParams` entries `code` reads (by [`PARAM_PREFIX`]
/// names) and `load_scene_params()`, which fills them.
fn param_globals(code: &str) -> String {
    let mut used = BTreeSet::new();
    for (at, _) in code.match_indices(PARAM_PREFIX) {
        let digits: String =
            code[at + PARAM_PREFIX.len()..].chars().take_while(char::is_ascii_digit).collect();
        if let Ok(k) = digits.parse::<u32>() {
            used.insert(k);
        }
    }
    let mut g = String::new();
    for k in &used {
        let _ = writeln!(g, "vec4 {PARAM_PREFIX}{k};");
    }
    g.push_str(
        "\n// Read once at the top of every entry point, after load_frame().\nvoid load_scene_params() {\n",
    );
    for k in &used {
        let _ = writeln!(g, "    {PARAM_PREFIX}{k} = scene_params[{k}];");
    }
    g.push_str("}\n\n");
    g
}

fn slots(s: &[Slot]) -> String {
    s.iter().map(slot).collect::<Vec<_>>().join(", ")
}

/// Unions with at least this many children of finite bounds evaluate those
/// children from the scene table, through a bounding-volume hierarchy walked in
/// a loop (`table_<u>` in the generated code): the code holds one function per
/// distinct child shape, not one copy per child, and a child whose box is
/// farther than the nearest distance found so far is skipped.
pub const TABLE_MIN_CHILDREN: usize = 8;

/// One child of a table union: the shape function that evaluates it, the
/// numbers it reads from the table (in order), and its bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    /// Index of its `table_shape_<i>` function.
    pub shape: u32,
    /// Its numbers, read from the table at `base + j` in this order.
    pub slots: Vec<Slot>,
    /// Its bounds, in the union's frame.
    pub bounds: Aabb,
}

/// A union whose children come from the scene table.
#[derive(Clone, Debug, PartialEq)]
pub struct TableUnion {
    /// Its tabled children.
    pub instances: Vec<Instance>,
    /// Whether the union is evaluated in the world frame (only combinations
    /// above it), so its boxes move with the camera-relative origin.
    pub world: bool,
}

/// What the table pass collects: shape function bodies (deduplicated by text),
/// the unions in the order the emitter meets them, and their functions.
#[derive(Default)]
struct Tables {
    shapes: Vec<String>,
    unions: Vec<TableUnion>,
    functions: Vec<String>,
    /// Unions met in the current pass (map and material_id walk alike).
    met: usize,
}

struct Emitter {
    out: String,
    next: u32,
    used: BTreeSet<String>,
    ids: bool,
    /// In a shape function: the numbers read so far (they come from the table).
    record: Option<Vec<Slot>>,
    /// Big unions become table unions (not inside shape functions).
    tables: Option<Tables>,
}

impl Emitter {
    fn new(ids: bool, tables: bool) -> Self {
        Self {
            out: String::new(),
            next: 0,
            used: BTreeSet::new(),
            ids,
            record: None,
            tables: tables.then(Tables::default),
        }
    }

    fn fresh(&mut self) -> u32 {
        self.next += 1;
        self.next
    }

    fn call(&mut self, f: &'static str) -> &'static str {
        self.used.insert(f.to_owned());
        f
    }

    fn line(&mut self, s: &str) {
        self.out.push_str("    ");
        self.out.push_str(s);
        self.out.push('\n');
    }

    /// A number: a literal or `SceneParams` slot, or in a shape function the
    /// next number of the instance's table row.
    fn slot(&mut self, s: &Slot) -> String {
        match &mut self.record {
            Some(r) => {
                let j = r.len();
                r.push(*s);
                format!("scene_table[base + {}u].{}", j / 4, ["x", "y", "z", "w"][j % 4])
            }
            None => slot(s),
        }
    }

    fn slots(&mut self, s: &[Slot]) -> String {
        s.iter().map(|x| self.slot(x)).collect::<Vec<_>>().join(", ")
    }

    /// Emits `node` evaluated at point variable `p`; returns the id of the
    /// variables d<id> (distance) and, with ids, m<id> (material). `world`:
    /// only combinations lie above (the point is in the world frame).
    fn node(&mut self, n: &LNode, p: &str, world: bool) -> u32 {
        let k = self.fresh();
        match &n.op {
            Op::Shape(kind, args) => {
                let a = self.slots(args);
                let a = if args.len() == 1 { a } else { format!("vec{}({a})", args.len()) };
                let f = self.call(kind.def().glsl[0]);
                self.leaf(n, k, &format!("{f}({p}, {a})"))
            }
            Op::HeightField(h) => height_field::emit(h, &mut KindEmitter { e: self, n }, k, p),
            Op::Glsl(g) => glsl::emit(g, &mut KindEmitter { e: self, n }, k, p),
            Op::Blend(BlendKind::Union, _)
                if self.tables.is_some() && tabled(n).len() >= TABLE_MIN_CHILDREN =>
            {
                self.table_union(n, k, p, world)
            }
            Op::Blend(..) => {
                let first = self.node(&n.children[0], p, world);
                self.line(&format!("float d{k} = d{first};"));
                if self.ids {
                    self.line(&format!("int m{k} = m{first};"));
                }
                for c in &n.children[1..] {
                    let b = match self.guard_margin(&n.op) {
                        Some(margin) if guard_worth(c) => self.guarded(c, p, world, k, &margin),
                        _ => self.node(c, p, world),
                    };
                    self.combine(&n.op, k, b);
                }
                k
            }
            Op::Warp(kind, args, extras) => self.warp(kind.def(), args, extras, &n.children[0], k, p),
            Op::Matrix(m, div) => matrix::emit(m, div, &mut KindEmitter { e: self, n }, k, p),
            Op::Repeat(r) => repeat::emit(r, &mut KindEmitter { e: self, n }, k, p),
        }
    }

    /// `float d<k>` = `value` (a primitive's distance at the point), counted,
    /// with the node's material.
    fn leaf(&mut self, n: &LNode, k: u32, value: &str) -> u32 {
        self.line(&format!("float d{k} = {value};"));
        self.line("primitive_evals++;");
        if self.ids {
            self.line(&format!("int m{k} = {};", n.material));
        }
        k
    }

    /// A warp of `child` at point `p`: `vec3 p<k>` its point map, the child
    /// there, then `float d<k>` its distance correction, where the warp has them.
    fn warp(&mut self, def: &WarpDef, args: &[Slot], extras: &[Slot], child: &LNode, k: u32, p: &str) -> u32 {
        let q = match def.point {
            Some(f) => {
                let f = self.call(f);
                let a: Vec<String> = args.iter().map(|s| self.slot(s)).collect();
                let mut all = vec![p.to_owned(), warps::grouped(def, &a)];
                if def.point_extras {
                    all.extend(extras.iter().map(|s| self.slot(s)));
                }
                self.line(&format!("vec3 p{k} = {f}({});", all.join(", ")));
                format!("p{k}")
            }
            None => p.to_owned(),
        };
        let c = self.node(child, &q, false);
        let Some(g) = def.after else { return c };
        let g = self.call(g);
        let mut all = vec![format!("d{c}")];
        match def.after_point {
            AfterPoint::No => {}
            AfterPoint::Child => all.push(q),
            AfterPoint::Node => all.push(p.to_owned()),
        }
        let a: Vec<String> = args.iter().map(|s| self.slot(s)).collect();
        all.push(warps::grouped(def, &a));
        all.extend(extras.iter().map(|s| self.slot(s)));
        self.line(&format!("float d{k} = {g}({});", all.join(", ")));
        self.pass_material(k, c);
        k
    }

    /// A union with many children of finite bounds: those come from the table
    /// (`table_<u>`); the others are emitted in line first, and the walk starts
    /// from their distance.
    fn table_union(&mut self, n: &LNode, k: u32, p: &str, world: bool) -> u32 {
        let mut tables = self.tables.take().unwrap_or_default();
        let u = tables.met;
        tables.met += 1;
        if u == tables.unions.len() {
            let mut instances = Vec::new();
            let mut shapes = BTreeSet::new();
            for c in tabled(n) {
                let mut sub = Emitter::new(true, false);
                sub.record = Some(Vec::new());
                let r = sub.node(c, "p", false);
                let text = format!("{}    m = m{r};\n    return d{r};\n", sub.out);
                self.used.extend(sub.used);
                let shape = match tables.shapes.iter().position(|s| *s == text) {
                    Some(i) => i,
                    None => {
                        tables.shapes.push(text);
                        tables.shapes.len() - 1
                    }
                };
                let shape = u32::try_from(shape).unwrap_or(u32::MAX);
                shapes.insert(shape);
                instances.push(Instance { shape, slots: sub.record.unwrap_or_default(), bounds: c.bounds });
            }
            tables.functions.push(table_function(u, &shapes));
            tables.unions.push(TableUnion { instances, world });
        }
        self.tables = Some(tables);
        // The children left out (unbounded, like a floor) go first: their
        // distance is where the table's search starts, so it skips more.
        let mut rest = n.children.iter().filter(|c| !is_tableable(c));
        if let Some(first) = rest.next() {
            let f = self.node(first, p, world);
            self.line(&format!("float d{k} = d{f};"));
            if self.ids {
                self.line(&format!("int m{k} = m{f};"));
            }
            for c in rest {
                let b = self.node(c, p, world);
                self.combine(&n.op, k, b);
            }
        } else {
            self.line(&format!("float d{k} = 3.0e38;"));
            self.line(&format!("int m{k} = {};", n.material));
        }
        if !self.ids {
            self.line(&format!("int t{k} = 0;"));
        }
        let m = if self.ids { format!("m{k}") } else { format!("t{k}") };
        self.line(&format!("d{k} = table_{u}({p}, d{k}, {m});"));
        k
    }

    /// What a child's box distance is compared with, past the accumulator d<k>,
    /// in a combination whose result a far child cannot change: the union's min
    /// (nothing), the smooth union's blend radius (`+ k`: the polynomial blend
    /// leaves a ≤ b − k alone). None for the others, and in shape functions
    /// (their boxes would differ per child and split the shared function).
    fn guard_margin(&mut self, op: &Op) -> Option<String> {
        if self.record.is_some() {
            return None;
        }
        match op {
            Op::Blend(kind, k) if kind.def().skips_far => {
                Some(k.first().map(|k| format!(" + {}", self.slot(k))).unwrap_or_default())
            }
            _ => None,
        }
    }

    /// Child `c` of a union (accumulator d<k>) behind a bound test: evaluated
    /// only where its box is nearer than d<k> + margin (or with `SKIP` 0);
    /// else its distance is 3e38, which leaves the union alone. The box is in
    /// the union's frame, or in the world frame (which moves with the
    /// camera-relative origin every frame) below the child's translation.
    fn guarded(&mut self, c: &LNode, p: &str, world: bool, k: u32, margin: &str) -> u32 {
        let (target, frame) = if !world {
            (c, p.to_owned())
        } else if let Op::Warp(WarpKind::Translate, t, _) = &c.op {
            let f = self.call("p_translate");
            let a = self.slots(t);
            let id = self.fresh();
            self.line(&format!("vec3 p{id} = {f}({p}, vec3({a}));"));
            (&c.children[0], format!("p{id}"))
        } else {
            return self.node(c, p, world);
        };
        // A box baked into the code must not move: no test where the bounds
        // follow time (table unions rebuild theirs every frame instead).
        if !is_tableable(target) || target.dynamic {
            return self.node(target, &frame, false);
        }
        let g = self.fresh();
        let (lo, hi) = target.bounds.outward_f32();
        let v = |x: [f32; 3]| vec3_lit(glam::Vec3::from_array(x).as_dvec3());
        self.line(&format!("float d{g} = 3.0e38;"));
        if self.ids {
            self.line(&format!("int m{g} = 0;"));
        }
        self.line(&format!("if (!skips_child({frame}, {}, {}, d{k}{margin})) {{", v(lo), v(hi)));
        let r = self.node(target, &frame, false);
        self.line(&format!("d{g} = d{r};"));
        if self.ids {
            self.line(&format!("m{g} = m{r};"));
        }
        self.line("}");
        g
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
        let a = self.slot(div);
        self.line(&format!("float d{k} = d{c} / {a};"));
        self.pass_material(k, c);
        k
    }

    /// Folds child b into accumulator k.
    fn combine(&mut self, op: &Op, k: u32, b: u32) {
        let (f, arg, picks) = match op {
            Op::Blend(kind, k) => (kind.def().glsl[0], k.first().map(|s| self.slot(s)), kind.def().picks),
            _ => unreachable!("not a combination"),
        };
        if self.ids {
            // The material follows whichever input decides the result.
            let cond = match picks {
                Pick::Larger => format!("d{b} > d{k}"),
                Pick::Cut => format!("-d{b} > d{k}"),
                Pick::Smaller => format!("d{b} < d{k}"),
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

/// A node of a kind in [`super::kinds`] as its module writes it.
struct KindEmitter<'a> {
    e: &'a mut Emitter,
    n: &'a LNode,
}

impl Emit for KindEmitter<'_> {
    fn ids(&self) -> bool {
        self.e.ids
    }

    fn call(&mut self, f: &'static str) -> &'static str {
        self.e.call(f)
    }

    fn line(&mut self, s: &str) {
        self.e.line(s);
    }

    fn slot(&mut self, s: &Slot) -> String {
        self.e.slot(s)
    }

    fn slots(&mut self, s: &[Slot]) -> String {
        self.e.slots(s)
    }

    fn child(&mut self, p: &str) -> u32 {
        self.e.node(&self.n.children[0], p, false)
    }

    fn leaf(&mut self, k: u32, value: &str) -> u32 {
        self.e.leaf(self.n, k, value)
    }

    fn pass_material(&mut self, k: u32, c: u32) {
        self.e.pass_material(k, c);
    }

    fn divide(&mut self, k: u32, c: u32, div: &Slot) -> u32 {
        self.e.divide(k, c, div)
    }
}

/// Whether a bound test in front of `c` pays: it evaluates two primitives or
/// more, or one through a distortion (the test costs about one box).
fn guard_worth(c: &LNode) -> bool {
    let mut cost = 0;
    c.visit(&mut |n| {
        if n.op.is_primitive() || matches!(&n.op, Op::Warp(kind, ..) if kind.def().distorts) {
            cost += 1;
        }
    });
    cost >= 2
}

/// Whether a union's child can come from the table: its bounds are finite.
fn is_tableable(c: &LNode) -> bool {
    c.bounds.min.is_finite() && c.bounds.max.is_finite()
}

/// The children of union `n` that can come from the table.
fn tabled(n: &LNode) -> Vec<&LNode> {
    n.children.iter().filter(|c| is_tableable(c)).collect()
}

/// The traversal of table union `u`: the union of `d` (the distance found so
/// far, with material `m`) and the table's children, walking the nodes in
/// depth-first order and jumping past a node's subtree where its box is no
/// nearer than the distance found (unless `SKIP` is 0). Leaves dispatch to the
/// shapes in `shapes`.
fn table_function(u: usize, shapes: &BTreeSet<u32>) -> String {
    let mut cases = String::new();
    for (i, s) in shapes.iter().enumerate() {
        let head = if i == 0 { "            " } else { " else " };
        let _ = write!(
            cases,
            "{head}if (shape == {s}u) {{\n                di = table_shape_{s}(p, b, mi);\n            }}"
        );
    }
    cases.push('\n');
    format!(
        "float table_{u}(vec3 p, float d, inout int m) {{
    uint n = floatBitsToUint(scene_table[{u}].x);
    uint end = floatBitsToUint(scene_table[{u}].y);
    while (n < end) {{
        vec4 lo = scene_table[n];
        vec4 hi = scene_table[n + 1u];
        uint a = floatBitsToUint(lo.w);
        uint b = floatBitsToUint(hi.w);
        bool leaf = a >= 0x80000000u;
        bool far = skips(p, lo.xyz, hi.xyz, d);
        if (leaf && !far) {{
            int mi = m;
            float di = 3.0e38;
            uint shape = a & 0x7fffffffu;
{cases}
            if (di < d) {{
                d = di;
                m = mi;
            }}
        }}
        // A far inner node jumps past its subtree.
        n = far && !leaf ? a : n + 2u;
    }}
    return d;
}}
"
    )
}

/// World-frame offsets (sites, `lower::Site`): literals the driver folds into the
/// code where the frame's origin is the world's, else the host's rebased values;
/// read from the buffer always, they cost the generated code a third of its
/// time on lavapipe (the `generated` bench, CHANGELOG.md).
const SITE_PRELUDE: &str = "#include \"options.glsl\"

// A world-frame offset: its literal where the frame is seen from the world's
// origin (REBASED 0, so the driver folds it in), else the value the host moved
// by the frame's origin (Lowered::rebased_params).
float site_param(uint i, float literal) {
    return REBASED == 0u ? literal : scene_params[i / 4u][i % 4u];
}

";

/// Bound tests, in every generated scene: `SKIP` and the box distance.
const BOUND_PRELUDE: &str = "#include \"options.glsl\"
#include \"minmax.glsl\"

// Distance from p to the box [lo, hi] (0 inside).
float bound_box(vec3 p, vec3 lo, vec3 hi) {
    bound_tests++;
    return length(max(max2(lo - p, p - hi), vec3(0.0)));
}

// The bound test in front of a subtree or a table node: whether to skip it,
// its box [lo, hi] being no nearer than d (never with SKIP 0, which tests no
// box). Counts the skips, and those that every lane of the subgroup testing a
// box at the same moment makes too: on a SIMD device (llvmpipe runs 8 lanes
// under one mask) only those save work; a lane that skips while another
// evaluates waits for it.
bool skips(vec3 p, vec3 lo, vec3 hi, float d) {
    if (SKIP == 0u) {
        return false;
    }
    bool s = bound_box(p, lo, hi) >= d;
    bool all = subgroupAll(s);
    skip_count += s ? 1u : 0u;
    coherent_skips += all ? 1u : 0u;
    return s;
}

// The bound test in front of a union's child (an `if`, where a table walk
// jumps in a loop): only with SKIP 2, as a CPU device runs both sides of a
// branch under its lane mask and the test would save nothing there.
bool skips_child(vec3 p, vec3 lo, vec3 hi, float d) {
    return SKIP >= 2u && skips(p, lo, hi, d);
}

";

/// The scene table's declaration, in generated code that has table unions.
const TABLE_PRELUDE: &str = "// Table unions (codegen.rs, table.rs). vec4 u: (root node, end of its nodes);
// a node is two vec4s in depth-first order, (min, a) and (max, b): an inner
// node's a is the node after its subtree; a leaf's a is 0x80000000 | shape and
// its b the index of its first number. The walk needs no stack: a node whose
// box is no nearer than the distance found jumps to the node after its subtree.
layout(std430, set = 0, binding = BINDING_SCENE_TABLE) readonly buffer SceneTable {
    vec4 scene_table[];
};

";

/// The table unions of `root` in the order the generated code numbers them.
#[must_use]
pub fn table_unions(root: &LNode) -> Vec<TableUnion> {
    let mut e = Emitter::new(false, true);
    e.node(root, "p", true);
    e.tables.map(|t| t.unions).unwrap_or_default()
}

/// Up to this many materials, `scene_material_of` picks its material by a
/// chain of selects; beyond, by indexing the arrays.
const MATERIAL_SELECTS: usize = 16;

/// `scene_material_of(id)` for `m` materials. llvmpipe reads a constant array
/// at a per-pixel index lane by lane (docs/performance.md), so a few materials
/// are chosen by selects, which the compiler folds into vector blends.
fn material_of(m: usize) -> String {
    let mut g = String::from("Material scene_material_of(int id) {\n");
    if m <= MATERIAL_SELECTS {
        g.push_str("    vec3 color = MATERIAL_COLOR[0];\n    float specular = MATERIAL_SPECULAR[0];\n");
        for k in 1..m {
            let _ = writeln!(g, "    color = id == {k} ? MATERIAL_COLOR[{k}] : color;");
            let _ = writeln!(g, "    specular = id == {k} ? MATERIAL_SPECULAR[{k}] : specular;");
        }
        g.push_str("    return Material(color, specular);\n}\n\n");
    } else {
        g.push_str("    return Material(MATERIAL_COLOR[id], MATERIAL_SPECULAR[id]);\n}\n\n");
    }
    g
}

/// Generates the scene GLSL; `library` is the text of [`LIBRARY_FILES`], in order.
///
/// # Errors
/// A library function the code needs is missing from `library`.
pub fn generate(scene: &Scene, lowered: &Lowered, library: &str, name: &str) -> Result<Generated, String> {
    let mut body = Emitter::new(false, true);
    let root = body.node(&lowered.root, "p", true);
    let map_body = std::mem::take(&mut body.out);
    let material_body = if scene.materials.len() > 1 {
        body.ids = true;
        body.next = 0;
        if let Some(t) = &mut body.tables {
            t.met = 0;
        }
        let r = body.node(&lowered.root, "p", true);
        Some((std::mem::take(&mut body.out), r))
    } else {
        None
    };

    let lib = library_functions(library);
    // Library functions that call others (a prism's polygon_edge, a height
    // field's sd_box) bring them along, until nothing new is called.
    loop {
        let more: Vec<String> = lib
            .iter()
            .filter(|f| body.used.contains(&f.name))
            .flat_map(|f| lib.iter().filter(move |g| g.name != f.name && calls(&f.text, &g.name)))
            .map(|g| g.name.clone())
            .filter(|n| !body.used.contains(n))
            .collect();
        if more.is_empty() {
            break;
        }
        body.used.extend(more);
    }
    let mut functions = Vec::new();
    let mut fn_text = String::new();
    for f in &lib {
        if body.used.contains(&f.name) {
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
        "// Needs material.glsl and trace.glsl; defines map(), material_id(), scene_material_of()\n\
         // and scene_material().\n"
    );
    let _ = writeln!(
        g,
        "// Time-dependent numbers, refilled by the host every frame ({param_count}; a\n\
         // storage buffer, so a scene of thousands of moving parts fits).\n\
         layout(std430, set = 0, binding = BINDING_SCENE_PARAMS) readonly buffer SceneParams {{\n    vec4 scene_params[];\n}};\n"
    );
    let globals_at = g.len();
    g.push_str(SITE_PRELUDE);
    g.push_str(
        "// Primitive evaluations and bound tests of this invocation (--stats).\n\
         uint primitive_evals = 0u;\nuint bound_tests = 0u;\nuint skip_count = 0u;\nuint coherent_skips = 0u;\n\n",
    );
    g.push_str(BOUND_PRELUDE);
    if body.used.contains("sd_height_field") {
        g.push_str(height_field::GLSL_DECLARATIONS);
    }
    g.push_str(&fn_text);
    let mut leaves = Vec::new();
    lowered.root.visit(&mut |n| {
        if let Op::Glsl(g) = &n.op {
            leaves.push(g.as_ref().clone());
        }
    });
    let authored = glsl::authored_functions(&leaves)?;
    for (f, ..) in &authored {
        let _ = writeln!(g, "float {f}(vec3 p); // the scene author's, at the end\n");
    }
    let tables = body.tables.unwrap_or_default();
    if !tables.unions.is_empty() {
        g.push_str(TABLE_PRELUDE);
        for (i, s) in tables.shapes.iter().enumerate() {
            let _ = writeln!(g, "float table_shape_{i}(vec3 p, uint base, inout int m) {{\n{s}}}\n");
        }
        for f in &tables.functions {
            g.push_str(f);
            g.push('\n');
        }
    }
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
    g.push_str(&material_of(m));
    g.push_str("Material scene_material(vec3 p) {\n    return scene_material_of(material_id(p));\n}\n");
    let analytic = analytic_glsl(&lowered.root);
    if let Some(a) = &analytic {
        g.push('\n');
        g.push_str(a);
    }
    let globals = param_globals(&g);
    g.insert_str(globals_at, &globals);
    // The authors' sources last, each under a #line naming its file, so the
    // compiler's messages point into it.
    for (_, source, file) in &authored {
        let name = if file.is_empty() { "glsl node" } else { file.as_str() };
        let _ = write!(g, "\n#line 1 \"{}\"\n{source}\n", name.replace(['"', '\\'], "_"));
    }
    Ok(Generated { glsl: g, functions, param_count, analytic: analytic.is_some() })
}
