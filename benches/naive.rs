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
//! `MARCHER_BENCH_PROCESSES=P` splits the rounds over P fresh processes of the
//! bench, one after another, and adds the lowest and highest of their median
//! ratios: one pipeline can run a third slower than its twin for a whole
//! process on lavapipe (BENCHMARKS.md), which one process cannot tell from a
//! real difference.
#![allow(clippy::expect_used, clippy::cast_precision_loss)]

use marcher::reference::metrics::{frame_psnr, quartiles};
use marcher::render::{bundled_scenes, CompiledScene, RenderSettings, Renderer};
use marcher::testing::{BenchOptions, PooledRatios};

/// One scene's rounds in one process.
struct Run {
    scene: String,
    psnr: f64,
    evals: u64,
    naive_evals: u64,
    /// Each round's dispatch, default and naive, in ms.
    times: Vec<(f64, f64)>,
}

impl Run {
    /// One line a parent reads back: tab-separated, times as `default/naive`.
    fn line(&self) -> String {
        let times: Vec<String> = self.times.iter().map(|(a, b)| format!("{a}/{b}")).collect();
        format!(
            "run\t{}\t{}\t{}\t{}\t{}",
            self.scene,
            self.psnr,
            self.evals,
            self.naive_evals,
            times.join(",")
        )
    }

    fn parse(line: &str) -> Option<Self> {
        let f: Vec<&str> = line.strip_prefix("run\t")?.split('\t').collect();
        let [scene, psnr, evals, naive_evals, times] = f[..] else { return None };
        let times = times
            .split(',')
            .map(|t| t.split_once('/').and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?))))
            .collect::<Option<_>>()?;
        Some(Self {
            scene: scene.to_owned(),
            psnr: psnr.parse().ok()?,
            evals: evals.parse().ok()?,
            naive_evals: naive_evals.parse().ok()?,
            times,
        })
    }

    fn ratios(&self) -> Vec<f64> {
        self.times.iter().map(|(a, b)| a / b).collect()
    }
}

fn measure(renderer: &Renderer, opts: &BenchOptions, name: &str) -> Run {
    let (w, h) = (opts.width, opts.height);
    let scene = CompiledScene::bundled(name).expect("bundled");
    let default = RenderSettings { pixel_data: false, srgb8: true, ..RenderSettings::new(w, h) };
    let counted = RenderSettings { pixel_data: true, ..default.clone() };
    // Counting runs (also the warm-up of the counting pipelines).
    let evals = renderer.render(&scene, &counted).expect("default").map_evals().total;
    let (_, naive_evals) = renderer.render_naive(&scene, &default, true).expect("naive");
    // Warm-up of the timed pipelines, and the images compared.
    let ours = renderer.render(&scene, &default).expect("default");
    let (theirs, _) = renderer.render_naive(&scene, &default, false).expect("naive");
    let times = (0..opts.rounds)
        .map(|_| {
            let a = renderer.render(&scene, &default).expect("default").timings.dispatch;
            (a, renderer.render_naive(&scene, &default, false).expect("naive").0.timings.dispatch)
        })
        .collect();
    Run {
        scene: name.to_owned(),
        psnr: frame_psnr(&ours, &theirs),
        evals,
        naive_evals: naive_evals.expect("counted"),
        times,
    }
}

/// The runs of P processes of this bench, each with its share of the rounds,
/// and the device they name.
fn in_processes(opts: &BenchOptions) -> (String, Vec<Vec<Run>>) {
    let (device, outputs) = marcher::testing::bench_processes(opts);
    (device, outputs.iter().map(|o| o.lines().filter_map(Run::parse).collect()).collect())
}

fn main() {
    let opts = BenchOptions::from_env(9);
    let scenes: Vec<&str> = bundled_scenes().iter().map(|i| i.name).filter(|n| opts.includes(n)).collect();
    let child = marcher::testing::is_bench_child();
    let (device, processes) = if opts.processes > 1 && !child {
        in_processes(&opts)
    } else {
        let Some(renderer) = marcher::testing::unvalidated() else { return };
        let runs = scenes.iter().map(|name| measure(&renderer, &opts, name)).collect();
        (renderer.device().info().name.clone(), vec![runs])
    };
    if child {
        println!("device\t{device}");
        for run in &processes[0] {
            println!("{}", run.line());
        }
        return;
    }
    let (w, h, p) = (opts.width, opts.height, processes.len());
    let rounds = opts.rounds.div_ceil(p) * p;
    println!("naive bench: {w}x{h}, {rounds} rounds in {p} process(es), device {device}");
    println!("| scene | default ms | naive ms | default / naive: median (quartiles) | per process | PSNR dB | evaluations default | naive |");
    println!("|---|---|---|---|---|---|---|---|");
    for name in scenes {
        let runs: Vec<&Run> =
            processes.iter().filter_map(|runs| runs.iter().find(|r| r.scene == name)).collect();
        let Some(first) = runs.first() else { continue };
        let ratios = PooledRatios::of(&runs.iter().map(|r| r.ratios()).collect::<Vec<_>>());
        let times = |f: fn(&(f64, f64)) -> f64| {
            quartiles(&runs.iter().flat_map(|r| r.times.iter().map(f)).collect::<Vec<_>>()).1
        };
        println!(
            "| `{name}` | {:.1} | {:.1} | {ratios} | {:.1} | {} | {} |",
            times(|t| t.0),
            times(|t| t.1),
            first.psnr,
            first.evals,
            first.naive_evals
        );
    }
}
