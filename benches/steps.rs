//! Map evaluations and GPU time per bundled scene × strategy.
//!
//! For each scene and strategy (at its defaults) the bench prints the frame's
//! map() evaluations — primary rays, normals, shadows, total — and capped rays:
//! deterministic counts. Criterion then times the dispatch from GPU timestamps
//! (`iter_custom`, no validation) at 320×180 and 1280×720 and reports the total
//! evaluations per frame as its throughput ("elements"), so evaluations per
//! second sit beside the time. Each case renders once before timing, so the
//! pipeline and the driver's JIT are warm: figures exclude shader compilation.
#![allow(clippy::expect_used)]

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use marcher::render::{bundled_scenes, CompiledScene, RenderSettings, Strategy};

fn steps(c: &mut Criterion) {
    let Some(renderer) = marcher::testing::unvalidated() else { return };
    for (w, h, samples) in [(320, 180, 10), (1280, 720, 10)] {
        let mut group = c.benchmark_group(format!("dispatch_{w}x{h}"));
        group
            .sample_size(samples)
            .measurement_time(Duration::from_secs(2))
            .warm_up_time(Duration::from_millis(500));
        for info in bundled_scenes() {
            let scene = CompiledScene::bundled(info.name).expect("bundled");
            for strategy in Strategy::ALL {
                let mut settings = RenderSettings::new(w, h);
                settings.set_strategy(strategy);
                let warm = renderer.render(&scene, &settings).expect("render");
                let e = warm.map_evals();
                println!(
                    "{w}x{h} {} {}: map evals primary {} normal {} shadow {} total {} ({:.2}/px primary), capped {} ({})",
                    scene.name,
                    strategy.name(),
                    e.primary,
                    e.normal,
                    e.shadow,
                    e.total,
                    e.primary as f64 / f64::from(w * h),
                    warm.capped(),
                    renderer.device().info().name
                );
                group.throughput(Throughput::Elements(e.total));
                group.bench_function(format!("{}/{}", info.name, strategy.name()), |b| {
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
        }
        group.finish();
    }
}

criterion_group!(benches, steps);
criterion_main!(benches);
