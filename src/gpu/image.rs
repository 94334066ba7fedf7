//! 2D images with a view and gpu-allocator memory (attachments), and the layout-transition
//! barrier helper. Must not know what is rendered into them.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::device::Device;
use super::error::{alloc_err, vk_err, GpuResult};
use super::renderer::DEPTH_FORMAT;

pub struct Image {
    device: Arc<Device>,
    pub(crate) raw: vk::Image,
    pub(crate) view: vk::ImageView,
    allocation: Option<Allocation>,
    pub(crate) format: vk::Format,
    pub(crate) extent: vk::Extent2D,
}

impl Image {
    pub fn new(
        device: &Arc<Device>,
        extent: vk::Extent2D,
        format: vk::Format,
        samples: vk::SampleCountFlags,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
        name: &str,
    ) -> GpuResult<Image> {
        Image::with_levels(device, extent, format, samples, 1, usage, aspect, name)
    }

    /// An image with `levels` mip levels (its view sees them all).
    #[allow(clippy::too_many_arguments)]
    pub fn with_levels(
        device: &Arc<Device>,
        extent: vk::Extent2D,
        format: vk::Format,
        samples: vk::SampleCountFlags,
        levels: u32,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
        name: &str,
    ) -> GpuResult<Image> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width: extent.width,
                height: extent.height,
                depth: 1,
            })
            .mip_levels(levels.max(1))
            .array_layers(1)
            .samples(samples)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid device and create info.
        let raw = unsafe { device.raw.create_image(&info, None) }
            .map_err(vk_err(format!("vkCreateImage ({name})")))?;
        // SAFETY: just created.
        let requirements = unsafe { device.raw.get_image_memory_requirements(raw) };
        let allocation = device.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: unused image.
                unsafe { device.raw.destroy_image(raw, None) };
                return Err(alloc_err(format!("allocating memory for {name}"))(e));
            }
        };
        let mut image = Image {
            device: device.clone(),
            raw,
            view: vk::ImageView::null(),
            allocation: Some(allocation),
            format,
            extent,
        };
        if let Some(a) = &image.allocation {
            // SAFETY: fresh memory bound once.
            unsafe { device.raw.bind_image_memory(raw, a.memory(), a.offset()) }
                .map_err(vk_err(format!("vkBindImageMemory ({name})")))?;
        }
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(vk::ImageSubresourceRange {
                level_count: levels.max(1),
                ..range(aspect)
            });
        // SAFETY: valid image.
        image.view = unsafe { device.raw.create_image_view(&view_info, None) }
            .map_err(vk_err(format!("vkCreateImageView ({name})")))?;
        Ok(image)
    }
}

impl Image {
    /// A transient depth attachment in [`DEPTH_FORMAT`], the frames' depth.
    pub fn depth(
        device: &Arc<Device>,
        extent: vk::Extent2D,
        samples: vk::SampleCountFlags,
        name: &str,
    ) -> GpuResult<Image> {
        Image::new(
            device,
            extent,
            DEPTH_FORMAT,
            samples,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
            vk::ImageAspectFlags::DEPTH,
            name,
        )
    }

    pub fn format(&self) -> vk::Format {
        self.format
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        // SAFETY: owners wait for the device to be idle first.
        unsafe {
            if self.view != vk::ImageView::null() {
                self.device.raw.destroy_image_view(self.view, None);
            }
            self.device.raw.destroy_image(self.raw, None);
        }
        if let Some(a) = self.allocation.take() {
            let _ = self.device.allocator().free(a);
        }
    }
}

/// The whole single-mip, single-layer subresource of `aspect`.
pub fn range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// One image layout transition with explicit stages and accesses.
#[allow(clippy::too_many_arguments)]
pub fn transition(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    from: vk::ImageLayout,
    to: vk::ImageLayout,
    src: (vk::PipelineStageFlags, vk::AccessFlags),
    dst: (vk::PipelineStageFlags, vk::AccessFlags),
) {
    transition_range(device, cmd, image, range(aspect), from, to, src, dst);
}

/// [`transition`] of the subresources `range` (several mip levels, say).
#[allow(clippy::too_many_arguments)]
pub fn transition_range(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    range: vk::ImageSubresourceRange,
    from: vk::ImageLayout,
    to: vk::ImageLayout,
    src: (vk::PipelineStageFlags, vk::AccessFlags),
    dst: (vk::PipelineStageFlags, vk::AccessFlags),
) {
    let barrier = vk::ImageMemoryBarrier::default()
        .old_layout(from)
        .new_layout(to)
        .src_access_mask(src.1)
        .dst_access_mask(dst.1)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(range);
    // SAFETY: recording into a command buffer in the recording state (caller).
    unsafe {
        device.cmd_pipeline_barrier(
            cmd,
            src.0,
            dst.0,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[barrier],
        );
    }
}

/// A copy of the rectangle `r` of a single-layer colour image to the same place in another.
pub fn colour_copy(r: vk::Rect2D) -> vk::ImageCopy {
    let layers = vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: 0,
        base_array_layer: 0,
        layer_count: 1,
    };
    let offset = vk::Offset3D {
        x: r.offset.x,
        y: r.offset.y,
        z: 0,
    };
    vk::ImageCopy {
        src_subresource: layers,
        src_offset: offset,
        dst_subresource: layers,
        dst_offset: offset,
        extent: vk::Extent3D {
            width: r.extent.width,
            height: r.extent.height,
            depth: 1,
        },
    }
}

/// The pixels from `(x0, y0)` to `(x1, y1)`, the far edges excluded; `None` when there are
/// none.
pub fn rect_between(x0: u32, y0: u32, x1: u32, y1: u32) -> Option<vk::Rect2D> {
    (x1 > x0 && y1 > y0).then_some(vk::Rect2D {
        offset: vk::Offset2D {
            x: x0 as i32,
            y: y0 as i32,
        },
        extent: vk::Extent2D {
            width: x1 - x0,
            height: y1 - y0,
        },
    })
}

/// Records a copy of `area` of `src` (in `src_layout`) over the same pixels of `dst`, whose old
/// contents are dropped, and leaves `dst` in the colour attachment layout, ready to be drawn
/// over. Both images hold `area` and have formats of one compatibility class.
pub fn copy_into_attachment(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    src: vk::Image,
    src_layout: vk::ImageLayout,
    dst: vk::Image,
    area: vk::Rect2D,
) {
    let colour = vk::ImageAspectFlags::COLOR;
    let write = (
        vk::PipelineStageFlags::TRANSFER,
        vk::AccessFlags::TRANSFER_WRITE,
    );
    let dst_layout = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
    transition(
        device,
        cmd,
        dst,
        colour,
        vk::ImageLayout::UNDEFINED,
        dst_layout,
        (
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
            vk::AccessFlags::empty(),
        ),
        write,
    );
    let region = colour_copy(area);
    // SAFETY: recording outside a pass; `src` is in `src_layout` (caller), `dst` in the
    // destination layout (barrier above); the region lies inside both.
    unsafe { device.cmd_copy_image(cmd, src, src_layout, dst, dst_layout, &[region]) };
    transition(
        device,
        cmd,
        dst,
        colour,
        dst_layout,
        vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        write,
        (
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
            vk::AccessFlags::COLOR_ATTACHMENT_READ | vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
        ),
    );
}
