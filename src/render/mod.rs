//! The GPU renderer: scenes with their shaders and the run-time shader cache,
//! the types shared with the GLSL, the renderer and its probe dispatches. It
//! re-exports the `view` types it takes and returns, so `marcher::render` is
//! the one import a user of the renderer needs.

mod authored;
pub mod cache;
pub mod gpu_types;
pub mod heights;
mod probe;
mod renderer;
pub mod scenes;
pub mod sky;

pub use crate::view::{
    camera, clip, options, srgb8, srgb8_rgba, Camera, CameraBasis, Frame, Lanes, Lens, MapEvals, Normals,
    PipelineKind, Pixel, RenderSettings, Rows, Shadows, StepStats, Strategy, Timings, Tracer, View,
    WorkgroupOrder, BAND_ALIGN,
};
pub use authored::LIPSCHITZ_TOLERANCE;
pub use gpu_types::{FrameUniforms, GpuLight};
pub use renderer::{
    check_size, dispatch_grid, frame_uniforms, gpu_lights, rebase_origin, spread_stride, Renderer,
    RendererDesc, BYTES_PER_PIXEL, COLOR_BYTES_PER_PIXEL, FRAME_MEMORY_CAP, MAX_IMAGE_SIDE, REBASE_DISTANCE,
    SPREAD_RUN, WORKGROUP,
};
pub use scenes::{
    bundled_scenes, load_scene, load_scene_with, BundledInfo, CompiledScene, ShaderCache, DEFAULT_SCENE,
};
