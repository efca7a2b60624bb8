//! The debug-utils messenger and the recorder behind it.
//!
//! Every WARNING and ERROR message is recorded; tests fail on any recorded message.
//! The callback catches panics so nothing unwinds into the driver.

use std::ffi::{c_void, CStr};
use std::sync::{Arc, Mutex, PoisonError};

use ash::vk;

/// One message from the validation layer or the driver.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ValidationMessage {
    /// "ERROR" or "WARNING".
    pub severity: &'static str,
    /// The VUID or other message id name, when the layer gives one.
    pub id: String,
    /// The text.
    pub text: String,
}

impl std::fmt::Display for ValidationMessage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} [{}] {}", self.severity, self.id, self.text)
    }
}

/// Collects WARNING and ERROR messages; shared between the messenger and its owner.
#[derive(Debug, Default)]
pub struct MessageRecorder {
    messages: Mutex<Vec<ValidationMessage>>,
    /// Also print each message on stderr as it arrives (the `marcher` binary).
    echo: bool,
}

impl MessageRecorder {
    /// A recorder; `echo` also prints each message to stderr.
    #[must_use]
    pub fn new(echo: bool) -> Arc<Self> {
        Arc::new(Self { messages: Mutex::default(), echo })
    }

    /// Takes every message recorded so far.
    pub fn drain(&self) -> Vec<ValidationMessage> {
        std::mem::take(&mut *self.messages.lock().unwrap_or_else(PoisonError::into_inner))
    }

    /// A copy of every message recorded so far.
    #[must_use]
    pub fn messages(&self) -> Vec<ValidationMessage> {
        self.messages.lock().unwrap_or_else(PoisonError::into_inner).clone()
    }

    fn record(&self, message: ValidationMessage, general: bool) {
        // Loader chatter (GENERAL) is recorded but not echoed: the program reports
        // the failure it causes in its own words.
        if self.echo && !general {
            eprintln!("vulkan: {message}");
        }
        self.messages.lock().unwrap_or_else(PoisonError::into_inner).push(message);
    }
}

/// Messages known to be wrong or not to apply, suppressed by id. Each needs a reason.
const SUPPRESSED: &[&str] = &[
    // Best practices: "VK_EXT_debug_utils is meant for debugging". It is enabled
    // only where a validation layer runs, to carry its messages to the recorder.
    "UNASSIGNED-BestPractices-vkCreateInstance-specialuse-extension-debugging",
];

fn cstr_lossy(ptr: *const std::ffi::c_char) -> String {
    if ptr.is_null() {
        return String::new();
    }
    // SAFETY: the layer hands us NUL-terminated strings valid for the call.
    unsafe { CStr::from_ptr(ptr) }.to_string_lossy().into_owned()
}

/// The messenger callback. `user_data` is a `*const MessageRecorder` kept alive by
/// the instance that owns the messenger.
pub(crate) unsafe extern "system" fn callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    let _ = std::panic::catch_unwind(|| {
        if data.is_null() || user_data.is_null() {
            return;
        }
        // SAFETY: user_data is the recorder pointer given at messenger creation,
        // alive until the instance (and with it the messenger) is destroyed.
        let recorder = unsafe { &*user_data.cast::<MessageRecorder>() };
        // SAFETY: the layer passes a valid callback-data struct for this call.
        let data = unsafe { &*data };
        let severity = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
            "ERROR"
        } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
            "WARNING"
        } else {
            return;
        };
        let id = cstr_lossy(data.p_message_id_name);
        if SUPPRESSED.contains(&id.as_str()) {
            return;
        }
        let text = cstr_lossy(data.p_message);
        // The loader says, as a WARNING, that it obeyed VK_INSTANCE_LAYERS or a
        // similar variable: that is the user's own request, not a problem.
        if id == "Loader Message" && text.starts_with("env var") {
            return;
        }
        let general = types == vk::DebugUtilsMessageTypeFlagsEXT::GENERAL;
        recorder.record(ValidationMessage { severity, id, text }, general);
    });
    vk::FALSE
}

/// The create-info for a messenger that records WARNING and ERROR messages into
/// `recorder`. Chained into instance creation so creation and destruction are checked.
pub(crate) fn messenger_info(
    recorder: &Arc<MessageRecorder>,
) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(callback))
        .user_data(Arc::as_ptr(recorder).cast_mut().cast())
}
