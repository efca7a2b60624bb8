//! A scene built in Rust: printed as scene text, compiled to SPIR-V at run time
//! (cached), and rendered.
//!
//! `cargo run --release --example builder_scene -- [OUT.png]` (default `builder.png`).

use glam::{vec3, Vec3};
use marcher::render::{cache, CompiledScene, RenderSettings, Renderer, RendererDesc};
use marcher::scene::builder::{cube, ground, sphere, torus};
use marcher::scene::{Expr, Scene};

fn main() -> Result<(), marcher::Error> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "builder.png".into());
    let shape = sphere(1.0)
        .translate(vec3(0.0, 1.2, 0.0))
        .smooth_union(cube(Vec3::splat(0.7)).translate(vec3(1.2, 0.7, 0.0)), 0.3)
        .union(torus(0.8, 0.2).rotate(Vec3::X, Expr::time()).translate(vec3(-2.0, 1.0, 0.0)))
        .material("red")
        .union(ground());
    let scene = Scene::new(shape).with_material("red", [0.8, 0.15, 0.1], 0.4).with_camera(
        [0.0, 3.0, 7.0],
        [0.0, 0.8, 0.0],
        45.0,
    );
    println!("{}", marcher::scene::to_text(&scene));
    let compiled = CompiledScene::from_scene(scene, "builder", "<builder>", cache::default_dir().as_deref())?;
    let renderer = Renderer::new(&RendererDesc::default())?;
    let frame = renderer.render(&compiled, &RenderSettings { time: 0.6, ..RenderSettings::new(640, 360) })?;
    marcher::output::save(&frame, out.as_ref())?;
    println!("wrote {out} (shader cache: {})", compiled.cache.as_str());
    Ok(())
}
