//! Shading, shadows, views and tracers, under validation, against independent
//! answers: CPU references, analytic intersections and geometric facts.

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use glam::{vec3, DVec3, Vec3};
use marcher::render::{
    Camera, CompiledScene, Frame, Lens, Normals, RenderSettings, Shadows, Strategy, Tracer, View,
};
use marcher::scene::builder::*;
use marcher::scene::{lower, Scene};
use marcher::testing::{cache_dir, floor_points, soft_shadow_reference, sphere_on_ground, validated};

/// Max |kd − kd_ref| over the floor pixels of a bundled scene, per light, and
/// the shadow-ray evaluations of the frame, for each of `variants` (settings
/// that differ in their shadows only, so the first one's floor points and one
/// reference serve them all).
fn shadow_errors(
    ctx: &marcher::testing::Validated,
    name: &str,
    variants: &[RenderSettings],
) -> Vec<(Vec<f64>, u64)> {
    use rayon::prelude::*;
    let scene = CompiledScene::bundled(name).expect("bundled");
    let frames: Vec<Frame> =
        variants.iter().map(|s| ctx.renderer().render(&scene, s).expect("render")).collect();
    let base = &variants[0];
    let points = floor_points(&scene, base, &frames[0]);
    assert!(points.len() > 2500, "{name}: only {} floor pixels", points.len());
    let lowered = lower(&scene.scene, 0.0, name).expect("lower");
    let gpu_points: Vec<[f32; 3]> = points.iter().map(|p| p.as_vec3().to_array()).collect();
    let uniforms = marcher::render::frame_uniforms(
        &scene,
        base,
        &scene.camera().basis().expect("camera"),
        Some(&lowered.root),
        DVec3::ZERO,
    );
    let cone = f64::from(uniforms.pixel_cone);
    // The reference's hit threshold is the shader's, which only the strategy
    // and eps set: the variants must share them.
    assert!(variants.iter().all(|v| v.strategy == base.strategy && v.eps == base.eps));
    let references: Vec<Vec<f64>> = scene
        .scene
        .lights
        .iter()
        .map(|light| {
            points
                .par_iter()
                .map(|p| {
                    soft_shadow_reference(
                        &lowered.root,
                        p.as_vec3().as_dvec3(),
                        DVec3::from_array(light.position),
                        light.shadow_k,
                        f64::from(base.shadow_start),
                        10_000,
                        |t| base.shadow_threshold(cone, t, light.shadow_k),
                    )
                })
                .collect()
        })
        .collect();
    variants
        .iter()
        .zip(&frames)
        .map(|(settings, frame)| {
            let worst = references
                .iter()
                .enumerate()
                .map(|(li, reference)| {
                    let gpu = ctx
                        .renderer()
                        .probe_shadows(&scene, settings, &gpu_points, li as u32)
                        .expect("probe");
                    gpu.iter().zip(reference).map(|(g, r)| (f64::from(*g) - r).abs()).fold(0.0, f64::max)
                })
                .collect();
            (worst, frame.map_evals().shadow)
        })
        .collect()
}

#[test]
fn soft_shadows_do_not_band() {
    // Banding: on the floor pixels of eight bundled scenes (`twist` shows too
    // little floor, `many`'s reference is slow), the soft shadow
    // kd = min(k·d/t) stays within 0.02 of the same shadow computed with
    // 10,000 tiny steps along the whole ray. The lecture's plain sphere steps pass the closest approach to
    // shapes beside the ray and miss it by far more; the refinement at each dip
    // of d/t (the default) finds it. The shader marches only the span where a
    // term can fall below 1 (shadow_span; `csg` and `lecture` hold
    // intersections, whose boxes grow by √3·t/k).
    let Some(ctx) = validated() else { return };
    for name in ["shadows", "lecture", "csg", "blend", "primitives", "transform", "spheres", "repeat"] {
        let base = RenderSettings::new(160, 90);
        let variants = [
            base.clone(),
            RenderSettings { shadow_refine: 0, ..base.clone() },
            RenderSettings { shadows: Shadows::Improved, ..base.clone() },
        ];
        let errors = shadow_errors(&ctx, name, &variants);
        let [(refined, cost), (plain, plain_cost), (improved, _)] = &errors[..] else { unreachable!() };
        println!(
            "{name}: max |kd - kd_ref| refined {refined:.3?} ({cost} shadow evaluations), \
             plain {plain:.3?} ({plain_cost}), improved {improved:.3?}"
        );
        for (r, p) in refined.iter().zip(plain) {
            assert!(*r <= 0.02, "{name}: banding {r:.3} with refinement");
            assert!(
                *p > *r,
                "{name}: the plain steps ({p:.3}) should band more than the refined ones ({r:.3})"
            );
        }
    }
}

#[test]
fn a_flat_floor_has_no_shadow_acne() {
    let Some(ctx) = validated() else { return };
    // A floor and nothing else: every floor point must be fully lit, for every
    // shadow kind, and every floor pixel the same colour (N·L is constant under a
    // directional light).
    let scene = Scene::new(ground()).with_directional_light([0.3, 1.0, 0.2], 1.0, 16.0);
    let mut scene = scene;
    scene.lights.remove(0);
    let compiled = CompiledScene::from_scene(scene, "floor", "floor", Some(&cache_dir())).expect("compile");
    for shadows in [Shadows::Hard, Shadows::Soft, Shadows::Improved] {
        let camera = Camera {
            origin: DVec3::new(0.0, 2.0, 6.0),
            look_at: DVec3::ZERO,
            up: DVec3::Y,
            lens: Lens::FovY(60.0),
        };
        let settings = RenderSettings { shadows, camera: Some(camera), ..RenderSettings::new(96, 54) };
        let frame = ctx.renderer().render(&compiled, &settings).expect("render");
        // Hard and soft shadow rays are marched only where the penumbra term can
        // fall below 1 (shadow_span): above a bare floor, nowhere.
        let evals = frame.map_evals().shadow;
        assert_eq!(evals == 0, shadows != Shadows::Improved, "{shadows:?}: {evals} shadow evaluations");
        let points = floor_points(&compiled, &settings, &frame);
        assert!(points.len() > 2000, "{shadows:?}: {} floor points", points.len());
        let g: Vec<[f32; 3]> = points.iter().map(|p| p.as_vec3().to_array()).collect();
        let kd = ctx.renderer().probe_shadows(&compiled, &settings, &g, 0).expect("probe");
        let darkest = kd.iter().copied().fold(1.0_f32, f32::min);
        assert_eq!(darkest, 1.0, "{shadows:?}: acne, a floor point has kd {darkest}");
        let lit: Vec<[f32; 4]> = (0..frame.width * frame.height)
            .filter(|i| frame.pixels[*i as usize].depth.is_finite())
            .map(|i| frame.color[i as usize])
            .collect();
        assert!(lit.windows(2).all(|w| (w[0][0] - w[1][0]).abs() < 1e-6), "{shadows:?}: floor not uniform");
    }
}

fn angle_deg(a: [f32; 3], b: DVec3) -> f64 {
    let a = DVec3::new(f64::from(a[0]), f64::from(a[1]), f64::from(a[2]));
    a.normalize().dot(b.normalize()).clamp(-1.0, 1.0).acos().to_degrees()
}

#[test]
fn every_normal_method_matches_the_analytic_sphere_normal() {
    let Some(ctx) = validated() else { return };
    let scene = sphere_on_ground().expect("scene");
    let ball = scene.scene.material_index("ball").expect("ball") as u32;
    let camera =
        Camera { origin: DVec3::new(0.0, 1.0, 4.0), look_at: DVec3::Y, up: DVec3::Y, lens: Lens::FovY(40.0) };
    for normals in [Normals::Forward, Normals::Central, Normals::Tetrahedron] {
        let settings = RenderSettings { normals, camera: Some(camera), ..RenderSettings::new(96, 96) };
        let frame = ctx.renderer().render(&scene, &settings).expect("render");
        let basis = camera.basis().expect("camera");
        let mut worst: f64 = 0.0;
        let mut n = 0;
        for y in 0..96 {
            for x in 0..96 {
                let d = f64::from(frame.depth(x, y));
                if !d.is_finite() || frame.pixels[(y * 96 + x) as usize].material != ball {
                    continue;
                }
                let p = basis.origin + basis.ray_dir(96, 96, x, y) * d;
                let truth = p - DVec3::Y;
                // Skip the silhouette and the contact with the floor.
                if truth.normalize().dot(-basis.ray_dir(96, 96, x, y)) < 0.3 || p.y < 0.3 {
                    continue;
                }
                worst = worst.max(angle_deg(frame.normal(x, y), truth));
                n += 1;
            }
        }
        assert!(n > 1000, "{normals:?}: {n} sphere pixels");
        assert!(worst < 0.5, "{normals:?}: normals off by up to {worst:.3}°");
        println!("{normals:?}: worst normal error {worst:.4}° over {n} pixels");
    }
}

#[test]
fn every_view_renders_what_it_says() {
    let Some(ctx) = validated() else { return };
    let scene = sphere_on_ground().expect("scene");
    let base = RenderSettings::new(80, 45);
    let shaded = ctx.renderer().render(&scene, &base).expect("shaded");
    let (cx, cy) = (40, 22); // on the sphere
    assert!(shaded.depth(cx, cy).is_finite());

    let steps =
        ctx.renderer().render(&scene, &RenderSettings { view: View::Steps, ..base.clone() }).expect("steps");
    // Brighter = more steps: order pixels by steps, and brightness follows.
    let lum = |f: &Frame, i: usize| f.color[i][0] + f.color[i][1] + f.color[i][2];
    let mut by_steps: Vec<usize> = (0..steps.pixels.len()).collect();
    by_steps.sort_by_key(|i| steps.pixels[*i].steps);
    let (few, many) = (by_steps[0], by_steps[by_steps.len() - 1]);
    assert!(steps.pixels[many].steps > steps.pixels[few].steps);
    assert!(lum(&steps, many) > lum(&steps, few), "more steps must be brighter");
    // Views change the colour, not the trace (a debug view skips the shading's evaluations).
    let trace = |f: &Frame| {
        f.pixels.iter().map(|p| (p.depth.to_bits(), p.steps, p.evals_primary)).collect::<Vec<_>>()
    };
    assert!(trace(&steps) == trace(&shaded), "views do not change the trace");

    let depth =
        ctx.renderer().render(&scene, &RenderSettings { view: View::Depth, ..base.clone() }).expect("depth");
    let (near, far) = (by_depth(&depth, true), by_depth(&depth, false));
    assert!(lum(&depth, near) > lum(&depth, far), "nearer must be brighter");

    let normals =
        ctx.renderer().render(&scene, &RenderSettings { view: View::Normals, ..base.clone() }).expect("n");
    for (c, p) in normals.color.iter().zip(&normals.pixels) {
        let n = [p.normal_x, p.normal_y, p.normal_z];
        for k in 0..3 {
            assert!((c[k] - (0.5 * n[k] + 0.5)).abs() < 1e-6 || !p.depth.is_finite());
        }
    }

    // The distance view: the slice z = 0 through the sphere's centre.
    let camera =
        Camera { origin: DVec3::new(0.0, 1.0, 5.0), look_at: DVec3::Y, up: DVec3::Y, lens: Lens::FovY(50.0) };
    let dist = RenderSettings {
        view: View::Distance,
        camera: Some(camera),
        slice_plane: [0.0, 0.0, 1.0, 0.0],
        ..base
    };
    let frame = ctx.renderer().render(&scene, &dist).expect("distance");
    let at = |x: u32, y: u32| frame.color(x, y);
    let centre = at(40, 22); // inside the sphere: cool (blue over red)
    let outside = at(4, 4); // far from everything: warm
    assert!(centre[2] > centre[0], "inside should be cool: {centre:?}");
    assert!(outside[0] > outside[2], "outside should be warm: {outside:?}");
    let white = frame.color.iter().filter(|c| c[0] > 0.95 && c[1] > 0.95 && c[2] > 0.95).count();
    assert!(white > 20, "no zero contour ({white} white pixels)");
}

fn by_depth(f: &Frame, nearest: bool) -> usize {
    let hits = (0..f.pixels.len()).filter(|i| f.pixels[*i].depth.is_finite());
    let key = |i: &usize| (f.pixels[*i].depth * 1e4) as i64;
    if nearest { hits.min_by_key(key) } else { hits.max_by_key(key) }.expect("hits")
}

#[test]
fn analytic_and_sphere_tracing_agree_on_spheres() {
    let Some(ctx) = validated() else { return };
    let scene = CompiledScene::bundled("spheres").expect("bundled");
    assert!(scene.analytic);
    let (w, h) = (320, 180);
    // Rays grazing the floor far out need hundreds of sphere-tracing steps (the
    // step shrinks with the angle to the floor); at the default cap of 128 those
    // beyond ~80 units are capped and count as misses. Give them room.
    // The lecture's plain loop (absolute eps) against "ray tracing 101".
    let mut base = RenderSettings::new(w, h);
    base.set_strategy(Strategy::Plain);
    base.max_steps = 2000;
    let sphere = ctx.renderer().render(&scene, &base).expect("sphere");
    let settings = RenderSettings { tracer: Tracer::Analytic, ..base };
    let analytic = ctx.renderer().render(&scene, &settings).expect("analytic");
    let hit = |f: &Frame, x: u32, y: u32| f.depth(x, y).is_finite();
    let mut rel = Vec::new();
    let mut mismatched = 0;
    for y in 0..h {
        for x in 0..w {
            match (hit(&sphere, x, y), hit(&analytic, x, y)) {
                (true, true) => {
                    let (s, a) = (f64::from(sphere.depth(x, y)), f64::from(analytic.depth(x, y)));
                    rel.push((s - a).abs() / a);
                }
                (false, false) => {}
                _ => {
                    mismatched += 1;
                    // Within one pixel of the analytic silhouette.
                    let near_edge = [(0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (-1, -1), (1, -1), (-1, 1)]
                        .iter()
                        .any(|(dx, dy)| {
                            let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                            nx >= 0
                                && ny >= 0
                                && (nx as u32) < w
                                && (ny as u32) < h
                                && hit(&analytic, nx as u32, ny as u32) != hit(&analytic, x, y)
                        });
                    assert!(
                        near_edge,
                        "pixel ({x},{y}) differs away from any silhouette: sphere tracing {} ({} steps), analytic {}",
                        sphere.depth(x, y),
                        sphere.steps(x, y),
                        analytic.depth(x, y)
                    );
                }
            }
        }
    }
    rel.sort_by(f64::total_cmp);
    let p99 = rel[rel.len() * 99 / 100];
    let fraction = f64::from(mismatched) / f64::from(w * h);
    println!(
        "spheres: p99 relative depth error {p99:.2e}, hit mismatches {mismatched} ({:.4}%)",
        fraction * 100.0
    );
    assert!(p99 <= 1e-3, "p99 relative depth error {p99}");
    assert!(fraction <= 0.0005, "{mismatched} mismatched pixels");
    // Other scenes are refused, clearly.
    let err = ctx
        .renderer()
        .render(&CompiledScene::bundled("lecture").expect("b"), &settings)
        .expect_err("refused");
    assert!(err.to_string().contains("spheres and planes"), "{err}");
}

#[test]
fn fixed_steps_miss_a_slab_thinner_than_the_step_and_hit_a_thicker_one() {
    let Some(ctx) = validated() else { return };
    let step = 0.2_f32;
    // Rays head down −z through a slab at z ∈ [−3.03 − w, −3.03]: samples fall at
    // multiples of 0.2 from the eye at z = 0 (z = −3.0, −3.2, …).
    for (w, expect_hit) in [(0.1_f32, false), (0.3, true)] {
        let slab = cube(vec3(5.0, 5.0, w / 2.0)).translate(vec3(0.0, 0.0, -3.03 - w / 2.0));
        let scene =
            CompiledScene::from_scene(Scene::new(slab), "slab", "slab", Some(&cache_dir())).expect("compile");
        let camera =
            Camera { origin: DVec3::ZERO, look_at: DVec3::NEG_Z, up: DVec3::Y, lens: Lens::PlaneDist(100.0) };
        let fixed = RenderSettings {
            tracer: Tracer::Fixed,
            fixed_step: step,
            camera: Some(camera),
            ..RenderSettings::new(9, 9)
        };
        let f = ctx.renderer().render(&scene, &fixed).expect("fixed");
        assert_eq!(
            f.depth(4, 4).is_finite(),
            expect_hit,
            "slab {w} with step {step}: depth {}",
            f.depth(4, 4)
        );
        // Sphere tracing finds both.
        let s = ctx
            .renderer()
            .render(&scene, &RenderSettings { camera: Some(camera), ..RenderSettings::new(9, 9) })
            .expect("s");
        assert!((s.depth(4, 4) - 3.03).abs() < 2e-3, "sphere tracing: {}", s.depth(4, 4));
        if expect_hit {
            assert!((f.depth(4, 4) - 3.03).abs() < 1e-3, "bisection refines the hit: {}", f.depth(4, 4));
        }
    }
}

#[test]
fn ambient_occlusion_darkens_only_near_other_surfaces() {
    let Some(ctx) = validated() else { return };
    let scene = sphere_on_ground().expect("scene");
    let base = RenderSettings { shadows: Shadows::None, ..RenderSettings::new(96, 54) };
    let off = ctx.renderer().render(&scene, &base).expect("off");
    let on = ctx.renderer().render(&scene, &RenderSettings { ao: true, ..base }).expect("on");
    let mut darker = 0;
    for (a, b) in off.color.iter().zip(&on.color) {
        assert!(b[0] <= a[0] + 1e-6, "AO brightened a pixel");
        if b[0] < a[0] - 1e-3 {
            darker += 1;
        }
    }
    assert!(darker > 20, "AO darkened only {darker} pixels");
    // The sky is untouched; the open floor is too, up to float rounding (the hit
    // point lies on the floor within a few ulps, below it as often as above).
    assert_eq!(off.color(0, 0), on.color(0, 0));
    let (a, b) = (off.color(2, 52), on.color(2, 52));
    assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= 1e-5 * x.abs()), "{a:?} against {b:?}");
}

#[test]
fn samples_average_within_the_pixel() {
    let Some(ctx) = validated() else { return };
    let scene = sphere_on_ground().expect("scene");
    let one = ctx.renderer().render(&scene, &RenderSettings::new(64, 36)).expect("1");
    for n in [4, 9] {
        let many = ctx
            .renderer()
            .render(&scene, &RenderSettings { samples: n, ..RenderSettings::new(64, 36) })
            .expect("n");
        // Flat sky stays the same; the silhouette gets intermediate values.
        let (a, b) = (one.color(32, 0), many.color(32, 0));
        assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-6), "sky {a:?} vs {b:?}");
        let changed = one.color.iter().zip(&many.color).filter(|(a, b)| a != b).count();
        assert!(changed > 30, "{n} samples changed only {changed} pixels");
        assert!(many.step_stats().total > one.step_stats().total * u64::from(n) / 2, "steps are summed");
    }
}

#[test]
fn forty_lights_add_up_and_more_than_the_limit_are_refused() {
    let Some(ctx) = validated() else { return };
    // Forty dim point lights in a ring above a floor, nothing to shadow it: the
    // floor adds all of them up, so it must be far brighter than under one.
    let floor = Scene::new(ground()).with_camera([0.0, 3.0, 6.0], [0.0, 0.0, 0.0], 50.0);
    let mut one = floor.clone();
    one.lights[0].intensity = 1.0 / 40.0;
    let mut many = floor;
    many.lights = (0..40)
        .map(|i| {
            let a = f64::from(i) * std::f64::consts::TAU / 40.0;
            marcher::scene::model::Light {
                position: [3.0 * a.cos(), 4.0, 3.0 * a.sin()],
                intensity: 1.0 / 40.0,
                ..one.lights[0].clone()
            }
        })
        .collect();
    let s = RenderSettings { shadows: Shadows::None, ..RenderSettings::new(32, 18) };
    let render = |scene: Scene, name: &str| {
        let c = CompiledScene::from_scene(scene, name, name, Some(&cache_dir())).expect("compile");
        ctx.renderer().render(&c, &s).expect("render")
    };
    let many_scene = many.clone();
    let (a, b) = (render(one, "one-light"), render(many, "forty-lights"));
    let (x, y) = (16, 15); // the floor near the centre
    assert!(a.depth(x, y).is_finite());
    assert!(
        b.color(x, y)[0] > 5.0 * a.color(x, y)[0],
        "forty lights {:?} vs one {:?}",
        b.color(x, y),
        a.color(x, y)
    );
    // A scene built in code with more lights than the renderer holds is refused.
    let mut too_many = many_scene.clone();
    too_many.lights = vec![too_many.lights[0].clone(); marcher::scene::MAX_LIGHTS + 1];
    let c = CompiledScene::from_scene(too_many, "too-many", "too-many", Some(&cache_dir())).expect("compile");
    let err = ctx.renderer().render(&c, &s).expect_err("257 lights").to_string();
    assert!(err.contains("at most 256"), "{err}");
}

#[test]
fn directional_lights_and_fog_shade_the_scene() {
    let Some(ctx) = validated() else { return };
    let shape = sphere(1.0).translate(Vec3::Y).union(ground());
    let mut scene = Scene::new(shape).with_directional_light([0.0, 1.0, 0.0], 1.0, 16.0);
    scene.lights.remove(0);
    let compiled =
        CompiledScene::from_scene(scene.clone(), "sun", "sun", Some(&cache_dir())).expect("compile");
    let settings = RenderSettings::new(64, 36);
    let lit = ctx.renderer().render(&compiled, &settings).expect("render");
    // The sun straight overhead: the floor under the sphere is in shadow, the
    // floor beside it is not.
    let basis = compiled.camera().basis().expect("camera");
    let mut under = Vec::new();
    let mut beside = Vec::new();
    for y in 0..36 {
        for x in 0..64 {
            let d = f64::from(lit.depth(x, y));
            if !d.is_finite() {
                continue;
            }
            let p = basis.origin + basis.ray_dir(64, 36, x, y) * d;
            if p.y.abs() < 1e-2 {
                let r = p.x.hypot(p.z);
                if r < 0.6 {
                    under.push(lit.color(x, y)[0]);
                } else if r > 1.6 {
                    beside.push(lit.color(x, y)[0]);
                }
            }
        }
    }
    assert!(!under.is_empty() && !beside.is_empty());
    let max_under = under.iter().copied().fold(0.0, f32::max);
    let min_beside = beside.iter().copied().fold(1.0, f32::min);
    assert!(max_under < min_beside, "shadow under the sphere {max_under} vs lit floor {min_beside}");
    let fogged = ctx
        .renderer()
        .render(&compiled, &RenderSettings { fog: Some(([1.0, 0.0, 0.0], 0.5)), ..settings })
        .expect("fog");
    let far = by_depth(&lit, false);
    assert!(
        fogged.color[far][0] > lit.color[far][0] && fogged.color[far][2] < lit.color[far][2],
        "fog tints the far floor"
    );
}

#[test]
fn map_evaluations_are_counted_by_purpose() {
    let Some(ctx) = validated() else { return };
    let scene = sphere_on_ground().expect("scene");
    let base = RenderSettings::new(64, 36);
    for (normals, per_hit) in [(Normals::Forward, 4), (Normals::Central, 6), (Normals::Tetrahedron, 4)] {
        let f = ctx.renderer().render(&scene, &RenderSettings { normals, ..base.clone() }).expect("render");
        let hits = f.pixels.iter().filter(|p| p.depth.is_finite()).count() as u64;
        let e = f.map_evals();
        // Per pixel: one evaluation per step plus the first, and more for the
        // secant refinement of a hit (at most six) and for graze searches near
        // silhouettes (at most twelve each, and six for a crossing one finds;
        // march.glsl): on this scene never more than 19 in all; none for a ray
        // that misses the scene's clip pieces or meets the floor's plane outside
        // the sphere's box.
        for p in &f.pixels {
            let extra = p.evals_primary.checked_sub(p.steps).expect("evals ≥ steps");
            assert!(
                (p.evals_primary == 0 && p.steps == 0) || (1..=19).contains(&extra),
                "{} evaluations for {} steps",
                p.evals_primary,
                p.steps
            );
        }
        assert!(f.pixels.iter().any(|p| p.evals_primary == 0), "sky rays are clipped away");
        // The tetrahedron takes the floor's normal from its plane where the hit
        // is the plane's crossing (straight up), without a tap.
        let planes = f
            .pixels
            .iter()
            .filter(|p| p.depth.is_finite() && p.evals_normal == 0 && p.normal_y == 1.0)
            .count() as u64;
        if normals == Normals::Tetrahedron {
            assert!(planes > hits / 2, "{planes} of {hits} hits take the plane's normal");
            assert_eq!(e.normal, per_hit * (hits - planes), "{normals:?}");
        } else {
            assert_eq!((e.normal, planes), (per_hit * hits, 0), "{normals:?}");
        }
        assert_eq!(e.material, hits);
        assert_eq!(e.ao, 0);
        assert!(e.shadow > 0);
        assert_eq!(e.total, e.primary + e.normal + e.shadow + e.ao + e.material);
        let again =
            ctx.renderer().render(&scene, &RenderSettings { normals, ..base.clone() }).expect("again");
        assert_eq!(again.map_evals(), e, "counts are deterministic");
    }
    let ao = ctx.renderer().render(&scene, &RenderSettings { ao: true, ..base.clone() }).expect("ao");
    let hits = ao.pixels.iter().filter(|p| p.depth.is_finite()).count() as u64;
    assert_eq!(ao.map_evals().ao, 5 * hits);
    let none =
        ctx.renderer().render(&scene, &RenderSettings { shadows: Shadows::None, ..base }).expect("none");
    assert_eq!(none.map_evals().shadow, 0);
}

#[test]
fn no_shadow_ray_is_marched_for_a_light_behind_the_surface() {
    let Some(ctx) = validated() else { return };
    // A floor lit only from below: N·L < 0 everywhere, so no shadow evaluation.
    let mut below = Scene::new(ground()).with_light([0.0, -5.0, 0.0], 16.0);
    below.camera.eye = [0.0, 2.0, 6.0];
    let compiled =
        CompiledScene::from_scene(below.clone(), "below", "below", Some(&cache_dir())).expect("compile");
    let f = ctx.renderer().render(&compiled, &RenderSettings::new(48, 27)).expect("render");
    assert!(f.pixels.iter().any(|p| p.depth.is_finite()), "the floor is in view");
    assert_eq!(f.map_evals().shadow, 0, "shadow rays were marched towards a light behind the floor");
    // The same floor lit from above marches them.
    let mut above = below;
    above.lights[0].position = [0.0, 5.0, 0.0];
    let compiled = CompiledScene::from_scene(above, "above", "above", Some(&cache_dir())).expect("compile");
    let f = ctx.renderer().render(&compiled, &RenderSettings::new(48, 27)).expect("render");
    assert!(f.map_evals().shadow > 0);
}

/// What lets a shadow ray skip the open parts of a scene (shade.glsl,
/// shadow_span): on every bundled scene, wherever the field is at most δ (up to
/// 8, past max_dist / k), the point lies within reach·δ of a clip box along each axis, or the
/// half-space's field is at most δ. Sampled over 60 units about the camera, at
/// two times;
/// no GPU needed.
#[test]
fn clip_reaches_hold_on_every_bundled_scene() {
    use marcher::view::clip::clip_pieces;
    for (info, time) in marcher::render::bundled_scenes().iter().flat_map(|i| [(i, 0.0), (i, 1.3)]) {
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        let root = lower(&scene.scene, time, info.name).expect("lower").root;
        let pieces = clip_pieces(&root, DVec3::ZERO, 100.0, |_| 0.0);
        let eye = scene.camera().origin;
        let mut checked = 0;
        for i in 0..50_000_u32 {
            let u = |k: u32| f64::from(i.wrapping_mul(2_654_435_761).rotate_left(k * 11) % 4096) / 4096.0;
            let p = eye + 60.0 * DVec3::new(u(0), u(1), u(2)) - 30.0;
            let d = marcher::scene::eval::distance(&root, p);
            if !(0.0..=8.0).contains(&d) {
                continue;
            }
            checked += 1;
            let held = pieces.is_empty() || pieces.iter().any(|piece| piece.holds(p, d));
            assert!(held, "{}: the field is {d} at {p}, beyond every grown piece {pieces:?}", info.name);
        }
        assert!(checked > 100, "{}: {checked} points near a surface", info.name);
    }
}
