//! The lecture's camera on the CPU and on the GPU: the same ray directions.

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use glam::DVec3;
use marcher::render::{Camera, CompiledScene, Lens, RenderSettings};
use marcher::testing::validated;

#[test]
fn gpu_ray_directions_match_the_host_at_centre_and_corners() {
    let Some(ctx) = validated() else { return };
    let scene = CompiledScene::bundled("lecture").expect("bundled");
    let cameras = [
        scene.camera(),
        Camera {
            origin: DVec3::new(-2.0, 5.0, 3.0),
            look_at: DVec3::new(1.0, 0.0, -1.0),
            up: DVec3::new(0.3, 1.0, 0.1),
            lens: Lens::PlaneDist(1.5),
        },
    ];
    for camera in cameras {
        for (w, h) in [(160, 90), (161, 91), (90, 160)] {
            let pixels = [[w / 2, h / 2], [0, 0], [w - 1, 0], [0, h - 1], [w - 1, h - 1]];
            let settings = RenderSettings { camera: Some(camera), ..RenderSettings::new(w, h) };
            let gpu = ctx.renderer().probe_ray_dirs(&scene, &settings, &pixels).expect("probe");
            let basis = camera.basis().expect("camera");
            for (p, g) in pixels.iter().zip(&gpu) {
                let host = basis.ray_dir(w, h, p[0], p[1]);
                let err = (DVec3::new(f64::from(g[0]), f64::from(g[1]), f64::from(g[2])) - host)
                    .abs()
                    .max_element();
                assert!(err <= 1e-6, "{w}x{h} pixel {p:?}: gpu {g:?} host {host:?} (error {err:e})");
            }
            // Row 0 is the top of the picture: its rays point more along up.
            let top = basis.ray_dir(w, h, w / 2, 0).dot(basis.up);
            let bottom = basis.ray_dir(w, h, w / 2, h - 1).dot(basis.up);
            assert!(top > 0.0 && bottom < 0.0);
            // Column 0 is the left: its rays point against side.
            assert!(basis.ray_dir(w, h, 0, h / 2).dot(basis.side) < 0.0);
        }
    }
}
