//! Buffers with their memory, one owner each.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::device::Device;
use super::error::{Result, VkError, VkResultExt as _};

/// What to create a [`Buffer`] with.
#[derive(Clone, Debug)]
pub struct BufferDesc {
    /// Size in bytes.
    pub size: u64,
    /// Usage flags.
    pub usage: vk::BufferUsageFlags,
    /// Where the memory lives.
    pub location: MemoryLocation,
}

impl BufferDesc {
    /// A device-local buffer.
    #[must_use]
    pub fn gpu_only(size: u64, usage: vk::BufferUsageFlags) -> Self {
        Self { size, usage, location: MemoryLocation::GpuOnly }
    }

    /// A host-visible buffer the host writes and the GPU reads.
    #[must_use]
    pub fn upload(size: u64, usage: vk::BufferUsageFlags) -> Self {
        Self { size, usage, location: MemoryLocation::CpuToGpu }
    }

    /// A host-visible buffer the GPU writes and the host reads.
    #[must_use]
    pub fn readback(size: u64) -> Self {
        Self { size, usage: vk::BufferUsageFlags::TRANSFER_DST, location: MemoryLocation::GpuToCpu }
    }
}

/// A buffer and its memory.
pub struct Buffer {
    raw: vk::Buffer,
    allocation: Option<Allocation>,
    size: u64,
    device: Arc<Device>,
}

impl std::fmt::Debug for Buffer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Buffer").field("raw", &self.raw).field("size", &self.size).finish_non_exhaustive()
    }
}

impl Buffer {
    /// Creates a buffer, allocates and binds its memory, and names both.
    ///
    /// # Errors
    /// A Vulkan or allocation error; nothing leaks.
    pub fn new(device: &Arc<Device>, desc: &BufferDesc, name: &str) -> Result<Self> {
        let info = vk::BufferCreateInfo::default()
            .size(desc.size)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid device and create info.
        let raw = unsafe { device.raw().create_buffer(&info, None) }.vk("vkCreateBuffer")?;
        // Owned from here on: an early return destroys it.
        let mut buffer = Self { raw, allocation: None, size: desc.size, device: Arc::clone(device) };
        device.set_name(raw, name);
        // SAFETY: raw is a live buffer of this device.
        let requirements = unsafe { device.raw().get_buffer_memory_requirements(raw) };
        let allocation = device
            .allocator()
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location: desc.location,
                linear: true,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|source| VkError::Allocation { what: name.to_owned(), source })?;
        // SAFETY: fresh allocation from the device's allocator, large enough.
        let bound = unsafe { device.raw().bind_buffer_memory(raw, allocation.memory(), allocation.offset()) };
        buffer.allocation = Some(allocation);
        bound.vk("vkBindBufferMemory")?;
        Ok(buffer)
    }

    /// The raw handle.
    #[must_use]
    pub fn raw(&self) -> vk::Buffer {
        self.raw
    }

    /// A barrier over the whole buffer from one use (stage, access) to another.
    pub fn barrier(
        &self,
        from: (vk::PipelineStageFlags2, vk::AccessFlags2),
        to: (vk::PipelineStageFlags2, vk::AccessFlags2),
    ) -> vk::BufferMemoryBarrier2<'static> {
        vk::BufferMemoryBarrier2::default()
            .src_stage_mask(from.0)
            .src_access_mask(from.1)
            .dst_stage_mask(to.0)
            .dst_access_mask(to.1)
            .buffer(self.raw)
            .size(vk::WHOLE_SIZE)
    }

    /// Size in bytes.
    #[must_use]
    pub fn size(&self) -> u64 {
        self.size
    }

    /// The mapped bytes of a host-visible buffer.
    ///
    /// # Errors
    /// [`VkError::Misuse`] if the buffer is not host-visible.
    pub fn mapped(&self) -> Result<&[u8]> {
        let len = usize::try_from(self.size).map_err(|_| VkError::Misuse("buffer too large".into()))?;
        self.allocation
            .as_ref()
            .and_then(Allocation::mapped_slice)
            .map(|s| &s[..len])
            .ok_or_else(|| VkError::Misuse("buffer is not host-visible".into()))
    }

    /// Copies `data` to the start of a host-visible buffer.
    ///
    /// # Errors
    /// [`VkError::Misuse`] if the buffer is not host-visible or too small.
    pub fn write(&mut self, data: &[u8]) -> Result<()> {
        let slice = self
            .allocation
            .as_mut()
            .and_then(Allocation::mapped_slice_mut)
            .ok_or_else(|| VkError::Misuse("buffer is not host-visible".into()))?;
        let dest = slice
            .get_mut(..data.len())
            .ok_or_else(|| VkError::Misuse(format!("{} bytes do not fit the buffer", data.len())))?;
        dest.copy_from_slice(data);
        Ok(())
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        if let Some(allocation) = self.allocation.take() {
            // A failure to free is a bookkeeping bug in the allocator; nothing to do.
            let _ = self.device.allocator().free(allocation);
        }
        // SAFETY: the buffer is no longer in use (submissions wait on fences).
        unsafe { self.device.raw().destroy_buffer(self.raw, None) };
    }
}
