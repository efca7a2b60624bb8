//! `marcher`: draws a scene with the Vulkan compute sphere tracer and writes an
//! image (`marcher [render] SCENE …`), lists the bundled scenes and the Vulkan
//! devices (`marcher list scenes|devices`), or prints shell completions and
//! the manual page (`marcher completions SHELL`, `marcher man`).
//!
//! Exit codes: 0 success, 1 the system failed (no Vulkan, a driver error, a write
//! error), 2 a bad request (arguments, size, device name, scene name).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, CommandFactory as _, Parser, Subcommand, ValueEnum};
use glam::DVec3;
use marcher::output::{self, Stats, TimingsMs};
use marcher::render::{
    bundled_scenes, cache, load_scene_with, Camera, Frame, Lanes, Lens, Normals, PipelineKind,
    RenderSettings, Renderer, RendererDesc, Shadows, Strategy, Tracer, View, WorkgroupOrder, DEFAULT_SCENE,
};
use marcher::tiles;
use marcher::vk::{list_devices, Instance, InstanceDesc};
use marcher::Error;

mod view;
mod watch;

/// Render a signed-distance-field scene by sphere tracing on the GPU (Vulkan compute).
#[derive(Debug, Parser)]
#[command(
    name = "marcher",
    version,
    about,
    long_about = None,
    args_conflicts_with_subcommands = true,
    after_help = EXAMPLES
)]
struct Top {
    #[command(subcommand)]
    command: Option<Command>,
    /// `marcher SCENE …` is `marcher render SCENE …`.
    #[command(flatten)]
    render: Cli,
}

const EXAMPLES: &str = "Examples:
  marcher                                  the default scene, to render.png
  marcher lecture -o lecture.png           a bundled scene
  marcher my.scene --size 1920x1080 --eye -3,2,5 --look-at 0,0.5,0
  marcher twist --frames 48 -o twist_%03d.png
  marcher hand --stats --error             timings, counts, the error against the f64 reference
  marcher list scenes";

#[derive(Debug, Subcommand)]
#[allow(clippy::large_enum_variant)] // parsed once per run
enum Command {
    /// Render a scene (what `marcher SCENE` does).
    Render(Cli),
    /// List the bundled scenes or the Vulkan devices (best first).
    List {
        /// What to list.
        #[arg(value_enum)]
        what: Listing,
    },
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions {
        /// The shell.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// Print the manual page (roff; `marcher man > marcher.1`, then `man ./marcher.1`).
    Man,
    /// Render a scene file, then again whenever it, a file it includes or a
    /// height map it reads changes (every render option applies); Ctrl-C ends it.
    Watch(Cli),
    /// Show a scene in a window with an orbit camera (drag: orbit, shift- or
    /// right-drag: pan, wheel: dolly; keys 1–5: views, space: play, Escape:
    /// close); a scene file is drawn again when it changes. Prints the camera
    /// as options on exit.
    View(Cli),
    /// Check a Vulkan device: every bundled scene, both pipelines, against
    /// lavapipe references, under validation; then warm timings
    /// (scripts/gpu-check.sh runs it; docs/testing.md).
    GpuCheck(GpuCheckArgs),
    /// Check a scene file without rendering: every problem the parser can
    /// find (each shape's first), shown with its source line and a caret,
    /// then the checks of loading it (height maps, bounds, code generation).
    Check {
        /// The scene file.
        scene: PathBuf,
    },
    /// Put the tiles of one still (`marcher … --tile I/N` each) together into
    /// the PNG one process would have written; a missing, repeated or foreign
    /// tile is refused and nothing is written.
    Merge {
        /// Where the image goes (.png).
        #[arg(short, long, value_name = "FILE")]
        output: PathBuf,
        /// The tiles' files, in any order.
        #[arg(required = true, value_name = "TILE")]
        tiles: Vec<PathBuf>,
    },
}

#[derive(Debug, Args)]
struct GpuCheckArgs {
    /// Where summary.json and the other files go (not with --prepare).
    #[arg(required_unless_present = "prepare", conflicts_with = "prepare")]
    out: Option<PathBuf>,
    /// Make the references instead: every bundled scene on lavapipe, into --refs.
    #[arg(long)]
    prepare: bool,
    /// The references' folder [default: target/gpu-check/refs, or refs-quick with --quick].
    #[arg(long, value_name = "DIR")]
    refs: Option<PathBuf>,
    /// 320×180 images, frame rates at 320×180 and 640×360, 3 rounds (CI's run on
    /// lavapipe); without it 1920×1080, 1920×1080 and 3840×2160, 7 rounds.
    #[arg(long)]
    quick: bool,
    /// Timed rounds of each comparison.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=100))]
    rounds: Option<u16>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Listing {
    Scenes,
    Devices,
}

const OUTPUT: &str = "Output";
const CAMERA: &str = "Camera and time";
const SHADING: &str = "Shading";
const QUALITY: &str = "Quality";
const DIAGNOSTICS: &str = "Diagnostics and research";

/// A switch whose default the device decides.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Switch {
    On,
    Off,
}

/// How `marcher view` shows its frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Present {
    /// The swapchain on a GPU that can present, else softbuffer.
    Auto,
    /// A Vulkan swapchain of the window.
    Swapchain,
    /// The read-back frame through softbuffer.
    Softbuffer,
}

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("sequence").args(["frames", "turntable"])))]
#[command(group(clap::ArgGroup::new("batch").args(["frames", "turntable", "tile"])))]
struct Cli {
    /// A bundled scene (see `marcher list scenes`), a scene file, or grid:N (the
    /// benchmark scene of N spheres and boxes on a grid).
    #[arg(default_value = DEFAULT_SCENE)]
    scene: String,
    /// Output image; the extension picks the format: .png (8-bit) or .exr (32-bit float data).
    #[arg(short, long, default_value = "render.png", help_heading = OUTPUT)]
    output: PathBuf,
    /// Set a `param` of the scene: -D radius=0.8 (repeat for more; within the
    /// param's min and max).
    #[arg(short = 'D', long = "define", value_name = "NAME=VALUE", value_parser = parse_define, allow_hyphen_values = true, help_heading = OUTPUT)]
    define: Vec<(String, f64)>,
    /// Image size as WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = parse_size, allow_hyphen_values = true, help_heading = OUTPUT)]
    size: (u32, u32),
    /// Render an animation of N frames; the output name needs a frame-number
    /// pattern like out_%04d.png.
    #[arg(long, value_name = "N", allow_negative_numbers = true, help_heading = OUTPUT)]
    frames: Option<u32>,
    /// Render N frames that orbit the camera once about its look-at point
    /// (about its up vector), as --frames N does: the output name needs a
    /// frame-number pattern, and time advances by 1 / --fps a frame.
    #[arg(long, value_name = "N", allow_negative_numbers = true, conflicts_with = "frames", help_heading = OUTPUT)]
    turntable: Option<u32>,
    /// Render only frames A to B − 1 of the sequence (--frames or --turntable),
    /// named by their place in it: one machine's share of a batch job.
    #[arg(long, value_name = "A..B", value_parser = parse_range, requires = "sequence", help_heading = OUTPUT)]
    frame_range: Option<(u32, u32)>,
    /// Render the one frame of the sequence (or the one tile, with `--tile N`)
    /// that the batch scheduler's index names: SLURM_ARRAY_TASK_ID (a Slurm
    /// job array) or JOB_COMPLETION_INDEX (a Kubernetes Indexed Job).
    #[arg(long, requires = "batch", conflicts_with = "frame_range", help_heading = OUTPUT)]
    index_from_env: bool,
    /// Render only tile I of N of the still: a band of whole 128-row strips,
    /// written as a PNG that `marcher merge` puts together with the others
    /// (`--tile N` with --index-from-env takes I from the scheduler).
    #[arg(long, value_name = "I/N", value_parser = parse_tile, conflicts_with_all = ["sequence", "naive", "error"], help_heading = OUTPUT)]
    tile: Option<(Option<u32>, u32)>,
    /// Frames per second of an animation: frame i is at time T + i / F.
    #[arg(
        long,
        value_name = "F",
        default_value_t = 24.0,
        allow_negative_numbers = true,
        requires = "sequence",
        help_heading = OUTPUT
    )]
    fps: f32,
    /// The lecture's time, in seconds: time-dependent transforms are evaluated at it.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, help_heading = CAMERA)]
    time: f32,
    /// Camera position X,Y,Z (default: the scene's).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, help_heading = CAMERA)]
    eye: Option<DVec3>,
    /// Point the camera looks at, X,Y,Z (default: the scene's).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, help_heading = CAMERA)]
    look_at: Option<DVec3>,
    /// Camera up vector X,Y,Z (default: the scene's).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, help_heading = CAMERA)]
    up: Option<DVec3>,
    /// Vertical field of view in degrees (default: the scene's).
    #[arg(long, conflicts_with = "plane_dist", allow_negative_numbers = true, help_heading = CAMERA)]
    fov: Option<f64>,
    /// The lecture's iPlaneDist instead of a field of view: the viewing plane's
    /// distance, on which the picture spans −1..1 vertically.
    #[arg(long, value_name = "D", allow_negative_numbers = true, help_heading = CAMERA)]
    plane_dist: Option<f64>,
    /// What the picture shows.
    #[arg(long, value_enum, default_value_t = View::Shaded, help_heading = SHADING)]
    view: View,
    /// How normals are estimated.
    #[arg(long, value_enum, default_value_t = Normals::Tetrahedron, help_heading = SHADING)]
    normals: Normals,
    /// How shadows are computed.
    #[arg(long, value_enum, default_value_t = Shadows::Soft, help_heading = SHADING)]
    shadows: Shadows,
    /// Ambient occlusion from the distance field.
    #[arg(long, help_heading = SHADING)]
    ao: bool,
    /// Samples per pixel (1..=64): the rotated grid for 4, the R2 sequence otherwise; box-filtered.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, help_heading = SHADING)]
    samples: u32,
    /// Distance fog: density per unit, optionally with a colour DENSITY[,R,G,B] (0 turns the scene's off).
    #[arg(long, value_name = "DENSITY[,R,G,B]", value_parser = parse_fog, allow_hyphen_values = true, help_heading = SHADING)]
    fog: Option<([f32; 3], f32)>,
    /// The distance view's slice plane A,B,C,D: A·x + B·y + C·z + D = 0.
    #[arg(long, value_name = "A,B,C,D", value_parser = parse_plane, allow_hyphen_values = true, default_value = "0,0,1,0", help_heading = SHADING)]
    slice: [f32; 4],
    /// The distance view's contour spacing.
    #[arg(long, value_name = "D", default_value_t = 0.25, allow_negative_numbers = true, help_heading = SHADING)]
    slice_spacing: f32,
    /// Soft shadows: golden-section steps at each dip of d/t along a shadow ray,
    /// which finds the closest approach sphere steps pass (0: the lecture's plain samples).
    #[arg(long, value_name = "N", default_value_t = 8, allow_negative_numbers = true, help_heading = QUALITY)]
    shadow_refine: u32,
    /// How sphere tracing steps and stops (each has its own defaults for --eps,
    /// --max-steps and --omega).
    #[arg(long, value_enum, default_value_t = Strategy::default(), help_heading = QUALITY)]
    strategy: Strategy,
    /// Hit threshold: on |d| for --strategy plain, in pixel footprints for the others.
    #[arg(long, allow_negative_numbers = true, help_heading = QUALITY)]
    eps: Option<f32>,
    /// Step cap for primary rays.
    #[arg(long, allow_negative_numbers = true, help_heading = QUALITY)]
    max_steps: Option<u32>,
    /// The over-relaxation factor of --strategy relaxed, and the largest factor
    /// of --strategy enhanced, 1 ≤ ω < 2.
    #[arg(long, allow_negative_numbers = true, help_heading = QUALITY)]
    omega: Option<f32>,
    /// A ray that passes this distance is a miss (default: the scene's `far`, else 100).
    #[arg(long, allow_negative_numbers = true, help_heading = QUALITY)]
    max_dist: Option<f32>,
    /// Rays with no plane behind them keep the hit threshold (--strategy
    /// relative) rather than an eighth of it: silhouettes against the sky then
    /// grow by up to a quarter footprint beyond the pixel-centre ray's.
    #[arg(long, help_heading = QUALITY)]
    coarse_silhouettes: bool,
    /// March the rows of sky at the top and bottom of the frame too, rather
    /// than fill them with the sky (the image is the same; for measuring what
    /// leaving them out saves).
    #[arg(long, help_heading = DIAGNOSTICS)]
    no_skip_sky: bool,
    /// Use the first Vulkan device whose name contains NAME (any case).
    #[arg(long, value_name = "NAME", help_heading = DIAGNOSTICS)]
    device: Option<String>,
    /// Print timings and step counts as one JSON object on stdout.
    #[arg(long, help_heading = DIAGNOSTICS)]
    stats: bool,
    /// Which pipeline runs the shaders: a compute dispatch or a fullscreen-triangle fragment pass.
    #[arg(long, value_enum, default_value_t = PipelineKind::Compute, help_heading = DIAGNOSTICS)]
    pipeline: PipelineKind,
    /// Compute only: the order of workgroups over the image's 8×8 tiles (auto:
    /// spread on a CPU device such as lavapipe, rows on a GPU). The image is the same.
    #[arg(long, value_enum, default_value_t = WorkgroupOrder::Auto, help_heading = DIAGNOSTICS)]
    workgroup_order: WorkgroupOrder,
    /// Compute only: the pixels each SIMD row of 8 invocations marches (blocks:
    /// a 4×2 block; rows: a row of 8). The image is the same; `--stats` shows how
    /// many bound-test skips a whole subgroup makes.
    #[arg(long, value_enum, default_value_t = Lanes::Blocks, help_heading = DIAGNOSTICS)]
    lanes: Lanes,
    /// Compute only: the pixels each invocation renders, one after another, in
    /// 1..=16 (0: 4 on a CPU device such as lavapipe, 1 on a GPU; a frame the
    /// driver's loop limit cuts short is rendered again at 1). The image is the same.
    #[arg(long, value_name = "N", default_value_t = 0, help_heading = DIAGNOSTICS)]
    pixels_per_invocation: u32,
    /// Leave the specialisation constants to the driver instead of applying
    /// them to the SPIR-V first (the unused features' branches dropped): the
    /// image is the same, creating the pipeline slower.
    #[arg(long, help_heading = DIAGNOSTICS)]
    driver_specialization: bool,
    /// Copy the frame into a separate host buffer on a CPU device too, as on a
    /// GPU, instead of reading the shader's buffers where they lie: the image
    /// is the same, the readback slower.
    #[arg(long, help_heading = DIAGNOSTICS)]
    staging_readback: bool,
    /// The cone pre-pass: one cone per 8×8 tile of pixels finds how far its
    /// rays meet no surface, and they start there (its evaluations count as the
    /// tile's first pixel's primary ones).
    #[arg(long, help_heading = DIAGNOSTICS)]
    cone: bool,
    /// How rays find the surface.
    #[arg(long, value_enum, default_value_t = Tracer::Sphere, help_heading = DIAGNOSTICS)]
    tracer: Tracer,
    /// The fixed-step tracer's step length.
    #[arg(long, value_name = "S", default_value_t = 0.05, allow_negative_numbers = true, help_heading = DIAGNOSTICS)]
    step: f32,
    /// Test no bounding box: evaluate every child of a table union (a union of
    /// 8 or more bounded children) and of a small union instead of skipping
    /// those whose box is no nearer than the nearest distance found; for
    /// measuring what skipping saves.
    #[arg(long, help_heading = DIAGNOSTICS)]
    no_skip: bool,
    /// The bound tests in front of a small union's children (the generated
    /// code's branches; table walks skip either way): on by default on a GPU,
    /// off on a CPU device such as lavapipe, which runs both sides of a branch
    /// under its lane mask. The image is the same.
    #[arg(long, value_enum, value_name = "SWITCH", help_heading = DIAGNOSTICS)]
    inline_bound_tests: Option<Switch>,
    /// Also render the CPU f64 reference (cached on disk) and report the error
    /// against it in --stats (hit mismatches, depth in pixel footprints, normal
    /// angle, PSNR).
    #[arg(long, help_heading = DIAGNOSTICS)]
    error: bool,
    /// Render with the naive baseline instead (glsl/naive.comp: the lecture's
    /// loop, 128 steps, |d| < 0.001, its soft shadow), the one `cargo bench
    /// --bench naive` measures the renderer against. Reads the camera, size,
    /// time, --max-dist and --shadows none; a shaded PNG or EXR only.
    #[arg(long, conflicts_with_all = ["stats", "error", "sequence", "view", "pipeline", "tracer", "samples", "ao"], help_heading = DIAGNOSTICS)]
    naive: bool,
    /// How `marcher view` shows frames: a Vulkan swapchain (on a GPU), the
    /// read-back frame through softbuffer (on a CPU device such as lavapipe,
    /// whose frames are in host memory anyway), or auto: the swapchain on a
    /// GPU that can present, else softbuffer.
    #[arg(long, value_enum, default_value_t = Present::Auto, help_heading = OUTPUT)]
    present: Present,
    /// List the Vulkan devices, best first, and exit (`marcher list devices`).
    #[arg(long, hide = true)]
    list_devices: bool,
    /// List the bundled scenes and exit (`marcher list scenes`).
    #[arg(long, hide = true)]
    list_scenes: bool,
}

impl Cli {
    /// The frames of a sequence: --frames or --turntable.
    fn frame_count(&self) -> Option<u32> {
        self.frames.or(self.turntable)
    }
}

fn parse_range(s: &str) -> Result<(u32, u32), String> {
    let (a, b) = s.split_once("..").ok_or_else(|| format!("{s:?} is not A..B, e.g. 0..24"))?;
    let num =
        |v: &str| v.trim().parse::<u32>().map_err(|e| format!("{v:?} in {s:?} is not a frame number: {e}"));
    let (a, b) = (num(a)?, num(b)?);
    if a >= b {
        return Err(format!("{s:?} is empty: A must be below B"));
    }
    Ok((a, b))
}

fn parse_tile(s: &str) -> Result<(Option<u32>, u32), String> {
    let num = |v: &str, what: &str| {
        v.trim().parse::<u32>().map_err(|e| format!("{v:?} in {s:?} is not a {what}: {e}"))
    };
    let (index, count) = match s.split_once('/') {
        Some((i, n)) => (Some(num(i, "tile number")?), num(n, "tile count")?),
        None => (None, num(s, "tile count")?),
    };
    if count == 0 || index.is_some_and(|i| i >= count) {
        return Err(format!("{s:?}: tile I of N needs 0 ≤ I < N"));
    }
    Ok((index, count))
}

/// The frame (or tile) index a batch scheduler gives this task.
fn index_from_env() -> Result<u32, Error> {
    for var in ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"] {
        if let Ok(v) = std::env::var(var) {
            return v.trim().parse().map_err(|_| {
                Error::BadSetting(format!("--index-from-env: {var}={v:?} is not a frame number"))
            });
        }
    }
    Err(Error::BadSetting(
        "--index-from-env: neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set".into(),
    ))
}

impl Cli {
    /// The tile --tile asks for, its index from the scheduler where not given.
    fn tile(&self) -> Option<Result<tiles::Tile, Error>> {
        let (index, count) = self.tile?;
        Some(match (index, self.index_from_env) {
            (Some(index), false) => Ok(tiles::Tile { index, count }),
            (None, true) => index_from_env().map(|index| tiles::Tile { index, count }),
            (Some(_), true) => Err(Error::BadSetting(
                "--tile I/N names its tile: with --index-from-env give only the count, --tile N".into(),
            )),
            (None, false) => Err(Error::BadSetting(format!(
                "--tile {count} needs --index-from-env, or name the tile: --tile I/{count}"
            ))),
        })
    }

    /// The frames this run renders of a sequence of `n`: all, --frame-range's
    /// or the scheduler's one.
    fn frames_to_render(&self, n: u32) -> Result<std::ops::Range<u32>, Error> {
        let (a, b) = match (self.frame_range, self.index_from_env) {
            (Some(r), _) => r,
            (None, true) => {
                let i = index_from_env()?;
                (i, i.saturating_add(1))
            }
            (None, false) => (0, n),
        };
        if b > n {
            return Err(Error::BadSetting(format!("frames {a}..{b} reach past the sequence's {n} frames")));
        }
        Ok(a..b)
    }
}

fn parse_define(s: &str) -> Result<(String, f64), String> {
    let (name, value) =
        s.split_once('=').ok_or_else(|| format!("{s:?} is not NAME=VALUE, e.g. radius=0.8"))?;
    let value = match value.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => v,
        Ok(v) => return Err(format!("{v} in {s:?} is not finite")),
        Err(e) => return Err(format!("{value:?} in {s:?}: {e}")),
    };
    let name = name.trim();
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(format!("{name:?} in {s:?} is not a param name"));
    }
    Ok((name.to_owned(), value))
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) =
        s.split_once(['x', 'X']).ok_or_else(|| format!("{s:?} is not WIDTHxHEIGHT, e.g. 1280x720"))?;
    let dim = |v: &str, what: &str| {
        v.trim().parse::<u32>().map_err(|e| format!("{what} {v:?} in {s:?} is not a whole number: {e}"))
    };
    let (w, h) = (dim(w, "width")?, dim(h, "height")?);
    if w == 0 || h == 0 {
        return Err(format!("{s:?}: width and height must be at least 1"));
    }
    Ok((w, h))
}

fn parse_numbers<const N: usize>(s: &str, what: &str) -> Result<[f32; N], String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != N {
        return Err(format!("{s:?} is not {what}"));
    }
    let mut out = [0.0; N];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = match p.trim().parse::<f32>() {
            Ok(f) if f.is_finite() => f,
            Ok(f) => return Err(format!("{f} in {s:?} is not finite")),
            Err(e) => return Err(format!("{p:?} in {s:?}: {e}")),
        };
    }
    Ok(out)
}

fn parse_plane(s: &str) -> Result<[f32; 4], String> {
    parse_numbers::<4>(s, "A,B,C,D")
}

fn parse_fog(s: &str) -> Result<([f32; 3], f32), String> {
    match s.split_once(',') {
        None => Ok(([0.5, 0.6, 0.7], parse_numbers::<1>(s, "DENSITY")?[0])),
        Some((d, c)) => Ok((parse_numbers::<3>(c, "R,G,B")?, parse_numbers::<1>(d, "DENSITY")?[0])),
    }
}

/// The output name of frame `i`: the first `%d` or `%0Nd` replaced by `i`.
fn frame_path(pattern: &std::path::Path, i: u32) -> Option<PathBuf> {
    let text = pattern.to_str()?;
    let (head, rest) = text.split_once('%')?;
    let (width, tail) = rest.split_once('d')?;
    if !width.chars().all(|c| c.is_ascii_digit()) {
        return None;
    }
    let width: usize = width.parse().unwrap_or(0);
    Some(PathBuf::from(format!("{head}{i:0width$}{tail}")))
}

fn parse_vec3(s: &str) -> Result<DVec3, String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [x, y, z] = parts.as_slice() else {
        return Err(format!("{s:?} is not X,Y,Z"));
    };
    let num = |v: &str| match v.trim().parse::<f64>() {
        Ok(f) if f.is_finite() => Ok(f),
        Ok(f) => Err(format!("{f} in {s:?} is not finite")),
        Err(e) => Err(format!("{v:?} in {s:?}: {e}")),
    };
    Ok(DVec3::new(num(x)?, num(y)?, num(z)?))
}

fn main() -> ExitCode {
    let top = match Top::try_parse() {
        Ok(top) => top,
        Err(e) if e.use_stderr() => {
            // One line: clap's first paragraph, which names the argument and the
            // problem (a missing argument stands on the line after it).
            let text = e.render().to_string();
            let first: Vec<&str> = text.lines().map(str::trim).take_while(|l| !l.is_empty()).collect();
            let line = if first.is_empty() { "bad arguments".to_owned() } else { first.join(" ") };
            eprintln!("marcher: {}", line.trim_start_matches("error: "));
            return ExitCode::from(2);
        }
        Err(e) => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
    };
    let done = match &top.command {
        None => run(&top.render),
        Some(Command::Render(cli)) => run(cli),
        Some(Command::List { what }) => list(*what),
        Some(Command::Completions { shell }) => {
            let mut text = Vec::new();
            clap_complete::generate(*shell, &mut Top::command(), "marcher", &mut text);
            print_all(&text)
        }
        Some(Command::GpuCheck(args)) => gpu_check(args),
        Some(Command::Check { scene }) => check(scene),
        Some(Command::Merge { output, tiles }) => {
            output::check_output_path(output).and_then(|_| tiles::merge(output, tiles)).map(drop)
        }
        Some(Command::Watch(cli)) => watch::watch(cli),
        Some(Command::View(cli)) => view::view(cli),
        Some(Command::Man) => {
            let mut text = Vec::new();
            clap_mangen::Man::new(Top::command())
                .render(&mut text)
                .map_err(|source| Error::Io { path: "<manual page>".into(), source })
                .and_then(|()| print_all(&text))
        }
    };
    match done {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("marcher: error: {e}");
            ExitCode::from(if e.is_usage() { 2 } else { 1 })
        }
    }
}

/// `marcher check SCENE_FILE`: prints each problem with its source line on
/// stderr, or one line on stdout for a scene that loads.
fn check(path: &std::path::Path) -> Result<(), Error> {
    let name = path.display().to_string();
    let text =
        marcher::scene::files::read_text(path, marcher::scene::parse::MAX_INCLUDE_BYTES).map_err(|why| {
            marcher::scene::SceneError {
                file: name.clone(),
                span: marcher::scene::Span::default(),
                message: format!("cannot read the scene file: {why}"),
            }
        })?;
    let problems = match marcher::scene::parse_all(&text, &name) {
        // Parsed: the rest of loading may still refuse it (one problem).
        Ok(_) => match load_scene_with(&name, cache::default_dir().as_deref(), &[]) {
            Ok(scene) => {
                let mut nodes = 0;
                let mut stack = vec![&scene.scene.root];
                while let Some(n) = stack.pop() {
                    nodes += 1;
                    stack.extend(n.children());
                }
                println!(
                    "{name}: ok, {nodes} nodes, {} lights, {} materials",
                    scene.scene.lights.len(),
                    scene.scene.materials.len()
                );
                return Ok(());
            }
            Err(Error::Scene(e)) => vec![e],
            Err(e) => return Err(e),
        },
        Err(all) => all,
    };
    let mut sources = std::collections::HashMap::new();
    for p in &problems {
        let source = sources
            .entry(p.file.clone())
            .or_insert_with(|| std::fs::read_to_string(&p.file).unwrap_or_default());
        eprintln!("{}", p.snippet(source));
    }
    Err(Error::Scene(marcher::scene::SceneError {
        file: name,
        span: marcher::scene::Span::default(),
        message: format!("{} problem{} (above)", problems.len(), if problems.len() == 1 { "" } else { "s" }),
    }))
}

/// Writes `bytes` to stdout; a reader that stopped early (`| head`) is no error.
fn print_all(bytes: &[u8]) -> Result<(), Error> {
    use std::io::Write as _;
    match std::io::stdout().lock().write_all(bytes) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(Error::Io { path: "<stdout>".into(), source: e })
        }
        _ => Ok(()),
    }
}

/// `marcher list scenes|devices` (and the older `--list-scenes`, `--list-devices`).
fn list(what: Listing) -> Result<(), Error> {
    match what {
        Listing::Scenes => {
            for s in bundled_scenes() {
                let note = if s.kind == "glsl" { " [hand-written GLSL]" } else { "" };
                println!("{:<11} {}{note}", s.name, s.description);
            }
        }
        Listing::Devices => {
            let instance = Instance::new(&InstanceDesc::new())?;
            for d in list_devices(&instance)? {
                let note = d.unusable.map(|u| format!(" (unusable: {u})")).unwrap_or_default();
                println!("{} [{}, Vulkan {}]{note}", d.name, d.kind, d.api_version);
            }
        }
    }
    Ok(())
}

fn run(cli: &Cli) -> Result<(), Error> {
    let start = Instant::now();
    if cli.list_scenes {
        return list(Listing::Scenes);
    }
    if cli.list_devices {
        return list(Listing::Devices);
    }
    // Everything that can be checked without the GPU is checked first.
    let format = output::check_output_path(&cli.output)?;
    let scene = load_scene_with(&cli.scene, cache::default_dir().as_deref(), &cli.define)?;
    let settings = settings_from(cli, &scene, format)?;
    let renderer = new_renderer(cli)?;
    draw(cli, &renderer, &scene, &settings, format, start).map(drop)
}

/// The renderer on the device `cli` names.
fn new_renderer(cli: &Cli) -> Result<Renderer, Error> {
    new_renderer_with(cli, InstanceDesc::new())
}

/// [`new_renderer`] with the instance `instance` describes.
fn new_renderer_with(cli: &Cli, instance: InstanceDesc) -> Result<Renderer, Error> {
    Renderer::new(&RendererDesc {
        instance,
        device_name: cli.device.clone(),
        driver_specialization: cli.driver_specialization,
        staging_readback: cli.staging_readback,
    })
}

/// Renders what `cli` asks for (one image, a tile or a sequence), writes it and
/// prints its stats where asked; the last frame (none where the image took
/// several bands).
fn draw(
    cli: &Cli,
    renderer: &Renderer,
    scene: &marcher::render::CompiledScene,
    settings: &RenderSettings,
    format: output::Format,
    start: Instant,
) -> Result<Option<Frame>, Error> {
    if let Some(n) = cli.frame_count() {
        // Checked once before the first frame.
        settings.validate(renderer.device())?;
        return animate(cli, renderer, scene, settings, n, format).map(Some);
    }
    if cli.naive {
        settings.validate(renderer.device())?;
        // --stats is refused with --naive (clap): its fields describe the renderer's frame.
        let frame = renderer.render_naive(scene, settings, false)?.0;
        output::save(&frame, &cli.output)?;
        return Ok(Some(frame));
    }
    // Past the memory cap the image renders in bands, streamed to the file.
    let bands = tiles::bands(settings, renderer, marcher::render::FRAME_MEMORY_CAP)?;
    if bands.len() > 1 && (cli.stats || cli.error) {
        return Err(Error::BadSetting(format!(
            "a {}×{} image renders in {} bands past the memory cap, and --stats and --error need it in one piece",
            settings.width,
            settings.band().count,
            bands.len()
        )));
    }
    let text = match cli.tile() {
        Some(tile) => {
            let tile = tile?;
            let rows = settings.band();
            tiles::tile_text(&tiles::TileInfo {
                index: tile.index,
                count: tile.count,
                width: settings.width,
                height: settings.height,
                first_row: rows.first,
                rows: rows.count,
                render: tiles::render_key(scene, settings),
            })
        }
        None => Vec::new(),
    };
    let rendered = tiles::render_to_file(
        renderer,
        scene,
        settings,
        &cli.output,
        marcher::render::FRAME_MEMORY_CAP,
        &text,
    )?;
    let Some(frame) = rendered.frame else { return Ok(None) };
    if cli.stats || cli.error {
        let error = if cli.error {
            let dir = cache::default_dir().unwrap_or_else(std::env::temp_dir);
            let reference = marcher::reference::Reference::cached(&scene.scene, settings, &dir)?;
            Some(marcher::reference::compare(&frame, &reference))
        } else {
            None
        };
        print_stats(renderer, scene, settings, &frame, error, rendered.encode_ms, start)?;
    }
    Ok(Some(frame))
}

/// `marcher gpu-check`: makes the references or runs the check, prints its table.
fn gpu_check(args: &GpuCheckArgs) -> Result<(), Error> {
    use marcher::gpu_check::{self, CheckOptions};
    let mut opts = if args.quick { CheckOptions::quick() } else { CheckOptions::full() };
    if let Some(n) = args.rounds {
        opts.rounds = usize::from(n);
    }
    let refs = args.refs.clone().unwrap_or_else(|| {
        PathBuf::from(if args.quick { "target/gpu-check/refs-quick" } else { "target/gpu-check/refs" })
    });
    let mut log = |line: &str| eprintln!("gpu-check: {line}");
    let Some(out) = &args.out else {
        let m = gpu_check::prepare(&refs, &opts, &mut log)?;
        println!("{} references, {} bytes, in {}", m.scenes.len(), m.bytes, refs.display());
        return Ok(());
    };
    let summary = gpu_check::run(out, &refs, &opts, &mut log)?;
    print!("{}", gpu_check::table(&summary));
    if summary.passed {
        Ok(())
    } else {
        Err(Error::CheckFailed(format!(
            "{} (in {})",
            summary.failures.join("; "),
            out.join("summary.json").display()
        )))
    }
}

/// The render settings `cli` asks for, checked as far as they can be without a
/// device.
fn settings_from(
    cli: &Cli,
    scene: &marcher::render::CompiledScene,
    format: output::Format,
) -> Result<RenderSettings, Error> {
    let mut settings = RenderSettings::new(cli.size.0, cli.size.1);
    settings.time = cli.time;
    if !cli.time.is_finite() {
        return Err(Error::BadSetting(format!("--time {} must be finite", cli.time)));
    }
    if cli.eye.is_some()
        || cli.look_at.is_some()
        || cli.up.is_some()
        || cli.fov.is_some()
        || cli.plane_dist.is_some()
    {
        let base = scene.camera();
        let lens = match (cli.fov, cli.plane_dist) {
            (Some(f), _) => Lens::FovY(f),
            (None, Some(d)) => Lens::PlaneDist(d),
            (None, None) => base.lens,
        };
        let camera = Camera {
            origin: cli.eye.unwrap_or(base.origin),
            look_at: cli.look_at.unwrap_or(base.look_at),
            up: cli.up.unwrap_or(base.up),
            lens,
        };
        camera.basis()?;
        settings.camera = Some(camera);
    }
    settings.pipeline = cli.pipeline;
    settings.workgroup_order = cli.workgroup_order;
    settings.lanes = cli.lanes;
    settings.pixels_per_invocation = cli.pixels_per_invocation;
    settings.cone = cli.cone;
    settings.view = cli.view;
    format.check_view(cli.view)?;
    settings.tracer = cli.tracer;
    settings.fixed_step = cli.step;
    settings.normals = cli.normals;
    settings.shadows = cli.shadows;
    settings.ao = cli.ao;
    settings.shadow_refine = cli.shadow_refine;
    settings.samples = cli.samples;
    settings.fog = cli.fog;
    settings.slice_plane = cli.slice;
    settings.slice_spacing = cli.slice_spacing;
    settings.set_strategy(cli.strategy);
    settings.eps = cli.eps.unwrap_or(settings.eps);
    settings.max_steps = cli.max_steps.unwrap_or(settings.max_steps);
    settings.omega = cli.omega.unwrap_or(settings.omega);
    settings.max_dist = cli.max_dist.or(settings.max_dist);
    settings.skip = !cli.no_skip;
    settings.inline_bound_tests = cli.inline_bound_tests.map(|s| s == Switch::On);
    settings.fine_silhouettes = !cli.coarse_silhouettes;
    settings.skip_sky = !cli.no_skip_sky;
    // The per-pixel record only where something reads it: an EXR's data,
    // --stats and --error.
    settings.pixel_data = cli.stats || cli.error || format == output::Format::Exr;
    // A PNG's colour as the shader rounds it to sRGB 8-bit: a quarter of the
    // stores and the readback of linear float32.
    settings.srgb8 = format == output::Format::Png;
    if cli.error && (cli.frame_count().is_some() || cli.view != View::Shaded || cli.samples != 1) {
        return Err(Error::BadSetting(
            "--error compares one shaded frame with one sample per pixel against the reference".into(),
        ));
    }
    if let Some(n) = cli.frame_count() {
        if n == 0 || n > 100_000 {
            let flag = if cli.turntable.is_some() { "--turntable" } else { "--frames" };
            return Err(Error::BadSetting(format!("{flag} {n} must lie in 1..=100000")));
        }
        if !(cli.fps.is_finite() && cli.fps > 0.0) {
            return Err(Error::BadSetting(format!("--fps {} must be positive and finite", cli.fps)));
        }
        if frame_path(&cli.output, 0).is_none() {
            return Err(Error::BadSetting(format!(
                "{} needs a frame-number pattern in the output name, like out_%04d.png; got {}",
                if cli.turntable.is_some() { "--turntable" } else { "--frames" },
                cli.output.display()
            )));
        }
    }
    if let Some(n) = cli.frame_count() {
        cli.frames_to_render(n)?;
    }
    if let Some(tile) = cli.tile() {
        if format != output::Format::Png {
            return Err(Error::BadSetting(format!(
                "--tile writes PNG tiles for `marcher merge`; {} is not a .png",
                cli.output.display()
            )));
        }
        settings.rows = Some(tile?.rows(settings.height)?);
    }
    settings.check_values()?;
    Ok(settings)
}

/// Prints the `--stats` object of `frame`.
fn print_stats(
    renderer: &Renderer,
    scene: &marcher::render::CompiledScene,
    settings: &RenderSettings,
    frame: &Frame,
    error: Option<marcher::reference::ErrorReport>,
    encode_ms: f64,
    start: Instant,
) -> Result<(), Error> {
    let t = frame.timings;
    let (skips, coherent_skips) = frame.skips();
    let stats = Stats {
        scene: scene.name.clone(),
        width: frame.width,
        height: frame.height,
        device: renderer.device().info().name.clone(),
        device_kind: renderer.device().info().kind,
        pipeline: settings.pipeline,
        workgroup_order: (settings.pipeline == PipelineKind::Compute)
            .then(|| renderer.workgroup_order(settings)),
        lanes: (settings.pipeline == PipelineKind::Compute).then_some(settings.lanes),
        pixels_per_invocation: frame.pixels_per_invocation,
        view: frame.view,
        tracer: settings.tracer,
        strategy: settings.strategy,
        eps: settings.eps,
        omega: settings.omega,
        max_dist: settings.far(&scene.scene),
        shader_cache: scene.cache.as_str(),
        timings_ms: TimingsMs {
            init: renderer.init_ms(),
            compile: t.compile,
            pipeline: t.pipeline,
            dispatch: t.dispatch,
            readback: t.readback,
            encode: encode_ms,
            total: start.elapsed().as_secs_f64() * 1e3,
        },
        steps: frame.step_stats(),
        map_evals: frame.map_evals(),
        skip: settings.skip,
        inline_bound_tests: settings.inline_bound_tests_on(renderer.device().info().is_cpu()),
        cone: settings.cone,
        fine_silhouettes: settings.fine_silhouettes,
        sky_rows: frame.sky_rows,
        primitive_evals: frame.primitive_evals(),
        bound_tests: frame.bound_tests(),
        skips,
        coherent_skips,
        capped: frame.capped(),
        max_steps: frame.max_steps,
        error,
    };
    let json = serde_json::to_string_pretty(&stats)
        .map_err(|e| Error::BadSetting(format!("cannot serialise stats: {e}")))?;
    println!("{json}");
    Ok(())
}

/// Renders frames 0..n at times T + i / fps (a turntable's camera turned i / n), with a progress bar on stderr; the
/// pipeline is built by the first frame and reused by the rest.
fn animate(
    cli: &Cli,
    renderer: &Renderer,
    scene: &marcher::render::CompiledScene,
    settings: &RenderSettings,
    n: u32,
    format: output::Format,
) -> Result<Frame, Error> {
    let frames = cli.frames_to_render(n)?;
    let bar = indicatif::ProgressBar::new(u64::from(frames.end - frames.start));
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} frames, {elapsed} ({eta} left)")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut last = None;
    for i in frames {
        #[allow(clippy::cast_precision_loss)]
        let time = cli.time + i as f32 / cli.fps;
        let camera = match cli.turntable {
            Some(n) => {
                Some(settings.camera.unwrap_or_else(|| scene.camera()).orbit(f64::from(i) / f64::from(n)))
            }
            None => settings.camera,
        };
        let frame = renderer.render(scene, &RenderSettings { time, camera, ..settings.clone() })?;
        let path = frame_path(&cli.output, i).unwrap_or_else(|| cli.output.clone());
        output::write_atomic(&path, &output::encode(&frame, format, &path)?)?;
        bar.inc(1);
        last = Some(frame);
    }
    bar.finish_and_clear();
    let last = last.ok_or_else(|| Error::BadSetting("a sequence of no frames".into()))?;
    if cli.stats {
        println!("{{\"frames\": {n}, \"last_frame_dispatch_ms\": {}}}", last.timings.dispatch);
    }
    Ok(last)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_paths_fill_the_pattern() {
        let p = |s: &str, i| frame_path(std::path::Path::new(s), i).map(|p| p.display().to_string());
        assert_eq!(p("out_%04d.png", 7).as_deref(), Some("out_0007.png"));
        assert_eq!(p("dir/f%d.png", 12).as_deref(), Some("dir/f12.png"));
        assert_eq!(p("plain.png", 1), None);
        assert_eq!(p("bad_%xd.png", 1), None);
    }
}
