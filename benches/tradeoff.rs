//! The time-vs-error benchmark: `cargo bench --bench tradeoff [-- --fast]`.
//!
//! Sweeps eps, max steps and ω for every strategy (src/reference/sweep.rs) on
//! every bundled scene, and writes under target/tradeoff/: `tradeoff.csv` (one
//! row per scene and point), `tradeoff.md` (per point, over all scenes: time
//! over the default's as a geometric mean over scenes, total time, mean
//! evaluations, worst errors; the Pareto front of that time ratio against
//! worst p99 depth error marked) and `tradeoff.svg` (the plot).
//!
//! Errors (against the CPU reference, cached on disk) and evaluations come from
//! one counted frame per point. Time is the colour-only frame (`pixel_data`
//! off: no record, no counters; linear colour), warm (every pipeline rendered before timing),
//! GPU-timestamp dispatch: in each of ROUNDS rounds every point is timed right
//! after the default, and a scene's time ratio is the median of those per-round
//! ratios (a drift of the machine's speed cancels; the default's own row, two
//! runs of one setting, shows what noise is left). `--fast`: 160×90, a few
//! points; otherwise 640×360, the full grid. `--size WxH` overrides the size;
//! `MARCHER_BENCH_ROUNDS` sets the rounds (default 3), `MARCHER_BENCH_SCENES=a,b`
//! limits the scenes.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::cast_precision_loss)]

use std::fmt::Write as _;
use std::path::PathBuf;

use marcher::reference::metrics::quartiles;
use marcher::reference::sweep::{self, SweepPoint};
use marcher::reference::{compare, ErrorReport, Reference};
use marcher::render::{bundled_scenes, CompiledScene, RenderSettings, Strategy};
use plotters::prelude::*;

struct Row {
    scene: String,
    point: SweepPoint,
    gpu_ms: f64,
    /// The median of the per-round ratios of this point's time to the default's.
    time_ratio: f64,
    primary_per_px: f64,
    total_per_px: f64,
    capped: u64,
    error: ErrorReport,
}

struct Aggregate {
    point: SweepPoint,
    gpu_ms: f64,
    /// The geometric mean over scenes of this point's time over the default
    /// point's: a sum of times would rank the points by the slowest scene alone.
    time_ratio: f64,
    primary_per_px: f64,
    worst_p99: f64,
    worst_mismatch: f64,
    worst_psnr: f64,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let fast = args.iter().any(|a| a == "--fast");
    let mut size = if fast { (160, 90) } else { (640, 360) };
    if let Some(i) = args.iter().position(|a| a == "--size") {
        let (w, h) = args[i + 1].split_once('x').expect("--size WxH");
        size = (w.parse().expect("width"), h.parse().expect("height"));
    }
    let Some(renderer) = marcher::testing::unvalidated() else {
        eprintln!("tradeoff: no Vulkan device");
        std::process::exit(1);
    };
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target").join("tradeoff");
    std::fs::create_dir_all(&out).expect("create target/tradeoff");
    let points = sweep::grid(fast);
    let opts = marcher::testing::BenchOptions::from_env(3);
    let default = SweepPoint::default_of(Strategy::default());
    let cache = marcher::testing::cache_dir();
    let mut rows = Vec::new();
    for info in bundled_scenes() {
        if !opts.includes(info.name) {
            continue;
        }
        let scene = CompiledScene::bundled(info.name).expect("bundled");
        let base = RenderSettings::new(size.0, size.1);
        let reference = Reference::cached(&scene.scene, &base, &cache).expect("reference");
        let px = f64::from(size.0 * size.1);
        let timed = |point: &SweepPoint| {
            let mut settings = RenderSettings { pixel_data: false, ..base.clone() };
            point.apply(&mut settings);
            settings
        };
        let mut scene_rows: Vec<Row> = points
            .iter()
            .map(|point| {
                let mut settings = base.clone();
                point.apply(&mut settings);
                let frame = renderer.render(&scene, &settings).expect("render");
                // The warm-up of the timed pipeline.
                renderer.render(&scene, &timed(point)).expect("render");
                let evals = frame.map_evals();
                Row {
                    scene: info.name.to_owned(),
                    point: *point,
                    gpu_ms: f64::NAN,
                    time_ratio: f64::NAN,
                    primary_per_px: evals.primary as f64 / px,
                    total_per_px: evals.total as f64 / px,
                    capped: frame.capped(),
                    error: compare(&frame, &reference),
                }
            })
            .collect();
        let dispatch =
            |settings: &RenderSettings| renderer.render(&scene, settings).expect("render").timings.dispatch;
        let default_settings = timed(&default);
        let mut times = vec![(Vec::new(), Vec::new()); points.len()];
        for _ in 0..opts.rounds {
            for (point, (mine, ratios)) in points.iter().zip(&mut times) {
                let before = dispatch(&default_settings);
                let t = dispatch(&timed(point));
                mine.push(t);
                ratios.push(t / before);
            }
        }
        for (row, (mine, ratios)) in scene_rows.iter_mut().zip(&times) {
            row.gpu_ms = quartiles(mine).1;
            row.time_ratio = quartiles(ratios).1;
        }
        rows.extend(scene_rows);
        eprintln!("tradeoff: {} done ({} points, {} rounds)", info.name, points.len(), opts.rounds);
    }
    let agg: Vec<Aggregate> = points
        .iter()
        .map(|p| {
            let mine: Vec<&Row> = rows.iter().filter(|r| r.point == *p).collect();
            let log_ratio: f64 = mine.iter().map(|r| r.time_ratio.ln()).sum::<f64>() / mine.len() as f64;
            Aggregate {
                point: *p,
                gpu_ms: mine.iter().map(|r| r.gpu_ms).sum(),
                time_ratio: log_ratio.exp(),
                primary_per_px: mine.iter().map(|r| r.primary_per_px).sum::<f64>() / mine.len() as f64,
                worst_p99: mine.iter().map(|r| r.error.depth_p99).fold(0.0, f64::max),
                worst_mismatch: mine.iter().map(|r| r.error.mismatch_fraction).fold(0.0, f64::max),
                worst_psnr: mine.iter().map(|r| r.error.psnr).fold(f64::INFINITY, f64::min),
            }
        })
        .collect();
    let front = sweep::pareto_front(&agg, |a| a.time_ratio, |a| a.worst_p99);
    // The deterministic front: evaluations against error, among the points whose
    // hit mismatches stay within 0.02% on every scene.
    let valid: Vec<usize> = (0..agg.len()).filter(|&i| agg[i].worst_mismatch <= 0.0002).collect();
    let evals_front: Vec<usize> =
        sweep::pareto_front(&valid, |&i| agg[i].primary_per_px, |&i| agg[i].worst_p99)
            .into_iter()
            .map(|k| valid[k])
            .collect();
    write_csv(&out, &rows);
    write_table(&out, &agg, &front, &evals_front, size, fast, opts.rounds);
    plot(&out, &agg, &front, size).expect("plot");
    println!("tradeoff: wrote {}/tradeoff.{{csv,md,svg}}", out.display());
}

fn write_csv(out: &std::path::Path, rows: &[Row]) {
    let mut s = String::from(
        "scene,strategy,eps,max_steps,omega,gpu_ms,time_ratio,primary_evals_per_px,total_evals_per_px,capped,\
         mismatch_fraction,grazing,depth_p50,depth_p99,depth_max,normal_p50,normal_p99,psnr\n",
    );
    for r in rows {
        let e = &r.error;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{:.4},{:.4},{:.4},{:.4},{},{:.6},{},{:.5},{:.5},{:.4},{:.4},{:.4},{:.3}",
            r.scene,
            r.point.strategy.name(),
            r.point.eps,
            r.point.max_steps,
            r.point.omega,
            r.gpu_ms,
            r.time_ratio,
            r.primary_per_px,
            r.total_per_px,
            r.capped,
            e.mismatch_fraction,
            e.grazing,
            e.depth_p50,
            e.depth_p99,
            e.depth_max,
            e.normal_p50,
            e.normal_p99,
            e.psnr
        );
    }
    std::fs::write(out.join("tradeoff.csv"), s).expect("write csv");
}

fn is_default(p: &SweepPoint) -> bool {
    *p == SweepPoint::default_of(p.strategy)
}

fn write_table(
    out: &std::path::Path,
    agg: &[Aggregate],
    front: &[usize],
    evals_front: &[usize],
    size: (u32, u32),
    fast: bool,
    rounds: usize,
) {
    let mut order: Vec<usize> = (0..agg.len()).collect();
    order.sort_by(|&a, &b| agg[a].time_ratio.total_cmp(&agg[b].time_ratio));
    let mut s = format!(
        "Time against error over all bundled scenes at {}×{}{} (`cargo bench --bench tradeoff{}`).\n\
         Time: the colour-only frame's warm dispatch, each point timed right after the default in\n\
         {} rounds; per scene the median of those per-round ratios, then the geometric mean over\n\
         scenes; and the sum over scenes of the point's median dispatch. Evaluations: primary-ray map() calls per\n\
         pixel, averaged over scenes; errors: the worst scene. ★ on the Pareto front of the time ratio\n\
         against p99 depth error; ◆ on the front of evaluations against p99 depth error among the\n\
         points with at most 0.02% mismatches on every scene; (default) the strategy's default.\n\n\
         | strategy | eps | max steps | ω | time / default | GPU ms (sum) | evals/px | worst p99 depth (footprints) | worst mismatch | worst PSNR dB | |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
        size.0,
        size.1,
        if fast { ", fast run" } else { "" },
        if fast { " -- --fast" } else { "" },
        rounds
    );
    for i in order {
        let a = &agg[i];
        let mark =
            [(front.contains(&i), "★"), (evals_front.contains(&i), "◆"), (is_default(&a.point), "(default)")]
                .iter()
                .filter(|m| m.0)
                .map(|m| m.1)
                .collect::<Vec<_>>()
                .join(" ");
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.3} | {:.1} | {:.2} | {:.4} | {:.4}% | {:.2} | {mark} |",
            a.point.strategy.name(),
            a.point.eps,
            a.point.max_steps,
            a.point.omega,
            a.time_ratio,
            a.gpu_ms,
            a.primary_per_px,
            a.worst_p99,
            100.0 * a.worst_mismatch,
            a.worst_psnr
        );
    }
    std::fs::write(out.join("tradeoff.md"), s).expect("write table");
}

fn plot(
    out: &std::path::Path,
    agg: &[Aggregate],
    front: &[usize],
    size: (u32, u32),
) -> Result<(), Box<dyn std::error::Error>> {
    let path = out.join("tradeoff.svg");
    let root = SVGBackend::new(&path, (960, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let floor = 1e-4;
    let y = |a: &Aggregate| a.worst_p99.max(floor);
    let x_min = agg.iter().map(|a| a.time_ratio).fold(f64::INFINITY, f64::min) * 0.98;
    let x_max = agg.iter().map(|a| a.time_ratio).fold(0.0, f64::max) * 1.02;
    let y_max = agg.iter().map(y).fold(floor, f64::max) * 2.0;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("time against error, all bundled scenes, {}×{}", size.0, size.1), ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x_min..x_max, (floor..y_max).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("GPU time over the default's, geometric mean over scenes (warm)")
        .y_desc("worst p99 depth error (pixel footprints)")
        .draw()?;
    let colors = [
        (Strategy::Plain, RED),
        (Strategy::Relative, BLUE),
        (Strategy::Relaxed, GREEN),
        (Strategy::Enhanced, MAGENTA),
    ];
    for (strategy, color) in colors {
        let pts: Vec<(f64, f64)> =
            agg.iter().filter(|a| a.point.strategy == strategy).map(|a| (a.time_ratio, y(a))).collect();
        chart
            .draw_series(pts.iter().map(|p| Circle::new(*p, 3, color.filled())))?
            .label(strategy.name())
            .legend(move |(px, py)| Circle::new((px, py), 4, color.filled()));
    }
    let line: Vec<(f64, f64)> = front.iter().map(|&i| (agg[i].time_ratio, y(&agg[i]))).collect();
    chart
        .draw_series(LineSeries::new(line, BLACK.stroke_width(2)))?
        .label("Pareto front")
        .legend(|(px, py)| PathElement::new(vec![(px - 10, py), (px + 10, py)], BLACK.stroke_width(2)));
    for a in agg.iter().filter(|a| is_default(&a.point)) {
        chart.draw_series(std::iter::once(Cross::new((a.time_ratio, y(a)), 8, BLACK.stroke_width(2))))?;
        chart.draw_series(std::iter::once(Text::new(
            format!("default {}", a.point.strategy.name()),
            (a.time_ratio, y(a) * 1.4),
            ("sans-serif", 14),
        )))?;
    }
    chart.configure_series_labels().background_style(WHITE).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}
