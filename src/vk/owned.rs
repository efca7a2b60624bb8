//! Owners for the Vulkan handles that need nothing but a destroy call.
//!
//! Each type wraps one raw handle from the moment it is created; `Drop` destroys it.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::error::{Result, VkResultExt as _};

macro_rules! owned_handle {
    ($(#[$doc:meta])* $name:ident, $raw:ty, $destroy:ident) => {
        $(#[$doc])*
        pub struct $name {
            raw: $raw,
            device: Arc<Device>,
        }

        impl $name {
            /// Takes ownership of `raw` (created from `device`) and names it.
            pub(crate) fn own(device: &Arc<Device>, raw: $raw, name: &str) -> Self {
                device.set_name(raw, name);
                Self { raw, device: Arc::clone(device) }
            }

            /// The raw handle.
            #[must_use]
            pub fn raw(&self) -> $raw {
                self.raw
            }
        }

        impl std::fmt::Debug for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.debug_tuple(stringify!($name)).field(&self.raw).finish()
            }
        }

        impl Drop for $name {
            fn drop(&mut self) {
                // SAFETY: the handle came from this device, is owned only here and
                // is no longer in use (every submission is waited on).
                unsafe { self.device.raw().$destroy(self.raw, None) };
            }
        }
    };
}

owned_handle!(
    /// A shader module.
    ShaderModule, vk::ShaderModule, destroy_shader_module);
owned_handle!(
    /// A descriptor-set layout.
    DescriptorSetLayout, vk::DescriptorSetLayout, destroy_descriptor_set_layout);
owned_handle!(
    /// A pipeline layout.
    PipelineLayout, vk::PipelineLayout, destroy_pipeline_layout);
owned_handle!(
    /// A pipeline.
    Pipeline, vk::Pipeline, destroy_pipeline);
owned_handle!(
    /// A descriptor pool (its sets go with it).
    DescriptorPool, vk::DescriptorPool, destroy_descriptor_pool);
owned_handle!(
    /// A command pool (its command buffers go with it).
    CommandPool, vk::CommandPool, destroy_command_pool);
owned_handle!(
    /// A fence.
    Fence, vk::Fence, destroy_fence);
owned_handle!(
    /// A query pool.
    QueryPool, vk::QueryPool, destroy_query_pool);
owned_handle!(
    /// A sampler.
    Sampler, vk::Sampler, destroy_sampler);

impl Sampler {
    /// A nearest-texel sampler clamped to the edge (for texel fetches, which
    /// ignore it, and plain lookups).
    ///
    /// # Errors
    /// A Vulkan error.
    pub fn nearest(device: &Arc<Device>, name: &str) -> Result<Self> {
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::NEAREST)
            .min_filter(vk::Filter::NEAREST)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .max_lod(0.0);
        // SAFETY: valid device and create info.
        let raw = unsafe { device.raw().create_sampler(&info, None) }.vk("vkCreateSampler")?;
        Ok(Self::own(device, raw, name))
    }
}

impl ShaderModule {
    /// A shader module from SPIR-V words.
    ///
    /// # Errors
    /// A Vulkan error.
    pub fn new(device: &Arc<Device>, words: &[u32], name: &str) -> Result<Self> {
        let info = vk::ShaderModuleCreateInfo::default().code(words);
        // SAFETY: valid device; words is SPIR-V produced by shaderc.
        let raw = unsafe { device.raw().create_shader_module(&info, None) }.vk("vkCreateShaderModule")?;
        Ok(Self::own(device, raw, name))
    }
}

impl Fence {
    /// An unsignalled fence.
    ///
    /// # Errors
    /// A Vulkan error.
    pub fn new(device: &Arc<Device>, name: &str) -> Result<Self> {
        // SAFETY: valid device.
        let raw = unsafe { device.raw().create_fence(&vk::FenceCreateInfo::default(), None) }
            .vk("vkCreateFence")?;
        Ok(Self::own(device, raw, name))
    }
}
