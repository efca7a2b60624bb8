//! `marcher gpu-check` (what `scripts/gpu-check.sh` runs): a device's images
//! of every bundled scene, both pipelines, against lavapipe references made
//! beforehand ([`prepare`]), under the validation layer where it is installed;
//! then warm timings in interleaved rounds. One JSON summary ([`Summary`],
//! schema in docs/testing.md) and a few small files.
#![forbid(unsafe_code)]

pub mod snapshot;

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::output;
use crate::reference::metrics::quartiles;
use crate::render::{
    bundled_scenes, CompiledScene, PipelineKind, RenderSettings, Renderer, RendererDesc, DEFAULT_SCENE,
};
use crate::vk::{list_devices, DeviceInfo, Instance, InstanceDesc, ValidationMessage, VkError};
use snapshot::{diff, diff_picture, ImageDiff, Snapshot, Verdict};

/// The summary's schema version: a change of its fields' meaning bumps it.
pub const SCHEMA: u32 = 1;

/// What a check renders and how often.
#[derive(Clone, Debug)]
pub struct CheckOptions {
    /// Size of the compared images.
    pub size: (u32, u32),
    /// The two sizes the default scene's frame rate is measured at.
    pub fps_sizes: [(u32, u32); 2],
    /// Timed rounds of each comparison.
    pub rounds: usize,
    /// The `--quick` sizes.
    pub quick: bool,
}

impl CheckOptions {
    /// 1920×1080 images, frame rates at 1920×1080 and 3840×2160, 7 rounds.
    #[must_use]
    pub fn full() -> Self {
        Self { size: (1920, 1080), fps_sizes: [(1920, 1080), (3840, 2160)], rounds: 7, quick: false }
    }

    /// 320×180 images, frame rates at 320×180 and 640×360, 3 rounds: what CI
    /// runs on lavapipe so the check cannot rot.
    #[must_use]
    pub fn quick() -> Self {
        Self { size: (320, 180), fps_sizes: [(320, 180), (640, 360)], rounds: 3, quick: true }
    }
}

/// `manifest.json` of a references folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`SCHEMA`] of the marcher that made them.
    pub schema: u32,
    /// That marcher's version.
    pub marcher: String,
    /// The device that rendered them.
    pub device: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The scenes, each in `NAME.snap`.
    pub scenes: Vec<String>,
    /// Bytes of all snapshot files together.
    pub bytes: u64,
}

/// A device as the summary lists it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct DeviceEntry {
    /// `deviceName`.
    pub name: String,
    /// discrete, integrated, virtual, cpu or other.
    pub kind: &'static str,
    /// Its Vulkan version.
    pub api_version: String,
    /// Why marcher cannot use it, if it cannot.
    pub unusable: Option<String>,
}

impl From<&DeviceInfo> for DeviceEntry {
    fn from(d: &DeviceInfo) -> Self {
        Self {
            name: d.name.clone(),
            kind: d.kind,
            api_version: d.api_version.clone(),
            unusable: d.unusable.clone(),
        }
    }
}

/// Whether the image checks ran under `VK_LAYER_KHRONOS_validation`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct ValidationEntry {
    /// "on" or "not installed".
    pub layer: &'static str,
    /// WARNING and ERROR messages, objects left alive at shutdown included.
    pub messages: usize,
}

/// One scene's images against the references.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SceneCheck {
    /// The bundled scene.
    pub scene: String,
    /// The compute pipeline's image against the lavapipe reference.
    pub compute: Option<ImageDiff>,
    /// The fragment pipeline's image against it (`null` where the device has none).
    pub fragment: Option<ImageDiff>,
    /// The fragment image against the compute one, both from this device.
    pub fragment_vs_compute: Option<ImageDiff>,
    /// What went wrong, where something did.
    pub error: Option<String>,
}

/// The lower quartile, median and upper quartile of a measure over rounds.
pub type Quartiles = [f64; 3];

fn quart(v: &[f64]) -> Quartiles {
    let (a, b, c) = quartiles(v);
    [a, b, c]
}

/// One scene's timings.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SceneTiming {
    /// The bundled scene.
    pub scene: String,
    /// Median dispatch of the default frame (compute, colour only), GPU timestamps.
    pub default_ms: f64,
    /// Median dispatch of the naive baseline (glsl/naive.comp).
    pub naive_ms: f64,
    /// Each round's default / naive.
    pub default_over_naive: Quartiles,
    /// Median dispatch of the fragment pipeline's default frame (`null`: none).
    pub fragment_ms: Option<f64>,
    /// Each round's fragment / compute.
    pub fragment_over_compute: Option<Quartiles>,
}

/// The default scene's frame rate at one size.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameRate {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Dispatch time over rounds (GPU timestamps).
    pub dispatch_ms: Quartiles,
    /// Wall time of a whole `Renderer::render` call (upload, dispatch, read-back).
    pub frame_ms: Quartiles,
    /// 1000 / median dispatch.
    pub dispatch_fps: f64,
    /// 1000 / median frame.
    pub frame_fps: f64,
}

/// The timing half of a check, measured without validation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimingSummary {
    /// Rounds per measure; each round renders every variant once, in turn.
    pub rounds: usize,
    /// Every pipeline was rendered once before timing (the driver's compile done).
    pub warm: bool,
    /// Per scene.
    pub scenes: Vec<SceneTiming>,
    /// The default scene at the two frame-rate sizes.
    pub fps: Vec<FrameRate>,
    /// Measures the device's limits rule out (a frame larger than its
    /// largest storage buffer), each with the reason.
    pub skipped: Vec<String>,
}

/// The whole check, as `summary.json` holds it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// [`SCHEMA`].
    pub schema: u32,
    /// marcher's version.
    pub marcher: String,
    /// Sizes of `--quick`.
    pub quick: bool,
    /// The device checked.
    pub device: DeviceEntry,
    /// Said where no discrete GPU was found and another device was used.
    pub device_note: Option<String>,
    /// Every device the loader lists, best first.
    pub devices: Vec<DeviceEntry>,
    /// The validation layer during the image checks.
    pub validation: ValidationEntry,
    /// The references compared against.
    pub references: Manifest,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Per scene.
    pub scenes: Vec<SceneCheck>,
    /// Warm timings.
    pub timings: TimingSummary,
    /// Why the check failed: validation messages, a scene that differs or did not render.
    pub failures: Vec<String>,
    /// No failures.
    pub passed: bool,
    /// Wall time of the check.
    pub seconds: f64,
}

/// The devices, and the one to use: the first usable device of kind `want`,
/// else (when `fallback`) the first usable one with a note saying so.
fn choose(want: &str, fallback: bool) -> Result<(Vec<DeviceInfo>, DeviceInfo, Option<String>)> {
    let instance = Instance::new(&InstanceDesc::new())?;
    let devices = list_devices(&instance)?;
    let usable = || devices.iter().filter(|d| d.unusable.is_none());
    if let Some(d) = usable().find(|d| d.kind == want) {
        return Ok((devices.clone(), d.clone(), None));
    }
    match usable().next() {
        Some(d) if fallback => {
            let note = format!("no usable {want} GPU: fell back to {} ({})", d.name, d.kind);
            Ok((devices.clone(), d.clone(), Some(note)))
        }
        _ => Err(Error::BadSetting(format!(
            "no usable {want} Vulkan device (devices: {})",
            devices.iter().map(|d| format!("{} [{}]", d.name, d.kind)).collect::<Vec<_>>().join(", ")
        ))),
    }
}

/// A renderer on `device`, under the validation layer where it is installed.
fn validated_renderer(device: &DeviceInfo) -> Result<(Renderer, &'static str)> {
    let desc = |instance| RendererDesc {
        instance,
        device_name: Some(device.name.clone()),
        ..RendererDesc::default()
    };
    match Renderer::new(&desc(InstanceDesc::validated())) {
        Err(Error::Vk(VkError::MissingLayer(_))) => {
            Ok((Renderer::new(&desc(InstanceDesc::new()))?, "not installed"))
        }
        r => Ok((r?, "on")),
    }
}

/// Destroys `renderer` and returns every message its validation layer recorded.
fn finish(renderer: Renderer) -> Vec<ValidationMessage> {
    let recorder = std::sync::Arc::clone(renderer.device().instance().recorder());
    drop(renderer);
    recorder.drain()
}

fn settings(size: (u32, u32), pipeline: PipelineKind, pixel_data: bool) -> RenderSettings {
    RenderSettings { pipeline, pixel_data, ..RenderSettings::new(size.0, size.1) }
}

fn snapshot_path(dir: &Path, scene: &str) -> PathBuf {
    dir.join(format!("{scene}.snap"))
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })
}

/// Renders every bundled scene on lavapipe (the first CPU device) with the
/// compute pipeline at `opts.size` and writes the snapshots and
/// `manifest.json` into `dir`; `log` gets a line per scene.
///
/// # Errors
/// No CPU device, a scene that does not render, a validation message, a write.
pub fn prepare(dir: &Path, opts: &CheckOptions, log: &mut dyn FnMut(&str)) -> Result<Manifest> {
    let (_, device, _) = choose("cpu", false)?;
    std::fs::create_dir_all(dir).map_err(|source| Error::Io { path: dir.to_path_buf(), source })?;
    let (renderer, layer) = validated_renderer(&device)?;
    log(&format!("references on {} at {}x{}, validation {layer}", device.name, opts.size.0, opts.size.1));
    let mut manifest = Manifest {
        schema: SCHEMA,
        marcher: env!("CARGO_PKG_VERSION").into(),
        device: device.name.clone(),
        width: opts.size.0,
        height: opts.size.1,
        scenes: Vec::new(),
        bytes: 0,
    };
    for info in bundled_scenes() {
        let scene = CompiledScene::bundled(info.name)?;
        let frame = renderer.render(&scene, &settings(opts.size, PipelineKind::Compute, true))?;
        let bytes = Snapshot::of(&frame).encode();
        output::write_atomic(&snapshot_path(dir, info.name), &bytes)?;
        log(&format!("{:<11} {} bytes", info.name, bytes.len()));
        manifest.bytes += bytes.len() as u64;
        manifest.scenes.push(info.name.to_owned());
    }
    let messages = finish(renderer);
    if !messages.is_empty() {
        return Err(Error::CheckFailed(format!(
            "{} validation message(s) while making the references, the first: {}",
            messages.len(),
            messages[0]
        )));
    }
    let json = serde_json::to_string_pretty(&manifest).map_err(|e| Error::BadSetting(e.to_string()))?;
    output::write_atomic(&dir.join("manifest.json"), json.as_bytes())?;
    Ok(manifest)
}

/// The references in `dir`, checked against `opts`.
fn load_manifest(dir: &Path, opts: &CheckOptions) -> Result<Manifest> {
    let path = dir.join("manifest.json");
    let manifest: Manifest = serde_json::from_slice(&read(&path)?)
        .map_err(|e| Error::BadSetting(format!("{}: not a references manifest: {e}", path.display())))?;
    if (manifest.width, manifest.height) != opts.size {
        return Err(Error::BadSetting(format!(
            "the references in {} are {}x{} and this check renders {}x{}: make them with `scripts/gpu-check.sh --prepare{}`",
            dir.display(),
            manifest.width,
            manifest.height,
            opts.size.0,
            opts.size.1,
            if opts.quick { " --quick" } else { "" }
        )));
    }
    Ok(manifest)
}

/// A difference picture ([`diff_picture`]): width, height, RGBA8.
type Picture = (u32, u32, Vec<u8>);

/// What the image half found, with the pictures it keeps.
struct Images {
    scenes: Vec<SceneCheck>,
    /// The default scene's compute image as a PNG.
    default_png: Option<Vec<u8>>,
    /// The least-alike pair's difference picture, and what it shows.
    worst: Option<(f64, String, Picture)>,
}

/// One scene's images on `renderer` against its reference.
fn check_scene(
    renderer: &Renderer,
    name: &str,
    refs: &Path,
    opts: &CheckOptions,
    images: &mut Images,
) -> Result<SceneCheck> {
    let reference = Snapshot::decode(&read(&snapshot_path(refs, name))?)
        .map_err(|e| Error::BadSetting(format!("{}: {e}", snapshot_path(refs, name).display())))?;
    let scene = CompiledScene::bundled(name)?;
    let compute = renderer.render(&scene, &settings(opts.size, PipelineKind::Compute, true))?;
    if name == DEFAULT_SCENE {
        images.default_png = Some(output::encode_png(
            compute.width,
            compute.height,
            &compute.to_srgb8(),
            "default.png".as_ref(),
        )?);
    }
    let compute = Snapshot::of(&compute);
    let fragment = if renderer.device().limits().fragment_pipeline {
        Some(Snapshot::of(&renderer.render(&scene, &settings(opts.size, PipelineKind::Fragment, true))?))
    } else {
        None
    };
    let mut keep = |what: &str, a: &Snapshot, d: &ImageDiff| {
        // The lowest PSNR, flipped hits breaking ties among equal colours.
        #[allow(clippy::cast_precision_loss)]
        let badness = -d.color_psnr_db.min(1e3) + d.hit_mismatches as f64 * 1e-3;
        if !d.identical && images.worst.as_ref().map_or(true, |(b, _, _)| badness > *b) {
            images.worst = Some((badness, format!("{name} {what}"), diff_picture(a, &reference)));
        }
    };
    let against = diff(&compute, &reference).map_err(Error::BadSetting)?;
    keep("compute", &compute, &against);
    let (fragment_diff, pair) = match &fragment {
        Some(f) => {
            let d = diff(f, &reference).map_err(Error::BadSetting)?;
            keep("fragment", f, &d);
            (Some(d), Some(diff(f, &compute).map_err(Error::BadSetting)?))
        }
        None => (None, None),
    };
    Ok(SceneCheck {
        scene: name.to_owned(),
        compute: Some(against),
        fragment: fragment_diff,
        fragment_vs_compute: pair,
        error: None,
    })
}

/// Renders `rounds` interleaved rounds of each closure and returns each one's times.
fn rounds<const N: usize>(n: usize, mut run: [&mut dyn FnMut() -> Result<f64>; N]) -> Result<[Vec<f64>; N]> {
    let mut out: [Vec<f64>; N] = std::array::from_fn(|_| Vec::with_capacity(n));
    for r in &mut run {
        r()?; // warm-up: the pipeline compiled, the buffers made
    }
    for _ in 0..n {
        for (o, r) in out.iter_mut().zip(run.iter_mut()) {
            o.push(r()?);
        }
    }
    Ok(out)
}

fn ratios(a: &[f64], b: &[f64]) -> Quartiles {
    quart(&a.iter().zip(b).map(|(x, y)| x / y).collect::<Vec<_>>())
}

/// One scene's default, naive and (where `fragment` is given) fragment
/// dispatches in interleaved rounds.
fn time_scene(
    renderer: &Renderer,
    fragment: Option<&Renderer>,
    name: &str,
    opts: &CheckOptions,
) -> Result<SceneTiming> {
    let scene = CompiledScene::bundled(name)?;
    let compute = settings(opts.size, PipelineKind::Compute, false);
    let frag = settings(opts.size, PipelineKind::Fragment, false);
    let mut default = || Ok(renderer.render(&scene, &compute)?.timings.dispatch);
    let mut naive = || Ok(renderer.render_naive(&scene, &compute, false)?.0.timings.dispatch);
    let (d, n, f) = match fragment {
        Some(fr) => {
            let mut fragment_pass = || Ok(fr.render(&scene, &frag)?.timings.dispatch);
            let [d, n, f] = rounds(opts.rounds, [&mut default, &mut naive, &mut fragment_pass])?;
            (d, n, Some(f))
        }
        None => {
            let [d, n] = rounds(opts.rounds, [&mut default, &mut naive])?;
            (d, n, None)
        }
    };
    Ok(SceneTiming {
        scene: name.into(),
        default_ms: quart(&d)[1],
        naive_ms: quart(&n)[1],
        default_over_naive: ratios(&d, &n),
        fragment_ms: f.as_ref().map(|f| quart(f)[1]),
        fragment_over_compute: f.as_ref().map(|f| ratios(f, &d)),
    })
}

/// The default scene's frame rate at `size`.
fn frame_rate(renderer: &Renderer, size: (u32, u32), opts: &CheckOptions) -> Result<FrameRate> {
    let scene = CompiledScene::bundled(DEFAULT_SCENE)?;
    let s = settings(size, PipelineKind::Compute, false);
    let mut wall = Vec::new();
    let mut frame = || {
        let start = Instant::now();
        let f = renderer.render(&scene, &s)?;
        wall.push(start.elapsed().as_secs_f64() * 1e3);
        Ok(f.timings.dispatch)
    };
    let [dispatch] = rounds(opts.rounds, [&mut frame])?;
    let (dispatch_ms, frame_ms) = (quart(&dispatch), quart(&wall[1..])); // without the warm-up
    Ok(FrameRate {
        width: size.0,
        height: size.1,
        dispatch_fps: 1e3 / dispatch_ms[1],
        frame_fps: 1e3 / frame_ms[1],
        dispatch_ms,
        frame_ms,
    })
}

/// The warm timings on `device`, without validation, and the errors of those
/// that failed. A size past the device's limits is skipped, not failed. The
/// fragment pass gets a device of its own: on lavapipe a dispatch recorded
/// after a draw on the same queue reports a near-zero timestamp span.
fn time_device(
    device: &DeviceInfo,
    names: &[String],
    opts: &CheckOptions,
    log: &mut dyn FnMut(&str),
) -> Result<(TimingSummary, Vec<String>)> {
    let new = || {
        Renderer::new(&RendererDesc {
            instance: InstanceDesc::new(),
            device_name: Some(device.name.clone()),
            ..RendererDesc::default()
        })
    };
    let renderer = new()?;
    let fragment = if renderer.device().limits().fragment_pipeline { Some(new()?) } else { None };
    let mut t = TimingSummary {
        rounds: opts.rounds,
        warm: true,
        scenes: Vec::new(),
        fps: Vec::new(),
        skipped: Vec::new(),
    };
    let mut failures = Vec::new();
    for name in names {
        match time_scene(&renderer, fragment.as_ref(), name, opts) {
            Ok(s) => t.scenes.push(s),
            Err(e) => failures.push(format!("timing {name}: {e}")),
        }
        log(&format!("timed {name}"));
    }
    for size in opts.fps_sizes {
        match frame_rate(&renderer, size, opts) {
            Ok(f) => t.fps.push(f),
            Err(e @ Error::BadSize { .. }) => {
                t.skipped.push(format!("{DEFAULT_SCENE} at {}x{}: {e}", size.0, size.1));
            }
            Err(e) => failures.push(format!("timing {DEFAULT_SCENE} at {}x{}: {e}", size.0, size.1)),
        }
        log(&format!("timed {DEFAULT_SCENE} at {}x{}", size.0, size.1));
    }
    Ok((t, failures))
}

/// Checks the first discrete GPU (else the best device, with a note) against
/// the references in `refs` and writes `summary.json`, `table.txt`,
/// `devices.txt`, `validation.txt`, `default.png` and, where any image is not
/// identical, `worst.png` into `out`. A summary whose `passed` is false is
/// still returned (and written); `log` gets progress lines.
///
/// # Errors
/// Missing or mismatched references, no usable device, a Vulkan or write error.
pub fn run(out: &Path, refs: &Path, opts: &CheckOptions, log: &mut dyn FnMut(&str)) -> Result<Summary> {
    let start = Instant::now();
    let references = load_manifest(refs, opts)?;
    std::fs::create_dir_all(out).map_err(|source| Error::Io { path: out.to_path_buf(), source })?;
    let (devices, device, device_note) = choose("discrete", true)?;
    if let Some(note) = &device_note {
        log(note);
    }
    let (renderer, layer) = validated_renderer(&device)?;
    log(&format!("checking {} at {}x{}, validation {layer}", device.name, opts.size.0, opts.size.1));
    let mut images = Images { scenes: Vec::new(), default_png: None, worst: None };
    for name in &references.scenes {
        let check = check_scene(&renderer, name, refs, opts, &mut images).unwrap_or_else(|e| SceneCheck {
            scene: name.clone(),
            compute: None,
            fragment: None,
            fragment_vs_compute: None,
            error: Some(e.to_string()),
        });
        log(&format!("checked {name}"));
        images.scenes.push(check);
    }
    let messages = finish(renderer);
    let (timings, mut failures) = time_device(&device, &references.scenes, opts, log)?;
    if !messages.is_empty() {
        failures.push(format!("{} validation message(s) (validation.txt)", messages.len()));
    }
    for s in &images.scenes {
        if let Some(e) = &s.error {
            failures.push(format!("{}: {e}", s.scene));
        }
        for (what, d) in [
            ("compute", &s.compute),
            ("fragment", &s.fragment),
            ("fragment against compute", &s.fragment_vs_compute),
        ] {
            if d.as_ref().is_some_and(|d| d.verdict == Verdict::Differs) {
                failures.push(format!("{} {what} differs", s.scene));
            }
        }
    }
    let summary = Summary {
        schema: SCHEMA,
        marcher: env!("CARGO_PKG_VERSION").into(),
        quick: opts.quick,
        device: DeviceEntry::from(&device),
        device_note,
        devices: devices.iter().map(DeviceEntry::from).collect(),
        validation: ValidationEntry { layer, messages: messages.len() },
        references,
        width: opts.size.0,
        height: opts.size.1,
        scenes: images.scenes,
        timings,
        passed: failures.is_empty(),
        failures,
        seconds: start.elapsed().as_secs_f64(),
    };
    write_files(out, &summary, &messages, images.default_png, images.worst)?;
    Ok(summary)
}

fn write_files(
    out: &Path,
    summary: &Summary,
    messages: &[ValidationMessage],
    default_png: Option<Vec<u8>>,
    worst: Option<(f64, String, Picture)>,
) -> Result<()> {
    let json = serde_json::to_string_pretty(summary).map_err(|e| Error::BadSetting(e.to_string()))?;
    output::write_atomic(&out.join("summary.json"), format!("{json}\n").as_bytes())?;
    output::write_atomic(&out.join("table.txt"), table(summary).as_bytes())?;
    let devices: String = summary
        .devices
        .iter()
        .map(|d| {
            let note = d.unusable.as_ref().map(|u| format!(" (unusable: {u})")).unwrap_or_default();
            format!("{} [{}, Vulkan {}]{note}\n", d.name, d.kind, d.api_version)
        })
        .collect();
    output::write_atomic(&out.join("devices.txt"), devices.as_bytes())?;
    let validation = format!(
        "validation layer: {}\n{}",
        summary.validation.layer,
        messages.iter().map(|m| format!("{m}\n")).collect::<String>()
    );
    output::write_atomic(&out.join("validation.txt"), validation.as_bytes())?;
    if let Some(png) = default_png {
        output::write_atomic(&out.join("default.png"), &png)?;
    }
    let worst_path = out.join("worst.png");
    match worst {
        Some((_, _, (w, h, rgba))) => {
            output::write_atomic(&worst_path, &output::encode_png(w, h, &rgba, &worst_path)?)?;
        }
        // A worst.png left by an earlier check would describe that one.
        None => drop(std::fs::remove_file(&worst_path)),
    }
    Ok(())
}

fn verdict_cell(d: Option<&ImageDiff>) -> String {
    match d {
        None => "-".into(),
        Some(d) if d.identical => "identical".into(),
        Some(d) => {
            let v = if d.verdict == Verdict::Close { "close" } else { "DIFFERS" };
            format!("{v} {}px {:.1}dB", d.hit_mismatches, d.color_psnr_db)
        }
    }
}

/// The short table `marcher gpu-check` prints (also `table.txt`).
#[must_use]
pub fn table(s: &Summary) -> String {
    use std::fmt::Write as _;
    let mut t = format!(
        "gpu-check: {} [{}, Vulkan {}], {}x{}, validation {} ({} messages), references from {}\n",
        s.device.name,
        s.device.kind,
        s.device.api_version,
        s.width,
        s.height,
        s.validation.layer,
        s.validation.messages,
        s.references.device
    );
    if let Some(note) = &s.device_note {
        let _ = writeln!(t, "note: {note}");
    }
    let _ = writeln!(
        t,
        "{:<11} {:<24} {:<24} {:>14} {:>17}",
        "scene", "compute", "fragment", "default/naive", "fragment/compute"
    );
    for c in &s.scenes {
        let tm = s.timings.scenes.iter().find(|t| t.scene == c.scene);
        let naive_ratio = tm.map_or_else(|| "-".into(), |t| format!("{:.2}", t.default_over_naive[1]));
        let fragment_ratio =
            tm.and_then(|t| t.fragment_over_compute).map_or_else(|| "-".into(), |q| format!("{:.2}", q[1]));
        let _ = writeln!(
            t,
            "{:<11} {:<24} {:<24} {:>14} {:>17}",
            c.scene,
            c.error.as_ref().map_or_else(|| verdict_cell(c.compute.as_ref()), |_| "ERROR".into()),
            verdict_cell(c.fragment.as_ref()),
            naive_ratio,
            fragment_ratio
        );
    }
    for f in &s.timings.fps {
        let _ = writeln!(
            t,
            "{DEFAULT_SCENE} at {}x{}: {:.1} fps dispatch ({:.2} ms), {:.1} fps whole frame ({:.2} ms)",
            f.width, f.height, f.dispatch_fps, f.dispatch_ms[1], f.frame_fps, f.frame_ms[1]
        );
    }
    for skipped in &s.timings.skipped {
        let _ = writeln!(t, "skipped: {skipped}");
    }
    let verdict = if s.passed { "passed".to_owned() } else { format!("FAILED: {}", s.failures.join("; ")) };
    let _ = writeln!(t, "{verdict} in {:.0} s", s.seconds);
    t
}
