//! Generated scene code against the hand-written baseline, and the costs of
//! getting a scene file onto the GPU.
//!
//! - Dispatch time of `hand` (hand-written GLSL, glsl/scenes/hand.glsl) and of its
//!   generated twin (glsl/scenes/hand.scene through the code generator), warm:
//!   both pipelines are compiled by the driver before timing. GPU timestamps.
//! - One-shot costs, printed: shaderc GLSL → SPIR-V (cold) and a disk-cache load
//!   (cached); pipeline creation; the first dispatch with an empty Mesa shader
//!   cache (lavapipe's LLVM compile included) and with a filled one.
#![allow(clippy::expect_used)]

use std::path::PathBuf;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use marcher::render::{CompiledScene, RenderSettings, Renderer};

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("marcher-bench-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn twin(cache: Option<&std::path::Path>) -> CompiledScene {
    let text = marcher::shaders::BUNDLED.iter().find(|b| b.0 == "hand").expect("hand").3;
    let scene = marcher::scene::parse(text, "glsl/scenes/hand.scene").expect("parse");
    CompiledScene::from_scene(scene, "hand-twin", "glsl/scenes/hand.scene", cache).expect("compile")
}

fn first_dispatch(renderer: &Renderer, scene: &CompiledScene, settings: &RenderSettings) -> (f64, f64) {
    let f = renderer.render(scene, settings).expect("render");
    (f.timings.pipeline, f.timings.dispatch)
}

fn bench(c: &mut Criterion) {
    // Before any Vulkan call: a Mesa shader cache of our own, empty.
    let mesa = temp("mesa");
    // SAFETY: single-threaded here, before the driver or any thread reads it.
    std::env::set_var("MESA_SHADER_CACHE_DIR", &mesa);
    let settings = RenderSettings::new(640, 360);
    let cache = temp("spv");

    let start = Instant::now();
    let cold = twin(Some(&cache));
    let shaderc_ms = start.elapsed().as_secs_f64() * 1e3;
    let start = Instant::now();
    let cached = twin(Some(&cache));
    let load_ms = start.elapsed().as_secs_f64() * 1e3;
    assert_eq!(cached.cache, marcher::render::ShaderCache::Hit);
    let hand = CompiledScene::bundled("hand").expect("bundled");

    let mut jit = Vec::new();
    for round in ["empty Mesa cache", "filled Mesa cache"] {
        let Some(renderer) = marcher::testing::unvalidated() else { return };
        let (p_hand, d_hand) = first_dispatch(&renderer, &hand, &settings);
        let (p_twin, d_twin) = first_dispatch(&renderer, &cold, &settings);
        let warm_hand = renderer.render(&hand, &settings).expect("render").timings.dispatch;
        let warm_twin = renderer.render(&cold, &settings).expect("render").timings.dispatch;
        jit.push(format!(
            "{round}: pipeline creation hand {p_hand:.1} ms, twin {p_twin:.1} ms; first dispatch hand {d_hand:.1} ms, \
             twin {d_twin:.1} ms (a warm dispatch: hand {warm_hand:.1} ms, twin {warm_twin:.1} ms)"
        ));
    }
    println!("generated twin, shaderc GLSL -> SPIR-V (render.comp, cold): {shaderc_ms:.1} ms; from the disk cache: {load_ms:.2} ms");
    for line in &jit {
        println!("{line}");
    }

    let Some(renderer) = marcher::testing::unvalidated() else { return };
    let mut group = c.benchmark_group("generated_vs_hand_640x360");
    group.sample_size(10).measurement_time(Duration::from_secs(6));
    for (name, scene) in [("hand-written", &hand), ("generated", &cold)] {
        renderer.render(scene, &settings).expect("warm up");
        group.bench_function(name, |b| {
            b.iter_custom(|iters| {
                (0..iters)
                    .map(|_| {
                        Duration::from_secs_f64(
                            renderer.render(scene, &settings).expect("render").timings.dispatch / 1e3,
                        )
                    })
                    .sum()
            });
        });
    }
    group.finish();
    let _ = std::fs::remove_dir_all(&mesa);
    let _ = std::fs::remove_dir_all(&cache);
}

criterion_group!(benches, bench);
criterion_main!(benches);
