//! Probe dispatches: run a small shader on given inputs and read the answers back,
//! so tests can compare GPU arithmetic with the host's.
#![forbid(unsafe_code)]

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::gpu_types::{spec_constants, FrameUniforms};
use super::renderer::WORKGROUP;
use super::renderer::{frame_uniforms, Renderer, RENDER_BINDINGS};
use super::scenes::{CompiledScene, MAP_PROBE_ENTRY, SHADOW_PROBE_ENTRY};
use crate::contract::binding;
use crate::error::{Error, Result};
use crate::scene::Lowered;
use crate::view::clip::clip_kinds;
use crate::view::RenderSettings;
use crate::vk::{submit_once, Access, Binding, Buffer, BufferDesc, ComputePipeline};

// The render pass's bindings but the cone pre-pass's results, the last.
const PROBE_BINDINGS: &[vk::DescriptorType] = RENDER_BINDINGS.split_at(binding("CONE_STARTS") as usize).0;

/// The scene lowered at the settings' time and a probe's frame uniforms, in
/// world coordinates; with `clipped`, its clip pieces too.
fn probe_frame(
    scene: &CompiledScene,
    settings: &RenderSettings,
    clipped: bool,
) -> Result<(Lowered, FrameUniforms)> {
    let lowered = scene.lower(f64::from(settings.time))?;
    let basis = settings.camera.unwrap_or_else(|| scene.camera()).basis()?;
    let uniforms =
        frame_uniforms(scene, settings, &basis, clipped.then_some(&lowered.root), glam::DVec3::ZERO);
    Ok((lowered, uniforms))
}

impl Renderer {
    /// Runs a probe shader: the render pass's bindings (src/contract.rs) but
    /// the cone starts, with the `vec4` inputs at `PROBE_IN` and the `vec4`
    /// outputs (one per input) at `PROBE_OUT`.
    fn run_probe(
        &self,
        pipeline: &ComputePipeline,
        scene: &CompiledScene,
        settings: &RenderSettings,
        (lowered, uniforms): &(Lowered, FrameUniforms),
        input: &[[f32; 4]],
    ) -> Result<Vec<[f32; 4]>> {
        settings.validate(self.device())?;
        if input.is_empty() {
            return Ok(Vec::new());
        }
        let device = self.device();
        let shared = self.scene_inputs(scene, lowered, uniforms, &lowered.params, glam::DVec3::ZERO)?;
        let bytes = (input.len() * 16) as u64;
        let mut input_buf = Buffer::new(
            device,
            &BufferDesc::upload(bytes, vk::BufferUsageFlags::STORAGE_BUFFER),
            "probe input",
        )?;
        input_buf.write(bytemuck::cast_slice(input))?;
        let output_desc = BufferDesc {
            size: bytes,
            usage: vk::BufferUsageFlags::STORAGE_BUFFER,
            location: MemoryLocation::GpuToCpu,
        };
        let output = Buffer::new(device, &output_desc, "probe output")?;
        let mut bindings = [Binding::Storage(&output); PROBE_BINDINGS.len()];
        for (name, b) in shared
            .bindings()
            .into_iter()
            .chain([("PROBE_IN", Binding::Storage(&input_buf)), ("PROBE_OUT", Binding::Storage(&output))])
        {
            bindings[binding(name) as usize] = b;
        }
        let set = pipeline.bind(device, &bindings, "probe set")?;
        let groups = u32::try_from(input.len().div_ceil(64))
            .map_err(|_| Error::BadSetting("too many probes".into()))?;
        submit_once(device, "probe", |rec| {
            rec.dispatch(pipeline, &set, [groups, 1, 1])?;
            rec.barrier(&[(&output, Access::ComputeWrite, Access::HostRead)], &[]);
            Ok(())
        })?;
        let out: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(output.mapped()?);
        // w: the loop-limit check of the probes that have loops (0 elsewhere).
        match out.iter().filter(|v| v[3] != 0.0).count() {
            0 => Ok(out),
            points => Err(Error::ProbeCutShort { device: device.info().name.clone(), points }),
        }
    }

    /// The ray direction `getRayDir` computes on the GPU at each pixel (x, y), for
    /// `scene`'s camera (or the settings' one) at the settings' size.
    ///
    /// # Errors
    /// As [`Renderer::render`].
    pub fn probe_ray_dirs(
        &self,
        scene: &CompiledScene,
        settings: &RenderSettings,
        pixels: &[[u32; 2]],
    ) -> Result<Vec<[f32; 3]>> {
        let words = crate::shaders::spirv("camera_probe.comp", "")
            .ok_or_else(|| Error::Shader("camera_probe.comp is not embedded".into()))?;
        let pipeline = ComputePipeline::new(self.device(), &words, PROBE_BINDINGS, &[], "camera probe")?;
        let input: Vec<[f32; 4]> =
            pixels.iter().map(|p| [f32::from_bits(p[0]), f32::from_bits(p[1]), 0.0, 0.0]).collect();
        let out =
            self.run_probe(&pipeline, scene, settings, &probe_frame(scene, settings, false)?, &input)?;
        Ok(out.iter().map(|v| [v[0], v[1], v[2]]).collect())
    }

    /// The generated `map()` and `material_id()` on the GPU at each point, at the
    /// settings' time and with its `skip`: (distance, material index).
    ///
    /// # Errors
    /// As [`Renderer::render`]; [`Error::ProbeCutShort`] where the driver's loop
    /// limit may have ended a point's walk of the scene table (llvmpipe).
    pub fn probe_map(
        &self,
        scene: &CompiledScene,
        settings: &RenderSettings,
        points: &[[f32; 3]],
    ) -> Result<Vec<(f32, u32)>> {
        let spec =
            spec_constants(WORKGROUP, settings, false, [0, 0], 1, false, self.device().info().is_cpu());
        let (pipeline, _) = self.pipeline(scene, MAP_PROBE_ENTRY, PROBE_BINDINGS, &spec)?;
        let input: Vec<[f32; 4]> = points.iter().map(|p| [p[0], p[1], p[2], 0.0]).collect();
        let out =
            self.run_probe(&pipeline, scene, settings, &probe_frame(scene, settings, false)?, &input)?;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        Ok(out.iter().map(|v| (v[0], v[1] as u32)).collect())
    }

    /// The shadow factor (1 lit, 0 in shadow) the GPU computes at each point
    /// towards light `light` of the scene, with the settings' shadow kind.
    ///
    /// # Errors
    /// As [`Renderer::render`]; [`Error::BadSetting`] for a light the scene lacks;
    /// [`Error::ProbeCutShort`] where the driver's loop limit may have ended a
    /// shadow ray (llvmpipe).
    pub fn probe_shadows(
        &self,
        scene: &CompiledScene,
        settings: &RenderSettings,
        points: &[[f32; 3]],
        light: u32,
    ) -> Result<Vec<f32>> {
        if light as usize >= scene.scene.lights.len() {
            return Err(Error::BadSetting(format!("{} has no light {light}", scene.name)));
        }
        // With the frame's clip pieces, which bound where a shadow ray is
        // marched (shade.glsl, shadow_span).
        let frame = probe_frame(scene, settings, true)?;
        let clip = clip_kinds(&frame.1.clip, frame.1.clip_count);
        let spec = spec_constants(WORKGROUP, settings, false, clip, 1, false, self.device().info().is_cpu());
        let (pipeline, _) = self.pipeline(scene, SHADOW_PROBE_ENTRY, PROBE_BINDINGS, &spec)?;
        #[allow(clippy::cast_precision_loss)]
        let input: Vec<[f32; 4]> = points.iter().map(|p| [p[0], p[1], p[2], light as f32]).collect();
        Ok(self.run_probe(&pipeline, scene, settings, &frame, &input)?.iter().map(|v| v[0]).collect())
    }
}
