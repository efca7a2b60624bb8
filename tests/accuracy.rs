//! Accuracy of the default strategy (`relative`, chosen for its time) against
//! the CPU f64 reference (src/reference), on every bundled scene at 640×360
//! without shadows, and the cost in evaluations of it and of `enhanced` (the
//! fewest evaluations) on each scene against the `plain` points of the
//! time-vs-error sweep. Evaluation counts and errors are deterministic; no time
//! is asserted. References are cached on disk (testing::cache_dir()).
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::cast_precision_loss)]

use marcher::reference::sweep::{plain_grid, SweepPoint};
use marcher::reference::{compare, ErrorReport, Reference};
use marcher::render::{bundled_scenes, CompiledScene, RenderSettings, Renderer, Shadows, Strategy};
use marcher::testing::{cache_dir, par_map};

const SIZE: (u32, u32) = (640, 360);

struct Case {
    name: &'static str,
    scene: CompiledScene,
    reference: Reference,
}

/// The settings every frame and reference here starts from: no shadow rays,
/// which change no hit, depth or primary evaluation (and would double the
/// reference's time).
fn base() -> RenderSettings {
    RenderSettings { shadows: Shadows::None, ..RenderSettings::new(SIZE.0, SIZE.1) }
}

/// Primary-ray map() evaluations per pixel and the error, for one scene.
fn measure(renderer: &Renderer, case: &Case, point: &SweepPoint) -> (f64, ErrorReport) {
    let mut settings = base();
    point.apply(&mut settings);
    let frame = renderer.render(&case.scene, &settings).expect("render");
    let evals = frame.map_evals().primary as f64 / f64::from(SIZE.0 * SIZE.1);
    (evals, compare(&frame, &case.reference))
}

#[test]
fn on_every_scene_the_default_meets_its_error_bounds_and_enhanced_takes_a_quarter_fewer_evaluations_than_plain(
) {
    let cases: Vec<Case> = bundled_scenes()
        .into_iter()
        .map(|info| {
            let scene = CompiledScene::bundled(info.name).expect("bundled");
            let reference = Reference::cached(&scene.scene, &base(), &cache_dir()).expect("reference");
            Case { name: info.name, scene, reference }
        })
        .collect();
    let default = SweepPoint::default_of(RenderSettings::new(1, 1).strategy);
    let enhanced = SweepPoint::default_of(Strategy::Enhanced);
    let grid = plain_grid();
    let Some(outcomes) = par_map(&cases, |renderer, case| {
        let (evals, e) = measure(renderer, case, &default);
        let mut report = format!(
            "{}: {evals:.3} evals/px, p99 depth {:.4} footprints, mismatches {} ({:.4}%), grazing {}, \
             centre-ray mismatches {} ({:.4}%), normal p99 {:.2}°, PSNR {:.2} dB",
            case.name,
            e.depth_p99,
            e.mismatches,
            100.0 * e.mismatch_fraction,
            e.grazing,
            e.centre_mismatches,
            100.0 * e.centre_mismatch_fraction,
            e.normal_p99,
            e.psnr
        );
        assert!(e.depth_p99 <= 0.1, "{}: p99 depth error {} footprints", case.name, e.depth_p99);
        assert!(e.mismatch_fraction <= 0.0002, "{}: {} hit mismatches", case.name, e.mismatches);
        assert!(centre_within_goal(&e), "{}: {} centre-ray mismatches", case.name, e.centre_mismatches);
        let (enhanced_evals, ee) = measure(renderer, case, &enhanced);
        // The accuracy a plain point must reach: the less accurate of the two.
        let (bound_p99, bound_mismatch) =
            (e.depth_p99.max(ee.depth_p99), e.mismatch_fraction.max(ee.mismatch_fraction));
        // The plain points of the sweep on this scene; the one to beat is the
        // cheapest whose p99 depth error and mismatch fraction are no worse than
        // that. Where none is that accurate, the default is more accurate than
        // every plain point, and is measured against the most accurate of those
        // with no more mismatches. A plain ray's steps do not depend on eps, and
        // it stops at the first step with |d| < eps or at the cap: a tighter eps
        // or a higher cap costs at least as much (asserted on every pair
        // measured). So for each cap thresholds run from loose to tight and stop
        // at the first that qualifies, or at one that costs (or whose
        // lower-capped twin costs) as much as the cheapest qualifying so far.
        let mut plain: Vec<(SweepPoint, f64, ErrorReport)> = Vec::new();
        let mut as_accurate: Option<usize> = None;
        for cap in caps(&grid) {
            let mut chain: Vec<&SweepPoint> = grid.iter().filter(|p| p.max_steps == cap).collect();
            chain.sort_by(|a, b| b.eps.total_cmp(&a.eps));
            for point in chain {
                let cheaper: Vec<f64> = plain
                    .iter()
                    .filter(|(q, _, _)| {
                        (q.eps == point.eps && q.max_steps < cap) || (q.max_steps == cap && q.eps > point.eps)
                    })
                    .map(|(_, n, _)| *n)
                    .collect();
                let best = as_accurate.map(|i| plain[i].1);
                if best.is_some_and(|b| cheaper.iter().any(|n| *n >= b)) {
                    break;
                }
                let (n, pe) = measure(renderer, case, point);
                assert!(
                    cheaper.iter().all(|c| n >= *c),
                    "{}: {} costs {n} evaluations per pixel, less than a looser or lower-capped point ({cheaper:?})",
                    case.name,
                    point.label()
                );
                let qualifies = pe.depth_p99 <= bound_p99 && pe.mismatch_fraction <= bound_mismatch;
                plain.push((*point, n, pe));
                if qualifies {
                    if best.map_or(true, |b| n < b) {
                        as_accurate = Some(plain.len() - 1);
                    }
                    break;
                }
                if best.is_some_and(|b| n >= b) {
                    break;
                }
            }
        }
        let (against, how) = match as_accurate {
            Some(i) => (&plain[i], "the cheapest plain point as accurate"),
            None => (
                plain
                    .iter()
                    .filter(|(_, _, pe)| pe.mismatch_fraction <= bound_mismatch)
                    .min_by(|a, b| a.2.depth_p99.total_cmp(&b.2.depth_p99))
                    .expect("some plain point has no more mismatches"),
                "no plain point is as accurate; the most accurate",
            ),
        };
        let (point, plain_evals, pe) = against;
        report += &format!(
            "\n   {how} ({} plain points rendered): {} at {plain_evals:.3} evals/px, p99 {:.4}: the default takes {:.1}% fewer, enhanced ({enhanced_evals:.3}, p99 {:.4}) {:.1}% fewer",
            plain.len(),
            point.label(),
            pe.depth_p99,
            100.0 * (1.0 - evals / plain_evals),
            ee.depth_p99,
            100.0 * (1.0 - enhanced_evals / plain_evals)
        );
        // The default is as accurate with fewer evaluations (its refined hits);
        // enhanced, the fewest-evaluations strategy, with a quarter fewer.
        let failure = (evals >= *plain_evals || enhanced_evals > 0.75 * *plain_evals).then(|| {
            format!(
                "{}: default {evals:.3}, enhanced {enhanced_evals:.3} evals/px against {plain_evals:.3} ({})",
                case.name,
                point.label()
            )
        });
        (report, failure)
    }) else {
        return;
    };
    let mut failures = Vec::new();
    for (report, failure) in outcomes {
        println!("{report}");
        failures.extend(failure);
    }
    assert!(
        failures.is_empty(),
        "not fewer (default) or 25% fewer (enhanced) evaluations than plain: {failures:?}"
    );
}

/// The goal for hit/miss against the pixel-centre ray's own answer, grazing
/// pixels included: at most 2e-4 of the pixels, none undecided.
fn centre_within_goal(e: &ErrorReport) -> bool {
    e.centre_mismatch_fraction <= 2e-4 && e.centre_undecided == 0
}

#[test]
fn silhouettes_match_the_pixel_centre_ray_at_a_wide_angle() {
    // Every bundled scene at its camera's position with a 90° field of view,
    // where a pixel's footprint is widest: the frame's hit or miss against the
    // pixel-centre ray's own (the reference's interval search with no grazing
    // band). The finer threshold of rays with no plane behind them
    // (`RenderSettings::fine_silhouettes`, on by default) is what holds
    // `repeat` to it: its rows of cubes run out to max_dist at the horizon,
    // where a ray that grazes one meets nothing behind; with the coarse
    // threshold those silhouettes grow by up to a quarter footprint, and the
    // case below shows that the assertion sees it.
    let wide = |name: &str| {
        let scene = CompiledScene::bundled(name).expect("bundled");
        let camera = marcher::render::Camera { lens: marcher::render::Lens::FovY(90.0), ..scene.camera() };
        let settings = RenderSettings { camera: Some(camera), ..base() };
        (scene, settings)
    };
    let cases: Vec<(&str, CompiledScene, RenderSettings)> = bundled_scenes()
        .into_iter()
        .map(|info| {
            let (scene, settings) = wide(info.name);
            (info.name, scene, settings)
        })
        .chain(std::iter::once({
            let (scene, settings) = wide("repeat");
            ("repeat, coarse silhouettes", scene, RenderSettings { fine_silhouettes: false, ..settings })
        }))
        .collect();
    let Some(reports) = par_map(&cases, |renderer, (name, scene, settings)| {
        let reference = Reference::cached(&scene.scene, settings, &cache_dir()).expect("reference");
        let frame = renderer.render(scene, settings).expect("render");
        (*name, compare(&frame, &reference))
    }) else {
        return;
    };
    for (name, e) in &reports {
        println!(
            "{name} at 90°: centre-ray mismatches {} ({:.4}%) of {} grazing, undecided {}",
            e.centre_mismatches,
            100.0 * e.centre_mismatch_fraction,
            e.grazing,
            e.centre_undecided
        );
        if name.ends_with("coarse silhouettes") {
            assert!(!centre_within_goal(e), "{name} at 90°: within the goal with the coarse threshold");
        } else {
            assert!(
                centre_within_goal(e),
                "{name} at 90°: {} centre-ray mismatches, {} undecided",
                e.centre_mismatches,
                e.centre_undecided
            );
        }
    }
}

/// The step caps of `grid`, ascending.
fn caps(grid: &[SweepPoint]) -> Vec<u32> {
    let mut caps: Vec<u32> = grid.iter().map(|p| p.max_steps).collect();
    caps.sort_unstable();
    caps.dedup();
    caps
}
