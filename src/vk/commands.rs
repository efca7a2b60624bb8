//! Timestamp queries.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::error::{Result, VkResultExt as _};
use super::owned::QueryPool;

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

    /// The raw pool.
    pub(super) fn raw(&self) -> vk::QueryPool {
        self.pool.raw()
    }

    /// How many timestamps the pool holds.
    pub(super) fn count(&self) -> u32 {
        self.count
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
