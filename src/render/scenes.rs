//! The bundled scenes: hand-written GLSL under glsl/scenes/ plus the host-side
//! settings (camera, light, sky) that go with each.
#![forbid(unsafe_code)]

use glam::DVec3;

use super::camera::{Camera, Lens};
use crate::error::{Error, Result};

/// A point light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    /// Position.
    pub position: DVec3,
    /// Linear RGB colour.
    pub color: [f32; 3],
    /// Intensity multiplier.
    pub intensity: f32,
    /// The lecture's soft-shadow sharpness k in `kd = min(kd, k·d/t)`.
    pub shadow_k: f32,
}

/// A scene compiled into the binary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BundledScene {
    /// Name on the command line.
    pub name: &'static str,
    /// One line for `--list-scenes`.
    pub description: &'static str,
    /// Default camera.
    pub camera: Camera,
    /// The light.
    pub light: PointLight,
    /// Linear colour of a ray that hits nothing.
    pub sky: [f32; 3],
    /// Linear ambient light.
    pub ambient: [f32; 3],
}

/// The default scene.
pub const DEFAULT_SCENE: &str = "lecture";

const LIGHT: PointLight = PointLight {
    position: DVec3::new(4.0, 8.0, 6.0),
    color: [1.0, 0.96, 0.9],
    intensity: 1.0,
    shadow_k: 16.0,
};
const SKY: [f32; 3] = [0.35, 0.5, 0.75];
const AMBIENT: [f32; 3] = [0.08, 0.09, 0.11];

static SCENES: &[BundledScene] = &[
    BundledScene {
        name: "lecture",
        description: "the lecture's sphere, cube, cylinder and torus on a ground plane, soft shadows (hand-written GLSL)",
        camera: Camera {
            origin: DVec3::new(0.0, 3.2, 9.0),
            look_at: DVec3::new(0.0, 0.7, 0.0),
            up: DVec3::Y,
            lens: Lens::FovY(45.0),
        },
        light: LIGHT,
        sky: SKY,
        ambient: AMBIENT,
    },
    BundledScene {
        name: "sphere",
        description: "a unit sphere resting on a ground plane at (0, 1, 0): the test scene with analytic answers",
        camera: Camera {
            origin: DVec3::new(0.0, 1.5, 6.0),
            look_at: DVec3::new(0.0, 1.0, 0.0),
            up: DVec3::Y,
            lens: Lens::FovY(45.0),
        },
        light: LIGHT,
        sky: SKY,
        ambient: AMBIENT,
    },
];

/// Every bundled scene.
#[must_use]
pub fn bundled_scenes() -> &'static [BundledScene] {
    SCENES
}

/// The bundled scene called `name`.
///
/// # Errors
/// [`Error::UnknownScene`] listing the bundled names.
pub fn bundled_scene(name: &str) -> Result<&'static BundledScene> {
    SCENES.iter().find(|s| s.name == name).ok_or_else(|| Error::UnknownScene {
        name: name.to_owned(),
        available: SCENES.iter().map(|s| s.name.to_owned()).collect(),
    })
}
