//! Scene → text, in the format `parse` reads: `parse(to_text(s)) == s`.

use std::fmt::Write as _;

use super::fields::Field;
use super::kinds::{glsl, height_field, matrix, repeat};
use super::model::{Kind, Node, Param, Scene};
use super::param::{expr_text as expr, params_text as params, Num};

fn nums(v: &[f64]) -> String {
    format!("({})", v.iter().map(|x| Num(*x).to_string()).collect::<Vec<_>>().join(", "))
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
        Kind::HeightField(h) => height_field::write(out, h),
        Kind::Glsl(g) => glsl::write(out, g),
        Kind::Blend { kind, args, children } => {
            table_fields(out, kind.def().fields, args);
            block.extend(children);
        }
        Kind::Warp { kind, args, child } => {
            table_fields(out, kind.def().fields, args);
            block.push(child);
        }
        Kind::Matrix { ops, child } => {
            steps = matrix::steps(ops);
            block.push(child);
        }
        Kind::Repeat { period, options, child } => {
            repeat::write(out, period, options);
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
