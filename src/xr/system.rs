//! The OpenXR instance and system: loads the loader at run time, enables XR_KHR_vulkan_enable2
//! (and XR_EXT_hand_tracking when offered), finds the headset, checks the graphics
//! requirements and creates the Vulkan instance and device *through* the runtime with the
//! renderer's own create infos. Must not create the session or draw.

use std::ffi::c_void;
use std::sync::Arc;

use ash::vk;
use ash::vk::Handle as _;
use openxr as xr;
use raw_window_handle::RawDisplayHandle;

use super::error::{XrError, XrResult};
use crate::gpu::device::Device;
use crate::gpu::instance::{Instance, InstanceOptions};
use crate::gpu::physical;
use crate::gpu::surface::Surface;
use crate::gpu::{GpuError, RenderOptions};

/// The Vulkan loader's `vkGetInstanceProcAddr` as the OpenXR binding types it.
type XrGetInstanceProcAddr = openxr::sys::platform::VkGetInstanceProcAddr;

/// The instance and the headset it found.
pub struct XrSystem {
    pub instance: xr::Instance,
    pub system: xr::SystemId,
    pub runtime: String,
    /// XR_EXT_hand_tracking was enabled and the system supports it.
    pub hand_tracking: bool,
    pub blend_mode: xr::EnvironmentBlendMode,
    pub views: Vec<xr::ViewConfigurationView>,
    // Keeps the loader library loaded for as long as the instance lives.
    _entry: xr::Entry,
}

fn runtime_unavailable(r: xr::sys::Result) -> bool {
    matches!(
        r,
        xr::sys::Result::ERROR_RUNTIME_UNAVAILABLE
            | xr::sys::Result::ERROR_RUNTIME_FAILURE
            | xr::sys::Result::ERROR_INSTANCE_LOST
            | xr::sys::Result::ERROR_FILE_ACCESS_ERROR
            | xr::sys::Result::ERROR_FILE_CONTENTS_INVALID
    )
}

/// The loader prints its own errors on stderr unless told not to; this program reports
/// them itself, in one line. An explicit `XR_LOADER_DEBUG` is left as it is.
fn quiet_loader() {
    if std::env::var_os("XR_LOADER_DEBUG").is_none() {
        std::env::set_var("XR_LOADER_DEBUG", "none");
    }
}

/// `ERROR_RUNTIME_UNAVAILABLE (the loader was unable to find or load a runtime)`.
fn described(r: xr::sys::Result) -> String {
    format!("{r:?} ({r})")
}

impl XrSystem {
    /// Loads the loader, creates the instance and gets the head-mounted display.
    pub fn open() -> XrResult<XrSystem> {
        quiet_loader();
        // SAFETY: loading the system's OpenXR loader; it conforms to the specification.
        let entry =
            unsafe { xr::Entry::load(&()) }.map_err(|e| XrError::NoLoader(e.to_string()))?;
        let available = entry.enumerate_extensions().map_err(|r| {
            if runtime_unavailable(r) {
                XrError::NoRuntime(described(r))
            } else {
                XrError::call("xrEnumerateInstanceExtensionProperties")(r)
            }
        })?;
        let mut wanted = xr::ExtensionSet::default();
        if !available.khr_vulkan_enable2 {
            return Err(XrError::Unsupported {
                runtime: "(unknown)".into(),
                what: "it does not offer XR_KHR_vulkan_enable2".into(),
            });
        }
        wanted.khr_vulkan_enable2 = true;
        wanted.ext_hand_tracking = available.ext_hand_tracking;
        let app = xr::ApplicationInfo {
            application_name: "airpuppet",
            application_version: 1,
            engine_name: "airpuppet",
            engine_version: 1,
            api_version: xr::Version::new(1, 0, 0),
        };
        let instance = entry
            .create_instance(&app, &wanted, &[], &())
            .map_err(|r| {
                if runtime_unavailable(r) {
                    XrError::NoRuntime(described(r))
                } else {
                    XrError::call("xrCreateInstance")(r)
                }
            })?;
        let runtime = instance
            .properties()
            .map(|p| format!("{} {}", p.runtime_name, p.runtime_version))
            .unwrap_or_else(|_| "(unnamed)".into());
        let system = instance
            .system(xr::FormFactor::HEAD_MOUNTED_DISPLAY)
            .map_err(|r| match r {
                xr::sys::Result::ERROR_FORM_FACTOR_UNAVAILABLE
                | xr::sys::Result::ERROR_FORM_FACTOR_UNSUPPORTED => XrError::NoHeadset {
                    runtime: runtime.clone(),
                    result: described(r),
                },
                r => XrError::call("xrGetSystem")(r),
            })?;
        let unsupported = |what: String| XrError::Unsupported {
            runtime: runtime.clone(),
            what,
        };
        let configs = instance
            .enumerate_view_configurations(system)
            .map_err(XrError::call("xrEnumerateViewConfigurations"))?;
        if !configs.contains(&xr::ViewConfigurationType::PRIMARY_STEREO) {
            return Err(unsupported("no stereo view configuration".into()));
        }
        let views = instance
            .enumerate_view_configuration_views(system, xr::ViewConfigurationType::PRIMARY_STEREO)
            .map_err(XrError::call("xrEnumerateViewConfigurationViews"))?;
        if views.len() != 2 {
            return Err(unsupported(format!(
                "the stereo configuration has {} views",
                views.len()
            )));
        }
        let modes = instance
            .enumerate_environment_blend_modes(system, xr::ViewConfigurationType::PRIMARY_STEREO)
            .map_err(XrError::call("xrEnumerateEnvironmentBlendModes"))?;
        let blend_mode = if modes.contains(&xr::EnvironmentBlendMode::OPAQUE) {
            xr::EnvironmentBlendMode::OPAQUE
        } else {
            *modes
                .first()
                .ok_or_else(|| unsupported("no environment blend mode".into()))?
        };
        let hand_tracking =
            wanted.ext_hand_tracking && instance.supports_hand_tracking(system).unwrap_or(false);
        let reqs = instance
            .graphics_requirements::<xr::Vulkan>(system)
            .map_err(XrError::call("xrGetVulkanGraphicsRequirements2KHR"))?;
        let min = reqs.min_api_version_supported;
        if (min.major(), min.minor()) > (1, 3) {
            return Err(unsupported(format!(
                "it needs Vulkan {}.{} (this renderer uses 1.3)",
                min.major(),
                min.minor()
            )));
        }
        Ok(XrSystem {
            instance,
            system,
            runtime,
            hand_tracking,
            blend_mode,
            views,
            _entry: entry,
        })
    }

    /// The Vulkan instance, created by the runtime from the renderer's create info (with the
    /// surface extensions of `display` when a mirror window is wanted, validation as `options`
    /// say).
    pub fn create_vulkan_instance(
        &self,
        options: &RenderOptions,
        display: Option<RawDisplayHandle>,
    ) -> XrResult<Arc<Instance>> {
        let options = InstanceOptions {
            validation: options.validation,
            display,
        };
        let mut failure: Option<XrError> = None;
        let mut create = |entry: &ash::Entry, info: &vk::InstanceCreateInfo<'_>| {
            let gipa = entry.static_fn().get_instance_proc_addr;
            // SAFETY: `gipa` is the loader's vkGetInstanceProcAddr (ABI-identical to the OpenXR
            // binding's type) and `info` outlives the call.
            let made = unsafe {
                self.instance.create_vulkan_instance(
                    self.system,
                    std::mem::transmute::<vk::PFN_vkGetInstanceProcAddr, XrGetInstanceProcAddr>(
                        gipa,
                    ),
                    info as *const vk::InstanceCreateInfo<'_> as *const _,
                )
            };
            match made {
                Ok(Ok(raw)) => Ok(vk::Instance::from_raw(raw as u64)),
                Ok(Err(vk_result)) => Err(vk::Result::from_raw(vk_result)),
                Err(r) => {
                    failure = Some(XrError::call("xrCreateVulkanInstanceKHR")(r));
                    Err(vk::Result::ERROR_INITIALIZATION_FAILED)
                }
            }
        };
        let made = Instance::new_via(&options, Some(&mut create));
        match (made, failure) {
            (Ok(i), _) => Ok(i),
            (Err(_), Some(f)) => Err(f),
            (Err(e), None) => Err(e.into()),
        }
    }

    /// The physical device the runtime drives the headset with, and the device created on it
    /// through the runtime. `surface` (the mirror window) adds presentation; when the headset's
    /// device cannot present to it, `Err(Some(reason))` says so and the caller retries without.
    /// `options.msaa` is the samples per pixel wanted (the device filter does not apply: the
    /// runtime names the device).
    pub fn create_vulkan_device(
        &self,
        instance: &Arc<Instance>,
        surface: Option<&Surface>,
        options: &RenderOptions,
    ) -> XrResult<Arc<Device>> {
        // SAFETY: `instance` was created through this runtime for this system.
        let pd = unsafe {
            self.instance
                .vulkan_graphics_device(self.system, instance.raw().handle().as_raw() as _)
        }
        .map_err(XrError::call("xrGetVulkanGraphicsDevice2KHR"))?;
        let pd = vk::PhysicalDevice::from_raw(pd as u64);
        let physical = match physical::describe(instance, pd, surface, options.msaa)? {
            Ok(p) => p,
            Err(u) => {
                return Err(if u.no_queue {
                    GpuError::NoQueue(u.why).into()
                } else {
                    GpuError::NoDevice(format!("the headset's device {}", u.why)).into()
                })
            }
        };
        let mut failure: Option<XrError> = None;
        let gipa = instance.entry().static_fn().get_instance_proc_addr;
        let mut create = |pd: vk::PhysicalDevice, info: &vk::DeviceCreateInfo<'_>| {
            // SAFETY: as for the instance; `pd` belongs to the instance.
            let made = unsafe {
                self.instance.create_vulkan_device(
                    self.system,
                    std::mem::transmute::<vk::PFN_vkGetInstanceProcAddr, XrGetInstanceProcAddr>(
                        gipa,
                    ),
                    pd.as_raw() as _,
                    info as *const vk::DeviceCreateInfo<'_> as *const _,
                )
            };
            match made {
                Ok(Ok(raw)) => Ok(vk::Device::from_raw(raw as u64)),
                Ok(Err(vk_result)) => Err(vk::Result::from_raw(vk_result)),
                Err(r) => {
                    failure = Some(XrError::call("xrCreateVulkanDeviceKHR")(r));
                    Err(vk::Result::ERROR_INITIALIZATION_FAILED)
                }
            }
        };
        let made = Device::new_via(instance.clone(), surface, physical, Some(&mut create));
        match (made, failure) {
            (Ok(d), _) => Ok(d),
            (Err(_), Some(f)) => Err(f),
            (Err(e), None) => Err(e.into()),
        }
    }
}

/// What `airpuppet devices` says about OpenXR: the runtime's own name when an instance can be
/// created, else why not. Never waits on a headset.
pub fn probe() -> Result<String, String> {
    quiet_loader();
    // SAFETY: as in `XrSystem::open`.
    let entry = unsafe { xr::Entry::load(&()) }.map_err(|e| format!("no OpenXR loader ({e})"))?;
    let exts = entry
        .enumerate_extensions()
        .map_err(|r| format!("no runtime answers ({r})"))?;
    let mut wanted = xr::ExtensionSet::default();
    wanted.khr_vulkan_enable2 = exts.khr_vulkan_enable2;
    let app = xr::ApplicationInfo {
        application_name: "airpuppet devices",
        ..Default::default()
    };
    let instance = entry
        .create_instance(&app, &wanted, &[], &())
        .map_err(|r| format!("the runtime refused an instance ({r})"))?;
    let props = instance.properties().map_err(|r| r.to_string())?;
    let headset = match instance.system(xr::FormFactor::HEAD_MOUNTED_DISPLAY) {
        Ok(s) => instance
            .system_properties(s)
            .map(|p| format!("headset {}", p.system_name))
            .unwrap_or_else(|_| "headset present".into()),
        Err(r) => format!("no headset ({r})"),
    };
    Ok(format!(
        "{} {}, {}{}",
        props.runtime_name,
        props.runtime_version,
        headset,
        if exts.ext_hand_tracking {
            ", hand tracking"
        } else {
            ""
        }
    ))
}

/// For [`XrSystem::create_vulkan_device`]'s callers: the opaque pointer OpenXR wants for a
/// Vulkan handle.
pub fn vk_handle<H: vk::Handle>(h: H) -> *const c_void {
    h.as_raw() as usize as *const c_void
}
