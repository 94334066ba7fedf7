//! Logical device, its graphics queue and the gpu-allocator memory allocator. Every buffer,
//! image and pipeline holds an `Arc<Device>`, so the device is destroyed last. Must not record
//! rendering commands.

use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::error::{vk_err, GpuError, GpuResult};
use super::instance::Instance;
use super::options::RenderOptions;
use super::physical::{self, PhysicalDevice};
use super::surface::Surface;

/// Creates the `VkDevice` for [`Device::new_via`] on a physical device from the create info.
pub type CreateDevice<'a> = &'a mut dyn FnMut(
    vk::PhysicalDevice,
    &vk::DeviceCreateInfo<'_>,
) -> Result<vk::Device, vk::Result>;

pub struct Device {
    pub(crate) instance: Arc<Instance>,
    pub(crate) physical: PhysicalDevice,
    pub(crate) raw: ash::Device,
    pub(crate) queue: vk::Queue,
    /// Serialises queue submissions from several owners (window, offscreen, uploads).
    queue_lock: Mutex<()>,
    /// Shared with the egui pass (which takes an `Arc`); every holder is dropped before the
    /// device.
    allocator: ManuallyDrop<Arc<Mutex<Allocator>>>,
    pub(crate) swapchain_loader: Option<ash::khr::swapchain::Device>,
}

impl Device {
    /// Chooses a physical device (see [`physical::choose`]: `options` filter by name and say
    /// the samples per pixel) and creates the device with one graphics queue; `surface` adds
    /// presentation.
    pub fn new(
        instance: Arc<Instance>,
        surface: Option<&Surface>,
        options: &RenderOptions,
    ) -> GpuResult<Arc<Device>> {
        let physical = physical::choose(&instance, surface, options)?;
        Self::new_via(instance, surface, physical, None)
    }

    /// Creates the device on `physical` (see [`physical::describe`]); `create` makes the
    /// `VkDevice` from the finished create info (an OpenXR runtime: `xrCreateVulkanDeviceKHR`).
    pub fn new_via(
        instance: Arc<Instance>,
        surface: Option<&Surface>,
        physical: PhysicalDevice,
        create: Option<CreateDevice<'_>>,
    ) -> GpuResult<Arc<Device>> {
        let priorities = [1.0f32];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(physical.queue_family)
            .queue_priorities(&priorities)];
        let mut ext_names = Vec::new();
        if surface.is_some() {
            ext_names.push(ash::khr::swapchain::NAME.as_ptr());
        }
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default().dynamic_rendering(true);
        let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .enabled_extension_names(&ext_names)
            .push_next(&mut f2);
        let raw = match create {
            // SAFETY: the physical device supports everything requested (checked by `choose`).
            None => unsafe { instance.raw.create_device(physical.raw, &info, None) },
            Some(f) => f(physical.raw, &info).map(|raw| {
                // SAFETY: `raw` is a live device of this instance created from `info`.
                unsafe { ash::Device::load(instance.raw.fp_v1_0(), raw) }
            }),
        }
        .map_err(vk_err(format!("vkCreateDevice on {}", physical.name)))?;
        // SAFETY: family and index 0 were requested above.
        let queue = unsafe { raw.get_device_queue(physical.queue_family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.raw.clone(),
            device: raw.clone(),
            physical_device: physical.raw,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: nothing else was created from the device.
                unsafe { raw.destroy_device(None) };
                return Err(GpuError::Alloc {
                    what: "creating the memory allocator".into(),
                    source: e,
                });
            }
        };
        let swapchain_loader =
            surface.map(|_| ash::khr::swapchain::Device::new(&instance.raw, &raw));
        Ok(Arc::new(Device {
            instance,
            physical,
            raw,
            queue,
            queue_lock: Mutex::new(()),
            allocator: ManuallyDrop::new(Arc::new(Mutex::new(allocator))),
            swapchain_loader,
        }))
    }

    /// The device's name as the driver reports it (e.g. `llvmpipe (LLVM 15.0.6, 256 bits)`).
    pub fn name(&self) -> &str {
        &self.physical.name
    }

    pub fn physical(&self) -> &PhysicalDevice {
        &self.physical
    }

    pub fn instance(&self) -> &Arc<Instance> {
        &self.instance
    }

    pub fn raw(&self) -> &ash::Device {
        &self.raw
    }

    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        // A panic while holding the lock leaves the allocator itself consistent.
        self.allocator.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The allocator itself, for libraries that allocate on their own (the egui pass).
    pub(crate) fn shared_allocator(&self) -> Arc<Mutex<Allocator>> {
        Arc::clone(&self.allocator)
    }

    /// Submits to the graphics queue.
    pub fn submit(
        &self,
        submits: &[vk::SubmitInfo<'_>],
        fence: vk::Fence,
        what: &str,
    ) -> GpuResult<()> {
        let _guard = self.queue_lock.lock().unwrap_or_else(|p| p.into_inner());
        // SAFETY: the caller built valid submit infos; access to the queue is serialised.
        unsafe { self.raw.queue_submit(self.queue, submits, fence) }
            .map_err(vk_err(format!("vkQueueSubmit ({what})")))
    }

    /// Presents on the graphics queue (serialised with submissions).
    pub(crate) fn present(&self, info: &vk::PresentInfoKHR<'_>) -> Result<bool, vk::Result> {
        let _guard = self.queue_lock.lock().unwrap_or_else(|p| p.into_inner());
        match &self.swapchain_loader {
            // SAFETY: valid present info; queue access serialised.
            Some(l) => unsafe { l.queue_present(self.queue, info) },
            None => Err(vk::Result::ERROR_EXTENSION_NOT_PRESENT),
        }
    }

    /// Waits until the device has finished all work.
    pub fn wait_idle(&self) -> GpuResult<()> {
        let _guard = self.queue_lock.lock().unwrap_or_else(|p| p.into_inner());
        // SAFETY: valid device; queue access serialised.
        unsafe { self.raw.device_wait_idle() }.map_err(vk_err("vkDeviceWaitIdle"))
    }

    /// Waits for a fence (at most `timeout_ns`) and resets it.
    pub fn wait_fence(&self, fence: vk::Fence, what: &str) -> GpuResult<()> {
        // SAFETY: a fence of this device.
        unsafe {
            self.raw
                .wait_for_fences(&[fence], true, 10_000_000_000)
                .map_err(vk_err(format!("waiting for {what}")))?;
        }
        Ok(())
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: every child holds an `Arc<Device>`, so none is left; waiting first makes the
        // teardown safe even if the owner forgot to.
        unsafe {
            let _ = self.raw.device_wait_idle();
            ManuallyDrop::drop(&mut self.allocator);
            self.raw.destroy_device(None);
        }
    }
}
