//! From scene and settings to a frame: camera, GPU-shared types, bundled scenes,
//! the renderer and probe dispatches.

pub mod camera;
pub mod gpu_types;
mod probe;
mod renderer;
pub mod scenes;

pub use camera::{Camera, CameraBasis, Lens};
pub use gpu_types::{FrameUniforms, Pixel};
pub use renderer::{
    check_size, frame_uniforms, srgb8, Frame, RenderSettings, Renderer, RendererDesc, StepStats, Timings,
    BYTES_PER_PIXEL, FRAME_MEMORY_CAP, WORKGROUP,
};
pub use scenes::{bundled_scene, bundled_scenes, BundledScene, PointLight, DEFAULT_SCENE};
