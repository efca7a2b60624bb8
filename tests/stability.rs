//! Numerical stability: the ways float32 sphere tracing is known to break, each
//! with its expected behaviour and a bound, under validation: a scene far from
//! the origin and scaled, grazing rays, a camera inside an object, twists,
//! repetition far from the origin, degenerate parameters, normals far away and
//! at creases, shadow acne under a low light, and a property test over random
//! scenes. README's "Numerical stability" table lists the figures.
//!
//! "Same image" means: hit masks equal except at most 0.05% of pixels, depth
//! within 1e-3 relative where both hit, sRGB colour within 2/255.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::cast_precision_loss)]

use glam::{DVec3, Vec3};
use marcher::reference::{compare, Reference};
use marcher::render::{
    Camera, CameraBasis, CompiledScene, Frame, Normals, Pixel, RenderSettings, Renderer, Shadows, Strategy,
};
use marcher::scene::builder::{cube, ground, sphere};
use marcher::scene::{Node, Scene};
use marcher::testing::{cache_dir, par_map, validated};

const W: u32 = 96;
const H: u32 = 54;

fn compile_scene(scene: Scene, name: &str) -> CompiledScene {
    CompiledScene::from_scene(scene, name, "<stability>", Some(&cache_dir())).expect("compiles")
}

fn compile(root: Node, eye: [f64; 3], look_at: [f64; 3], name: &str) -> CompiledScene {
    compile_scene(Scene::new(root).with_camera(eye, look_at, 50.0), name)
}

/// Pixels whose colour, depth or normal is NaN, or whose colour or a hit's depth is infinite.
fn non_finite(frame: &Frame) -> usize {
    let colour = frame.color.iter().filter(|c| !c.iter().all(|v| v.is_finite())).count();
    let data = frame
        .pixels
        .iter()
        .filter(|p| {
            p.depth.is_nan() || !(p.normal_x.is_finite() && p.normal_y.is_finite() && p.normal_z.is_finite())
        })
        .count();
    colour + data
}

/// (x, y, depth, hit point) of every pixel that hit, the point on the host's f64 ray.
fn hit_points<'a>(
    frame: &'a Frame,
    basis: &'a CameraBasis,
) -> impl Iterator<Item = (u32, u32, f64, DVec3)> + 'a {
    let (w, h) = (frame.width, frame.height);
    (0..h).flat_map(move |y| (0..w).map(move |x| (x, y))).filter_map(move |(x, y)| {
        let t = f64::from(frame.depth(x, y));
        t.is_finite().then(|| (x, y, t, basis.origin + basis.ray_dir(w, h, x, y) * t))
    })
}

fn hits(frame: &Frame) -> usize {
    frame.pixels.iter().filter(|p| p.depth.is_finite()).count()
}

/// How far `b` is from being the same image as `a`: (pixels whose hit differs,
/// worst relative depth difference where both hit, worst sRGB difference /255).
fn difference(a: &Frame, b: &Frame) -> (usize, f64, u8) {
    let mask =
        a.pixels.iter().zip(&b.pixels).filter(|(p, q)| p.depth.is_finite() != q.depth.is_finite()).count();
    let depth = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(p, q)| p.depth.is_finite() && q.depth.is_finite())
        .map(|(p, q)| (f64::from(p.depth) - f64::from(q.depth)).abs() / f64::from(p.depth))
        .fold(0.0, f64::max);
    let colour = a.to_srgb8().iter().zip(b.to_srgb8().iter()).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0);
    (mask, depth, colour)
}

/// Prints how far `b` is from `a` and asserts the same image.
fn assert_same_image(a: &Frame, b: &Frame, what: &str) {
    let (mask, depth, colour) = difference(a, b);
    println!("{what}: {mask} hit differences, depth {depth:.2e} relative, colour {colour}/255");
    let limit = (a.pixels.len() as f64 * 0.0005) as usize;
    assert!(mask <= limit, "{what}: hit masks differ at {mask} pixels (limit {limit})");
    assert!(depth <= 1e-3, "{what}: depth differs by {depth:.2e} relative");
    assert!(colour <= 2, "{what}: colour differs by {colour}/255");
}

/// A small scene with a floor, a blend and a box, scaled by `scale` about the
/// origin and then moved by `offset`, with its camera, light and far distance.
fn placed_scene(offset: DVec3, scale: f64) -> Scene {
    let shape = sphere(1.0)
        .translate(Vec3::new(0.0, 1.0, 0.0))
        .smooth_union(cube(Vec3::splat(0.5)).translate(Vec3::new(1.4, 0.5, 0.2)), 0.3)
        .union(sphere(0.4).translate(Vec3::new(-1.5, 0.4, 0.8)))
        .union(ground());
    // Scaled even at 1, so every scale has the same tree (and so the same clip pieces).
    #[allow(clippy::cast_possible_truncation)]
    let shape = shape.scale(scale as f32);
    let place = |p: DVec3| (p * scale + offset).to_array();
    Scene::new(shape.translate_by(offset.to_array().map(Into::into)))
        .with_camera(place(DVec3::new(2.0, 2.5, 6.0)), place(DVec3::new(0.0, 0.6, 0.0)), 50.0)
        .with_light(place(DVec3::new(4.0, 8.0, 6.0)), 8.0)
        .with_max_dist(100.0 * scale)
}

fn render_placed(renderer: &Renderer, offset: DVec3, scale: f64) -> Frame {
    let compiled = compile_scene(placed_scene(offset, scale), "placed");
    let mut settings = RenderSettings::new(160, 90);
    // The one length among the settings the default render uses.
    #[allow(clippy::cast_possible_truncation)]
    let start = (f64::from(settings.shadow_start) * scale) as f32;
    settings.shadow_start = start;
    renderer.render(&compiled, &settings).expect("render")
}

/// The same scene and camera moved 1e3 … 1e7 from the origin render the same
/// image: the frame is evaluated relative to the camera (the host moves the
/// scene's world-space offsets by −eye in f64), so float32 never sees the offset.
#[test]
fn a_scene_far_from_the_origin_renders_the_same_image() {
    let Some(ctx) = validated() else { return };
    let near = render_placed(ctx.renderer(), DVec3::ZERO, 1.0);
    assert!(hits(&near) > 5000, "the scene is in view");
    for exponent in 3..=7 {
        let s = 10f64.powi(exponent);
        let far = render_placed(ctx.renderer(), DVec3::new(s, 0.37 * s, -0.71 * s), 1.0);
        assert_same_image(&near, &far, &format!("offset 1e{exponent}"));
    }
}

/// The same scene scaled by 1e-4 … 1e4 about the origin, camera, light, far
/// distance and shadow start scaled alike: the same image (relative thresholds
/// and difference steps scale with the pixel footprint; float32 is scale-free
/// away from its range limits).
#[test]
fn a_scaled_scene_renders_the_same_image() {
    let Some(ctx) = validated() else { return };
    let unit = render_placed(ctx.renderer(), DVec3::ZERO, 1.0);
    for exponent in [-4, -2, 2, 4] {
        let scale = 10f64.powi(exponent);
        let scaled = render_placed(ctx.renderer(), DVec3::ZERO, scale);
        // Depth compares in the scaled units.
        let mut rescaled = scaled.clone();
        for p in &mut rescaled.pixels {
            #[allow(clippy::cast_possible_truncation)]
            let d = (f64::from(p.depth) / scale) as f32;
            p.depth = d;
        }
        assert_same_image(&unit, &rescaled, &format!("scale 1e{exponent}"));
    }
}

/// Twisted and bent boxes at rates 1, 2 and 4: the Lipschitz divisors keep
/// every step safe, so against the f64 reference no ray passes through the
/// surface: no hit/miss mismatch, and no hit deeper than the reference's by a
/// footprint. (A ray may stop short where it passes within its threshold of an
/// edge before reaching the face behind: that is within the default p99 bound.)
#[test]
fn twists_and_bends_up_to_rate_4_never_overshoot() {
    let Some(ctx) = validated() else { return };
    let shapes = [1.0_f32, 2.0, 4.0].into_iter().flat_map(|rate| {
        [
            ("twist", rate, cube(Vec3::new(0.5, 1.2, 0.5)).twist(rate, 0.0)),
            ("bend", rate, cube(Vec3::new(0.8, 0.2, 0.4)).bend(rate).translate(Vec3::new(0.0, 0.3, 0.0))),
        ]
    });
    for (kind, rate, shape) in shapes {
        let shape = shape.translate(Vec3::new(0.0, 1.2, 0.0)).union(ground());
        let scene = compile(shape, [2.5, 2.0, 3.5], [0.0, 1.1, 0.0], kind);
        let settings = RenderSettings::new(160, 90);
        let frame = ctx.renderer().render(&scene, &settings).expect("render");
        let reference = Reference::cached(&scene.scene, &settings, &cache_dir()).expect("reference");
        let e = compare(&frame, &reference);
        let mut overshoots = 0;
        for y in 0..settings.height {
            for x in 0..settings.width {
                let r = reference.at(x, y);
                let gpu = f64::from(frame.depth(x, y));
                if r.kind == 1 && gpu.is_finite() && gpu - r.depth > reference.pixel_cone * r.depth {
                    overshoots += 1;
                }
            }
        }
        println!(
            "{kind} rate {rate}: {} mismatches, {overshoots} overshoots, depth p99 {:.4} max {:.4} footprints, {} capped",
            e.mismatches,
            e.depth_p99,
            e.depth_max,
            frame.capped()
        );
        assert_eq!(e.mismatches, 0, "{kind} rate {rate}: rays through the surface or short of it");
        assert_eq!(overshoots, 0, "{kind} rate {rate}: hits beyond the surface");
        assert!(e.depth_p99 <= 0.1, "{kind} rate {rate}: p99 depth error {} footprints", e.depth_p99);
    }
}

/// Sphere normals at the default tetrahedron step, with the sphere and camera
/// 0 … 1e4 from the origin: within 1° of the analytic normal at every hit.
#[test]
fn normals_stay_within_a_degree_far_from_the_origin() {
    let Some(ctx) = validated() else { return };
    for exponent in [0, 2, 3, 4] {
        let s = if exponent == 0 { 0.0 } else { 10f64.powi(exponent) };
        let centre = DVec3::new(s, 0.5 * s, -0.3 * s);
        let eye = centre + DVec3::new(0.8, 0.6, 3.0);
        let shape = sphere(1.0).translate_by(centre.to_array().map(Into::into));
        let scene = compile(shape, eye.to_array(), centre.to_array(), "far sphere");
        let frame = ctx.renderer().render(&scene, &RenderSettings::new(W, H)).expect("render");
        let basis = Camera::looking_at(eye, centre, DVec3::Y, 50.0).basis().expect("camera");
        let mut worst = 0.0_f64;
        let mut n = 0;
        for (x, y, _, hit) in hit_points(&frame, &basis) {
            let truth = (hit - centre).normalize();
            let gpu = DVec3::from_array(frame.normal(x, y).map(f64::from));
            worst = worst.max(gpu.dot(truth).clamp(-1.0, 1.0).acos().to_degrees());
            n += 1;
        }
        println!("sphere at offset {s:e}: {n} hits, worst normal error {worst:.3}°");
        assert!(n > 1000, "the sphere is in view");
        assert!(worst <= 1.0, "offset {s:e}: normal off by {worst:.3}°");
    }
}

/// Normals at the creases of a rotated box, against its analytic face normals,
/// at the default tetrahedron step h (half a pixel footprint at the hit). The
/// samples lie √3·h from the hit along the world's diagonals, so one of them
/// sees a neighbouring face only within √6·h of an edge (its depth below one
/// face plus its offset towards the other): farther from every edge the normal
/// is within 1°. Nearer, any normal in the crease's normal cone (the unit
/// vectors a·n1 + b·n2 (+ c·n3 at a corner), a, b, c ≥ 0) is right at the
/// pixel's scale; the tetrahedron is not symmetric about the edge, so its normal
/// leaves that cone: the stated bound is 25° from it (12° for central
/// differences, 6 samples and symmetric per axis; measured worst: README).
#[test]
fn normals_at_creases_stay_near_the_crease() {
    let Some(ctx) = validated() else { return };
    let half = DVec3::new(0.8, 0.6, 0.5);
    let (axis, angle) = (DVec3::new(1.0, 1.0, 0.3).normalize(), 0.7);
    let shape = cube(half.as_vec3()).rotate(axis.as_vec3(), angle as f32);
    let (eye, look) = (DVec3::new(2.0, 1.6, 2.8), DVec3::ZERO);
    let scene = compile(shape, eye.to_array(), look.to_array(), "crease");
    let (w, h) = (160, 90);
    let basis = Camera::looking_at(eye, look, DVec3::Y, 50.0).basis().expect("camera");
    let to_object = glam::DMat3::from_axis_angle(axis, angle).transpose();
    for (normals, bound) in [(Normals::Tetrahedron, 25.0), (Normals::Central, 12.0)] {
        let settings = RenderSettings { normals, ..RenderSettings::new(w, h) };
        let frame = ctx.renderer().render(&scene, &settings).expect("render");
        // [pixels, worst angle to the normal cone] for faces, edges and corners.
        let mut worst = [(0, 0.0_f64); 3];
        for (x, y, t, hit) in hit_points(&frame, &basis) {
            let q = to_object * hit;
            let step = 0.5 * basis.pixel_cone(h) * t;
            let n = to_object * DVec3::from_array(frame.normal(x, y).map(f64::from));
            // The face the hit lies on and the faces within √6·h of it.
            let face =
                (0..3).max_by(|&a, &b| (q[a].abs() / half[a]).total_cmp(&(q[b].abs() / half[b]))).unwrap();
            let faces: Vec<usize> =
                (0..3).filter(|&i| i == face || half[i] - q[i].abs() < 6f64.sqrt() * step).collect();
            // The nearest direction of the normal cone: n's components on the
            // (orthonormal) face normals, the negative ones clamped to 0.
            let mut nearest = DVec3::ZERO;
            for &i in &faces {
                nearest[i] = (n[i] * q[i].signum()).max(0.0) * q[i].signum();
            }
            let off =
                nearest.try_normalize().map_or(180.0, |m| n.dot(m).clamp(-1.0, 1.0).acos().to_degrees());
            let slot = &mut worst[faces.len() - 1];
            *slot = (slot.0 + 1, slot.1.max(off));
        }
        let [faces, edges, corners] = worst;
        println!(
            "crease, {normals:?}: {} face pixels, worst {:.3}°; {} edge pixels, worst {:.2}° \
             from the cone; {} corner pixels, worst {:.2}°",
            faces.0, faces.1, edges.0, edges.1, corners.0, corners.1
        );
        assert!(faces.0 > 1000 && edges.0 > 100, "the box and its edges are in view");
        assert!(faces.1 <= 1.0, "normal off by {:.3}° away from the creases", faces.1);
        assert!(
            edges.1.max(corners.1) <= bound,
            "{normals:?}: a crease normal {:.2}° from its cone",
            edges.1.max(corners.1)
        );
    }
}

/// Soft shadows under a directional light 5° above the horizon, cast by a box
/// and a sphere across a floor: on every floor pixel the shadow factor stays
/// within the shading tests' banding bound, 0.02, of the same soft shadow
/// computed with 100,000 tiny steps over the first 30 units of the shadow ray
/// (beyond them the ray is above everything and k·d/t only grows). The light
/// is directional so the floor's own term, k·sin 5° = 1.39, stays above 1: a
/// point light seen lower than 3.6° (k = 16) darkens the floor by itself, and
/// that plateau hides narrow dips from the sampling; and it lies 30° off the
/// box's faces, since a shadow ray along a face, a step of its tiny distance at
/// a time, runs out of its 256 steps before the face ends (README, stability
/// table, for both).
#[test]
fn shadows_under_a_grazing_light_do_not_band() {
    use rayon::prelude::*;
    let Some(ctx) = validated() else { return };
    let elevation = 5f64.to_radians();
    // 30° off the box's faces: a shadow ray along a face runs out of steps (below).
    let azimuth = 30f64.to_radians();
    let towards =
        DVec3::new(elevation.cos() * azimuth.cos(), elevation.sin(), elevation.cos() * azimuth.sin());
    let shape = cube(Vec3::new(0.5, 0.7, 0.5))
        .translate(Vec3::new(0.0, 0.7, 0.0))
        .union(sphere(0.5).translate(Vec3::new(0.3, 0.5, 1.6)))
        .union(ground());
    let mut scene = Scene::new(shape).with_camera([-2.0, 5.0, 6.0], [-5.0, 0.0, 0.5], 55.0);
    scene.lights.clear();
    let scene = compile_scene(scene.with_directional_light(towards.to_array(), 1.0, 16.0), "low light");
    let settings = RenderSettings::new(96, 54);
    let frame = ctx.renderer().render(&scene, &settings).expect("render");
    let points = marcher::testing::floor_points(&scene, &settings, &frame);
    assert!(points.len() > 2000, "only {} floor pixels", points.len());
    let lowered = scene.lower(0.0).expect("lower");
    let cone = scene.camera().basis().expect("camera").pixel_cone(settings.height);
    let gpu_points: Vec<[f32; 3]> = points.iter().map(|p| p.as_vec3().to_array()).collect();
    let reference: Vec<f64> = points
        .par_iter()
        .map(|p| {
            marcher::testing::soft_shadow_reference(
                &lowered.root,
                *p,
                *p + towards * 30.0,
                16.0,
                f64::from(settings.shadow_start),
                100_000,
                |t| settings.shadow_threshold(cone, t, 16.0),
            )
        })
        .collect();
    let penumbra = reference.iter().filter(|&&r| r > 0.02 && r < 0.98).count();
    for shadows in [Shadows::Soft, Shadows::Improved] {
        for refine in [8, 0] {
            let s = RenderSettings { shadows, shadow_refine: refine, ..settings.clone() };
            let gpu = ctx.renderer().probe_shadows(&scene, &s, &gpu_points, 0).expect("probe");
            let worst =
                gpu.iter().zip(&reference).map(|(g, r)| (f64::from(*g) - r).abs()).fold(0.0, f64::max);
            println!(
                "{shadows:?}, refine {refine}: {penumbra} penumbra pixels, max |kd - kd_ref| {worst:.3}"
            );
            if shadows == Shadows::Soft && refine == 8 {
                assert!(penumbra > 100, "the penumbra is in view ({penumbra} pixels)");
                assert!(worst <= 0.02, "banding {worst:.3} under a 5° light");
            }
        }
    }
}

/// Repetition seen from cell 100,000: the same geometry as from cell 0, no seams
/// (the host moves the repetition's input by the camera modulo the period), and
/// at cell 0 the depth error against the f64 reference, cell borders included,
/// within the default bound (p99 ≤ 0.1 footprint).
#[test]
fn repetition_far_from_the_origin_has_no_seams() {
    let Some(ctx) = validated() else { return };
    let period = 2.0;
    let render = |cells: f64| {
        let shift = DVec3::new(cells * period, 0.0, cells * period);
        let eye = DVec3::new(0.3, 2.0, 0.7) + shift;
        let look = DVec3::new(3.0, 0.4, 5.0) + shift;
        let shape =
            sphere(0.4).translate(Vec3::new(0.0, 0.4, 0.0)).repeat(Vec3::new(2.0, 0.0, 2.0)).union(ground());
        let scene = Scene::new(shape)
            .with_camera(eye.to_array(), look.to_array(), 60.0)
            .with_directional_light([0.4, 1.0, 0.3], 1.0, 8.0);
        let compiled = compile_scene(scene, "grid");
        let frame = ctx.renderer().render(&compiled, &RenderSettings::new(160, 90)).expect("render");
        (compiled, frame)
    };
    let (grid, home) = render(0.0);
    let reference =
        Reference::cached(&grid.scene, &RenderSettings::new(160, 90), &cache_dir()).expect("reference");
    let e = compare(&home, &reference);
    println!(
        "cell 0 against the reference: depth p99 {:.4} footprints, {} mismatches",
        e.depth_p99, e.mismatches
    );
    assert!(e.depth_p99 <= 0.1, "cell 0: p99 depth error {} footprints", e.depth_p99);
    assert_eq!(e.mismatches, 0, "cell 0: hit mismatches against the reference");
    assert!(hits(&home) > 5000, "the grid is in view");
    for cells in [1e3, 1e5] {
        let (_, away) = render(cells);
        let (mask, depth, colour) = difference(&home, &away);
        println!("cell {cells:e}: {mask} hit differences, depth {depth:.2e} relative, colour {colour}/255");
        // Geometry only: the soft shadows of far floor points through the grid
        // depend on which dips of d/t the shadow ray's sampling finds, which a
        // 1-ulp change of the point can change (measured: up to 148/255 at cell
        // 1e3), so colour is not compared.
        assert!(mask <= home.pixels.len() / 2000, "cell {cells:e}: hit masks differ at {mask} pixels");
        assert!(depth <= 1e-3, "cell {cells:e}: depth differs by {depth:.2e} relative");
    }
}

/// A camera inside a sphere of radius 2: marching by |d| from the side the ray
/// starts on finds the inside surface, for every strategy. Each pixel's depth is
/// checked against the analytic exit distance t = −b + √(b² − c).
#[test]
fn a_camera_inside_a_sphere_sees_its_inside_surface() {
    let Some(ctx) = validated() else { return };
    let (eye, look) = ([0.3, 0.2, 0.5], [0.3, 0.2, 5.0]);
    let scene = compile(sphere(2.0), eye, look, "inside");
    let camera = Camera::looking_at(DVec3::from(eye), DVec3::from(look), DVec3::Y, 50.0);
    let basis = camera.basis().expect("camera");
    for strategy in Strategy::ALL {
        let mut settings = RenderSettings::new(W, H);
        settings.set_strategy(strategy);
        let frame = ctx.renderer().render(&scene, &settings).expect("render");
        assert_eq!(non_finite(&frame), 0, "{strategy:?}: NaN or Inf");
        assert_eq!(hits(&frame), (W * H) as usize, "{strategy:?}: every ray hits the inside");
        let mut worst = 0.0_f64;
        for y in 0..H {
            for x in 0..W {
                let rd = basis.ray_dir(W, H, x, y);
                let o = basis.origin;
                let b = o.dot(rd);
                let t = -b + (b * b - (o.length_squared() - 4.0)).sqrt();
                let rel = (f64::from(frame.depth(x, y)) - t).abs() / t;
                worst = worst.max(rel);
            }
        }
        println!("{strategy:?}: worst relative depth error {worst:.2e}");
        // Plain stops within eps = 0.001 of the surface: 0.001 / 1.5 at the nearest.
        assert!(worst < 1e-3, "{strategy:?}: depth off by {worst:.2e} of the distance");
    }
}

/// Degenerate parameters, built in Rust where the scene format would refuse them:
/// no NaN or Inf anywhere, and the results README's stability table states.
#[test]
fn degenerate_parameters_give_finite_images_and_the_stated_results() {
    let Some(ctx) = validated() else { return };
    let (eye, look) = ([0.0, 1.5, 6.0], [0.0, 0.5, 0.0]);
    let render = |root: Node, name: &str| {
        let frame =
            ctx.renderer().render(&compile(root, eye, look, name), &RenderSettings::new(W, H)).expect(name);
        assert_eq!(non_finite(&frame), 0, "{name}: NaN or Inf");
        frame
    };
    let floor_only = render(ground(), "floor");
    let floor = hits(&floor_only);
    // A zero radius or a zero-size box is a point: at most a pixel's worth of hits
    // where a ray passes within its threshold, never NaN from its normal.
    for (name, shape) in [
        ("zero-radius sphere", sphere(0.0).translate(Vec3::new(0.0, 0.5, 0.0))),
        ("zero-size box", cube(Vec3::ZERO).translate(Vec3::new(0.0, 0.5, 0.0))),
    ] {
        let f = render(shape.union(ground()), name);
        assert!(hits(&f).abs_diff(floor) <= 2, "{name}: {} hits against the floor's {floor}", hits(&f));
    }
    // Coincident surfaces: a union of a sphere with itself is the sphere.
    let ball = || sphere(0.5).translate(Vec3::new(0.0, 0.5, 0.0));
    let one = render(ball().union(ground()), "sphere");
    let twice = render(ball().union(ball()).union(ground()), "sphere twice");
    // Everything but the primitive count (one more sphere per evaluation) is equal.
    let uncounted =
        |f: &Frame| -> Vec<Pixel> { f.pixels.iter().map(|p| Pixel { primitive_evals: 0, ..*p }).collect() };
    assert!(
        uncounted(&one) == uncounted(&twice) && one.color == twice.color,
        "a union with itself changes nothing"
    );
    assert!(twice.primitive_evals() > one.primitive_evals());
    // The smooth union's blend vanishes as k → 0: k = 1e-30 and k = 0 render the union.
    for k in [1e-30_f32, 0.0] {
        let blended = render(ball().smooth_union(cube(Vec3::splat(0.3)), k).union(ground()), "k to 0");
        let plain = render(ball().union(cube(Vec3::splat(0.3))).union(ground()), "union");
        assert_eq!(hits(&blended), hits(&plain), "k = {k}: the hit mask is the union's");
    }
    // The pow blend of distances at or below zero is their min: a sphere inside a
    // box blended with the box renders as the box.
    let inner =
        render(cube(Vec3::splat(0.6)).pow_blend(sphere(0.3), 8.0).union(ground()), "pow blend inside");
    let bare = render(cube(Vec3::splat(0.6)).union(ground()), "box");
    assert_eq!(hits(&inner), hits(&bare), "the pow blend inside both is min");
}

/// A flat floor under a light 5° above the horizon: no acne. Every floor pixel is
/// fully lit, so with one material and no highlight every hit has the same
/// colour, for each shadow method.
#[test]
fn a_floor_under_a_grazing_light_shows_no_acne() {
    let Some(ctx) = validated() else { return };
    let elevation = 5f64.to_radians();
    let mut scene = Scene::new(ground().material("matte"))
        .with_material("matte", [0.6, 0.6, 0.6], 0.0)
        .with_camera([0.0, 3.0, 8.0], [0.0, 0.0, -4.0], 60.0);
    scene.lights.clear();
    let scene = scene.with_directional_light([elevation.cos(), elevation.sin(), 0.0], 1.0, 8.0);
    let scene = compile_scene(scene, "grazing");
    for shadows in [Shadows::Hard, Shadows::Soft, Shadows::Improved] {
        let settings = RenderSettings { shadows, ..RenderSettings::new(160, 90) };
        let frame = ctx.renderer().render(&scene, &settings).expect("render");
        let srgb = frame.to_srgb8();
        let floor: Vec<usize> =
            (0..frame.pixels.len()).filter(|&i| frame.pixels[i].depth.is_finite()).collect();
        assert!(floor.len() > 5000, "the floor is in view");
        let spread = (0..3)
            .map(|c| {
                let v: Vec<u8> = floor.iter().map(|&i| srgb[4 * i + c]).collect();
                v.iter().max().unwrap() - v.iter().min().unwrap()
            })
            .max()
            .unwrap();
        println!("{shadows:?}: {} floor pixels, colour spread {spread}/255", floor.len());

        assert!(spread <= 1, "{shadows:?}: floor colours spread by {spread}/255 (acne)");
    }
}

/// Rays grazing a floor and the faces of a box (camera 0.05 above the floor,
/// looking along it past a box whose faces it sees nearly edge-on): no holes
/// against the f64 reference (no reference hit the renderer misses), and at
/// most 0.1% of rays capped, for the relative and relaxed strategies. The
/// lecture's loop (plain: absolute eps, 128 steps) is printed, not asserted: its
/// grazing rays running out of steps is what the other strategies fix.
#[test]
fn grazing_rays_leave_no_holes() {
    let Some(ctx) = validated() else { return };
    let shape = cube(Vec3::new(3.0, 0.6, 0.4)).translate(Vec3::new(0.0, 0.6, -6.0)).union(ground());
    let scene = compile(shape, [0.02, 0.05, 4.0], [0.0, 0.05, -20.0], "grazing");
    for strategy in Strategy::ALL {
        let mut settings = RenderSettings::new(160, 90);
        settings.set_strategy(strategy);
        let frame = ctx.renderer().render(&scene, &settings).expect("render");
        let reference = Reference::cached(&scene.scene, &settings, &cache_dir()).expect("reference");
        let mut holes = 0;
        for y in 0..settings.height {
            for x in 0..settings.width {
                if reference.at(x, y).kind == 1 && !frame.depth(x, y).is_finite() {
                    holes += 1;
                }
            }
        }
        let capped = frame.capped() as f64 / frame.pixels.len() as f64;
        if strategy == Strategy::Plain {
            println!("{strategy:?} (not asserted): {holes} holes, {:.3}% capped", 100.0 * capped);
            continue;
        }
        println!(
            "{strategy:?}: {holes} holes, {:.3}% capped, {} grazing",
            100.0 * capped,
            compare(&frame, &reference).grazing
        );
        assert_eq!(holes, 0, "{strategy:?}: holes where the reference hits");
        assert!(capped <= 0.001, "{strategy:?}: {:.3}% of rays capped", 100.0 * capped);
    }
}

// ---------------------------------------------------------------------------
// The property test over random scenes.
// ---------------------------------------------------------------------------

mod random {
    use glam::{Vec2, Vec3};
    use marcher::scene::builder::{
        box_frame, capped_cone, capped_cylinder, capped_torus, capsule, cube, cylinder, ellipsoid, hex_prism,
        link, octahedron, plane, round_box, round_cone, solid_angle, sphere, torus, tri_prism,
    };
    use marcher::scene::{lower, Aabb, Kind, MatrixOp, Node, Param, RepeatOptions, Scene};
    use proptest::prelude::*;

    fn v3(lo: f32, hi: f32) -> impl Strategy<Value = Vec3> {
        (lo..hi, lo..hi, lo..hi).prop_map(|(x, y, z)| Vec3::new(x, y, z))
    }

    /// A unit vector, near-uniform on the sphere.
    fn unit() -> impl Strategy<Value = Vec3> {
        v3(-1.0, 1.0).prop_filter("not near zero", |v| v.length() > 0.2).prop_map(Vec3::normalize)
    }

    fn bounds(n: &Node) -> Aabb {
        lower(&Scene::new(n.clone()), 0.0, "<random>").map_or(Aabb::INFINITE, |l| l.root.bounds)
    }

    fn p3(v: Vec3) -> [Param; 3] {
        v.to_array().map(Param::from)
    }

    fn leaf() -> impl Strategy<Value = Node> {
        prop_oneof![
            3 => (0.15f32..1.0).prop_map(sphere),
            3 => v3(0.05, 0.9).prop_map(cube),
            1 => (-0.5f32..0.5, -0.5f32..0.5, 0.1f32..0.6)
                .prop_map(|(x, z, r)| cylinder(Vec2::new(x, z), r)),
            2 => (0.3f32..0.9, 0.05f32..1.0).prop_map(|(a, f)| torus(a, a * f * 0.9)),
            1 => (0.0f32..1.2, 0.1f32..0.5).prop_map(|(h, r)| capsule(h, r)),
            1 => (v3(0.1, 0.8), 0.0f32..1.0).prop_map(|(b, f)| round_box(b, b.min_element() * f)),
            1 => v3(0.1, 0.9).prop_map(ellipsoid),
            1 => (0.1f32..1.5, 0.1f32..0.7).prop_map(|(h, r)| capped_cylinder(h, r)),
            1 => (0.2f32..1.0).prop_map(octahedron),
            1 => (v3(0.2, 0.9), 0.1f32..1.0).prop_map(|(b, f)| box_frame(b, b.min_element() * f)),
            1 => (0.1f32..1.2, 0.0f32..0.7, 0.05f32..0.7).prop_map(|(h, a, b)| capped_cone(h, a, b)),
            1 => (0.2f32..1.2, 0.05f32..0.5, 0.0f32..0.95)
                .prop_map(|(h, a, f)| round_cone(h, a, (a - f * h).max(0.02))),
            1 => (0.1f32..0.7, 0.1f32..1.2).prop_map(|(r, h)| hex_prism(r, h)),
            1 => (0.1f32..0.6, 0.1f32..1.2).prop_map(|(r, h)| tri_prism(r, h)),
            1 => (0.3f32..0.9, 0.05f32..0.9, 0.2f32..std::f32::consts::PI).prop_map(|(a, f, t)| capped_torus(a, a * f * 0.5, t)),
            1 => (0.0f32..1.0, 0.2f32..0.6, 0.05f32..0.9).prop_map(|(l, a, f)| link(l, a, a * f * 0.5)),
            1 => (0.1f32..3.0, 0.2f32..1.0).prop_map(|(t, r)| solid_angle(t, r)),
            1 => (unit(), -1.0f32..1.0).prop_map(|(n, h)| plane(n, h)),
        ]
    }

    /// A twist of `child` at `rate`, where the child is bounded about the y axis
    /// (the twist's Lipschitz factor needs its radius), else the child itself.
    fn twisted(child: Node, rate: f32, offset: f32) -> Node {
        if bounds(&child).radius_about_y().is_finite() {
            child.twist(rate, offset)
        } else {
            child
        }
    }

    /// A bend of `child` at `rate`, where the child is bounded in x and y (the
    /// bend's Lipschitz factor needs its radius about z), else the child itself.
    fn bent(child: Node, rate: f32) -> Node {
        let b = bounds(&child);
        if b.min.x.is_finite() && b.max.x.is_finite() && b.min.y.is_finite() && b.max.y.is_finite() {
            child.bend(rate)
        } else {
            child
        }
    }

    /// Repetition along the axes in `mask` whose extent is bounded, with a period
    /// `spacing` times the copy's width, so copies never overlap; where `count`
    /// is not 0, that many copies along each such axis, sized by cell from half
    /// to full.
    fn repeated(child: Node, mask: u8, spacing: f32, count: u32) -> Node {
        let b = bounds(&child);
        let mut period = Vec3::ZERO;
        for i in 0..3 {
            #[allow(clippy::cast_possible_truncation)]
            let extent = b.min[i].abs().max(b.max[i].abs()) as f32;
            if mask & (1 << i) != 0 && extent.is_finite() {
                period[i] = 2.0 * extent * spacing;
            }
        }
        if period == Vec3::ZERO {
            child
        } else if count > 0 {
            let counts = [0, 1, 2].map(|i| if period[i] > 0.0 { count } else { 0 });
            child.repeat_with(
                period,
                RepeatOptions { count: counts, sizes: [0.5, 1.0], ..RepeatOptions::default() },
            )
        } else {
            child.repeat(period)
        }
    }

    /// A random scene tree: at most 6 levels, nodes and parameters in the ranges
    /// the scene format accepts.
    pub fn tree() -> impl Strategy<Value = Node> {
        leaf().prop_recursive(5, 32, 3, |inner| {
            let two = || (inner.clone(), inner.clone());
            prop_oneof![
                3 => prop::collection::vec(inner.clone(), 2..=3).prop_map(|c| Node::new(Kind::union(c))),
                1 => two().prop_map(|(a, b)| a.intersection(b)),
                1 => two().prop_map(|(a, b)| a.difference(b)),
                2 => (two(), 0.02f32..0.8).prop_map(|((a, b), k)| a.smooth_union(b, k)),
                1 => (two(), 1.0f32..16.0).prop_map(|((a, b), k)| a.pow_blend(b, k)),
                1 => (two(), 0.02f32..0.8).prop_map(|((a, b), k)| a.smooth_intersection(b, k)),
                1 => (two(), 0.02f32..0.8).prop_map(|((a, b), k)| a.smooth_difference(b, k)),
                1 => (two(), 0.02f32..0.8).prop_map(|((a, b), k)| a.exp_smooth_union(b, k)),
                3 => (inner.clone(), v3(-1.5, 1.5)).prop_map(|(c, by)| c.translate(by)),
                2 => (inner.clone(), unit(), -3.2f32..3.2).prop_map(|(c, a, t)| c.rotate(a, t)),
                1 => (inner.clone(), 0.3f32..2.5).prop_map(|(c, s)| c.scale(s)),
                1 => (inner.clone(), v3(0.4, 2.0), unit(), -3.2f32..3.2, v3(-1.0, 1.0)).prop_map(
                    |(c, s, axis, angle, t)| {
                        c.matrix(vec![
                            MatrixOp::Scale(p3(s)),
                            MatrixOp::Rotate { axis: p3(axis), angle: angle.into() },
                            MatrixOp::Translate(p3(t)),
                        ])
                    }
                ),
                1 => (inner.clone(), v3(-3.2, 3.2)).prop_map(|(c, a)| c.rotate_euler(a)),
                1 => (inner.clone(), v3(0.4, 2.0)).prop_map(|(c, s)| c.scale_xyz(s)),
                1 => (inner.clone(), unit(), -1.0f32..1.0).prop_map(|(c, n, h)| c.mirror(n, h)),
                1 => (inner.clone(), 0.01f32..0.3).prop_map(|(c, r)| c.round(r)),
                1 => (inner.clone(), 0.01f32..0.2).prop_map(|(c, t)| c.onion(t)),
                1 => (inner.clone(), v3(0.0, 0.8)).prop_map(|(c, h)| c.elongate(h)),
                1 => (inner.clone(), 0.0f32..4.0, -1.0f32..1.0).prop_map(|(c, r, o)| twisted(c, r, o)),
                1 => (inner.clone(), -4.0f32..4.0).prop_map(|(c, r)| bent(c, r)),
                1 => (inner.clone(), 1u8..8, 1.05f32..2.0, 0u32..4).prop_map(|(c, m, s, n)| repeated(c, m, s, n)),
            ]
        })
    }

    /// A camera 3 … 10 from the origin in a random direction, looking near it.
    pub fn camera() -> impl Strategy<Value = ([f64; 3], [f64; 3], f64)> {
        (unit(), 3.0f64..10.0, v3(-0.5, 0.5), 30.0f64..75.0).prop_map(|(dir, dist, look, fov)| {
            ((dir.as_dvec3() * dist).to_array(), look.as_dvec3().to_array(), fov)
        })
    }
}

/// 200 random scenes (trees up to 6 levels of every node kind, parameters in
/// their valid ranges) under random cameras, at 64×36, default settings, against
/// the f64 reference: no NaN or Inf pixel; at most 1% of rays capped; no hit
/// where the reference's |d| at the hit point exceeds 10 hit thresholds; hit
/// masks agree on at least 99.9% of the pixels the reference does not call
/// grazing. Fixed seed; each scene also goes through the scene format (written
/// and parsed back), so its values pass the file checks.
#[test]
fn random_scenes_trace_without_nan_caps_or_false_hits() {
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let cases = 200;
    let config = Config { cases, failure_persistence: None, max_shrink_iters: 64, ..Config::default() };
    let runner =
        || TestRunner::new_with_rng(config.clone(), TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]));
    let strategy = (random::tree(), random::camera());
    // The cases run on every core; a failure is run again through proptest's
    // runner (same seed, so the same cases), which shrinks it.
    let values = std::cell::RefCell::new(Vec::new());
    runner()
        .run(&strategy, |case| {
            values.borrow_mut().push(case);
            Ok(())
        })
        .expect("the cases");
    let values = values.into_inner();
    let Some(results) = par_map(&values, random_case) else { return };
    if let Some(failure) = results.iter().find_map(|r| r.as_ref().err()) {
        let ctx = validated().expect("a context");
        let shrunk = runner().run(&strategy, |case| {
            random_case(ctx.renderer(), &case).map(|_| ()).map_err(proptest::test_runner::TestCaseError::fail)
        });
        let shrunk = match shrunk {
            Err(proptest::test_runner::TestError::Fail(reason, _)) => reason.to_string(),
            other => format!("{other:?}"),
        };
        panic!("{failure}\nshrunk by proptest to: {shrunk}");
    }
    let worst =
        results.iter().flatten().fold((0, 0, 0.0f64), |w, r| (w.0.max(r.0), w.1.max(r.1), w.2.max(r.2)));
    let (m, c, r) = worst;
    println!("{cases} random scenes: worst {m} mismatches, {c} capped, |d| {r:.2} thresholds");
}

/// One case of the random-scene test: its (hit mismatches, capped rays, worst
/// |d| at a hit in hit thresholds), or what failed, with the scene's text.
fn random_case(
    renderer: &Renderer,
    (root, (eye, look, fov)): &(Node, ([f64; 3], [f64; 3], f64)),
) -> Result<(u64, u64, f64), String> {
    let (w, h) = (64, 36);
    let scene = Scene::new(root.clone()).with_camera(*eye, *look, *fov);
    let text = marcher::scene::to_text(&scene);
    let parsed = marcher::scene::parse(&text, "<random>").map_err(|e| format!("{e}\n{text}"))?;
    if parsed != scene {
        return Err(format!("the scene format does not keep the scene\n{text}"));
    }
    let compiled = CompiledScene::from_scene(scene, "random", "<random>", Some(&cache_dir()))
        .map_err(|e| format!("{e}\n{text}"))?;
    let settings = RenderSettings::new(w, h);
    let frame = renderer.render(&compiled, &settings).expect("render");
    // Hits only: shadow rays change no hit, and they are most of the reference's time.
    let unshadowed = RenderSettings { shadows: Shadows::None, ..settings.clone() };
    let reference = Reference::cached(&compiled.scene, &unshadowed, &cache_dir()).expect("reference");
    let lowered = compiled.lower(0.0).expect("lowers");
    let basis =
        Camera::looking_at(DVec3::from(*eye), DVec3::from(*look), DVec3::Y, *fov).basis().expect("camera");
    let bad = non_finite(&frame);
    if bad > 0 {
        return Err(format!("{bad} NaN or Inf pixels\n{text}"));
    }
    let capped = frame.capped();
    if capped * 100 > u64::from(w * h) {
        return Err(format!("{capped} rays capped\n{text}"));
    }
    let mut false_hits = 0;
    let mut worst_ratio = 0.0f64;
    for (_, _, t, p) in hit_points(&frame, &basis) {
        let d = marcher::scene::eval::distance(&lowered.root, p).abs();
        let eps = settings
            .hit_threshold(reference.pixel_cone, t)
            .max(4.0 * 1.192_092_9e-7 * p.abs().max_element().max(t));
        worst_ratio = worst_ratio.max(d / eps);
        if d > 10.0 * eps {
            false_hits += 1;
        }
    }
    if false_hits > 0 {
        return Err(format!("{false_hits} hits farther than 10 thresholds from the surface\n{text}"));
    }
    let e = compare(&frame, &reference);
    if e.mismatches * 1000 > u64::from(w * h) {
        return Err(format!("{} hit mismatches\n{text}", e.mismatches));
    }
    Ok((e.mismatches, capped, worst_ratio))
}
