//! Offscreen rendering: a multisampled colour + depth target resolved into an RGBA8 image and
//! read back to host memory (PNG output), and [`Headless`], a whole renderer without a window.
//! Must not touch windows or swapchains.

use std::path::Path;
use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::buffer::Buffer;
use super::command::{CommandPool, Fence};
use super::device::Device;
use super::error::{vk_err, GpuError, GpuResult};
use super::image::{transition, Image};
use super::instance::{Instance, InstanceOptions};
use super::renderer::{Attachments, Renderer, DEPTH_FORMAT};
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
    readback: Buffer,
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
        let depth = Image::new(
            device,
            extent,
            DEPTH_FORMAT,
            samples,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
            vk::ImageAspectFlags::DEPTH,
            "offscreen depth",
        )?;
        let pool = CommandPool::new(device.clone(), "offscreen")?;
        let cmd = pool.allocate(1)?[0];
        let fence = Fence::new(device.clone(), false)?;
        let readback = Buffer::new(
            device,
            width as u64 * height as u64 * 4,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
            "offscreen readback",
        )?;
        Ok(Offscreen {
            readback,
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
        let colour = vk::ImageAspectFlags::COLOR;
        let depth = vk::ImageAspectFlags::DEPTH;
        let undefined = (
            vk::PipelineStageFlags::TOP_OF_PIPE,
            vk::AccessFlags::empty(),
        );
        let colour_out = (
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
            vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
        );
        let depth_out = (
            vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
                | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS,
            vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE
                | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ,
        );
        let attach = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
        let final_image = self.resolve.as_ref().unwrap_or(&self.colour).raw;
        // SAFETY: the previous submission of `cmd` was waited for (fence) before returning.
        unsafe {
            d.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
                .map_err(vk_err("vkResetCommandBuffer (offscreen)"))?;
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            d.begin_command_buffer(cmd, &begin)
                .map_err(vk_err("vkBeginCommandBuffer (offscreen)"))?;
        }
        transition(
            d,
            cmd,
            self.colour.raw,
            colour,
            vk::ImageLayout::UNDEFINED,
            attach,
            undefined,
            colour_out,
        );
        if let Some(r) = &self.resolve {
            transition(
                d,
                cmd,
                r.raw,
                colour,
                vk::ImageLayout::UNDEFINED,
                attach,
                undefined,
                colour_out,
            );
        }
        transition(
            d,
            cmd,
            self.depth.raw,
            depth,
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
            undefined,
            depth_out,
        );
        let targets = Attachments {
            colour: self.colour.view,
            resolve: self.resolve.as_ref().map(|r| r.view),
            depth: self.depth.view,
            extent: self.extent,
            colour_image: self.resolve.is_none().then_some(self.colour.raw),
        };
        let recorded = renderer.record(cmd, 0, input, &targets);
        if recorded.is_ok() && read_back {
            transition(
                d,
                cmd,
                final_image,
                colour,
                attach,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                colour_out,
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
                    width: self.extent.width,
                    height: self.extent.height,
                    depth: 1,
                });
            let to_host = vk::BufferMemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                .dst_access_mask(vk::AccessFlags::HOST_READ)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .buffer(self.readback.raw)
                .offset(0)
                .size(vk::WHOLE_SIZE);
            // SAFETY: recording; the buffer holds width * height * 4 bytes.
            unsafe {
                d.cmd_copy_image_to_buffer(
                    cmd,
                    final_image,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    self.readback.raw,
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
        let n = self.extent.width as usize * self.extent.height as usize * 4;
        let bytes = self.readback.mapped_mut()?;
        let pixels = bytes
            .get(..n)
            .ok_or_else(|| GpuError::Invalid("readback buffer too small".into()))?
            .to_vec();
        Ok(RgbaImage {
            width: self.extent.width,
            height: self.extent.height,
            pixels,
        })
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
    pub fn new(options: &InstanceOptions, width: u32, height: u32) -> GpuResult<Headless> {
        let instance = Instance::new(options)?;
        let device = Device::new(instance.clone(), None)?;
        let samples = device.physical().samples;
        let renderer = Renderer::new(&device, FORMAT, samples, 1)?;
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
