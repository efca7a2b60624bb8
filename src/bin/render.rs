//! `render`: draws a scene with the Vulkan compute sphere tracer and writes an image.
//!
//! Exit codes: 0 success, 1 the system failed (no Vulkan, a driver error, a write
//! error), 2 a bad request (arguments, size, device name, scene name).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use glam::DVec3;
use marcher::output::{self, Stats, TimingsMs};
use marcher::render::{
    bundled_scenes, cache, load_scene, Camera, Lens, RenderSettings, Renderer, RendererDesc, DEFAULT_SCENE,
};
use marcher::vk::{list_devices, Instance, InstanceDesc};
use marcher::Error;

/// Render a signed-distance-field scene by sphere tracing on the GPU (Vulkan compute).
#[derive(Debug, Parser)]
#[command(name = "render", version, about, long_about = None)]
struct Cli {
    /// A bundled scene (see --list-scenes) or a scene file.
    #[arg(default_value = DEFAULT_SCENE)]
    scene: String,
    /// Output image; the extension picks the format (.png).
    #[arg(short, long, default_value = "render.png")]
    output: PathBuf,
    /// Image size as WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = parse_size, allow_hyphen_values = true)]
    size: (u32, u32),
    /// Use the first Vulkan device whose name contains NAME (any case).
    #[arg(long, value_name = "NAME")]
    device: Option<String>,
    /// List the Vulkan devices, best first, and exit.
    #[arg(long)]
    list_devices: bool,
    /// List the bundled scenes and exit.
    #[arg(long)]
    list_scenes: bool,
    /// Print timings and step counts as one JSON object on stdout.
    #[arg(long)]
    stats: bool,
    /// The lecture's time, in seconds: time-dependent transforms are evaluated at it.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    time: f32,
    /// Camera position X,Y,Z (default: the scene's).
    #[arg(long, value_parser = parse_vec3, allow_negative_numbers = true)]
    eye: Option<DVec3>,
    /// Point the camera looks at, X,Y,Z (default: the scene's).
    #[arg(long, value_parser = parse_vec3, allow_negative_numbers = true)]
    look_at: Option<DVec3>,
    /// Camera up vector X,Y,Z (default: the scene's).
    #[arg(long, value_parser = parse_vec3, allow_negative_numbers = true)]
    up: Option<DVec3>,
    /// Vertical field of view in degrees (default: the scene's).
    #[arg(long)]
    fov: Option<f64>,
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
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            // One line: clap's first, which names the argument and the problem.
            let text = e.render().to_string();
            let line = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("bad arguments");
            eprintln!("render: {}", line.trim_start_matches("error: "));
            return ExitCode::from(2);
        }
        Err(e) => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
    };
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("render: error: {e}");
            ExitCode::from(if e.is_usage() { 2 } else { 1 })
        }
    }
}

fn run(cli: &Cli) -> Result<(), Error> {
    let start = Instant::now();
    if cli.list_scenes {
        for s in bundled_scenes() {
            let note = if s.kind == "glsl" { " [hand-written GLSL]" } else { "" };
            println!("{:<11} {}{note}", s.name, s.description);
        }
        return Ok(());
    }
    if cli.list_devices {
        let instance = Instance::new(&InstanceDesc::new())?;
        for d in list_devices(&instance)? {
            let note = d.unusable.map(|u| format!(" (unusable: {u})")).unwrap_or_default();
            println!("{} [{}, Vulkan {}]{note}", d.name, d.kind, d.api_version);
        }
        return Ok(());
    }
    // Everything that can be checked without the GPU is checked first.
    let format = output::check_output_path(&cli.output)?;
    let scene = load_scene(&cli.scene, cache::default_dir().as_deref())?;
    let mut settings = RenderSettings::new(cli.size.0, cli.size.1);
    settings.time = cli.time;
    if !cli.time.is_finite() {
        return Err(Error::BadSetting(format!("--time {} must be finite", cli.time)));
    }
    if cli.eye.is_some() || cli.look_at.is_some() || cli.up.is_some() || cli.fov.is_some() {
        let base = scene.camera();
        let camera = Camera {
            origin: cli.eye.unwrap_or(base.origin),
            look_at: cli.look_at.unwrap_or(base.look_at),
            up: cli.up.unwrap_or(base.up),
            lens: cli.fov.map_or(base.lens, Lens::FovY),
        };
        camera.basis()?;
        settings.camera = Some(camera);
    }

    let renderer =
        Renderer::new(&RendererDesc { instance: InstanceDesc::new(), device_name: cli.device.clone() })?;
    let frame = renderer.render(&scene, &settings)?;
    let encode_start = Instant::now();
    let bytes = output::encode(&frame, format, &cli.output)?;
    output::write_atomic(&cli.output, &bytes)?;
    let encode_ms = encode_start.elapsed().as_secs_f64() * 1e3;
    if cli.stats {
        let t = frame.timings;
        let stats = Stats {
            scene: scene.name.clone(),
            width: frame.width,
            height: frame.height,
            device: renderer.device().info().name.clone(),
            pipeline: "compute",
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
            capped: frame.capped(),
            max_steps: frame.max_steps,
        };
        let json = serde_json::to_string_pretty(&stats)
            .map_err(|e| Error::BadSetting(format!("cannot serialise stats: {e}")))?;
        println!("{json}");
    }
    Ok(())
}
