//! GLSL → SPIR-V with shaderc: the one compiler setup shared by build.rs (bundled
//! shaders, at build time) and the library (scene files, at run time).
//!
//! This file is pulled into build.rs with `#[path]`, so it must not use anything
//! else from the crate.
#![forbid(unsafe_code)]
#![allow(dead_code)] // build.rs and the library each use part of it

use std::cell::RefCell;

/// Pipeline stage of an entry shader, taken from its file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// `.comp`
    Compute,
    /// `.vert`
    Vertex,
    /// `.frag`
    Fragment,
}

impl Stage {
    /// The stage an entry file's extension names, if any.
    #[must_use]
    pub fn from_extension(ext: &str) -> Option<Self> {
        match ext {
            "comp" => Some(Self::Compute),
            "vert" => Some(Self::Vertex),
            "frag" => Some(Self::Fragment),
            _ => None,
        }
    }

    fn kind(self) -> shaderc::ShaderKind {
        match self {
            Self::Compute => shaderc::ShaderKind::Compute,
            Self::Vertex => shaderc::ShaderKind::Vertex,
            Self::Fragment => shaderc::ShaderKind::Fragment,
        }
    }
}

/// The name under which an entry shader includes the scene's code.
pub const SCENE_INCLUDE: &str = "scene.glsl";

/// The outcome of a successful compilation.
#[derive(Debug)]
pub struct Compiled {
    /// SPIR-V words.
    pub words: Vec<u32>,
    /// The resolved name of every include that was read, in order, without repeats.
    pub includes: Vec<String>,
}

/// Compiles `source` (named `name` in messages) for Vulkan 1.3 / SPIR-V 1.6, with
/// warnings as errors. `resolve` maps an include name (as written in `#include "…"`)
/// to the name messages should use for it (a path) and its text; an unknown name
/// is an error that names the including file.
///
/// # Errors
/// The compiler's message, which names the file and line of each error.
pub fn compile(
    name: &str,
    source: &str,
    stage: Stage,
    resolve: &dyn Fn(&str) -> Option<(String, String)>,
) -> Result<Compiled, String> {
    let seen = RefCell::new(Vec::<String>::new());
    let compiler = shaderc::Compiler::new().map_err(|e| format!("shaderc: {e}"))?;
    let mut options = shaderc::CompileOptions::new().map_err(|e| format!("shaderc: {e}"))?;
    // Vulkan 1.3 implies SPIR-V 1.6, where local_size_x_id becomes LocalSizeId:
    // the device must enable maintenance4 (see src/vk/device.rs).
    options.set_target_env(shaderc::TargetEnv::Vulkan, shaderc::EnvVersion::Vulkan1_3 as u32);
    options.set_target_spirv(shaderc::SpirvVersion::V1_6);
    options.set_source_language(shaderc::SourceLanguage::GLSL);
    options.set_warnings_as_errors();
    // No optimisation level: it strips the names that tests/layout.rs reflects on
    // and validation messages show, and llvmpipe runs its code slower (`-O`: 15%
    // more instructions a frame); build.rs only inlines the renderer's own modules.
    options.set_optimization_level(shaderc::OptimizationLevel::Zero);
    options.set_include_callback(|requested, _kind, requesting, _depth| {
        let Some((resolved_name, content)) = resolve(requested) else {
            return Err(format!("{requesting}: cannot find include \"{requested}\""));
        };
        let mut seen = seen.borrow_mut();
        if !seen.contains(&resolved_name) {
            seen.push(resolved_name.clone());
        }
        Ok(shaderc::ResolvedInclude { resolved_name, content })
    });
    let artifact = compiler.compile_into_spirv(source, stage.kind(), name, "main", Some(&options)).map_err(
        |e| match e {
            shaderc::Error::CompilationError(_, message) => message.trim_end().to_owned(),
            other => other.to_string(),
        },
    )?;
    drop(options);
    Ok(Compiled { words: artifact.as_binary().to_vec(), includes: seen.into_inner() })
}
