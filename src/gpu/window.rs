//! Rendering to a window: instance + surface + device + swapchain + frames in flight around
//! a [`Renderer`]. Takes raw-window-handle types only (never a windowing library's window);
//! resize, minimise (0x0: frames are skipped) and out-of-date swapchains are handled here by
//! rebuilding. Must not know the editor.

use std::sync::Arc;

use ash::vk;
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use super::device::Device;
use super::error::{vk_err, GpuResult};
use super::frame::{begin_commands, prepare_attachments, Readback};
use super::frames::{FramesInFlight, FRAMES_IN_FLIGHT};
use super::image::transition;
use super::instance::{Instance, InstanceOptions};
use super::offscreen::RgbaImage;
use super::options::RenderOptions;
use super::renderer::{Attachments, Renderer};
use super::scene::FrameInput;
use super::surface::Surface;
use super::swapchain::{choose_format, Acquired, Swapchain};
use super::ui::{UiFrame, UiPass};

/// What happened to a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameStatus {
    /// Drawn and queued for presentation.
    Presented,
    /// The window is minimised (0x0): nothing drawn.
    Skipped,
    /// The swapchain was out of date and was rebuilt; nothing drawn this time.
    Rebuilt,
}

pub struct WindowRenderer {
    // Dropped top to bottom after `Drop::drop` waited for the device.
    ui: Option<UiPass>,
    /// Whether the UI pass, once made, reuses unchanged panels.
    ui_cache: bool,
    frames: FramesInFlight,
    swapchain: Option<Swapchain>,
    pub renderer: Renderer,
    surface: Surface,
    pub device: Arc<Device>,
    pub instance: Arc<Instance>,
    format: vk::SurfaceFormatKHR,
    size: (u32, u32),
    rebuild: bool,
    rebuilds: u64,
    capture: bool,
    captured: Option<RgbaImage>,
    readback: Readback,
}

impl WindowRenderer {
    /// # Safety
    /// The handles must describe a live window that outlives the returned renderer.
    pub unsafe fn new(
        options: &RenderOptions,
        display: RawDisplayHandle,
        window: RawWindowHandle,
        width: u32,
        height: u32,
    ) -> GpuResult<WindowRenderer> {
        let instance = Instance::new(&InstanceOptions {
            validation: options.validation,
            display: Some(display),
        })?;
        // SAFETY: forwarded from the caller.
        let surface = unsafe { Surface::new(instance.clone(), display, window)? };
        let device = Device::new(instance.clone(), Some(&surface), options)?;
        Self::with_device(device, surface, width, height, options)
    }

    /// A window renderer on an existing device that can present to `surface` (the VR mirror
    /// window, on the device the OpenXR runtime chose); `options` say which caches are on.
    pub fn with_device(
        device: Arc<Device>,
        surface: Surface,
        width: u32,
        height: u32,
        options: &RenderOptions,
    ) -> GpuResult<WindowRenderer> {
        let instance = device.instance().clone();
        let format = choose_format(&device, &surface)?;
        let samples = device.physical().samples;
        let renderer = Renderer::new(&device, format.format, samples, FRAMES_IN_FLIGHT, options)?;
        let frames = FramesInFlight::new(&device, FRAMES_IN_FLIGHT)?;
        let swapchain = Swapchain::new(&device, &surface, format, samples, width, height, None)?;
        Ok(WindowRenderer {
            ui: None,
            ui_cache: options.ui_cache,
            frames,
            swapchain,
            renderer,
            surface,
            device,
            instance,
            format,
            size: (width, height),
            rebuild: false,
            rebuilds: 0,
            capture: false,
            captured: None,
            readback: Readback::default(),
        })
    }

    /// The window's new inner size in pixels (0x0 when minimised).
    pub fn resize(&mut self, width: u32, height: u32) {
        if (width, height) != self.size {
            self.size = (width, height);
            self.rebuild = true;
        }
    }

    /// Asks for a copy of the next presented frame (scene and UI), see
    /// [`WindowRenderer::take_screenshot`]. Ignored when the surface cannot be copied from.
    pub fn request_screenshot(&mut self) {
        self.capture = true;
    }

    /// The frame captured after [`WindowRenderer::request_screenshot`], once presented.
    pub fn take_screenshot(&mut self) -> Option<RgbaImage> {
        self.captured.take()
    }

    /// How many times the swapchain was rebuilt.
    /// How the UI pass drew panels so far (none before the first UI frame).
    pub fn ui_stats(&self) -> Option<super::ui::UiStats> {
        self.ui.as_ref().map(UiPass::stats)
    }

    /// Whether the UI pass may reuse panels from earlier frames.
    pub fn set_ui_cache(&mut self, enabled: bool) -> GpuResult<()> {
        self.ui_cache = enabled;
        self.ui_pass()?.set_cache(enabled);
        Ok(())
    }

    /// The UI pass, made on first use.
    fn ui_pass(&mut self) -> GpuResult<&mut UiPass> {
        if self.ui.is_none() {
            let options = RenderOptions {
                ui_cache: self.ui_cache,
                ..RenderOptions::default()
            };
            self.ui = Some(UiPass::new(
                &self.device,
                self.format.format,
                FRAMES_IN_FLIGHT,
                &options,
            )?);
        }
        self.ui
            .as_mut()
            .ok_or_else(|| super::GpuError::Invalid("no UI pass".into()))
    }

    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// The current swapchain size (`None` while minimised).
    pub fn extent(&self) -> Option<(u32, u32)> {
        self.swapchain
            .as_ref()
            .map(|s| (s.extent.width, s.extent.height))
    }

    fn rebuild_swapchain(&mut self) -> GpuResult<()> {
        self.device.wait_idle()?;
        let samples = self.renderer.samples();
        let (w, h) = self.size;
        let new = Swapchain::new(
            &self.device,
            &self.surface,
            self.format,
            samples,
            w,
            h,
            self.swapchain.as_ref(),
        )?;
        self.swapchain = new;
        self.rebuild = false;
        self.rebuilds += 1;
        Ok(())
    }

    /// Draws and presents one frame.
    pub fn render(&mut self, input: &FrameInput<'_>) -> GpuResult<FrameStatus> {
        self.render_with_ui(input, None)
    }

    /// Draws one frame with egui's output on top, and presents it.
    pub fn render_with_ui(
        &mut self,
        input: &FrameInput<'_>,
        mut ui: Option<&mut UiFrame<'_>>,
    ) -> GpuResult<FrameStatus> {
        if let Some(ui) = ui.as_deref_mut() {
            self.ui_pass()?.update_textures(ui.textures)?;
        }
        if self.size.0 == 0 || self.size.1 == 0 {
            return Ok(FrameStatus::Skipped);
        }
        if self.rebuild || self.swapchain.is_none() {
            self.rebuild_swapchain()?;
            if self.swapchain.is_none() {
                return Ok(FrameStatus::Skipped);
            }
        }
        let (frame_index, frame) = self.frames.current();
        let (cmd, done, acquired) = (frame.cmd, frame.done.raw, frame.acquired.raw);
        self.device
            .wait_fence(done, "the previous use of this frame")?;
        let Some(sc) = self.swapchain.as_ref() else {
            return Ok(FrameStatus::Skipped);
        };
        let (index, suboptimal) = match sc.acquire(acquired)? {
            Acquired::Image { index, suboptimal } => (index, suboptimal),
            Acquired::Rebuild => {
                self.rebuild_swapchain()?;
                return Ok(FrameStatus::Rebuilt);
            }
        };
        let d = &self.device.raw;
        // The fence was waited for above, so the command buffer is not in use; the fence is
        // reset only now that a submission will signal it.
        begin_commands(&self.device, cmd, Some(done), "frame")?;
        let image = sc.images[index as usize];
        let mut colours = vec![image];
        colours.extend(sc.colour.as_ref().map(|c| c.raw));
        prepare_attachments(d, cmd, &colours, Some(sc.depth.raw));
        let targets = Attachments::new(
            sc.view(index),
            sc.colour.as_ref().map(|c| c.view),
            sc.depth.view,
            sc.extent,
            sc.copy_in.then_some(image),
        );
        let colour = vk::ImageAspectFlags::COLOR;
        let out = (
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
            vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
        );
        let attach = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
        let mut recorded = self.renderer.record(cmd, frame_index, input, &targets);
        let sc = self
            .swapchain
            .as_ref()
            .ok_or_else(|| super::GpuError::Invalid("swapchain vanished".into()))?;
        if let (Ok(()), Some(ui), Some(pass)) = (&recorded, ui.as_deref(), self.ui.as_mut()) {
            let read_write =
                vk::AccessFlags::COLOR_ATTACHMENT_READ | vk::AccessFlags::COLOR_ATTACHMENT_WRITE;
            transition(
                d,
                cmd,
                image,
                colour,
                attach,
                attach,
                out,
                (vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT, read_write),
            );
            recorded = if sc.copy_panels {
                pass.record_cached(cmd, image, sc.view(index), sc.extent, ui)
            } else {
                pass.record(cmd, sc.view(index), sc.extent, ui)
            };
        }
        let capture = self.capture && sc.can_capture && recorded.is_ok();
        let mut layout = attach;
        let mut after = out;
        if capture {
            recorded =
                self.readback
                    .record(&self.device, cmd, image, sc.extent, "window screenshot");
            layout = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
            after = (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_READ,
            );
        }
        transition(
            d,
            cmd,
            image,
            colour,
            layout,
            vk::ImageLayout::PRESENT_SRC_KHR,
            after,
            (
                vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                vk::AccessFlags::empty(),
            ),
        );
        // SAFETY: ends the recording begun above.
        unsafe { d.end_command_buffer(cmd) }.map_err(vk_err("vkEndCommandBuffer (frame)"))?;
        recorded?;
        let waits = [acquired];
        let stages = [vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT];
        let signals = [sc.render_finished[index as usize].raw];
        let cmds = [cmd];
        let submit = vk::SubmitInfo::default()
            .wait_semaphores(&waits)
            .wait_dst_stage_mask(&stages)
            .command_buffers(&cmds)
            .signal_semaphores(&signals);
        self.device.submit(&[submit], done, "window frame")?;
        let stale = sc.present(index)?;
        if capture {
            self.device.wait_fence(done, "the captured frame")?;
            let bgra = sc.format == vk::Format::B8G8R8A8_UNORM;
            self.captured = Some(self.readback.pixels(bgra, true)?);
            self.capture = false;
        }
        self.frames.advance();
        if stale || suboptimal {
            self.rebuild = true;
        }
        Ok(FrameStatus::Presented)
    }
}

impl Drop for WindowRenderer {
    fn drop(&mut self) {
        let _ = self.device.wait_idle();
    }
}
