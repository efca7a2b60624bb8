//! What skipping saves: primitive evaluations, bound tests and GPU time per
//! frame, with and without skipping, on `many` and on the benchmark grids of
//! 10, 100, 1,000 and 10,000 primitives (`grid:N`), at 320×180; and the cold
//! compile time of the 1,000-primitive grid (shaderc, pipeline creation and the
//! driver's JIT in the first dispatch).
//!
//! The compile figure is measured first, with an empty Mesa shader cache (the
//! bench points `MESA_SHADER_CACHE_DIR` at a fresh folder before the device is
//! made) and an empty marcher cache; the JIT is the first dispatch's time less a
//! warm one's. Criterion then times the dispatch from GPU timestamps
//! (`iter_custom`, no validation), warm: each case renders once before timing.
//! Counts are deterministic and printed beside the scene. Where the driver's
//! loop limit cut pixels short (lavapipe without skipping: `Error::CutShort`),
//! the bench says how many: the counts and time are then lower bounds.
#![allow(clippy::expect_used)]

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use marcher::render::{load_scene, CompiledScene, Lanes, RenderSettings, Renderer};
use marcher::testing::render_even_if_cut;

const SIZE: (u32, u32) = (320, 180);

fn cold_compile(cache: &std::path::Path) -> Option<Renderer> {
    let mesa = cache.join("mesa");
    std::fs::create_dir_all(&mesa).expect("a Mesa cache folder");
    std::env::set_var("MESA_SHADER_CACHE_DIR", &mesa);
    let renderer = marcher::testing::unvalidated()?;
    let start = std::time::Instant::now();
    let scene = load_scene("grid:1000", Some(&cache.join("marcher"))).expect("grid");
    let load_ms = start.elapsed().as_secs_f64() * 1e3;
    let settings = RenderSettings::new(SIZE.0, SIZE.1);
    let cold = renderer.render(&scene, &settings).expect("cold");
    let warm = renderer.render(&scene, &settings).expect("warm");
    let t = cold.timings;
    let jit = t.dispatch - warm.timings.dispatch;
    println!(
        "grid:1000 cold: scene build + shaderc {load_ms:.0} ms (shaderc {:.0}), pipeline {:.0} ms, first dispatch {:.0} ms − warm {:.0} ms = JIT {jit:.0} ms; shaderc + pipeline + JIT = {:.0} ms ({})",
        t.compile,
        t.pipeline,
        t.dispatch,
        warm.timings.dispatch,
        t.compile + t.pipeline + jit,
        renderer.device().info().name
    );
    Some(renderer)
}

fn skip(c: &mut Criterion) {
    let cache = std::env::temp_dir().join(format!("marcher-skip-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&cache);
    let Some(renderer) = cold_compile(&cache) else { return };
    let (w, h) = SIZE;
    let mut group = c.benchmark_group(format!("skip_{w}x{h}"));
    group.sample_size(10).measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(200));
    // (scene, skipping, lanes): every scene with and without skipping; `many`
    // and grid:1000 also with each SIMD row of lanes on a row of pixels rather
    // than a 4×2 block.
    let mut cases: Vec<(CompiledScene, bool, Lanes)> = Vec::new();
    for (skip, lanes) in [(true, Lanes::Blocks), (false, Lanes::Blocks), (true, Lanes::Rows)] {
        cases.push((CompiledScene::bundled("many").expect("many"), skip, lanes));
    }
    for n in [10, 100, 1000, 10_000] {
        let grid = || load_scene(&format!("grid:{n}"), Some(&cache.join("marcher"))).expect("grid");
        cases.push((grid(), true, Lanes::Blocks));
        cases.push((grid(), false, Lanes::Blocks));
        if n == 1000 {
            cases.push((grid(), true, Lanes::Rows));
        }
    }
    for (scene, skip, lanes) in &cases {
        let settings = RenderSettings { skip: *skip, lanes: *lanes, ..RenderSettings::new(w, h) };
        let (warm, cut) = render_even_if_cut(&renderer, scene, &settings).expect("render");
        let px = f64::from(w * h);
        let (skips, whole) = warm.skips();
        println!(
            "{w}x{h} {} {} lanes={} cut short {cut}: primitive evals {} ({:.1}/px), bound tests {} ({:.1}/px), skips {skips}, by the whole subgroup {whole} ({:.1}%), map evals {} ({:.1}/px)",
            scene.name,
            if *skip { "skip" } else { "no-skip" },
            lanes.name(),
            warm.primitive_evals(),
            warm.primitive_evals() as f64 / px,
            warm.bound_tests(),
            warm.bound_tests() as f64 / px,
            100.0 * whole as f64 / skips.max(1) as f64,
            warm.map_evals().total,
            warm.map_evals().total as f64 / px,
        );
        group.throughput(Throughput::Elements(warm.primitive_evals()));
        let id = format!("{}/{}/{}", scene.name, if *skip { "skip" } else { "no-skip" }, lanes.name());
        group.bench_function(id, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let (frame, _) = render_even_if_cut(&renderer, scene, &settings).expect("render");
                    total += Duration::from_secs_f64(frame.timings.dispatch / 1e3);
                }
                total
            });
        });
    }
    group.finish();
    let _ = std::fs::remove_dir_all(&cache);
}

criterion_group!(benches, skip);
criterion_main!(benches);
