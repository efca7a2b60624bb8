//! From scene and settings to a frame: camera, GPU-shared types, scenes with
//! their shaders, the run-time shader cache, the renderer and probe dispatches.

pub mod cache;
pub mod camera;
pub mod clip;
mod frame;
pub mod gpu_types;
pub mod heights;
pub mod options;
mod probe;
mod renderer;
pub mod scenes;
mod settings;

pub use camera::{Camera, CameraBasis, Lens};
pub use frame::{srgb8, Frame, MapEvals, StepStats, Timings};
pub use gpu_types::{FrameUniforms, GpuLight, Pixel};
pub use options::{Lanes, Normals, PipelineKind, Shadows, Strategy, Tracer, View, WorkgroupOrder};
pub use renderer::{
    check_size, dispatch_grid, frame_uniforms, gpu_lights, rebase_origin, spread_stride, Renderer,
    RendererDesc, BYTES_PER_PIXEL, FRAME_MEMORY_CAP, SPREAD_RUN, WORKGROUP,
};
pub use scenes::{bundled_scenes, load_scene, BundledInfo, CompiledScene, ShaderCache, DEFAULT_SCENE};
pub use settings::RenderSettings;
