//! Numerical stability: the ways float32 sphere tracing is known to break, each
//! with its expected behaviour and a bound, under validation. So far: a scene far
//! from the origin, repetition far from the origin, a camera inside an object,
//! and degenerate parameters (issue #8 lists the rest).
//!
//! "Same image" means: hit masks equal except at most 0.05% of pixels, depth
//! within 1e-3 relative where both hit, sRGB colour within 2/255.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::cast_precision_loss)]

use glam::{DVec3, Vec3};
use marcher::render::{Camera, CompiledScene, Frame, RenderSettings, Renderer, Strategy};
use marcher::scene::builder::{cube, ground, sphere};
use marcher::scene::{Node, Scene};
use marcher::testing::{cache_dir, validated};

const W: u32 = 96;
const H: u32 = 54;

fn compile(root: Node, eye: [f64; 3], look_at: [f64; 3], name: &str) -> CompiledScene {
    let scene = Scene::new(root).with_camera(eye, look_at, 50.0);
    CompiledScene::from_scene(scene, name, "<stability>", Some(&cache_dir())).expect("compiles")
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
    let colour = a.to_srgb8().iter().zip(&b.to_srgb8()).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0);
    (mask, depth, colour)
}

fn assert_same_image(a: &Frame, b: &Frame, what: &str) {
    let (mask, depth, colour) = difference(a, b);
    let limit = (a.pixels.len() as f64 * 0.0005) as usize;
    assert!(mask <= limit, "{what}: hit masks differ at {mask} pixels (limit {limit})");
    assert!(depth <= 1e-3, "{what}: depth differs by {depth:.2e} relative");
    assert!(colour <= 2, "{what}: colour differs by {colour}/255");
}

/// A small scene with a floor, a blend and a box, moved by `offset` along with its
/// camera and light.
fn moved_scene(offset: DVec3) -> (Scene, DVec3, DVec3) {
    let shape = sphere(1.0)
        .translate(Vec3::new(0.0, 1.0, 0.0))
        .smooth_union(cube(Vec3::splat(0.5)).translate(Vec3::new(1.4, 0.5, 0.2)), 0.3)
        .union(sphere(0.4).translate(Vec3::new(-1.5, 0.4, 0.8)))
        .union(ground());
    let eye = DVec3::new(2.0, 2.5, 6.0) + offset;
    let look = DVec3::new(0.0, 0.6, 0.0) + offset;
    let light = DVec3::new(4.0, 8.0, 6.0) + offset;
    let scene = Scene::new(shape.translate_by(offset.to_array().map(Into::into)))
        .with_camera(eye.to_array(), look.to_array(), 50.0)
        .with_light(light.to_array(), 8.0);
    (scene, eye, look)
}

fn render_moved(renderer: &Renderer, offset: DVec3) -> Frame {
    let (scene, ..) = moved_scene(offset);
    let compiled =
        CompiledScene::from_scene(scene, "moved", "<stability>", Some(&cache_dir())).expect("compiles");
    renderer.render(&compiled, &RenderSettings::new(160, 90)).expect("render")
}

/// The same scene and camera moved 1e3 … 1e7 from the origin render the same
/// image: the frame is evaluated relative to the camera (the host moves the
/// scene's world-space offsets by −eye in f64), so float32 never sees the offset.
#[test]
fn a_scene_far_from_the_origin_renders_the_same_image() {
    let Some(ctx) = validated() else { return };
    let near = render_moved(ctx.renderer(), DVec3::ZERO);
    assert!(hits(&near) > 5000, "the scene is in view");
    for exponent in 3..=7 {
        let s = 10f64.powi(exponent);
        let offset = DVec3::new(s, 0.37 * s, -0.71 * s);
        let far = render_moved(ctx.renderer(), offset);
        let (mask, depth, colour) = difference(&near, &far);
        println!(
            "offset 1e{exponent}: {mask} hit differences, depth {depth:.2e} relative, colour {colour}/255"
        );
        assert_same_image(&near, &far, &format!("offset 1e{exponent}"));
    }
}

/// Repetition seen from cell 100,000: the same geometry as from cell 0, no seams
/// (the host moves the repetition's input by the camera modulo the period).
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
        let compiled =
            CompiledScene::from_scene(scene, "grid", "<stability>", Some(&cache_dir())).expect("compiles");
        ctx.renderer().render(&compiled, &RenderSettings::new(160, 90)).expect("render")
    };
    let home = render(0.0);
    assert!(hits(&home) > 5000, "the grid is in view");
    for cells in [1e3, 1e5] {
        let away = render(cells);
        let (mask, depth, colour) = difference(&home, &away);
        println!("cell {cells:e}: {mask} hit differences, depth {depth:.2e} relative, colour {colour}/255");
        // Geometry only: the soft shadows of far floor points through the grid
        // hinge on d < threshold tests that a 1-ulp change of the point flips
        // (measured: up to 148/255 at cell 1e3), so colour is not compared.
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
    for strategy in [Strategy::Plain, Strategy::Relative, Strategy::Relaxed] {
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
    assert!(one.pixels == twice.pixels && one.color == twice.color, "a union with itself changes nothing");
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
