//! The fragment pipeline runs the same GLSL as compute: for every bundled scene
//! and every view, at 160×90, the two give bit-identical images and per-pixel
//! data (depth, steps, normals, materials, evaluation counts), under validation
//! with synchronization validation.

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use marcher::render::{
    bundled_scenes, CompiledScene, Frame, PipelineKind, RenderSettings, View, WorkgroupOrder,
};
use marcher::testing::{par_map, validated};

/// Pixels whose colour bits or per-pixel data differ between `a` and `b`, all
/// but the count of whole-subgroup skips (`Pixel::own`), which depends on which
/// pixels share a subgroup, not on the pixel.
fn differing(a: &Frame, b: &Frame) -> (usize, usize) {
    let colour = a
        .color
        .iter()
        .zip(&b.color)
        .filter(|(x, y)| x.iter().zip(y.iter()).any(|(p, q)| p.to_bits() != q.to_bits()))
        .count();
    let data = a.pixels.iter().zip(&b.pixels).filter(|(x, y)| x.own() != y.own()).count();
    (colour, data)
}

#[test]
fn compute_and_fragment_agree_bit_for_bit_on_every_scene_and_view() {
    let scenes = bundled_scenes();
    let Some(checked) = par_map(&scenes, |renderer, info| {
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        let mut checked = 0;
        for view in [View::Shaded, View::Steps, View::Depth, View::Normals, View::Distance] {
            let base = RenderSettings { view, time: 0.7, ..RenderSettings::new(160, 90) };
            let c = renderer.render(&scene, &base).expect("compute");
            let f = renderer
                .render(&scene, &RenderSettings { pipeline: PipelineKind::Fragment, ..base })
                .expect("fragment");
            let (n, data_diff) = differing(&c, &f);
            assert_eq!(n, 0, "{} {view:?}: colour differs at {n} pixels", info.name);
            assert_eq!(data_diff, 0, "{} {view:?}: per-pixel data differs at {data_diff} pixels", info.name);
            checked += 1;
        }
        checked
    }) else {
        return;
    };
    assert_eq!(checked.iter().sum::<usize>(), scenes.len() * 5);
}

/// The workgroup order and the pixels an invocation renders change which
/// thread renders which pixel, never a pixel: rows of one pixel an invocation,
/// spread of three, the default and the fragment pass agree bit for bit on
/// every scene, at a size whose tiles (19 × 11 = 209) end in a partial row, a
/// partial run and a partial stack of three.
#[test]
fn every_workgroup_order_renders_the_same_frame() {
    let Some(ctx) = validated() else { return };
    let base = RenderSettings::new(150, 86);
    let expected =
        if ctx.renderer().device().info().is_cpu() { WorkgroupOrder::Spread } else { WorkgroupOrder::Rows };
    assert_eq!(ctx.renderer().workgroup_order(&base), expected);
    drop(ctx);
    par_map(&bundled_scenes(), |renderer, info| {
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        // The spread frame comes first on a device of its own, so its buffers are
        // fresh memory (zero on lavapipe), not an earlier frame's: a pixel it
        // skipped would keep alpha 0, not the shaders' 1, and differ from rows.
        let fresh = validated().expect("a second device");
        let spread = RenderSettings {
            workgroup_order: WorkgroupOrder::Spread,
            pixels_per_invocation: 3,
            ..base.clone()
        };
        let spread = fresh.renderer().render(&scene, &spread).expect("spread");
        assert_eq!(spread.pixels_per_invocation, 3);
        let render = |s: RenderSettings| renderer.render(&scene, &s).expect("render");
        let rows = render(RenderSettings {
            workgroup_order: WorkgroupOrder::Rows,
            pixels_per_invocation: 1,
            ..base.clone()
        });
        let default = render(base.clone());
        let fragment = render(RenderSettings { pipeline: PipelineKind::Fragment, ..base.clone() });
        assert!(spread.color.iter().all(|c| c[3] == 1.0), "{}: a pixel was not rendered", info.name);
        assert_eq!(differing(&rows, &spread), (0, 0), "{}: rows against spread", info.name);
        assert_eq!(differing(&rows, &default), (0, 0), "{}: rows against the default", info.name);
        assert_eq!(differing(&rows, &fragment), (0, 0), "{}: rows against fragment", info.name);
    });
}

/// The SPIR-V the renderer specialises itself (`marcher::vk::specialize`: the
/// constants frozen, the branches on them taken) renders what the driver
/// renders from the unspecialised module with the same constants: every
/// per-pixel count the same and the colour within 1e-5, on every scene by
/// default and each scene under two more of the features the constants
/// switch, each module checked by the validation layer. Most are bit for bit
/// the same; the driver may round a few operations differently in the smaller
/// module (seen: repeat's central-difference normals, colour within 3.5e-6).
#[test]
fn specialised_spirv_renders_what_the_driver_specialises() {
    use marcher::render::{Normals, Renderer, Shadows, Strategy, Tracer};
    let base = RenderSettings { time: 0.7, ..RenderSettings::new(96, 54) };
    let with = |f: &dyn Fn(&mut RenderSettings)| {
        let mut s = base.clone();
        f(&mut s);
        s
    };
    let variants = [
        with(&|s| s.pipeline = PipelineKind::Fragment),
        with(&|s| {
            s.set_strategy(Strategy::Relaxed);
            s.ao = true;
        }),
        with(&|s| s.view = View::Steps),
        with(&|s| s.shadows = Shadows::Improved),
        with(&|s| {
            s.set_strategy(Strategy::Plain);
            s.normals = Normals::Forward;
        }),
        with(&|s| s.cone = true),
        with(&|s| {
            s.set_strategy(Strategy::Enhanced);
            s.normals = Normals::Central;
        }),
        with(&|s| s.shadows = Shadows::Hard),
        with(&|s| s.view = View::Depth),
        with(&|s| {
            s.view = View::Distance;
            s.samples = 4;
        }),
        with(&|s| {
            s.tracer = Tracer::Fixed;
            s.fixed_step = 0.05;
        }),
        with(&|s| s.fine_silhouettes = false),
    ];
    let scenes = bundled_scenes();
    let names: Vec<(usize, &str)> = scenes.iter().map(|s| s.name).enumerate().collect();
    let Some(checked) = par_map(&names, |renderer, &(i, name)| {
        let scene = CompiledScene::bundled(name).expect("bundled");
        let driver = Renderer::with_device(renderer.device().clone(), 0.0).with_driver_specialization(true);
        let n = variants.len();
        for s in [&base, &variants[i % n], &variants[(i + 5) % n]] {
            let ours = renderer.render(&scene, s).expect("specialised here");
            let theirs = driver.render(&scene, s).expect("specialised by the driver");
            let worst = ours
                .color
                .iter()
                .zip(&theirs.color)
                .flat_map(|(a, b)| a.iter().zip(b.iter()).map(|(x, y)| (x - y).abs()))
                .fold(0f32, f32::max);
            let counts = |p: &marcher::render::Pixel| {
                (
                    p.steps,
                    p.evals_primary,
                    p.evals_normal,
                    p.evals_shadow,
                    p.evals_ao,
                    p.material,
                    p.cut_short,
                )
            };
            let moved =
                ours.pixels.iter().zip(&theirs.pixels).filter(|(a, b)| counts(a) != counts(b)).count();
            assert_eq!(moved, 0, "{name}: {s:?}: {moved} pixels march differently");
            assert!(worst <= 1e-5, "{name}: {s:?}: colour differs by {worst:e}");
        }
        3
    }) else {
        return;
    };
    assert_eq!(checked.iter().sum::<usize>(), scenes.len() * 3);
}

/// On a CPU device the host reads a compute frame from the shaders' own
/// buffers; read through a staging buffer copied on the device, as on a GPU
/// (`Renderer::with_staging`), it is the same frame: colour and per-pixel
/// data with a record, colour alone without, and the naive pass's count.
#[test]
fn staged_and_direct_readback_give_the_same_frame() {
    let Some(ctx) = validated() else { return };
    let direct = ctx.renderer();
    let staged = marcher::render::Renderer::with_device(direct.device().clone(), 0.0).with_staging(true);
    let scene = CompiledScene::bundled("lecture").expect("bundled");
    for pixel_data in [true, false] {
        let s = RenderSettings { pixel_data, ..RenderSettings::new(96, 54) };
        let a = direct.render(&scene, &s).expect("direct");
        let b = staged.render(&scene, &s).expect("staged");
        assert_eq!(a.pixels.len(), if pixel_data { 96 * 54 } else { 0 });
        assert_eq!(b.pixels.len(), a.pixels.len());
        assert!(a.color.iter().any(|c| c[0] > 0.0), "pixel_data {pixel_data}: a black frame");
        assert_eq!(differing(&a, &b), (0, 0), "pixel_data {pixel_data}");
        // The sRGB 8-bit frame's smaller colour buffer, copied or read in place.
        let packed = RenderSettings { srgb8: true, ..s };
        let (a, b) = (
            direct.render(&scene, &packed).expect("direct"),
            staged.render(&scene, &packed).expect("staged"),
        );
        assert!(
            a.srgb8.len() == 96 * 54 && a.srgb8 == b.srgb8,
            "pixel_data {pixel_data}: sRGB frames differ"
        );
        assert!(a.pixels == b.pixels, "pixel_data {pixel_data}: sRGB frames' records differ");
    }
    let s = RenderSettings::new(96, 54);
    let (a, a_count) = direct.render_naive(&scene, &s, true).expect("naive");
    let (b, b_count) = staged.render_naive(&scene, &s, true).expect("naive, staged");
    assert!(a_count.is_some_and(|n| n > 96 * 54), "{a_count:?}");
    assert_eq!(a_count, b_count);
    assert_eq!(differing(&a, &b), (0, 0), "naive");
}
