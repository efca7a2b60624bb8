//! Generated code: only what a scene uses, bit-identical to the hand-written
//! baseline, cached on disk, driven by time through the uniform block.

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use glam::{vec3, DVec3, Vec3};
use marcher::render::{CompiledScene, RenderSettings, ShaderCache};
use marcher::scene::builder::*;
use marcher::scene::{eval, glsl_for, lower, parse, Expr, Scene};
use marcher::testing::validated;

fn library() -> String {
    marcher::scene::codegen::LIBRARY_FILES
        .iter()
        .map(|f| marcher::shaders::INCLUDES.iter().find(|(n, _)| n == f).expect("library file").1)
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every `sd_…`, `op_…` and `p_…` name defined in a GLSL text.
fn defined_functions(glsl: &str) -> Vec<String> {
    glsl.lines()
        .filter(|l| !l.starts_with([' ', '/', '#']) && l.contains('(') && l.trim_end().ends_with('{'))
        .filter_map(|l| l.split('(').next()?.split_whitespace().last().map(str::to_owned))
        .filter(|n| n.starts_with("sd_") || n.starts_with("op_") || n.starts_with("p_"))
        .collect()
}

#[test]
fn a_scene_of_spheres_generates_only_spheres() {
    let shape = sphere(1.0).union(sphere(0.5).translate(Vec3::X * 2.0)).union(sphere(0.3).translate(Vec3::Y));
    let g = glsl_for(&Scene::new(shape), "spheres", "spheres", &library()).expect("generate");
    let defined = defined_functions(&g.glsl);
    assert!(defined.contains(&"sd_sphere".to_owned()), "{defined:?}");
    for name in &defined {
        assert!(!name.starts_with("sd_") || name == "sd_sphere", "{name} in a scene of spheres:\n{}", g.glsl);
    }
    for absent in ["op_smooth_union", "op_pow_blend", "p_twist", "p_repeat", "sd_box", "sd_torus"] {
        assert!(!g.glsl.contains(absent), "{absent} in a scene of spheres");
    }
    // Nothing depends on time: the only slots are the world-space offsets of the
    // three spheres (one inserted, two translations), moved per frame when the
    // camera is far from the origin.
    assert_eq!(g.param_count, 9, "three offsets:\n{}", g.glsl);
    let l =
        lower(&Scene::new(sphere(1.0).union(sphere(0.5).translate(Vec3::X * 2.0))), 0.0, "s").expect("lower");
    assert_eq!(l.sites.len(), 2);
    assert_eq!(l.params, vec![0.0, 0.0, 0.0, 2.0, 0.0, 0.0]);
    // One material: material_id() is a constant, with no second tree walk.
    assert!(g.glsl.contains("int material_id(vec3 p) {\n    return 0;\n}"));
}

#[test]
fn time_dependent_numbers_become_uniform_slots() {
    let shape = cube(vec3(1.0, 2.0, 1.0)).twist(Expr::time().sin(), 2.5).translate(vec3(0.0, 1.0, 0.0));
    let scene = Scene::new(shape);
    let g = glsl_for(&scene, "t", "t", &library()).expect("generate");
    assert_eq!(
        g.param_count, 6,
        "rate, its Lipschitz divisor and guard radius, and the root's offset:\n{}",
        g.glsl
    );
    assert!(g.glsl.contains("scene_param_0.x") && g.glsl.contains("scene_param_0.y"));
    // Read from the buffer once, in load_scene_params(), not at every use.
    assert!(g.glsl.contains("vec4 scene_param_0;\n"), "{}", g.glsl);
    assert!(g.glsl.contains("    scene_param_0 = scene_params[0];\n"), "{}", g.glsl);
    assert_eq!(g.glsl.matches("scene_params[0]").count(), 1, "{}", g.glsl);
    for t in [0.0, 0.5, 2.0] {
        let l = lower(&scene, t, "t").expect("lower");
        let rate = t.sin();
        // The box's radius about y is |(1, 1)| = √2; the twist's factor at radius
        // ρ is (u + √(u² + 4))/2 with u = |rate|·ρ, and it divides by the factor
        // at the radius R (at most 2r) where that is 65/64 of the one at r.
        let factor = |rho: f64| {
            let u = rate.abs() * rho;
            0.5 * (u + (u * u + 4.0).sqrt())
        };
        let r = 2.0_f64.sqrt();
        let big = (0..=4000)
            .map(|i| r * (1.0 + f64::from(i) / 4000.0))
            .filter(|&x| factor(x) <= factor(r) * 65.0 / 64.0 + 1e-12)
            .fold(r, f64::max);
        let got = (l.params[1], l.params[2]);
        assert!((f64::from(got.1) - big).abs() < 1e-3 * r, "t = {t}: guard radius {} against {big}", got.1);
        assert!((f64::from(got.0) - factor(f64::from(got.1))).abs() < 1e-6, "t = {t}: divisor {}", got.0);
        assert_eq!([l.params[0], l.params[3], l.params[4], l.params[5]], [rate as f32, 0.0, 1.0, 0.0]);
    }
}

/// World-frame offsets (sites) reach the code twice: as literals, which the
/// driver folds in where the frame's origin is the world's (`REBASED` 0), and
/// as `SceneParams` slots for a frame seen from elsewhere; a shift above a plain
/// repetition only as a slot, and a time-dependent offset only as a slot. (That
/// a far frame renders as a near one: `tests/stability.rs`.)
#[test]
fn world_offsets_are_literals_where_the_origin_is_the_worlds() {
    let shape = sphere(1.0)
        .translate(vec3(1.5, 2.0, -3.25))
        .union(plane(Vec3::Y, 0.75))
        .union(cube(Vec3::splat(0.5)).repeat(vec3(4.0, 0.0, 4.0)))
        .union(sphere(0.5).translate_by([Expr::time().into(), 0.0.into(), 0.0.into()]));
    let scene = Scene::new(shape);
    let g = glsl_for(&scene, "s", "s", &library()).expect("generate");
    let lowered = lower(&scene, 0.0, "s").expect("lower");
    for (value, what) in [(1.5, "x"), (2.0, "y"), (-3.25, "z"), (0.75, "the plane's offset")] {
        let i = lowered.params.iter().position(|p| *p == value).expect(what);
        assert!(
            g.glsl.contains(&format!("site_param({i}u, {value:?})")),
            "{what} is no literal site:\n{}",
            g.glsl
        );
    }
    assert!(g.glsl.contains("float site_param(uint i, float literal)"), "{}", g.glsl);
    // The repetition's shift is read from the buffer (the translation before
    // p_repeat in map(); one material, so material_id() evaluates nothing), and
    // the moving sphere's x, beside its literal y and z.
    let lines: Vec<&str> = g.glsl.lines().collect();
    let repeats: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].contains("p_repeat(p")).collect();
    assert_eq!(repeats.len(), 1, "{}", g.glsl);
    for i in repeats {
        let shift = lines[i - 2];
        assert!(
            shift.contains("p_translate(p, vec3(scene_param_") && !shift.contains("site_param"),
            "{shift}"
        );
    }
    let moving = lines.iter().filter(|l| l.contains("vec3(scene_param_0.x, site_param(")).count();
    assert_eq!(moving, 1, "the moving sphere:\n{}", g.glsl);
}

#[test]
fn the_generated_map_is_1_lipschitz_even_where_the_twist_is_not() {
    let scene =
        Scene::new(cube(vec3(0.7, 1.0, 0.7)).twist(4.0, 0.0).union(sphere(0.5).translate(Vec3::X * 3.0)));
    let l = lower(&scene, 0.0, "t").expect("lower");
    // The twist sits under the translation by 0 that marks it as a world-space site.
    let twist = &l.root.children[0].children[0];
    assert_eq!(twist.name, "twist");
    // The builder takes f32: 0.7 arrives as 0.699999988.
    let r = 0.7_f64.hypot(0.7);
    // The shear's largest singular value at u = 4r, times the 65/64 the guard
    // radius allows (at rate 4 the radius stays inside 2r).
    let u = 4.0 * r;
    let expected = 0.5 * (u + (u * u + 4.0).sqrt()) * 65.0 / 64.0;
    assert!((twist.lipschitz - expected).abs() < 1e-6, "{} vs {expected}", twist.lipschitz);
    let mut state = 1_u64;
    let mut rnd = || {
        state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 6.0 - 3.0
    };
    let mut worst: f64 = 0.0;
    for _ in 0..10_000 {
        let a = DVec3::new(rnd(), rnd(), rnd());
        let b = a + DVec3::new(rnd(), rnd(), rnd()) * 0.05;
        let ratio = (eval::distance(&l.root, a) - eval::distance(&l.root, b)).abs() / (a - b).length();
        worst = worst.max(ratio);
    }
    assert!(worst <= 1.0 + 1e-9, "map() is {worst}-Lipschitz");
}

#[test]
fn bounds_hold_every_surface_point() {
    // Surface points found by bisection along random rays through the node.
    for text in [
        "translate by=(1, 2, 3) { rotate axis=(1, 1, 0) angle=0.7 { box half=(1, 0.3, 0.5) } }",
        "smooth_union k=0.8 { sphere radius=1\n translate by=(1.5, 0, 0) { sphere radius=0.5 } }",
        "scale factor=1.7 { torus major=1 minor=0.3 }",
        "twist rate=1.3 offset=0.5 { box half=(0.6, 1.5, 0.4) }",
        "matrix { scale by=(2, 1, 1)\n rotate axis=(0, 0, 1) angle=0.6\n translate by=(3, 3, 3)\n sphere radius=1 }",
    ] {
        let scene = parse(text, "b").expect("parse");
        let l = lower(&scene, 0.0, "b").expect("lower");
        let b = l.root.bounds;
        let centre = (b.min + b.max) * 0.5;
        let mut found = 0;
        for i in 0..2000 {
            let t = f64::from(i) * 0.618_033_988_75;
            let dir = DVec3::new(t.sin() * (t * 1.7).cos(), (t * 0.9).cos(), t.cos() * (t * 1.3).sin()).normalize();
            let f = |s: f64| eval::distance(&l.root, centre + dir * s);
            // The first sign change along the ray, then bisection.
            let Some(k) = (0..2000).find(|k| f(f64::from(*k) * 0.01).signum() != f(f64::from(k + 1) * 0.01).signum())
            else {
                continue;
            };
            let (mut lo, mut hi) = (f64::from(k) * 0.01, f64::from(k + 1) * 0.01);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if f(mid).signum() == f(lo).signum() {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let p = centre + dir * lo;
            assert!(b.contains(p, 1e-6), "{text}: surface point {p:?} outside {b:?}");
            found += 1;
        }
        assert!(found > 200, "{text}: only {found} surface points");
    }
}

#[test]
fn generated_twin_renders_bit_identical_to_the_hand_written_scene() {
    let Some(ctx) = validated() else { return };
    let hand = CompiledScene::bundled("hand").expect("bundled");
    let text = marcher::shaders::BUNDLED.iter().find(|b| b.0 == "hand").expect("hand").3;
    let twin_scene = parse(text, "glsl/scenes/hand.scene").expect("parse");
    let twin = CompiledScene::from_scene(
        twin_scene,
        "hand-twin",
        "hand.scene",
        Some(&marcher::testing::cache_dir()),
    )
    .expect("compile");
    let settings = RenderSettings::new(160, 90);
    let a = ctx.renderer().render(&hand, &settings).expect("render hand");
    let b = ctx.renderer().render(&twin, &settings).expect("render twin");
    let same_color = a.color.iter().zip(&b.color).filter(|(x, y)| x == y).count();
    assert_eq!(same_color, a.color.len(), "colour differs at {} pixels", a.color.len() - same_color);
    let differ = a.pixels.iter().zip(&b.pixels).filter(|(x, y)| x != y).count();
    assert_eq!(differ, 0, "depth, steps or counts differ at {differ} pixels");
}

#[test]
fn a_scene_file_compiles_once_and_then_hits_the_cache() {
    let Some(ctx) = validated() else { return };
    let dir = marcher::testing::TempDir::new("cache-test");
    let file = dir.join("user.scene");
    std::fs::write(&file, "camera eye=(0, 1, 5)\nunion {\n plane normal=(0, 1, 0)\n translate by=(0, 1, 0) { torus major=0.8 minor=0.3 }\n}\n")
        .expect("write");
    let cache = dir.join("cache");
    let first = CompiledScene::from_file(&file, Some(&cache)).expect("compile");
    assert_eq!(first.cache, ShaderCache::Miss);
    assert!(first.compile_ms > 0.0);
    let second = CompiledScene::from_file(&file, Some(&cache)).expect("load");
    assert_eq!(second.cache, ShaderCache::Hit);
    assert_eq!(second.compile_ms, 0.0);
    let settings = RenderSettings::new(32, 18);
    let a = ctx.renderer().render(&first, &settings).expect("render");
    let b = ctx.renderer().render(&second, &settings).expect("render");
    assert!(a.pixels == b.pixels, "a cached shader renders differently");
    // Corrupt every cache entry: the next load recompiles, and renders the same.
    for e in std::fs::read_dir(&cache).expect("cache dir").filter_map(Result::ok) {
        let mut bytes = std::fs::read(e.path()).expect("read");
        let mid = bytes.len() / 2;
        bytes[mid] ^= 0x5a;
        std::fs::write(e.path(), bytes).expect("write");
    }
    let third = CompiledScene::from_file(&file, Some(&cache)).expect("recompile");
    assert_eq!(third.cache, ShaderCache::Miss);
    assert!(
        ctx.renderer().render(&third, &settings).expect("render").pixels == a.pixels,
        "recompiled differs"
    );
    // A changed number changes the code: a miss, not a stale hit.
    std::fs::write(&file, "camera eye=(0, 1, 5)\ntorus major=0.9 minor=0.3\n").expect("write");
    assert_eq!(CompiledScene::from_file(&file, Some(&cache)).expect("compile").cache, ShaderCache::Miss);
}

#[test]
fn time_moves_the_transform_scene_without_recompiling() {
    let Some(ctx) = validated() else { return };
    let scene = CompiledScene::bundled("transform").expect("bundled");
    let at = |time: f32| {
        let s = RenderSettings { time, ..RenderSettings::new(64, 36) };
        ctx.renderer().render(&scene, &s).expect("render")
    };
    let (a, b) = (at(0.0), at(1.0));
    assert!(a.pixels != b.pixels, "time 0 and 1 render the same");
    assert_eq!(b.timings.pipeline, 0.0, "the second frame reused the pipeline");
}

#[test]
fn labels_agree_with_the_glsl_comments_and_the_generated_calls() {
    let lib = library();
    // One node of every kind, from a scene that has them all.
    let all = "union {\n sphere radius=1\n box half=(1, 1, 1)\n cylinder radius=1\n torus major=1 minor=0.2\n \
               plane normal=(0, 1, 0)\n intersection { sphere radius=1\n sphere radius=0.5 }\n difference { sphere radius=1\n sphere radius=0.5 }\n \
               smooth_union k=0.1 { sphere radius=1\n sphere radius=0.5 }\n pow_blend k=8 { sphere radius=1\n sphere radius=0.5 }\n translate by=(0, 0, 0) { sphere radius=1 }\n \
               rotate axis=(0, 1, 0) angle=1 { sphere radius=1 }\n scale factor=2 { sphere radius=1 }\n \
               matrix { translate by=(1, 0, 0)\n sphere radius=1 }\n twist rate=1 { sphere radius=1 }\n \
               repeat period=(4, 0, 0) { sphere radius=1 }\n bend rate=0.5 { box half=(1, 0.2, 0.2) }\n \
               capsule height=1 radius=0.3\n round_box half=(1, 1, 1) radius=0.2\n ellipsoid radii=(1, 0.5, 0.7)\n \
               capped_cylinder height=1 radius=0.5\n octahedron size=1\n box_frame half=(1, 1, 1) width=0.1\n \
               smooth_intersection k=0.1 { sphere radius=1\n sphere radius=0.5 }\n \
               smooth_difference k=0.1 { sphere radius=1\n sphere radius=0.5 }\n \
               exp_smooth_union k=0.1 { sphere radius=1\n sphere radius=0.5 }\n \
               capped_cone height=1 bottom=0.5 top=0.2\n round_cone height=1 bottom=0.5 top=0.2\n \
               hex_prism radius=0.5 height=1\n tri_prism radius=0.5 height=1\n \
               capped_torus major=1 minor=0.2 angle=2\n link length=1 major=0.5 minor=0.1\n \
               solid_angle angle=0.7 radius=1\n mirror normal=(1, 0, 0) { sphere radius=1 }\n \
               round radius=0.1 { box half=(1, 1, 1) }\n onion thickness=0.1 { sphere radius=1 }\n \
               elongate by=(1, 0, 0) { sphere radius=1 }\n \
               polar count=5 { translate by=(3, 0, 0) { sphere radius=1 } }\n \
               height_field image=\"terrain.png\" size=(2, 2) height=1\n}";
    let mut scene = parse(all, "all").expect("parse");
    marcher::render::heights::load_height_maps(&mut scene.root, "docs/all.scene").expect("docs/terrain.png");
    let mut kinds = Vec::new();
    let mut stack = vec![&scene.root];
    while let Some(n) = stack.pop() {
        stack.extend(n.children());
        if kinds.iter().any(|(k, _)| *k == n.kind_name()) {
            continue;
        }
        kinds.push((n.kind_name(), n.label()));
        let generated = glsl_for(&Scene::new(n.clone()), "k", "k", &lib).expect("generate");
        for f in n.glsl_functions() {
            assert!(generated.functions.iter().any(|g| g == f), "{} does not call {f}", n.kind_name());
            // The comment right above the function states the same label.
            let at = lib.find(&format!(" {f}(")).expect("defined");
            let comment: String =
                lib[..at].lines().rev().skip(1).take_while(|l| l.starts_with("//")).collect();
            let says_exact = comment.contains("Exact");
            let says_bound = comment.contains("bound");
            assert!(says_exact || says_bound, "{f} has no label comment");
            if *f == n.glsl_functions()[0] {
                let exact = n.label() == marcher::scene::sdf::Label::Exact;
                assert!(
                    if exact { says_exact } else { says_bound },
                    "{f}: label {:?} vs comment {comment:?}",
                    n.label()
                );
            }
        }
    }
    assert_eq!(kinds.len(), 39, "{kinds:?}");
}

#[test]
fn a_factor_that_changes_with_time_keeps_its_rule_at_every_time() {
    // The parser checks `factor` at time 0 (1); lowering at each time, so at
    // t = 1.5 the scale is refused at the field, not rendered inside out.
    let scene = parse("scale factor=1 - time / 2 { sphere radius=1 }", "t").expect("parse");
    assert!(lower(&scene, 1.5, "t").is_ok());
    let e = lower(&scene, 2.5, "t").expect_err("a negative factor");
    let text = e.to_string();
    assert!(text.starts_with("t:1:14: "), "{text}");
    assert!(text.contains("the scale factor must be > 0, found -0.25 at time 2.5"), "{text}");
}
