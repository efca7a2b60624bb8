//! Render tests with analytic expectations, under validation.

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use glam::DVec3;
use marcher::render::{Camera, CompiledScene, Lens, RenderSettings, Tracer};
use marcher::testing::{sphere_on_ground, validated};
use marcher::Error;

/// Nearest t ≥ 0 where the ray o + t·d (d unit) meets the sphere (c, r), in f64.
fn ray_sphere(o: DVec3, d: DVec3, c: DVec3, r: f64) -> Option<f64> {
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - r * r);
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    [-b - s, -b + s].into_iter().find(|t| *t >= 0.0)
}

fn settings(w: u32, h: u32, camera: Camera) -> RenderSettings {
    RenderSettings { camera: Some(camera), ..RenderSettings::new(w, h) }
}

#[test]
fn centre_depth_on_a_sphere_matches_the_analytic_hit_and_converges_fast() {
    let Some(ctx) = validated() else { return };
    let scene = sphere_on_ground().expect("test scene");
    // Looking straight down at the unit sphere centred at (0, 1, 0) from (0, 4, 0):
    // the sphere is the nearest surface all the way, so sphere tracing lands on it
    // in one step. An odd size puts a pixel centre exactly on the view axis.
    let camera = Camera {
        origin: DVec3::new(0.0, 4.0, 0.0),
        look_at: DVec3::ZERO,
        up: DVec3::NEG_Z,
        lens: Lens::FovY(40.0),
    };
    let (w, h) = (161, 91);
    let frame = ctx.renderer().render(&scene, &settings(w, h, camera)).expect("render");
    let basis = camera.basis().expect("camera");
    let (cx, cy) = (w / 2, h / 2);
    let dir = basis.ray_dir(w, h, cx, cy);
    let expected = ray_sphere(basis.origin, dir, DVec3::new(0.0, 1.0, 0.0), 1.0).expect("centre ray hits");
    assert!((expected - 2.0).abs() < 1e-9, "analytic t = {expected}");
    let depth = f64::from(frame.depth(cx, cy));
    let rel = (depth - expected).abs() / expected;
    assert!(rel <= 1e-3, "centre depth {depth} vs analytic {expected}: relative error {rel:e}");
    assert!(frame.steps(cx, cy) <= 2, "head-on ray took {} steps", frame.steps(cx, cy));

    // Every pixel whose ray meets the sphere well inside its silhouette agrees too.
    let mut checked = 0;
    for y in (0..h).step_by(5) {
        for x in (0..w).step_by(5) {
            let d = basis.ray_dir(w, h, x, y);
            let c = DVec3::new(0.0, 1.0, 0.0);
            if let Some(t) = ray_sphere(basis.origin, d, c, 1.0) {
                let p = basis.origin + d * t;
                if (p - c).normalize().dot(-d) < 0.5 {
                    continue; // grazing: the eps shell shifts the hit a lot
                }
                let got = f64::from(frame.depth(x, y));
                assert!((got - t).abs() / t <= 1e-3, "pixel ({x},{y}): depth {got} vs {t}");
                checked += 1;
            }
        }
    }
    assert!(checked > 20, "only {checked} sphere pixels checked");
}

#[test]
fn top_rows_are_sky_and_bottom_rows_are_ground() {
    let Some(ctx) = validated() else { return };
    let scene = sphere_on_ground().expect("test scene");
    let camera = Camera {
        origin: DVec3::new(0.0, 1.0, 6.0),
        look_at: DVec3::new(0.0, 1.0, 0.0),
        up: DVec3::Y,
        lens: Lens::FovY(45.0),
    };
    let (w, h) = (160, 90);
    let frame = ctx.renderer().render(&scene, &settings(w, h, camera)).expect("render");
    let basis = camera.basis().expect("camera");
    for y in 0..3 {
        for x in 0..w {
            assert!(
                frame.depth(x, y).is_infinite(),
                "top pixel ({x},{y}) hit something at {}",
                frame.depth(x, y)
            );
            let c = frame.color(x, y);
            let sky = scene.scene.sky.map(|v| v as f32);
            assert_eq!([c[0], c[1], c[2]], sky, "top pixel ({x},{y}) is not sky");
        }
    }
    for y in h - 3..h {
        for x in 0..w {
            let d = basis.ray_dir(w, h, x, y);
            assert!(d.y < 0.0);
            let t = -basis.origin.y / d.y; // the ground plane y = 0
            let got = f64::from(frame.depth(x, y));
            assert!((got - t).abs() / t <= 1e-3, "bottom pixel ({x},{y}): depth {got} vs ground at {t}");
        }
    }
}

#[test]
fn eps_and_step_cap_reach_the_shader() {
    // A looser eps must stop rays earlier: fewer total steps, same picture size.
    let Some(ctx) = validated() else { return };
    let scene = CompiledScene::bundled("lecture").expect("bundled");
    let tight = RenderSettings { eps: 0.05, ..RenderSettings::new(80, 45) };
    let tight = ctx.renderer().render(&scene, &tight).expect("render");
    let loose = RenderSettings { eps: 1.0, ..RenderSettings::new(80, 45) };
    let loose = ctx.renderer().render(&scene, &loose).expect("render");
    assert!(loose.step_stats().total < tight.step_stats().total);
    let capped = RenderSettings { max_steps: 4, ..RenderSettings::new(80, 45) };
    let capped = ctx.renderer().render(&scene, &capped).expect("render");
    assert_eq!(capped.step_stats().max, 4);
    assert!(capped.capped() > 0);
}

/// llvmpipe ends every loop of a shader invocation (8 pixels) once its loops
/// have run 65,535 iterations in all, and says nothing; the renderer marks the
/// pixels and refuses the frame. The fixed-step tracer on `lecture` needs 33,334
/// steps of 0.003 to reach max_dist 100 and 25,000 of 0.004: on llvmpipe a ray
/// into the sky is cut at the finer step (measured: it stops at 32,768), so
/// every miss, and whole vectors of 8 pixels, are marked, `render` refuses the
/// frame with `Error::CutShort` and `render_marked` returns it; at the coarser
/// step nothing is. The limit counts the iterations of all the pixels a vector
/// renders: at 4 pixels an invocation the coarser step is cut short too (in
/// a frame tall enough that a vector's pixels are mostly sky), and the default
/// (4 on lavapipe) renders such a frame again at 1. Elsewhere nothing is.
#[test]
fn frames_the_drivers_loop_limit_cut_short_are_marked_and_refused() {
    let Some(ctx) = validated() else { return };
    let scene = CompiledScene::bundled("lecture").expect("bundled");
    let fixed =
        |fixed_step| RenderSettings { tracer: Tracer::Fixed, fixed_step, ..RenderSettings::new(32, 18) };
    let coarse = ctx.renderer().render(&scene, &fixed(0.004)).expect("25,000 steps are not cut short");
    assert_eq!(coarse.cut_short(), 0);
    assert_eq!(coarse.step_stats().max, 25_000, "a ray into the sky runs every step");
    // 32 rows: each vector's 4 pixels hold at least 3 misses of 25,000 steps.
    let four = RenderSettings { pixels_per_invocation: 4, height: 32, ..fixed(0.004) };
    let marked = ctx.renderer().render_marked(&scene, &four).expect("the marked frame");
    let fine = ctx.renderer().render(&scene, &fixed(0.003));
    let device = ctx.renderer().device().info().name.clone();
    if device.contains("llvmpipe") {
        assert!(marked.cut_short() > 0, "3 × 25,000 steps a vector pass the limit");
        let auto =
            ctx.renderer().render(&scene, &RenderSettings { pixels_per_invocation: 0, ..four.clone() });
        assert_eq!(auto.expect("rendered again at 1").pixels_per_invocation, 1);
        let Err(Error::CutShort { device: named, pixels }) = fine else {
            panic!("llvmpipe renders 33,334 steps without cutting them short: {fine:?}")
        };
        let frame = ctx.renderer().render_marked(&scene, &fixed(0.003)).expect("the marked frame");
        let misses = frame.pixels.iter().filter(|p| !p.depth.is_finite()).count();
        println!("{pixels} of {} pixels cut short, {misses} misses", frame.pixels.len());
        assert_eq!((named, pixels), (device, frame.cut_short()));
        assert!(misses > 0 && frame.pixels.iter().all(|p| p.depth.is_finite() || p.cut_short != 0));
        assert!(pixels % 8 == 0 && pixels < frame.pixels.len(), "{pixels}: whole vectors, not every one");
        // Without the per-pixel record the colour's alpha still marks them.
        let colour_only = RenderSettings { pixel_data: false, ..fixed(0.003) };
        let Err(Error::CutShort { pixels: cut, .. }) = ctx.renderer().render(&scene, &colour_only) else {
            panic!("a colour-only frame cut short is refused too")
        };
        let bare = ctx.renderer().render_marked(&scene, &colour_only).expect("the marked colour-only frame");
        assert_eq!((cut, bare.pixels.len()), (pixels, 0));
        assert_eq!(bare.color, frame.color);
        // And an sRGB 8-bit frame's alpha byte.
        let packed = RenderSettings { srgb8: true, ..colour_only };
        let srgb8 = ctx.renderer().render_marked(&scene, &packed).expect("the marked sRGB frame");
        assert!(srgb8.color.is_empty() && srgb8.cut_short() == pixels, "{}", srgb8.cut_short());
    } else {
        assert_eq!(fine.expect("no loop limit").cut_short(), 0);
        assert_eq!(marked.cut_short(), 0);
    }
}

#[test]
fn bad_settings_are_refused_before_any_gpu_work() {
    let Some(ctx) = validated() else { return };
    let scene = sphere_on_ground().expect("test scene");
    let r = ctx.renderer();
    for (w, h) in [(0, 10), (10, 0), (100_000, 100_000), (16_385, 1)] {
        let err = r.render(&scene, &RenderSettings::new(w, h)).expect_err("bad size");
        assert!(err.is_usage(), "{err}");
        assert!(err.to_string().contains(&format!("{w}x{h}")), "{err}");
    }
    let nan = RenderSettings { eps: f32::NAN, ..RenderSettings::new(8, 8) };
    assert!(r.render(&scene, &nan).expect_err("nan eps").to_string().contains("eps"));
    let many = RenderSettings { pixels_per_invocation: 17, ..RenderSettings::new(8, 8) };
    let err = r.render(&scene, &many).expect_err("17 pixels an invocation");
    assert!(err.is_usage() && err.to_string().contains("pixels per invocation = 17"), "{err}");
    let parallel =
        Camera { origin: DVec3::Y * 5.0, look_at: DVec3::ZERO, up: DVec3::Y, lens: Lens::FovY(45.0) };
    let err = r.render(&scene, &settings(8, 8, parallel)).expect_err("parallel up");
    assert!(err.to_string().contains("parallel"), "{err}");
}

/// The scene-format page's example (every primitive, the newer transforms and
/// modifiers, counted repetition by cell, a height field) renders cleanly from
/// its text, and its shapes fill a good part of the picture.
#[test]
fn the_readme_scene_example_renders() {
    let Some(ctx) = validated() else { return };
    let readme = include_str!("../docs/scene-format.md");
    let block = &readme[readme.find("## Scene files").expect("section")..];
    let start = block.find("```text\n").expect("example") + "```text\n".len();
    let text = &block[start..start + block[start..].find("```").expect("end")];
    // Named as if it lay in docs/, beside the terrain.png it names.
    let scene = marcher::scene::parse(text, "docs/README.scene").expect("parses");
    let compiled = CompiledScene::from_scene(scene, "readme", "docs/README.scene", None).expect("compiles");
    // No shadow rays: they change no hit or material, and their copies of this
    // scene's map() would more than double the driver's compile time.
    let settings = RenderSettings { shadows: marcher::render::Shadows::None, ..RenderSettings::new(96, 54) };
    let frame = ctx.renderer().render(&compiled, &settings).expect("renders");
    let materials: std::collections::BTreeSet<u32> = frame.pixels.iter().map(|p| p.material).collect();
    // Both of its materials show: the floor (the default) and red.
    assert_eq!(materials.len(), compiled.scene.materials.len(), "materials seen: {materials:?}");
    let hits = frame.pixels.iter().filter(|p| p.depth.is_finite()).count();
    assert!(hits * 2 > frame.pixels.len(), "{hits} of {} pixels hit", frame.pixels.len());
}

/// A colour-only frame (`pixel_data` off: no record, no counters in the
/// shader) has the very colours of a full frame, in either pipeline, and no
/// record; the full frame's counts do not depend on it being asked for.
#[test]
fn colour_only_frames_equal_full_frames_without_the_record() {
    let Some(ctx) = validated() else { return };
    for name in ["hand", "lecture", "repeat", "many"] {
        let scene = CompiledScene::bundled(name).expect("bundled");
        for pipeline in [marcher::render::PipelineKind::Compute, marcher::render::PipelineKind::Fragment] {
            let full = RenderSettings { pipeline, ..RenderSettings::new(64, 36) };
            let bare = RenderSettings { pixel_data: false, ..full.clone() };
            let a = ctx.renderer().render(&scene, &full).expect("full");
            let b = ctx.renderer().render(&scene, &bare).expect("colour only");
            assert!(b.pixels.is_empty() && a.pixels.len() == 64 * 36, "{name}");
            assert!(a.color == b.color, "{name} {pipeline:?}: colour differs without the record");
            let again = ctx.renderer().render(&scene, &full).expect("full");
            assert_eq!(again.map_evals(), a.map_evals(), "{name}");
        }
    }
}

/// A band of rows (`RenderSettings::rows`) starting on a multiple of
/// `BAND_ALIGN` renders bit for bit what the whole frame has in those rows:
/// colour and record, in both pipelines and with the naive baseline.
#[test]
fn bands_of_rows_are_the_whole_frames_rows() {
    use marcher::render::{PipelineKind, Rows, BAND_ALIGN};
    let Some(ctx) = validated() else { return };
    let (w, h) = (40, 2 * BAND_ALIGN + 45);
    for name in ["hand", "repeat", "twist"] {
        let scene = CompiledScene::bundled(name).expect("bundled");
        for pipeline in [PipelineKind::Compute, PipelineKind::Fragment] {
            let whole = RenderSettings { pipeline, ..RenderSettings::new(w, h) };
            let full = ctx.renderer().render(&scene, &whole).expect("whole");
            for first in (0..h).step_by(BAND_ALIGN as usize) {
                let count = BAND_ALIGN.min(h - first);
                let rows = Some(Rows { first, count });
                let band =
                    ctx.renderer().render(&scene, &RenderSettings { rows, ..whole.clone() }).expect("band");
                assert_eq!((band.width, band.height), (w, count));
                let at = (first * w) as usize..((first + count) * w) as usize;
                assert!(band.color == full.color[at.clone()], "{name} {pipeline:?} rows {first}..: colour");
                assert!(band.pixels == full.pixels[at], "{name} {pipeline:?} rows {first}..: record");
            }
        }
        let whole = RenderSettings::new(w, h);
        let (full, _) = ctx.renderer().render_naive(&scene, &whole, false).expect("naive");
        let rows = Some(Rows { first: BAND_ALIGN, count: h - BAND_ALIGN });
        let (band, _) =
            ctx.renderer().render_naive(&scene, &RenderSettings { rows, ..whole }, false).expect("band");
        assert!(band.color == full.color[(BAND_ALIGN * w) as usize..], "{name}: naive band");
    }
    let bad = RenderSettings { rows: Some(Rows { first: 10, count: 0 }), ..RenderSettings::new(8, 8) };
    let e = ctx
        .renderer()
        .render(&CompiledScene::bundled("lecture").expect("bundled"), &bad)
        .expect_err("no rows");
    assert!(e.to_string().contains("at least one row"), "{e}");
}

/// `scenes/many.scene` is written with parts and loops; the 210 lines it
/// stands for (spheres where column + row is even, boxes where odd, row by
/// row) give the same generated code, the same lowered tree and the same
/// frame, bit for bit.
#[test]
fn the_looped_many_scene_is_its_flat_list() {
    use std::fmt::Write as _;
    let looped =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/many.scene")).expect("read");
    let head: String = looped
        .lines()
        .filter(|l| l.starts_with("camera") || l.starts_with("light") || l.starts_with("material"))
        .map(|l| format!("{l}\n"))
        .collect();
    let mut flat = head + "union {\n    plane normal=(0, 1, 0) material=floor\n";
    for j in 0..14 {
        for i in 0..15 {
            let (x, z) = (-10.5 + 1.5 * f64::from(i), -9.75 + 1.5 * f64::from(j));
            let _ = if (i + j) % 2 == 0 {
                writeln!(flat, "    translate by=({x}, 0.5, {z}) {{ sphere radius=0.5 material=a }}")
            } else {
                writeln!(flat, "    translate by=({x}, 0.4, {z}) {{ box half=(0.4, 0.4, 0.4) material=b }}")
            };
        }
    }
    flat.push_str("}\n");
    let lib = marcher::render::scenes::library();
    let parse = |text: &str| marcher::scene::parse(text, "many.scene").expect("parse");
    let (a, b) = (parse(&looped), parse(&flat));
    let (la, lb) = (
        marcher::scene::lower(&a, 0.0, "a").expect("lower"),
        marcher::scene::lower(&b, 0.0, "b").expect("lower"),
    );
    assert_eq!(la, lb, "the lowered trees differ");
    let ga = marcher::scene::glsl_for(&a, "a", "many", &lib).expect("glsl").glsl;
    let gb = marcher::scene::glsl_for(&b, "b", "many", &lib).expect("glsl").glsl;
    assert!(ga == gb, "the generated code differs");
    let Some(ctx) = validated() else { return };
    let settings = RenderSettings::new(160, 90);
    let bundled =
        ctx.renderer().render(&CompiledScene::bundled("many").expect("bundled"), &settings).expect("render");
    let from_flat = CompiledScene::from_scene(b, "flat", "flat", None).expect("compile");
    let frame = ctx.renderer().render(&from_flat, &settings).expect("render");
    assert!(frame.color == bundled.color && frame.pixels == bundled.pixels, "the frames differ");
}

/// The naive baseline (the lecture's loop around the scene's map()) renders
/// every bundled scene under validation: a counting run draws the same picture
/// as a timed one, and an sRGB request the same with the same pipeline; every
/// pixel evaluates map() at least at the eye, and the picture is the
/// renderer's up to silhouettes and the far floor.
#[test]
fn the_naive_baseline_renders_every_scene_and_counts_its_evaluations() {
    let Some(ctx) = validated() else { return };
    let r = ctx.renderer();
    for info in marcher::render::bundled_scenes() {
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        let s = RenderSettings::new(96, 54);
        let (counted, evals) = r.render_naive(&scene, &s, true).expect("naive, counted");
        let (timed, none) = r.render_naive(&scene, &s, false).expect("naive");
        let evals = evals.expect("counted");
        assert!(none.is_none() && timed.pixels.is_empty());
        assert!(counted.color == timed.color, "{}: counting changed the picture", info.name);
        // naive.comp writes linear colour whatever srgb8 asks: the same frame,
        // from the same pipeline.
        let (packed, _) =
            r.render_naive(&scene, &RenderSettings { srgb8: true, ..s.clone() }, false).expect("naive");
        assert!(packed.color == timed.color, "{}: srgb8 changed the naive frame", info.name);
        assert_eq!(packed.timings.pipeline, 0.0, "{}: srgb8 made another naive pipeline", info.name);
        assert!(evals >= 96 * 54, "{}: {evals} evaluations for {} pixels", info.name, 96 * 54);
        let ours = r.render(&scene, &s).expect("render");
        let psnr = marcher::reference::metrics::frame_psnr(&ours, &timed);
        println!(
            "{}: naive {evals} evaluations, renderer {}; PSNR {psnr:.1} dB",
            info.name,
            ours.map_evals().total
        );
        assert!(psnr > 15.0, "{}: naive and renderer disagree, {psnr:.1} dB", info.name);
    }
}

/// The finer threshold of `fine_silhouettes` reaches only rays with no plane
/// behind them: at `repeat`'s camera every ray meets the floor within
/// max_dist, and the frame, record included, is the same with the coarse
/// threshold; with a 90° field of view the top rows run out to max_dist over
/// the cubes, and there the finer threshold takes more primary evaluations
/// and calls fewer rays hits.
#[test]
fn fine_silhouettes_reach_only_rays_with_nothing_behind_them() {
    let Some(ctx) = validated() else { return };
    let scene = CompiledScene::bundled("repeat").expect("bundled");
    let frames = |camera: Option<Camera>| {
        let fine = RenderSettings { camera, ..RenderSettings::new(160, 90) };
        let coarse = RenderSettings { fine_silhouettes: false, ..fine.clone() };
        (
            ctx.renderer().render(&scene, &fine).expect("fine"),
            ctx.renderer().render(&scene, &coarse).expect("coarse"),
        )
    };
    let (fine, coarse) = frames(None);
    assert!(
        fine.color == coarse.color && fine.pixels == coarse.pixels,
        "a frame with the floor behind every ray changed"
    );
    let (fine, coarse) = frames(Some(Camera { lens: Lens::FovY(90.0), ..scene.camera() }));
    let hits = |f: &marcher::view::Frame| f.pixels.iter().filter(|p| p.depth.is_finite()).count();
    println!(
        "repeat at 90°: primary evaluations {} fine, {} coarse; hits {} fine, {} coarse",
        fine.map_evals().primary,
        coarse.map_evals().primary,
        hits(&fine),
        hits(&coarse)
    );
    assert!(fine.map_evals().primary > coarse.map_evals().primary);
    assert!(hits(&fine) < hits(&coarse));
}

#[test]
fn rows_of_sky_are_filled_not_marched_and_the_frame_is_the_same() {
    // Rows in which every ray misses every clip piece (the sky above a
    // horizon, or below one under a camera held upside down) are left out of
    // the dispatch and filled with what the shader writes there: colour and
    // record equal those of the frame that marches them, at one and at four
    // pixels an invocation, from a camera far enough away for camera-relative
    // evaluation, and in the depth and normal views. The fixed-step and
    // analytic tracers, which count steps for a ray that meets nothing, march
    // every row.
    use marcher::render::View;
    let Some(ctx) = validated() else { return };
    let hand = CompiledScene::bundled("hand").expect("bundled");
    let blend = CompiledScene::bundled("blend").expect("bundled");
    let upside_down = Camera { up: DVec3::NEG_Y, ..hand.camera() };
    let c = blend.camera();
    let far = Camera { origin: c.look_at + (c.origin - c.look_at) * 40.0, ..c };
    let base = |w, h| RenderSettings::new(w, h);
    let spheres = CompiledScene::bundled("spheres").expect("bundled");
    let cases: Vec<(&str, &CompiledScene, RenderSettings)> = vec![
        ("hand", &hand, base(640, 360)),
        (
            "hand, one pixel an invocation",
            &hand,
            RenderSettings { pixels_per_invocation: 1, ..base(320, 180) },
        ),
        (
            "hand upside down",
            &hand,
            RenderSettings { camera: Some(upside_down), pixels_per_invocation: 1, ..base(320, 180) },
        ),
        ("hand, depth view", &hand, RenderSettings { view: View::Depth, ..base(640, 360) }),
        ("hand, normal view", &hand, RenderSettings { view: View::Normals, ..base(640, 360) }),
        ("blend from afar", &blend, RenderSettings { camera: Some(far), ..base(640, 360) }),
        ("spheres, analytic tracer", &spheres, RenderSettings { tracer: Tracer::Analytic, ..base(640, 360) }),
    ];
    for (name, scene, skipping) in cases {
        let marching = RenderSettings { skip_sky: false, ..skipping.clone() };
        let (a, b) = (
            ctx.renderer().render(scene, &skipping).expect("skipping"),
            ctx.renderer().render(scene, &marching).expect("marching"),
        );
        println!("{name}: {} of {} rows filled", a.sky_rows, a.height);
        let sphere_tracer = skipping.tracer == Tracer::Sphere;
        assert_eq!(a.sky_rows > 0, sphere_tracer, "{name}: {} rows filled", a.sky_rows);
        assert_eq!(b.sky_rows, 0, "{name}: filled with skip_sky off");
        assert_eq!((a.width, a.height), (b.width, b.height), "{name}: size");
        assert!(a.color == b.color, "{name}: the colour differs");
        assert!(a.pixels == b.pixels, "{name}: the record differs");
    }
}

/// `RenderSettings::srgb8`: the compute shader writes the shaded colour as
/// sRGB 8-bit, which is the linear frame rounded by the shader's own curve:
/// each channel within one code of `srgb8` on the linear frame, and nearly
/// all equal; the sky exactly the host's code (so the rows of sky the host
/// fills meet the marched ones without a seam); the same with and without
/// the record. Other views and the fragment pipeline stay linear, and an EXR
/// refuses a packed frame.
#[test]
fn srgb8_frames_are_the_linear_frames_rounded_in_the_shader() {
    use marcher::render::{PipelineKind, View};
    let Some(ctx) = validated() else { return };
    let (w, h) = (320, 180);
    let (mut differ, mut channels, mut sky_pixels) = (0, 0, 0);
    for name in ["hand", "lecture", "spheres", "repeat", "many", "shadows"] {
        let scene = CompiledScene::bundled(name).expect("bundled");
        let linear = ctx.renderer().render(&scene, &RenderSettings::new(w, h)).expect("linear");
        let packed_settings = RenderSettings { srgb8: true, ..RenderSettings::new(w, h) };
        let packed = ctx.renderer().render(&scene, &packed_settings).expect("sRGB");
        assert!(packed.color.is_empty() && packed.srgb8.len() == (w * h) as usize, "{name}");
        let (exact, shader) = (linear.to_srgb8(), packed.to_srgb8());
        let sky = marcher::render::srgb8_rgba(linear.color[0]);
        for (i, (a, b)) in exact.chunks_exact(4).zip(shader.chunks_exact(4)).enumerate() {
            assert!(a.iter().zip(b).all(|(x, y)| x.abs_diff(*y) <= 1), "{name} pixel {i}: {a:?} {b:?}");
            assert_eq!(a[3], b[3], "{name} pixel {i}: alpha");
            if linear.color[i] == linear.color[0] && linear.sky_rows > 0 {
                assert_eq!(b, sky, "{name} pixel {i}: the sky");
                sky_pixels += 1;
            }
            differ += a.iter().zip(b).filter(|(x, y)| x != y).count();
        }
        channels += exact.len();
        let marched = RenderSettings { skip_sky: false, ..packed_settings.clone() };
        let recorded = RenderSettings { pixel_data: true, ..packed_settings.clone() };
        let bare = RenderSettings { pixel_data: false, ..packed_settings.clone() };
        for (what, s) in [("marching the sky", marched), ("with the record", recorded), ("without it", bare)]
        {
            let again = ctx.renderer().render(&scene, &s).expect("sRGB");
            assert!(again.srgb8 == packed.srgb8, "{name}: {what}, the sRGB frame differs");
        }
    }
    println!("{differ} of {channels} channels one code from the host's rounding; {sky_pixels} of the sky");
    assert!(sky_pixels > 0, "no scene filled rows of sky");
    assert!(differ * 10_000 <= channels, "{differ} of {channels} channels differ");
    let lecture = CompiledScene::bundled("lecture").expect("bundled");
    for s in [
        RenderSettings { srgb8: true, view: View::Depth, ..RenderSettings::new(64, 36) },
        RenderSettings { srgb8: true, pipeline: PipelineKind::Fragment, ..RenderSettings::new(64, 36) },
    ] {
        let frame = ctx.renderer().render(&lecture, &s).expect("linear");
        assert!(!s.writes_srgb8() && frame.srgb8.is_empty() && frame.color.len() == 64 * 36, "{s:?}");
    }
    let packed = ctx
        .renderer()
        .render(&lecture, &RenderSettings { srgb8: true, ..RenderSettings::new(64, 36) })
        .expect("sRGB");
    let Err(Error::BadSetting(m)) =
        marcher::output::encode(&packed, marcher::output::Format::Exr, std::path::Path::new("a.exr"))
    else {
        panic!("an EXR of an sRGB frame is refused")
    };
    assert!(m.contains("sRGB 8-bit"), "{m}");
}
