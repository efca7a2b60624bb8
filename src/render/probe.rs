//! Probe dispatches: run a small shader on given inputs and read the answers back,
//! so tests can compare GPU arithmetic with the host's.

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::renderer::{frame_uniforms, RenderSettings, Renderer};
use super::scenes::BundledScene;
use crate::error::{Error, Result};
use crate::vk::{submit_once, Binding, Buffer, BufferDesc, ComputePipeline};

const PROBE_BINDINGS: [vk::DescriptorType; 3] = [
    vk::DescriptorType::UNIFORM_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
];

impl Renderer {
    /// The ray direction `getRayDir` computes on the GPU at each pixel (x, y), for
    /// `scene`'s camera (or the settings' one) at the settings' size.
    ///
    /// # Errors
    /// As [`Renderer::render`].
    pub fn probe_ray_dirs(
        &self,
        scene: &BundledScene,
        settings: &RenderSettings,
        pixels: &[[u32; 2]],
    ) -> Result<Vec<[f32; 3]>> {
        settings.validate(self.device())?;
        if pixels.is_empty() {
            return Ok(Vec::new());
        }
        let basis = settings.camera.unwrap_or(scene.camera).basis()?;
        let device = self.device();
        let words = crate::shaders::spirv("camera_probe.comp", "")
            .ok_or_else(|| Error::Shader("camera_probe.comp is not embedded".into()))?;
        let pipeline = ComputePipeline::new(device, &words, &PROBE_BINDINGS, &[], "camera probe")?;
        let uniforms = frame_uniforms(scene, settings, &basis);
        let mut ubo = Buffer::new(
            device,
            &BufferDesc::upload(size_of_val(&uniforms) as u64, vk::BufferUsageFlags::UNIFORM_BUFFER),
            "probe uniforms",
        )?;
        ubo.write(bytemuck::bytes_of(&uniforms))?;
        let input: Vec<[u32; 4]> = pixels.iter().map(|p| [p[0], p[1], 0, 0]).collect();
        let bytes = (input.len() * 16) as u64;
        let mut input_buf = Buffer::new(
            device,
            &BufferDesc::upload(bytes, vk::BufferUsageFlags::STORAGE_BUFFER),
            "probe input",
        )?;
        input_buf.write(bytemuck::cast_slice(&input))?;
        let output_desc = BufferDesc {
            size: bytes,
            usage: vk::BufferUsageFlags::STORAGE_BUFFER,
            location: MemoryLocation::GpuToCpu,
        };
        let output = Buffer::new(device, &output_desc, "probe output")?;
        let set = pipeline.bind(
            device,
            &[Binding::Uniform(&ubo), Binding::Storage(&input_buf), Binding::Storage(&output)],
            "probe set",
        )?;
        let groups = u32::try_from(pixels.len().div_ceil(64))
            .map_err(|_| Error::BadSetting("too many probes".into()))?;
        let raw = device.raw();
        submit_once(device, "camera probe", |cmd| {
            let to_host = [vk::BufferMemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::COMPUTE_SHADER)
                .src_access_mask(vk::AccessFlags2::SHADER_STORAGE_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                .dst_access_mask(vk::AccessFlags2::HOST_READ)
                .buffer(output.raw())
                .size(vk::WHOLE_SIZE)];
            // SAFETY: cmd is recording; all handles live until the fence is waited on.
            unsafe {
                raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw());
                raw.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::COMPUTE,
                    pipeline.layout(),
                    0,
                    &[set.raw()],
                    &[],
                );
                raw.cmd_dispatch(cmd, groups, 1, 1);
                raw.cmd_pipeline_barrier2(
                    cmd,
                    &vk::DependencyInfo::default().buffer_memory_barriers(&to_host),
                );
            }
            Ok(())
        })?;
        let out: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(output.mapped()?);
        Ok(out.iter().map(|v| [v[0], v[1], v[2]]).collect())
    }
}
