//! Scenes ready to render: bundled ones (SPIR-V compiled at build time) and
//! scene files or builder scenes (GLSL generated and compiled at run time, cached
//! on disk).
#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use glam::DVec3;

use super::cache;
use crate::error::{Error, Result};
use crate::glsl;
use crate::scene::{self, codegen, Scene, SceneError};
use crate::shaders;
use crate::util::Fnv;
use crate::view::camera::Camera;

/// The default scene.
pub const DEFAULT_SCENE: &str = "lecture";

/// Where a scene's SPIR-V came from, as `--stats` reports it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ShaderCache {
    /// Compiled at build time and embedded.
    Bundled,
    /// Read from the run-time cache.
    Hit,
    /// Compiled now (and stored in the cache).
    Miss,
}

impl ShaderCache {
    /// The name `--stats` prints.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Bundled => "bundled",
            Self::Hit => "hit",
            Self::Miss => "miss",
        }
    }
}

/// A bundled scene's name, kind and one-line description.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BundledInfo {
    /// Name on the command line.
    pub name: &'static str,
    /// "data" (scenes/NAME.scene) or "glsl" (hand-written, glsl/scenes/NAME.glsl).
    pub kind: &'static str,
    /// The scene file.
    pub path: &'static str,
    /// The first comment line of the scene file.
    pub description: &'static str,
}

/// Every bundled scene, by name.
#[must_use]
pub fn bundled_scenes() -> Vec<BundledInfo> {
    shaders::BUNDLED
        .iter()
        .map(|&(name, kind, path, text)| {
            let description = text.lines().find_map(|l| l.strip_prefix('#')).map_or("", str::trim);
            BundledInfo { name, kind, path, description }
        })
        .collect()
}

/// The text of the shared GLSL library that generated code draws from.
pub fn library() -> String {
    codegen::LIBRARY_FILES
        .iter()
        .filter_map(|f| shaders::INCLUDES.iter().find(|(n, _)| n == f).map(|(_, t)| *t))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Which code a scene's shaders are made from: a bundled scene's, by name, or
/// generated code, by the hash of everything it depends on. Two scenes with
/// the same key share pipelines.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CodeKey {
    /// Embedded at build time.
    Bundled(&'static str),
    /// Generated at run time.
    Generated(u64),
}

#[derive(Debug)]
enum Code {
    /// SPIR-V embedded at build time, by bundled scene name; hand-written GLSL
    /// scenes have no time-dependent parameters.
    Bundled { name: &'static str, hand_written: bool },
    /// Generated GLSL, compiled on demand per entry; the key covers everything
    /// the code depends on.
    Generated {
        glsl: String,
        key: u64,
        cache_dir: Option<PathBuf>,
        compiled: Mutex<HashMap<String, Arc<Vec<u32>>>>,
    },
}

/// A scene with its shaders, ready for [`super::Renderer::render`].
#[derive(Debug)]
pub struct CompiledScene {
    /// Name in stats and messages.
    pub name: String,
    /// The file it came from (for messages), or a description.
    pub file: String,
    /// The scene: camera, lights, materials and the distance field.
    pub scene: Scene,
    /// Where the render shader came from.
    pub cache: ShaderCache,
    /// Milliseconds spent compiling GLSL at run time (0 when bundled or cached).
    pub compile_ms: f64,
    /// Made only of spheres and planes: the analytic tracer can render it.
    pub analytic: bool,
    code: Code,
    /// The check of its `glsl` nodes' claims, once made ([`Renderer::check_authored`](super::Renderer::check_authored)).
    authored: std::sync::OnceLock<std::result::Result<(), SceneError>>,
}

/// The entry shader for rendering.
pub const RENDER_ENTRY: &str = "render.comp";
/// The fragment entry shader (with [`VERTEX_ENTRY`]).
pub const FRAGMENT_ENTRY: &str = "render.frag";
/// The fullscreen-triangle vertex shader; it takes no scene.
pub const VERTEX_ENTRY: &str = "fullscreen.vert";
/// The cone pre-pass's entry shader.
pub const CONE_ENTRY: &str = "cone.comp";
/// The entry shader that evaluates map() at given points.
pub const MAP_PROBE_ENTRY: &str = "map_probe.comp";
/// The entry shader that evaluates the shadow factor at given points.
pub const SHADOW_PROBE_ENTRY: &str = "shadow_probe.comp";
/// The naive baseline: the lecture's loop around the scene's map() ([`crate::render::Renderer::render_naive`]).
pub const NAIVE_ENTRY: &str = "naive.comp";

fn entry_source(entry: &str) -> Result<&'static str> {
    // Entry sources are embedded as includes would be: read them from the table.
    ENTRY_SOURCES
        .iter()
        .find(|(n, _)| *n == entry)
        .map(|(_, s)| *s)
        .ok_or_else(|| Error::Shader(format!("no entry shader {entry}")))
}

const ENTRY_SOURCES: &[(&str, &str)] = &[
    (RENDER_ENTRY, include_str!("../../glsl/render.comp")),
    (FRAGMENT_ENTRY, include_str!("../../glsl/render.frag")),
    (MAP_PROBE_ENTRY, include_str!("../../glsl/map_probe.comp")),
    (SHADOW_PROBE_ENTRY, include_str!("../../glsl/shadow_probe.comp")),
    (CONE_ENTRY, include_str!("../../glsl/cone.comp")),
    (NAIVE_ENTRY, include_str!("../../glsl/naive.comp")),
];

impl CompiledScene {
    /// A bundled scene.
    ///
    /// # Errors
    /// [`Error::UnknownScene`] listing the bundled names.
    pub fn bundled(name: &str) -> Result<Self> {
        let Some(&(name, kind, path, text)) = shaders::BUNDLED.iter().find(|(n, ..)| *n == name) else {
            return Err(Error::UnknownScene {
                name: name.to_owned(),
                available: shaders::BUNDLED.iter().map(|(n, ..)| (*n).to_owned()).collect(),
            });
        };
        // Checked by build.rs; parsing again costs microseconds.
        let scene = scene::parse(text, path)?;
        let hand_written = kind == "glsl";
        let analytic = !hand_written && codegen::is_analytic(&scene::lower(&scene, 0.0, path)?.root);
        Ok(Self {
            name: name.to_owned(),
            file: path.to_owned(),
            scene,
            cache: ShaderCache::Bundled,
            compile_ms: 0.0,
            analytic,
            code: Code::Bundled { name, hand_written },
            authored: std::sync::OnceLock::new(),
        })
    }

    /// The files the scene read besides its own: those it included, the
    /// height-map images of its height fields and its glsl nodes' sources
    /// (what a watch of it needs).
    #[must_use]
    pub fn read_files(&self) -> Vec<PathBuf> {
        let mut files = self.scene.included.0.clone();
        files.extend(super::heights::height_map_paths(&self.scene.root, &self.file));
        // The glsl nodes' files, beside the files that name them.
        let mut stack = vec![&self.scene.root];
        while let Some(n) = stack.pop() {
            if let scene::Kind::Glsl(scene::Glsl { file, file_span, .. }) = &n.kind {
                let path =
                    scene::parse::beside(Path::new(&self.scene.included.name(*file_span, &self.file)), file);
                if !file.is_empty() && !files.contains(&path) {
                    files.push(path);
                }
            }
            stack.extend(n.children());
        }
        files
    }

    /// A scene file, compiled at run time through the cache in `cache_dir` (none:
    /// always compile).
    ///
    /// # Errors
    /// [`Error::Scene`] for a file that cannot be read or is not a scene (with
    /// file:line:col where the text has a position), [`Error::Shader`] if the
    /// generated code fails to compile.
    pub fn from_file(path: &Path, cache_dir: Option<&Path>) -> Result<Self> {
        Self::from_file_with(path, cache_dir, &[])
    }

    /// [`Self::from_file`] with `overrides` (`-D NAME=VALUE`) replacing the
    /// values of the file's `param` items ([`scene::parse_with`]).
    ///
    /// # Errors
    /// As [`Self::from_file`], and [`Error::BadSetting`] for an override that
    /// names no param.
    pub fn from_file_with(
        path: &Path,
        cache_dir: Option<&Path>,
        overrides: &[(String, f64)],
    ) -> Result<Self> {
        let file = path.display().to_string();
        let err = |message: String| SceneError { file: file.clone(), span: scene::Span::default(), message };
        if path.is_dir() {
            return Err(err("is a directory, not a scene file".into()).into());
        }
        let text = scene::files::read_text(path, scene::parse::MAX_INCLUDE_BYTES)
            .map_err(|why| err(format!("cannot read the scene file: {why}")))?;
        let parsed = scene::parse_with(&text, &file, overrides)?;
        check_overrides(&parsed, &file, overrides)?;
        let name = path.file_stem().map_or_else(|| file.clone(), |s| s.to_string_lossy().into_owned());
        Self::from_scene(parsed, &name, &file, cache_dir)
    }

    /// A scene built in Rust (or parsed elsewhere), compiled at run time.
    ///
    /// # Errors
    /// As [`Self::from_file`].
    pub fn from_scene(mut scene: Scene, name: &str, file: &str, cache_dir: Option<&Path>) -> Result<Self> {
        scene::lower::check_depth(&scene, file)?;
        super::heights::load_height_maps(&mut scene.root, file)?;
        let generated = scene::glsl_for(&scene, file, name, &library())?;
        let mut key = Fnv::default();
        key.feed(env!("CARGO_PKG_VERSION").as_bytes())
            .feed(&codegen::GENERATOR_VERSION.to_le_bytes())
            .feed(generated.glsl.as_bytes());
        for (n, t) in shaders::INCLUDES {
            key.feed(n.as_bytes()).feed(t.as_bytes());
        }
        for (n, t) in ENTRY_SOURCES {
            key.feed(n.as_bytes()).feed(t.as_bytes());
        }
        let mut compiled = Self {
            name: name.to_owned(),
            file: file.to_owned(),
            scene,
            cache: ShaderCache::Miss,
            compile_ms: 0.0,
            analytic: generated.analytic,
            authored: std::sync::OnceLock::new(),
            code: Code::Generated {
                glsl: generated.glsl,
                key: key.finish(),
                cache_dir: cache_dir.map(Path::to_path_buf),
                compiled: Mutex::default(),
            },
        };
        // The render shader is compiled (or loaded) now, so stats can say which.
        let start = Instant::now();
        let hit = compiled.load_or_compile(RENDER_ENTRY).map_err(|e| authored_error(&compiled, e))?.1;
        compiled.cache = if hit { ShaderCache::Hit } else { ShaderCache::Miss };
        compiled.compile_ms = if hit { 0.0 } else { start.elapsed().as_secs_f64() * 1e3 };
        Ok(compiled)
    }

    /// The verdict of the check of its `glsl` nodes, once made.
    pub(crate) fn authored_verdict(&self) -> Option<&std::result::Result<(), SceneError>> {
        self.authored.get()
    }

    /// Keeps the verdict of the check of its `glsl` nodes.
    pub(crate) fn set_authored_verdict(&self, verdict: std::result::Result<(), SceneError>) {
        let _ = self.authored.set(verdict);
    }

    /// The generated GLSL (None for bundled scenes, whose code is in the binary).
    #[must_use]
    pub fn generated_glsl(&self) -> Option<&str> {
        match &self.code {
            Code::Bundled { .. } => None,
            Code::Generated { glsl, .. } => Some(glsl),
        }
    }

    /// A key identifying the compiled code (for pipeline caches).
    #[must_use]
    pub fn code_key(&self) -> CodeKey {
        match &self.code {
            Code::Bundled { name, .. } => CodeKey::Bundled(name),
            Code::Generated { key, .. } => CodeKey::Generated(*key),
        }
    }

    /// SPIR-V of `entry` for this scene.
    ///
    /// # Errors
    /// [`Error::Shader`].
    pub fn spirv(&self, entry: &str) -> Result<Arc<Vec<u32>>> {
        Ok(self.load_or_compile(entry)?.0)
    }

    /// Returns the words and whether they came from the disk cache.
    fn load_or_compile(&self, entry: &str) -> Result<(Arc<Vec<u32>>, bool)> {
        match &self.code {
            Code::Bundled { name, .. } => shaders::spirv(entry, name)
                .map(|w| (Arc::new(w), false))
                .ok_or_else(|| Error::Shader(format!("no {entry} embedded for scene {name}"))),
            Code::Generated { glsl, key, cache_dir, compiled } => {
                let mut memo = compiled.lock().unwrap_or_else(PoisonError::into_inner);
                if let Some(w) = memo.get(entry) {
                    return Ok((Arc::clone(w), true));
                }
                let cached = cache_dir.as_deref().and_then(|d| cache::load(d, *key, entry));
                let hit = cached.is_some();
                let words = match cached {
                    Some(w) => w,
                    None => {
                        let words = compile_entry(entry, glsl, &self.file)?;
                        if let Some(d) = cache_dir {
                            cache::store(d, *key, entry, &words);
                        }
                        words
                    }
                };
                let words = Arc::new(words);
                memo.insert(entry.to_owned(), Arc::clone(&words));
                Ok((words, hit))
            }
        }
    }

    /// The scene's default camera.
    #[must_use]
    pub fn camera(&self) -> Camera {
        Camera::from(&self.scene.camera)
    }

    /// The `SceneParams` values at `time` (empty for hand-written scenes).
    ///
    /// # Errors
    /// [`Error::Scene`] when a time-dependent value is not finite or breaks a rule
    /// at this time, naming the value's position.
    pub fn params(&self, time: f64) -> Result<Vec<f32>> {
        Ok(self.lower(time)?.params)
    }

    /// The scene resolved at `time` (bounds for ray clipping, values for the CPU
    /// evaluator) with its `SceneParams` values, empty for hand-written scenes.
    ///
    /// # Errors
    /// As [`CompiledScene::params`].
    pub fn lower(&self, time: f64) -> Result<scene::Lowered> {
        let mut lowered = scene::lower(&self.scene, time, &self.file)?;
        if matches!(self.code, Code::Bundled { hand_written: true, .. }) {
            lowered.params.clear();
            lowered.sites.clear();
        }
        Ok(lowered)
    }
}

impl CompiledScene {
    /// The scene table this frame ([`scene::table`]): `params` are the
    /// `SceneParams` values sent (rebased to `origin`). One zero vec4 for
    /// hand-written scenes and scenes without a table union.
    ///
    /// # Errors
    /// [`Error::Scene`] when the table would hold 2³¹ vec4s or more.
    pub fn table(&self, lowered: &scene::Lowered, params: &[f32], origin: DVec3) -> Result<Vec<[f32; 4]>> {
        if matches!(self.code, Code::Bundled { hand_written: true, .. }) {
            return Ok(vec![[0.0; 4]]);
        }
        scene::table::build(&lowered.root, params, origin).map_err(|message| {
            Error::Scene(SceneError { file: self.file.clone(), span: scene::Span::default(), message })
        })
    }
}

/// Compiles `entry` with `scene_glsl` as "scene.glsl", for `file`'s messages.
fn compile_entry(entry: &str, scene_glsl: &str, file: &str) -> Result<Vec<u32>> {
    let source = entry_source(entry)?;
    let resolve = |name: &str| {
        if name == glsl::SCENE_INCLUDE {
            return Some((format!("{file} (generated)"), scene_glsl.to_owned()));
        }
        shaders::INCLUDES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, t)| (format!("glsl/include/{n}"), (*t).to_owned()))
    };
    let ext = entry.rsplit('.').next().unwrap_or_default();
    let stage =
        glsl::Stage::from_extension(ext).ok_or_else(|| Error::Shader(format!("{entry}: unknown stage")))?;
    glsl::compile(entry, source, stage, &resolve)
        .map(|c| c.words)
        .map_err(|m| Error::Shader(format!("{entry} for {file}: {m}")))
}

/// A compiler error inside a `glsl` node's file as a scene error at its
/// file:line (a bad request, like any other mistake in a scene); others as they are.
fn authored_error(scene: &CompiledScene, e: Error) -> Error {
    let (Error::Shader(message), Some(glsl)) = (&e, scene.generated_glsl()) else { return e };
    let files = glsl.lines().filter_map(|l| l.strip_prefix("#line 1 \"")?.strip_suffix('"'));
    for file in files {
        let Some(at) = message.find(&format!("{file}:")) else { continue };
        let rest = &message[at + file.len() + 1..];
        let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
        let Ok(line) = digits.parse::<u32>() else { continue };
        let what = rest[digits.len()..].trim_start_matches(':').trim().trim_start_matches("error:").trim();
        let what = what.lines().next().unwrap_or_default();
        return Error::Scene(SceneError {
            file: file.to_owned(),
            span: scene::Span { line, col: 1, file: 0 },
            message: format!("the GLSL does not compile: {what}"),
        });
    }
    e
}

/// The largest `grid:N` benchmark scene [`load_scene`] makes.
pub const GRID_MAX: usize = 100_000;

/// Renders: a bundled name, `grid:N` (the benchmark scene of N primitives,
/// [`scene::builder::grid_scene`], 1 ≤ N ≤ [`GRID_MAX`]), or a path to a scene file.
///
/// # Errors
/// As [`CompiledScene::bundled`] and [`CompiledScene::from_file`];
/// [`Error::BadSetting`] for a grid size out of range.
pub fn load_scene(name_or_path: &str, cache_dir: Option<&Path>) -> Result<CompiledScene> {
    load_scene_with(name_or_path, cache_dir, &[])
}

/// Refuses an override that names none of `scene`'s params.
fn check_overrides(scene: &Scene, file: &str, overrides: &[(String, f64)]) -> Result<()> {
    let Some((name, _)) = overrides.iter().find(|(n, _)| !scene.params.iter().any(|p| p.name == *n)) else {
        return Ok(());
    };
    let names: Vec<&str> = scene.params.iter().map(|p| p.name.as_str()).collect();
    let has =
        if names.is_empty() { "it has none".to_owned() } else { format!("it has {}", names.join(", ")) };
    Err(Error::BadSetting(format!("-D {name}: {file} has no param named {name} ({has})")))
}

/// [`load_scene`] with `overrides` (`-D NAME=VALUE`) for the scene's `param`
/// items: a bundled scene with overrides is parsed from its text with them and
/// compiled at run time.
///
/// # Errors
/// As [`load_scene`], and [`Error::BadSetting`] for an override that names no
/// param; an override outside its param's range is an [`Error::Scene`] at the param.
pub fn load_scene_with(
    name_or_path: &str,
    cache_dir: Option<&Path>,
    overrides: &[(String, f64)],
) -> Result<CompiledScene> {
    if overrides.is_empty() {
        return load_plain(name_or_path, cache_dir);
    }
    if let Some(&(name, kind, path, text)) = shaders::BUNDLED.iter().find(|(n, ..)| *n == name_or_path) {
        let parsed = scene::parse_with(text, path, overrides)?;
        check_overrides(&parsed, path, overrides)?;
        if kind == "glsl" {
            return Err(Error::BadSetting(format!("{name} is hand-written GLSL: -D cannot change it")));
        }
        return CompiledScene::from_scene(parsed, name, path, cache_dir);
    }
    if name_or_path.starts_with("grid:") {
        return Err(Error::BadSetting(format!("-D: {name_or_path} has no params")));
    }
    CompiledScene::from_file_with(Path::new(name_or_path), cache_dir, overrides)
}

fn load_plain(name_or_path: &str, cache_dir: Option<&Path>) -> Result<CompiledScene> {
    if let Some(n) = name_or_path.strip_prefix("grid:") {
        let count = n.parse::<usize>().ok().filter(|c| (1..=GRID_MAX).contains(c)).ok_or_else(|| {
            Error::BadSetting(format!(
                "grid:{n}: the number of primitives must be a whole number in 1..={GRID_MAX}"
            ))
        })?;
        let name = format!("grid-{count}");
        return CompiledScene::from_scene(scene::builder::grid_scene(count), &name, name_or_path, cache_dir);
    }
    let looks_like_path = name_or_path.contains(['/', '\\', '.']) || Path::new(name_or_path).exists();
    if looks_like_path && !shaders::BUNDLED.iter().any(|(n, ..)| *n == name_or_path) {
        CompiledScene::from_file(Path::new(name_or_path), cache_dir)
    } else {
        CompiledScene::bundled(name_or_path)
    }
}
