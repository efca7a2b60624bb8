//! The renderer's default frame against the naive baseline (glsl/naive.comp:
//! the lecture's loop around the scene's generated map()), per bundled scene at
//! 1280×720: GPU-timestamp dispatch time, warm (each pipeline rendered before
//! timing, so lavapipe's JIT is done), without validation.
//!
//! "Default" is what `marcher SCENE -o out.png` draws: default settings, colour
//! only (`pixel_data` off), sRGB 8-bit as a PNG holds it (`srgb8`). Each of
//! ROUNDS rounds renders default then naive; the bench prints the median and
//! quartiles of each round's ratio default / naive (a drift of the machine's
//! speed between rounds cancels), the medians of both times, the PSNR of the
//! two images against each other, and both map() evaluation counts (from
//! separate counting runs, untimed).
//!
//! `MARCHER_BENCH_SCENES=hand,lecture` limits the scenes, `MARCHER_BENCH_ROUNDS`
//! sets the rounds (default 9), `MARCHER_BENCH_SIZE=WxH` the size.
#![allow(clippy::expect_used, clippy::cast_precision_loss)]

use marcher::reference::metrics::{frame_psnr, quartiles};
use marcher::render::{bundled_scenes, CompiledScene, RenderSettings};

fn main() {
    let Some(renderer) = marcher::testing::unvalidated() else { return };
    let opts = marcher::testing::BenchOptions::from_env(9);
    let (rounds, w, h) = (opts.rounds, opts.width, opts.height);
    println!("naive bench: {w}x{h}, {rounds} rounds, device {}", renderer.device().info().name);
    println!("| scene | default ms | naive ms | default / naive: median (quartiles) | PSNR dB | evaluations default | naive |");
    println!("|---|---|---|---|---|---|---|");
    for info in bundled_scenes() {
        if !opts.includes(info.name) {
            continue;
        }
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        let default = RenderSettings { pixel_data: false, srgb8: true, ..RenderSettings::new(w, h) };
        let counted = RenderSettings { pixel_data: true, ..default.clone() };
        // Counting runs (also the warm-up of the counting pipelines).
        let evals = renderer.render(&scene, &counted).expect("default").map_evals().total;
        let (_, naive_evals) = renderer.render_naive(&scene, &default, true).expect("naive");
        // Warm-up of the timed pipelines, and the images compared.
        let ours = renderer.render(&scene, &default).expect("default");
        let (theirs, _) = renderer.render_naive(&scene, &default, false).expect("naive");
        let psnr = frame_psnr(&ours, &theirs);
        let mut times = (Vec::new(), Vec::new());
        for _ in 0..rounds {
            times.0.push(renderer.render(&scene, &default).expect("default").timings.dispatch);
            times.1.push(renderer.render_naive(&scene, &default, false).expect("naive").0.timings.dispatch);
        }
        let ratios: Vec<f64> = times.0.iter().zip(&times.1).map(|(a, b)| a / b).collect();
        let (q1, q2, q3) = quartiles(&ratios);
        println!(
            "| `{}` | {:.1} | {:.1} | {q2:.3} ({q1:.3}–{q3:.3}) | {psnr:.1} | {evals} | {} |",
            info.name,
            quartiles(&times.0).1,
            quartiles(&times.1).1,
            naive_evals.expect("counted")
        );
    }
}
