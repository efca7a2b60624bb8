//! Numerical stability: the ways float32 sphere tracing is known to break, each
//! with its expected behaviour and a bound, under validation. So far: a scene far
//! from the origin, repetition far from the origin, a camera inside an object,
//! and degenerate parameters (issue #8 lists the rest).
//!
//! "Same image" means: hit masks equal except at most 0.05% of pixels, depth
//! within 1e-3 relative where both hit, sRGB colour within 2/255.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::cast_precision_loss)]

use glam::{DVec3, Vec3};
use marcher::reference::{compare, Reference};
use marcher::render::{Camera, CompiledScene, Frame, RenderSettings, Renderer, Shadows, Strategy};
use marcher::scene::builder::{cube, ground, sphere};
use marcher::scene::{Node, Scene};
use marcher::testing::{cache_dir, validated};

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

/// Twisted boxes at rates 1, 2 and 4: the twist's Lipschitz divisor keeps every
/// step safe, so against the f64 reference no ray passes through the surface: no
/// hit/miss mismatch, and no hit deeper than the reference's by a footprint. (A
/// ray may stop short where it passes within its threshold of an edge before
/// reaching the face behind: that is within the default p99 bound.)
#[test]
fn twists_up_to_rate_4_never_overshoot() {
    let Some(ctx) = validated() else { return };
    for rate in [1.0_f32, 2.0, 4.0] {
        let shape = cube(Vec3::new(0.5, 1.2, 0.5))
            .twist(rate, 0.0)
            .translate(Vec3::new(0.0, 1.2, 0.0))
            .union(ground());
        let scene = compile(shape, [2.5, 2.0, 3.5], [0.0, 1.1, 0.0], "twisted");
        let settings = RenderSettings::new(160, 90);
        let frame = ctx.renderer().render(&scene, &settings).expect("render");
        let reference = Reference::cached(&scene, &settings, &cache_dir()).expect("reference");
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
            "twist rate {rate}: {} mismatches, {overshoots} overshoots, depth p99 {:.4} max {:.4} footprints, {} capped",
            e.mismatches,
            e.depth_p99,
            e.depth_max,
            frame.capped()
        );
        assert_eq!(e.mismatches, 0, "rate {rate}: rays through the surface or short of it");
        assert_eq!(overshoots, 0, "rate {rate}: hits beyond the surface");
        assert!(e.depth_p99 <= 0.1, "rate {rate}: p99 depth error {} footprints", e.depth_p99);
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
        for y in 0..H {
            for x in 0..W {
                let depth = f64::from(frame.depth(x, y));
                if !depth.is_finite() {
                    continue;
                }
                let hit = basis.origin + basis.ray_dir(W, H, x, y) * depth;
                let truth = (hit - centre).normalize();
                let gpu = DVec3::from_array(frame.normal(x, y).map(f64::from));
                worst = worst.max(gpu.dot(truth).clamp(-1.0, 1.0).acos().to_degrees());
                n += 1;
            }
        }
        println!("sphere at offset {s:e}: {n} hits, worst normal error {worst:.3}°");
        assert!(n > 1000, "the sphere is in view");
        assert!(worst <= 1.0, "offset {s:e}: normal off by {worst:.3}°");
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
        let compiled = compile_scene(scene, "grid");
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
    for strategy in [Strategy::Plain, Strategy::Relative, Strategy::Relaxed] {
        let mut settings = RenderSettings::new(160, 90);
        settings.set_strategy(strategy);
        let frame = ctx.renderer().render(&scene, &settings).expect("render");
        let reference = Reference::cached(&scene, &settings, &cache_dir()).expect("reference");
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
