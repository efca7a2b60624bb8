//! Storage images with their memory and view, one owner each.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::device::Device;
use super::error::{Result, VkError, VkResultExt as _};

/// How an image is used at a point of a command buffer: the stage, the access
/// and the layout.
pub type ImageUse = (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout);

/// A 2D image, its memory and a view of it.
pub struct Image {
    view: vk::ImageView,
    raw: vk::Image,
    allocation: Option<Allocation>,
    extent: vk::Extent2D,
    format: vk::Format,
    device: Arc<Device>,
}

impl std::fmt::Debug for Image {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Image").field("raw", &self.raw).field("extent", &self.extent).finish_non_exhaustive()
    }
}

impl Image {
    /// A device-local 2D image with one mip level, and a view of it.
    ///
    /// # Errors
    /// A Vulkan or allocation error; nothing leaks.
    pub fn new_2d(
        device: &Arc<Device>,
        extent: vk::Extent2D,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
        name: &str,
    ) -> Result<Self> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D { width: extent.width, height: extent.height, depth: 1 })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid device and create info.
        let raw = unsafe { device.raw().create_image(&info, None) }.vk("vkCreateImage")?;
        let mut image = Self {
            view: vk::ImageView::null(),
            raw,
            allocation: None,
            extent,
            format,
            device: Arc::clone(device),
        };
        device.set_name(raw, name);
        // SAFETY: raw is a live image of this device.
        let requirements = unsafe { device.raw().get_image_memory_requirements(raw) };
        let allocation = device
            .allocator()
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location: MemoryLocation::GpuOnly,
                linear: false,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|source| VkError::Allocation { what: name.to_owned(), source })?;
        // SAFETY: fresh allocation from the device's allocator, large enough.
        let bound = unsafe { device.raw().bind_image_memory(raw, allocation.memory(), allocation.offset()) };
        image.allocation = Some(allocation);
        bound.vk("vkBindImageMemory")?;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(Self::color_range());
        // SAFETY: the image is live and bound.
        image.view = unsafe { device.raw().create_image_view(&view_info, None) }.vk("vkCreateImageView")?;
        device.set_name(image.view, &format!("{name} view"));
        Ok(image)
    }

    /// A barrier moving the whole image from one use (stage, access, layout)
    /// to another.
    pub fn barrier(&self, from: ImageUse, to: ImageUse) -> vk::ImageMemoryBarrier2<'static> {
        vk::ImageMemoryBarrier2::default()
            .src_stage_mask(from.0)
            .src_access_mask(from.1)
            .old_layout(from.2)
            .dst_stage_mask(to.0)
            .dst_access_mask(to.1)
            .new_layout(to.2)
            .image(self.raw)
            .subresource_range(Self::color_range())
    }

    /// A buffer ↔ image copy of the whole image, the buffer tightly packed.
    pub fn whole_copy(&self) -> vk::BufferImageCopy {
        vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D { width: self.extent.width, height: self.extent.height, depth: 1 })
    }

    /// The whole colour subresource.
    pub fn color_range() -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            base_mip_level: 0,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        }
    }

    /// The raw image.
    #[must_use]
    pub fn raw(&self) -> vk::Image {
        self.raw
    }

    /// The view of the whole image.
    #[must_use]
    pub fn view(&self) -> vk::ImageView {
        self.view
    }

    /// Width and height.
    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    /// The pixel format.
    #[must_use]
    pub fn format(&self) -> vk::Format {
        self.format
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        // SAFETY: not in use any more; destroying a null view is allowed.
        unsafe { self.device.raw().destroy_image_view(self.view, None) };
        if let Some(allocation) = self.allocation.take() {
            let _ = self.device.allocator().free(allocation);
        }
        // SAFETY: as above.
        unsafe { self.device.raw().destroy_image(self.raw, None) };
    }
}
