//! Compute against fragment, per bundled scene, at 1280×720: GPU-timestamp
//! dispatch (or draw) time, warm (each pipeline rendered once before timing, so
//! lavapipe's JIT is done), without validation. Outputs are checked identical.
//!
//! Criterion times each pipeline on its own. On a shared machine the speed
//! drifts between one benchmark and the next by more than the differences
//! measured here, so the bench also prints a paired comparison: per scene, 11
//! rounds that each render compute (default workgroup order), compute in row
//! order and the fragment pass one after the other, the median of each, and
//! the median and quartiles of each round's compute / fragment ratio.
//!
//! Each pipeline kind gets a device of its own: on lavapipe, a compute dispatch
//! recorded after a draw on the same queue reports a near-zero timestamp span
//! (measured: 0.05 ms for a dispatch that took 72 ms of wall time), so mixing
//! them on one device would time compute wrongly.
#![allow(clippy::expect_used)]

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use marcher::render::{
    bundled_scenes, CompiledScene, PipelineKind, RenderSettings, Renderer, WorkgroupOrder,
};

const ROUNDS: usize = 11;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn pipelines(c: &mut Criterion) {
    let Some(compute_renderer) = marcher::testing::unvalidated() else { return };
    let Some(fragment_renderer) = marcher::testing::unvalidated() else { return };
    let mut group = c.benchmark_group("pipeline_1280x720");
    group.sample_size(10).measurement_time(Duration::from_secs(4)).warm_up_time(Duration::from_millis(500));
    let mut paired = Vec::new();
    for info in bundled_scenes() {
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        let compute = RenderSettings::new(1280, 720);
        let rows = RenderSettings { workgroup_order: WorkgroupOrder::Rows, ..compute.clone() };
        let fragment = RenderSettings { pipeline: PipelineKind::Fragment, ..compute.clone() };
        let variants: [(&str, &RenderSettings, &Renderer); 3] = [
            ("compute", &compute, &compute_renderer),
            ("compute-rows", &rows, &compute_renderer),
            ("fragment", &fragment, &fragment_renderer),
        ];
        let first = compute_renderer.render(&scene, &compute).expect("compute");
        for (kind, settings, renderer) in &variants[1..] {
            let f = renderer.render(&scene, settings).expect(kind);
            let same = f.pixels.iter().zip(&first.pixels).all(|(a, b)| a.own() == b.own());
            assert!(f.color == first.color && same, "{}: {kind} differs", info.name);
        }
        for (kind, settings, renderer) in [variants[0], variants[2]] {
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
        let mut times = [(); 3].map(|()| Vec::with_capacity(ROUNDS));
        for _ in 0..ROUNDS {
            for ((_, settings, renderer), t) in variants.iter().zip(&mut times) {
                t.push(renderer.render(&scene, settings).expect("render").timings.dispatch);
            }
        }
        // Each round's own ratio, so that a drift of the machine's speed
        // between rounds cancels: the median and the range of the middle half.
        let mut ratios: Vec<f64> = times[0].iter().zip(&times[2]).map(|(c, f)| c / f).collect();
        ratios.sort_by(f64::total_cmp);
        let quartiles = (ratios[ROUNDS / 4], ratios[ROUNDS / 2], ratios[3 * ROUNDS / 4]);
        paired.push((info.name, times.map(median), quartiles));
    }
    group.finish();
    println!("\npaired medians over {ROUNDS} rounds (ms; compute = the default workgroup order):");
    println!(
        "| scene | compute | compute, rows | fragment | compute / fragment | per round: median (quartiles) |"
    );
    println!("|---|---|---|---|---|---|");
    for (name, [c, r, f], (q1, q2, q3)) in paired {
        println!("| `{name}` | {c:.1} | {r:.1} | {f:.1} | {:.3} | {q2:.3} ({q1:.3}–{q3:.3}) |", c / f);
    }
}

criterion_group!(benches, pipelines);
criterion_main!(benches);
