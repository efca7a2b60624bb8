//! The fuzz targets' seeds and every input a fuzzer found to fail (kept under
//! fuzz/regressions/ once fixed) run through the same checks as the targets
//! (`marcher::testing::fuzz`), so a fixed crash stays fixed without a fuzzer.

use std::path::Path;

fn inputs(target: &str) -> Vec<(String, Vec<u8>)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut out = Vec::new();
    for kind in ["seeds", "regressions"] {
        let Ok(entries) = std::fs::read_dir(root.join(kind).join(target)) else { continue };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.file_name().is_some_and(|n| n != ".gitkeep") {
                let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                out.push((path.display().to_string(), bytes));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn scene_inputs_pass_the_scene_target() {
    let inputs = inputs("scene");
    assert!(inputs.len() >= 11, "the bundled scenes are seeds: {}", inputs.len());
    for (name, bytes) in &inputs {
        if name.contains("/seeds/") {
            let text = std::str::from_utf8(bytes).expect("a seed is text");
            marcher::scene::parse(text, name).unwrap_or_else(|e| panic!("a seed parses: {e}"));
        }
        marcher::testing::fuzz::scene_text(bytes);
    }
}

#[test]
fn height_map_inputs_pass_the_height_map_target() {
    let inputs = inputs("height_map");
    assert!(inputs.iter().any(|(n, _)| n.ends_with("terrain.png")), "docs/terrain.png is a seed");
    for (name, bytes) in &inputs {
        if name.contains("/seeds/") {
            marcher::render::heights::decode_height_map(bytes)
                .unwrap_or_else(|e| panic!("{name} decodes: {e}"));
        }
        marcher::testing::fuzz::height_map(bytes);
    }
}
