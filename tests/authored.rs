//! `glsl` nodes: the author's distance function spliced into the generated
//! code, checked against its declared box and Lipschitz factor before the
//! first frame; every refusal at file:line:col.

#![allow(clippy::expect_used)] // tests may panic on setup failure

use marcher::render::{CompiledScene, RenderSettings};
use marcher::testing::{validated, TempDir};

const BALL: &str =
    "// A ball of radius 1, as sd_sphere is.\nfloat sd_ball(vec3 p) {\n    return length(p) - 1.0;\n}\n";

fn scene_with(dir: &TempDir, name: &str, node: &str) -> std::path::PathBuf {
    let text = format!(
        "camera eye=(0, 2, 5) look_at=(0, 0.5, 0)\nlight position=(4, 7, 5)\nunion {{\n    plane normal=(0, 1, 0)\n    \
         translate by=(0, 1, 0) {{ {node} }}\n}}\n"
    );
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    path
}

#[test]
fn a_glsl_node_reads_its_file_checks_its_fields_and_round_trips() {
    let dir = TempDir::new("authored-parse");
    std::fs::write(dir.join("ball.glsl"), BALL).expect("write");
    let ok = scene_with(
        &dir,
        "ok.scene",
        "glsl file=\"ball.glsl\" function=sd_ball bounds=(-1, -1, -1, 1, 1, 1) lipschitz=1",
    );
    let name = ok.display().to_string();
    let scene = marcher::scene::parse(&std::fs::read_to_string(&ok).expect("read"), &name).expect("parse");
    let again = marcher::scene::parse(&marcher::scene::to_text(&scene), &name).expect("to_text parses");
    assert_eq!(again, scene, "to_text round-trips a glsl node");
    // Each problem at the value it names (or the node, at column 30 of line 5).
    for (node, value, words) in [
        (
            "glsl file=\"none.glsl\" function=sd_ball bounds=(-1, -1, -1, 1, 1, 1) lipschitz=1",
            "\"none",
            "cannot read",
        ),
        (
            "glsl file=\"ball.glsl\" function=sd_bal bounds=(-1, -1, -1, 1, 1, 1) lipschitz=1",
            "sd_bal",
            "defines no function `float sd_bal(vec3 p)`",
        ),
        (
            "glsl file=\"ball.glsl\" function=sd_ball bounds=(1, -1, -1, 1, 1, 1) lipschitz=1",
            "(1,",
            "min x 1 is not below max 1",
        ),
        (
            "glsl file=\"ball.glsl\" function=sd_ball bounds=(-1, -1, -1, 1, 1) lipschitz=1",
            "(-1",
            "bounds needs 6 components",
        ),
        (
            "glsl file=\"ball.glsl\" function=sd_ball bounds=(-1, -1, -1, 1, 1, 1) lipschitz=0",
            "0",
            "lipschitz must be > 0",
        ),
        (
            "glsl function=sd_ball bounds=(-1, -1, -1, 1, 1, 1) lipschitz=1",
            "glsl",
            "needs the field \"file\"",
        ),
    ] {
        let at = format!("5:{}", 30 + node.rfind(value).expect("in the node"));
        let path = scene_with(&dir, "bad.scene", node);
        let n = path.display().to_string();
        let e = marcher::scene::parse(&std::fs::read_to_string(&path).expect("read"), &n)
            .expect_err(node)
            .to_string();
        assert!(e.starts_with(&format!("{n}:{at}: ")) && e.contains(words), "{node}: {e}");
    }
}

#[test]
fn a_glsl_ball_renders_the_built_in_sphere_bit_for_bit_and_false_claims_are_refused() {
    let Some(ctx) = validated() else { return };
    let dir = TempDir::new("authored-render");
    let write = |name: &str, text: &str| std::fs::write(dir.join(name), text).expect("write");
    write("ball.glsl", BALL);
    write("steep.glsl", "float sd_steep(vec3 p) {\n    return 2.0 * (length(p) - 1.0);\n}\n");
    write("typo.glsl", "float sd_ball(vec3 p) {\n    return lenth(p) - 1.0;\n}\n");
    let load = |path: &std::path::Path| CompiledScene::from_file(path, None);
    // The same threshold for both: a GLSL field's bound is its author's claim,
    // so it keeps the coarse one where the sphere's exact field takes the finer.
    let settings = RenderSettings { fine_silhouettes: false, ..RenderSettings::new(96, 54) };
    let authored = scene_with(
        &dir,
        "a.scene",
        "glsl file=\"ball.glsl\" function=sd_ball bounds=(-1, -1, -1, 1, 1, 1) lipschitz=1",
    );
    let built_in = scene_with(&dir, "b.scene", "sphere radius=1");
    let a_scene = load(&authored).expect("load");
    assert!(a_scene.read_files().contains(&dir.join("ball.glsl")), "a watch of it watches the GLSL file");
    let a = ctx.renderer().render(&a_scene, &settings).expect("render");
    let b = ctx.renderer().render(&load(&built_in).expect("load"), &settings).expect("render");
    assert!(a.color == b.color, "the GLSL ball differs from sd_sphere");
    let refused = |node: &str, words: &str| {
        let path = scene_with(&dir, "c.scene", node);
        let e = load(&path).and_then(|s| ctx.renderer().render(&s, &settings)).expect_err(node);
        assert!(matches!(e, marcher::Error::Scene(_)) && e.is_usage(), "{node}: {e:?}");
        let e = e.to_string();
        assert!(e.contains(words), "{node}: {e}");
        e
    };
    let e = refused(
        "glsl file=\"typo.glsl\" function=sd_ball bounds=(-1, -1, -1, 1, 1, 1) lipschitz=1",
        "does not compile: 'lenth'",
    );
    assert!(e.starts_with(&format!("{}:2:1: ", dir.join("typo.glsl").display())), "{e}");
    refused(
        "glsl file=\"steep.glsl\" function=sd_steep bounds=(-1, -1, -1, 1, 1, 1) lipschitz=1",
        "more than its lipschitz=1 allows",
    );
    refused(
        "glsl file=\"ball.glsl\" function=sd_ball bounds=(-0.9, -0.9, -0.9, 0.9, 0.9, 0.9) lipschitz=1",
        "outside its bounds",
    );
    // The same function with its true factor passes; the f64 reference cannot evaluate it.
    let fair = scene_with(
        &dir,
        "d.scene",
        "glsl file=\"steep.glsl\" function=sd_steep bounds=(-1, -1, -1, 1, 1, 1) lipschitz=2",
    );
    let fair = load(&fair).expect("load");
    ctx.renderer().render(&fair, &settings).expect("a true factor passes");
    let e = marcher::reference::Reference::render(&fair.scene, &settings).expect_err("no f64 twin");
    assert!(e.to_string().contains("cannot evaluate a glsl node"), "{e}");
}
