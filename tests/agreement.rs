//! GPU and CPU agree: the generated map() and material_id(), run on the GPU by a
//! probe dispatch, against the f64 evaluator of the same scene, for every item of
//! the vocabulary, at a few hundred points each, a third of them near the surface.

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use glam::{vec2, vec3, DVec3, Vec3};
use marcher::render::{CompiledScene, RenderSettings};
use marcher::scene::builder::*;
use marcher::scene::{eval, lower, Expr, MatrixOp, Node, Param, RepeatOptions, Scene};
use marcher::testing::{cache_dir, validated};

/// A small deterministic generator (xorshift64*), so failures reproduce.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn unit(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
            if let Some(u) = v.try_normalize().filter(|_| v.length() <= 1.0) {
                return u;
            }
        }
    }
}

fn lecture_srt() -> Vec<MatrixOp> {
    let angle = -(Expr::time().sin() * std::f64::consts::FRAC_PI_4);
    vec![
        MatrixOp::Scale([2.0.into(), 1.0.into(), 1.0.into()]),
        MatrixOp::Rotate { axis: [0.0.into(), 0.0.into(), 1.0.into()], angle: Param::from(angle) },
        MatrixOp::Translate([3.0.into(), 3.0.into(), 3.0.into()]),
    ]
}

/// (name, shape, time): one scene per vocabulary item.
fn vocabulary() -> Vec<(&'static str, Node, f32)> {
    let two = |a: Node, b: Node| {
        (a.translate(Vec3::X * -0.5).material("a"), b.translate(Vec3::X * 0.5).material("b"))
    };
    let (su_a, su_b) = two(sphere(0.8), cube(Vec3::splat(0.6)));
    let (pb_a, pb_b) = two(sphere(0.8), cube(Vec3::splat(0.6)));
    let (u_a, u_b) = two(sphere(0.8), torus(0.6, 0.2));
    vec![
        ("sphere", sphere(1.0), 0.0),
        ("box", cube(vec3(1.0, 0.5, 0.7)), 0.0),
        ("cylinder", cylinder(vec2(0.3, -0.2), 0.6), 0.0),
        ("torus", torus(1.0, 0.3), 0.0),
        ("capsule", capsule(1.2, 0.4), 0.0),
        ("round_box", round_box(vec3(1.0, 0.5, 0.7), 0.2), 0.0),
        ("ellipsoid", ellipsoid(vec3(1.0, 0.5, 0.7)), 0.0),
        ("capped_cylinder", capped_cylinder(1.2, 0.5), 0.0),
        ("octahedron", octahedron(1.0), 0.0),
        ("box_frame", box_frame(vec3(1.0, 0.5, 0.7), 0.2), 0.0),
        ("capped_cone", capped_cone(1.2, 0.7, 0.2), 0.0),
        ("round_cone", round_cone(1.0, 0.5, 0.2), 0.0),
        ("hex_prism", hex_prism(0.6, 1.0), 0.0),
        ("tri_prism", tri_prism(0.5, 1.0), 0.0),
        ("capped_torus", capped_torus(0.8, 0.25, 2.0), 0.0),
        ("link", link(0.8, 0.5, 0.15), 0.0),
        ("solid_angle", solid_angle(0.7, 1.0), 0.0),
        ("plane", plane(vec3(0.3, 1.0, 0.2), 0.5), 0.0),
        (
            "height_field",
            height_field(marcher::testing::hills(), vec2(3.0, 2.0), 1.2).translate(vec3(0.0, -0.5, 0.0)),
            0.0,
        ),
        ("rotate euler", cube(vec3(1.0, 0.5, 0.3)).material("a").rotate_euler(vec3(0.3, -0.7, 1.2)), 0.0),
        ("scale per axis", torus(0.8, 0.3).material("a").scale_xyz(vec3(1.5, 0.7, 1.0)), 0.0),
        ("mirror", su_a.clone().union(su_b.clone()).mirror(vec3(1.0, 0.3, 0.0), 0.1), 0.0),
        ("round", cube(vec3(0.7, 0.4, 0.5)).material("a").round(0.2), 0.0),
        ("onion", sphere(0.9).material("a").onion(0.1).intersection(cube(vec3(1.0, 0.3, 1.0))), 0.0),
        ("elongate", torus(0.6, 0.2).material("b").elongate(vec3(0.4, 0.2, 0.0)), 0.0),
        ("polar", round_box(vec3(0.6, 0.5, 0.5), 0.1).material("a").translate(Vec3::X * 1.5).polar(3), 0.0),
        ("union", u_a.union(u_b), 0.0),
        ("intersection", sphere(1.0).material("a").intersection(cube(Vec3::splat(0.8)).material("b")), 0.0),
        ("difference", cube(Vec3::splat(0.8)).material("a").difference(sphere(1.0).material("b")), 0.0),
        ("smooth_union", su_a.smooth_union(su_b, 0.5), 0.0),
        (
            "smooth_intersection",
            sphere(1.0).material("a").smooth_intersection(cube(Vec3::splat(0.8)).material("b"), 0.3),
            0.0,
        ),
        (
            "smooth_difference",
            cube(Vec3::splat(0.8)).material("a").smooth_difference(sphere(1.0).material("b"), 0.3),
            0.0,
        ),
        (
            "exp_smooth_union",
            sphere(0.8)
                .translate(Vec3::X * -0.5)
                .material("a")
                .exp_smooth_union(cube(Vec3::splat(0.6)).translate(Vec3::X * 0.5).material("b"), 0.3),
            0.0,
        ),
        ("pow_blend", pb_a.pow_blend(pb_b, 8.0), 0.0),
        ("translate", sphere(0.7).translate(vec3(1.0, 2.0, -0.5)), 0.0),
        ("rotate", cube(vec3(1.0, 0.3, 0.5)).rotate(vec3(1.0, 1.0, 0.0), 0.7), 0.0),
        (
            "rotate(time)",
            cube(vec3(1.0, 0.3, 0.5)).rotate(Vec3::Z, Expr::time().sin() * std::f64::consts::PI / 4.0),
            0.9,
        ),
        ("scale", torus(1.0, 0.3).scale(1.7), 0.0),
        ("matrix", sphere(1.0).matrix(lecture_srt()), 0.0),
        ("matrix(time)", sphere(1.0).matrix(lecture_srt()), 1.1),
        ("twist", cube(vec3(1.0, 2.0, 1.0)).twist(Expr::time().sin(), 2.5), 1.0),
        ("bend", cube(vec3(1.2, 0.3, 0.5)).bend(Expr::time() * 0.8), 1.0),
        ("repeat", cube(Vec3::ONE).repeat(vec3(4.0, 0.0, 4.0)), 0.0),
        (
            "repeat counted",
            cube(Vec3::splat(0.5)).repeat_with(
                vec3(1.5, 0.0, 2.0),
                RepeatOptions { count: [3, 0, 2], ..RepeatOptions::default() },
            ),
            0.0,
        ),
        (
            "repeat by cell",
            sphere(0.6).union(cube(Vec3::splat(0.3)).translate(Vec3::Y * 0.5).material("b")).repeat_with(
                vec3(1.6, 1.6, 0.0),
                RepeatOptions {
                    count: [4, 3, 0],
                    materials: vec!["a".into(), "default".into()],
                    sizes: [0.5, 1.0],
                },
            ),
            0.0,
        ),
    ]
}

fn scene_of(shape: Node) -> Scene {
    Scene::new(shape).with_material("a", [0.9, 0.2, 0.1], 0.2).with_material("b", [0.1, 0.2, 0.9], 0.2)
}

/// Moves p onto the surface by Newton steps along the numerical gradient.
fn project(root: &marcher::scene::LNode, mut p: DVec3) -> DVec3 {
    for _ in 0..30 {
        let d = eval::distance(root, p);
        let h = 1e-6;
        let g = DVec3::new(
            eval::distance(root, p + DVec3::X * h) - eval::distance(root, p - DVec3::X * h),
            eval::distance(root, p + DVec3::Y * h) - eval::distance(root, p - DVec3::Y * h),
            eval::distance(root, p + DVec3::Z * h) - eval::distance(root, p - DVec3::Z * h),
        ) / (2.0 * h);
        if g.length_squared() < 1e-12 {
            break;
        }
        p -= g * d / g.length_squared();
    }
    p
}

#[test]
fn gpu_map_matches_the_cpu_evaluator_for_every_item() {
    let Some(ctx) = validated() else { return };
    let mut report = Vec::new();
    for (name, shape, time) in vocabulary() {
        let scene = scene_of(shape);
        let lowered = lower(&scene, f64::from(time), name).expect("lower");
        let root = &lowered.root;
        let b = root.bounds;
        let lo = b.min.max(DVec3::splat(-4.0)) - 0.5;
        let hi = b.max.min(DVec3::splat(4.0)) + 0.5;
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ name.len() as u64);
        let mut points: Vec<DVec3> = (0..200)
            .map(|_| DVec3::new(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y), rng.range(lo.z, hi.z)))
            .collect();
        for _ in 0..150 {
            let start = DVec3::new(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y), rng.range(lo.z, hi.z));
            let on = project(root, start);
            points.push(on + rng.unit() * rng.range(0.0, 0.008));
        }
        let cpu: Vec<(f64, u32)> = points.iter().map(|p| eval::eval(root, *p)).collect();
        let near = cpu.iter().filter(|(d, _)| d.abs() < 0.01).count();
        assert!(
            near * 10 >= points.len() * 3,
            "{name}: only {near} of {} points near the surface",
            points.len()
        );

        let compiled = CompiledScene::from_scene(scene, name, name, Some(&cache_dir())).expect("compile");
        let settings = RenderSettings { time, ..RenderSettings::new(16, 16) };
        let gpu_points: Vec<[f32; 3]> = points.iter().map(|p| p.as_vec3().to_array()).collect();
        let gpu = ctx.renderer().probe_map(&compiled, &settings, &gpu_points).expect("probe");
        let mut worst: f64 = 0.0;
        for ((p, (c, cm)), (g, gm)) in points.iter().zip(&cpu).zip(&gpu) {
            // The CPU evaluates at the f32 point the GPU saw.
            let p32 = p.as_vec3().as_dvec3();
            let (c32, cm32) = eval::eval(root, p32);
            let err = (f64::from(*g) - c32).abs();
            let ok = if c32.abs() < 0.1 { err <= 1e-5 } else { err <= 1e-4 * c32.abs() };
            assert!(ok, "{name} at {p:?}: gpu {g} cpu {c32} (f64 point: {c}), error {err:e}");
            worst = worst.max(if c32.abs() < 0.1 { err } else { err / c32.abs() });
            // Materials agree wherever the CPU's answer is stable around the point.
            let stable = [DVec3::X, DVec3::Y, DVec3::Z].iter().all(|a| {
                eval::eval(root, p32 + *a * 1e-3).1 == cm32 && eval::eval(root, p32 - *a * 1e-3).1 == cm32
            });
            if stable {
                assert_eq!(*gm, cm32, "{name} at {p:?}: material {gm} vs {cm} on the CPU");
            }
        }
        report.push(format!(
            "{name}: {} points, {near} near the surface, worst error {worst:.2e}",
            points.len()
        ));
    }
    println!("{}", report.join("\n"));
}

#[test]
fn the_lecture_transform_is_an_ellipsoid_2_1_1_at_3_3_3_at_time_0() {
    let scene = CompiledScene::bundled("transform").expect("bundled");
    let l0 = lower(&scene.scene, 0.0, "transform").expect("lower");
    let c = DVec3::splat(3.0);
    for (axis, semi) in [(DVec3::X, 2.0), (DVec3::Y, 1.0), (DVec3::Z, 1.0)] {
        for s in [-1.0, 1.0] {
            let on = c + axis * semi * s;
            assert!(eval::distance(&l0.root, on).abs() < 1e-9, "{on:?} is not on the ellipsoid");
            // Just outside and inside along the axis, the sign is right.
            assert!(eval::distance(&l0.root, c + axis * (semi * s * 1.01)) > 0.0);
            assert!(eval::distance(&l0.root, c + axis * (semi * s * 0.99)) < 0.0);
        }
    }
    // At another time R(t) turns it: the tip along x moves off the surface.
    let l1 = lower(&scene.scene, 1.0, "transform").expect("lower");
    assert!(eval::distance(&l1.root, c + DVec3::X * 2.0).abs() > 0.1);
    // And the GPU agrees at time 0.
    let Some(ctx) = validated() else { return };
    let pts = [[5.0, 3.0, 3.0], [1.0, 3.0, 3.0], [3.0, 4.0, 3.0], [3.0, 3.0, 2.0]];
    let gpu = ctx.renderer().probe_map(&scene, &RenderSettings::new(8, 8), &pts).expect("probe");
    for (p, (d, _)) in pts.iter().zip(gpu) {
        assert!(d.abs() < 1e-5, "GPU: {p:?} at distance {d}");
    }
}

/// Counted repetition stops at its last copy; copies take the listed materials
/// in turn by the sum of their cell numbers and their sizes from a hash of them.
#[test]
fn repetition_by_cell_numbers_its_copies_and_tells_them_apart() {
    let options =
        RepeatOptions { count: [3, 0, 2], materials: vec!["a".into(), "b".into()], sizes: [0.5, 1.0] };
    let scene = scene_of(sphere(0.5).repeat_with(vec3(2.0, 0.0, 2.0), options));
    let root = lower(&scene, 0.0, "cells").expect("lower").root;
    let (a, b) = (scene.material_index("a").expect("a"), scene.material_index("b").expect("b"));
    let mut radii = Vec::new();
    for (i, x) in [-2.0, 0.0, 2.0].into_iter().enumerate() {
        for (j, z) in [-1.0, 1.0].into_iter().enumerate() {
            let (d, m) = eval::eval(&root, DVec3::new(x, 0.0, z));
            // The distance at a sphere's centre is minus its radius.
            let r = -d;
            assert!((0.25..=0.5).contains(&r), "copy ({i}, {j}) has radius {r}");
            let want = if (i + j) % 2 == 0 { a } else { b };
            assert_eq!(m as usize, want, "copy ({i}, {j}) takes material {m}");
            radii.push(r);
        }
    }
    radii.sort_by(f64::total_cmp);
    radii.dedup_by(|p, q| (*p - *q).abs() < 1e-6);
    assert!(radii.len() >= 4, "six copies, only {} sizes: {radii:?}", radii.len());
    // Where a fourth copy along x would stand, the nearest is the last one, 2 away.
    let d = eval::distance(&root, DVec3::new(4.0, 0.0, -1.0));
    assert!(d >= 1.5, "a copy past the end: distance {d}");
    // Endless along z is not counted: beyond the two rows, nothing.
    let far = eval::distance(&root, DVec3::new(0.0, 0.0, 7.0));
    assert!(far >= 5.5, "a copy past the rows along z: {far}");
}

/// Every vocabulary item renders from the builder through the whole pipeline
/// (validated): a camera looking at its box from outside sees it.
#[test]
fn every_item_renders_from_the_builder() {
    use marcher::render::camera::Camera;
    let Some(ctx) = validated() else { return };
    for (name, shape, time) in vocabulary() {
        let scene = scene_of(shape);
        let b = lower(&scene, f64::from(time), name).expect("lower").root.bounds;
        // Infinite sides (planes, endless repetition) are looked at near the origin.
        let (lo, hi) = (b.min.max(DVec3::splat(-2.0)), b.max.min(DVec3::splat(2.0)));
        let centre = 0.5 * (lo + hi);
        let eye = centre + DVec3::new(1.0, 0.8, 1.3).normalize() * (3.0 * (hi - lo).length().max(1.0));
        let compiled = CompiledScene::from_scene(scene, name, name, Some(&cache_dir())).expect("compile");
        let settings = RenderSettings {
            time,
            camera: Some(Camera::looking_at(eye, centre, DVec3::Y, 40.0)),
            ..RenderSettings::new(24, 24)
        };
        let frame = ctx.renderer().render(&compiled, &settings).expect("render");
        let hits = frame.pixels.iter().filter(|p| p.depth.is_finite()).count();
        assert!(hits >= 10, "{name}: {hits} of 576 pixels hit");
    }
}

/// Probes report lavapipe's loop limit as frames do: without skipping, a walk of
/// the scene table of `grid:40000` visits its ~80,000 nodes at every map(),
/// past llvmpipe's 65,535 iterations, so `probe_map` refuses with
/// `Error::ProbeCutShort` there; with skipping the walk is short and the GPU
/// agrees with the f64 evaluator. On a device with no such limit both succeed.
#[test]
fn probes_the_loop_limit_cut_short_are_refused() {
    let Some(ctx) = validated() else { return };
    let scene = marcher::render::load_scene("grid:40000", None).expect("grid");
    let points: Vec<[f32; 3]> = (0..16).map(|i| [i as f32 - 8.0, 0.5, 0.25 * i as f32]).collect();
    let skipping = RenderSettings::new(8, 8);
    let near = ctx.renderer().probe_map(&scene, &skipping, &points).expect("a short walk is not cut");
    let lowered = lower(&scene.scene, 0.0, "grid").expect("lower");
    for (p, (d, _)) in points.iter().zip(&near) {
        let cpu =
            eval::distance(&lowered.root, DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])));
        assert!((f64::from(*d) - cpu).abs() < 1e-4, "{p:?}: GPU {d}, CPU {cpu}");
    }
    let every_node = RenderSettings { skip: false, ..skipping };
    let all = ctx.renderer().probe_map(&scene, &every_node, &points);
    if ctx.renderer().device().info().name.contains("llvmpipe") {
        let Err(marcher::Error::ProbeCutShort { points: cut, .. }) = all else {
            panic!("llvmpipe walked 80,000 nodes a point without cutting them short: {all:?}")
        };
        assert_eq!(cut, points.len(), "every point walks the whole table");
    } else {
        let all = all.expect("no loop limit");
        assert!(all.iter().zip(&near).all(|(a, b)| a.0 == b.0), "skipping changed map()");
    }
}
