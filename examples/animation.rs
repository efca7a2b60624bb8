//! An animation: the `transform` scene's time-dependent transforms at 24
//! frames a second, written as numbered PNGs. The pipeline is built by the
//! first frame and reused by the rest; only the uniforms change.
//!
//! `cargo run --release --example animation -- [FRAMES] [DIR]` (default 24, `frames/`).
//! `ffmpeg -framerate 24 -i frames/frame_%03d.png anim.mp4` makes a video of them.

use marcher::render::{CompiledScene, RenderSettings, Renderer, RendererDesc};

fn main() -> Result<(), marcher::Error> {
    let mut args = std::env::args().skip(1);
    let frames: u32 = args.next().and_then(|n| n.parse().ok()).unwrap_or(24);
    let dir = std::path::PathBuf::from(args.next().unwrap_or_else(|| "frames".into()));
    std::fs::create_dir_all(&dir).map_err(|source| marcher::Error::Io { path: dir.clone(), source })?;
    let renderer = Renderer::new(&RendererDesc::default())?;
    let scene = CompiledScene::bundled("transform")?;
    for i in 0..frames {
        #[allow(clippy::cast_precision_loss)]
        let time = i as f32 / 24.0;
        let frame = renderer.render(&scene, &RenderSettings { time, ..RenderSettings::new(320, 180) })?;
        marcher::output::save(&frame, &dir.join(format!("frame_{i:03}.png")))?;
        println!("frame {i} at t = {time:.3}: dispatch {:.1} ms", frame.timings.dispatch);
    }
    Ok(())
}
