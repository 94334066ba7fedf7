//! The renderer's error type: every Vulkan failure carries what was being done. Owns no state.

use ash::vk;

/// How Mesa's software Vulkan driver is installed (said whenever a device or loader is missing).
pub const INSTALL_HINT: &str =
    "install a Vulkan driver, e.g. Mesa's software device: `apt-get install mesa-vulkan-drivers libvulkan1`";

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// The Vulkan loader (`libvulkan.so.1`) could not be opened.
    #[error("no Vulkan loader (libvulkan.so.1) could be loaded ({0}); {INSTALL_HINT}")]
    NoLoader(String),
    /// The loader works but there is no usable device (no driver, or none meeting the needs).
    #[error("no usable Vulkan device: {0}; {INSTALL_HINT}")]
    NoDevice(String),
    /// A device exists but has no queue family that can do what is needed.
    #[error("no suitable Vulkan queue: {0}; {INSTALL_HINT}")]
    NoQueue(String),
    /// The validation layer was required (`AIRPUPPET_VALIDATION=1`) but is not installed.
    #[error("the Vulkan validation layer VK_LAYER_KHRONOS_validation is not installed (`apt-get install vulkan-validationlayers`)")]
    NoValidationLayer,
    /// A Vulkan call failed.
    #[error("{what}: {result}")]
    Vulkan { what: String, result: vk::Result },
    /// Memory allocation through gpu-allocator failed.
    #[error("{what}: {source}")]
    Alloc {
        what: String,
        #[source]
        source: gpu_allocator::AllocationError,
    },
    /// The device was lost; the renderer must be rebuilt.
    #[error("the Vulkan device was lost while {0}")]
    DeviceLost(String),
    /// Bad input from the caller (sizes, mesh data…).
    #[error("{0}")]
    Invalid(String),
}

impl GpuError {
    /// True when the cause is a missing loader, driver, device or queue (the "install Mesa" case).
    pub fn is_missing_device(&self) -> bool {
        matches!(
            self,
            GpuError::NoLoader(_) | GpuError::NoDevice(_) | GpuError::NoQueue(_)
        )
    }
}

/// `result.map_err(vk_err("vkCreateImage (offscreen colour)"))`: names the failed call.
pub fn vk_err(what: impl Into<String>) -> impl FnOnce(vk::Result) -> GpuError {
    let what = what.into();
    move |result| {
        if result == vk::Result::ERROR_DEVICE_LOST {
            GpuError::DeviceLost(what)
        } else {
            GpuError::Vulkan { what, result }
        }
    }
}

/// Same as [`vk_err`] for gpu-allocator errors.
pub fn alloc_err(
    what: impl Into<String>,
) -> impl FnOnce(gpu_allocator::AllocationError) -> GpuError {
    let what = what.into();
    move |source| GpuError::Alloc { what, source }
}

pub type GpuResult<T> = Result<T, GpuError>;
