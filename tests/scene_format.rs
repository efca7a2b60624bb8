//! The scene text format: round trips, the builder, and an error with
//! file:line:col for every kind of bad input.

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use glam::DVec3;
use glam::{vec2, vec3, Vec3};
use marcher::scene::builder::*;
use marcher::scene::{eval, lower, parse, to_text, Expr, MatrixOp, Param, RepeatOptions, Scene};

#[test]
fn every_bundled_scene_round_trips() {
    for info in marcher::render::bundled_scenes() {
        let text = marcher::shaders::BUNDLED.iter().find(|b| b.0 == info.name).expect("bundled").3;
        let scene = parse(text, info.path).expect("bundled scenes parse");
        let written = to_text(&scene);
        let again = parse(&written, "written").unwrap_or_else(|e| panic!("{e}\n{written}"));
        assert_eq!(again, scene, "{} does not round-trip:\n{written}", info.name);
        assert_eq!(to_text(&again), written, "{}: writing is not stable", info.name);
    }
}

#[test]
fn a_builder_scene_with_every_item_round_trips() {
    let angle = -(Expr::time().sin() * std::f64::consts::FRAC_PI_4);
    let shape = sphere(1.0)
        .translate(vec3(0.0, 3.0, 0.0))
        .smooth_union(cube(Vec3::ONE), 0.3)
        .union(torus(1.0, 0.25).rotate(Vec3::X, angle.clone()))
        .union(cylinder(vec2(0.5, -0.5), 0.2).intersection(plane(Vec3::Y, -2.0)))
        .union(cube(Vec3::splat(0.5)).difference(sphere(0.6)).scale(1.5))
        .union(sphere(0.4).pow_blend(sphere(0.3).translate(Vec3::X * 0.5), 8.0))
        .union(cube(vec3(1.0, 2.0, 1.0)).twist(Expr::time().sin(), 2.5).material("red"))
        .union(cube(Vec3::ONE).repeat(vec3(4.0, 0.0, 4.0)))
        .union(sphere(1.0).matrix(vec![
            MatrixOp::Scale([2.0.into(), 1.0.into(), 1.0.into()]),
            MatrixOp::Rotate { axis: [0.0.into(), 0.0.into(), 1.0.into()], angle: Param::from(angle) },
            MatrixOp::Translate([3.0.into(), 3.0.into(), 3.0.into()]),
        ]))
        .union(sphere(0.5).transform(glam::Mat4::from_translation(vec3(1.0, 2.0, 3.0))))
        .union(cube(vec3(1.0, 0.25, 0.5)).bend(0.4))
        .union(capsule(1.5, 0.25).union(round_box(vec3(0.5, 0.25, 0.75), 0.125)))
        .union(ellipsoid(vec3(1.0, 0.5, 0.25)))
        .union(
            capped_cylinder(1.5, 0.5).union(octahedron(0.75)).union(box_frame(vec3(1.0, 0.5, 0.75), 0.125)),
        )
        .union(capped_cone(1.0, 0.5, 0.25).union(round_cone(1.0, 0.5, 0.25)).union(hex_prism(0.5, 1.0)))
        .union(tri_prism(0.5, 1.0).union(capped_torus(1.0, 0.25, 2.0)).union(link(0.5, 0.5, 0.125)))
        .union(solid_angle(0.75, 1.0))
        .union(cube(Vec3::ONE).rotate_euler(vec3(0.5, 0.25, 1.0)).scale_xyz(vec3(2.0, 1.0, 0.5)))
        .union(sphere(0.5).translate(Vec3::X).mirror(vec3(1.0, 0.0, 0.0), 0.25).round(0.125))
        .union(torus(1.0, 0.25).onion(0.0625).elongate(vec3(0.5, 0.0, 0.25)))
        .union(sphere(0.5).translate(Vec3::X * 2.0).polar(6))
        .union(sphere(0.5).repeat_with(
            vec3(2.0, 0.0, 3.0),
            RepeatOptions {
                count: [3, 0, 0],
                materials: vec!["red".into(), "default".into()],
                sizes: [0.5, 1.0],
            },
        ))
        .union(sphere(1.0).smooth_intersection(cube(Vec3::ONE), 0.25))
        .union(cube(Vec3::ONE).smooth_difference(sphere(1.2), 0.25).exp_smooth_union(sphere(0.5), 0.5));
    let scene = Scene::new(shape)
        .with_material("red", [0.9, 0.1, 0.1], 0.5)
        .with_directional_light([0.3, 1.0, -0.2], 0.7, 24.0)
        .with_fog([0.6, 0.7, 0.8], 0.03)
        .with_max_dist(42.5);
    let text = to_text(&scene);
    assert!(text.contains("far distance=42.5"), "{text}");
    let parsed = parse(&text, "built").unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(parsed, scene, "{text}");
}

#[test]
fn expressions_parse_with_precedence_and_print_back() {
    let scene = parse("twist rate=1 + 2 * sin(time) / -(3 - pi) { sphere radius=1 }", "e").expect("parse");
    let marcher::scene::Kind::Warp { kind: marcher::scene::WarpKind::Twist, args, .. } = &scene.root.kind
    else {
        panic!("not a twist")
    };
    let rate = &args[0];
    let t = 0.4_f64;
    let expected = 1.0 + 2.0 * t.sin() / -(3.0 - std::f64::consts::PI);
    assert!((rate.at(t) - expected).abs() < 1e-15);
    let printed = rate.expr.to_string();
    let reparsed = parse(&format!("twist rate={printed} {{ sphere radius=1 }}"), "e").expect("reparse");
    assert_eq!(reparsed, scene, "{printed}");
}

/// `-` is never part of a name: written without spaces, `time-1` is time − 1.
#[test]
fn a_minus_without_spaces_is_a_minus() {
    let tight = parse("translate by=(time-1, 2*time-pi, -1) { sphere radius=1 }", "e").expect("parse");
    let spaced = parse("translate by=(time - 1, 2 * time - pi, -1) { sphere radius=1 }", "e").expect("parse");
    assert_eq!(tight, spaced);
    let marcher::scene::Kind::Warp { kind: marcher::scene::WarpKind::Translate, args: by, .. } =
        &tight.root.kind
    else {
        panic!("not a translate")
    };
    assert!(
        (by[0].at(3.0) - 2.0).abs() < 1e-15 && (by[1].at(2.0) - (4.0 - std::f64::consts::PI)).abs() < 1e-15
    );
}

/// GLSL's scalar functions, in its argument order (and `deg`, `atan2(y, x)`),
/// evaluate on the host as GLSL defines them, at the frame's time, and
/// `to_text` writes each back so that it parses to the same scene.
#[test]
fn expressions_call_glsl_functions() {
    use std::f64::consts::PI;
    let cases = [
        ("min(2, time)", 3.0, 2.0),
        ("max(2, time)", 3.0, 3.0),
        ("clamp(time, 0, 1)", 3.0, 1.0),
        ("mix(1, 3, 0.25)", 0.0, 1.5),
        ("smoothstep(0, 2, time)", 1.0, 0.5),
        ("smoothstep(0, 2, time)", 3.0, 1.0),
        ("pow(2, 10)", 0.0, 1024.0),
        ("mod(-1, 3)", 0.0, 2.0),
        ("fract(-0.25)", 0.0, 0.75),
        ("floor(-0.5) + ceil(0.5)", 0.0, 0.0),
        ("exp(1) * log(2)", 0.0, std::f64::consts::E * std::f64::consts::LN_2),
        ("tan(pi / 4)", 0.0, 1.0),
        ("atan(1) * 4", 0.0, PI),
        ("atan2(1, 0)", 0.0, PI / 2.0),
        ("deg(180)", 0.0, PI),
        ("sqrt(abs(-4)) + sin(0) + cos(0)", 0.0, 3.0),
        ("step(1, time)", 0.5, 0.0),
        ("step(1, time)", 1.0, 1.0),
        ("sign(time - 2) * 3", 1.0, -3.0),
        ("mix(0, 5, step(2, time))", 3.0, 5.0),
    ];
    for (text, time, want) in cases {
        let scene = parse(&format!("translate by=({text}, 0, 0) {{ sphere radius=1 }}"), "f").expect(text);
        let marcher::scene::Kind::Warp { kind: marcher::scene::WarpKind::Translate, args: by, .. } =
            &scene.root.kind
        else {
            panic!("not a translate")
        };
        let got = by[0].at(time);
        assert!((got - want).abs() < 1e-12, "{text} at time {time}: {got}, not {want}");
        let written = to_text(&scene);
        assert_eq!(parse(&written, "w").expect(&written), scene, "{text} does not round-trip: {written}");
    }
    // A function's name alone is a name (a material may be called floor).
    parse("material name=floor color=(1, 1, 1)\nsphere radius=1 material=floor", "f").expect("a name");
}

/// `let` names a number, an expression of time or a vector for the rest of
/// its block: the scene is the one with the values written out.
#[test]
fn let_names_a_value_for_the_rest_of_its_block() {
    let with = parse(
        "let r = 0.5\nlet up = (0, 1, 0)\nunion {\n  plane normal=up\n  let s = 2 * r + time\n  \
         translate by=(s, r, 0) { sphere radius=r }\n}\nsphere radius=r",
        "let",
    )
    .expect("parse");
    let without = parse(
        "union {\n  plane normal=(0, 1, 0)\n  translate by=(2 * 0.5 + time, 0.5, 0) { sphere radius=0.5 }\n}\n\
         sphere radius=0.5",
        "plain",
    )
    .expect("parse");
    assert_eq!(with.root, without.root);
    // Out of its block the name means nothing.
    let err = parse("union {\n  let t = 2\n  sphere radius=t\n}\nsphere radius=t", "f").unwrap_err();
    assert_eq!(err.to_string(), "f:5:15: radius needs a number, found the name \"t\"");
    // The scene-format page's example of it parses.
    let page = include_str!("../docs/scene-format.md");
    let start = page.find("```text\nlet r = 0.5").expect("the let example") + "```text\n".len();
    parse(&page[start..start + page[start..].find("```").expect("end")], "page")
        .expect("the page's let example");
    // An inner let hides an outer one.
    let inner = parse("let r = 1\nunion { let r = 2\n sphere radius=r }", "f").expect("parse");
    let two = parse("union { sphere radius=2 }", "f").expect("parse");
    assert_eq!(inner.root, two.root);
}

#[test]
fn params_name_a_number_that_overrides_set_within_its_range() {
    use marcher::scene::parse_with;
    let text = "param name=r value=0.5 min=0.1 max=2\nparam name=k value=3\nsphere radius=r * 2\n\
                translate by=(k, 0, 0) { sphere radius=r }";
    let plain = parse(text, "p").expect("parse");
    let same =
        parse("sphere radius=0.5 * 2\ntranslate by=(3, 0, 0) { sphere radius=0.5 }", "q").expect("parse");
    let distance = |s: &Scene, p: DVec3| eval::distance(&lower(s, 0.0, "s").expect("lower").root, p);
    for p in [DVec3::ZERO, DVec3::new(3.0, 0.2, 0.1), DVec3::new(-2.0, 1.0, 4.0)] {
        assert_eq!(distance(&plain, p), distance(&same, p), "the values stand where the names were, at {p}");
    }
    assert_eq!(plain.params.len(), 2);
    assert_eq!((plain.params[1].min, plain.params[1].max), (f64::NEG_INFINITY, f64::INFINITY));
    // A param in a shape's number is compiled in; in a transform's it reaches the
    // shader as a frame value, as time does: a new value there compiles nothing.
    let library = marcher::render::scenes::library();
    let glsl = |s: &Scene| marcher::scene::glsl_for(s, "p", "p", &library).expect("glsl").glsl;
    let with = |r: f64, k: f64| parse_with(text, "p", &[("r".into(), r), ("k".into(), k)]).expect("override");
    assert_eq!(glsl(&with(0.5, 3.0)), glsl(&with(0.5, -1.0)), "k moves a translate: the same shader");
    assert_ne!(glsl(&with(0.5, 3.0)), glsl(&with(0.7, 3.0)), "r sizes a sphere: another shader");
    let params = |s: &Scene| lower(s, 0.0, "p").expect("lower").params;
    assert_ne!(params(&with(0.5, 3.0)), params(&with(0.5, -1.0)), "k's value is a frame value");
    // An override takes the param's place; the written scene keeps the params.
    let over = parse_with(text, "p", &[("r".into(), 0.8)]).expect("override");
    let moved =
        parse("sphere radius=0.8 * 2\ntranslate by=(3, 0, 0) { sphere radius=0.8 }", "q").expect("parse");
    assert_eq!(distance(&over, DVec3::new(3.0, 0.5, 0.0)), distance(&moved, DVec3::new(3.0, 0.5, 0.0)));
    let written = to_text(&over);
    assert!(written.starts_with("param name=r value=0.8 min=0.1 max=2\nparam name=k value=3\n"), "{written}");
    assert!(written.contains("translate by=(k, 0, 0)"), "{written}");
    assert_eq!(parse(&written, "w").expect("written back"), over);
    // The scene-format page's example of it parses, and takes an override.
    let page = include_str!("../docs/scene-format.md");
    let start = page.find("```text\nparam name=radius").expect("the param example") + "```text\n".len();
    let example = &page[start..start + page[start..].find("```").expect("end")];
    assert_eq!(parse_with(example, "page", &[("radius".into(), 0.8)]).expect("example").params[0].value, 0.8);
    // Refusals, each at the param.
    let err = |text: &str, overrides: &[(String, f64)]| {
        parse_with(text, "p.scene", overrides).unwrap_err().to_string()
    };
    assert_eq!(err(text, &[("r".into(), 3.0)]), "p.scene:1:1: -D r=3 lies outside the param's range 0.1..=2");
    for (bad, says) in [
        ("param name=r value=5 min=0 max=2", "p.scene:1:20: param r's value 5 lies outside 0..=2"),
        ("param name=r value=time", "p.scene:1:20: param's value must be a constant, not a function of time"),
        ("param name=r", "p.scene:1:1: param r needs a value="),
        ("param value=1", "p.scene:1:1: param needs a name="),
        ("param name=r value=1 mx=2", "p.scene:1:22: param has no field \"mx\"; did you mean \"max\"?"),
        ("param name=r value=1 min=2 max=1", "p.scene:1:1: param r's min 2 is above its max 1"),
        ("param name=r value=1\nparam name=r value=2", "p.scene:2:1: a second param r (the first is at 1:1)"),
        ("param name=sin value=1", "p.scene:1:1: param cannot rename \"sin\""),
        ("union {\n  param name=r value=1\n}", "p.scene:2:3: param belongs at the top level of the file"),
    ] {
        let msg = err(bad, &[]);
        assert!(msg.starts_with(says), "{bad:?}: {msg}");
    }
}

#[test]
fn parts_are_defined_once_and_used_with_checked_arguments() {
    let used = parse(
        "def pillar(h, r) {\n  translate by=(0, h / 2, 0) { capped_cylinder height=h radius=r }\n}\n\
         union {\n  use pillar h=2 r=0.3\n  for i in 1..3 { use pillar h=i r=0.1 * i }\n}",
        "parts",
    )
    .expect("parse");
    let written = parse(
        "union {\n  translate by=(0, 2 / 2, 0) { capped_cylinder height=2 radius=0.3 }\n\
         translate by=(0, 1 / 2, 0) { capped_cylinder height=1 radius=0.1 * 1 }\n\
         translate by=(0, 2 / 2, 0) { capped_cylinder height=2 radius=0.1 * 2 }\n}",
        "plain",
    )
    .expect("parse");
    assert_eq!(used.root, written.root);
    let err = |text: &str| parse(text, "p.scene").unwrap_err().to_string();
    let part = "def p(h, r) { translate by=(0, h, 0) { sphere radius=r } }\n";
    for (bad, says) in [
        ("use p h=1", "p.scene:1:5: no part named \"p\""),
        (&format!("{part}use q h=1 r=1"), "p.scene:2:5: no part named \"q\"; did you mean \"p\"?"),
        (&format!("{part}use p h=1"), "p.scene:2:5: use p needs r="),
        (
            &format!("{part}use p h=1 r=1 rr=2"),
            "p.scene:2:15: part p has no argument \"rr\"; did you mean \"r\"?",
        ),
        (&format!("{part}use p h=1 r=1 {{ sphere radius=1 }}"), "p.scene:2:5: use p takes no block"),
        (&format!("{part}use p h=1 r=-1"), "p.scene:1:54: radius must be > 0, found -1"),
        (&format!("{part}{part}"), "p.scene:2:1: a second part p (the first is at 1:1)"),
        ("def p(h, h) { }", "p.scene:1:10: def p names the argument h twice"),
        ("for i in 0..2 { def q() { } }", "p.scene:1:17: def belongs at the top level of the file"),
        ("def p(h) { sphere radius=h", "p.scene:1:27: missing '}': the file ends inside a block"),
        ("def p(h) {\n  sphere radius=h +\n}", "p.scene:2:20: expected a number or expression"),
        ("def a(x) { use b x=x }\ndef b(x) { use a x=x }\nuse a x=1", "part a uses itself (a → b → a)"),
    ] {
        let msg = err(bad);
        assert!(msg.contains(says), "{bad:?}: {msg}");
        assert_eq!(msg.lines().count(), 1, "{msg}");
    }
    // A part's check reads a loop's block once, not its passes: only a use
    // makes the items, and is held to the limit.
    let big = "def d() { for j in 0..200000 { sphere radius=1 } }\nsphere radius=1\n";
    parse(big, "p").expect("an unused part with a big loop");
    assert!(err(&format!("{big}use d")).contains("run past 100000 passes and items"));
    // A part may use one defined further on.
    parse("def p() { use q }\ndef q() { sphere radius=1 }\nuse p", "p").expect("a later part");
    // Parts that double at each level stop at the item limit, at the use.
    let doubling: String = std::iter::once("def a0() { sphere radius=1 }\n".to_owned())
        .chain((1..=20).map(|i| format!("def a{i}() {{ use a{j}\n use a{j} }}\n", j = i - 1)))
        .chain(["use a20\n".to_owned()])
        .collect();
    assert!(
        err(&doubling).contains("loops, parts and includes run past 100000 passes and items"),
        "{}",
        err(&doubling)
    );
    // A chain of parts deeper than the nesting limit is refused, not a stack overflow.
    let chain: String = std::iter::once("def a0() { sphere radius=1 }\n".to_owned())
        .chain((1..=70).map(|i| format!("def a{i}() {{ use a{} }}\n", i - 1)))
        .chain(["use a70\n".to_owned()])
        .collect();
    assert!(err(&chain).contains("parts and includes nest deeper than 64 levels"), "{}", err(&chain));
}

#[test]
fn includes_read_files_relative_to_the_includer_and_refuse_cycles() {
    let dir = marcher::testing::TempDir::new("include");
    std::fs::create_dir_all(dir.join("lib")).unwrap();
    std::fs::write(dir.join("lib/parts.scene"), "let gap = 2\ndef ball(r) { sphere radius=r }\n").unwrap();
    std::fs::write(
        dir.join("main.scene"),
        "include \"lib/parts.scene\"\ntranslate by=(gap, 0, 0) { use ball r=0.5 }\n",
    )
    .unwrap();
    let read = |name: &str| {
        let path = dir.join(name);
        parse(&std::fs::read_to_string(&path).unwrap(), &path.display().to_string())
    };
    let main = read("main.scene").expect("include");
    let plain = parse("translate by=(2, 0, 0) { sphere radius=0.5 }", "p").expect("parse");
    assert_eq!(main.root, plain.root);
    assert_eq!(main.included.0, [std::fs::canonicalize(dir.join("lib/parts.scene")).unwrap()]);
    // An error in the included file names it, with its own line and column.
    std::fs::write(dir.join("lib/bad.scene"), "\ndef ball(r) { sphere radius=-r }\n").unwrap();
    std::fs::write(dir.join("bad.scene"), "include \"lib/bad.scene\"\nuse ball r=1\n").unwrap();
    let msg = read("bad.scene").unwrap_err().to_string();
    let inner = std::fs::canonicalize(dir.join("lib/bad.scene")).unwrap();
    assert_eq!(msg, format!("{}:2:29: radius must be > 0, found -1", inner.display()));
    // Cycles, missing files and includes in a block are refused at the include.
    std::fs::write(dir.join("a.scene"), "include \"b.scene\"\n").unwrap();
    std::fs::write(dir.join("b.scene"), "sphere radius=1\ninclude \"a.scene\"\n").unwrap();
    let msg = read("a.scene").unwrap_err().to_string();
    assert!(msg.contains("b.scene:2:9: include cycle: "), "{msg}");
    assert!(msg.contains("a.scene → ") && msg.contains("b.scene → "), "{msg}");
    std::fs::write(dir.join("missing.scene"), "sphere radius=1\ninclude \"nope.scene\"\n").unwrap();
    let msg = read("missing.scene").unwrap_err().to_string();
    assert!(msg.contains("missing.scene:2:9: cannot read the included file \"nope.scene\""), "{msg}");
    std::fs::write(dir.join("nested.scene"), "union {\n  include \"lib/parts.scene\"\n}\n").unwrap();
    let msg = read("nested.scene").unwrap_err().to_string();
    assert!(msg.contains("nested.scene:2:3: include belongs at the top level"), "{msg}");
}

/// `for i in A..B { … }` repeats its block's items for each whole number from
/// A to B − 1, with `i` that number, in order; loops nest, and an empty range
/// makes nothing.
#[test]
fn for_loops_repeat_their_items() {
    let looped = parse(
        "union {\n  for j in 0..3 {\n    for i in 0..2 { translate by=(i * 1.5, 0, -j) { sphere radius=0.5 } }\n  }\n  \
         for k in 2..2 { box half=(1, 1, 1) }\n}",
        "loop",
    )
    .expect("parse");
    let mut written = String::from("union {\n");
    for j in 0..3 {
        for i in 0..2 {
            written += &format!("  translate by=({}, 0, -{j}) {{ sphere radius=0.5 }}\n", f64::from(i) * 1.5);
        }
    }
    written += "}";
    let plain = parse(&written, "plain").expect("parse");
    // The same shapes in the same order (the loop's numbers stay expressions
    // such as `1 * 1.5`, so the trees are compared by what they compute).
    let (a, b) = (lower(&looped, 0.0, "loop").expect("lower"), lower(&plain, 0.0, "plain").expect("lower"));
    assert_eq!(a.root.children.len(), 6);
    // The scene-format page's example of loops parses.
    let page = include_str!("../docs/scene-format.md");
    let start =
        page.find("```text\nunion {\n    plane normal=(0, 1, 0)\n    for j").expect("the example") + 8;
    let example =
        parse(&page[start..start + page[start..].find("```").expect("end")], "page").expect("parses");
    let marcher::scene::Kind::Blend { kind: marcher::scene::BlendKind::Union, children, .. } =
        &example.root.kind
    else {
        panic!("not a union")
    };
    assert_eq!(children.len(), 1 + 4 * 6);
    assert_eq!(a.root.children.len(), b.root.children.len());
    for (x, y) in a.root.children.iter().zip(&b.root.children) {
        assert_eq!((x.name, x.bounds), (y.name, y.bounds));
    }
    for p in [DVec3::ZERO, DVec3::new(1.5, 0.2, -1.0), DVec3::new(-3.0, 1.0, 4.0)] {
        assert_eq!(eval::distance(&a.root, p).to_bits(), eval::distance(&b.root, p).to_bits());
    }
}

/// What `let` and `for` could multiply is bounded and refused where it
/// overflows: a name doubled by each of 40 lets, a loop over an empty block
/// run 10^10 times, and lets that nest parentheses past the expression limit.
#[test]
fn let_and_for_are_bounded() {
    let doubling = String::from("let a0 = time\n")
        + &(0..40).map(|i| format!("let a{} = a{i} + a{i}\n", i + 1)).collect::<String>();
    let err = parse(&format!("{doubling}sphere radius=1 + a40 * 0"), "f").unwrap_err().to_string();
    assert!(err.contains("let names put more than 1000000 terms in place"), "{err}");
    let err = parse("for i in 0..100000 { for j in 0..100000 { } }", "f").unwrap_err().to_string();
    assert_eq!(err, "f:1:1: loops, parts and includes run past 100000 passes and items");
    let nesting = String::from("let a0 = 1\n")
        + &(0..200)
            .map(|i| format!("let a{} = ((((((a{i} * 1 * 1 * 1 * 1 * 1 * 1))))))\n", i + 1))
            .collect::<String>();
    let err = parse(&format!("{nesting}sphere radius=a200"), "f").unwrap_err().to_string();
    assert!(err.contains("an expression nests deeper than 1000 levels"), "{err}");
}

/// (scene text, "line:col", words the message must contain)
const BAD: &[(&str, &str, &str)] = &[
    // A slip of the keyboard gets the name it was meant to be; another word
    // gets the list.
    ("spheer radius=1", "1:1", "unknown node \"spheer\"; did you mean \"sphere\"?"),
    ("blob radius=1", "1:1", "unknown node \"blob\" (known: sphere, box,"),
    ("sphere raduis=1", "1:8", "sphere has no field \"raduis\"; did you mean \"radius\"?"),
    (
        "rotate axis=(0, 1, 0) angle=tme { sphere radius=1 }",
        "1:29",
        "found the name \"tme\"; did you mean \"time\"?",
    ),
    (
        "translate by=(sine(time), 0, 0) { sphere radius=1 }",
        "1:15",
        "unknown name \"sine\"; did you mean \"sin\"?",
    ),
    ("translate by=(min(time), 0, 0) { sphere radius=1 }", "1:23", "min takes 2 arguments, not 1"),
    ("let sin = 2", "1:5", "let cannot rename \"sin\""),
    ("for i in 0..time { sphere radius=1 }", "1:13", "the loop's end must be a constant whole number"),
    (
        "for i in 0..2.5 { sphere radius=1 }",
        "1:13",
        "the loop's end must be a constant whole number, found 2.5",
    ),
    ("for i 0..2 { sphere radius=1 }", "1:7", "expected `in` after for i"),
    ("for i in 0 2 { sphere radius=1 }", "1:12", "expected '..' in for i in A..B"),
    (
        "for i in 0..1000000 { sphere radius=1 }",
        "1:1",
        "loops, parts and includes run past 100000 passes and items",
    ),
    ("for i in 0..2 { sphere radius=-i }", "1:31", "radius must be > 0, found -0"),
    ("let c = red", "1:9", "let c needs a number, an expression or a vector"),
    ("let c 1", "1:7", "expected '=' after let c"),
    ("let v = (1, 2, 3)\nsphere radius=v * 2", "2:17", "v is a vector: '*' takes numbers"),
    ("let v = (1, 2, 3)\ntranslate by=(v, 0, 0) { sphere radius=1 }", "2:15", "v is a vector"),
    (
        "translate by=(clamp(time, 0, 1, 2), 0, 0) { sphere radius=1 }",
        "1:34",
        "clamp takes 3 arguments, not 4",
    ),
    // A name holds no `-`.
    ("material name=dark-red", "1:19", "found '-'"),
    ("sphere", "1:1", "needs the field \"radius\""),
    ("sphere radius=1 colour=2", "1:17", "no field \"colour\" (fields: radius, material)"),
    ("sphere radius=-1", "1:15", "radius must be > 0"),
    ("sphere radius=0", "1:15", "radius must be > 0"),
    ("union {\n  sphere radius=1\n  torus major=1 minor=-0.2\n}", "3:23", "minor radius must be > 0"),
    ("sphere radius=nan", "1:15", "found the name \"nan\""),
    ("sphere radius=1e999", "1:15", "not a finite number"),
    ("sphere radius=1/0", "1:15", "not a finite number"),
    ("capsule height=-1 radius=0.5", "1:16", "height must be ≥ 0"),
    ("capsule height=1", "1:1", "needs the field \"radius\""),
    ("round_box half=(0.3, 1, 1) radius=0.5", "1:35", "more than the smallest half-extent 0.3"),
    ("round_box half=(0.3, 1, 1) radius=-0.1", "1:35", "rounding radius must be ≥ 0"),
    ("ellipsoid radii=(1, 0, 1)", "1:17", "each semi-axis must be > 0"),
    ("capped_cylinder height=0 radius=1", "1:24", "height must be > 0"),
    ("octahedron size=-1", "1:17", "size must be > 0"),
    (
        "box_frame half=(1, 0.2, 1) width=0.5",
        "1:34",
        "bar width 0.5 is more than the smallest half-extent 0.2",
    ),
    ("capped_cone height=1 bottom=0 top=0", "1:35", "the bottom and top radii cannot both be 0"),
    (
        "round_cone height=0.2 bottom=0.5 top=0.1",
        "1:19",
        "height 0.2 must exceed the difference of the radii 0.4",
    ),
    ("hex_prism radius=0 height=1", "1:18", "radius must be > 0"),
    ("tri_prism radius=1 height=-1", "1:27", "height must be > 0"),
    ("capped_torus major=1 minor=0.2 angle=4", "1:38", "angle must be > 0 and ≤ π"),
    ("solid_angle angle=3.2 radius=1", "1:19", "angle must be > 0 and < π"),
    ("link length=-1 major=1 minor=0.1", "1:13", "length must be ≥ 0"),
    ("scale factor=(1, 0, 1) { sphere radius=1 }", "1:14", "each scale factor must be > 0"),
    ("mirror normal=(0, 0, 0) { sphere radius=1 }", "1:15", "the mirror's normal must not be zero"),
    ("round radius=0 { sphere radius=1 }", "1:14", "radius must be > 0"),
    ("onion thickness=-1 { sphere radius=1 }", "1:17", "thickness must be > 0"),
    ("elongate by=(1, -1, 0) { sphere radius=1 }", "1:13", "each elongation must be ≥ 0"),
    ("polar count=2.5 { sphere radius=1 }", "1:13", "count must be a whole number from 2 to 4096, found 2.5"),
    ("polar count=1 { sphere radius=1 }", "1:13", "count must be a whole number from 2 to 4096, found 1"),
    ("polar count=6 { sphere radius=1 }", "1:1", "polar needs a bounded shape inside its sector of 60°"),
    (
        "polar count=6 { translate by=(2, 0, 0) { plane normal=(0, 1, 0) } }",
        "1:1",
        "polar needs a bounded shape",
    ),
    ("polar count=6", "1:1", "polar needs a block"),
    ("rotate euler=(1, 2) { sphere radius=1 }", "1:14", "euler needs 3 components"),
    (
        "repeat period=(2, 0, 2) count=(2.5, 0, 1) { sphere radius=0.5 }",
        "1:31",
        "each count must be a whole number",
    ),
    (
        "repeat period=(2, 0, 2) count=(1, 3, 1) { sphere radius=0.5 }",
        "1:31",
        "a count along y needs a period along it",
    ),
    (
        "repeat period=(2, 0, 2) sizes=(1, 0.5) { sphere radius=0.5 }",
        "1:31",
        "sizes needs 0 < smallest ≤ largest",
    ),
    (
        "repeat period=(2, 0, 2) materials=(1, 2) { sphere radius=0.5 }",
        "1:35",
        "materials needs a list of names",
    ),
    (
        "repeat period=(2, 0, 2) materials=(red, blue) { sphere radius=0.5 }",
        "1:1",
        "no material called \"red\"",
    ),
    ("repeat period=(2, 0, 2) sizes=(0.5, 3) { sphere radius=0.5 }", "1:15", "more than half the period"),
    ("height_field image=terrain size=(1, 1) height=1", "1:20", "image needs a file name in quotes"),
    ("height_field image=\"t.png\" size=(0, 1) height=1", "1:33", "each size must be > 0"),
    ("height_field image=\"t.png\" size=(1, 1)", "1:1", "needs the field \"height\""),
    ("height_field image=\"t.png", "1:20", "the string has no closing"),
    ("height_field size=(1, 1) height=1", "1:1", "needs \"image\" or \"function\""),
    (
        "height_field image=\"t.png\" function=x size=(1, 1) height=1",
        "1:28",
        "an image or a function, not both",
    ),
    ("height_field function=sqrt(x) size=(2, 2) height=1", "1:23", "the function is NaN at x = -1"),
    (
        "height_field function=x samples=(1, 9) size=(2, 2) height=1",
        "1:33",
        "samples must be whole numbers from 2",
    ),
    ("sphere radius=x", "1:15", "needs a number, found the name \"x\""),
    ("smooth_union k=0 { sphere radius=1 }", "1:16", "k must be > 0"),
    ("smooth_union k=-2 { sphere radius=1 }", "1:16", "k must be > 0"),
    ("exp_smooth_union k=0 { sphere radius=1 }", "1:20", "k must be > 0"),
    ("scale factor=0 { sphere radius=1 }", "1:14", "scale factor must be > 0"),
    ("union {\n}", "1:1", "union is empty"),
    ("union", "1:1", "needs a block"),
    ("difference { sphere radius=1 }", "1:1", "at least two shapes"),
    ("translate by=(1, 2) { sphere radius=1 }", "1:14", "needs 3 components"),
    ("translate by=(1, 2, 3) { sphere radius=1\n", "2:1", "missing '}'"),
    ("sphere radius=1 radius=2", "1:17", "\"radius\" twice"),
    ("sphere radius=(1 + 2", "1:21", "expected ')'"),
    ("sphere radius=1 material=gold", "1:1", "no material called \"gold\""),
    ("sphere radius=time", "1:15", "must be a constant"),
    ("plane normal=(0, 0, 0)", "1:14", "normal must not be zero"),
    ("repeat period=(1, 0, 1) { box half=(1, 1, 1) }", "1:15", "copies would overlap"),
    ("twist rate=1 { plane normal=(0, 1, 0) }", "1:1", "bounded around the y axis"),
    ("camera fov=190\nsphere radius=1", "1:12", "fov must lie"),
    ("# nothing here\n", "2:1", "no shape"),
    ("sphere radius=1 @", "1:17", "unexpected character '@'"),
    ("light position=(1, 2, 3) intensity=0\nsphere radius=1", "1:36", "intensity must be > 0"),
    ("matrix { scale by=(1, 0, 1)\n sphere radius=1 }", "1:19", "must not be zero"),
    ("light color=(1, 1, 1)\nsphere radius=1", "1:1", "either position= (a point light) or direction="),
    ("light direction=(0, 0, 0)\nsphere radius=1", "1:17", "direction must not be zero"),
    ("fog density=-1\nsphere radius=1", "1:13", "fog density must be > 0"),
    ("far distance=0\nsphere radius=1", "1:14", "far distance must be positive"),
    ("far distance=5\nfar distance=6\nsphere radius=1", "2:1", "a second far distance"),
    ("union {\nsphere radius=1\nfar distance=3\n}", "3:1", "belongs at the top level"),
    // Finite in f64, infinite as the GPU's f32: refused, not compiled to `inf`.
    ("sphere radius=1e40", "1:15", "beyond the GPU's 32-bit floats"),
    ("translate by=(0, -4e38, 0) { sphere radius=1 }", "1:14", "beyond the GPU's 32-bit floats"),
];

#[test]
fn every_bad_input_names_file_line_and_column() {
    for (text, at, words) in BAD {
        let scene = parse(text, "bad.scene");
        // Some problems show only once the scene is analysed (bounds, overlap).
        let err = match scene {
            Err(e) => e,
            Ok(s) => lower(&s, 0.0, "bad.scene").expect_err(&format!("{text:?} was accepted")),
        };
        let msg = err.to_string();
        assert!(msg.starts_with(&format!("bad.scene:{at}: ")), "{text:?}: {msg:?} is not at {at}");
        assert!(msg.contains(words), "{text:?}: {msg:?} lacks {words:?}");
        assert_eq!(msg.lines().count(), 1, "{msg:?} is not one line");
    }
}

/// `parse_all` goes on past a shape with a problem: each shape's first
/// problem, in file order, inside blocks too, and a problem outside the shapes
/// ends the list there; `snippet` shows the line with a caret under the word.
#[test]
fn parse_all_reports_each_shapes_problem_and_snippets_point_at_them() {
    let text = "camera eye=(0, 2, 5)\nunion {\n    sphere radius=-1\n    spere radius=1\n    \
                translate by=(1, 0, 0) { box half=(1, 0, 1) }\n    torus major=1 minor=0.2 materal=x\n}\n";
    let errors = marcher::scene::parse_all(text, "bad.scene").expect_err("four problems");
    let found: Vec<String> = errors.iter().map(ToString::to_string).collect();
    assert_eq!(
        found,
        [
            "bad.scene:3:19: radius must be > 0, found -1",
            "bad.scene:4:5: unknown node \"spere\"; did you mean \"sphere\"?",
            "bad.scene:5:39: each half-extent must be > 0, found 0",
            "bad.scene:6:29: torus has no field \"materal\"; did you mean \"material\"?",
        ]
    );
    // parse stops at the first, the same one.
    assert_eq!(parse(text, "bad.scene").expect_err("bad").to_string(), found[0]);
    assert_eq!(
        errors[1].snippet(text),
        "error: unknown node \"spere\"; did you mean \"sphere\"?\n --> bad.scene:4:5\n  |\n4 |     spere radius=1\n  |     ^^^^^\n"
    );
    // A problem outside the shapes (a second camera) ends the list; a good file has none.
    let later = "sphere radius=0\ncamera\ncamera\nsphere radius=0\n";
    let errors = marcher::scene::parse_all(later, "l.scene").expect_err("problems");
    assert_eq!(errors.iter().map(|e| e.span.line).collect::<Vec<_>>(), [1, 3]);
    assert!(marcher::scene::parse_all("sphere radius=1", "ok.scene").is_ok());
}

/// Every pass over a scene recurses through it: nesting past the parser's
/// limits is an error at the token that goes too deep, not a stack overflow,
/// and nesting up to them lowers.
#[test]
fn deep_nesting_is_refused_where_it_goes_too_deep() {
    use marcher::scene::parse::{MAX_BLOCK_DEPTH, MAX_EXPR_DEPTH};
    let blocks = |n: usize| format!("{}sphere radius=1{}", "union {".repeat(n), "}".repeat(n));
    let s = parse(&blocks(MAX_BLOCK_DEPTH), "deep").expect("the deepest blocks allowed parse");
    lower(&s, 0.0, "deep").expect("and lower");
    let msg = parse(&blocks(10_000), "deep").map(|_| ()).expect_err("10,000 blocks").to_string();
    let col = 1 + MAX_BLOCK_DEPTH * "union {".len() + "union ".len();
    assert_eq!(msg, format!("deep:1:{col}: blocks nest deeper than {MAX_BLOCK_DEPTH} levels"));

    let parens = |n: usize| format!("sphere radius={}1{}", "(".repeat(n), ")".repeat(n));
    // The radius itself is one level, each parenthesis one more.
    parse(&parens(MAX_EXPR_DEPTH - 1), "deep").expect("the deepest parentheses allowed");
    let msg = parse(&parens(100_000), "deep").map(|_| ()).expect_err("100,000 parentheses").to_string();
    assert!(msg.starts_with(&format!("deep:1:{}: ", 15 + MAX_EXPR_DEPTH)), "{msg}");
    // A chain of operators is as deep as it is long.
    let sum = |n: usize| format!("sphere radius={}", vec!["1"; n].join("+"));
    let s = parse(&sum(MAX_EXPR_DEPTH - 1), "deep").expect("the longest sum allowed");
    let radius = |s: &Scene| match &s.root.kind {
        marcher::scene::Kind::Shape(sh) if sh.kind == marcher::scene::ShapeKind::Sphere => sh.args[0].at(0.0),
        k => panic!("not a sphere: {k:?}"),
    };
    assert!((radius(&s) - (MAX_EXPR_DEPTH - 1) as f64).abs() < 1e-9, "{}", radius(&s));
    let msg = parse(&sum(50_000), "deep").map(|_| ()).expect_err("a sum of 50,000").to_string();
    assert!(msg.contains(&format!("an expression nests deeper than {MAX_EXPR_DEPTH} levels")), "{msg}");
    let s = parse("sphere radius=10 - 2 * 3 - -(1 + 1) / 4", "prec").expect("parse");
    assert!((radius(&s) - 4.5).abs() < 1e-12, "precedence and left association: {}", radius(&s));
}

/// A tree built in Rust has no parser to stop it: lowering and compiling
/// refuse one deeper than `MAX_TREE_DEPTH` before recursing through it.
#[test]
fn a_built_tree_too_deep_is_refused_before_any_pass_recurses() {
    use marcher::scene::lower::MAX_TREE_DEPTH;
    let nested = |levels: usize| {
        let mut shape = sphere(1.0);
        for _ in 1..levels {
            shape = shape.translate(vec3(0.01, 0.0, 0.0));
        }
        Scene::new(shape)
    };
    // The deepest tree allowed goes through every pass on a test thread's 2 MiB
    // stack: lowering, the f64 evaluator, code generation and shaderc.
    let lowered = lower(&nested(MAX_TREE_DEPTH), 0.0, "built").expect("lowers");
    let d = eval::distance(&lowered.root, DVec3::ZERO);
    assert!((d - (0.01 * (MAX_TREE_DEPTH - 1) as f64 - 1.0)).abs() < 1e-5, "{d} (f32 offsets)");
    marcher::render::CompiledScene::from_scene(nested(MAX_TREE_DEPTH), "deepest", "built", None)
        .expect("compiles");
    let deep = nested(5_000);
    let msg = lower(&deep, 0.0, "built").map(|_| ()).expect_err("5,000 levels").to_string();
    assert_eq!(msg, format!("built: the scene's tree is deeper than {MAX_TREE_DEPTH} levels"));
    let err = marcher::render::CompiledScene::from_scene(deep, "deep", "built", None)
        .map(|_| ())
        .expect_err("compiled");
    assert!(err.to_string().contains("deeper than"), "{err}");
}

#[test]
fn a_top_level_list_is_an_implicit_union() {
    let s = parse("sphere radius=1\nbox half=(1, 1, 1)", "u").expect("parse");
    assert!(matches!(&s.root.kind, marcher::scene::Kind::Blend { children, .. } if children.len() == 2));
}

/// The scene-format page's example parses and lowers, and shows every primitive of
/// its vocabulary table.
#[test]
fn the_readme_scene_example_parses_and_shows_every_primitive() {
    let readme = include_str!("../docs/scene-format.md");
    let from = readme.find("## Scene files").expect("section");
    let block = &readme[from..];
    let start = block.find("```text\n").expect("example") + "```text\n".len();
    let text = &block[start..start + block[start..].find("```").expect("end")];
    let mut scene = parse(text, "README.md").unwrap_or_else(|e| panic!("{e}"));
    // Its height map is docs/terrain.png, named relative to the scene file.
    marcher::render::heights::load_height_maps(&mut scene.root, "docs/README.scene").expect("loads");
    lower(&scene, 0.0, "README.md").expect("lowers");
    let mut kinds = Vec::new();
    let mut stack = vec![&scene.root];
    while let Some(n) = stack.pop() {
        stack.extend(n.children());
        kinds.push(n.kind_name());
    }
    // The table's rows whose GLSL function is an sd_ primitive.
    for row in readme.lines().filter(|l| l.starts_with("| `") && l.contains("| `sd_")) {
        let name = row[3..].split('`').next().expect("name");
        let name = name.split(' ').next().expect("name");
        assert!(kinds.contains(&name), "the scene-format page's example has no {name}");
    }
}

/// Every row of the scene-format page's vocabulary table shows a picture that exists, one per row.
#[test]
fn every_vocabulary_row_has_its_picture() {
    let readme = include_str!("../docs/scene-format.md");
    let from = readme.find("| node | fields | GLSL | label | picture |").expect("the table");
    let rows: Vec<&str> = readme[from..].lines().skip(2).take_while(|l| l.starts_with('|')).collect();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/vocabulary");
    let pictures = std::fs::read_dir(&dir)
        .expect("docs/vocabulary")
        .filter(|e| e.as_ref().is_ok_and(|e| e.path().extension().is_some_and(|x| x == "png")))
        .count();
    assert_eq!(rows.len(), pictures, "one picture per row");
    for row in rows {
        let src = row.split("<img src=\"").nth(1).and_then(|r| r.split('"').next());
        let src = src.unwrap_or_else(|| panic!("no picture in {row}"));
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs").join(src);
        assert!(path.is_file(), "{} is missing", path.display());
    }
}

/// A height field's image that is missing or not an image is named, at the
/// place it was written, in one line; a loaded one round-trips through the text.
#[test]
fn height_map_files_load_or_say_why_not() {
    use marcher::render::heights::load_height_maps;
    for (image, words) in [
        ("missing.png", "cannot read the height map \"missing.png\""),
        ("../README.md", "the height map \"../README.md\": not an image"),
    ] {
        let text = format!("height_field image=\"{image}\" size=(2, 2) height=1");
        let mut scene = parse(&text, "docs/bad.scene").expect("parses");
        let err = load_height_maps(&mut scene.root, "docs/bad.scene").expect_err("no map").to_string();
        assert!(err.starts_with("docs/bad.scene:1:20: "), "{err}");
        assert!(err.contains(words), "{err}");
        assert_eq!(err.lines().count(), 1, "{err:?}");
    }
    // A function of x and z, sampled into a map when parsed, round-trips too.
    let text =
        "height_field function=0.5 + 0.25 * sin(2 * x) * cos(3 * z) samples=(33, 17) size=(4, 2) height=1";
    let scene = parse(text, "f.scene").expect("parses");
    let written = to_text(&scene);
    assert_eq!(parse(&written, "f.scene").expect("parses back"), scene, "{written}");
    let root = lower(&scene, 0.0, "f").expect("lowers").root;
    let at = |x: f64, z: f64| eval::distance(&root, DVec3::new(x, 2.0, z));
    // Above the block at a sample, the value is the vertical distance to the
    // function's height times the slope's factor: it falls where the terrain rises.
    assert!(at(0.0, 0.0) > at(0.75, 0.375), "{} vs {}", at(0.0, 0.0), at(0.75, 0.375));
    let text = "height_field image=\"terrain.png\" size=(2, 3) height=1.5";
    let mut scene = parse(text, "docs/ok.scene").expect("parses");
    let written = to_text(&scene);
    assert_eq!(parse(&written, "docs/ok.scene").expect("parses back"), scene, "{written}");
    load_height_maps(&mut scene.root, "docs/ok.scene").expect("docs/terrain.png loads");
    let root = lower(&scene, 0.0, "ok").expect("lowers").root;
    assert!((root.bounds.max.y - 1.5).abs() < 1e-12, "{:?}", root.bounds);
}

/// Height-map bytes decode to samples in [0, 1] (16-bit gray exactly, colour as
/// luminance); an image with a side past the limit is refused from its header,
/// before anything is allocated for its pixels, and so is a 1-pixel side.
#[test]
fn height_map_bytes_decode_within_their_limits() {
    use marcher::render::heights::decode_height_map;
    use marcher::scene::HeightMap;
    let png = |width: u32, height: u32, colour: image::ExtendedColorType, data: &[u8]| {
        let mut out = Vec::new();
        image::ImageEncoder::write_image(
            image::codecs::png::PngEncoder::new(&mut out),
            data,
            width,
            height,
            colour,
        )
        .expect("encodes");
        out
    };
    let samples: [u16; 6] = [0, 65535, 32768, 1, 2, 3];
    let bytes: Vec<u8> = samples.iter().flat_map(|v| v.to_ne_bytes()).collect();
    let m = decode_height_map(&png(3, 2, image::ExtendedColorType::L16, &bytes)).expect("decodes");
    assert_eq!((m.width, m.depth), (3, 2));
    let expected: Vec<f32> = samples.iter().map(|&v| f32::from(v) / 65535.0).collect();
    assert_eq!(m.heights, expected);
    let m =
        decode_height_map(&png(2, 2, image::ExtendedColorType::Rgb8, &[255; 12])).expect("colour decodes");
    assert!(m.heights.iter().all(|&h| h == 1.0), "{:?}", m.heights);
    let err = decode_height_map(&png(1, 4, image::ExtendedColorType::L8, &[0; 4])).expect_err("too narrow");
    assert!(err.contains("found 1 × 4"), "{err}");
    // A 2 × 2 file whose header claims a side of a million pixels: 4 TB as 16 bits.
    let mut huge = png(2, 2, image::ExtendedColorType::L8, &[0; 4]);
    huge[16..20].copy_from_slice(&1_000_000u32.to_be_bytes());
    let crc = crc32(&huge[12..29]);
    huge[29..33].copy_from_slice(&crc.to_be_bytes());
    let err = decode_height_map(&huge).expect_err("too wide");
    assert!(
        err.contains(&format!("2 to {} samples a side, found 1000000 × 2", HeightMap::MAX_SIDE)),
        "{err}"
    );
    assert!(decode_height_map(b"not a png").expect_err("text").starts_with("not an image"));
}

/// The CRC-32 of PNG chunks (ISO 3309), bit by bit.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// The renderer holds at most MAX_LIGHTS lights: one more is refused at its
/// line, and as many parse and lower.
#[test]
fn lights_past_the_limit_are_refused_at_their_line() {
    use marcher::scene::MAX_LIGHTS;
    let lights = |n: usize| "light position=(0, 5, 0)\n".repeat(n) + "sphere radius=1\n";
    let s = parse(&lights(MAX_LIGHTS), "lights").expect("the most lights allowed parse");
    assert_eq!(s.lights.len(), MAX_LIGHTS);
    let msg =
        parse(&lights(MAX_LIGHTS + 1), "lights").map(|_| ()).expect_err("one light too many").to_string();
    assert_eq!(msg, format!("lights:{}:1: more than {MAX_LIGHTS} lights", MAX_LIGHTS + 1));
}
