//! A window surface created from raw-window-handle types through ash-window. Must not know the
//! windowing library; the caller keeps the window alive longer than the surface.

use std::sync::Arc;

use ash::vk;
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use super::error::{vk_err, GpuError, GpuResult};
use super::instance::Instance;

pub struct Surface {
    /// The surface must not outlive its instance.
    _instance: Arc<Instance>,
    pub(crate) loader: ash::khr::surface::Instance,
    pub(crate) raw: vk::SurfaceKHR,
}

impl Surface {
    /// # Safety
    /// The handles must describe a live window that outlives the returned surface.
    pub unsafe fn new(
        instance: Arc<Instance>,
        display: RawDisplayHandle,
        window: RawWindowHandle,
    ) -> GpuResult<Surface> {
        if !instance.can_present() {
            return Err(GpuError::Invalid(
                "the Vulkan instance was created without a display".into(),
            ));
        }
        // SAFETY: the caller guarantees the handles are live; the instance has the extensions.
        let raw = unsafe {
            ash_window::create_surface(&instance.entry, &instance.raw, display, window, None)
        }
        .map_err(vk_err("creating the window surface"))?;
        let loader = ash::khr::surface::Instance::new(&instance.entry, &instance.raw);
        Ok(Surface {
            _instance: instance,
            loader,
            raw,
        })
    }

    /// Whether queue family `family` of `pd` can present to this surface.
    pub fn supports(&self, pd: vk::PhysicalDevice, family: u32) -> GpuResult<bool> {
        // SAFETY: valid handles from the same instance.
        unsafe {
            self.loader
                .get_physical_device_surface_support(pd, family, self.raw)
        }
        .map_err(vk_err("vkGetPhysicalDeviceSurfaceSupportKHR"))
    }
}

impl Drop for Surface {
    fn drop(&mut self) {
        // SAFETY: swapchains hold an `Arc` of their device and are dropped before the surface by
        // the owner (`window::WindowRenderer` declares them first).
        unsafe { self.loader.destroy_surface(self.raw, None) };
    }
}
