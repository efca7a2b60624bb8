//! Compiles every entry shader under glsl/ to SPIR-V at build time and embeds it.
//!
//! Bundled scenes come in two kinds: data (scenes/NAME.scene, turned into GLSL by
//! the same generator the library uses, src/scene/) and hand-written GLSL
//! (glsl/scenes/NAME.glsl, with its camera and lights in glsl/scenes/NAME.scene).
//! An entry that includes "scene.glsl" is compiled once per scene; any other
//! entry once. Writes OUT_DIR/shaders.rs, which src/shaders.rs includes.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::{env, fs};

#[allow(dead_code)]
#[path = "src/contract.rs"]
mod contract;
#[path = "src/glsl.rs"]
mod glsl;
#[allow(dead_code, unused_imports)]
#[path = "src/scene/mod.rs"]
mod scene;

fn main() {
    if let Err(message) = run() {
        // Cargo prints a failing build script's stderr: file, line and message.
        eprintln!("{message}");
        std::process::exit(1);
    }
}

fn sorted_files(dir: &Path, ext: &[&str]) -> Result<Vec<PathBuf>, String> {
    let entries = fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_file() && p.extension().and_then(|e| e.to_str()).is_some_and(|e| ext.contains(&e)))
        .collect();
    files.sort();
    Ok(files)
}

fn read(path: &Path) -> Result<String, String> {
    println!("cargo:rerun-if-changed={}", path.display());
    fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))
}

fn stem(p: &Path) -> String {
    p.file_stem().unwrap_or_default().to_string_lossy().into_owned()
}

/// A bundled scene: its GLSL (the "scene.glsl" include) and the scene file
/// giving its camera, lights and materials.
struct Bundled {
    kind: &'static str,
    glsl_name: String,
    glsl: String,
    scene_path: PathBuf,
}

/// The entries whose calls are inlined here (`inline_calls`): the renderer's own
/// pipelines, whose creation every process waits for. The naive baseline stays
/// as a user would compile it.
const INLINED: &[&str] = &["render.comp", "render.frag", "cone.comp"];

/// spirv-opt's inliner and the clean-up after it, without `--merge-return`
/// (which wraps a function with an early return in a loop, and that loop costs
/// llvmpipe more than the call it saves: such functions are left to the driver).
const INLINE_PASSES: &[&str] = &[
    "--inline-entry-points-exhaustive",
    "--eliminate-dead-functions",
    "--eliminate-local-single-block",
    "--eliminate-local-single-store",
    "--ssa-rewrite",
    "--eliminate-dead-code-aggressive",
];

/// Runs `INLINE_PASSES` over each module in `paths`, in place, a few at a time.
/// lavapipe inlines every call when it creates a pipeline, and then optimises
/// each copy: done once here, that saves about two fifths of the renderer's
/// pipeline creation, and the code the driver compiles is no slower
/// (docs/performance.md). Without spirv-opt the modules stay as compiled, with
/// a warning: the same frames, a slower pipeline creation.
fn inline_calls(paths: &[PathBuf]) -> Result<(), String> {
    if std::process::Command::new("spirv-opt").arg("--version").output().is_err() {
        println!(
            "cargo:warning=spirv-opt not found (Debian/Ubuntu package spirv-tools, which .ci/install \
             installs): the renderer's SPIR-V is not inlined, so its pipeline creation is slower"
        );
        return Ok(());
    }
    let width = std::thread::available_parallelism().map_or(2, std::num::NonZeroUsize::get);
    for chunk in paths.chunks(width) {
        let children = chunk
            .iter()
            .map(|path| {
                std::process::Command::new("spirv-opt")
                    .arg("--target-env=vulkan1.3")
                    .args(INLINE_PASSES)
                    .arg(path)
                    .arg("-o")
                    .arg(path)
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .map_err(|e| format!("spirv-opt: {e}"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        for (child, path) in children.into_iter().zip(chunk) {
            // Its stderr lists the functions it leaves uninlined: shown only on failure.
            let output = child.wait_with_output().map_err(|e| format!("spirv-opt: {e}"))?;
            if !output.status.success() {
                return Err(format!(
                    "spirv-opt failed on {}:\n{}",
                    path.display(),
                    String::from_utf8_lossy(&output.stderr)
                ));
            }
        }
    }
    Ok(())
}

fn run() -> Result<(), String> {
    let root = PathBuf::from(env::var("CARGO_MANIFEST_DIR").map_err(|e| e.to_string())?);
    let out = PathBuf::from(env::var("OUT_DIR").map_err(|e| e.to_string())?);
    let glsl_dir = root.join("glsl");
    let include_dir = glsl_dir.join("include");
    let glsl_scene_dir = glsl_dir.join("scenes");
    let scene_dir = root.join("scenes");
    for d in [&glsl_dir, &include_dir, &glsl_scene_dir, &scene_dir] {
        println!("cargo:rerun-if-changed={}", d.display());
    }
    println!("cargo:rerun-if-changed=src/glsl.rs");
    println!("cargo:rerun-if-changed=src/scene");
    println!("cargo:rerun-if-changed=src/contract.rs");
    let relative = |p: &Path| p.strip_prefix(&root).unwrap_or(p).display().to_string();

    let mut includes = BTreeMap::new();
    for path in sorted_files(&include_dir, &["glsl"])? {
        let name = path.file_name().unwrap_or_default().to_string_lossy().into_owned();
        includes.insert(name, (path.clone(), read(&path)?));
    }
    // The numbers Rust and GLSL share, from src/contract.rs.
    let contract_path = out.join("contract.glsl");
    let contract_text = contract::glsl();
    fs::write(&contract_path, &contract_text).map_err(|e| format!("{}: {e}", contract_path.display()))?;
    includes.insert("contract.glsl".to_owned(), (contract_path, contract_text));
    let library: String = scene::codegen::LIBRARY_FILES
        .iter()
        .map(|f| includes.get(*f).map(|(_, t)| t.clone()).ok_or(format!("glsl/include/{f} is missing")))
        .collect::<Result<Vec<_>, _>>()?
        .join("\n");

    let mut scenes: BTreeMap<String, Bundled> = BTreeMap::new();
    for path in sorted_files(&scene_dir, &["scene"])? {
        let name = stem(&path);
        let text = read(&path)?;
        let (_, generated) = scene::compile_to_glsl(&text, &relative(&path), &name, &library)
            .map_err(|e| format!("bundled scene error: {e}"))?;
        // Keep the generated code beside the SPIR-V, for reading.
        let gen_path = out.join(format!("{name}.generated.glsl"));
        fs::write(&gen_path, &generated.glsl).map_err(|e| format!("{}: {e}", gen_path.display()))?;
        scenes.insert(
            name.clone(),
            Bundled { kind: "data", glsl_name: relative(&gen_path), glsl: generated.glsl, scene_path: path },
        );
    }
    for path in sorted_files(&glsl_scene_dir, &["glsl"])? {
        let name = stem(&path);
        let settings = path.with_extension("scene");
        if !settings.is_file() {
            return Err(format!(
                "{} needs {} for its camera and lights",
                relative(&path),
                relative(&settings)
            ));
        }
        // Parsed here so a mistake fails the build, not the first render.
        scene::parse(&read(&settings)?, &relative(&settings))
            .map_err(|e| format!("bundled scene error: {e}"))?;
        if scenes.contains_key(&name) {
            return Err(format!("{} and scenes/{name}.scene share a name", relative(&path)));
        }
        scenes.insert(
            name,
            Bundled { kind: "glsl", glsl_name: relative(&path), glsl: read(&path)?, scene_path: settings },
        );
    }

    let entries = sorted_files(&glsl_dir, &["comp", "vert", "frag"])?;
    let mut to_inline = Vec::new();
    let mut table = String::from(
        "/// Every shader compiled at build time: (entry file, scene or \"\", SPIR-V bytes).\n\
         pub static EMBEDDED: &[(&str, &str, &[u8])] = &[\n",
    );
    for entry in &entries {
        let file_name = entry.file_name().unwrap_or_default().to_string_lossy().into_owned();
        let ext = entry.extension().and_then(|e| e.to_str()).unwrap_or_default();
        let stage = glsl::Stage::from_extension(ext).ok_or("unreachable stage")?;
        let source = read(entry)?;
        let compile = |scene: Option<&Bundled>| {
            let resolve = |name: &str| {
                if name == glsl::SCENE_INCLUDE {
                    return scene.map(|s| (s.glsl_name.clone(), s.glsl.clone()));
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
            if INLINED.contains(&file_name.as_str()) {
                to_inline.push(spv.clone());
            }
            writeln!(table, "    ({file_name:?}, {scene:?}, include_bytes!({:?})),", spv.display())
                .map_err(|e| e.to_string())
        };
        // Compile with the first scene bound; if the entry never asked for it, it
        // is scene-independent and this one module serves.
        let first = scenes.values().next();
        let compiled = compile(first)?;
        let uses_scene = first.is_some_and(|s| compiled.includes.contains(&s.glsl_name));
        if !uses_scene {
            emit("", &compiled.words)?;
            continue;
        }
        for (i, (name, s)) in scenes.iter().enumerate() {
            let words = if i == 0 { compiled.words.clone() } else { compile(Some(s))?.words };
            emit(name, &words)?;
        }
    }
    inline_calls(&to_inline)?;
    table.push_str("];\n\n/// The shared GLSL includes, for compiling scene code at run time.\n");
    table.push_str("pub static INCLUDES: &[(&str, &str)] = &[\n");
    for (name, (path, _)) in &includes {
        writeln!(table, "    ({name:?}, include_str!({:?})),", path.display()).map_err(|e| e.to_string())?;
    }
    table.push_str("];\n\n/// Bundled scenes: (name, \"data\" or \"glsl\", path, scene file text).\n");
    table.push_str("pub static BUNDLED: &[(&str, &str, &str, &str)] = &[\n");
    for (name, s) in &scenes {
        writeln!(
            table,
            "    ({name:?}, {:?}, {:?}, include_str!({:?})),",
            s.kind,
            relative(&s.scene_path),
            s.scene_path.display()
        )
        .map_err(|e| e.to_string())?;
    }
    table.push_str("];\n");
    let dest = out.join("shaders.rs");
    fs::write(&dest, table).map_err(|e| format!("{}: {e}", dest.display()))
}
