//! The renderer: a scene and settings in, a [`Frame`] out, through the compute pipeline.
#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use ash::vk;

use super::gpu_types::{spec_constants, FrameUniforms, GpuLight};
use super::heights::HeightTexture;
use super::scenes::{
    CodeKey, CompiledScene, CONE_ENTRY, FRAGMENT_ENTRY, NAIVE_ENTRY, RENDER_ENTRY, VERTEX_ENTRY,
};
use super::sky;
use crate::contract::{binding, spec_id};
use crate::error::{Error, Result};
use crate::scene::{HeightMap, LNode, MAX_LIGHTS};
use crate::view::camera::CameraBasis;
use crate::view::clip::{clip_kinds, clip_pieces, clip_uniforms};
use crate::view::options::{PipelineKind, Strategy, Tracer, View, WorkgroupOrder};
use crate::view::{srgb8_rgba, Frame, Pixel, RenderSettings, Timings};
use crate::vk::{
    submit_once, Access, Binding, BoundSet, Buffer, BufferDesc, ComputePipeline, Device, GraphicsPipeline,
    Image, Instance, InstanceDesc, Recording, Timestamps, VkResult,
};

/// The most memory one frame may use on the device, and as much again for
/// readback: 1 GiB, about 13.4 million pixels with per-pixel data
/// ([`BYTES_PER_PIXEL`]: 80 bytes a pixel), 67 million without (16 bytes).
pub const FRAME_MEMORY_CAP: u64 = 1 << 30;

/// The most pixels an image may have per side, in bands ([`RenderSettings::rows`]):
/// its pixel coordinates stay exact in float32.
pub const MAX_IMAGE_SIDE: u32 = 1 << 20;

/// Bytes of an RGBA32F colour.
pub const COLOR_BYTES_PER_PIXEL: u64 = 16;

/// Bytes of device memory per pixel: an RGBA32F colour and a [`Pixel`].
pub const BYTES_PER_PIXEL: u64 = COLOR_BYTES_PER_PIXEL + size_of::<Pixel>() as u64;

/// The colour image's format: linear float RGBA, storage image or attachment.
pub const COLOR_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// The compute workgroup size (specialisation constants 0 and 1 of render.comp).
pub const WORKGROUP: [u32; 2] = [8, 8];

impl RenderSettings {
    /// Checks every number: sizes against the device's limits and the memory cap,
    /// the rest as [`RenderSettings::check_values`] does.
    ///
    /// # Errors
    /// [`Error::BadSize`] or [`Error::BadSetting`] naming the value.
    pub fn validate(&self, device: &Device) -> Result<()> {
        self.check_rows()?;
        // A band's rows are what the device holds; the image's rays need only
        // exact pixel coordinates in float32.
        if self.height > MAX_IMAGE_SIDE || self.width > MAX_IMAGE_SIDE {
            return Err(Error::BadSize {
                width: self.width,
                height: self.height,
                reason: format!("an image may have at most {MAX_IMAGE_SIDE} pixels per side"),
            });
        }
        check_size(self.width, self.band().count, self.pixel_data, device)?;
        self.check_values()
    }
}

/// Checks an image size against the device's limits and [`FRAME_MEMORY_CAP`]:
/// the colour, and the per-pixel data where `pixel_data` asks for it.
///
/// # Errors
/// [`Error::BadSize`] naming the limit.
pub fn check_size(width: u32, height: u32, pixel_data: bool, device: &Device) -> Result<()> {
    match size_problem(width, height, pixel_data, device.limits()) {
        Some(reason) => Err(Error::BadSize { width, height, reason }),
        None => Ok(()),
    }
}

/// Why a `width`×`height` frame cannot be rendered within `limits`, if it cannot.
fn size_problem(
    width: u32,
    height: u32,
    pixel_data: bool,
    limits: &crate::vk::DeviceLimits,
) -> Option<String> {
    if width == 0 || height == 0 {
        return Some("width and height must be at least 1".into());
    }
    let max_dim = limits.max_image_dimension_2d;
    if width > max_dim || height > max_dim {
        return Some(format!("the device allows at most {max_dim} pixels per side"));
    }
    let (color_bytes, full_pixel_bytes) = Outputs::sizes(width, height);
    let pixel_bytes = if pixel_data { full_pixel_bytes } else { 0 };
    let cap = FRAME_MEMORY_CAP.min(limits.device_local_heap / 2).max(1);
    if color_bytes + pixel_bytes > cap {
        return Some(format!(
            "the frame needs {} MiB of GPU memory, more than the {} MiB cap{}",
            (color_bytes + pixel_bytes) >> 20,
            cap >> 20,
            if pixel_data { " (with per-pixel data, 80 bytes a pixel)" } else { "" }
        ));
    }
    let range = u64::from(limits.max_storage_buffer_range);
    if pixel_bytes > range {
        return Some(format!("per-pixel data exceeds maxStorageBufferRange ({range})"));
    }
    if color_bytes > range {
        return Some(format!("the colour exceeds maxStorageBufferRange ({range})"));
    }
    let groups = [width.div_ceil(WORKGROUP[0]), height.div_ceil(WORKGROUP[1])];
    if groups[0] > limits.max_compute_work_group_count[0]
        || groups[1] > limits.max_compute_work_group_count[1]
    {
        return Some("more workgroups than the device can dispatch".into());
    }
    None
}

/// What to create a [`Renderer`] with.
#[derive(Clone, Debug, Default)]
pub struct RendererDesc {
    /// Instance and validation setup.
    pub instance: InstanceDesc,
    /// Pick the first device whose name contains this (any case).
    pub device_name: Option<String>,
    /// Leave the specialisation constants to the driver rather than apply them
    /// to the SPIR-V first ([`crate::vk::specialize`]): the same images, a
    /// slower pipeline creation.
    pub driver_specialization: bool,
    /// Copy each compute frame into a separate host buffer on a CPU device too,
    /// as on a GPU, instead of reading the shader's own buffers: the same
    /// frames, a slower readback (to compare; see [`Renderer::with_staging`]).
    pub staging_readback: bool,
}

/// Owns the Vulkan device and the pipelines made on it, and keeps the last
/// frame's output buffers (colour and pixel data, 80 bytes a pixel, and their
/// host copy but for a CPU device's compute frames) for the next frame of the
/// same size and pipeline kind.
pub struct Renderer {
    pipelines: Mutex<HashMap<PipelineKey, Arc<ComputePipeline>>>,
    graphics: Mutex<HashMap<PipelineKey, Arc<GraphicsPipeline>>>,
    /// The height-map texture of scenes without height fields, made once.
    no_heights: Mutex<Option<Arc<HeightTexture>>>,
    /// The last frame's output buffers, for the next frame of the same size and
    /// pipeline kind.
    outputs: Mutex<Option<Outputs>>,
    device: Arc<Device>,
    init_ms: f64,
    driver_specialization: bool,
    staging_readback: bool,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer").field("device", &self.device).finish_non_exhaustive()
    }
}

/// A frame's colour and pixel data on the device and the host buffer they are
/// copied to. Kept from one frame to the next of the same size and pipeline
/// kind: lavapipe's device memory is fresh pages from the operating system,
/// which the shaders then fault in one by one while they run, and the copies
/// into the readback buffer do the same.
struct Outputs {
    key: OutputsKey,
    /// The compute entry's colour (a 16-byte stand-in in the fragment pass, so
    /// that both pipelines share one layout).
    color: Buffer,
    /// The fragment pass's colour attachment.
    attachment: Option<Image>,
    pixels: Buffer,
    /// The host copy of the colour and pixel data; none where the host reads
    /// `color` and `pixels` where they lie: a compute frame on a CPU device,
    /// whose memory is all the host's, so that a copy would only fault in more
    /// fresh pages.
    readback: Option<Buffer>,
}

/// What a frame's output buffers hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct OutputsKey {
    w: u32,
    h: u32,
    /// The fragment pass (its colour in an attachment).
    fragment: bool,
    /// The per-pixel record.
    record: bool,
    /// sRGB 8-bit colour, 4 bytes a pixel, instead of linear float32.
    srgb8: bool,
}

impl Outputs {
    /// Bytes of linear colour and of pixel data in a `w`×`h` frame.
    fn sizes(w: u32, h: u32) -> (u64, u64) {
        let n = u64::from(w) * u64::from(h);
        (n * COLOR_BYTES_PER_PIXEL, n * size_of::<Pixel>() as u64)
    }

    /// Bytes of colour as `key` holds it.
    fn color_bytes(key: OutputsKey) -> u64 {
        let linear = Self::sizes(key.w, key.h).0;
        if key.srgb8 {
            linear / 4
        } else {
            linear
        }
    }

    /// `key.record`: room for the pixel data (a 16-byte stand-in without).
    /// `staging`: a readback buffer on a CPU device too.
    fn new(device: &Arc<Device>, key: OutputsKey, staging: bool) -> Result<Self> {
        let OutputsKey { w, h, fragment, record, .. } = key;
        let color_bytes = Self::color_bytes(key);
        let full_pixel_bytes = Self::sizes(w, h).1;
        let pixel_bytes = if record { full_pixel_bytes } else { 16 };
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC;
        // A GPU's shaders write their own memory (a host read of it would cross
        // the bus uncached); a CPU device's memory is the host's.
        let direct = !fragment && !staging && device.info().is_cpu();
        let shader_buffer = |size| {
            if direct {
                BufferDesc { size, usage: storage, location: gpu_allocator::MemoryLocation::GpuToCpu }
            } else {
                BufferDesc::gpu_only(size, storage)
            }
        };
        // Colour: the compute entry writes a storage buffer (lavapipe's imageStore
        // to an rgba32f storage image cost a seventh of a frame; CHANGELOG.md);
        // the fragment pass writes an attachment.
        let color = Buffer::new(
            device,
            &shader_buffer(if fragment { 16 } else { color_bytes }),
            if fragment { "unused colour buffer" } else { "colour" },
        )?;
        let attachment = if fragment {
            let extent = vk::Extent2D { width: w, height: h };
            let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
            Some(Image::new_2d(device, extent, COLOR_FORMAT, usage, "colour attachment")?)
        } else {
            None
        };
        let pixels = Buffer::new(device, &shader_buffer(pixel_bytes), "pixel data")?;
        let readback_bytes = color_bytes + if record { pixel_bytes } else { 0 };
        let readback = if direct {
            None
        } else {
            Some(Buffer::new(device, &BufferDesc::readback(readback_bytes), "readback")?)
        };
        Ok(Self { key, color, attachment, pixels, readback })
    }

    /// The host's view of the colour and of the pixel data (all of the pixels
    /// buffer: the stand-in without a record).
    fn host_bytes(&self) -> Result<(&[u8], &[u8])> {
        let Some(readback) = &self.readback else {
            return Ok((self.color.mapped()?, self.pixels.mapped()?));
        };
        let split = usize::try_from(Self::color_bytes(self.key))
            .map_err(|_| Error::BadSetting("frame too large".into()))?;
        Ok(readback.mapped()?.split_at(split))
    }
}

/// Which entry a frame runs.
#[derive(Clone, Copy, Debug)]
enum Pass {
    /// The renderer (render.comp or render.frag).
    Render,
    /// The naive baseline (naive.comp), counting its map() calls or not.
    Naive { count: bool },
}

/// The descriptor types of set 0 by binding (src/contract.rs): the frame's
/// and the lights' uniform blocks, the height-map texture, storage buffers else.
pub(super) const RENDER_BINDINGS: [vk::DescriptorType; 8] = {
    let mut types = [vk::DescriptorType::STORAGE_BUFFER; 8];
    types[binding("FRAME") as usize] = vk::DescriptorType::UNIFORM_BUFFER;
    types[binding("LIGHTS") as usize] = vk::DescriptorType::UNIFORM_BUFFER;
    types[binding("HEIGHT_MAPS") as usize] = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
    types
};

impl Renderer {
    /// Creates the instance and device.
    ///
    /// # Errors
    /// See [`Instance::new`] and [`Device::new`].
    pub fn new(desc: &RendererDesc) -> Result<Self> {
        let start = Instant::now();
        let instance = Instance::new(&desc.instance)?;
        let device = Device::new(&instance, desc.device_name.as_deref())?;
        let renderer = Self::with_device(device, start.elapsed().as_secs_f64() * 1e3);
        Ok(renderer
            .with_driver_specialization(desc.driver_specialization)
            .with_staging(desc.staging_readback))
    }

    /// A renderer on a device created elsewhere (tests share one).
    #[must_use]
    pub fn with_device(device: Arc<Device>, init_ms: f64) -> Self {
        Self {
            pipelines: Mutex::default(),
            graphics: Mutex::default(),
            no_heights: Mutex::default(),
            outputs: Mutex::default(),
            device,
            init_ms,
            driver_specialization: false,
            staging_readback: false,
        }
    }

    /// This renderer, copying each compute frame into a host buffer on a CPU
    /// device too where `on` ([`RendererDesc::staging_readback`]).
    #[must_use]
    pub fn with_staging(self, on: bool) -> Self {
        Self { staging_readback: on, ..self }
    }

    /// This renderer, leaving the specialisation constants to the driver where
    /// `on` ([`RendererDesc::driver_specialization`]).
    #[must_use]
    pub fn with_driver_specialization(self, on: bool) -> Self {
        Self { driver_specialization: on, ..self }
    }

    /// `words` with `spec` applied, and the constants left for the driver:
    /// none where [`crate::vk::specialize`] applied them.
    fn specialized<'a>(&self, words: Arc<Vec<u32>>, spec: &'a [u32]) -> (Arc<Vec<u32>>, &'a [u32]) {
        if self.driver_specialization {
            return (words, spec);
        }
        match crate::vk::specialize::specialize(&words, spec) {
            Some(specialized) => (Arc::new(specialized), &[]),
            None => (words, spec),
        }
    }

    /// The height-map texture (binding 6) for `maps`: made for each frame
    /// where there are maps, the renderer's one stand-in where there are none.
    pub(crate) fn height_texture(&self, maps: &[Arc<HeightMap>]) -> Result<Arc<HeightTexture>> {
        if !maps.is_empty() {
            return Ok(Arc::new(HeightTexture::new(&self.device, maps)?));
        }
        let mut cached = self.no_heights.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(t) = cached.as_ref() {
            return Ok(Arc::clone(t));
        }
        let t = Arc::new(HeightTexture::new(&self.device, &[])?);
        *cached = Some(Arc::clone(&t));
        Ok(t)
    }

    /// The device.
    #[must_use]
    pub fn device(&self) -> &Arc<Device> {
        &self.device
    }

    /// Milliseconds spent creating the instance and device.
    #[must_use]
    pub fn init_ms(&self) -> f64 {
        self.init_ms
    }

    /// The pipeline for `entry` of `scene`, creating it on first use. Returns it
    /// and the milliseconds creation took (0 if cached).
    pub(crate) fn pipeline(
        &self,
        scene: &CompiledScene,
        entry: &str,
        bindings: &[vk::DescriptorType],
        spec: &[u32],
    ) -> Result<(Arc<ComputePipeline>, f64)> {
        let key = PipelineKey { entry: entry.to_owned(), code: scene.code_key(), spec: spec.to_vec() };
        let mut cache = self.pipelines.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(p) = cache.get(&key) {
            return Ok((Arc::clone(p), 0.0));
        }
        let start = Instant::now();
        let (words, spec) = self.specialized(scene.spirv(entry)?, spec);
        let name = format!("{entry} [{}]", scene.name);
        let pipeline = Arc::new(ComputePipeline::new(&self.device, &words, bindings, spec, &name)?);
        cache.insert(key, Arc::clone(&pipeline));
        Ok((pipeline, start.elapsed().as_secs_f64() * 1e3))
    }

    /// The fullscreen-triangle pipeline of `scene`, creating it on first use.
    fn fragment_pipeline(&self, scene: &CompiledScene, spec: &[u32]) -> Result<(Arc<GraphicsPipeline>, f64)> {
        let key =
            PipelineKey { entry: FRAGMENT_ENTRY.to_owned(), code: scene.code_key(), spec: spec.to_vec() };
        let mut cache = self.graphics.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(p) = cache.get(&key) {
            return Ok((Arc::clone(p), 0.0));
        }
        let start = Instant::now();
        let vert = crate::shaders::spirv(VERTEX_ENTRY, "")
            .ok_or_else(|| Error::Shader(format!("{VERTEX_ENTRY} is not embedded")))?;
        let (frag, spec) = self.specialized(scene.spirv(FRAGMENT_ENTRY)?, spec);
        let name = format!("{FRAGMENT_ENTRY} [{}]", scene.name);
        let pipeline = Arc::new(GraphicsPipeline::fullscreen(
            &self.device,
            &vert,
            &frag,
            &RENDER_BINDINGS,
            spec,
            COLOR_FORMAT,
            &name,
        )?);
        cache.insert(key, Arc::clone(&pipeline));
        Ok((pipeline, start.elapsed().as_secs_f64() * 1e3))
    }

    /// Output buffers for a `w`×`h` frame in the fragment pipeline or not: the
    /// last frame's where they fit, else new ones (the old ones freed first).
    fn outputs(&self, key: OutputsKey) -> Result<Outputs> {
        let mut cached = self.outputs.lock().unwrap_or_else(PoisonError::into_inner);
        match cached.take() {
            Some(o) if o.key == key => Ok(o),
            old => {
                drop(old);
                drop(cached);
                Outputs::new(&self.device, key, self.staging_readback)
            }
        }
    }

    /// The workgroup order a compute render with `settings` uses on this device:
    /// [`WorkgroupOrder::Auto`] resolved to `Spread` on a CPU device and `Rows` on a GPU.
    #[must_use]
    pub fn workgroup_order(&self, settings: &RenderSettings) -> WorkgroupOrder {
        match settings.workgroup_order {
            WorkgroupOrder::Auto if self.device.info().is_cpu() => WorkgroupOrder::Spread,
            WorkgroupOrder::Auto => WorkgroupOrder::Rows,
            order => order,
        }
    }

    /// The pixels each invocation of a compute render with `settings` renders
    /// on this device: [`RenderSettings::pixels_per_invocation`], its 0 resolved
    /// to 4 on a CPU device and 1 on a GPU.
    #[must_use]
    pub fn pixels_per_invocation(&self, settings: &RenderSettings) -> u32 {
        match settings.pixels_per_invocation {
            0 if self.device.info().is_cpu() => 4,
            0 => 1,
            n => n,
        }
    }

    /// The pixels each invocation of `pass` renders.
    fn passes(&self, settings: &RenderSettings, pass: Pass) -> u32 {
        match pass {
            // The naive baseline renders a pixel an invocation, as a user writes it.
            Pass::Naive { .. } => 1,
            Pass::Render if settings.pipeline == PipelineKind::Fragment => 1,
            Pass::Render => self.pixels_per_invocation(settings),
        }
    }

    /// Renders `scene` with `settings`.
    ///
    /// # Errors
    /// [`Error::BadSize`], [`Error::BadSetting`] or [`Error::BadCamera`] for bad
    /// requests; Vulkan and allocation errors otherwise.
    /// [`Error::CutShort`] where the driver's loop limit cut any pixel short.
    pub fn render(&self, scene: &CompiledScene, settings: &RenderSettings) -> Result<Frame> {
        self.refuse_cut_short(self.render_marked(scene, settings)?)
    }

    /// Renders as [`Renderer::render`] does, but returns a frame the driver's
    /// loop limit cut short too, each such pixel marked ([`Frame::cut_short`]):
    /// for measuring what a frame that lavapipe cannot finish would cost.
    ///
    /// # Errors
    /// As [`Renderer::render`], but never [`Error::CutShort`].
    pub fn render_marked(&self, scene: &CompiledScene, settings: &RenderSettings) -> Result<Frame> {
        let (frame, _) = self.draw(scene, settings, Pass::Render)?;
        if frame.cut_short() == 0 || settings.pixels_per_invocation != 0 || frame.pixels_per_invocation == 1 {
            return Ok(frame);
        }
        // The loop limit counts a SIMD vector's iterations over all the pixels
        // its invocations render: one pixel each gives every pixel the whole limit.
        let one = RenderSettings { pixels_per_invocation: 1, ..settings.clone() };
        self.draw(scene, &one, Pass::Render).map(|(frame, _)| frame)
    }

    fn refuse_cut_short(&self, frame: Frame) -> Result<Frame> {
        match frame.cut_short() {
            0 => Ok(frame),
            pixels => Err(Error::CutShort { device: self.device.info().name.clone(), pixels }),
        }
    }

    /// Renders `scene` with the naive baseline (glsl/naive.comp): the lecture's
    /// loop (128 steps, |d| < 0.001, no clipping), tetrahedral normals and its
    /// soft shadow around the scene's map(), shaded as [`Renderer::render`]
    /// shades. It reads the camera, size, time, `max_dist`, `shadow_steps`,
    /// `shadow_start`, `shadows` (none or not) and `workgroup_order` of
    /// `settings`; the frame has colour only. `count`: also count its map()
    /// evaluations (returned; a counting run is not the one to time).
    ///
    /// # Errors
    /// As [`Renderer::render`].
    pub fn render_naive(
        &self,
        scene: &CompiledScene,
        settings: &RenderSettings,
        count: bool,
    ) -> Result<(Frame, Option<u64>)> {
        let settings = RenderSettings {
            pipeline: PipelineKind::Compute,
            tracer: Tracer::Sphere,
            view: View::Shaded,
            cone: false,
            ao: false,
            samples: 1,
            pixel_data: count,
            ..settings.clone()
        };
        let (frame, evals) = self.draw(scene, &settings, Pass::Naive { count })?;
        Ok((self.refuse_cut_short(frame)?, evals))
    }

    /// The frame of `pass` (cut-short pixels marked, not refused), and the naive
    /// pass's evaluation count: the plan, the pipeline, the inputs and outputs
    /// on the device, the recorded commands, the read-back frame.
    fn draw(
        &self,
        scene: &CompiledScene,
        settings: &RenderSettings,
        pass: Pass,
    ) -> Result<(Frame, Option<u64>)> {
        self.check_authored(scene)?;
        let mut plan = self.plan(scene, settings, pass)?;
        let (pipeline, pipeline_ms) = self.choose_pipeline(scene, &plan, pass)?;
        // Rows of sky are filled on the host (sky.rs), not marched.
        let miss = sky::miss(settings.view, plan.uniforms.sky_color).filter(|_| {
            settings.skip_sky
                && matches!(pass, Pass::Render)
                && !plan.fragment
                && !plan.cone
                && settings.samples == 1
                // The fixed-step and analytic tracers count steps for a miss too.
                && settings.tracer == Tracer::Sphere
        });
        let sky = miss.map_or([0, 0], |_| sky::sky_rows(&plan.uniforms, WORKGROUP[1] * plan.passes));
        plan.uniforms.first_row += sky[0];
        plan.uniforms.rows -= sky[0] + sky[1];
        let (w, h) = (settings.width, plan.uniforms.rows);
        let (groups, tile_stride) = dispatch_grid(self.workgroup_order(settings), w, h, plan.passes);
        plan.uniforms.tile_stride = tile_stride;
        let outputs = self.outputs(OutputsKey {
            w,
            h,
            fragment: plan.fragment,
            record: plan.record,
            srgb8: plan.srgb8,
        })?;
        let inputs = self.inputs(scene, settings, &plan, &pipeline, &outputs)?;
        let stamps = Timestamps::new(&self.device, 3, "render timestamps")?;
        submit_once(&self.device, "render", |rec| {
            Self::record(rec, &stamps, &pipeline, &inputs, &outputs, groups)
        })?;
        let fill = miss.map_or_else(SkyFill::default, |(color, pixel)| SkyFill { rows: sky, color, pixel });
        let read = self.read(scene, settings, pass, &outputs, &stamps, pipeline_ms, fill);
        *self.outputs.lock().unwrap_or_else(PoisonError::into_inner) = Some(outputs);
        read
    }

    /// Checks `settings` against the scene and the device, and works out what
    /// the shaders take: the lowered scene, the frame's origin, the uniform
    /// block and the specialisation constants.
    fn plan(&self, scene: &CompiledScene, settings: &RenderSettings, pass: Pass) -> Result<Plan> {
        settings.validate(&self.device)?;
        let basis = settings.camera.unwrap_or_else(|| scene.camera()).basis()?;
        let lowered = scene.lower(f64::from(settings.time))?;
        if settings.tracer == Tracer::Analytic && !scene.analytic {
            return Err(Error::BadSetting(format!(
                "the analytic tracer renders scenes made only of spheres and planes (under unions and translations); {} has other shapes or operations",
                scene.name
            )));
        }
        let far = settings.far(&scene.scene);
        if settings.tracer == Tracer::Fixed && far / f64::from(settings.fixed_step) > 1e7 {
            return Err(Error::BadSetting(format!(
                "fixed step {} over max_dist {far} is more than 10 million steps a ray",
                settings.fixed_step
            )));
        }
        let fragment = settings.pipeline == PipelineKind::Fragment;
        if fragment && !self.device.limits().fragment_pipeline {
            return Err(Error::BadSetting(format!(
                "{} cannot run the fragment pipeline (it needs a graphics queue, dynamic rendering and fragment-stage storage writes)",
                self.device.info().name
            )));
        }
        let origin = rebase_origin(&lowered, basis.origin);
        let uniforms = frame_uniforms(scene, settings, &basis, Some(&lowered.root), origin);
        let clip = clip_kinds(&uniforms.clip, uniforms.clip_count);
        let passes = self.passes(settings, pass);
        let mut spec = spec_constants(
            WORKGROUP,
            settings,
            origin != glam::DVec3::ZERO,
            clip,
            passes,
            settings.fine_silhouettes
                && settings.strategy == Strategy::Relative
                && lowered.root.exact_bound(),
            self.device.info().is_cpu(),
        )
        .to_vec();
        if let Pass::Naive { count } = pass {
            // naive.comp writes linear colour whatever SRGB8 says: one pipeline
            // then serves a PNG's naive frame and a linear one.
            spec[spec_id("SRGB8") as usize] = 0;
            // naive.comp's NAIVE_COUNT, the id after render.comp's last.
            spec.push(u32::from(count));
        }
        Ok(Plan {
            lowered,
            origin,
            uniforms,
            spec,
            fragment,
            record: settings.pixel_data,
            srgb8: settings.writes_srgb8() && matches!(pass, Pass::Render),
            cone: settings.cone,
            passes,
        })
    }

    /// The render pipeline of `plan` (made on first use) and the milliseconds
    /// making it took.
    fn choose_pipeline(&self, scene: &CompiledScene, plan: &Plan, pass: Pass) -> Result<(Chosen, f64)> {
        if plan.fragment {
            let (g, ms) = self.fragment_pipeline(scene, &plan.spec)?;
            Ok((Chosen::Fragment(g), ms))
        } else {
            let entry = if matches!(pass, Pass::Naive { .. }) { NAIVE_ENTRY } else { RENDER_ENTRY };
            let (c, ms) = self.pipeline(scene, entry, &RENDER_BINDINGS, &plan.spec)?;
            Ok((Chosen::Compute(c), ms))
        }
    }

    /// The frame's inputs on the device (uniforms, scene parameters and table,
    /// lights, height maps, the cone pre-pass's starts), bound with `outputs`
    /// for `pipeline` and, where asked, the cone pre-pass.
    fn inputs(
        &self,
        scene: &CompiledScene,
        settings: &RenderSettings,
        plan: &Plan,
        pipeline: &Chosen,
        outputs: &Outputs,
    ) -> Result<Inputs> {
        let device = &self.device;
        let params = plan.lowered.rebased_params(plan.origin);
        let shared = self.scene_inputs(scene, &plan.lowered, &plan.uniforms, &params, plan.origin)?;
        // One vec4 per 8×8 tile for the cone pre-pass; a stand-in without it.
        let tile = crate::contract::TILE;
        let tiles = u64::from(settings.width.div_ceil(tile)) * u64::from(settings.height.div_ceil(tile));
        let cone_buf = Buffer::new(
            device,
            &BufferDesc::gpu_only(
                if plan.cone { tiles * 16 } else { 16 },
                vk::BufferUsageFlags::STORAGE_BUFFER,
            ),
            "cone starts",
        )?;
        let mut bindings = [Binding::Storage(&cone_buf); RENDER_BINDINGS.len()];
        for (name, b) in shared.bindings().into_iter().chain([
            ("COLORS", Binding::Storage(&outputs.color)),
            ("PIXELS", Binding::Storage(&outputs.pixels)),
            ("CONE_STARTS", Binding::Storage(&cone_buf)),
        ]) {
            bindings[binding(name) as usize] = b;
        }
        let cone = if plan.cone {
            let (c, _) = self.pipeline(scene, CONE_ENTRY, &RENDER_BINDINGS, &plan.spec)?;
            let set = c.bind(device, &bindings, "cone set")?;
            #[allow(clippy::cast_possible_truncation)]
            Some((c, set, tiles.div_ceil(64) as u32))
        } else {
            None
        };
        let set = match pipeline {
            Chosen::Compute(c) => c.bind(device, &bindings, "render set")?,
            Chosen::Fragment(g) => g.bind(device, &bindings, "render set")?,
        };
        Ok(Inputs { set, cone, cone_buf, _kept: shared })
    }

    /// The scene's inputs on the device, which a frame and the probes bind
    /// alike: `uniforms`, the scene parameters `params` (rebased to `origin`
    /// where the frame is), the scene table, the lights and the height maps.
    pub(crate) fn scene_inputs(
        &self,
        scene: &CompiledScene,
        lowered: &crate::scene::Lowered,
        uniforms: &FrameUniforms,
        params: &[f32],
        origin: glam::DVec3,
    ) -> Result<SceneInputs> {
        let device = &self.device;
        Ok(SceneInputs {
            uniforms: uniform_buffer(device, bytemuck::bytes_of(uniforms), "frame uniforms")?,
            params: scene_params_buffer(device, params)?,
            table: scene_table_buffer(device, &scene.table(lowered, params, origin)?)?,
            lights: lights_buffer(device, scene, origin)?,
            heights: self.height_texture(&lowered.height_maps)?,
        })
    }

    /// Records the frame: the cone pre-pass where asked, the dispatch or the
    /// draw between two timestamps, and the copies to the readback buffer.
    fn record<'r>(
        rec: &mut Recording<'r>,
        stamps: &'r Timestamps,
        pipeline: &'r Chosen,
        inputs: &'r Inputs,
        outputs: &'r Outputs,
        groups: [u32; 3],
    ) -> VkResult<()> {
        let OutputsKey { w, h, fragment, record, .. } = outputs.key;
        let (color_bytes, pixel_bytes) = (Outputs::color_bytes(outputs.key), Outputs::sizes(w, h).1);
        let shader_write = if fragment { Access::FragmentWrite } else { Access::ComputeWrite };
        let shader_read = if fragment { Access::FragmentRead } else { Access::ComputeRead };
        rec.reset_timestamps(stamps);
        if let Some(image) = &outputs.attachment {
            rec.barrier(&[], &[(image, Access::Nothing, Access::ColorAttachment)]);
        }
        rec.timestamp(stamps, 0, shader_write)?;
        if let Some((c, set, groups)) = &inputs.cone {
            rec.dispatch(c, set, [*groups, 1, 1])?;
            rec.barrier(&[(&inputs.cone_buf, Access::ComputeWrite, shader_read)], &[]);
        }
        match (pipeline, &outputs.attachment) {
            (Chosen::Compute(c), _) => rec.dispatch(c, &inputs.set, groups)?,
            (Chosen::Fragment(g), Some(image)) => rec.draw_fullscreen(g, &inputs.set, image)?,
            // The fragment pass's outputs always have their attachment (Outputs::new).
            (Chosen::Fragment(_), None) => {}
        }
        let drawn_by = if fragment { Access::ColorAttachment } else { Access::ComputeWrite };
        rec.timestamp(stamps, 1, drawn_by)?;
        // Read where they lie (no Outputs::readback), or copied into the readback buffer.
        let next = if outputs.readback.is_none() { Access::HostRead } else { Access::CopyRead };
        let mut written = Vec::with_capacity(2);
        if !fragment {
            written.push((&outputs.color, shader_write, next));
        }
        if record {
            written.push((&outputs.pixels, shader_write, next));
        }
        let drawn: Vec<_> = outputs
            .attachment
            .iter()
            .map(|image| (image, Access::ColorAttachment, Access::CopyRead))
            .collect();
        rec.barrier(&written, &drawn);
        let Some(readback) = &outputs.readback else {
            return rec.timestamp(stamps, 2, drawn_by);
        };
        match &outputs.attachment {
            Some(image) => rec.copy_image_to_buffer(image, readback)?,
            None => rec.copy_buffer(&outputs.color, readback, 0, color_bytes)?,
        }
        if record {
            rec.copy_buffer(&outputs.pixels, readback, color_bytes, pixel_bytes)?;
        }
        rec.barrier(&[(readback, Access::CopyWrite, Access::HostRead)], &[]);
        rec.timestamp(stamps, 2, Access::CopyWrite)
    }

    /// The frame read back from `outputs` after the submission, with its timings
    /// and the rows of sky `sky` puts around it.
    #[allow(clippy::too_many_arguments)]
    fn read(
        &self,
        scene: &CompiledScene,
        settings: &RenderSettings,
        pass: Pass,
        outputs: &Outputs,
        stamps: &Timestamps,
        pipeline_ms: f64,
        sky: SkyFill,
    ) -> Result<(Frame, Option<u64>)> {
        let device = &self.device;
        let OutputsKey { w, h, record, srgb8, .. } = outputs.key;
        let dispatch = stamps.millis_between(device, 0, 1)?;
        let copies = stamps.millis_between(device, 1, 2)?;
        let start = Instant::now();
        let around = sky.rows.map(|r| r as usize * w as usize);
        let (color_bytes, pixel_bytes) = outputs.host_bytes()?;
        let (color, srgb8) = if srgb8 {
            (Vec::new(), framed(color_bytes, srgb8_rgba(sky.color), around))
        } else {
            (framed(color_bytes, sky.color, around), Vec::new())
        };
        let (pixels, naive_evals) = match pass {
            // The naive pass writes one u32 count a pixel.
            Pass::Naive { count: true } => {
                let n = usize::try_from(u64::from(w) * u64::from(h))
                    .map_err(|_| Error::BadSetting("frame too large".into()))?;
                let counts: Vec<u32> = bytemuck::pod_collect_to_vec(&pixel_bytes[..4 * n]);
                (Vec::new(), Some(counts.iter().map(|&c| u64::from(c)).sum()))
            }
            Pass::Naive { count: false } => (Vec::new(), None),
            Pass::Render if record => (framed(pixel_bytes, sky.pixel, around), None),
            Pass::Render => (Vec::new(), None),
        };
        let readback_ms = copies + start.elapsed().as_secs_f64() * 1e3;
        let frame = Frame {
            width: w,
            height: h + sky.rows[0] + sky.rows[1],
            color,
            srgb8,
            pixels,
            max_steps: settings.max_steps,
            view: settings.view,
            pixels_per_invocation: self.passes(settings, pass),
            sky_rows: sky.rows[0] + sky.rows[1],
            timings: Timings {
                compile: scene.compile_ms,
                pipeline: pipeline_ms,
                dispatch,
                readback: readback_ms,
            },
        };
        Ok((frame, naive_evals))
    }
}

/// The rows of sky left out of a dispatch (above it and below it), and the
/// colour and record the shader writes there (sky.rs).
#[derive(Clone, Copy, Default)]
struct SkyFill {
    rows: [u32; 2],
    color: [f32; 4],
    pixel: Pixel,
}

/// `bytes` as `T`s, with `rows[0]` values `fill` before them and `rows[1]`
/// after: the whole frame's vector, allocated once and written once.
fn framed<T: bytemuck::Pod>(bytes: &[u8], fill: T, [before, after]: [usize; 2]) -> Vec<T> {
    let n = bytes.len() / size_of::<T>();
    let mut v = Vec::with_capacity(before + n + after);
    v.resize(before, fill);
    match bytemuck::try_cast_slice::<u8, T>(bytes) {
        Ok(values) => v.extend_from_slice(values),
        // Mapped memory is aligned in practice; a copy per value where not.
        Err(_) => v.extend(bytes.chunks_exact(size_of::<T>()).map(bytemuck::pod_read_unaligned::<T>)),
    }
    v.resize(before + n + after, fill);
    v
}

/// What a kept pipeline is made from: the entry shader, the scene's code and the
/// specialisation constants.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct PipelineKey {
    entry: String,
    code: CodeKey,
    spec: Vec<u32>,
}

/// What a frame needs before any GPU work ([`Renderer::plan`]).
struct Plan {
    lowered: crate::scene::Lowered,
    /// The origin the frame is seen from ([`rebase_origin`]).
    origin: glam::DVec3,
    uniforms: FrameUniforms,
    spec: Vec<u32>,
    fragment: bool,
    /// The per-pixel record is written.
    record: bool,
    /// The colour is written as sRGB 8-bit (SRGB8).
    srgb8: bool,
    /// The cone pre-pass runs.
    cone: bool,
    /// The pixels each compute invocation renders.
    passes: u32,
}

/// The pipeline a frame runs.
enum Chosen {
    Compute(Arc<ComputePipeline>),
    Fragment(Arc<GraphicsPipeline>),
}

/// A frame's inputs on the device and their descriptor sets.
struct Inputs {
    set: BoundSet,
    /// The cone pre-pass: its pipeline, set and workgroup count.
    cone: Option<(Arc<ComputePipeline>, BoundSet, u32)>,
    cone_buf: Buffer,
    /// Bound in the sets, so kept until the submission has finished.
    _kept: SceneInputs,
}

/// What [`Renderer::scene_inputs`] puts on the device.
pub(crate) struct SceneInputs {
    uniforms: Buffer,
    params: Buffer,
    table: Buffer,
    lights: Buffer,
    heights: Arc<HeightTexture>,
}

impl SceneInputs {
    /// Their bindings, by the contract's names (src/contract.rs).
    pub(crate) fn bindings(&self) -> [(&'static str, Binding<'_>); 5] {
        [
            ("FRAME", Binding::Uniform(&self.uniforms)),
            ("SCENE_PARAMS", Binding::Storage(&self.params)),
            ("LIGHTS", Binding::Uniform(&self.lights)),
            ("SCENE_TABLE", Binding::Storage(&self.table)),
            ("HEIGHT_MAPS", self.heights.binding()),
        ]
    }
}

fn vec4(v: glam::DVec3, w: f32) -> [f32; 4] {
    let v = v.as_vec3();
    [v.x, v.y, v.z, w]
}

/// A host-visible buffer for `usage` holding `bytes`.
fn upload(device: &Arc<Device>, bytes: &[u8], usage: vk::BufferUsageFlags, name: &str) -> Result<Buffer> {
    let mut buf = Buffer::new(device, &BufferDesc::upload(bytes.len() as u64, usage), name)?;
    buf.write(bytes)?;
    Ok(buf)
}

/// A host-visible uniform buffer holding `bytes`.
fn uniform_buffer(device: &Arc<Device>, bytes: &[u8], name: &str) -> Result<Buffer> {
    upload(device, bytes, vk::BufferUsageFlags::UNIFORM_BUFFER, name)
}

/// The `SceneParams` buffer: the scene's time-dependent numbers, at least one vec4.
fn scene_params_buffer(device: &Arc<Device>, params: &[f32]) -> Result<Buffer> {
    let mut padded = params.to_vec();
    padded.resize(params.len().div_ceil(4).max(1) * 4, 0.0);
    storage_upload(device, bytemuck::cast_slice(&padded), "scene params")
}

/// A host-visible storage buffer holding `bytes`.
fn storage_upload(device: &Arc<Device>, bytes: &[u8], name: &str) -> Result<Buffer> {
    upload(device, bytes, vk::BufferUsageFlags::STORAGE_BUFFER, name)
}

/// The `SceneTable` buffer (binding 5) holding `table`.
fn scene_table_buffer(device: &Arc<Device>, table: &[[f32; 4]]) -> Result<Buffer> {
    storage_upload(device, bytemuck::cast_slice(table), "scene table")
}

/// The scene's lights as the `Lights` buffer holds them, point lights relative
/// to `origin` ([`rebase_origin`]).
#[must_use]
#[allow(clippy::cast_possible_truncation)]
pub fn gpu_lights(scene: &CompiledScene, origin: glam::DVec3) -> Vec<GpuLight> {
    let f3 = |v: [f64; 3], w: f64| [v[0] as f32, v[1] as f32, v[2] as f32, w as f32];
    scene
        .scene
        .lights
        .iter()
        .map(|l| {
            let p = if l.directional {
                glam::DVec3::from_array(l.position).normalize_or_zero().to_array()
            } else {
                (glam::DVec3::from_array(l.position) - origin).to_array()
            };
            GpuLight {
                position: f3(p, l.intensity),
                color: f3(l.color, l.shadow_k),
                kind: [if l.directional { 1.0 } else { 0.0 }, 0.0, 0.0, 0.0],
            }
        })
        .collect()
}

/// The `Lights` uniform buffer, all [`MAX_LIGHTS`] elements (the shader's
/// block size), the unused ones zero.
///
/// # Errors
/// [`Error::BadSetting`] for a scene of more than [`MAX_LIGHTS`] lights (one
/// built in code: the parser refuses them at their line).
fn lights_buffer(device: &Arc<Device>, scene: &CompiledScene, origin: glam::DVec3) -> Result<Buffer> {
    let mut lights = gpu_lights(scene, origin);
    if lights.len() > MAX_LIGHTS {
        return Err(Error::BadSetting(format!("{} lights: at most {MAX_LIGHTS}", lights.len())));
    }
    lights.resize(MAX_LIGHTS, GpuLight::default());
    uniform_buffer(device, bytemuck::cast_slice(&lights), "lights")
}

/// Tiles per run in [`WorkgroupOrder::Spread`]: runs of 16 tiles (128 pixels)
/// keep each thread's writes together; the runs are what is spread. Measured
/// on lavapipe at 1280×720: runs of 160 tiles (whole rows) left `lecture` 6%
/// behind the fragment pass, 16 and 4 tiles brought it level.
pub const SPREAD_RUN: u32 = 16;

/// The compute dispatch of a `w`×`h` frame in `order` (resolved, not `Auto`),
/// each workgroup rendering `passes` tiles stacked in y: the workgroup counts
/// and the shader's `tile_stride` (0: row order).
#[must_use]
pub fn dispatch_grid(order: WorkgroupOrder, w: u32, h: u32, passes: u32) -> ([u32; 3], u32) {
    let rows = [w.div_ceil(WORKGROUP[0]), h.div_ceil(WORKGROUP[1] * passes), 1];
    let runs = (rows[0] * rows[1]).div_ceil(SPREAD_RUN);
    match (order, spread_stride(runs)) {
        (WorkgroupOrder::Spread, s) if s > 0 => ([SPREAD_RUN, runs, 1], s),
        _ => (rows, 0),
    }
}

/// [`WorkgroupOrder::Spread`]'s multiplier for `n` runs: the integer nearest
/// n·(√5 − 1)/2 that is coprime to n, so that i ↦ i·s mod n permutes the runs.
/// 0 (row order) for n < 3, where there is nothing to spread, and for n > 65535,
/// beyond the dispatch limit every device has and where the shader's 32-bit
/// product could overflow.
#[must_use]
#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
pub fn spread_stride(n: u32) -> u32 {
    fn gcd(a: u32, b: u32) -> u32 {
        if b == 0 {
            a
        } else {
            gcd(b, a % b)
        }
    }
    if !(3..=65535).contains(&n) {
        return 0;
    }
    // n - 1 is always coprime to n, so the search ends below n.
    let mut s = (f64::from(n) * 0.5 * (5f64.sqrt() - 1.0)).round() as u32;
    while gcd(s, n) != 1 {
        s += 1;
    }
    s
}

/// Beyond this distance of the camera from the world's origin, a frame is
/// evaluated relative to the camera: the host moves the scene's world-space
/// offsets by −eye in f64 ([`crate::scene::Lowered::rebased_params`]), along with
/// the lights, clip pieces and slice plane, and the rays start at 0. Nearer, the
/// numbers are the scene's own, so images there do not depend on this.
pub const REBASE_DISTANCE: f64 = 64.0;

/// The origin a frame with its camera at `eye` is evaluated relative to: `eye`
/// beyond [`REBASE_DISTANCE`], else the world's origin. Hand-written scenes
/// (no sites to move) always use the world's origin.
#[must_use]
pub fn rebase_origin(lowered: &crate::scene::Lowered, eye: glam::DVec3) -> glam::DVec3 {
    if !lowered.sites.is_empty() && eye.length() > REBASE_DISTANCE {
        eye
    } else {
        glam::DVec3::ZERO
    }
}

/// The uniform block for one frame, with world positions taken relative to
/// `origin` ([`rebase_origin`]; 0 for none).
#[must_use]
#[allow(clippy::cast_precision_loss, clippy::cast_possible_truncation)]
pub fn frame_uniforms(
    scene: &CompiledScene,
    settings: &RenderSettings,
    basis: &CameraBasis,
    root: Option<&LNode>,
    origin: glam::DVec3,
) -> FrameUniforms {
    let (w, h) = (settings.width as f32, settings.height as f32);
    let s = &scene.scene;
    let f3 = |v: [f64; 3], w: f64| [v[0] as f32, v[1] as f32, v[2] as f32, w as f32];
    let fog = match settings.fog {
        Some((c, d)) => [c[0], c[1], c[2], d],
        None => s.fog.as_ref().map_or([0.0; 4], |f| f3(f.color, f.density)),
    };
    let [a, b, c, d] = settings.slice_plane;
    let len = a.hypot(b).hypot(c);
    // dot(q + origin, n) + d, for the slice plane's n = (a, b, c).
    #[allow(clippy::cast_possible_truncation)]
    let d = (f64::from(d) + glam::DVec3::new(a.into(), b.into(), c.into()).dot(origin)) as f32;
    let eye = basis.origin - origin;
    // The depth view's mid grey: the distance to the point the camera looks at.
    let depth_scale = (scene.camera().look_at - basis.origin).length().max(1e-3) as f32;
    let far = settings.far(&scene.scene);
    let pixel_cone = basis.pixel_cone(settings.height);
    // The shader's hit threshold, with room for float32 rounding.
    let threshold =
        |t: f64| 2.0 * settings.hit_threshold(pixel_cone, t) + 1e-6 * t.max(eye.abs().max_element());
    let (clip, clip_count) = root.map_or(([[0.0; 4]; 16], 0), |r| {
        let pieces: Vec<_> =
            clip_pieces(r, basis.origin, far, threshold).into_iter().map(|p| p.relative_to(origin)).collect();
        // Shadow rays ask where the field can be at most δ = t/k, t at least
        // shadow_start: δ is never below shadow_start / (the largest k).
        let k_max = s.lights.iter().map(|l| l.shadow_k).fold(0.0, f64::max);
        clip_uniforms(&pieces, f64::from(settings.shadow_start) / k_max.max(1e-30))
    });
    let sky_color = f3(s.sky, 1.0);
    FrameUniforms {
        iResolution: [w, h, 1.0 / w, 1.0 / h],
        iRayOrigin: vec4(eye, 0.0),
        iRayDir: vec4(basis.dir, 0.0),
        iRayUp: vec4(basis.up, 0.0),
        sky_color,
        sky_srgb8: u32::from_le_bytes(srgb8_rgba(sky_color)),
        ambient_color: f3(s.ambient, 0.0),
        fog,
        slice_plane: [a / len, b / len, c / len, d / len],
        iPlaneDist: basis.plane_dist as f32,
        iTime: settings.time,
        eps: settings.eps,
        max_dist: far as f32,
        max_steps: settings.max_steps,
        shadow_steps: settings.shadow_steps,
        shadow_start: settings.shadow_start,
        pixel_cone: pixel_cone as f32,
        light_count: u32::try_from(s.lights.len()).unwrap_or(u32::MAX),
        clip_count,
        fixed_step: settings.fixed_step,
        slice_spacing: settings.slice_spacing,
        depth_scale,
        omega: settings.omega,
        tile_stride: 0,
        loop_probe: 2,
        first_row: settings.band().first,
        rows: settings.band().count,
        _pad: [0; 1],
        clip,
    }
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn a_colour_only_frame_may_be_five_times_larger() {
        // lavapipe's limits, 8 GiB of device memory.
        let limits = crate::vk::DeviceLimits {
            max_image_dimension_2d: 16384,
            max_storage_buffer_range: 1 << 27,
            max_compute_work_group_count: [65535; 3],
            timestamp_period: 1.0,
            subgroup_size: 8,
            device_local_heap: 8 << 30,
            fragment_pipeline: true,
        };
        let problem = |w, h, data| size_problem(w, h, data, &limits);
        assert_eq!(problem(1920, 1080, true), None);
        // 3840×2160: 127 MiB of colour fits the 128 MiB buffer range, 506 MiB of pixel data does not.
        assert_eq!(problem(3840, 2160, false), None);
        assert!(problem(3840, 2160, true).is_some_and(|p| p.contains("per-pixel data exceeds")));
        assert!(problem(4096, 2304, false).is_some_and(|p| p.contains("colour exceeds")));
        let wide = crate::vk::DeviceLimits { max_storage_buffer_range: u32::MAX, ..limits };
        // The 1 GiB cap: 13.4 million pixels with data, 67 million without.
        assert_eq!(size_problem(3840, 3490, true, &wide), None);
        assert!(size_problem(3840, 3500, true, &wide).is_some_and(|p| p.contains("80 bytes a pixel")));
        assert_eq!(size_problem(8192, 8192, false, &wide), None);
        assert!(size_problem(8192, 8193, false, &wide).is_some_and(|p| p.contains("1024 MiB cap")));
        assert!(problem(0, 5, false).is_some() && problem(16385, 5, false).is_some());
    }

    #[test]
    fn the_spread_order_visits_every_tile_once() {
        assert_eq!(spread_stride(2), 0);
        assert_eq!(spread_stride(65536), 0);
        assert_eq!(dispatch_grid(WorkgroupOrder::Rows, 1280, 720, 1), ([160, 90, 1], 0));
        // A workgroup of 4 passes renders a stack of 4 tiles: a quarter of the rows.
        assert_eq!(dispatch_grid(WorkgroupOrder::Rows, 1280, 720, 4), ([160, 23, 1], 0));
        let sizes = [
            (1280, 720, 1),
            (150, 86, 1),
            (8, 8, 1),
            (64, 40, 1),
            (1000, 1, 1),
            (1280, 720, 4),
            (150, 86, 3),
        ];
        for (w, h, passes) in sizes {
            let (groups, s) = dispatch_grid(WorkgroupOrder::Spread, w, h, passes);
            let across = w.div_ceil(WORKGROUP[0]);
            let tiles = across * h.div_ceil(WORKGROUP[1] * passes);
            let mut seen = vec![0_u32; tiles as usize];
            if s == 0 {
                assert!(
                    tiles.div_ceil(SPREAD_RUN) < 3,
                    "{w}x{h}: row order only where there is nothing to spread"
                );
                continue;
            }
            let runs = groups[1];
            assert_eq!((groups[0], groups[2]), (SPREAD_RUN, 1));
            assert!(runs * SPREAD_RUN >= tiles && (runs - 1) * SPREAD_RUN < tiles);
            assert!((f64::from(runs) * 0.618 - f64::from(s)).abs() < 8.0, "{w}x{h}: stride {s} of {runs}");
            // The shader's mapping, workgroup (x, y) → tile.
            for y in 0..runs {
                for x in 0..SPREAD_RUN {
                    let t = (y * s) % runs * SPREAD_RUN + x;
                    if t < tiles {
                        seen[t as usize] += 1;
                    }
                }
            }
            assert!(seen.iter().all(|&k| k == 1), "{w}x{h}: every tile exactly once");
            // The first half of the workgroups (one lavapipe thread's share on two
            // cores) covers each quarter of the image's rows about equally.
            let first_half: Vec<u32> = (0..runs / 2).map(|y| (y * s) % runs * SPREAD_RUN / across).collect();
            let rows = h.div_ceil(WORKGROUP[1] * passes);
            if rows >= 8 && runs >= 40 {
                for q in 0..4 {
                    let k = first_half.iter().filter(|&&r| r * 4 / rows == q).count() as f64;
                    let share = k / first_half.len() as f64;
                    assert!(
                        (share - 0.25).abs() < 0.05,
                        "{w}x{h}: quarter {q} has {share:.3} of the first half"
                    );
                }
            }
        }
    }
}
