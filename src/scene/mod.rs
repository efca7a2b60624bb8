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
pub mod eval;
pub mod expr;
pub mod fields;
pub mod lower;
pub mod model;
pub mod parse;
pub mod sdf;
pub mod shapes;
pub mod table;
pub mod warps;
pub mod write;

pub use blends::BlendKind;
pub use codegen::{generate, Generated};
pub use expr::Expr;
pub use lower::{lower, Aabb, LNode, Lowered};
pub use model::{
    HeightMap, Kind, Material, MatrixOp, Node, Param, RepeatOptions, Scene, SceneParam, Shape, Span,
    MAX_LIGHTS,
};
pub use parse::{parse, parse_all, parse_with};
pub use shapes::ShapeKind;
pub use warps::WarpKind;
pub use write::to_text;

/// A problem with a scene, at a place in its file when it came from one.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    /// The file (or a name for text that came from elsewhere).
    pub file: String,
    /// Where; line 0 when the problem has no position.
    pub span: Span,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.span.line > 0 {
            write!(f, "{}:{}:{}: {}", self.file, self.span.line, self.span.col, self.message)
        } else {
            write!(f, "{}: {}", self.file, self.message)
        }
    }
}

impl std::error::Error for SceneError {}

impl SceneError {
    /// The error as a compiler shows one: the message, the place, the source
    /// line (from `source`, the text of [`SceneError::file`]) and a caret
    /// under the word it points at.
    #[must_use]
    pub fn snippet(&self, source: &str) -> String {
        let Some(text) =
            (self.span.line > 0).then(|| source.lines().nth(self.span.line as usize - 1)).flatten()
        else {
            return format!("error: {}\n  --> {}\n", self.message, self.file);
        };
        let number = self.span.line.to_string();
        let pad = " ".repeat(number.len());
        let text = text.replace('\t', " ");
        let col = (self.span.col as usize).max(1) - 1;
        // The word at the column: up to a space or a delimiter, at least one character.
        let width = text
            .chars()
            .skip(col)
            .take_while(|c| !c.is_whitespace() && !"{}(),;=".contains(*c))
            .count()
            .max(1);
        format!(
            "error: {}\n{pad}--> {}:{}:{}\n{pad} |\n{number} | {text}\n{pad} | {}{}\n",
            self.message,
            self.file,
            self.span.line,
            self.span.col,
            " ".repeat(col),
            "^".repeat(width)
        )
    }
}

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
