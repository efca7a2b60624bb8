//! Scene → text, in the format `parse` reads: `parse(to_text(s)) == s`.

use std::fmt::{self, Write as _};

use super::expr::{fmt_num, Expr};
use super::fields::Field;
use super::model::{Kind, MatrixOp, Node, Param, Scene};

struct Num(f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt_num(f, self.0)
    }
}

fn nums(v: &[f64]) -> String {
    format!("({})", v.iter().map(|x| Num(*x).to_string()).collect::<Vec<_>>().join(", "))
}

fn expr(e: &Expr) -> String {
    match e {
        Expr::Num(v) => Num(*v).to_string(),
        e => e.to_string(),
    }
}

fn params(v: &[Param]) -> String {
    format!("({})", v.iter().map(|p| expr(&p.expr)).collect::<Vec<_>>().join(", "))
}

/// A table-driven node's fields, ` name=value` each in table order.
fn table_fields(out: &mut String, fields: &[Field], args: &[Param]) {
    let mut at = 0;
    for f in fields {
        let v = &args[at..at + f.len];
        let text = if f.len == 1 { expr(&v[0].expr) } else { params(v) };
        let _ = write!(out, " {}={text}", f.name);
        at += f.len;
    }
}

fn node(out: &mut String, n: &Node, depth: usize) {
    let pad = "    ".repeat(depth);
    let _ = write!(out, "{pad}{}", n.kind_name());
    let mut block: Vec<&Node> = Vec::new();
    let mut steps: Vec<String> = Vec::new();
    match &n.kind {
        Kind::Shape(shape) => table_fields(out, shape.kind.def().fields, &shape.args),
        Kind::HeightField { image, function, size, height, .. } => {
            match function {
                Some((f, [n, m])) => {
                    let _ = write!(out, " function={} samples=({n}, {m})", expr(f));
                }
                None => {
                    let _ = write!(out, " image=\"{image}\"");
                }
            }
            let _ = write!(out, " size={} height={}", params(size), expr(&height.expr));
        }
        Kind::Glsl { file, function, bounds, lipschitz, .. } => {
            let _ = write!(
                out,
                " file=\"{file}\" function={function} bounds={} lipschitz={}",
                params(&bounds[..]),
                expr(&lipschitz.expr)
            );
        }
        Kind::Blend { kind, args, children } => {
            table_fields(out, kind.def().fields, args);
            block.extend(children);
        }
        Kind::Warp { kind, args, child } => {
            table_fields(out, kind.def().fields, args);
            block.push(child);
        }
        Kind::Matrix { ops, child } => {
            for op in ops {
                steps.push(match op {
                    MatrixOp::Scale(v) => format!("scale by={}", params(v)),
                    MatrixOp::Rotate { axis, angle } => {
                        format!("rotate axis={} angle={}", params(axis), expr(&angle.expr))
                    }
                    MatrixOp::Translate(v) => format!("translate by={}", params(v)),
                    MatrixOp::Rows(m) => format!("rows m={}", params(&m[..])),
                });
            }
            block.push(child);
        }
        Kind::Repeat { period, options, child } => {
            let _ = write!(out, " period={}", params(period));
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
            block.push(child);
        }
    }
    if let Some(m) = &n.material {
        let _ = write!(out, " material={m}");
    }
    if block.is_empty() {
        out.push('\n');
        return;
    }
    out.push_str(" {\n");
    for s in steps {
        let _ = writeln!(out, "{pad}    {s}");
    }
    for c in block {
        node(out, c, depth + 1);
    }
    let _ = writeln!(out, "{pad}}}");
}

/// The scene as text.
#[must_use]
pub fn to_text(scene: &Scene) -> String {
    let mut out = String::new();
    for p in &scene.params {
        let bound =
            |key: &str, v: f64| if v.is_finite() { format!(" {key}={}", Num(v)) } else { String::new() };
        let _ = writeln!(
            out,
            "param name={} value={}{}{}",
            p.name,
            Num(p.value),
            bound("min", p.min),
            bound("max", p.max)
        );
    }
    let c = &scene.camera;
    let _ = writeln!(
        out,
        "camera eye={} look_at={} up={} fov={}",
        nums(&c.eye),
        nums(&c.look_at),
        nums(&c.up),
        Num(c.fov)
    );
    for l in &scene.lights {
        let _ = writeln!(
            out,
            "light {}={} color={} intensity={} shadow_k={}",
            if l.directional { "direction" } else { "position" },
            nums(&l.position),
            nums(&l.color),
            Num(l.intensity),
            Num(l.shadow_k)
        );
    }
    for m in &scene.materials {
        let _ =
            writeln!(out, "material name={} color={} specular={}", m.name, nums(&m.color), Num(m.specular));
    }
    let _ = writeln!(out, "sky color={}", nums(&scene.sky));
    let _ = writeln!(out, "ambient color={}", nums(&scene.ambient));
    if let Some(f) = &scene.fog {
        let _ = writeln!(out, "fog color={} density={}", nums(&f.color), Num(f.density));
    }
    if let Some(d) = scene.max_dist {
        let _ = writeln!(out, "far distance={}", Num(d));
    }
    node(&mut out, &scene.root, 0);
    out
}
