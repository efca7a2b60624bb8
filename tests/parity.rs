//! The fragment pipeline runs the same GLSL as compute: for every bundled scene
//! and every view, at 160×90, the two give bit-identical images and per-pixel
//! data (depth, steps, normals, materials, evaluation counts), under validation
//! with synchronization validation.

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use marcher::render::{bundled_scenes, CompiledScene, PipelineKind, RenderSettings, View};
use marcher::testing::validated;

#[test]
fn compute_and_fragment_agree_bit_for_bit_on_every_scene_and_view() {
    let Some(ctx) = validated() else { return };
    let mut checked = 0;
    for info in bundled_scenes() {
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        for view in [View::Shaded, View::Steps, View::Depth, View::Normals, View::Distance] {
            let base = RenderSettings { view, time: 0.7, ..RenderSettings::new(160, 90) };
            let c = ctx.renderer().render(&scene, &base).expect("compute");
            let f = ctx
                .renderer()
                .render(&scene, &RenderSettings { pipeline: PipelineKind::Fragment, ..base })
                .expect("fragment");
            let colour_diff = c
                .color
                .iter()
                .zip(&f.color)
                .filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| x.to_bits() != y.to_bits()));
            let n = colour_diff.count();
            assert_eq!(n, 0, "{} {view:?}: colour differs at {n} pixels", info.name);
            let data_diff = c.pixels.iter().zip(&f.pixels).filter(|(a, b)| a != b).count();
            assert_eq!(data_diff, 0, "{} {view:?}: per-pixel data differs at {data_diff} pixels", info.name);
            checked += 1;
        }
    }
    assert_eq!(checked, bundled_scenes().len() * 5);
}
