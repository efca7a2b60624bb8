//! Skipping what a ray cannot reach (table unions: a bounding-volume hierarchy
//! over a big union's children, walked in lockstep by the subgroup; bound
//! tests in front of a small union's children): the image
//! does not change, and the evaluation goals hold. Counts are deterministic, so
//! they are asserted; times are not (see `cargo bench --bench skip`).

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use marcher::render::{
    bundled_scenes, load_scene, CompiledScene, Frame, Lanes, PipelineKind, RenderSettings,
};
use marcher::testing::{cache_dir, par_map, render_even_if_cut, validated};

/// How far apart two frames of the same scene are: hit mask mismatches, the
/// worst depth (in pixel footprints), normal component and 8-bit colour
/// differences, the pixels whose colour differs in any bit, and the pixels beyond the bounds of the image-unchanged test:
/// depth 0.1 footprint, normals and colour 2/255 (normals as the normals view
/// shows them, 0.5·n + 0.5, so 4/255 of a component). Pixels that the
/// driver's loop limit cut short in either frame are left out, and counted.
struct Differences {
    cut: usize,
    mask: usize,
    depth: f64,
    normal: f32,
    colour: u8,
    moved: usize,
    beyond: Vec<usize>,
}

fn differences(a: &Frame, b: &Frame, pixel_cone: f64) -> Differences {
    let (sa, sb) = (a.to_srgb8(), b.to_srgb8());
    let mut d =
        Differences { cut: 0, mask: 0, depth: 0.0, normal: 0.0, colour: 0, moved: 0, beyond: Vec::new() };
    for (i, (p, q)) in a.pixels.iter().zip(&b.pixels).enumerate() {
        if p.cut_short != 0 || q.cut_short != 0 {
            d.cut += 1;
            continue;
        }
        let colour = (0..4).map(|c| sa[4 * i + c].abs_diff(sb[4 * i + c])).max().unwrap_or(0);
        d.moved += usize::from(a.color[i].map(f32::to_bits) != b.color[i].map(f32::to_bits));
        let (mut depth, mut normal) = (0.0_f64, 0.0_f32);
        if p.depth.is_finite() != q.depth.is_finite() {
            d.mask += 1;
        } else if p.depth.is_finite() {
            let footprint = f64::from(p.depth) * pixel_cone;
            depth = f64::from((p.depth - q.depth).abs()) / footprint;
            for (x, y) in [(p.normal_x, q.normal_x), (p.normal_y, q.normal_y), (p.normal_z, q.normal_z)] {
                normal = normal.max((x - y).abs());
            }
        }
        if depth > 0.1 || normal > 4.0 / 255.0 || colour > 2 {
            d.beyond.push(i);
        }
        d.depth = d.depth.max(depth);
        d.normal = d.normal.max(normal);
        d.colour = d.colour.max(colour);
    }
    d
}

#[test]
fn skipping_leaves_every_bundled_scene_and_a_grid_unchanged() {
    let mut scenes: Vec<CompiledScene> =
        bundled_scenes().iter().map(|i| CompiledScene::bundled(i.name).expect("bundled")).collect();
    scenes.push(load_scene("grid:100", Some(&cache_dir())).expect("grid"));
    let Some(tabled) = par_map(&scenes, |renderer, scene| {
        // Every bound test on, those in front of union children too (which a
        // CPU device leaves out by default), so that each is checked here.
        let settings =
            RenderSettings { time: 0.7, inline_bound_tests: Some(true), ..RenderSettings::new(160, 90) };
        let on = renderer.render(scene, &settings).expect("skip");
        let (off, _) =
            render_even_if_cut(renderer, scene, &RenderSettings { skip: false, ..settings.clone() })
                .expect("no skip");
        let cone = scene.camera().basis().expect("camera").pixel_cone(settings.height);
        let Differences { cut, mask, depth, normal, colour, moved, beyond } = differences(&on, &off, cone);
        println!(
            "{}: {cut} pixels cut short without skipping, {mask} hit mismatches, depth {depth:.2e} footprints, normals {normal:.2e}, colour {colour}/255; primitives {} → {}",
            scene.name,
            off.primitive_evals(),
            on.primitive_evals()
        );
        // Without skipping, a table union's walk visits every node at every
        // map(): on lavapipe, whose loop limit ends all loops of an 8-pixel
        // invocation after 65,535 iterations in all, two or three such
        // invocations of `many` are cut short (16 or 24 pixels: which ones
        // end just past the limit moves with where their shadow rays start;
        // none on a GPU). Those are left out; the skipped frame is never cut
        // (render() would refuse it).
        assert!(cut <= 24, "{}: {cut} pixels cut short", scene.name);
        // A skipped subtree could not have lowered the distance: depths and
        // normals are bit-identical.
        assert_eq!(mask, 0, "{}: the hit mask changed", scene.name);
        assert_eq!((depth, normal), (0.0, 0.0), "{}: a depth or normal moved", scene.name);
        // And so is the colour, to the bit, wherever neither frame was cut
        // short. (Before the renderer marked cut pixels, one pixel of `many`
        // moved by 4/255 here: its shadow ray, cut short without skipping,
        // ended early.)
        assert_eq!((moved, colour, beyond.len()), (0, 0, 0), "{}: the colour moved", scene.name);
        // Skipping never evaluates more; with no table union it changes nothing.
        assert!(on.primitive_evals() <= off.primitive_evals(), "{}", scene.name);
        if on.bound_tests() == 0 {
            assert_eq!(on.primitive_evals(), off.primitive_evals(), "{}", scene.name);
        }
        on.bound_tests() > 0
    }) else {
        return;
    };
    assert!(tabled.iter().filter(|&&t| t).count() >= 4, "many, the grid, csg and blend test boxes");
}

/// A bound test's box is written into the code: a subtree that moves with time
/// gets none (its box would stay where it was at time 0), so at a time when the
/// moving box is far from where it started, skipping still draws it.
#[test]
fn a_subtree_that_moves_with_time_is_never_skipped_by_a_stale_box() {
    let Some(ctx) = validated() else { return };
    let text = "camera eye=(0, 2, 9) look_at=(0, 1, 0)\n\
                union {\n plane normal=(0, 1, 0)\n translate by=(-3, 1, 0) { sphere radius=0.8 }\n\
                translate by=(1, 1, 0) { union {\n sphere radius=0.5\n\
                translate by=(3 * sin(time), 0, 0) { box half=(0.5, 0.5, 0.5) }\n } }\n}\n";
    let dir = cache_dir();
    std::fs::create_dir_all(&dir).expect("cache dir");
    let file = dir.join("moving.scene");
    std::fs::write(&file, text).expect("write");
    let scene = load_scene(file.to_str().expect("utf-8"), Some(&dir)).expect("scene");
    for time in [0.0_f32, 1.3, -1.3] {
        let settings =
            RenderSettings { time, inline_bound_tests: Some(true), ..RenderSettings::new(160, 90) };
        let on = ctx.renderer().render(&scene, &settings).expect("skip");
        let off = ctx
            .renderer()
            .render(&scene, &RenderSettings { skip: false, ..settings.clone() })
            .expect("no skip");
        let cone = scene.camera().basis().expect("camera").pixel_cone(settings.height);
        let d = differences(&on, &off, cone);
        assert_eq!(
            (d.mask, d.colour),
            (0, 0),
            "time {time}: the moving box was skipped ({} footprints)",
            d.depth
        );
    }
}

/// The bound tests in front of union children run where a branch skips
/// work: by default on a GPU, not on a CPU device (llvmpipe runs both sides of
/// an `if` under its lane mask, so the test would only cost). Forced on or
/// off, the frame is the same.
#[test]
fn inline_bound_tests_follow_the_device_and_leave_the_frame_alone() {
    let Some(ctx) = validated() else { return };
    let scene = CompiledScene::bundled("csg").expect("csg");
    let settings = RenderSettings::new(160, 90);
    let render = |inline| {
        ctx.renderer()
            .render(&scene, &RenderSettings { inline_bound_tests: inline, ..settings.clone() })
            .expect("render")
    };
    let (by_device, on, off) = (render(None), render(Some(true)), render(Some(false)));
    let cpu = ctx.renderer().device().info().is_cpu();
    assert_eq!(by_device.bound_tests() > 0, !cpu, "bound tests by default on a CPU device: {cpu}");
    assert!(on.bound_tests() > 0 && off.bound_tests() == 0, "{} and {}", on.bound_tests(), off.bound_tests());
    assert!(on.primitive_evals() < off.primitive_evals());
    let cone = scene.camera().basis().expect("camera").pixel_cone(settings.height);
    let d = differences(&on, &off, cone);
    assert_eq!((d.cut, d.mask, d.moved), (0, 0, 0), "the frame changed");
}

#[test]
fn many_evaluates_five_times_fewer_primitives_and_big_grids_cost_little_more() {
    let Some(ctx) = validated() else { return };
    let settings = RenderSettings::new(160, 90);
    let many = CompiledScene::bundled("many").expect("many");
    let on = ctx.renderer().render(&many, &settings).expect("skip");
    // On lavapipe the loop limit cuts 16 of the unskipped frame's pixels short
    // (see above): they count fewer evaluations than they need, so the ratio
    // is a lower bound there.
    let (off, cut) =
        render_even_if_cut(ctx.renderer(), &many, &RenderSettings { skip: false, ..settings.clone() })
            .expect("no skip");
    let ratio = off.primitive_evals() as f64 / on.primitive_evals() as f64;
    println!(
        "many: {} → {} primitive evaluations ({ratio:.1}× fewer; {cut} pixels cut short without skipping), {} bound tests",
        off.primitive_evals(),
        on.primitive_evals(),
        on.bound_tests()
    );
    assert!(ratio >= 5.0, "many: only {ratio:.2}× fewer primitive evaluations");

    let per_pixel = |n: usize| {
        let scene = load_scene(&format!("grid:{n}"), Some(&cache_dir())).expect("grid");
        let f = ctx.renderer().render(&scene, &settings).expect("grid");
        let px = f64::from(settings.width * settings.height);
        (f.primitive_evals() as f64 / px, f.bound_tests() as f64 / px)
    };
    let (small, small_tests) = per_pixel(10);
    let (big, big_tests) = per_pixel(1000);
    println!(
        "grid 10: {small:.1} primitives and {small_tests:.1} bound tests a pixel; grid 1000: {big:.1} and {big_tests:.1} ({:.2}×, {:.2}×)",
        big / small,
        big_tests / small_tests
    );
    assert!(big <= 5.0 * small, "grid 1000 evaluates {:.2}× the primitives of grid 10", big / small);
    assert!(
        big_tests <= 5.0 * small_tests,
        "grid 1000 tests {:.2}× the boxes of grid 10",
        big_tests / small_tests
    );
}

/// llvmpipe runs 8 lanes under one mask, so a bound test's skip saves work only
/// where every lane testing then skips too. The renderer counts those skips
/// (subgroupAll); laying each SIMD row onto a 4×2 block of pixels instead of a
/// row of 8 makes more of the skips whole-subgroup ones on `many` and a
/// 1,000-primitive grid, and changes no pixel. Counts on one device are
/// deterministic; the fractions depend on its subgroup size.
#[test]
fn skips_made_by_the_whole_subgroup_are_counted_and_blocks_of_lanes_make_more() {
    let Some(ctx) = validated() else { return };
    for scene in [
        CompiledScene::bundled("many").expect("many"),
        load_scene("grid:1000", Some(&cache_dir())).expect("grid"),
    ] {
        let frame = |lanes| {
            let settings = RenderSettings { lanes, ..RenderSettings::new(160, 90) };
            ctx.renderer().render(&scene, &settings).expect("render")
        };
        let (blocks, rows) = (frame(Lanes::Blocks), frame(Lanes::Rows));
        let (bs, bc) = blocks.skips();
        let (rs, rc) = rows.skips();
        let (fb, fr) = (bc as f64 / bs as f64, rc as f64 / rs as f64);
        println!(
            "{}: blocks {bc} of {bs} skips by the whole subgroup ({:.1}%), rows {rc} of {rs} ({:.1}%); bound tests {} and {}",
            scene.name,
            100.0 * fb,
            100.0 * fr,
            blocks.bound_tests(),
            rows.bound_tests()
        );
        assert!(bs > 0 && bc <= bs && rc <= rs && bs <= blocks.bound_tests(), "{}", scene.name);
        assert!(
            blocks.color == rows.color
                && blocks.pixels.iter().zip(&rows.pixels).all(|(a, b)| a.own() == b.own()),
            "{}: the lanes changed a pixel",
            scene.name
        );
        assert!(fb > fr, "{}: blocks {fb:.3} against rows {fr:.3}", scene.name);
    }
}

/// The cone pre-pass (`RenderSettings::cone`, `render --cone`): on every
/// bundled scene the same hit mask as without it, and every pixel within the
/// bounds of the skipping test above but for at most four per scene (0.03%),
/// each one the f64 reference calls grazing. A ray started farther along
/// itself takes other samples; its hits and grazes converge on points of the
/// ray (march.glsl), so those hardly move. A grazing pixel's point lies in the
/// air beside a silhouette or an edge, where the normal turns fast, so moving
/// it by 0.06 footprints turned the normal by more than 4/255 at four pixels
/// of `twist` (measured at 160×90; colour within 2/255). And a ray whose
/// samples pass between two surfaces, within half a footprint of the first
/// and then on the second's threshold, with no sample between to see it rise
/// from the first, grazes the first from one start and hits the second from
/// the other: two pixels of `spheres`, 1.14 and 0.47 footprints apart, colour
/// 8/255 and 0. (Before the grazes and hits converged, 193 pixels over the
/// bundled scenes moved, up to 85 footprints and 135/255.) Its evaluations
/// count with the primary ones; it does not pay on any bundled scene
/// (README), so it is off by default. Checked with `enhanced`, whose hits and
/// grazes converge on points of the ray; `relative` (the default) stops at the
/// first sample within its threshold, which depends on where the ray started.
#[test]
fn the_cone_pre_pass_leaves_every_bundled_scene_unchanged_but_for_a_few_grazing_pixels() {
    use marcher::reference::{RefKind, Reference};
    par_map(&bundled_scenes(), |renderer, info| {
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        let mut settings = RenderSettings::new(160, 90);
        settings.set_strategy(marcher::render::Strategy::Enhanced);
        let off = renderer.render(&scene, &settings).expect("no cone");
        let on = renderer.render(&scene, &RenderSettings { cone: true, ..settings.clone() }).expect("cone");
        // Which pixels graze: shadow rays change no hit.
        let unshadowed = RenderSettings { shadows: marcher::render::Shadows::None, ..settings.clone() };
        let reference = Reference::cached(&scene.scene, &unshadowed, &cache_dir()).expect("reference");
        let d = differences(&on, &off, reference.pixel_cone);
        let grazing = d.beyond.iter().filter(|&&i| reference.pixels[i].kind() == RefKind::Grazing).count();
        println!(
            "{}: {} hit mask changes, {} pixels beyond the bounds ({grazing} grazing; worst depth {:.2} footprints, colour {}/255); primary evaluations {} → {} with the cone",
            info.name,
            d.mask,
            d.beyond.len(),
            d.depth,
            d.colour,
            off.map_evals().primary,
            on.map_evals().primary
        );
        assert_eq!(d.mask, 0, "{}: the hit mask changed", info.name);
        assert_eq!(
            grazing,
            d.beyond.len(),
            "{}: a pixel the reference calls a hit or a miss moved",
            info.name
        );
        assert!(grazing <= 4, "{}: {grazing} grazing pixels moved", info.name);
        // Each 8×8 tile's cone evaluates map() at least once.
        assert!(on.map_evals().primary >= off.map_evals().primary / 2 + 20 * 12, "{}", info.name);
        // The fragment pass reads the same starts (in its own stage, after the
        // same barrier): bit-identical to compute with the cone.
        let fragment = RenderSettings { cone: true, pipeline: PipelineKind::Fragment, ..settings.clone() };
        let f = renderer.render(&scene, &fragment).expect("fragment with the cone");
        assert!(
            f.color == on.color && f.pixels.iter().zip(&on.pixels).all(|(a, b)| a.own() == b.own()),
            "{}: fragment and compute differ with the cone",
            info.name
        );
    });
}
