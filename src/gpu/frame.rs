//! What every render target (window swapchain, offscreen image, external OpenXR image) does
//! around a frame's draws: beginning its command buffer, putting the attachments in their
//! layouts, and reading a finished image back into host memory. Must not know what is drawn
//! nor where the images come from.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::buffer::Buffer;
use super::device::Device;
use super::error::{vk_err, GpuError, GpuResult};
use super::image::transition;
use super::offscreen::RgbaImage;

const ATTACH: vk::ImageLayout = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;

/// Resets `cmd` (and `fence`, when given, which a submission of it will signal) and begins it
/// for one submission. The caller has waited for `cmd`'s previous submission.
pub fn begin_commands(
    device: &Device,
    cmd: vk::CommandBuffer,
    fence: Option<vk::Fence>,
    what: &str,
) -> GpuResult<()> {
    let d = &device.raw;
    // SAFETY: the previous submission of `cmd` completed (caller), so neither `cmd` nor the
    // fence is in use.
    unsafe {
        if let Some(f) = fence {
            d.reset_fences(&[f])
                .map_err(vk_err(format!("vkResetFences ({what})")))?;
        }
        d.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
            .map_err(vk_err(format!("vkResetCommandBuffer ({what})")))?;
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        d.begin_command_buffer(cmd, &begin)
            .map_err(vk_err(format!("vkBeginCommandBuffer ({what})")))
    }
}

/// Puts a frame's colour images and depth image into the attachment layouts, their old
/// contents dropped, after any earlier frame's use of them (drawing, or a copy).
pub fn prepare_attachments(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    colours: &[vk::Image],
    depth: Option<vk::Image>,
) {
    let before = (
        vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | vk::PipelineStageFlags::TRANSFER,
        vk::AccessFlags::empty(),
    );
    let out = (
        vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
        vk::AccessFlags::COLOR_ATTACHMENT_WRITE | vk::AccessFlags::COLOR_ATTACHMENT_READ,
    );
    for &image in colours {
        transition(
            device,
            cmd,
            image,
            vk::ImageAspectFlags::COLOR,
            vk::ImageLayout::UNDEFINED,
            ATTACH,
            before,
            out,
        );
    }
    if let Some(depth) = depth {
        let stages = vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
        let access = vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
            | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE;
        transition(
            device,
            cmd,
            depth,
            vk::ImageAspectFlags::DEPTH,
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
            (stages, access),
            (stages, access),
        );
    }
}

/// A host-visible buffer that a frame's finished colour image is copied into, and the pixels
/// read from it once the frame's submission completed.
#[derive(Default)]
pub struct Readback {
    buffer: Option<Buffer>,
    extent: vk::Extent2D,
}

impl Readback {
    /// Records the copy of `image` (a single-sample 8-bit RGBA or BGRA colour image of
    /// `extent`, in the attachment layout after the frame's colour writes) into the buffer,
    /// which grows as needed, and leaves the image in `TRANSFER_SRC_OPTIMAL`.
    pub fn record(
        &mut self,
        device: &Arc<Device>,
        cmd: vk::CommandBuffer,
        image: vk::Image,
        extent: vk::Extent2D,
        name: &str,
    ) -> GpuResult<()> {
        let bytes = extent.width as u64 * extent.height as u64 * 4;
        if self.buffer.as_ref().is_none_or(|b| b.size() < bytes) {
            self.buffer = Some(Buffer::new(
                device,
                bytes,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
                name,
            )?);
        }
        let Some(buf) = &self.buffer else {
            return Err(GpuError::Invalid("no readback buffer".into()));
        };
        self.extent = extent;
        let d = &device.raw;
        let colour = vk::ImageAspectFlags::COLOR;
        transition(
            d,
            cmd,
            image,
            colour,
            ATTACH,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            (
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
            ),
            (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_READ,
            ),
        );
        let region = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: colour,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width: extent.width,
                height: extent.height,
                depth: 1,
            });
        let to_host = vk::BufferMemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(vk::AccessFlags::HOST_READ)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .buffer(buf.raw)
            .offset(0)
            .size(vk::WHOLE_SIZE);
        // SAFETY: recording outside a pass; the image is in the transfer source layout
        // (barrier above) and the buffer holds the whole image.
        unsafe {
            d.cmd_copy_image_to_buffer(
                cmd,
                image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buf.raw,
                &[region],
            );
            d.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[],
                &[to_host],
                &[],
            );
        }
        Ok(())
    }

    /// The image last recorded, once its submission completed (caller), as RGBA (`bgra`: the
    /// image's bytes were blue first). `opaque` sets every alpha to 255.
    pub fn pixels(&mut self, bgra: bool, opaque: bool) -> GpuResult<RgbaImage> {
        let (w, h) = (self.extent.width, self.extent.height);
        let n = w as usize * h as usize * 4;
        let buf = self
            .buffer
            .as_mut()
            .ok_or_else(|| GpuError::Invalid("nothing was read back".into()))?;
        let mut pixels = buf
            .mapped_mut()?
            .get(..n)
            .ok_or_else(|| GpuError::Invalid("readback buffer too small".into()))?
            .to_vec();
        if bgra {
            pixels.chunks_exact_mut(4).for_each(|p| p.swap(0, 2));
        }
        if opaque {
            pixels.chunks_exact_mut(4).for_each(|p| p[3] = 255);
        }
        Ok(RgbaImage {
            width: w,
            height: h,
            pixels,
        })
    }
}
