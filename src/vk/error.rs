//! The Vulkan layer's own error: what the driver, the loader or the allocator
//! refused. The crate's [`crate::Error`] wraps it.
#![forbid(unsafe_code)]

use ash::vk;

/// What went wrong below the renderer, each with a message that names the problem.
#[derive(Debug, thiserror::Error)]
pub enum VkError {
    /// No Vulkan loader (`libvulkan.so.1`) or no driver behind it.
    #[error(
        "no Vulkan driver is installed: {0} (Debian/Ubuntu: apt-get install libvulkan1 mesa-vulkan-drivers)"
    )]
    NoVulkan(String),
    /// The loader works but no physical device is usable.
    #[error("no usable Vulkan device: {0}")]
    NoDevice(String),
    /// `--device NAME` matched no device.
    #[error("no Vulkan device matches {wanted:?}; available: {}", available.join(", "))]
    NoMatchingDevice {
        /// The name substring asked for.
        wanted: String,
        /// The names of the devices found.
        available: Vec<String>,
    },
    /// A layer that was asked for is not installed.
    #[error(
        "the Vulkan layer {0} is not installed (Debian/Ubuntu: apt-get install vulkan-validationlayers)"
    )]
    MissingLayer(String),
    /// A Vulkan call failed.
    #[error("{call} failed: {result}")]
    Vulkan {
        /// The Vulkan function that failed.
        call: &'static str,
        /// What it returned.
        result: vk::Result,
    },
    /// GPU memory allocation failed.
    #[error("GPU memory allocation for {what} failed: {source}")]
    Allocation {
        /// The object the memory was for.
        what: String,
        /// The allocator's error.
        #[source]
        source: gpu_allocator::AllocationError,
    },
    /// A wrapper was asked for something its object cannot do (a bug of the
    /// caller's, never of the user's input).
    #[error("invalid use of {0}")]
    Misuse(String),
}

/// The Vulkan layer's result type.
pub type Result<T, E = VkError> = std::result::Result<T, E>;

/// Extension for `ash` results: name the failing call.
pub(crate) trait VkResultExt<T> {
    fn vk(self, call: &'static str) -> Result<T>;
}

impl<T> VkResultExt<T> for std::result::Result<T, vk::Result> {
    fn vk(self, call: &'static str) -> Result<T> {
        self.map_err(|result| VkError::Vulkan { call, result })
    }
}
