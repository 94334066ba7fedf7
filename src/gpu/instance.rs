//! Vulkan instance: loads the loader at run time, enables the validation layer and a debug
//! messenger that counts validation messages. Must not pick devices or create surfaces.

use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use ash::vk;
use raw_window_handle::RawDisplayHandle;

use super::error::{vk_err, GpuError, GpuResult};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Whether the Khronos validation layer is enabled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validation {
    Off,
    /// On when the layer is installed (debug builds' default).
    IfAvailable,
    /// On, and an error when the layer is missing (`AIRPUPPET_VALIDATION=1`; tests).
    Required,
}

impl Default for Validation {
    /// On when available in debug builds, off in release builds.
    fn default() -> Validation {
        if cfg!(debug_assertions) {
            Validation::IfAvailable
        } else {
            Validation::Off
        }
    }
}

/// What the instance is created for.
#[derive(Clone, Copy, Debug, Default)]
pub struct InstanceOptions {
    pub validation: Validation,
    /// The display a window surface will be created on (enables the surface extensions).
    pub display: Option<RawDisplayHandle>,
}

/// Validation warnings and errors reported through the debug messenger.
#[derive(Debug, Default)]
pub struct ValidationLog {
    count: AtomicUsize,
    messages: Mutex<Vec<String>>,
    /// While set, messages are recorded but not printed (instance creation, whose failure is
    /// reported as one error instead).
    quiet: std::sync::atomic::AtomicBool,
}

impl ValidationLog {
    /// Number of warnings and errors reported so far.
    pub fn count(&self) -> usize {
        self.count.load(Ordering::SeqCst)
    }

    /// The first messages (at most 50), for test failure output.
    pub fn messages(&self) -> Vec<String> {
        self.messages.lock().map(|m| m.clone()).unwrap_or_default()
    }

    fn push(&self, msg: String) {
        if !self.quiet.load(Ordering::SeqCst) {
            eprintln!("{msg}");
        }
        self.count.fetch_add(1, Ordering::SeqCst);
        if let Ok(mut m) = self.messages.lock() {
            if m.len() < 50 {
                m.push(msg);
            }
        }
    }
}

struct Messenger {
    loader: ash::ext::debug_utils::Instance,
    raw: vk::DebugUtilsMessengerEXT,
}

/// Creates the `VkInstance` for [`Instance::new_via`] from the loader and the create info.
pub type CreateInstance<'a> =
    &'a mut dyn FnMut(&ash::Entry, &vk::InstanceCreateInfo<'_>) -> Result<vk::Instance, vk::Result>;

/// The loader entry points and the instance; the root of every other Vulkan object.
pub struct Instance {
    pub(crate) entry: ash::Entry,
    pub(crate) raw: ash::Instance,
    messenger: Option<Messenger>,
    log: Arc<ValidationLog>,
    validation: bool,
    surfaces: bool,
}

unsafe extern "system" fn on_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    kind: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: `user` is the `ValidationLog` kept alive by the `Instance` that owns the messenger,
    // and `data` is valid for the duration of the call (Vulkan spec).
    unsafe {
        let text = if data.is_null() || (*data).p_message.is_null() {
            String::from("(no message)")
        } else {
            CStr::from_ptr((*data).p_message)
                .to_string_lossy()
                .into_owned()
        };
        let line = format!("vulkan {severity:?} {kind:?}: {text}");
        if !user.is_null() {
            (*(user as *const ValidationLog)).push(line);
        }
    }
    vk::FALSE
}

impl Instance {
    /// Loads the Vulkan loader (never linked) and creates an instance for Vulkan 1.3.
    pub fn new(options: &InstanceOptions) -> GpuResult<Arc<Instance>> {
        Self::new_via(options, None)
    }

    /// Like [`Instance::new`], but `create` makes the `VkInstance` from the finished create info
    /// (an OpenXR runtime adds what it needs: `xrCreateVulkanInstanceKHR`). It returns the raw
    /// handle or the `VkResult` of the failure.
    pub fn new_via(
        options: &InstanceOptions,
        create: Option<CreateInstance<'_>>,
    ) -> GpuResult<Arc<Instance>> {
        // SAFETY: loading the system loader library; its initialisation has no preconditions.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| GpuError::NoLoader(e.to_string()))?;
        // SAFETY: plain queries on a loaded entry.
        let version = unsafe { entry.try_enumerate_instance_version() }
            .map_err(vk_err("vkEnumerateInstanceVersion"))?
            .unwrap_or(vk::API_VERSION_1_0);
        if version < vk::API_VERSION_1_3 {
            return Err(GpuError::NoDevice(format!(
                "the Vulkan loader supports only {}.{} (1.3 is needed)",
                vk::api_version_major(version),
                vk::api_version_minor(version)
            )));
        }
        let layers = unsafe { entry.enumerate_instance_layer_properties() }
            .map_err(vk_err("vkEnumerateInstanceLayerProperties"))?;
        let have_layer = layers
            .iter()
            .any(|l| l.layer_name_as_c_str().ok() == Some(VALIDATION_LAYER));
        let validation = match options.validation {
            Validation::Off => false,
            Validation::IfAvailable => have_layer,
            Validation::Required if have_layer => true,
            Validation::Required => return Err(GpuError::NoValidationLayer),
        };
        let exts = unsafe { entry.enumerate_instance_extension_properties(None) }
            .map_err(vk_err("vkEnumerateInstanceExtensionProperties"))?;
        let has_ext = |name: &CStr| {
            exts.iter()
                .any(|e| e.extension_name_as_c_str().ok() == Some(name))
        };
        let mut ext_names: Vec<*const std::ffi::c_char> = Vec::new();
        let debug_utils = has_ext(ash::ext::debug_utils::NAME);
        if validation && debug_utils {
            ext_names.push(ash::ext::debug_utils::NAME.as_ptr());
        }
        if let Some(display) = options.display {
            let needed = ash_window::enumerate_required_extensions(display)
                .map_err(vk_err("finding the surface extensions for this display"))?;
            for &name in needed {
                // SAFETY: ash-window returns pointers to static NUL-terminated names.
                let cname = unsafe { CStr::from_ptr(name) };
                if !has_ext(cname) {
                    return Err(GpuError::NoDevice(format!(
                        "the Vulkan instance lacks the surface extension {}",
                        cname.to_string_lossy()
                    )));
                }
                ext_names.push(name);
            }
        }
        let layer_names = if validation {
            vec![VALIDATION_LAYER.as_ptr()]
        } else {
            Vec::new()
        };
        let app = vk::ApplicationInfo::default()
            .application_name(c"airpuppet")
            .application_version(1)
            .engine_name(c"airpuppet")
            .api_version(vk::API_VERSION_1_3);
        let log = Arc::new(ValidationLog::default());
        let severity = vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
            | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR;
        let kinds = vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
            | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
            | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE;
        let user = Arc::as_ptr(&log) as *mut c_void;
        let mut messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(severity)
            .message_type(kinds)
            .pfn_user_callback(Some(on_message))
            .user_data(user);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layer_names)
            .enabled_extension_names(&ext_names);
        if validation && debug_utils {
            // Also reports problems in vkCreateInstance / vkDestroyInstance themselves.
            info = info.push_next(&mut messenger_info);
        }
        log.quiet.store(true, Ordering::SeqCst);
        let created = match create {
            // SAFETY: every pointer in `info` outlives the call.
            None => unsafe { entry.create_instance(&info, None) },
            Some(f) => f(&entry, &info).map(|raw| {
                // SAFETY: `raw` is a live instance created from `info` with this loader.
                unsafe { ash::Instance::load(entry.static_fn(), raw) }
            }),
        }
        .map_err(|r| match r {
            vk::Result::ERROR_INCOMPATIBLE_DRIVER => {
                GpuError::NoDevice("the Vulkan loader found no driver (ICD)".into())
            }
            r => GpuError::Vulkan {
                what: "vkCreateInstance".into(),
                result: r,
            },
        });
        log.quiet.store(false, Ordering::SeqCst);
        let raw = created?;
        for m in log.messages() {
            eprintln!("{m}");
        }
        let messenger = if validation && debug_utils {
            let loader = ash::ext::debug_utils::Instance::new(&entry, &raw);
            let info = vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(severity)
                .message_type(kinds)
                .pfn_user_callback(Some(on_message))
                .user_data(user);
            // SAFETY: the instance is valid and the user data outlives the messenger.
            match unsafe { loader.create_debug_utils_messenger(&info, None) } {
                Ok(m) => Some(Messenger { loader, raw: m }),
                Err(e) => {
                    // SAFETY: nothing was created from the instance yet.
                    unsafe { raw.destroy_instance(None) };
                    return Err(vk_err("vkCreateDebugUtilsMessengerEXT")(e));
                }
            }
        } else {
            None
        };
        Ok(Arc::new(Instance {
            entry,
            raw,
            messenger,
            log,
            validation,
            surfaces: options.display.is_some(),
        }))
    }

    /// The validation messages seen so far (always zero when validation is off).
    pub fn validation_log(&self) -> &ValidationLog {
        &self.log
    }

    /// Whether the validation layer is enabled on this instance.
    pub fn validation_enabled(&self) -> bool {
        self.validation
    }

    /// Whether the surface extensions are enabled (the instance can present to windows).
    pub fn can_present(&self) -> bool {
        self.surfaces
    }

    pub fn raw(&self) -> &ash::Instance {
        &self.raw
    }

    pub fn entry(&self) -> &ash::Entry {
        &self.entry
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: every child object holds an `Arc<Instance>`, so all of them are gone.
        unsafe {
            if let Some(m) = self.messenger.take() {
                m.loader.destroy_debug_utils_messenger(m.raw, None);
            }
            self.raw.destroy_instance(None);
        }
    }
}
