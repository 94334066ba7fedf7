//! Offscreen rendering: a multisampled colour + depth target resolved into an RGBA8 image and
//! read back to host memory (PNG output), and [`Headless`], a whole renderer without a window.
//! Must not touch windows or swapchains.

use std::path::Path;
use std::sync::Arc;

use ash::vk;

use super::command::{CommandPool, Fence};
use super::device::Device;
use super::error::{vk_err, GpuError, GpuResult};
use super::frame::{begin_commands, prepare_attachments, Readback};
use super::image::Image;
use super::instance::{Instance, InstanceOptions};
use super::options::RenderOptions;
use super::renderer::{Attachments, Renderer};
use super::scene::FrameInput;

/// The offscreen colour format: 8-bit RGBA, values written as they are (no sRGB encoding).
pub const FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;
/// The largest offscreen edge accepted, pixels.
pub const MAX_EDGE: u32 = 8192;

/// An RGBA8 image in host memory, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbaImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

impl RgbaImage {
    /// The pixel at (`x`, `y`), or `None` outside the image.
    pub fn pixel(&self, x: i64, y: i64) -> Option<[u8; 4]> {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * 4;
        self.pixels.get(i..i + 4).map(|p| [p[0], p[1], p[2], p[3]])
    }

    /// Encodes as PNG.
    pub fn write_png(&self, path: &Path) -> std::io::Result<()> {
        let file = std::io::BufWriter::new(std::fs::File::create(path)?);
        let mut enc = png::Encoder::new(file, self.width, self.height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(std::io::Error::other)?;
        w.write_image_data(&self.pixels)
            .map_err(std::io::Error::other)?;
        w.finish().map_err(std::io::Error::other)
    }
}

/// A colour (+ resolve) + depth target of a fixed size with its command buffer and readback.
pub struct Offscreen {
    readback: Readback,
    fence: Fence,
    cmd: vk::CommandBuffer,
    /// Owns `cmd`.
    _pool: CommandPool,
    depth: Image,
    resolve: Option<Image>,
    colour: Image,
    device: Arc<Device>,
    extent: vk::Extent2D,
    last_cpu: std::time::Duration,
}

impl Offscreen {
    pub fn new(
        device: &Arc<Device>,
        width: u32,
        height: u32,
        samples: vk::SampleCountFlags,
    ) -> GpuResult<Offscreen> {
        if width == 0 || height == 0 || width > MAX_EDGE || height > MAX_EDGE {
            return Err(GpuError::Invalid(format!(
                "offscreen size {width}x{height} is outside 1..{MAX_EDGE}"
            )));
        }
        let extent = vk::Extent2D { width, height };
        let msaa = samples != vk::SampleCountFlags::TYPE_1;
        // Single-sample: also a copy destination for the renderer's cached layer.
        let colour_usage = if msaa {
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT
        } else {
            vk::ImageUsageFlags::COLOR_ATTACHMENT
                | vk::ImageUsageFlags::TRANSFER_SRC
                | vk::ImageUsageFlags::TRANSFER_DST
        };
        let colour = Image::new(
            device,
            extent,
            FORMAT,
            samples,
            colour_usage,
            vk::ImageAspectFlags::COLOR,
            "offscreen colour",
        )?;
        let resolve = if msaa {
            Some(Image::new(
                device,
                extent,
                FORMAT,
                vk::SampleCountFlags::TYPE_1,
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
                vk::ImageAspectFlags::COLOR,
                "offscreen resolve",
            )?)
        } else {
            None
        };
        let depth = Image::depth(device, extent, samples, "offscreen depth")?;
        let pool = CommandPool::new(device.clone(), "offscreen")?;
        let cmd = pool.allocate(1)?[0];
        let fence = Fence::new(device.clone(), false)?;
        Ok(Offscreen {
            readback: Readback::default(),
            fence,
            cmd,
            _pool: pool,
            depth,
            resolve,
            colour,
            device: device.clone(),
            extent,
            last_cpu: std::time::Duration::ZERO,
        })
    }

    pub fn size(&self) -> (u32, u32) {
        (self.extent.width, self.extent.height)
    }

    /// Renders one frame and waits for it; with `read_back`, also copies the image to host
    /// memory (then [`Offscreen::image`] returns it).
    pub fn render(
        &mut self,
        renderer: &mut Renderer,
        input: &FrameInput<'_>,
        read_back: bool,
    ) -> GpuResult<()> {
        let started = std::time::Instant::now();
        let d = &self.device.raw;
        let cmd = self.cmd;
        // The previous submission of `cmd` was waited for (fence) before returning.
        begin_commands(&self.device, cmd, None, "offscreen")?;
        let mut colours = vec![self.colour.raw];
        colours.extend(self.resolve.as_ref().map(|r| r.raw));
        prepare_attachments(d, cmd, &colours, Some(self.depth.raw));
        let targets = match &self.resolve {
            Some(r) => Attachments::new(
                r.view,
                Some(self.colour.view),
                self.depth.view,
                self.extent,
                None,
            ),
            None => Attachments::new(
                self.colour.view,
                None,
                self.depth.view,
                self.extent,
                Some(self.colour.raw),
            ),
        };
        let mut recorded = renderer.record(cmd, 0, input, &targets);
        if recorded.is_ok() && read_back {
            let final_image = self.resolve.as_ref().unwrap_or(&self.colour).raw;
            recorded = self.readback.record(
                &self.device,
                cmd,
                final_image,
                self.extent,
                "offscreen readback",
            );
        }
        // SAFETY: ends the recording started above (also after a failed `record`).
        unsafe { d.end_command_buffer(cmd) }.map_err(vk_err("vkEndCommandBuffer (offscreen)"))?;
        recorded?;
        let cmds = [cmd];
        let submit = vk::SubmitInfo::default().command_buffers(&cmds);
        self.last_cpu = started.elapsed();
        self.device
            .submit(&[submit], self.fence.raw, "offscreen frame")?;
        self.fence.wait_and_reset("the offscreen frame")
    }

    /// CPU time of the last [`Offscreen::render`] spent in this crate's code (uniform and joint
    /// writes, trajectory upload checks, command recording), excluding the driver's execution.
    pub fn last_cpu_time(&self) -> std::time::Duration {
        self.last_cpu
    }

    /// The last read-back image.
    pub fn image(&mut self) -> GpuResult<RgbaImage> {
        self.readback.pixels(false, false)
    }
}

impl Drop for Offscreen {
    fn drop(&mut self) {
        let _ = self.device.wait_idle();
    }
}

/// Instance, device, renderer and offscreen target in one: rendering without a window.
pub struct Headless {
    // Dropped top to bottom: target, renderer, device, instance.
    pub offscreen: Offscreen,
    pub renderer: Renderer,
    pub device: Arc<Device>,
    pub instance: Arc<Instance>,
}

impl Headless {
    /// A device chosen and a renderer made as `options` say, drawing into a `width` x
    /// `height` target.
    pub fn new(options: &RenderOptions, width: u32, height: u32) -> GpuResult<Headless> {
        let instance = Instance::new(&InstanceOptions {
            validation: options.validation,
            display: None,
        })?;
        let device = Device::new(instance.clone(), None, options)?;
        let samples = device.physical().samples;
        let renderer = Renderer::new(&device, FORMAT, samples, 1, options)?;
        let offscreen = Offscreen::new(&device, width, height, samples)?;
        Ok(Headless {
            offscreen,
            renderer,
            device,
            instance,
        })
    }

    /// Renders `input` and returns the image.
    pub fn render(&mut self, input: &FrameInput<'_>) -> GpuResult<RgbaImage> {
        self.offscreen.render(&mut self.renderer, input, true)?;
        self.offscreen.image()
    }

    /// Validation warnings and errors so far.
    pub fn validation_messages(&self) -> usize {
        self.instance.validation_log().count()
    }
}
