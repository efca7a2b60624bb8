//! The one headless-context helper that tests and benches share.
//!
//! Skip policy: where no Vulkan driver or device exists at all and `CI` is not
//! set, a Vulkan test prints why and skips; under `CI=true` that is a failure. A
//! missing validation layer never skips: validation is the tests' oracle.

use std::sync::Arc;

use crate::error::Error;
use crate::render::{Renderer, RendererDesc};
use crate::vk::{InstanceDesc, MessageRecorder, ValidationMessage, VkError};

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
    let no_vulkan = matches!(err, Error::Vk(VkError::NoVulkan(_) | VkError::NoDevice(_)));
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
    validated_with(crate::vk::Validation::On)
}

/// As [`validated`], with the layer set up as `validation` says (for the
/// best-practices checks).
///
/// # Panics
/// Where the skip policy does not allow skipping.
#[must_use]
pub fn validated_with(validation: crate::vk::Validation) -> Option<Validated> {
    let instance = InstanceDesc { validation, ..InstanceDesc::validated() };
    match Renderer::new(&RendererDesc { instance, device_name: None, ..RendererDesc::default() }) {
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

/// Runs `work` on every item on as many threads as the machine has cores, each
/// thread with a validated renderer of its own; the results in item order, or
/// `None` where the skip policy allows. The driver compiles a pipeline on one
/// thread, so a test's loop over pipelines otherwise leaves the other cores idle.
///
/// # Panics
/// Where `work` panics (the other threads stop at their next item), and where
/// the skip policy does not allow skipping.
pub fn par_map<T: Sync, R: Send>(items: &[T], work: impl Fn(&Renderer, &T) -> R + Sync) -> Option<Vec<R>> {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    /// Tells the other threads to stop when its thread unwinds.
    struct StopOnPanic<'a>(&'a AtomicBool);
    impl Drop for StopOnPanic<'_> {
        fn drop(&mut self) {
            if std::thread::panicking() {
                self.0.store(true, Ordering::Relaxed);
            }
        }
    }
    let threads =
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get).min(items.len());
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let results = std::sync::Mutex::new(Vec::with_capacity(items.len()));
    let skipped = AtomicBool::new(false);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                let _guard = StopOnPanic(&stop);
                let Some(ctx) = validated() else {
                    skipped.store(true, Ordering::Relaxed);
                    return;
                };
                while !stop.load(Ordering::Relaxed) {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(i) else { break };
                    let r = work(ctx.renderer(), item);
                    results.lock().unwrap_or_else(std::sync::PoisonError::into_inner).push((i, r));
                }
            });
        }
    });
    if skipped.into_inner() {
        return None;
    }
    let mut results = results.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
    results.sort_by_key(|(i, _)| *i);
    Some(results.into_iter().map(|(_, r)| r).collect())
}

/// A renderer without validation (benchmarks), or `None` where the skip policy allows.
///
/// # Panics
/// Where the skip policy does not allow skipping.
#[must_use]
pub fn unvalidated() -> Option<Renderer> {
    let desc = InstanceDesc { validation: crate::vk::Validation::Off, echo_messages: true, surface: false };
    match Renderer::new(&RendererDesc { instance: desc, device_name: None, ..RendererDesc::default() }) {
        Ok(r) => Some(r),
        Err(e) => {
            skip_or_panic(&e);
            None
        }
    }
}

/// Renders even where the driver's loop limit cut pixels short
/// ([`Renderer::render_marked`]): the frame, each such pixel marked, and how
/// many pixels were cut. For measuring what an unskipped frame costs, which on
/// lavapipe is cut short.
///
/// # Errors
/// As [`Renderer::render_marked`].
pub fn render_even_if_cut(
    renderer: &Renderer,
    scene: &crate::render::CompiledScene,
    settings: &crate::render::RenderSettings,
) -> crate::Result<(crate::render::Frame, usize)> {
    let frame = renderer.render_marked(scene, settings)?;
    let cut = frame.cut_short();
    Ok((frame, cut))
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
/// user's cache and a fresh run starts empty. It is shared by the process's
/// tests (a reference one test computes serves the next) and removed when the
/// process exits.
#[must_use]
pub fn cache_dir() -> std::path::PathBuf {
    static REMOVE_AT_EXIT: std::sync::Once = std::sync::Once::new();
    REMOVE_AT_EXIT.call_once(|| {
        extern "C" {
            fn atexit(callback: extern "C" fn()) -> std::ffi::c_int;
        }
        // SAFETY: libc's atexit takes a plain function that lives as long as the
        // program; registering it has no other precondition.
        let _ = unsafe { atexit(remove_cache_dir) };
    });
    process_cache_dir()
}

fn process_cache_dir() -> std::path::PathBuf {
    std::env::temp_dir().join(format!("marcher-test-cache-{}", std::process::id()))
}

// Runs from exit() (libtest's last step): statics are never dropped, so a guard cannot do it.
extern "C" fn remove_cache_dir() {
    let _ = std::fs::remove_dir_all(process_cache_dir());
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

/// Hit points of the floor (material 0, normal up, on the height of the
/// scene's up-facing plane under its root unions, 0 without one) in a frame,
/// snapped onto that plane, but those within 0.05 of another shape (a pixel
/// at the foot of a wall can land up to a hit threshold inside it, and its
/// shadow is a contact shadow, not a penumbra).
#[must_use]
pub fn floor_points(
    scene: &crate::render::CompiledScene,
    settings: &crate::render::RenderSettings,
    frame: &crate::render::Frame,
) -> Vec<glam::DVec3> {
    let Ok(basis) = settings.camera.unwrap_or_else(|| scene.camera()).basis() else {
        return Vec::new();
    };
    let Ok(lowered) = crate::scene::lower(&scene.scene, 0.0, "floor") else {
        return Vec::new();
    };
    let floor = floor_height(&lowered.root).unwrap_or(0.0);
    let mut out = Vec::new();
    for y in 0..frame.height {
        for x in 0..frame.width {
            let d = f64::from(frame.depth(x, y));
            let n = frame.normal(x, y);
            let material = frame.pixels[(y * frame.width + x) as usize].material;
            if d.is_finite() && material == 0 && n[1] > 0.999 {
                let p = basis.origin + basis.ray_dir(frame.width, frame.height, x, y) * d;
                let on = glam::DVec3::new(p.x, floor, p.z);
                if (p.y - floor).abs() < 0.01
                    && crate::scene::eval::distance(&lowered.root, on + glam::DVec3::Y * 0.05) >= 0.0499
                {
                    out.push(on);
                }
            }
        }
    }
    out
}

/// The height of an up-facing plane among the root's unions.
fn floor_height(node: &crate::scene::LNode) -> Option<f64> {
    use crate::scene::lower::Op;
    use crate::scene::ShapeKind;
    match &node.op {
        Op::Shape(ShapeKind::Plane, s) if s[0].value == 0.0 && s[1].value == 1.0 && s[2].value == 0.0 => {
            Some(-s[3].value)
        }
        op if op.is_union() => node.children.iter().find_map(floor_height),
        _ => None,
    }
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
    let at = |j: u32| start + (dist - start) * f64::from(j) / f64::from(steps);
    let mut parts = Vec::new();
    crate::reference::union_parts(root, &mut parts);
    // Pieces of the ray evaluate only the union's parts whose interval there
    // reaches below every part's upper end: the others are never the nearest.
    const PIECE: u32 = 64;
    let mut kd: f64 = 1.0;
    let mut near = Vec::with_capacity(parts.len());
    for first in (0..=steps).step_by(PIECE as usize) {
        let last = (first + PIECE - 1).min(steps);
        crate::reference::nearest_candidates(&parts, p + dir * at(first), p + dir * at(last), &mut near);
        for j in first..=last {
            let t = at(j);
            let q = p + dir * t;
            let d = crate::reference::union_at(near.iter().copied(), q).0.abs();
            if d < threshold(t) {
                return 0.0;
            }
            kd = kd.min(k * d / t);
        }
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
    /// Fresh processes to split the rounds over, for a bench that can.
    pub processes: usize,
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
            processes: var("MARCHER_BENCH_PROCESSES").and_then(|v| v.parse().ok()).unwrap_or(1).max(1),
        }
    }

    /// Whether scene `name` is to be run.
    #[must_use]
    pub fn includes(&self, name: &str) -> bool {
        self.scenes.as_ref().map_or(true, |s| s.iter().any(|n| n == name))
    }
}

/// Set in the processes a bench starts of itself ([`bench_processes`]).
pub const BENCH_CHILD: &str = "MARCHER_BENCH_CHILD";

/// Whether this process is one that [`bench_processes`] started.
#[must_use]
pub fn is_bench_child() -> bool {
    std::env::var_os(BENCH_CHILD).is_some()
}

/// Runs `opts.processes` fresh processes of the running bench, one after
/// another, each with its share of the rounds and [`BENCH_CHILD`] set, and
/// returns the device they name (on a line `device<TAB>NAME`) and each one's
/// standard output. On lavapipe one pipeline can run a third slower than its
/// twin for a whole process, which the rounds of one process cannot tell from
/// a real difference; a bench pools its processes' rounds.
///
/// # Panics
/// Where a process cannot be started or fails.
#[must_use]
#[allow(clippy::expect_used)]
pub fn bench_processes(opts: &BenchOptions) -> (String, Vec<String>) {
    let exe = std::env::current_exe().expect("the bench's own path");
    let rounds = opts.rounds.div_ceil(opts.processes);
    let outputs: Vec<String> = (0..opts.processes)
        .map(|_| {
            let out = std::process::Command::new(&exe)
                .env(BENCH_CHILD, "1")
                .env("MARCHER_BENCH_ROUNDS", rounds.to_string())
                .output()
                .expect("a process of the bench");
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            String::from_utf8_lossy(&out.stdout).into_owned()
        })
        .collect();
    let device = outputs.iter().flat_map(|o| o.lines()).find_map(|l| l.strip_prefix("device\t"));
    (device.unwrap_or_default().to_owned(), outputs)
}

/// Per-round ratios pooled over a bench's processes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PooledRatios {
    /// The median of every process's ratios together.
    pub median: f64,
    /// Their lower and upper quartiles.
    pub quartiles: (f64, f64),
    /// The lowest and highest of the processes' own medians.
    pub per_process: (f64, f64),
}

impl PooledRatios {
    /// Pools `per_process`, each process's per-round ratios.
    #[must_use]
    pub fn of(per_process: &[Vec<f64>]) -> Self {
        use crate::reference::metrics::quartiles;
        let all: Vec<f64> = per_process.iter().flatten().copied().collect();
        let (q1, median, q3) = quartiles(&all);
        let medians = per_process.iter().map(|r| quartiles(r).1);
        let lo = medians.clone().fold(f64::INFINITY, f64::min);
        let hi = medians.fold(0.0, f64::max);
        Self { median, quartiles: (q1, q3), per_process: (lo, hi) }
    }
}

/// Two table cells: `median (q1–q3) | lowest–highest process median`.
impl std::fmt::Display for PooledRatios {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let ((q1, q3), (lo, hi)) = (self.quartiles, self.per_process);
        write!(f, "{:.3} ({q1:.3}–{q3:.3}) | {lo:.3}–{hi:.3}", self.median)
    }
}

/// What the fuzz targets (`fuzz/`) run on each input, here so that the inputs
/// they found are also regression tests of the ordinary suite. Each panics on
/// a property's failure and returns quietly on input it rightly refuses.
pub mod fuzz {
    use crate::scene::{self, lower};

    /// Scene text: parse; a refusal is one line that names `fuzz.scene` and a
    /// place. What parses is written back and parses to the same scene, and
    /// checks, lowers at two times and generates GLSL without a panic.
    ///
    /// # Panics
    /// Where a property above fails.
    pub fn scene_text(data: &[u8]) {
        let Ok(text) = std::str::from_utf8(data) else { return };
        let file = "fuzz.scene";
        let parsed = match scene::parse(text, file) {
            Ok(s) => s,
            Err(e) => return one_line(&e.to_string(), file),
        };
        let written = scene::to_text(&parsed);
        match scene::parse(&written, file) {
            Ok(again) => assert!(again == parsed, "written back, the scene changes:\n{written}"),
            Err(e) => panic!("the written scene does not parse: {e}\n{written}"),
        }
        if let Err(e) = lower::check_depth(&parsed, file) {
            return one_line(&e.to_string(), file);
        }
        for time in [0.0, 1.5] {
            if let Err(e) = lower(&parsed, time, file) {
                return one_line(&e.to_string(), file);
            }
        }
        match scene::glsl_for(&parsed, file, "fuzz", &crate::render::scenes::library()) {
            Ok(generated) => assert!(generated.glsl.contains("float map("), "no map() in the GLSL"),
            Err(e) => one_line(&e.to_string(), file),
        }
    }

    /// Height-map image bytes: decoded or refused in one line, a decoded map
    /// within its size limits and its samples in [0, 1].
    ///
    /// # Panics
    /// Where a property above fails.
    pub fn height_map(data: &[u8]) {
        match crate::render::heights::decode_height_map(data) {
            Ok(m) => {
                let sides = 2..=scene::HeightMap::MAX_SIDE;
                assert!(sides.contains(&m.width) && sides.contains(&m.depth), "{} × {}", m.width, m.depth);
                assert_eq!(m.heights.len(), m.width as usize * m.depth as usize);
                assert!(m.heights.iter().all(|h| (0.0..=1.0).contains(h)));
            }
            Err(e) => assert!(!e.is_empty() && !e.contains('\n'), "{e:?}"),
        }
    }

    fn one_line(message: &str, file: &str) {
        assert!(
            message.starts_with(file) && !message.contains('\n'),
            "not one line naming the file: {message:?}"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::PooledRatios;

    #[test]
    fn pooled_ratios_pool_the_rounds_and_range_the_process_medians() {
        // Two processes of four rounds; the second ran slow throughout.
        let p = PooledRatios::of(&[vec![1.0, 1.1, 0.9, 1.0], vec![1.3, 1.4, 1.35, 1.3]]);
        assert_eq!(p.per_process, (1.0, 1.35));
        assert_eq!((p.quartiles.0, p.median, p.quartiles.1), (1.0, 1.3, 1.35));
        assert_eq!(p.to_string(), "1.300 (1.000–1.350) | 1.000–1.350");
    }
}
