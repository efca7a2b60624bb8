//! Where a default frame's time goes, per bundled scene at 1280×720, warm,
//! without validation: the default frame (colour only, sRGB 8-bit: what
//! `marcher SCENE -o out.png` draws) against the same frame
//! with one piece switched off or changed by its specialisation constant or
//! setting. Each of ROUNDS rounds renders every variant in turn, twice, and
//! times the second (a variant with other output buffers than the one before
//! gets fresh ones, whose pages the first dispatch faults in); the
//! bench prints per variant the median of its per-round ratio to the default
//! (a drift of the machine's speed between rounds cancels) and the median time,
//! then one table of every scene: the default's median time and each
//! variant's median ratio.
//!
//! `MARCHER_BENCH_SCENES`, `MARCHER_BENCH_ROUNDS` (default 7) and
//! `MARCHER_BENCH_SIZE` as in the naive bench.
#![allow(clippy::expect_used, clippy::cast_precision_loss)]

use marcher::reference::metrics::quartiles;
use marcher::render::{bundled_scenes, CompiledScene, RenderSettings, Shadows, Strategy, View};

fn main() {
    let Some(renderer) = marcher::testing::unvalidated() else { return };
    let opts = marcher::testing::BenchOptions::from_env(7);
    let (rounds, w, h) = (opts.rounds, opts.width, opts.height);
    let base = RenderSettings { pixel_data: false, srgb8: true, ..RenderSettings::new(w, h) };
    let with_strategy = |s: Strategy| {
        let mut r = base.clone();
        r.set_strategy(s);
        r
    };
    let variants: Vec<(&str, RenderSettings)> = vec![
        ("default", base.clone()),
        ("pixel data on", RenderSettings { pixel_data: true, ..base.clone() }),
        ("linear colour (float32)", RenderSettings { srgb8: false, ..base.clone() }),
        ("no shadow refinement", RenderSettings { shadow_refine: 0, ..base.clone() }),
        ("no shadows", RenderSettings { shadows: Shadows::None, ..base.clone() }),
        (
            "no shading (depth view)",
            RenderSettings { shadows: Shadows::None, view: View::Depth, ..base.clone() },
        ),
        ("strategy plain", with_strategy(Strategy::Plain)),
        // plain's cheapest point as accurate as the default (tests/accuracy.rs).
        (
            "plain, eps 3e-5, 512 steps",
            RenderSettings { eps: 3e-5, max_steps: 512, ..with_strategy(Strategy::Plain) },
        ),
        ("strategy enhanced", with_strategy(Strategy::Enhanced)),
        ("strategy relaxed", with_strategy(Strategy::Relaxed)),
        ("no skipping", RenderSettings { skip: false, ..base.clone() }),
        ("inline bound tests on", RenderSettings { inline_bound_tests: Some(true), ..base.clone() }),
        ("coarse silhouettes", RenderSettings { fine_silhouettes: false, ..base.clone() }),
        ("sky rows marched", RenderSettings { skip_sky: false, ..base.clone() }),
    ];
    println!("budget bench: {w}x{h}, {rounds} rounds, device {}", renderer.device().info().name);
    // Per scene, each variant's median ratio to the default, for the summary.
    let mut summary: Vec<(&str, Vec<f64>)> = Vec::new();
    for info in bundled_scenes() {
        if !opts.includes(info.name) {
            continue;
        }
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        let render = |s: &RenderSettings| match marcher::testing::render_even_if_cut(&renderer, &scene, s) {
            Ok((f, _)) => f.timings.dispatch,
            Err(e) => panic!("{}: {e}", info.name),
        };
        for (_, s) in &variants {
            render(s);
        }
        let mut times = vec![Vec::new(); variants.len()];
        for _ in 0..rounds {
            for ((_, s), t) in variants.iter().zip(&mut times) {
                // The second of two: a variant whose output buffers differ from
                // the one before (the record, linear colour) gets fresh ones,
                // whose pages the first dispatch faults in.
                render(s);
                t.push(render(s));
            }
        }
        println!(
            "\n`{}`\n| variant | ms (median) | / default: median (quartiles) |\n|---|---|---|",
            info.name
        );
        let mut medians = Vec::new();
        for ((name, _), t) in variants.iter().zip(&times) {
            let ratios: Vec<f64> = t.iter().zip(&times[0]).map(|(a, b)| a / b).collect();
            let (q1, q2, q3) = quartiles(&ratios);
            println!("| {name} | {:.1} | {q2:.3} ({q1:.3}–{q3:.3}) |", quartiles(t).1);
            medians.push(q2);
        }
        medians[0] = quartiles(&times[0]).1;
        summary.push((info.name, medians));
    }
    // Every scene at once: the default's median ms, then each variant's
    // median per-round ratio to it.
    println!(
        "\n| variant | {} |",
        summary.iter().map(|(n, _)| format!("`{n}`")).collect::<Vec<_>>().join(" | ")
    );
    println!("|---|{}", "---|".repeat(summary.len()));
    for (i, (name, _)) in variants.iter().enumerate() {
        let cells: Vec<String> = summary
            .iter()
            .map(|(_, m)| if i == 0 { format!("{:.1} ms", m[0]) } else { format!("{:.2}", m[i]) })
            .collect();
        println!("| {name} | {} |", cells.join(" | "));
    }
}
