//! Vulkan entry, instance and debug messenger, owned together.

use std::ffi::{c_char, CStr};
use std::sync::Arc;

use ash::vk;

use super::debug::{self, MessageRecorder};
use super::error::{Result, VkError, VkResultExt as _};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// How to set up validation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Validation {
    /// No layer is enabled by the program (the user may still force one on
    /// through `VK_INSTANCE_LAYERS`; the messenger then reports to stderr).
    #[default]
    Off,
    /// Enable `VK_LAYER_KHRONOS_validation` with synchronization validation; a
    /// missing layer is an error.
    On,
    /// As `On`, and the layer's best-practices checks too.
    BestPractices,
}

/// What to create an [`Instance`] with.
#[derive(Clone, Debug)]
pub struct InstanceDesc {
    /// Validation layer setup.
    pub validation: Validation,
    /// Print recorded messages to stderr as they arrive.
    pub echo_messages: bool,
    /// Enable presenting to X11 windows (`VK_KHR_surface`, `VK_KHR_xlib_surface`)
    /// where the loader offers it, for [`super::Presenter`].
    pub surface: bool,
}

impl InstanceDesc {
    /// No validation; messages (from a layer forced on from outside) go to stderr.
    #[must_use]
    pub fn new() -> Self {
        Self { validation: Validation::Off, echo_messages: true, surface: false }
    }

    /// Validation and synchronization validation on; messages recorded quietly.
    #[must_use]
    pub fn validated() -> Self {
        Self { validation: Validation::On, echo_messages: false, surface: false }
    }
}

impl Default for InstanceDesc {
    fn default() -> Self {
        Self::new()
    }
}

/// The Vulkan entry (loaded at run time), instance and messenger.
pub struct Instance {
    // Field order is drop order after `Drop::drop`: the recorder must outlive the
    // instance because the chained messenger reports during vkDestroyInstance.
    raw: ash::Instance,
    debug_utils: Option<ash::ext::debug_utils::Instance>,
    messenger: vk::DebugUtilsMessengerEXT,
    recorder: Arc<MessageRecorder>,
    entry: ash::Entry,
    /// Whether the X11 surface extensions are on.
    surface: bool,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance").field("raw", &self.raw.handle()).finish_non_exhaustive()
    }
}

fn has_extension(props: &[vk::ExtensionProperties], name: &CStr) -> bool {
    props.iter().any(|p| p.extension_name_as_c_str().is_ok_and(|n| n == name))
}

impl Instance {
    /// Loads the Vulkan loader and creates an instance.
    ///
    /// # Errors
    /// [`VkError::NoVulkan`] when no loader is installed, [`VkError::MissingLayer`] when
    /// validation is asked for and not installed, [`VkError::Vulkan`] otherwise.
    pub fn new(desc: &InstanceDesc) -> Result<Arc<Self>> {
        // SAFETY: loading libvulkan runs its initialisers; we trust the system loader.
        let entry = unsafe { ash::Entry::load() }
            .map_err(|e| VkError::NoVulkan(format!("cannot load the Vulkan loader libvulkan.so.1 ({e})")))?;
        // SAFETY: plain query, no handles involved.
        let ext_props = unsafe { entry.enumerate_instance_extension_properties(None) }
            .vk("vkEnumerateInstanceExtensionProperties")?;
        let mut layers: Vec<*const c_char> = Vec::new();
        let mut extensions: Vec<*const c_char> = Vec::new();
        // Messages and object names only where a layer may speak: ours, or one
        // the user forced on through the loader's variables.
        let layer_from_env = ["VK_INSTANCE_LAYERS", "VK_LOADER_LAYERS_ENABLE"]
            .iter()
            .any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()));
        let mut has_debug_utils = (desc.validation != Validation::Off || layer_from_env)
            && has_extension(&ext_props, ash::ext::debug_utils::NAME);
        let mut has_validation_features = false;
        if desc.validation != Validation::Off {
            // SAFETY: plain query.
            let layer_props = unsafe { entry.enumerate_instance_layer_properties() }
                .vk("vkEnumerateInstanceLayerProperties")?;
            let found =
                layer_props.iter().any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION_LAYER));
            if !found {
                return Err(VkError::MissingLayer(VALIDATION_LAYER.to_string_lossy().into_owned()));
            }
            layers.push(VALIDATION_LAYER.as_ptr());
            // SAFETY: plain query of the layer's extensions.
            let layer_ext = unsafe { entry.enumerate_instance_extension_properties(Some(VALIDATION_LAYER)) }
                .vk("vkEnumerateInstanceExtensionProperties")?;
            has_debug_utils |= has_extension(&layer_ext, ash::ext::debug_utils::NAME);
            has_validation_features = has_extension(&layer_ext, ash::ext::validation_features::NAME);
            if has_validation_features {
                extensions.push(ash::ext::validation_features::NAME.as_ptr());
            }
        }
        if has_debug_utils {
            extensions.push(ash::ext::debug_utils::NAME.as_ptr());
        }
        let surface = desc.surface
            && has_extension(&ext_props, ash::khr::surface::NAME)
            && has_extension(&ext_props, ash::khr::xlib_surface::NAME);
        if surface {
            extensions.extend([ash::khr::surface::NAME.as_ptr(), ash::khr::xlib_surface::NAME.as_ptr()]);
        }

        let recorder = MessageRecorder::new(desc.echo_messages);
        let mut messenger_info = debug::messenger_info(&recorder);
        let enabled_features: &[_] = if desc.validation == Validation::BestPractices {
            &[
                vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION,
                vk::ValidationFeatureEnableEXT::BEST_PRACTICES,
            ]
        } else {
            &[vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION]
        };
        let mut validation_features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(enabled_features);
        let app_info = vk::ApplicationInfo::default()
            .application_name(c"marcher")
            .engine_name(c"marcher")
            .api_version(vk::API_VERSION_1_3);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app_info)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        if has_debug_utils {
            info = info.push_next(&mut messenger_info);
        }
        if has_validation_features {
            info = info.push_next(&mut validation_features);
        }
        // SAFETY: every pointer in `info` refers to locals alive for the call.
        let raw = unsafe { entry.create_instance(&info, None) }.map_err(|result| match result {
            vk::Result::ERROR_INCOMPATIBLE_DRIVER => {
                VkError::NoVulkan("the Vulkan loader found no driver".into())
            }
            result => VkError::Vulkan { call: "vkCreateInstance", result },
        })?;
        let mut instance = Self {
            raw,
            debug_utils: None,
            messenger: vk::DebugUtilsMessengerEXT::null(),
            recorder,
            entry,
            surface,
        };
        if has_debug_utils {
            let loader = ash::ext::debug_utils::Instance::new(&instance.entry, &instance.raw);
            let info = debug::messenger_info(&instance.recorder);
            // SAFETY: valid instance with debug utils enabled; the recorder outlives it.
            instance.messenger = unsafe { loader.create_debug_utils_messenger(&info, None) }
                .vk("vkCreateDebugUtilsMessengerEXT")?;
            instance.debug_utils = Some(loader);
        }
        Ok(Arc::new(instance))
    }

    /// The raw `ash` instance.
    #[must_use]
    pub fn raw(&self) -> &ash::Instance {
        &self.raw
    }

    /// The loaded entry points.
    #[must_use]
    pub fn entry(&self) -> &ash::Entry {
        &self.entry
    }

    /// Whether presenting to X11 windows is on ([`InstanceDesc::surface`]).
    #[must_use]
    pub fn has_surface(&self) -> bool {
        self.surface
    }

    /// Whether `VK_EXT_debug_utils` is on (object names, messenger).
    #[must_use]
    pub fn has_debug_utils(&self) -> bool {
        self.debug_utils.is_some()
    }

    /// The recorder of WARNING and ERROR messages.
    #[must_use]
    pub fn recorder(&self) -> &Arc<MessageRecorder> {
        &self.recorder
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if let Some(loader) = &self.debug_utils {
            // SAFETY: the messenger was created from this instance and is destroyed once.
            unsafe { loader.destroy_debug_utils_messenger(self.messenger, None) };
        }
        // SAFETY: every child object is owned by something holding an Arc to this
        // instance, so all are gone by now.
        unsafe { self.raw.destroy_instance(None) };
    }
}
