//! The scene on the CPU, no GPU needed: parse a scene file's text, lower it,
//! evaluate its distance and material in f64, and march one ray with the
//! lecture's loop.
//!
//! `cargo run --release --example cpu_eval`

use glam::DVec3;
use marcher::scene::{eval, lower, parse};

// The first material is the default, for nodes that name none: the floor's.
const TEXT: &str = "
material name=floor color=(0.6, 0.6, 0.6)
material name=red color=(0.8, 0.1, 0.1)
union {
    plane normal=(0, 1, 0)
    translate by=(0, 1, 0) { sphere radius=1 material=red }
}
";

fn main() -> Result<(), marcher::scene::SceneError> {
    let scene = parse(TEXT, "<cpu_eval>")?;
    let lowered = lower(&scene, 0.0, "<cpu_eval>")?;
    for p in [DVec3::new(0.0, 1.0, 0.0), DVec3::new(0.0, 3.0, 0.0), DVec3::new(3.0, 0.5, 0.0)] {
        let (d, m) = eval::eval(&lowered.root, p);
        let name = scene.materials.get(m as usize).map_or("?", |m| m.name.as_str());
        println!("d({p}) = {d:+.6}, material {name}");
    }
    // The lecture's loop along a ray from (0, 1, 5) towards the sphere.
    let (ro, rd) = (DVec3::new(0.0, 1.0, 5.0), DVec3::new(0.0, 0.0, -1.0));
    let mut t = 0.0;
    for step in 0..128 {
        let d = eval::distance(&lowered.root, ro + rd * t);
        if d.abs() < 1e-6 {
            println!("hit at t = {t:.6} after {step} steps (the sphere's front is at t = 4)");
            return Ok(());
        }
        t += d;
    }
    println!("no hit within 128 steps");
    Ok(())
}
