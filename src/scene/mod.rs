//! Scenes as data: the model, the text format, the Rust builder, analysis
//! (bounds, Lipschitz bounds, per-frame parameters), code generation to GLSL and
//! the CPU f64 evaluator.
//!
//! This module uses nothing else from the crate: build.rs includes it with
//! `#[path]` and compiles the bundled scenes through this very generator.
#![forbid(unsafe_code)]

pub mod aabb;
pub mod blends;
pub mod builder;
pub mod codegen;
pub mod error;
pub mod eval;
pub mod expr;
pub mod fields;
pub mod files;
pub mod height_map;
pub mod kinds;
pub mod lower;
pub mod model;
pub mod param;
pub mod parse;
pub mod sdf;
pub mod shapes;
pub mod table;
pub mod warps;
pub mod write;

pub use blends::BlendKind;
pub use codegen::{generate, Generated};
pub use error::SceneError;
pub use expr::Expr;
pub use lower::{lower, Aabb, LNode, Lowered};
pub use model::{
    Glsl, HeightField, HeightMap, Kind, Material, MatrixOp, Node, Param, RepeatOptions, Scene, SceneParam,
    Shape, Span, MAX_LIGHTS,
};
pub use parse::{parse, parse_all, parse_with};
pub use shapes::ShapeKind;
pub use warps::WarpKind;
pub use write::to_text;

/// Parses, checks and generates GLSL for scene text at time 0: what build.rs and
/// the run-time path both do.
///
/// # Errors
/// The scene's first problem, with its position.
pub fn compile_to_glsl(
    text: &str,
    file: &str,
    name: &str,
    library: &str,
) -> Result<(Scene, Generated), SceneError> {
    let scene = parse(text, file)?;
    let generated = glsl_for(&scene, file, name, library)?;
    Ok((scene, generated))
}

/// Checks `scene` at time 0 and generates its GLSL.
///
/// # Errors
/// The scene's first problem, with its position.
pub fn glsl_for(scene: &Scene, file: &str, name: &str, library: &str) -> Result<Generated, SceneError> {
    let lowered = lower(scene, 0.0, file)?;
    generate(scene, &lowered, library, name).map_err(|message| SceneError {
        file: file.to_owned(),
        span: Span::default(),
        message,
    })
}
