//! Accuracy of the default strategy against the CPU f64 reference (src/reference),
//! on every bundled scene at 640×360, and its cost against the `plain` points of
//! the time-vs-error sweep. Evaluation counts and errors are deterministic; no
//! time is asserted. References are cached on disk (testing::cache_dir()).
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::cast_precision_loss)]

use marcher::reference::sweep::{plain_grid, SweepPoint};
use marcher::reference::{compare, ErrorReport, Reference};
use marcher::render::{bundled_scenes, CompiledScene, RenderSettings, Renderer};
use marcher::testing::{cache_dir, validated};

const SIZE: (u32, u32) = (640, 360);

struct Case {
    name: &'static str,
    scene: CompiledScene,
    reference: Reference,
}

/// Primary-ray map() evaluations per pixel and the error, for one scene.
fn measure(renderer: &Renderer, case: &Case, point: &SweepPoint) -> (f64, ErrorReport) {
    let mut settings = RenderSettings::new(SIZE.0, SIZE.1);
    point.apply(&mut settings);
    let frame = renderer.render(&case.scene, &settings).expect("render");
    let evals = frame.map_evals().primary as f64 / f64::from(SIZE.0 * SIZE.1);
    (evals, compare(&frame, &case.reference))
}

#[test]
fn the_default_strategy_meets_its_error_bounds_with_fewer_evaluations_than_plain() {
    let Some(ctx) = validated() else { return };
    let renderer = ctx.renderer();
    let cases: Vec<Case> = bundled_scenes()
        .into_iter()
        .map(|info| {
            let scene = CompiledScene::bundled(info.name).expect("bundled");
            let base = RenderSettings::new(SIZE.0, SIZE.1);
            let reference = Reference::cached(&scene, &base, &cache_dir()).expect("reference");
            Case { name: info.name, scene, reference }
        })
        .collect();
    let default = SweepPoint::default_of(RenderSettings::new(1, 1).strategy);
    let mut default_evals = 0.0;
    let (mut worst_p99, mut worst_mismatch) = (0.0_f64, 0.0_f64);
    for case in &cases {
        let (evals, e) = measure(renderer, case, &default);
        println!(
            "{}: {evals:.2} evals/px, p99 depth {:.4} footprints, mismatches {} ({:.4}%), grazing {}, normal p99 {:.2}°, PSNR {:.2} dB",
            case.name,
            e.depth_p99,
            e.mismatches,
            100.0 * e.mismatch_fraction,
            e.grazing,
            e.normal_p99,
            e.psnr
        );
        assert!(e.depth_p99 <= 0.1, "{}: p99 depth error {} footprints", case.name, e.depth_p99);
        assert!(e.mismatch_fraction <= 0.0002, "{}: {} hit mismatches", case.name, e.mismatches);
        default_evals += evals / cases.len() as f64;
        worst_p99 = worst_p99.max(e.depth_p99);
        worst_mismatch = worst_mismatch.max(e.mismatch_fraction);
    }
    // The cheapest plain point whose worst p99 depth error and worst mismatch
    // fraction over the scenes are no worse than the default's. For each step cap,
    // thresholds run from loose to tight and stop at the first that qualifies
    // (a tighter one only costs more); a point is dropped at its first scene
    // that is worse.
    let mut cheapest: Option<(f64, SweepPoint)> = None;
    let grid = plain_grid();
    let mut caps: Vec<u32> = grid.iter().map(|p| p.max_steps).collect();
    caps.sort_unstable();
    caps.dedup();
    for cap in caps {
        let mut by_eps: Vec<&SweepPoint> = grid.iter().filter(|p| p.max_steps == cap).collect();
        by_eps.sort_by(|a, b| b.eps.total_cmp(&a.eps));
        for point in by_eps {
            let mut evals = 0.0;
            let qualifies = cases.iter().all(|case| {
                let (n, e) = measure(renderer, case, point);
                evals += n / cases.len() as f64;
                e.depth_p99 <= worst_p99 && e.mismatch_fraction <= worst_mismatch
            });
            if qualifies {
                println!("plain qualifies: {} at {evals:.2} evals/px", point.label());
                if cheapest.map_or(true, |(c, _)| evals < c) {
                    cheapest = Some((evals, *point));
                }
                break;
            }
        }
    }
    let (plain_evals, point) = cheapest.expect("some plain point is as accurate as the default");
    println!(
        "default {}: {default_evals:.2} evals/px, worst p99 {worst_p99:.4}, worst mismatch {:.4}%; \
         cheapest plain as accurate: {} at {plain_evals:.2} ({:.1}% fewer)",
        default.label(),
        100.0 * worst_mismatch,
        point.label(),
        100.0 * (1.0 - default_evals / plain_evals)
    );
    assert!(
        default_evals <= 0.75 * plain_evals,
        "the default takes {default_evals:.2} evaluations a pixel, the cheapest plain point as accurate {plain_evals:.2}"
    );
}
