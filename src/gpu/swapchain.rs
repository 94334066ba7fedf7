//! The window swapchain: images, views, per-image render-finished semaphores, and the
//! multisampled colour and depth attachments of its size. `OUT_OF_DATE` / `SUBOPTIMAL` are
//! values ([`Acquired::Rebuild`]), not errors. Must not know what is drawn.

use std::sync::Arc;

use ash::vk;

use super::command::Semaphore;
use super::device::Device;
use super::error::{vk_err, GpuError, GpuResult};
use super::image::{range, Image};
use super::surface::Surface;

/// The colour formats tried first, in order (values written as they are, like offscreen).
const PREFERRED: [vk::Format; 2] = [vk::Format::B8G8R8A8_UNORM, vk::Format::R8G8B8A8_UNORM];

/// The outcome of acquiring an image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Acquired {
    /// Draw into this image; `suboptimal`: rebuild after presenting.
    Image { index: u32, suboptimal: bool },
    /// The swapchain no longer matches the surface: rebuild it and skip this frame.
    Rebuild,
}

pub struct Swapchain {
    // Dropped top to bottom, before the device (held by `Arc`).
    pub(crate) depth: Image,
    pub(crate) colour: Option<Image>,
    pub(crate) render_finished: Vec<Semaphore>,
    views: Vec<vk::ImageView>,
    pub(crate) images: Vec<vk::Image>,
    pub(crate) raw: vk::SwapchainKHR,
    device: Arc<Device>,
    pub(crate) format: vk::Format,
    pub(crate) extent: vk::Extent2D,
    pub(crate) can_capture: bool,
    /// The renderer may start frames from its cached layer (copy destinations, one sample).
    pub(crate) copy_in: bool,
    /// The UI pass may reuse cached panels (copy sources and destinations).
    pub(crate) copy_panels: bool,
}

/// The colour format a swapchain on `surface` will use.
pub fn choose_format(device: &Device, surface: &Surface) -> GpuResult<vk::SurfaceFormatKHR> {
    // SAFETY: handles from the same instance.
    let formats = unsafe {
        surface
            .loader
            .get_physical_device_surface_formats(device.physical.raw, surface.raw)
    }
    .map_err(vk_err("vkGetPhysicalDeviceSurfaceFormatsKHR"))?;
    PREFERRED
        .iter()
        .find_map(|&f| {
            formats
                .iter()
                .find(|s| s.format == f && s.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR)
        })
        .or_else(|| formats.first())
        .copied()
        .ok_or_else(|| GpuError::NoDevice("the window surface offers no colour format".into()))
}

impl Swapchain {
    /// Creates a swapchain of about `width` x `height` (the surface may impose its size).
    /// Returns `None` when the surface is 0x0 (minimised): skip frames until it is not.
    pub fn new(
        device: &Arc<Device>,
        surface: &Surface,
        format: vk::SurfaceFormatKHR,
        samples: vk::SampleCountFlags,
        width: u32,
        height: u32,
        old: Option<&Swapchain>,
    ) -> GpuResult<Option<Swapchain>> {
        let loader = device.swapchain_loader.as_ref().ok_or_else(|| {
            GpuError::Invalid("the device was created without presentation".into())
        })?;
        // SAFETY: handles from the same instance.
        let caps = unsafe {
            surface
                .loader
                .get_physical_device_surface_capabilities(device.physical.raw, surface.raw)
        }
        .map_err(vk_err("vkGetPhysicalDeviceSurfaceCapabilitiesKHR"))?;
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: width.clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: height.clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        if extent.width == 0 || extent.height == 0 || width == 0 || height == 0 {
            return Ok(None);
        }
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let alpha = [
            vk::CompositeAlphaFlagsKHR::OPAQUE,
            vk::CompositeAlphaFlagsKHR::INHERIT,
            vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
            vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
        ]
        .into_iter()
        .find(|a| caps.supported_composite_alpha.contains(*a))
        .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE);
        // Screenshots copy from swapchain images when the surface allows it.
        let can_capture = caps
            .supported_usage_flags
            .contains(vk::ImageUsageFlags::TRANSFER_SRC);
        // Copies into the images: the UI's cached panels, and without multisampling the
        // renderer's cached layer.
        let can_copy_in = caps
            .supported_usage_flags
            .contains(vk::ImageUsageFlags::TRANSFER_DST);
        let copy_in = can_copy_in && samples == vk::SampleCountFlags::TYPE_1;
        let copy_panels = can_copy_in && can_capture;
        let mut usage = vk::ImageUsageFlags::COLOR_ATTACHMENT;
        if can_capture {
            usage |= vk::ImageUsageFlags::TRANSFER_SRC;
        }
        if can_copy_in {
            usage |= vk::ImageUsageFlags::TRANSFER_DST;
        }
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(surface.raw)
            .min_image_count(count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(alpha)
            .present_mode(vk::PresentModeKHR::FIFO)
            .clipped(true)
            .old_swapchain(old.map(|o| o.raw).unwrap_or_default());
        // SAFETY: valid surface; the old swapchain (if any) is retired by this call.
        let raw = unsafe { loader.create_swapchain(&info, None) }
            .map_err(vk_err("vkCreateSwapchainKHR"))?;
        let mut sc = Swapchain {
            depth: Image::depth(device, extent, samples, "window depth")?,
            colour: None,
            render_finished: Vec::new(),
            views: Vec::new(),
            images: Vec::new(),
            raw,
            device: device.clone(),
            format: format.format,
            extent,
            can_capture,
            copy_in,
            copy_panels,
        };
        if samples != vk::SampleCountFlags::TYPE_1 {
            sc.colour = Some(Image::new(
                device,
                extent,
                format.format,
                samples,
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
                vk::ImageAspectFlags::COLOR,
                "window colour (multisampled)",
            )?);
        }
        // SAFETY: a valid swapchain.
        sc.images = unsafe { loader.get_swapchain_images(raw) }
            .map_err(vk_err("vkGetSwapchainImagesKHR"))?;
        for &image in &sc.images {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format.format)
                .subresource_range(range(vk::ImageAspectFlags::COLOR));
            // SAFETY: a swapchain image of this device.
            let view = unsafe { device.raw.create_image_view(&view_info, None) }
                .map_err(vk_err("vkCreateImageView (swapchain image)"))?;
            sc.views.push(view);
            sc.render_finished.push(Semaphore::new(device.clone())?);
        }
        Ok(Some(sc))
    }

    /// Acquires the next image, signalling `acquired` when it is ready.
    pub fn acquire(&self, acquired: vk::Semaphore) -> GpuResult<Acquired> {
        let loader = self
            .device
            .swapchain_loader
            .as_ref()
            .ok_or_else(|| GpuError::Invalid("no swapchain loader".into()))?;
        // SAFETY: valid swapchain and semaphore (unsignalled: its last wait was submitted).
        match unsafe { loader.acquire_next_image(self.raw, u64::MAX, acquired, vk::Fence::null()) }
        {
            Ok((index, suboptimal)) => Ok(Acquired::Image { index, suboptimal }),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(Acquired::Rebuild),
            Err(e) => Err(vk_err("vkAcquireNextImageKHR")(e)),
        }
    }

    /// Presents image `index` once `render_finished[index]` is signalled. `Ok(true)`: the
    /// swapchain must be rebuilt (out of date or suboptimal).
    pub fn present(&self, index: u32) -> GpuResult<bool> {
        let waits = [self.render_finished[index as usize].raw];
        let swapchains = [self.raw];
        let indices = [index];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        match self.device.present(&info) {
            Ok(suboptimal) => Ok(suboptimal),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) | Err(vk::Result::SUBOPTIMAL_KHR) => Ok(true),
            Err(e) => Err(vk_err("vkQueuePresentKHR")(e)),
        }
    }

    pub fn format(&self) -> vk::Format {
        self.format
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    pub(crate) fn view(&self, index: u32) -> vk::ImageView {
        self.views[index as usize]
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        // SAFETY: the owner waits for the device to be idle before dropping a swapchain.
        unsafe {
            for &v in &self.views {
                self.device.raw.destroy_image_view(v, None);
            }
            if let Some(l) = &self.device.swapchain_loader {
                l.destroy_swapchain(self.raw, None);
            }
        }
    }
}
