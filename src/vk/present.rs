//! Frames shown in an X11 window through a swapchain (`marcher view`): the
//! window's surface, a swapchain of its size, and for each frame a copy of its
//! 8-bit sRGB pixels from a host-visible buffer into the image to show.

use std::ffi::c_void;
use std::sync::Arc;

use ash::vk;

use super::buffer::{Buffer, BufferDesc};
use super::device::Device;
use super::error::{Result, VkError, VkResultExt as _};
use super::owned::{CommandPool, Fence};

/// The formats a frame's bytes copy into unchanged, blue first or red first.
const FORMATS: [(vk::Format, bool); 4] = [
    (vk::Format::B8G8R8A8_UNORM, true),
    (vk::Format::B8G8R8A8_SRGB, true),
    (vk::Format::R8G8B8A8_UNORM, false),
    (vk::Format::R8G8B8A8_SRGB, false),
];

/// Shows frames in one X11 window. Drop it before the window.
pub struct Presenter {
    // Declared in drop order: the swapchain's objects, then the surface.
    swapchain: Swapchain,
    staging: Option<Buffer>,
    fence: Fence,
    // Owns `cmd`.
    _pool: CommandPool,
    cmd: vk::CommandBuffer,
    acquired: vk::Semaphore,
    surface: vk::SurfaceKHR,
    surface_fn: ash::khr::surface::Instance,
    swapchain_fn: ash::khr::swapchain::Device,
    device: Arc<Device>,
}

/// A swapchain, its images, one semaphore per image (signalled when its copy
/// is done, waited on by its present) and its extent.
struct Swapchain {
    raw: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    rendered: Vec<vk::Semaphore>,
    extent: vk::Extent2D,
    blue_first: bool,
}

impl std::fmt::Debug for Presenter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Presenter").field("extent", &self.swapchain.extent).finish_non_exhaustive()
    }
}

fn semaphore(device: &Device) -> Result<vk::Semaphore> {
    // SAFETY: valid device.
    unsafe { device.raw().create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }
        .vk("vkCreateSemaphore")
}

impl Presenter {
    /// A presenter for the Xlib window `window` of the display `display`.
    ///
    /// # Safety
    /// `display` is a live Xlib `Display*` and `window` a window on it, both
    /// alive until the presenter is dropped.
    ///
    /// # Errors
    /// [`VkError::NoDevice`] where the device or instance cannot present (no
    /// surface extensions, or the queue cannot present to this window), or a
    /// Vulkan error.
    pub unsafe fn new(device: &Arc<Device>, display: *mut c_void, window: u64) -> Result<Self> {
        if !device.has_swapchain() {
            return Err(VkError::NoDevice(format!(
                "{} cannot present to a window here (no VK_KHR_xlib_surface or VK_KHR_swapchain)",
                device.info().name
            )));
        }
        let instance = device.instance();
        let xlib = ash::khr::xlib_surface::Instance::new(instance.entry(), instance.raw());
        let info = vk::XlibSurfaceCreateInfoKHR::default().dpy(display.cast()).window(window);
        // SAFETY: the caller vouches for the display and window.
        let surface = unsafe { xlib.create_xlib_surface(&info, None) }.vk("vkCreateXlibSurfaceKHR")?;
        let surface_fn = ash::khr::surface::Instance::new(instance.entry(), instance.raw());
        let destroy_surface = |e| {
            // SAFETY: nothing else uses the surface yet.
            unsafe { surface_fn.destroy_surface(surface, None) };
            e
        };
        // SAFETY: valid physical device, family and surface.
        let supported = unsafe {
            surface_fn.get_physical_device_surface_support(device.physical(), device.queue_family(), surface)
        }
        .vk("vkGetPhysicalDeviceSurfaceSupportKHR")
        .map_err(destroy_surface)?;
        if !supported {
            return Err(destroy_surface(VkError::NoDevice(format!(
                "{}'s queue cannot present to this window",
                device.info().name
            ))));
        }
        let raw = device.raw();
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family())
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid device.
        let pool = unsafe { raw.create_command_pool(&pool_info, None) }
            .vk("vkCreateCommandPool")
            .map_err(destroy_surface)?;
        let pool = CommandPool::own(device, pool, "present command pool");
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool.raw())
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: live pool; the buffer goes with it.
        let cmd = unsafe { raw.allocate_command_buffers(&alloc) }
            .vk("vkAllocateCommandBuffers")
            .map_err(destroy_surface)?[0];
        let fence = Fence::new(device, "present fence").map_err(destroy_surface)?;
        let acquired = semaphore(device).map_err(destroy_surface)?;
        let swapchain_fn = ash::khr::swapchain::Device::new(instance.raw(), raw);
        let empty = Swapchain {
            raw: vk::SwapchainKHR::null(),
            images: Vec::new(),
            rendered: Vec::new(),
            extent: vk::Extent2D::default(),
            blue_first: true,
        };
        Ok(Self {
            swapchain: empty,
            staging: None,
            fence,
            _pool: pool,
            cmd,
            acquired,
            surface,
            surface_fn,
            swapchain_fn,
            device: Arc::clone(device),
        })
    }

    /// Makes the swapchain for a `width`×`height` window, replacing the old.
    fn recreate(&mut self, width: u32, height: u32) -> Result<()> {
        let device = &self.device;
        // SAFETY: valid physical device and surface.
        let caps = unsafe {
            self.surface_fn.get_physical_device_surface_capabilities(device.physical(), self.surface)
        }
        .vk("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")?;
        // SAFETY: as above.
        let formats =
            unsafe { self.surface_fn.get_physical_device_surface_formats(device.physical(), self.surface) }
                .vk("vkGetPhysicalDeviceSurfaceFormatsKHR")?;
        let Some((format, color_space, blue_first)) = FORMATS.iter().find_map(|(f, blue)| {
            formats.iter().find(|s| s.format == *f).map(|s| (s.format, s.color_space, *blue))
        }) else {
            return Err(VkError::NoDevice("the window offers no 8-bit RGBA or BGRA format".into()));
        };
        if !caps.supported_usage_flags.contains(vk::ImageUsageFlags::TRANSFER_DST) {
            return Err(VkError::NoDevice("the window's images cannot be copied into".into()));
        }
        let extent = if caps.current_extent.width == u32::MAX {
            vk::Extent2D {
                width: width.clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: height.clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        } else {
            caps.current_extent
        };
        let count = (caps.min_image_count + 1).min(if caps.max_image_count == 0 {
            u32::MAX
        } else {
            caps.max_image_count
        });
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(self.surface)
            .min_image_count(count)
            .image_format(format)
            .image_color_space(color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(vk::ImageUsageFlags::TRANSFER_DST)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(vk::PresentModeKHR::FIFO)
            .clipped(true)
            .old_swapchain(self.swapchain.raw);
        // SAFETY: the old swapchain's images are idle (every present is waited for).
        let raw = unsafe { self.swapchain_fn.create_swapchain(&info, None) }.vk("vkCreateSwapchainKHR")?;
        // SAFETY: the new swapchain came from this device.
        let images = unsafe { self.swapchain_fn.get_swapchain_images(raw) };
        let old = std::mem::replace(
            &mut self.swapchain,
            Swapchain { raw, images: Vec::new(), rendered: Vec::new(), extent, blue_first },
        );
        self.destroy(old);
        self.swapchain.images = images.vk("vkGetSwapchainImagesKHR")?;
        for _ in 0..self.swapchain.images.len() {
            let s = semaphore(device)?;
            self.swapchain.rendered.push(s);
        }
        Ok(())
    }

    /// Destroys a swapchain that no submission or present uses any more.
    fn destroy(&self, old: Swapchain) {
        // SAFETY: valid device; waiting makes the old images and semaphores idle.
        let _ = unsafe { self.device.raw().device_wait_idle() };
        for s in old.rendered {
            // SAFETY: idle, owned here.
            unsafe { self.device.raw().destroy_semaphore(s, None) };
        }
        if old.raw != vk::SwapchainKHR::null() {
            // SAFETY: idle, owned here, replaced.
            unsafe { self.swapchain_fn.destroy_swapchain(old.raw, None) };
        }
    }

    /// Shows `rgba`, `width`×`height` 8-bit sRGB pixels red first (a frame's
    /// [`crate::view::Frame::to_srgb8`], scaled to the window), in the window.
    /// A window whose size changed gets a new swapchain; a frame of another
    /// size than the swapchain's shows its top-left part.
    ///
    /// # Errors
    /// A Vulkan error, or [`VkError::NoDevice`] for a window it cannot show into.
    pub fn present(&mut self, rgba: &[u8], width: u32, height: u32) -> Result<()> {
        let want = vk::Extent2D { width, height };
        if self.swapchain.raw == vk::SwapchainKHR::null() || self.swapchain.extent != want {
            self.recreate(width, height)?;
        }
        let raw = self.device.raw().clone();
        // SAFETY: live swapchain and semaphore; the fence below keeps one acquire at a time.
        let acquired = unsafe {
            self.swapchain_fn.acquire_next_image(
                self.swapchain.raw,
                u64::MAX,
                self.acquired,
                vk::Fence::null(),
            )
        };
        let index = match acquired {
            Ok((i, _)) => i,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                // The window changed under us: a new swapchain, the frame next time.
                self.swapchain.extent = vk::Extent2D::default();
                return Ok(());
            }
            Err(result) => return Err(VkError::Vulkan { call: "vkAcquireNextImageKHR", result }),
        };
        let extent = self.swapchain.extent;
        let bytes = 4 * u64::from(extent.width) * u64::from(extent.height);
        if self.staging.as_ref().map_or(true, |b| b.size() < bytes) {
            self.staging = None;
            let desc = BufferDesc::upload(bytes, vk::BufferUsageFlags::TRANSFER_SRC);
            self.staging = Some(Buffer::new(&self.device, &desc, "present staging")?);
        }
        let Some(staging) = self.staging.as_mut() else { return Ok(()) };
        // The frame's rows into the image's, cut to it, in the image's channel order.
        let (fw, ew) = (width as usize, extent.width as usize);
        let mut texels = vec![0_u8; bytes as usize];
        for y in 0..(height.min(extent.height) as usize) {
            for x in 0..fw.min(ew) {
                let (s, d) = (4 * (y * fw + x), 4 * (y * ew + x));
                let p = &rgba[s..s + 4];
                let q =
                    if self.swapchain.blue_first { [p[2], p[1], p[0], 255] } else { [p[0], p[1], p[2], 255] };
                texels[d..d + 4].copy_from_slice(&q);
            }
        }
        staging.write(&texels)?;
        let image = self.swapchain.images[index as usize];
        let range = vk::ImageSubresourceRange::default()
            .aspect_mask(vk::ImageAspectFlags::COLOR)
            .level_count(1)
            .layer_count(1);
        let to_copy = vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .dst_stage_mask(vk::PipelineStageFlags2::COPY)
            .dst_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
            .image(image)
            .subresource_range(range);
        let to_present = vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::NONE)
            .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
            .new_layout(vk::ImageLayout::PRESENT_SRC_KHR)
            .image(image)
            .subresource_range(range);
        let region = vk::BufferImageCopy::default()
            .image_subresource(
                vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::COLOR).layer_count(1),
            )
            .image_extent(vk::Extent3D { width: extent.width, height: extent.height, depth: 1 });
        let cmd = self.cmd;
        // SAFETY: the command buffer is idle (its last submission was waited
        // for); everything it names is alive until the fence below.
        unsafe {
            raw.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty()).vk("vkResetCommandBuffer")?;
            let begin =
                vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            raw.begin_command_buffer(cmd, &begin).vk("vkBeginCommandBuffer")?;
            let barriers = [to_copy];
            raw.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&barriers));
            raw.cmd_copy_buffer_to_image(
                cmd,
                staging.raw(),
                image,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            );
            let barriers = [to_present];
            raw.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&barriers));
            raw.end_command_buffer(cmd).vk("vkEndCommandBuffer")?;
        }
        let rendered = self.swapchain.rendered[index as usize];
        let waits = [vk::SemaphoreSubmitInfo::default()
            .semaphore(self.acquired)
            .stage_mask(vk::PipelineStageFlags2::COPY)];
        let signals = [vk::SemaphoreSubmitInfo::default()
            .semaphore(rendered)
            .stage_mask(vk::PipelineStageFlags2::COPY)];
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
        let submit = [vk::SubmitInfo2::default()
            .wait_semaphore_infos(&waits)
            .command_buffer_infos(&cmds)
            .signal_semaphore_infos(&signals)];
        let presented = {
            let queue = self.device.queue();
            // SAFETY: the queue is locked; the command buffer is recorded.
            unsafe { raw.queue_submit2(*queue, &submit, self.fence.raw()) }.vk("vkQueueSubmit2")?;
            let swapchains = [self.swapchain.raw];
            let indices = [index];
            let wait = [rendered];
            let info = vk::PresentInfoKHR::default()
                .wait_semaphores(&wait)
                .swapchains(&swapchains)
                .image_indices(&indices);
            // SAFETY: as above; the image was acquired and its copy submitted.
            unsafe { self.swapchain_fn.queue_present(*queue, &info) }
        };
        // SAFETY: the fence was submitted above.
        unsafe { raw.wait_for_fences(&[self.fence.raw()], true, u64::MAX) }.vk("vkWaitForFences")?;
        // SAFETY: signalled and no longer waited on.
        unsafe { raw.reset_fences(&[self.fence.raw()]) }.vk("vkResetFences")?;
        match presented {
            Ok(false) => Ok(()),
            // Suboptimal or out of date: a new swapchain for the next frame.
            Ok(true) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.swapchain.extent = vk::Extent2D::default();
                Ok(())
            }
            Err(result) => Err(VkError::Vulkan { call: "vkQueuePresentKHR", result }),
        }
    }
}

impl Drop for Presenter {
    fn drop(&mut self) {
        let old = std::mem::replace(
            &mut self.swapchain,
            Swapchain {
                raw: vk::SwapchainKHR::null(),
                images: Vec::new(),
                rendered: Vec::new(),
                extent: vk::Extent2D::default(),
                blue_first: true,
            },
        );
        self.destroy(old);
        // SAFETY: idle after the wait in `destroy`, owned here.
        unsafe { self.device.raw().destroy_semaphore(self.acquired, None) };
        // SAFETY: its swapchain is gone; the window outlives the presenter.
        unsafe { self.surface_fn.destroy_surface(self.surface, None) };
    }
}
