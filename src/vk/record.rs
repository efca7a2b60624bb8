//! One-time command submission with a fence, and safe command recording:
//! [`Recording`] is what [`submit_once`] hands
//! its closure. Each method borrows what it records for the recording's whole
//! lifetime, and `submit_once` waits for the submission before it returns, so
//! nothing recorded can be freed while the device may still use it. Barriers
//! are named by use ([`Access`]), not by raw stage and access masks.

use std::sync::Arc;

use ash::vk;

use super::buffer::{Buffer, BufferDesc};
use super::commands::Timestamps;
use super::device::Device;
use super::error::{Result, VkError, VkResultExt as _};
use super::image::{Image, ImageUse};
use super::owned::{CommandPool, Fence};
use super::pipeline::{BoundSet, ComputePipeline, GraphicsPipeline};

/// Records commands with `record`, submits them to the compute queue and waits
/// for them to finish. The pool, buffer and fence live only for this call;
/// what `record` records is borrowed for `'r`, which outlasts the call.
///
/// # Errors
/// A Vulkan error from any step, or the error `record` returns.
pub fn submit_once<'r>(
    device: &'r Arc<Device>,
    name: &str,
    record: impl FnOnce(&mut Recording<'r>) -> Result<()>,
) -> Result<()> {
    let raw = device.raw();
    let info = vk::CommandPoolCreateInfo::default()
        .queue_family_index(device.queue_family())
        .flags(vk::CommandPoolCreateFlags::TRANSIENT);
    // SAFETY: valid device.
    let pool = unsafe { raw.create_command_pool(&info, None) }.vk("vkCreateCommandPool")?;
    let pool = CommandPool::own(device, pool, &format!("{name} command pool"));
    let info = vk::CommandBufferAllocateInfo::default()
        .command_pool(pool.raw())
        .level(vk::CommandBufferLevel::PRIMARY)
        .command_buffer_count(1);
    // SAFETY: live pool; freed with it.
    let cmd = unsafe { raw.allocate_command_buffers(&info) }.vk("vkAllocateCommandBuffers")?[0];
    device.set_name(cmd, name);
    let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
    // SAFETY: fresh command buffer.
    unsafe { raw.begin_command_buffer(cmd, &begin) }.vk("vkBeginCommandBuffer")?;
    // SAFETY: cmd is recording, and the fence is waited for below, before 'r ends.
    record(&mut unsafe { Recording::new(device, cmd) })?;
    // SAFETY: recording was begun above.
    unsafe { raw.end_command_buffer(cmd) }.vk("vkEndCommandBuffer")?;
    let fence = Fence::new(device, &format!("{name} fence"))?;
    let cmds = [cmd];
    let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
    {
        let queue = device.queue();
        // SAFETY: the queue is locked; the command buffer is fully recorded.
        unsafe { raw.queue_submit(*queue, &submit, fence.raw()) }.vk("vkQueueSubmit")?;
    }
    // SAFETY: the fence was submitted above.
    let waited = unsafe { raw.wait_for_fences(&[fence.raw()], true, u64::MAX) }.vk("vkWaitForFences");
    if waited.is_err() {
        // Never free objects a submission may still use.
        // SAFETY: valid device.
        let _ = unsafe { raw.device_wait_idle() };
    }
    waited
}

/// A sampled single-channel float image holding `texels` (row by row,
/// `extent.width` a row), uploaded through a staging buffer and left in
/// SHADER_READ_ONLY_OPTIMAL layout for the compute and fragment stages.
///
/// # Errors
/// A Vulkan or allocation error, or a texel count that does not match.
pub fn upload_sampled_r32f(
    device: &Arc<Device>,
    extent: vk::Extent2D,
    texels: &[f32],
    name: &str,
) -> Result<Image> {
    if texels.len() != extent.width as usize * extent.height as usize {
        return Err(VkError::Misuse(format!("{name}: {} texels for {extent:?}", texels.len())));
    }
    let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
    let image = Image::new_2d(device, extent, vk::Format::R32_SFLOAT, usage, name)?;
    let bytes: &[u8] = bytemuck::cast_slice(texels);
    let mut staging = Buffer::new(
        device,
        &BufferDesc::upload(bytes.len() as u64, vk::BufferUsageFlags::TRANSFER_SRC),
        &format!("{name} staging"),
    )?;
    staging.write(bytes)?;
    submit_once(device, &format!("{name} upload"), |rec| {
        rec.barrier(&[], &[(&image, Access::Nothing, Access::CopyWrite)]);
        rec.copy_buffer_to_image(&staging, &image)?;
        rec.barrier(&[], &[(&image, Access::CopyWrite, Access::Sampled)]);
        Ok(())
    })?;
    Ok(image)
}

/// What a command does to a buffer or image, on either side of a barrier.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// Nothing before (an image's first use: its contents are undefined).
    Nothing,
    /// A compute shader's storage writes.
    ComputeWrite,
    /// A compute shader's storage reads.
    ComputeRead,
    /// A fragment shader's storage writes.
    FragmentWrite,
    /// A fragment shader's storage reads.
    FragmentRead,
    /// Sampled reads, from compute and fragment shaders.
    Sampled,
    /// Colour attachment writes.
    ColorAttachment,
    /// A copy's reads.
    CopyRead,
    /// A copy's writes.
    CopyWrite,
    /// The host's reads of mapped memory.
    HostRead,
}

impl Access {
    /// The stage and access masks.
    fn masks(self) -> (vk::PipelineStageFlags2, vk::AccessFlags2) {
        use vk::{AccessFlags2 as A, PipelineStageFlags2 as S};
        match self {
            Self::Nothing => (S::NONE, A::NONE),
            Self::ComputeWrite => (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE),
            Self::ComputeRead => (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ),
            Self::FragmentWrite => (S::FRAGMENT_SHADER, A::SHADER_STORAGE_WRITE),
            Self::FragmentRead => (S::FRAGMENT_SHADER, A::SHADER_STORAGE_READ),
            // SHADER_READ, not the narrower SHADER_SAMPLED_READ: the best-practices
            // check expects it for a SHADER_READ_ONLY_OPTIMAL image.
            Self::Sampled => (S::COMPUTE_SHADER | S::FRAGMENT_SHADER, A::SHADER_READ),
            Self::ColorAttachment => (S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_WRITE),
            Self::CopyRead => (S::COPY, A::TRANSFER_READ),
            Self::CopyWrite => (S::COPY, A::TRANSFER_WRITE),
            Self::HostRead => (S::HOST, A::HOST_READ),
        }
    }

    /// The stage, access and the layout an image is in for this use.
    fn image_use(self) -> ImageUse {
        let (stage, access) = self.masks();
        (stage, access, self.layout())
    }

    /// The layout an image is in for this use.
    fn layout(self) -> vk::ImageLayout {
        match self {
            Self::Nothing => vk::ImageLayout::UNDEFINED,
            Self::Sampled => vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            Self::ColorAttachment => vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            Self::CopyRead => vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            Self::CopyWrite => vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            Self::ComputeWrite
            | Self::ComputeRead
            | Self::FragmentWrite
            | Self::FragmentRead
            | Self::HostRead => vk::ImageLayout::GENERAL,
        }
    }
}

/// A command buffer being recorded for [`submit_once`]. `'r`: how long
/// everything it records must live, which covers the whole submission.
pub struct Recording<'r> {
    device: &'r Device,
    cmd: vk::CommandBuffer,
}

impl std::fmt::Debug for Recording<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recording").field("cmd", &self.cmd).finish_non_exhaustive()
    }
}

impl<'r> Recording<'r> {
    /// # Safety
    /// `cmd` is a primary command buffer of `device` in the recording state,
    /// and its submission is waited for before `'r` ends.
    pub(super) unsafe fn new(device: &'r Device, cmd: vk::CommandBuffer) -> Self {
        Self { device, cmd }
    }

    /// One barrier for each buffer and image, from one use to the next (an
    /// image also changes layout accordingly).
    pub fn barrier(
        &mut self,
        buffers: &[(&'r Buffer, Access, Access)],
        images: &[(&'r Image, Access, Access)],
    ) {
        let buffers: Vec<_> =
            buffers.iter().map(|(b, from, to)| b.barrier(from.masks(), to.masks())).collect();
        let images: Vec<_> =
            images.iter().map(|(image, from, to)| image.barrier(from.image_use(), to.image_use())).collect();
        let info =
            vk::DependencyInfo::default().buffer_memory_barriers(&buffers).image_memory_barriers(&images);
        // SAFETY: the buffer is recording (Recording::new); every handle is
        // borrowed for 'r, which outlasts the submission.
        unsafe { self.device.raw().cmd_pipeline_barrier2(self.cmd, &info) };
    }

    /// Binds `pipeline` and `set` and dispatches `groups` workgroups.
    ///
    /// # Errors
    /// [`VkError::Misuse`] where `set` was made for another pipeline's layout.
    pub fn dispatch(
        &mut self,
        pipeline: &'r ComputePipeline,
        set: &'r BoundSet,
        groups: [u32; 3],
    ) -> Result<()> {
        same_layout(set, pipeline.set_layout())?;
        let raw = self.device.raw();
        // SAFETY: as in `barrier`; the set was made for the pipeline's layout.
        unsafe {
            raw.cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw());
            raw.cmd_bind_descriptor_sets(
                self.cmd,
                vk::PipelineBindPoint::COMPUTE,
                pipeline.layout(),
                0,
                &[set.raw()],
                &[],
            );
            raw.cmd_dispatch(self.cmd, groups[0], groups[1], groups[2]);
        }
        Ok(())
    }

    /// Draws `pipeline`'s fullscreen triangle into all of `target` (which must
    /// be in the [`Access::ColorAttachment`] layout) with `set` bound.
    ///
    /// # Errors
    /// [`VkError::Misuse`] where `set` was made for another pipeline's layout.
    pub fn draw_fullscreen(
        &mut self,
        pipeline: &'r GraphicsPipeline,
        set: &'r BoundSet,
        target: &'r Image,
    ) -> Result<()> {
        same_layout(set, pipeline.set_layout())?;
        let extent = target.extent();
        let attachments = [vk::RenderingAttachmentInfo::default()
            .image_view(target.view())
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::DONT_CARE)
            .store_op(vk::AttachmentStoreOp::STORE)];
        let area = vk::Rect2D { offset: vk::Offset2D { x: 0, y: 0 }, extent };
        let rendering =
            vk::RenderingInfo::default().render_area(area).layer_count(1).color_attachments(&attachments);
        #[allow(clippy::cast_precision_loss)]
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: extent.width as f32,
            height: extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let raw = self.device.raw();
        // SAFETY: as in `dispatch`; rendering begins and ends here.
        unsafe {
            raw.cmd_begin_rendering(self.cmd, &rendering);
            raw.cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.raw());
            raw.cmd_bind_descriptor_sets(
                self.cmd,
                vk::PipelineBindPoint::GRAPHICS,
                pipeline.layout(),
                0,
                &[set.raw()],
                &[],
            );
            raw.cmd_set_viewport(self.cmd, 0, &[viewport]);
            raw.cmd_set_scissor(self.cmd, 0, &[area]);
            raw.cmd_draw(self.cmd, 3, 1, 0, 0);
            raw.cmd_end_rendering(self.cmd);
        }
        Ok(())
    }

    /// Copies `size` bytes from the start of `from` to `offset` in `to`.
    ///
    /// # Errors
    /// [`VkError::Misuse`] where either buffer is too small.
    pub fn copy_buffer(&mut self, from: &'r Buffer, to: &'r Buffer, offset: u64, size: u64) -> Result<()> {
        if size > from.size() || offset.checked_add(size).map_or(true, |end| end > to.size()) {
            return Err(VkError::Misuse(format!(
                "a buffer copy of {size} bytes to offset {offset}: from {} bytes into {}",
                from.size(),
                to.size()
            )));
        }
        let region = vk::BufferCopy { src_offset: 0, dst_offset: offset, size };
        // SAFETY: as in `barrier`; the region lies inside both buffers.
        unsafe { self.device.raw().cmd_copy_buffer(self.cmd, from.raw(), to.raw(), &[region]) };
        Ok(())
    }

    /// Copies all of `from` (in the [`Access::CopyRead`] layout) to the start
    /// of `to`, tightly packed.
    ///
    /// # Errors
    /// [`VkError::Misuse`] where `to` is too small.
    pub fn copy_image_to_buffer(&mut self, from: &'r Image, to: &'r Buffer) -> Result<()> {
        check_fits(from, to)?;
        // SAFETY: as in `barrier`; the buffer holds the whole image.
        unsafe {
            self.device.raw().cmd_copy_image_to_buffer(
                self.cmd,
                from.raw(),
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                to.raw(),
                &[from.whole_copy()],
            );
        }
        Ok(())
    }

    /// Copies the start of `from`, tightly packed, to all of `to` (in the
    /// [`Access::CopyWrite`] layout).
    ///
    /// # Errors
    /// [`VkError::Misuse`] where `from` is too small.
    pub fn copy_buffer_to_image(&mut self, from: &'r Buffer, to: &'r Image) -> Result<()> {
        check_fits(to, from)?;
        // SAFETY: as in `barrier`; the buffer holds the whole image.
        unsafe {
            self.device.raw().cmd_copy_buffer_to_image(
                self.cmd,
                from.raw(),
                to.raw(),
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[to.whole_copy()],
            );
        }
        Ok(())
    }

    /// Resets every query of `stamps` (before any is written in this recording).
    pub fn reset_timestamps(&mut self, stamps: &'r Timestamps) {
        // SAFETY: as in `barrier`; the range is the pool's.
        unsafe { self.device.raw().cmd_reset_query_pool(self.cmd, stamps.raw(), 0, stamps.count()) };
    }

    /// Writes timestamp `index` of `stamps` once all earlier commands have
    /// passed the stage of `after` (the work being timed).
    ///
    /// # Errors
    /// [`VkError::Misuse`] for an index past the pool.
    pub fn timestamp(&mut self, stamps: &'r Timestamps, index: u32, after: Access) -> Result<()> {
        if index >= stamps.count() {
            return Err(VkError::Misuse(format!("timestamp {index} of a pool of {}", stamps.count())));
        }
        // SAFETY: as in `barrier`; the index lies in the pool.
        unsafe {
            self.device.raw().cmd_write_timestamp2(self.cmd, after.masks().0, stamps.raw(), index);
        }
        Ok(())
    }
}

/// Whether `set` was made for `layout`.
fn same_layout(set: &BoundSet, layout: vk::DescriptorSetLayout) -> Result<()> {
    if set.set_layout() == layout {
        Ok(())
    } else {
        Err(VkError::Misuse("a descriptor set bound with a pipeline of another layout".into()))
    }
}

/// Whether `buffer` holds all of `image`, tightly packed.
fn check_fits(image: &Image, buffer: &Buffer) -> Result<()> {
    let texel = match image.format() {
        vk::Format::R32G32B32A32_SFLOAT => 16,
        vk::Format::R32_SFLOAT => 4,
        other => return Err(VkError::Misuse(format!("a copy of an image of format {other:?}"))),
    };
    let extent = image.extent();
    let bytes = u64::from(extent.width) * u64::from(extent.height) * texel;
    if bytes > buffer.size() {
        return Err(VkError::Misuse(format!(
            "a {bytes}-byte image copied with a {}-byte buffer",
            buffer.size()
        )));
    }
    Ok(())
}
