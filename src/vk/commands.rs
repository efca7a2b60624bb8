//! One-time command submission with a fence, and timestamp queries.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::error::{Result, VkResultExt as _};
use super::owned::{CommandPool, Fence, QueryPool};

/// Records commands with `record`, submits them to the compute queue and waits
/// for them to finish. The pool, buffer and fence live only for this call.
///
/// # Errors
/// A Vulkan error from any step, or the error `record` returns.
pub fn submit_once(
    device: &Arc<Device>,
    name: &str,
    record: impl FnOnce(vk::CommandBuffer) -> Result<()>,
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
    record(cmd)?;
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

/// A pool of timestamp queries.
#[derive(Debug)]
pub struct Timestamps {
    pool: QueryPool,
    count: u32,
    period_ns: f64,
}

impl Timestamps {
    /// A pool of `count` timestamps.
    ///
    /// # Errors
    /// A Vulkan error.
    pub fn new(device: &Arc<Device>, count: u32, name: &str) -> Result<Self> {
        let info = vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(count);
        // SAFETY: valid device and create info.
        let pool = unsafe { device.raw().create_query_pool(&info, None) }.vk("vkCreateQueryPool")?;
        Ok(Self {
            pool: QueryPool::own(device, pool, name),
            count,
            period_ns: f64::from(device.limits().timestamp_period),
        })
    }

    /// Records a reset of every query (before any write in the same buffer).
    pub fn reset(&self, device: &Device, cmd: vk::CommandBuffer) {
        // SAFETY: cmd is recording; the pool has `count` queries.
        unsafe { device.raw().cmd_reset_query_pool(cmd, self.pool.raw(), 0, self.count) };
    }

    /// Records a timestamp write after all earlier work completes.
    pub fn write(&self, device: &Device, cmd: vk::CommandBuffer, index: u32) {
        // SAFETY: cmd is recording; index < count (checked by validation).
        unsafe {
            device.raw().cmd_write_timestamp2(
                cmd,
                vk::PipelineStageFlags2::ALL_COMMANDS,
                self.pool.raw(),
                index,
            );
        }
    }

    /// Milliseconds between timestamps `a` and `b`, once their submission finished.
    ///
    /// # Errors
    /// A Vulkan error.
    pub fn millis_between(&self, device: &Device, a: u32, b: u32) -> Result<f64> {
        let mut values = vec![0_u64; self.count as usize];
        // SAFETY: the submission that wrote them has completed (fence waited).
        unsafe {
            device.raw().get_query_pool_results(
                self.pool.raw(),
                0,
                &mut values,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .vk("vkGetQueryPoolResults")?;
        let ticks = values[b as usize].wrapping_sub(values[a as usize]);
        #[allow(clippy::cast_precision_loss)]
        Ok(ticks as f64 * self.period_ns / 1e6)
    }
}
