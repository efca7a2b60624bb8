//! Compute pipelines with their layouts, and the descriptor set that feeds them.

use std::sync::Arc;

use ash::vk;

use super::buffer::Buffer;
use super::device::Device;
use super::error::{Result, VkError, VkResultExt as _};
use super::image::Image;
use super::owned::{DescriptorPool, DescriptorSetLayout, Pipeline, PipelineLayout, Sampler, ShaderModule};

/// A resource bound at one binding of set 0.
#[derive(Clone, Copy, Debug)]
pub enum Binding<'a> {
    /// A uniform buffer.
    Uniform(&'a Buffer),
    /// A storage buffer.
    Storage(&'a Buffer),
    /// A storage image in GENERAL layout.
    StorageImage(&'a Image),
    /// An image in SHADER_READ_ONLY_OPTIMAL layout with its sampler.
    Sampled(&'a Image, &'a Sampler),
}

impl Binding<'_> {
    fn descriptor_type(self) -> vk::DescriptorType {
        match self {
            Self::Uniform(_) => vk::DescriptorType::UNIFORM_BUFFER,
            Self::Storage(_) => vk::DescriptorType::STORAGE_BUFFER,
            Self::StorageImage(_) => vk::DescriptorType::STORAGE_IMAGE,
            Self::Sampled(..) => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        }
    }
}

/// The descriptor-set layout (set 0, bindings 0..n of the given types, seen by
/// `stages`) and the pipeline layout made from it.
fn layouts(
    device: &Arc<Device>,
    bindings: &[vk::DescriptorType],
    stages: vk::ShaderStageFlags,
    name: &str,
) -> Result<(DescriptorSetLayout, PipelineLayout)> {
    let raw = device.raw();
    let layout_bindings: Vec<_> = (0_u32..)
        .zip(bindings)
        .map(|(i, &t)| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(i)
                .descriptor_type(t)
                .descriptor_count(1)
                .stage_flags(stages)
        })
        .collect();
    let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&layout_bindings);
    // SAFETY: valid device and create info.
    let set_layout =
        unsafe { raw.create_descriptor_set_layout(&info, None) }.vk("vkCreateDescriptorSetLayout")?;
    let set_layout = DescriptorSetLayout::own(device, set_layout, &format!("{name} set layout"));
    let set_layouts = [set_layout.raw()];
    let info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
    // SAFETY: as above.
    let layout = unsafe { raw.create_pipeline_layout(&info, None) }.vk("vkCreatePipelineLayout")?;
    Ok((set_layout, PipelineLayout::own(device, layout, &format!("{name} layout"))))
}

/// Owns the one pipeline a `vkCreate*Pipelines` call made; on failure, destroys
/// whatever it made anyway and names the call.
fn own_first(
    device: &Arc<Device>,
    created: std::result::Result<Vec<vk::Pipeline>, (Vec<vk::Pipeline>, vk::Result)>,
    call: &'static str,
    name: &str,
) -> Result<Pipeline> {
    match created {
        Ok(p) => Ok(Pipeline::own(device, p[0], name)),
        Err((partial, result)) => {
            for p in partial.into_iter().filter(|p| *p != vk::Pipeline::null()) {
                drop(Pipeline::own(device, p, name));
            }
            Err(VkError::Vulkan { call, result })
        }
    }
}

/// Specialisation map entries: constant id i at byte offset 4·i.
fn spec_entries(spec: &[u32]) -> Vec<vk::SpecializationMapEntry> {
    (0_u32..)
        .zip(spec)
        .map(|(i, _)| vk::SpecializationMapEntry { constant_id: i, offset: i * 4, size: 4 })
        .collect()
}

/// A compute pipeline: its descriptor-set layout (set 0, bindings 0..n in the
/// order given), pipeline layout and pipeline.
#[derive(Debug)]
pub struct ComputePipeline {
    // Drop order: pipeline, then the layouts it was made from.
    pipeline: Pipeline,
    layout: PipelineLayout,
    set_layout: DescriptorSetLayout,
    types: Vec<vk::DescriptorType>,
}

impl ComputePipeline {
    /// Creates the pipeline from SPIR-V. `bindings` gives the descriptor type of
    /// each binding of set 0, `spec` the specialisation constants by id.
    ///
    /// # Errors
    /// A Vulkan error; nothing leaks.
    pub fn new(
        device: &Arc<Device>,
        words: &[u32],
        bindings: &[vk::DescriptorType],
        spec: &[u32],
        name: &str,
    ) -> Result<Self> {
        let raw = device.raw();
        let (set_layout, layout) = layouts(device, bindings, vk::ShaderStageFlags::COMPUTE, name)?;
        let module = ShaderModule::new(device, words, &format!("{name} module"))?;
        let entries = spec_entries(spec);
        let spec_bytes: &[u8] = bytemuck::cast_slice(spec);
        let spec_info = vk::SpecializationInfo::default().map_entries(&entries).data(spec_bytes);
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module.raw())
            .name(c"main")
            .specialization_info(&spec_info);
        let info = [vk::ComputePipelineCreateInfo::default().stage(stage).layout(layout.raw())];
        // SAFETY: valid module and layout; the create info refers to live locals.
        let created = unsafe { raw.create_compute_pipelines(vk::PipelineCache::null(), &info, None) };
        let pipeline = own_first(device, created, "vkCreateComputePipelines", name)?;
        Ok(Self { pipeline, layout, set_layout, types: bindings.to_vec() })
    }

    /// The raw pipeline.
    #[must_use]
    pub fn raw(&self) -> vk::Pipeline {
        self.pipeline.raw()
    }

    /// The raw pipeline layout.
    #[must_use]
    pub fn layout(&self) -> vk::PipelineLayout {
        self.layout.raw()
    }

    /// A descriptor pool holding one set for this pipeline, written with `bindings`
    /// (which must match the types the pipeline was made with).
    ///
    /// # Errors
    /// A Vulkan error, or [`VkError::Misuse`] on a binding mismatch.
    pub fn bind(&self, device: &Arc<Device>, bindings: &[Binding<'_>], name: &str) -> Result<BoundSet> {
        bind_set(device, self.set_layout.raw(), &self.types, bindings, name)
    }

    /// The descriptor set layout of set 0.
    pub(super) fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.set_layout.raw()
    }
}

/// A descriptor pool holding one set of layout `set_layout`, written with
/// `bindings` (which must have the `expected` types).
fn bind_set(
    device: &Arc<Device>,
    set_layout: vk::DescriptorSetLayout,
    expected: &[vk::DescriptorType],
    bindings: &[Binding<'_>],
    name: &str,
) -> Result<BoundSet> {
    let types: Vec<_> = bindings.iter().map(|b| b.descriptor_type()).collect();
    if types != expected {
        return Err(VkError::Misuse(format!("{name}: bindings {types:?} != {expected:?}")));
    }
    let mut sizes: Vec<vk::DescriptorPoolSize> = Vec::new();
    for &t in &types {
        match sizes.iter_mut().find(|s| s.ty == t) {
            Some(s) => s.descriptor_count += 1,
            None => sizes.push(vk::DescriptorPoolSize { ty: t, descriptor_count: 1 }),
        }
    }
    let info = vk::DescriptorPoolCreateInfo::default().max_sets(1).pool_sizes(&sizes);
    // SAFETY: valid device and create info.
    let pool = unsafe { device.raw().create_descriptor_pool(&info, None) }.vk("vkCreateDescriptorPool")?;
    let pool = DescriptorPool::own(device, pool, &format!("{name} pool"));
    let layouts = [set_layout];
    let info = vk::DescriptorSetAllocateInfo::default().descriptor_pool(pool.raw()).set_layouts(&layouts);
    // SAFETY: the pool has room for exactly this set.
    let set = unsafe { device.raw().allocate_descriptor_sets(&info) }.vk("vkAllocateDescriptorSets")?[0];
    device.set_name(set, name);
    let buffer_infos: Vec<_> = bindings
        .iter()
        .map(|b| match b {
            Binding::Uniform(buf) | Binding::Storage(buf) => {
                vk::DescriptorBufferInfo { buffer: buf.raw(), offset: 0, range: vk::WHOLE_SIZE }
            }
            Binding::StorageImage(_) | Binding::Sampled(..) => vk::DescriptorBufferInfo::default(),
        })
        .collect();
    let image_infos: Vec<_> = bindings
        .iter()
        .map(|b| match b {
            Binding::StorageImage(img) => vk::DescriptorImageInfo {
                sampler: vk::Sampler::null(),
                image_view: img.view(),
                image_layout: vk::ImageLayout::GENERAL,
            },
            Binding::Sampled(img, sampler) => vk::DescriptorImageInfo {
                sampler: sampler.raw(),
                image_view: img.view(),
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            },
            _ => vk::DescriptorImageInfo::default(),
        })
        .collect();
    let writes: Vec<_> = (0_u32..)
        .zip(bindings)
        .map(|(i, b)| {
            let w = vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(i)
                .descriptor_type(b.descriptor_type());
            let k = i as usize;
            match b {
                Binding::StorageImage(_) | Binding::Sampled(..) => {
                    w.image_info(std::slice::from_ref(&image_infos[k]))
                }
                _ => w.buffer_info(std::slice::from_ref(&buffer_infos[k])),
            }
        })
        .collect();
    // SAFETY: every write names a live resource of the right type.
    unsafe { device.raw().update_descriptor_sets(&writes, &[]) };
    Ok(BoundSet { set, set_layout, _pool: pool })
}

/// A descriptor set and the pool it lives in.
#[derive(Debug)]
pub struct BoundSet {
    set: vk::DescriptorSet,
    /// The layout it was made for: only a pipeline of that layout may bind it.
    set_layout: vk::DescriptorSetLayout,
    _pool: DescriptorPool,
}

impl BoundSet {
    /// The raw set.
    #[must_use]
    pub fn raw(&self) -> vk::DescriptorSet {
        self.set
    }

    /// The set layout it was made for.
    pub(super) fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.set_layout
    }
}

/// A graphics pipeline that draws one fullscreen triangle with no vertex input
/// into one colour attachment (dynamic rendering), with its layouts.
#[derive(Debug)]
pub struct GraphicsPipeline {
    // Drop order: pipeline, then the layouts it was made from.
    pipeline: Pipeline,
    layout: PipelineLayout,
    set_layout: DescriptorSetLayout,
    types: Vec<vk::DescriptorType>,
}

impl GraphicsPipeline {
    /// Creates the pipeline from vertex and fragment SPIR-V; `bindings` are the
    /// descriptor types of set 0 (seen by the fragment stage), `spec` the
    /// fragment shader's specialisation constants by id.
    ///
    /// # Errors
    /// A Vulkan error; nothing leaks.
    pub fn fullscreen(
        device: &Arc<Device>,
        vert: &[u32],
        frag: &[u32],
        bindings: &[vk::DescriptorType],
        spec: &[u32],
        color_format: vk::Format,
        name: &str,
    ) -> Result<Self> {
        let (set_layout, layout) = layouts(device, bindings, vk::ShaderStageFlags::FRAGMENT, name)?;
        let vert = ShaderModule::new(device, vert, &format!("{name} vertex module"))?;
        let frag = ShaderModule::new(device, frag, &format!("{name} fragment module"))?;
        let entries = spec_entries(spec);
        let spec_info =
            vk::SpecializationInfo::default().map_entries(&entries).data(bytemuck::cast_slice(spec));
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vert.raw())
                .name(c"main"),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(frag.raw())
                .name(c"main")
                .specialization_info(&spec_info),
        ];
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default();
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(vk::CullModeFlags::NONE)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let attachments =
            [vk::PipelineColorBlendAttachmentState::default()
                .color_write_mask(vk::ColorComponentFlags::RGBA)];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&attachments);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let formats = [color_format];
        let mut rendering = vk::PipelineRenderingCreateInfo::default().color_attachment_formats(&formats);
        let info = [vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(layout.raw())
            .push_next(&mut rendering)];
        // SAFETY: valid modules and layout; the create info refers to live locals.
        let created =
            unsafe { device.raw().create_graphics_pipelines(vk::PipelineCache::null(), &info, None) };
        let pipeline = own_first(device, created, "vkCreateGraphicsPipelines", name)?;
        Ok(Self { pipeline, layout, set_layout, types: bindings.to_vec() })
    }

    /// A descriptor pool holding one set for this pipeline, written with `bindings`.
    ///
    /// # Errors
    /// As [`ComputePipeline::bind`].
    pub fn bind(&self, device: &Arc<Device>, bindings: &[Binding<'_>], name: &str) -> Result<BoundSet> {
        bind_set(device, self.set_layout.raw(), &self.types, bindings, name)
    }

    /// The raw pipeline.
    pub(super) fn raw(&self) -> vk::Pipeline {
        self.pipeline.raw()
    }

    /// The raw pipeline layout.
    pub(super) fn layout(&self) -> vk::PipelineLayout {
        self.layout.raw()
    }

    /// The descriptor set layout of set 0.
    pub(super) fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.set_layout.raw()
    }
}
