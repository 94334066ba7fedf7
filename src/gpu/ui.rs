//! The egui pass: draws egui's tessellated primitives over a finished frame (one
//! single-sample pass loading the resolved image) through egui-ash-renderer with this device's
//! allocator. Must not build the UI itself (that is the editor's) nor touch windows.

use std::sync::Arc;

use ash::vk;
use egui_ash_renderer::{DynamicRendering, Options, RenderMode};

use super::command::CommandPool;
use super::device::Device;
use super::error::{GpuError, GpuResult};

/// One frame of UI from `egui::Context::run_ui` + `tessellate`. The texture changes are
/// applied (and cleared) by the pass, even when the frame itself is skipped.
pub struct UiFrame<'a> {
    pub primitives: &'a [egui::ClippedPrimitive],
    pub textures: &'a mut egui::TexturesDelta,
    pub pixels_per_point: f32,
}

type EguiRenderer = egui_ash_renderer::Renderer<egui_ash_renderer::allocator::GpuAllocator>;

fn ui_err(what: &str) -> impl FnOnce(egui_ash_renderer::RendererError) -> GpuError + '_ {
    move |e| GpuError::Invalid(format!("egui pass: {what}: {e}"))
}

pub struct UiPass {
    // The egui renderer holds the allocator; it is dropped before the pool and the device.
    renderer: EguiRenderer,
    pool: CommandPool,
    device: Arc<Device>,
    /// Textures egui asked to free, released once the frames using them are done.
    pending_free: Vec<egui::TextureId>,
}

impl UiPass {
    pub fn new(
        device: &Arc<Device>,
        colour_format: vk::Format,
        frames_in_flight: usize,
    ) -> GpuResult<UiPass> {
        let mode = RenderMode::DynamicRendering(DynamicRendering {
            color_attachment_format: colour_format,
            depth_attachment_format: None,
            stencil_attachment_format: None,
        });
        let options = Options {
            in_flight_frames: frames_in_flight.max(1),
            ..Options::default()
        };
        let renderer = EguiRenderer::with_gpu_allocator(
            device.shared_allocator(),
            device.raw.clone(),
            mode,
            options,
        )
        .map_err(ui_err("creating the renderer"))?;
        let pool = CommandPool::new(device.clone(), "egui textures")?;
        Ok(UiPass {
            renderer,
            pool,
            device: device.clone(),
            pending_free: Vec::new(),
        })
    }

    /// Applies egui's texture changes (call before recording; uploads wait on the queue).
    pub fn update_textures(&mut self, textures: &mut egui::TexturesDelta) -> GpuResult<()> {
        if !self.pending_free.is_empty() {
            self.device.wait_idle()?;
            for id in std::mem::take(&mut self.pending_free) {
                self.renderer
                    .free_texture(id)
                    .map_err(ui_err("freeing a texture"))?;
            }
        }
        for (id, deltas) in &textures.set {
            for delta in deltas {
                self.renderer
                    .set_texture(self.device.queue, self.pool.raw, *id, delta)
                    .map_err(ui_err("uploading a texture"))?;
            }
        }
        self.pending_free.extend(textures.free.iter().copied());
        textures.clear();
        Ok(())
    }

    /// Records the UI over `view` (colour attachment layout, contents kept).
    pub fn record(
        &mut self,
        cmd: vk::CommandBuffer,
        view: vk::ImageView,
        extent: vk::Extent2D,
        ui: &UiFrame<'_>,
    ) -> GpuResult<()> {
        let attachment = vk::RenderingAttachmentInfo::default()
            .image_view(view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::LOAD)
            .store_op(vk::AttachmentStoreOp::STORE);
        let attachments = [attachment];
        let area = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent,
        };
        let info = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(&attachments);
        let d = &self.device.raw;
        // SAFETY: `cmd` is recording; the view is in the colour attachment layout (caller).
        unsafe { d.cmd_begin_rendering(cmd, &info) };
        let drawn = self
            .renderer
            .cmd_draw(cmd, extent, ui.pixels_per_point, ui.primitives);
        // SAFETY: closes the rendering begun above.
        unsafe { d.cmd_end_rendering(cmd) };
        drawn.map_err(ui_err("recording"))
    }
}
