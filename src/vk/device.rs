//! Physical-device choice, the logical device, its compute queue and allocator.

use std::ffi::CString;
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::error::{Result, VkError, VkResultExt as _};
use super::instance::Instance;

/// A physical device as the user sees it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DeviceInfo {
    /// `deviceName`.
    pub name: String,
    /// "discrete", "integrated", "virtual", "cpu" or "other".
    pub kind: &'static str,
    /// Vulkan version, "major.minor.patch".
    pub api_version: String,
    /// Why the device cannot be used, if it cannot.
    pub unusable: Option<String>,
}

impl DeviceInfo {
    /// Whether the device is a CPU (lavapipe): the renderer schedules and
    /// specialises its shaders for SIMD lanes under one mask there.
    #[must_use]
    pub fn is_cpu(&self) -> bool {
        self.kind == "cpu"
    }
}

struct Candidate {
    physical: vk::PhysicalDevice,
    info: DeviceInfo,
    rank: u32,
    queue_family: u32,
    dynamic_rendering: bool,
    /// Fragment-stage storage writes and subgroup votes: what the fragment
    /// pipeline needs besides dynamic rendering.
    fragment_stores: bool,
    /// `VK_KHR_swapchain` is offered.
    swapchain: bool,
}

fn kind_and_rank(t: vk::PhysicalDeviceType) -> (&'static str, u32) {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => ("discrete", 0),
        vk::PhysicalDeviceType::INTEGRATED_GPU => ("integrated", 1),
        vk::PhysicalDeviceType::VIRTUAL_GPU => ("virtual", 2),
        vk::PhysicalDeviceType::CPU => ("cpu", 3),
        _ => ("other", 4),
    }
}

fn candidates(instance: &Instance) -> Result<Vec<Candidate>> {
    let raw = instance.raw();
    // SAFETY: valid instance.
    let physicals = unsafe { raw.enumerate_physical_devices() }.vk("vkEnumeratePhysicalDevices")?;
    let mut out = Vec::new();
    for physical in physicals {
        // SAFETY: handle from enumerate_physical_devices.
        let props = unsafe { raw.get_physical_device_properties(physical) };
        let name =
            props.device_name_as_c_str().map_or_else(|_| "?".into(), |n| n.to_string_lossy().into_owned());
        let (kind, rank) = kind_and_rank(props.device_type);
        let v = props.api_version;
        let api_version =
            format!("{}.{}.{}", vk::api_version_major(v), vk::api_version_minor(v), vk::api_version_patch(v));
        // SAFETY: as above.
        let families = unsafe { raw.get_physical_device_queue_family_properties(physical) };
        let queue_family = families
            .iter()
            .position(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE) && f.timestamp_valid_bits > 0)
            .or_else(|| families.iter().position(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE)));
        let mut v13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut features = vk::PhysicalDeviceFeatures2::default().push_next(&mut v13);
        if v >= vk::API_VERSION_1_3 {
            // SAFETY: as above; a 1.3 device answers 1.1 feature queries.
            unsafe { raw.get_physical_device_features2(physical, &mut features) };
        }
        let fragment_stores = features.features.fragment_stores_and_atomics == vk::TRUE;
        // The bound tests count the skips a whole subgroup makes (subgroupAll).
        let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
        if v >= vk::API_VERSION_1_3 {
            let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut subgroup);
            // SAFETY: as above.
            unsafe { raw.get_physical_device_properties2(physical, &mut props2) };
        }
        let votes = |stage| {
            subgroup.supported_operations.contains(vk::SubgroupFeatureFlags::VOTE)
                && subgroup.supported_stages.contains(stage)
        };
        let dynamic_rendering = v13.dynamic_rendering == vk::TRUE;
        let unusable = if v < vk::API_VERSION_1_3 {
            Some(format!("Vulkan {api_version} < 1.3"))
        } else if queue_family.is_none() {
            Some("no compute queue".to_owned())
        } else if v13.maintenance4 == vk::FALSE {
            Some("no maintenance4".to_owned())
        } else if v13.synchronization2 == vk::FALSE {
            Some("no synchronization2".to_owned())
        } else if !votes(vk::ShaderStageFlags::COMPUTE) {
            Some("no subgroup vote in compute shaders".to_owned())
        } else {
            None
        };
        let graphics =
            queue_family.is_some_and(|i| families[i].queue_flags.contains(vk::QueueFlags::GRAPHICS));
        // SAFETY: as above.
        let device_ext = unsafe { raw.enumerate_device_extension_properties(physical) }.unwrap_or_default();
        let swapchain = device_ext
            .iter()
            .any(|p| p.extension_name_as_c_str().is_ok_and(|n| n == ash::khr::swapchain::NAME));
        out.push(Candidate {
            physical,
            info: DeviceInfo { name, kind, api_version, unusable },
            rank,
            queue_family: u32::try_from(queue_family.unwrap_or(0)).unwrap_or(0),
            dynamic_rendering: graphics && dynamic_rendering,
            fragment_stores: graphics && fragment_stores && votes(vk::ShaderStageFlags::FRAGMENT),
            swapchain,
        });
    }
    Ok(out)
}

/// Every physical device, usable or not, in order of preference.
///
/// # Errors
/// A Vulkan error from enumeration.
pub fn list_devices(instance: &Instance) -> Result<Vec<DeviceInfo>> {
    let mut c = candidates(instance)?;
    c.sort_by_key(|c| (c.info.unusable.is_some(), c.rank));
    Ok(c.into_iter().map(|c| c.info).collect())
}

/// Limits of the chosen device that the renderer checks requests against.
#[derive(Clone, Copy, Debug)]
pub struct DeviceLimits {
    /// `maxImageDimension2D`.
    pub max_image_dimension_2d: u32,
    /// `maxStorageBufferRange`.
    pub max_storage_buffer_range: u32,
    /// `maxComputeWorkGroupCount`.
    pub max_compute_work_group_count: [u32; 3],
    /// Nanoseconds per timestamp tick.
    pub timestamp_period: f32,
    /// Subgroup size in compute shaders.
    pub subgroup_size: u32,
    /// Size of the largest device-local memory heap in bytes.
    pub device_local_heap: u64,
    /// The fragment pipeline can run: a graphics queue, dynamic rendering and
    /// fragment-stage storage writes.
    pub fragment_pipeline: bool,
}

/// The logical device with its compute queue and memory allocator.
pub struct Device {
    allocator: ManuallyDrop<Mutex<Allocator>>,
    raw: ash::Device,
    debug_utils: Option<ash::ext::debug_utils::Device>,
    physical: vk::PhysicalDevice,
    queue: Mutex<vk::Queue>,
    queue_family: u32,
    info: DeviceInfo,
    limits: DeviceLimits,
    /// `VK_KHR_swapchain` is on.
    swapchain: bool,
    instance: Arc<Instance>,
}

impl std::fmt::Debug for Device {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Device").field("name", &self.info.name).finish_non_exhaustive()
    }
}

impl Device {
    /// Picks a device (discrete, then integrated, then virtual, then CPU; or the
    /// first whose name contains `wanted`, ignoring case) and creates it.
    ///
    /// # Errors
    /// [`VkError::NoDevice`], [`VkError::NoMatchingDevice`] or a Vulkan error.
    pub fn new(instance: &Arc<Instance>, wanted: Option<&str>) -> Result<Arc<Self>> {
        let mut all = candidates(instance)?;
        if all.is_empty() {
            return Err(VkError::NoDevice("the Vulkan loader found no physical device".into()));
        }
        all.sort_by_key(|c| c.rank);
        let chosen = match wanted {
            Some(w) => {
                let lw = w.to_lowercase();
                let found = all.iter().position(|c| c.info.name.to_lowercase().contains(&lw));
                let Some(i) = found else {
                    return Err(VkError::NoMatchingDevice {
                        wanted: w.to_owned(),
                        available: all.iter().map(|c| c.info.name.clone()).collect(),
                    });
                };
                if let Some(why) = &all[i].info.unusable {
                    return Err(VkError::NoDevice(format!("{} cannot be used: {why}", all[i].info.name)));
                }
                all.swap_remove(i)
            }
            None => {
                let Some(i) = all.iter().position(|c| c.info.unusable.is_none()) else {
                    let list: Vec<String> = all
                        .iter()
                        .map(|c| format!("{} ({})", c.info.name, c.info.unusable.as_deref().unwrap_or("")))
                        .collect();
                    return Err(VkError::NoDevice(list.join(", ")));
                };
                all.swap_remove(i)
            }
        };
        Self::create(instance, chosen)
    }

    fn create(instance: &Arc<Instance>, c: Candidate) -> Result<Arc<Self>> {
        let raw_instance = instance.raw();
        let priorities = [1.0_f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(c.queue_family)
            .queue_priorities(&priorities)];
        // maintenance4: SPIR-V 1.6 LocalSizeId; synchronization2: barriers and timestamps.
        let mut v13 = vk::PhysicalDeviceVulkan13Features::default()
            .maintenance4(true)
            .synchronization2(true)
            .dynamic_rendering(c.dynamic_rendering);
        // Fragment-stage storage writes carry the per-pixel data in the fragment pipeline.
        let features = vk::PhysicalDeviceFeatures::default().fragment_stores_and_atomics(c.fragment_stores);
        // Presenting to a window, where the instance can make its surface.
        let swapchain = instance.has_surface() && c.swapchain;
        let extensions = if swapchain { vec![ash::khr::swapchain::NAME.as_ptr()] } else { Vec::new() };
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_features(&features)
            .enabled_extension_names(&extensions)
            .push_next(&mut v13);
        // SAFETY: valid physical device; the create info refers to live locals.
        let raw = unsafe { raw_instance.create_device(c.physical, &info, None) }.vk("vkCreateDevice")?;
        // The allocator must exist before `Device` can own `raw`; if it fails,
        // destroy the device here so no handle leaks.
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: raw_instance.clone(),
            device: raw.clone(),
            physical_device: c.physical,
            debug_settings: gpu_allocator::AllocatorDebugSettings::default(),
            buffer_device_address: false,
            allocation_sizes: gpu_allocator::AllocationSizes::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: nothing was created from the device yet.
                unsafe { raw.destroy_device(None) };
                return Err(VkError::Allocation { what: "the allocator".into(), source });
            }
        };
        // SAFETY: family and index were requested above.
        let queue = unsafe { raw.get_device_queue(c.queue_family, 0) };
        let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut subgroup);
        // SAFETY: valid physical device of a 1.3 implementation.
        unsafe { raw_instance.get_physical_device_properties2(c.physical, &mut props2) };
        let limits = props2.properties.limits;
        // SAFETY: as above.
        let memory = unsafe { raw_instance.get_physical_device_memory_properties(c.physical) };
        let device_local_heap = memory
            .memory_heaps_as_slice()
            .iter()
            .filter(|h| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
            .map(|h| h.size)
            .max()
            .unwrap_or(0);
        let limits = DeviceLimits {
            max_image_dimension_2d: limits.max_image_dimension2_d,
            max_storage_buffer_range: limits.max_storage_buffer_range,
            max_compute_work_group_count: limits.max_compute_work_group_count,
            timestamp_period: limits.timestamp_period,
            subgroup_size: subgroup.subgroup_size.max(1),
            device_local_heap,
            fragment_pipeline: c.dynamic_rendering && c.fragment_stores,
        };
        let debug_utils =
            instance.has_debug_utils().then(|| ash::ext::debug_utils::Device::new(raw_instance, &raw));
        let device = Arc::new(Self {
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            raw,
            debug_utils,
            physical: c.physical,
            queue: Mutex::new(queue),
            queue_family: c.queue_family,
            info: c.info,
            limits,
            swapchain,
            instance: Arc::clone(instance),
        });
        device.set_name(queue, "compute queue");
        Ok(device)
    }

    /// Whether it can present to a window (`VK_KHR_swapchain` on, the instance's surfaces too).
    #[must_use]
    pub fn has_swapchain(&self) -> bool {
        self.swapchain
    }

    /// The raw `ash` device.
    #[must_use]
    pub fn raw(&self) -> &ash::Device {
        &self.raw
    }

    /// The instance this device came from.
    #[must_use]
    pub fn instance(&self) -> &Arc<Instance> {
        &self.instance
    }

    /// The physical device.
    #[must_use]
    pub fn physical(&self) -> vk::PhysicalDevice {
        self.physical
    }

    /// Name, kind and version of the device.
    #[must_use]
    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    /// Limits the renderer checks requests against.
    #[must_use]
    pub fn limits(&self) -> &DeviceLimits {
        &self.limits
    }

    /// The compute queue's family index.
    #[must_use]
    pub fn queue_family(&self) -> u32 {
        self.queue_family
    }

    /// Locks the compute queue for a submission.
    pub(crate) fn queue(&self) -> MutexGuard<'_, vk::Queue> {
        self.queue.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Locks the allocator.
    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        self.allocator.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Gives a Vulkan object a debug name (shown in validation messages and tools).
    /// A no-op without `VK_EXT_debug_utils`.
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(loader) = &self.debug_utils else { return };
        let Ok(name) = CString::new(name) else { return };
        let info = vk::DebugUtilsObjectNameInfoEXT::default().object_handle(handle).object_name(&name);
        // SAFETY: the handle belongs to this device; naming never affects behaviour,
        // so a failure is ignored.
        let _ = unsafe { loader.set_debug_utils_object_name(&info) };
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: all children hold an Arc<Device>, so none is left; wait for the
        // queue anyway in case a submission is still running.
        unsafe {
            let _ = self.raw.device_wait_idle();
        }
        // The allocator frees its memory blocks through the device: drop it first.
        // SAFETY: dropped exactly once, here.
        unsafe { ManuallyDrop::drop(&mut self.allocator) };
        // SAFETY: nothing created from the device remains.
        unsafe { self.raw.destroy_device(None) };
    }
}
