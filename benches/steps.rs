//! Step counts and dispatch time per bundled scene.
//!
//! Time is the GPU-timestamp dispatch time (`iter_custom`), without validation.
//! Each scene is rendered once before timing, so the pipeline and the driver's
//! JIT are warm: the figures exclude shader compilation. Step counts are
//! deterministic and printed once per scene.
#![allow(clippy::expect_used)]

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use marcher::render::{bundled_scenes, CompiledScene, RenderSettings};

fn steps(c: &mut Criterion) {
    let Some(renderer) = marcher::testing::unvalidated() else { return };
    let settings = RenderSettings::new(320, 180);
    let mut group = c.benchmark_group("dispatch_320x180");
    group.sample_size(10).measurement_time(Duration::from_secs(3));
    for info in bundled_scenes() {
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        let warm = renderer.render(&scene, &settings).expect("render");
        let s = warm.step_stats();
        println!(
            "{}: steps total {} mean {:.2} max {} capped {} (warm pipeline, {})",
            scene.name,
            s.total,
            s.mean,
            s.max,
            warm.capped(),
            renderer.device().info().name
        );
        group.bench_function(info.name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let frame = renderer.render(&scene, &settings).expect("render");
                    total += Duration::from_secs_f64(frame.timings.dispatch / 1e3);
                }
                total
            });
        });
    }
    group.finish();
}

criterion_group!(benches, steps);
criterion_main!(benches);
