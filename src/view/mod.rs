//! What a frame is, without Vulkan: the camera, the options and settings of a
//! render, the frame that comes back, and the clip pieces a frame is marched
//! within. Both renderers, the GPU one (`render`) and the CPU reference
//! (`reference`), take and return these.

pub mod camera;
pub mod clip;
mod frame;
pub mod options;
mod settings;

pub use camera::{Camera, CameraBasis, Lens};
pub use frame::{srgb8, srgb8_rgba, Frame, MapEvals, Pixel, StepStats, Timings};
pub use options::{Lanes, Normals, PipelineKind, Shadows, Strategy, Tracer, View, WorkgroupOrder};
pub use settings::{RenderSettings, Rows, BAND_ALIGN};
