//! Compiles every entry shader under glsl/ to SPIR-V at build time and embeds it.
//!
//! An entry that includes "scene.glsl" is compiled once per scene under
//! glsl/scenes/ (the scene's map() and albedo() spliced in); any other entry once.
//! Writes OUT_DIR/shaders.rs, which src/shaders.rs includes.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::{env, fs};

#[path = "src/glsl.rs"]
mod glsl;

fn main() {
    if let Err(message) = run() {
        // Cargo prints a failing build script's stderr: file, line and message.
        eprintln!("{message}");
        std::process::exit(1);
    }
}

fn sorted_files(dir: &Path, keep: impl Fn(&Path) -> bool) -> Result<Vec<PathBuf>, String> {
    let entries = fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut files: Vec<PathBuf> =
        entries.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.is_file() && keep(p)).collect();
    files.sort();
    Ok(files)
}

fn read(path: &Path) -> Result<String, String> {
    println!("cargo:rerun-if-changed={}", path.display());
    fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))
}

fn run() -> Result<(), String> {
    let root = PathBuf::from(env::var("CARGO_MANIFEST_DIR").map_err(|e| e.to_string())?);
    let out = PathBuf::from(env::var("OUT_DIR").map_err(|e| e.to_string())?);
    let glsl_dir = root.join("glsl");
    let include_dir = glsl_dir.join("include");
    let scene_dir = glsl_dir.join("scenes");
    println!("cargo:rerun-if-changed={}", glsl_dir.display());
    println!("cargo:rerun-if-changed={}", include_dir.display());
    println!("cargo:rerun-if-changed={}", scene_dir.display());
    println!("cargo:rerun-if-changed=src/glsl.rs");

    let is_glsl = |p: &Path| p.extension().is_some_and(|e| e == "glsl");
    let mut includes = BTreeMap::new();
    for path in sorted_files(&include_dir, is_glsl)? {
        let name = path.file_name().unwrap_or_default().to_string_lossy().into_owned();
        includes.insert(name, (path.clone(), read(&path)?));
    }
    let mut scenes = BTreeMap::new();
    for path in sorted_files(&scene_dir, is_glsl)? {
        let name = path.file_stem().unwrap_or_default().to_string_lossy().into_owned();
        scenes.insert(name, (path.clone(), read(&path)?));
    }
    let entries = sorted_files(&glsl_dir, |p| {
        p.extension().and_then(|e| e.to_str()).and_then(glsl::Stage::from_extension).is_some()
    })?;

    let relative = |p: &Path| p.strip_prefix(&root).unwrap_or(p).display().to_string();
    let mut table = String::from(
        "/// Every shader compiled at build time: (entry file, scene or \"\", SPIR-V bytes).\n\
         pub static EMBEDDED: &[(&str, &str, &[u8])] = &[\n",
    );
    for entry in &entries {
        let file_name = entry.file_name().unwrap_or_default().to_string_lossy().into_owned();
        let ext = entry.extension().and_then(|e| e.to_str()).unwrap_or_default();
        let stage = glsl::Stage::from_extension(ext).ok_or("unreachable stage")?;
        let source = read(entry)?;
        let compile = |scene: Option<&(PathBuf, String)>| {
            let resolve = |name: &str| {
                if name == glsl::SCENE_INCLUDE {
                    return scene.map(|(path, text)| (relative(path), text.clone()));
                }
                includes.get(name).map(|(path, text)| (relative(path), text.clone()))
            };
            glsl::compile(&relative(entry), &source, stage, &resolve)
                .map_err(|message| format!("GLSL error in {}:\n{message}", relative(entry)))
        };
        let mut emit = |scene: &str, words: &[u32]| -> Result<(), String> {
            let spv = out.join(format!("{file_name}.{scene}.spv"));
            let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
            fs::write(&spv, bytes).map_err(|e| format!("{}: {e}", spv.display()))?;
            writeln!(table, "    ({file_name:?}, {scene:?}, include_bytes!({:?})),", spv.display())
                .map_err(|e| e.to_string())
        };
        // Compile with the first scene bound; if the entry never asked for it, it
        // is scene-independent and this one module serves.
        let first = scenes.values().next();
        let compiled = compile(first)?;
        let uses_scene = first.is_some_and(|(p, _)| compiled.includes.contains(&relative(p)));
        if !uses_scene {
            emit("", &compiled.words)?;
            continue;
        }
        for (i, (scene, file)) in scenes.iter().enumerate() {
            let words = if i == 0 { compiled.words.clone() } else { compile(Some(file))?.words };
            emit(scene, &words)?;
        }
    }
    table.push_str("];\n\n/// The shared GLSL includes, for compiling scene code at run time.\n");
    table.push_str("pub static INCLUDES: &[(&str, &str)] = &[\n");
    for (name, (path, _)) in &includes {
        writeln!(table, "    ({name:?}, include_str!({:?})),", path.display()).map_err(|e| e.to_string())?;
    }
    table.push_str("];\n");
    let dest = out.join("shaders.rs");
    fs::write(&dest, table).map_err(|e| format!("{}: {e}", dest.display()))
}
