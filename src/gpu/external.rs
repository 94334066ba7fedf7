//! Render targets around colour images owned by someone else (an OpenXR runtime's swapchain
//! images): their views, this side's depth and multisampled colour images of the same size,
//! and [`FrameRecorder`], frames in flight recorded into one command buffer each. The external
//! images are in `COLOR_ATTACHMENT_OPTIMAL` when handed over and are left so. Must not know
//! where the images come from (no XR types) nor what is drawn.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::error::{vk_err, GpuResult};
use super::frame::{begin_commands, prepare_attachments};
use super::frames::FramesInFlight;
use super::image::{copy_into_attachment, range, transition, Image};
use super::renderer::{Attachments, Renderer};
use super::scene::FrameInput;
use super::ui::{UiFrame, UiPass};

const ATTACH: vk::ImageLayout = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;

/// The 8-bit UNORM format holding the same bytes as an sRGB one.
pub fn unorm_twin(format: vk::Format) -> Option<vk::Format> {
    match format {
        vk::Format::R8G8B8A8_SRGB => Some(vk::Format::R8G8B8A8_UNORM),
        vk::Format::B8G8R8A8_SRGB => Some(vk::Format::B8G8R8A8_UNORM),
        _ => None,
    }
}

/// The format to draw with for external images of `format`: the renderer's shaders write
/// display-referred values (as into the desktop's UNORM swapchain), so an sRGB image is drawn
/// through its UNORM twin and copied byte for byte, and shows what the desktop shows.
pub fn drawing_format(format: vk::Format) -> vk::Format {
    unorm_twin(format).unwrap_or(format)
}

/// Views of a set of external colour images (one per swapchain image) with shared depth and,
/// at more than one sample per pixel, a shared multisampled colour image resolved into them.
/// sRGB images are drawn into a UNORM staging image and copied (they need `TRANSFER_DST`).
pub struct ExternalTarget {
    // Dropped before the device (held by `Arc`); the views are destroyed in `Drop`.
    depth: Option<Image>,
    msaa: Option<Image>,
    staging: Option<Image>,
    views: Vec<vk::ImageView>,
    images: Vec<vk::Image>,
    device: Arc<Device>,
    extent: vk::Extent2D,
}

impl ExternalTarget {
    /// Wraps `images` (2D, single mip and layer, `format`, `extent`). With `depth`, adds a
    /// depth image (and a multisampled colour image when `samples` > 1) for the scene; without,
    /// the target takes only egui passes. Draw with [`drawing_format`]`(format)`.
    pub fn new(
        device: &Arc<Device>,
        images: &[vk::Image],
        format: vk::Format,
        extent: vk::Extent2D,
        samples: vk::SampleCountFlags,
        depth: bool,
        name: &str,
    ) -> GpuResult<ExternalTarget> {
        let drawn = drawing_format(format);
        let mut target = ExternalTarget {
            depth: None,
            msaa: None,
            staging: None,
            views: Vec::with_capacity(images.len()),
            images: images.to_vec(),
            device: device.clone(),
            extent,
        };
        if drawn == format {
            for (i, &image) in images.iter().enumerate() {
                let info = vk::ImageViewCreateInfo::default()
                    .image(image)
                    .view_type(vk::ImageViewType::TYPE_2D)
                    .format(format)
                    .subresource_range(range(vk::ImageAspectFlags::COLOR));
                // SAFETY: `image` is a live colour image of this device (caller).
                let view = unsafe { device.raw.create_image_view(&info, None) }
                    .map_err(vk_err(format!("vkCreateImageView ({name} image {i})")))?;
                target.views.push(view);
            }
        } else {
            target.staging = Some(Image::new(
                device,
                extent,
                drawn,
                vk::SampleCountFlags::TYPE_1,
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
                vk::ImageAspectFlags::COLOR,
                &format!("{name} staging"),
            )?);
        }
        if depth {
            target.depth = Some(Image::depth(
                device,
                extent,
                samples,
                &format!("{name} depth"),
            )?);
            if samples != vk::SampleCountFlags::TYPE_1 {
                target.msaa = Some(Image::new(
                    device,
                    extent,
                    drawn,
                    samples,
                    vk::ImageUsageFlags::COLOR_ATTACHMENT
                        | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
                    vk::ImageAspectFlags::COLOR,
                    &format!("{name} multisampled colour"),
                )?);
            }
        }
        Ok(target)
    }

    pub fn len(&self) -> usize {
        self.images.len()
    }

    pub fn is_empty(&self) -> bool {
        self.images.is_empty()
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    /// The image drawn into for image `index` (the staging image, or the image itself) and
    /// its view.
    fn draw_target(&self, index: usize) -> GpuResult<(vk::Image, vk::ImageView)> {
        match &self.staging {
            Some(s) => Ok((s.raw, s.view)),
            None => match (self.images.get(index), self.views.get(index)) {
                (Some(&i), Some(&v)) => Ok((i, v)),
                _ => Err(super::GpuError::Invalid(format!(
                    "no target for image {index}"
                ))),
            },
        }
    }

    /// Copies the staging image into image `index` (byte for byte), which is left in the
    /// attachment layout the runtime expects.
    fn finish(&self, cmd: vk::CommandBuffer, index: usize) {
        let (Some(s), Some(&image)) = (&self.staging, self.images.get(index)) else {
            return;
        };
        let d = &self.device.raw;
        let src = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
        transition(
            d,
            cmd,
            s.raw,
            vk::ImageAspectFlags::COLOR,
            ATTACH,
            src,
            (
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
            ),
            (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_READ,
            ),
        );
        // An sRGB format and its UNORM twin are of one compatibility class.
        let whole = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent: self.extent,
        };
        copy_into_attachment(d, cmd, s.raw, src, image, whole);
    }

    /// Records the scene into image `index` with the renderer's frame slot `frame`.
    pub fn record_scene(
        &self,
        cmd: vk::CommandBuffer,
        renderer: &mut Renderer,
        frame: usize,
        index: usize,
        input: &FrameInput<'_>,
    ) -> GpuResult<()> {
        let Some(depth) = self.depth.as_ref() else {
            return Err(super::GpuError::Invalid(
                "this target has no depth image for a scene".into(),
            ));
        };
        let (image, view) = self.draw_target(index)?;
        let mut colours = vec![image];
        colours.extend(self.msaa.as_ref().map(|m| m.raw));
        prepare_attachments(&self.device.raw, cmd, &colours, Some(depth.raw));
        // Headset eyes change their view every frame: no cached layer.
        let msaa = self.msaa.as_ref().map(|m| m.view);
        let targets = Attachments::new(view, msaa, depth.view, self.extent, None);
        renderer.record(cmd, frame, input, &targets)?;
        self.finish(cmd, index);
        Ok(())
    }

    /// Clears image `index` to `clear` and records egui's frame over it.
    pub fn record_ui(
        &self,
        cmd: vk::CommandBuffer,
        pass: &mut UiPass,
        index: usize,
        clear: [f32; 4],
        ui: &UiFrame<'_>,
    ) -> GpuResult<()> {
        let (image, view) = self.draw_target(index)?;
        let d = &self.device.raw;
        prepare_attachments(d, cmd, &[image], None);
        let colour_out = (
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
            vk::AccessFlags::COLOR_ATTACHMENT_WRITE | vk::AccessFlags::COLOR_ATTACHMENT_READ,
        );
        let attachment = [vk::RenderingAttachmentInfo::default()
            .image_view(view)
            .image_layout(ATTACH)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue {
                color: vk::ClearColorValue { float32: clear },
            })];
        let info = vk::RenderingInfo::default()
            .render_area(vk::Rect2D {
                offset: vk::Offset2D { x: 0, y: 0 },
                extent: self.extent,
            })
            .layer_count(1)
            .color_attachments(&attachment);
        // SAFETY: `cmd` is recording; the view is in the attachment layout (barrier above).
        unsafe {
            d.cmd_begin_rendering(cmd, &info);
            d.cmd_end_rendering(cmd);
        }
        transition(
            d,
            cmd,
            image,
            vk::ImageAspectFlags::COLOR,
            ATTACH,
            ATTACH,
            colour_out,
            colour_out,
        );
        pass.record(cmd, view, self.extent, ui)?;
        self.finish(cmd, index);
        Ok(())
    }
}

impl Drop for ExternalTarget {
    fn drop(&mut self) {
        // SAFETY: the owner waited for the device before dropping the target; the images
        // themselves belong to someone else and stay.
        unsafe {
            let _ = self.device.raw.device_wait_idle();
            for v in self.views.drain(..) {
                self.device.raw.destroy_image_view(v, None);
            }
        }
    }
}

/// Frames in flight for targets that are not a window swapchain: each frame is one command
/// buffer, submitted with a fence that the next use of the slot waits for.
pub struct FrameRecorder {
    frames: FramesInFlight,
    device: Arc<Device>,
    recording: Option<vk::CommandBuffer>,
}

impl FrameRecorder {
    pub fn new(device: &Arc<Device>, count: usize) -> GpuResult<FrameRecorder> {
        Ok(FrameRecorder {
            frames: FramesInFlight::new(device, count)?,
            device: device.clone(),
            recording: None,
        })
    }

    pub fn len(&self) -> usize {
        self.frames.len()
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// Waits until the next slot's previous submission is done and begins its command buffer.
    pub fn begin(&mut self) -> GpuResult<(usize, vk::CommandBuffer)> {
        let (slot, frame) = self.frames.current();
        let (cmd, done) = (frame.cmd, frame.done.raw);
        // After an aborted frame (begun, never submitted) the slot's fence stays unsignalled
        // and its command buffer is not pending: nothing to wait for.
        if self.recording.take().is_none() {
            self.device
                .wait_fence(done, "the previous use of this frame")?;
        }
        // The fence was waited for, so the command buffer is not in use.
        begin_commands(&self.device, cmd, Some(done), "frame")?;
        self.recording = Some(cmd);
        Ok((slot, cmd))
    }

    /// Ends and submits the command buffer begun by [`FrameRecorder::begin`].
    pub fn submit(&mut self) -> GpuResult<()> {
        let Some(cmd) = self.recording.take() else {
            return Ok(());
        };
        let (_, frame) = self.frames.current();
        let done = frame.done.raw;
        // SAFETY: `cmd` is in the recording state (begun above).
        unsafe { self.device.raw.end_command_buffer(cmd) }
            .map_err(vk_err("vkEndCommandBuffer (frame)"))?;
        let cmds = [cmd];
        let submit = vk::SubmitInfo::default().command_buffers(&cmds);
        let submitted = self.device.submit(&[submit], done, "frame");
        if submitted.is_err() {
            // Leave the fence signalled so the slot's next wait does not hang.
            let empty = vk::SubmitInfo::default();
            let _ = self
                .device
                .submit(&[empty], done, "frame (after a failed submit)");
        }
        self.frames.advance();
        submitted
    }
}
