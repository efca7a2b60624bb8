//! Skipping what a ray cannot reach (table unions: a bounding-volume hierarchy
//! over a big union's children, walked in lockstep by the subgroup): the image
//! does not change, and the evaluation goals hold. Counts are deterministic, so
//! they are asserted; times are not (see `cargo bench --bench skip`).

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use marcher::render::{
    bundled_scenes, load_scene, CompiledScene, Frame, Lanes, PipelineKind, RenderSettings,
};
use marcher::testing::{cache_dir, validated};

/// Worst differences between two frames of the same scene: hit mask
/// mismatches, depth in pixel footprints, normal components and 8-bit colour.
fn differences(a: &Frame, b: &Frame, pixel_cone: f64) -> (usize, f64, f32, u8) {
    let (mut mask, mut depth, mut normal) = (0, 0.0_f64, 0.0_f32);
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        if p.depth.is_finite() != q.depth.is_finite() {
            mask += 1;
        } else if p.depth.is_finite() {
            let footprint = f64::from(p.depth) * pixel_cone;
            depth = depth.max(f64::from((p.depth - q.depth).abs()) / footprint);
            for (x, y) in [(p.normal_x, q.normal_x), (p.normal_y, q.normal_y), (p.normal_z, q.normal_z)] {
                normal = normal.max((x - y).abs());
            }
        }
    }
    let colour = a.to_srgb8().iter().zip(b.to_srgb8()).map(|(x, y)| x.abs_diff(y)).max().unwrap_or(0);
    (mask, depth, normal, colour)
}

#[test]
fn skipping_leaves_every_bundled_scene_and_a_grid_unchanged() {
    let Some(ctx) = validated() else { return };
    let mut scenes: Vec<CompiledScene> =
        bundled_scenes().iter().map(|i| CompiledScene::bundled(i.name).expect("bundled")).collect();
    scenes.push(load_scene("grid:100", Some(&cache_dir())).expect("grid"));
    let mut tabled = 0;
    for scene in &scenes {
        let settings = RenderSettings { time: 0.7, ..RenderSettings::new(160, 90) };
        let on = ctx.renderer().render(scene, &settings).expect("skip");
        let off = ctx
            .renderer()
            .render(scene, &RenderSettings { skip: false, ..settings.clone() })
            .expect("no skip");
        let cone = scene.camera().basis().expect("camera").pixel_cone(settings.height);
        let (mask, depth, normal, colour) = differences(&on, &off, cone);
        println!(
            "{}: {mask} hit mismatches, depth {depth:.2e} footprints, normals {normal:.2e}, colour {colour}/255; primitives {} → {}",
            scene.name,
            off.primitive_evals(),
            on.primitive_evals()
        );
        assert_eq!(mask, 0, "{}: the hit mask changed", scene.name);
        assert!(depth <= 0.1, "{}: depth moved {depth} footprints", scene.name);
        assert!(normal <= 2.0 / 255.0, "{}: a normal moved {normal}", scene.name);
        assert!(colour <= 2, "{}: colour moved {colour}/255", scene.name);
        // Skipping never evaluates more; with no table union it changes nothing.
        assert!(on.primitive_evals() <= off.primitive_evals(), "{}", scene.name);
        if on.bound_tests() > 0 {
            tabled += 1;
        } else {
            assert_eq!(on.primitive_evals(), off.primitive_evals(), "{}", scene.name);
        }
    }
    assert!(tabled >= 2, "many and the grid have table unions");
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
        let settings = RenderSettings { time, ..RenderSettings::new(160, 90) };
        let on = ctx.renderer().render(&scene, &settings).expect("skip");
        let off = ctx
            .renderer()
            .render(&scene, &RenderSettings { skip: false, ..settings.clone() })
            .expect("no skip");
        let cone = scene.camera().basis().expect("camera").pixel_cone(settings.height);
        let (mask, depth, _, colour) = differences(&on, &off, cone);
        assert_eq!((mask, colour), (0, 0), "time {time}: the moving box was skipped ({depth} footprints)");
    }
}

#[test]
fn many_evaluates_five_times_fewer_primitives_and_big_grids_cost_little_more() {
    let Some(ctx) = validated() else { return };
    let settings = RenderSettings::new(160, 90);
    let many = CompiledScene::bundled("many").expect("many");
    let on = ctx.renderer().render(&many, &settings).expect("skip");
    let off =
        ctx.renderer().render(&many, &RenderSettings { skip: false, ..settings.clone() }).expect("no skip");
    let ratio = off.primitive_evals() as f64 / on.primitive_evals() as f64;
    println!(
        "many: {} → {} primitive evaluations ({ratio:.1}× fewer), {} bound tests",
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
/// bundled scene the same hit mask as without it, and against the f64
/// reference the default's error bounds (p99 depth ≤ 0.1 footprint, hit
/// mismatches ≤ 0.02%). It is not compared pixel by pixel with the frame
/// without it: a later start moves where a grazing ray's closest approach is
/// sampled, and with it that pixel's depth along the silhouette (up to 85
/// footprints on `transform` at 160×90; with the start halved, no pixel
/// changed). Its evaluations count with the primary ones; it does not pay on
/// any bundled scene (README), so it is off by default.
#[test]
fn the_cone_pre_pass_keeps_every_bundled_scene_within_the_error_bounds() {
    use marcher::reference::{compare, Reference};
    let Some(ctx) = validated() else { return };
    for info in bundled_scenes() {
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        let settings = RenderSettings::new(160, 90);
        let off = ctx.renderer().render(&scene, &settings).expect("no cone");
        let on =
            ctx.renderer().render(&scene, &RenderSettings { cone: true, ..settings.clone() }).expect("cone");
        let reference = Reference::cached(&scene, &settings, &cache_dir()).expect("reference");
        let e = compare(&on, &reference);
        let mask = on
            .pixels
            .iter()
            .zip(&off.pixels)
            .filter(|(a, b)| a.depth.is_finite() != b.depth.is_finite())
            .count();
        println!(
            "{}: {mask} hit mask changes; against the reference p99 depth {:.4} footprints, {} mismatches; primary evaluations {} → {} with the cone",
            info.name,
            e.depth_p99,
            e.mismatches,
            off.map_evals().primary,
            on.map_evals().primary
        );
        assert_eq!(mask, 0, "{}: the hit mask changed", info.name);
        assert!(e.depth_p99 <= 0.1, "{}: p99 depth error {} footprints", info.name, e.depth_p99);
        assert!(e.mismatch_fraction <= 0.0002, "{}: {} mismatches", info.name, e.mismatches);
        // Each 8×8 tile's cone evaluates map() at least once.
        assert!(on.map_evals().primary >= off.map_evals().primary / 2 + 20 * 12, "{}", info.name);
        // The fragment pass reads the same starts (in its own stage, after the
        // same barrier): bit-identical to compute with the cone.
        let fragment = RenderSettings { cone: true, pipeline: PipelineKind::Fragment, ..settings.clone() };
        let f = ctx.renderer().render(&scene, &fragment).expect("fragment with the cone");
        assert!(
            f.color == on.color && f.pixels.iter().zip(&on.pixels).all(|(a, b)| a.own() == b.own()),
            "{}: fragment and compute differ with the cone",
            info.name
        );
    }
}
