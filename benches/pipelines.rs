//! Compute against fragment, per bundled scene, at 1280×720: GPU-timestamp
//! dispatch (or draw) time, warm (each pipeline rendered once before timing, so
//! lavapipe's JIT is done), without validation. Outputs are checked identical.
//!
//! Each pipeline kind gets a device of its own: on lavapipe, a compute dispatch
//! recorded after a draw on the same queue reports a near-zero timestamp span
//! (measured: 0.05 ms for a dispatch that took 72 ms of wall time), so mixing
//! them on one device would time compute wrongly.
#![allow(clippy::expect_used)]

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use marcher::render::{bundled_scenes, CompiledScene, PipelineKind, RenderSettings};

fn pipelines(c: &mut Criterion) {
    let Some(compute_renderer) = marcher::testing::unvalidated() else { return };
    let Some(fragment_renderer) = marcher::testing::unvalidated() else { return };
    let mut group = c.benchmark_group("pipeline_1280x720");
    group.sample_size(10).measurement_time(Duration::from_secs(4)).warm_up_time(Duration::from_millis(500));
    for info in bundled_scenes() {
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        let compute = RenderSettings::new(1280, 720);
        let fragment = RenderSettings { pipeline: PipelineKind::Fragment, ..compute.clone() };
        let a = compute_renderer.render(&scene, &compute).expect("compute");
        let b = fragment_renderer.render(&scene, &fragment).expect("fragment");
        assert!(a.color == b.color && a.pixels == b.pixels, "{}: outputs differ", info.name);
        for (kind, settings, renderer) in
            [("compute", &compute, &compute_renderer), ("fragment", &fragment, &fragment_renderer)]
        {
            group.bench_function(format!("{}/{kind}", info.name), |bench| {
                bench.iter_custom(|iters| {
                    (0..iters)
                        .map(|_| {
                            let f = renderer.render(&scene, settings).expect("render");
                            Duration::from_secs_f64(f.timings.dispatch / 1e3)
                        })
                        .sum()
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, pipelines);
criterion_main!(benches);
