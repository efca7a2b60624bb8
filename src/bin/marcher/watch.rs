//! `marcher watch SCENE …`: renders a scene file, then again whenever it, a
//! file it includes or a height map it reads changes. A broken edit prints its error and keeps the
//! last good image; only a Vulkan failure ends the loop.

use std::path::PathBuf;
use std::time::Instant;

use marcher::output;
use marcher::render::{cache, load_scene_with, Renderer};
use marcher::watch::{FileWatch, QUIET};
use marcher::Error;

use super::{draw, new_renderer, settings_from, Cli};

/// Watches `cli.scene` and renders it as `marcher render` would on every change.
pub(crate) fn watch(cli: &Cli) -> Result<(), Error> {
    let path = PathBuf::from(&cli.scene);
    if !path.is_file() {
        return Err(Error::BadSetting(format!(
            "marcher watch needs a scene file, and {} is none{}",
            cli.scene,
            if marcher::render::bundled_scenes().iter().any(|s| s.name == cli.scene) {
                " (it is a bundled scene, which never changes: render it with `marcher render`)"
            } else {
                ""
            }
        )));
    }
    let format = output::check_output_path(&cli.output)?;
    let renderer = new_renderer(cli)?;
    let mut watch = FileWatch::new()?;
    let mut files = vec![path];
    // Watched before the first render, so a change made while it runs is seen.
    watch.set_files(&files)?;
    loop {
        match render_once(cli, &renderer, format, &mut files) {
            Ok(line) => println!("{line}"),
            Err(e @ Error::Vk(_)) => return Err(e),
            Err(e) => eprintln!("marcher: error: {e}"),
        }
        watch.set_files(&files)?;
        watch.wait(QUIET)?;
    }
}

/// One render of the scene file and its line; `files` becomes the scene file
/// and the files it reads (includes, height maps).
fn render_once(
    cli: &Cli,
    renderer: &Renderer,
    format: output::Format,
    files: &mut Vec<PathBuf>,
) -> Result<String, Error> {
    let start = Instant::now();
    let scene = load_scene_with(&cli.scene, cache::default_dir().as_deref(), &cli.define)?;
    files.truncate(1);
    files.extend(scene.read_files());
    let mut settings = settings_from(cli, &scene, format)?;
    settings.pixel_data = true; // the evaluation count of the render's line
    let ms = |start: Instant| start.elapsed().as_secs_f64() * 1e3;
    let Some(frame) = draw(cli, renderer, &scene, &settings, format, start)? else {
        return Ok(format!(
            "{}: {}x{} in bands past the memory cap, in {:.0} ms → {}",
            cli.scene,
            settings.width,
            settings.height,
            ms(start),
            cli.output.display()
        ));
    };
    let (frames, evals) = match cli.frame_count() {
        Some(n) => (format!("{n} frames of "), "map() evaluations in the last"),
        None => (String::new(), "map() evaluations"),
    };
    Ok(format!(
        "{}: {frames}{}x{} in {:.0} ms, {} {evals} → {}",
        cli.scene,
        frame.width,
        frame.height,
        ms(start),
        frame.map_evals().total,
        cli.output.display()
    ))
}
