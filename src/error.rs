//! The crate's error: its own refusals, wrapping the scene's and the Vulkan layer's.
#![forbid(unsafe_code)]

use std::path::PathBuf;

/// Everything that can go wrong in marcher, each with a message that names the problem.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The Vulkan layer failed: no driver or device, a refused call, memory.
    #[error(transparent)]
    Vk(#[from] crate::vk::VkError),
    /// A shader failed to compile.
    #[error("shader compilation failed: {0}")]
    Shader(String),
    /// An image size the renderer refuses.
    #[error("bad image size {width}x{height}: {reason}")]
    BadSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// Why it is refused.
        reason: String,
    },
    /// A camera that cannot produce rays.
    #[error("bad camera: {0}")]
    BadCamera(String),
    /// A bad value for a setting.
    #[error("bad setting: {0}")]
    BadSetting(String),
    /// A scene name that is not bundled.
    #[error("unknown scene {name:?}; bundled scenes: {}", available.join(", "))]
    UnknownScene {
        /// The name asked for.
        name: String,
        /// The bundled scene names.
        available: Vec<String>,
    },
    /// A scene file or scene that cannot be used, with file:line:col.
    #[error("{0}")]
    Scene(#[from] crate::scene::SceneError),
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The driver ended a shader invocation's loops before they were done, so the
    /// frame would be wrong at those pixels (`Renderer::render_marked` returns
    /// such a frame with them marked).
    /// llvmpipe (lavapipe) ends every loop of an invocation, a SIMD vector of 8
    /// pixels, once they have run 65,535 iterations in all, and reports nothing
    /// (docs/performance.md).
    #[error(
        "{device} cut the loops of {pixels} pixels short (llvmpipe ends all loops of a shader invocation of 8 lanes after 65,535 iterations in all, over every pixel the lanes render), so the frame would be wrong there; lower max_steps (--max-steps), coarsen fixed_step (--step), keep skip on (no --no-skip), render one pixel an invocation (--pixels-per-invocation 1), or render on a GPU"
    )]
    CutShort {
        /// The device's name.
        device: String,
        /// Pixels marked as cut short.
        pixels: usize,
    },
    /// As [`Error::CutShort`], for a probe dispatch ([`crate::render::Renderer::probe_map`],
    /// `probe_shadows`): its values are wrong at those points.
    #[error(
        "{device} cut the loops of {points} probe points short (llvmpipe ends all loops of a shader invocation of 8 points after 65,535 iterations in all), so their values would be wrong; keep skip on, lower shadow_steps, or probe on a GPU"
    )]
    ProbeCutShort {
        /// The device's name.
        device: String,
        /// Points whose values the limit may have cut.
        points: usize,
    },
    /// `marcher gpu-check` ran and found the device wrong: validation messages,
    /// an image past the thresholds, a scene that did not render.
    #[error("the device check failed: {0}")]
    CheckFailed(String),
    /// The window of `marcher view` could not be opened or drawn (no display,
    /// no X libraries).
    #[error("the window: {0}")]
    Window(String),
    /// The system's file watcher failed (`marcher watch`).
    #[error("watching files: {0}")]
    Watch(String),
    /// Encoding an output image failed.
    #[error("encoding {}: {message}", path.display())]
    Encode {
        /// The output file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl Error {
    /// True when the error comes from what the user asked for (exit code 2 in `marcher`),
    /// false when the system failed to do something valid.
    #[must_use]
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            Self::BadSize { .. }
                | Self::BadCamera(_)
                | Self::BadSetting(_)
                | Self::UnknownScene { .. }
                | Self::Vk(crate::vk::VkError::NoMatchingDevice { .. })
                | Self::Scene(_)
                | Self::CutShort { .. }
                | Self::ProbeCutShort { .. }
        )
    }
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
