//! Renders a bundled scene to a PNG and prints what the frame cost.
//!
//! `cargo run --release --example render_bundled -- [SCENE] [OUT.png]`
//! (default `lecture`, `lecture.png`).

use marcher::render::{CompiledScene, RenderSettings, Renderer, RendererDesc};

fn main() -> Result<(), marcher::Error> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "lecture".into());
    let out = args.next().unwrap_or_else(|| format!("{name}.png"));
    let renderer = Renderer::new(&RendererDesc::default())?;
    let scene = CompiledScene::bundled(&name)?;
    let frame = renderer.render(&scene, &RenderSettings::new(640, 360))?;
    marcher::output::save(&frame, out.as_ref())?;
    let evals = frame.map_evals();
    println!(
        "{out}: {}×{} on {}, dispatch {:.1} ms, {} map() evaluations ({} for camera rays)",
        frame.width,
        frame.height,
        renderer.device().info().name,
        frame.timings.dispatch,
        evals.total,
        evals.primary
    );
    Ok(())
}
