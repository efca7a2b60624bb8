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
//! `MARCHER_BENCH_SCENES`, `MARCHER_BENCH_ROUNDS` (default 7),
//! `MARCHER_BENCH_SIZE` and `MARCHER_BENCH_PROCESSES` as in the naive bench:
//! with P processes the ratios of every process's rounds are pooled, and a
//! column gives the lowest and highest of the processes' medians.
#![allow(clippy::expect_used, clippy::cast_precision_loss)]

use marcher::reference::metrics::quartiles;
use marcher::render::{bundled_scenes, CompiledScene, RenderSettings, Shadows, Strategy, View};
use marcher::testing::PooledRatios;

/// A scene's name and each variant's dispatch times in ms, one a round.
type SceneTimes = (String, Vec<Vec<f64>>);

/// Each variant's dispatch times in ms, one a round, for every scene asked for.
fn measure(
    renderer: &marcher::render::Renderer,
    opts: &marcher::testing::BenchOptions,
    variants: &[(&str, RenderSettings)],
) -> Vec<SceneTimes> {
    let mut scenes = Vec::new();
    for info in bundled_scenes() {
        if !opts.includes(info.name) {
            continue;
        }
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        let render = |s: &RenderSettings| match marcher::testing::render_even_if_cut(renderer, &scene, s) {
            Ok((f, _)) => f.timings.dispatch,
            Err(e) => panic!("{}: {e}", info.name),
        };
        for (_, s) in variants {
            render(s);
        }
        let mut times = vec![Vec::new(); variants.len()];
        for _ in 0..opts.rounds {
            for ((_, s), t) in variants.iter().zip(&mut times) {
                // The second of two: a variant whose output buffers differ from
                // the one before (the record, linear colour) gets fresh ones,
                // whose pages the first dispatch faults in.
                render(s);
                t.push(render(s));
            }
        }
        scenes.push((info.name.to_owned(), times));
    }
    scenes
}

/// A child process's line: scene, variant index, its times.
fn line(scene: &str, variant: usize, times: &[f64]) -> String {
    let times: Vec<String> = times.iter().map(f64::to_string).collect();
    format!("times\t{scene}\t{variant}\t{}", times.join(","))
}

fn parse(line: &str) -> Option<(String, usize, Vec<f64>)> {
    let f: Vec<&str> = line.strip_prefix("times\t")?.split('\t').collect();
    let [scene, variant, times] = f[..] else { return None };
    let times = times.split(',').map(|t| t.parse().ok()).collect::<Option<_>>()?;
    Some((scene.to_owned(), variant.parse().ok()?, times))
}

fn main() {
    let opts = marcher::testing::BenchOptions::from_env(7);
    let (w, h) = (opts.width, opts.height);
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
    let child = marcher::testing::is_bench_child();
    // Per process, per scene, each variant's times.
    let (device, processes): (String, Vec<Vec<SceneTimes>>) = if opts.processes > 1 && !child {
        let (device, outputs) = marcher::testing::bench_processes(&opts);
        let runs = outputs
            .iter()
            .map(|o| {
                let mut scenes: Vec<SceneTimes> = Vec::new();
                for (scene, v, times) in o.lines().filter_map(parse) {
                    if scenes.last().map_or(true, |(s, _)| *s != scene) {
                        scenes.push((scene, vec![Vec::new(); variants.len()]));
                    }
                    if let Some((_, t)) = scenes.last_mut() {
                        t[v] = times;
                    }
                }
                scenes
            })
            .collect();
        (device, runs)
    } else {
        let Some(renderer) = marcher::testing::unvalidated() else { return };
        (renderer.device().info().name.clone(), vec![measure(&renderer, &opts, &variants)])
    };
    if child {
        println!("device\t{device}");
        for (scene, times) in &processes[0] {
            for (v, t) in times.iter().enumerate() {
                println!("{}", line(scene, v, t));
            }
        }
        return;
    }
    let p = processes.len();
    let rounds = opts.rounds.div_ceil(p) * p;
    println!("budget bench: {w}x{h}, {rounds} rounds in {p} process(es), device {device}");
    // Per scene, each variant's median ratio to the default, for the summary.
    let mut summary: Vec<(&str, Vec<f64>)> = Vec::new();
    for info in bundled_scenes() {
        let runs: Vec<&Vec<Vec<f64>>> =
            processes.iter().filter_map(|r| r.iter().find(|(n, _)| n == info.name).map(|(_, t)| t)).collect();
        if runs.is_empty() {
            continue;
        }
        println!(
            "\n`{}`\n| variant | ms (median) | / default: median (quartiles) | per process |\n|---|---|---|---|",
            info.name
        );
        let mut medians = Vec::new();
        for (i, (name, _)) in variants.iter().enumerate() {
            // Each round's ratio to the default of the same round and process.
            let ratios_of =
                |t: &Vec<Vec<f64>>| -> Vec<f64> { t[i].iter().zip(&t[0]).map(|(a, b)| a / b).collect() };
            let ratios = PooledRatios::of(&runs.iter().map(|t| ratios_of(t)).collect::<Vec<_>>());
            let ms = quartiles(&runs.iter().flat_map(|t| t[i].iter().copied()).collect::<Vec<_>>()).1;
            println!("| {name} | {ms:.1} | {ratios} |");
            medians.push(if i == 0 { ms } else { ratios.median });
        }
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
