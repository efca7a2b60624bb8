//! The one headless-context helper that tests and benches share.
//!
//! Skip policy: where no Vulkan driver or device exists at all and `CI` is not
//! set, a Vulkan test prints why and skips; under `CI=true` that is a failure. A
//! missing validation layer never skips: validation is the tests' oracle.

use std::sync::Arc;

use crate::error::Error;
use crate::render::{Renderer, RendererDesc};
use crate::vk::{InstanceDesc, MessageRecorder, ValidationMessage};

/// A renderer whose instance runs `VK_LAYER_KHRONOS_validation` with
/// synchronization validation. When dropped (outside a panic) it destroys the
/// device and instance and then panics if any WARNING or ERROR was recorded,
/// objects still alive at destruction included.
#[derive(Debug)]
pub struct Validated {
    renderer: Option<Renderer>,
    recorder: Arc<MessageRecorder>,
}

impl Validated {
    /// The renderer.
    ///
    /// # Panics
    /// Never in practice: the renderer is only taken by `Drop`.
    #[must_use]
    pub fn renderer(&self) -> &Renderer {
        self.renderer.as_ref().unwrap_or_else(|| unreachable!("renderer taken before drop"))
    }

    /// Takes the messages recorded so far (for tests that provoke one on purpose).
    #[must_use]
    pub fn take_messages(&self) -> Vec<ValidationMessage> {
        self.recorder.drain()
    }

    /// Destroys the device and instance and returns every message recorded,
    /// including those about objects left alive.
    #[must_use]
    pub fn finish(mut self) -> Vec<ValidationMessage> {
        drop(self.renderer.take());
        self.recorder.drain()
    }
}

impl Drop for Validated {
    fn drop(&mut self) {
        drop(self.renderer.take());
        if std::thread::panicking() {
            return;
        }
        let messages = self.recorder.drain();
        assert!(
            messages.is_empty(),
            "{} validation message(s):\n{}",
            messages.len(),
            messages.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n")
        );
    }
}

fn under_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && v != "false")
}

/// Applies the skip policy to a failed context creation.
///
/// # Panics
/// On any error other than "no Vulkan", and on that one too under `CI`.
fn skip_or_panic(err: &Error) {
    let no_vulkan = matches!(err, Error::NoVulkan(_) | Error::NoDevice(_));
    assert!(no_vulkan && !under_ci(), "cannot create a Vulkan context: {err}");
    eprintln!("SKIPPED: no Vulkan device on this machine ({err}); set CI=true to make this a failure");
}

/// A validated renderer on the default device, or `None` (after printing why)
/// where the skip policy allows.
///
/// # Panics
/// Where the skip policy does not allow skipping.
#[must_use]
pub fn validated() -> Option<Validated> {
    match Renderer::new(&RendererDesc { instance: InstanceDesc::validated(), device_name: None }) {
        Ok(renderer) => {
            let recorder = Arc::clone(renderer.device().instance().recorder());
            Some(Validated { renderer: Some(renderer), recorder })
        }
        Err(e) => {
            skip_or_panic(&e);
            None
        }
    }
}

/// A renderer without validation (benchmarks), or `None` where the skip policy allows.
///
/// # Panics
/// Where the skip policy does not allow skipping.
#[must_use]
pub fn unvalidated() -> Option<Renderer> {
    let desc = InstanceDesc { validation: crate::vk::Validation::Off, echo_messages: true };
    match Renderer::new(&RendererDesc { instance: desc, device_name: None }) {
        Ok(r) => Some(r),
        Err(e) => {
            skip_or_panic(&e);
            None
        }
    }
}

/// Renders even where the driver's loop limit cut pixels short: the frame (from
/// [`Error::CutShort`] where it is wrong at some pixels, each marked
/// [`crate::render::Pixel::cut_short`]) and how many pixels were cut. For
/// measuring what an unskipped frame costs, which on lavapipe is cut short.
///
/// # Errors
/// Every error of [`Renderer::render`] but [`Error::CutShort`].
pub fn render_even_if_cut(
    renderer: &Renderer,
    scene: &crate::render::CompiledScene,
    settings: &crate::render::RenderSettings,
) -> crate::Result<(crate::render::Frame, usize)> {
    match renderer.render(scene, settings) {
        Ok(frame) => Ok((frame, 0)),
        Err(Error::CutShort { pixels, frame, .. }) => Ok((*frame, pixels)),
        Err(e) => Err(e),
    }
}

/// The bundled scenes the project promises: one per lecture slide and the
/// benchmark (tests check that each is bundled, listed and renders).
pub const PROMISED_SCENES: [&str; 10] =
    ["lecture", "spheres", "primitives", "csg", "blend", "transform", "twist", "repeat", "shadows", "many"];

/// A fresh folder under the system's temporary directory, removed when it is
/// dropped: at the end of the test that made it, passing or not.
#[derive(Debug)]
pub struct TempDir(std::path::PathBuf);

impl TempDir {
    /// Makes `marcher-{what}-{pid}-{n}`, n counting this process's folders.
    ///
    /// # Panics
    /// Where the folder cannot be made.
    #[must_use]
    #[allow(clippy::expect_used)]
    pub fn new(what: &str) -> Self {
        static MADE: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let n = MADE.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("marcher-{what}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("a temporary folder");
        Self(dir)
    }
}

impl std::ops::Deref for TempDir {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::path::Path> for TempDir {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A shader-cache folder of this test process's own, so tests never touch the
/// user's cache and a fresh run starts empty.
#[must_use]
pub fn cache_dir() -> std::path::PathBuf {
    std::env::temp_dir().join(format!("marcher-test-cache-{}", std::process::id()))
}

/// The analytic test scene: a unit sphere resting on the ground plane at (0, 1, 0),
/// compiled at run time.
///
/// # Errors
/// As [`crate::render::CompiledScene::from_scene`].
pub fn sphere_on_ground() -> crate::Result<crate::render::CompiledScene> {
    use crate::scene::builder::{ground, sphere};
    let root = ground().material("floor").union(sphere(1.0).translate(glam::Vec3::Y).material("ball"));
    let scene = crate::scene::Scene::new(root)
        .with_material("floor", [0.6, 0.6, 0.6], 0.0)
        .with_material("ball", [0.8, 0.2, 0.15], 0.3)
        .with_camera([0.0, 1.5, 6.0], [0.0, 1.0, 0.0], 45.0);
    crate::render::CompiledScene::from_scene(
        scene,
        "sphere-on-ground",
        "<sphere_on_ground>",
        Some(&cache_dir()),
    )
}

/// Hit points of the floor (material 0, normal up, y ≈ 0) in a frame, on y = 0.
#[must_use]
pub fn floor_points(
    scene: &crate::render::CompiledScene,
    settings: &crate::render::RenderSettings,
    frame: &crate::render::Frame,
) -> Vec<glam::DVec3> {
    let Ok(basis) = settings.camera.unwrap_or_else(|| scene.camera()).basis() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for y in 0..frame.height {
        for x in 0..frame.width {
            let d = f64::from(frame.depth(x, y));
            let n = frame.normal(x, y);
            let material = frame.pixels[(y * frame.width + x) as usize].material;
            if d.is_finite() && material == 0 && n[1] > 0.999 {
                let p = basis.origin + basis.ray_dir(frame.width, frame.height, x, y) * d;
                if p.y.abs() < 0.01 {
                    out.push(glam::DVec3::new(p.x, 0.0, p.z));
                }
            }
        }
    }
    out
}

/// The lecture's soft shadow by `steps` equal tiny steps, in f64: min(k·d/t)
/// along the segment from `start` to the light, 0 where the ray meets the
/// surface (|d| below `threshold(t)`, the shader's hit threshold t along the
/// shadow ray). The field is 1-Lipschitz, so its error is at most k·h/(2t) for
/// a step h.
#[must_use]
pub fn soft_shadow_reference(
    root: &crate::scene::LNode,
    p: glam::DVec3,
    light: glam::DVec3,
    k: f64,
    start: f64,
    steps: u32,
    threshold: impl Fn(f64) -> f64,
) -> f64 {
    let to = light - p;
    let dist = to.length();
    let dir = to / dist;
    let mut kd: f64 = 1.0;
    for j in 0..=steps {
        let t = start + (dist - start) * f64::from(j) / f64::from(steps);
        let d = crate::scene::eval::distance(root, p + dir * t).abs();
        if d < threshold(t) {
            return 0.0;
        }
        kd = kd.min(k * d / t);
    }
    kd
}

/// A height map of 17 × 13 samples: two hills on a slope (tests of the
/// height field share it).
///
/// # Panics
/// Never: its size is valid.
#[must_use]
#[allow(clippy::missing_panics_doc, clippy::expect_used)]
pub fn hills() -> crate::scene::HeightMap {
    crate::scene::HeightMap::from_fn(17, 13, |u, v| {
        let bump = |cu: f64, cv: f64, r: f64| (-((u - cu).powi(2) + (v - cv).powi(2)) / r).exp();
        0.15 + 0.2 * u + 0.5 * bump(0.3, 0.4, 0.03) + 0.3 * bump(0.7, 0.7, 0.05)
    })
    .expect("a valid map")
}

/// What a bench's environment asks for: `MARCHER_BENCH_ROUNDS` (rounds),
/// `MARCHER_BENCH_SIZE=WxH` and `MARCHER_BENCH_SCENES=a,b` (only those scenes).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BenchOptions {
    /// Interleaved rounds.
    pub rounds: usize,
    /// Frame width.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// The scenes to run; `None`: every bundled scene.
    pub scenes: Option<Vec<String>>,
}

impl BenchOptions {
    /// Reads the environment; `rounds` where it names none, 1280×720.
    #[must_use]
    pub fn from_env(rounds: usize) -> Self {
        let var = |name| std::env::var(name).ok();
        let size = var("MARCHER_BENCH_SIZE")
            .and_then(|v| v.split_once('x').and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?))));
        let (width, height) = size.unwrap_or((1280, 720));
        Self {
            rounds: var("MARCHER_BENCH_ROUNDS").and_then(|v| v.parse().ok()).unwrap_or(rounds).max(1),
            width,
            height,
            scenes: var("MARCHER_BENCH_SCENES").map(|v| v.split(',').map(str::to_owned).collect()),
        }
    }

    /// Whether scene `name` is to be run.
    #[must_use]
    pub fn includes(&self, name: &str) -> bool {
        self.scenes.as_ref().map_or(true, |s| s.iter().any(|n| n == name))
    }
}
