//! Raw Vulkan through `ash`, one owner per handle.
//!
//! Every type here wraps its handle the moment it is created, and `Drop` destroys
//! it; children hold an `Arc<Device>` (and the device an `Arc<Instance>`), so drop
//! order follows ownership and no early `?` leaks a handle.

mod buffer;
mod commands;
mod debug;
mod device;
mod error;
mod image;
mod instance;
mod owned;
mod pipeline;
mod present;
mod record;
pub mod specialize;

pub use buffer::{Buffer, BufferDesc};
pub use commands::Timestamps;
pub use debug::{MessageRecorder, ValidationMessage};
pub use device::{list_devices, Device, DeviceInfo, DeviceLimits};
pub use error::{Result as VkResult, VkError};
pub use image::{Image, ImageUse};
pub use instance::{Instance, InstanceDesc, Validation};
pub use owned::{
    CommandPool, DescriptorPool, DescriptorSetLayout, Fence, Pipeline, PipelineLayout, QueryPool, Sampler,
    ShaderModule,
};
pub use pipeline::{Binding, BoundSet, ComputePipeline, GraphicsPipeline};
pub use present::Presenter;
pub use record::{submit_once, upload_sampled_r32f, Access, Recording};
