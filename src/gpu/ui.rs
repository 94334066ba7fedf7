//! The egui pass: draws egui's tessellated primitives over a finished frame (one
//! single-sample pass loading the resolved image) through egui-ash-renderer with this device's
//! allocator. Must not build the UI itself (that is the editor's) nor touch windows.

use std::sync::Arc;

use ash::vk;
use egui_ash_renderer::{DynamicRendering, Options, RenderMode};

use super::command::CommandPool;
use super::device::Device;
use super::error::{GpuError, GpuResult};
use super::image::{colour_copy, rect_between, transition, Image};
use super::options::RenderOptions;

/// One frame of UI from `egui::Context::run_ui` + `tessellate`. The texture changes are
/// applied (and cleared) by the pass, even when the frame itself is skipped.
pub struct UiFrame<'a> {
    pub primitives: &'a [egui::ClippedPrimitive],
    pub textures: &'a mut egui::TexturesDelta,
    pub pixels_per_point: f32,
    /// Opaque rectangles (panel backgrounds) cleared before egui draws over them.
    pub backdrops: &'a [Backdrop],
    /// Drawn last, over everything and never cached: what moves every frame across panels
    /// that otherwise stay the same (the playhead over the dopesheet).
    pub overlay: &'a [egui::ClippedPrimitive],
}

/// A panel background the UI leaves to this pass: its rectangle is cleared to its colour
/// before egui's primitives are drawn. A clear costs almost nothing, where egui's textured,
/// blended triangles over a whole panel cost milliseconds on a CPU device; the pixels are the
/// same (egui's shader returns an opaque fill's colour unchanged).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Backdrop {
    /// In points (egui's units).
    pub rect: egui::Rect,
    /// Opaque, as egui would paint it.
    pub colour: egui::Color32,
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
    colour_format: vk::Format,
    /// Panels drawn in earlier frames, reused while their primitives stay the same.
    panels: Option<PanelCache>,
    /// A texture changed since the panels were cached (their glyphs may have moved).
    textures_changed: bool,
    cache_enabled: bool,
    stats: UiStats,
}

/// The pixels of panels drawn earlier (an image of the target's size and format) and, per
/// cached rectangle, a hash of the primitives and backdrop it was drawn from.
struct PanelCache {
    image: Image,
    /// `UNDEFINED` until the first copy into it, then `TRANSFER_SRC_OPTIMAL`.
    layout: vk::ImageLayout,
    held: Vec<(vk::Rect2D, u64)>,
}

/// How the UI pass drew panels ([`UiPass::stats`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UiStats {
    /// Frames drawn without the panel cache (a primitive outside every panel, a texture
    /// change, or no target image to copy with).
    pub live_frames: u64,
    /// Panels drawn by egui and then cached.
    pub panels_drawn: u64,
    /// Panels copied from the cache instead.
    pub panels_copied: u64,
}

impl UiPass {
    /// The pass for targets of `colour_format`; panels are reused as `options.ui_cache` says.
    pub fn new(
        device: &Arc<Device>,
        colour_format: vk::Format,
        frames_in_flight: usize,
        options: &RenderOptions,
    ) -> GpuResult<UiPass> {
        let mode = RenderMode::DynamicRendering(DynamicRendering {
            color_attachment_format: colour_format,
            depth_attachment_format: None,
            stencil_attachment_format: None,
        });
        let egui_options = Options {
            // Its vertex buffers turn over at each draw, and a frame draws twice at most (the
            // panels, then the overlay).
            in_flight_frames: 2 * frames_in_flight.max(1),
            ..Options::default()
        };
        let renderer = EguiRenderer::with_gpu_allocator(
            device.shared_allocator(),
            device.raw.clone(),
            mode,
            egui_options,
        )
        .map_err(ui_err("creating the renderer"))?;
        let pool = CommandPool::new(device.clone(), "egui textures")?;
        Ok(UiPass {
            renderer,
            pool,
            device: device.clone(),
            pending_free: Vec::new(),
            colour_format,
            panels: None,
            textures_changed: true,
            cache_enabled: options.ui_cache,
            stats: UiStats::default(),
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
        self.textures_changed |= !textures.set.is_empty() || !textures.free.is_empty();
        self.pending_free.extend(textures.free.iter().copied());
        textures.clear();
        Ok(())
    }

    /// Whether panels may be reused from earlier frames (as [`RenderOptions::ui_cache`] said
    /// at creation until changed here).
    pub fn set_cache(&mut self, enabled: bool) {
        self.cache_enabled = enabled;
        if let Some(p) = self.panels.as_mut() {
            p.held.clear();
        }
    }

    pub fn stats(&self) -> UiStats {
        self.stats
    }

    /// Records the UI over `view` (colour attachment layout, contents kept), every primitive.
    pub fn record(
        &mut self,
        cmd: vk::CommandBuffer,
        view: vk::ImageView,
        extent: vk::Extent2D,
        ui: &UiFrame<'_>,
    ) -> GpuResult<()> {
        let all: Vec<usize> = (0..ui.backdrops.len()).collect();
        self.draw(cmd, view, extent, ui, &all, ui.primitives)?;
        self.draw_overlay(cmd, view, extent, ui)
    }

    fn draw_overlay(
        &mut self,
        cmd: vk::CommandBuffer,
        view: vk::ImageView,
        extent: vk::Extent2D,
        ui: &UiFrame<'_>,
    ) -> GpuResult<()> {
        if ui.overlay.is_empty() {
            return Ok(());
        }
        self.draw(cmd, view, extent, ui, &[], ui.overlay)
    }

    /// Records the UI over `image` / `view` (colour attachment layout, left in it; the image
    /// can be a copy source and destination). When every primitive lies inside a backdrop,
    /// a panel whose primitives are those of a cached one is copied from the cache instead
    /// of drawn, and the panels drawn are cached; else everything is drawn.
    pub fn record_cached(
        &mut self,
        cmd: vk::CommandBuffer,
        image: vk::Image,
        view: vk::ImageView,
        extent: vk::Extent2D,
        ui: &UiFrame<'_>,
    ) -> GpuResult<()> {
        let extents: Vec<egui::Rect> = ui.primitives.iter().map(extent_of).collect();
        let owners = panel_of_each(ui, &extents);
        let textures_changed = std::mem::replace(&mut self.textures_changed, false);
        let Some(owners) = owners.filter(|_| self.cache_enabled && !textures_changed) else {
            if let Some(p) = self.panels.as_mut() {
                p.held.clear();
            }
            self.stats.live_frames += 1;
            return self.record(cmd, view, extent, ui);
        };
        if self
            .panels
            .as_ref()
            .is_none_or(|p| p.image.extent != extent)
        {
            // A frame in flight may still copy from the old image.
            self.device.wait_idle()?;
            self.panels = None;
            self.panels = Some(PanelCache {
                image: Image::new(
                    &self.device,
                    extent,
                    self.colour_format,
                    vk::SampleCountFlags::TYPE_1,
                    // (An attachment usage, for the view every `Image` has.)
                    vk::ImageUsageFlags::TRANSFER_SRC
                        | vk::ImageUsageFlags::TRANSFER_DST
                        | vk::ImageUsageFlags::COLOR_ATTACHMENT,
                    vk::ImageAspectFlags::COLOR,
                    "cached UI panels",
                )?,
                layout: vk::ImageLayout::UNDEFINED,
                held: Vec::new(),
            });
        }
        let Some(cache) = self.panels.as_ref() else {
            return self.record(cmd, view, extent, ui);
        };
        // Per backdrop: its pixels and the hash of what it shows; drawn when that is not
        // cached, or when a backdrop holding it is drawn (its clear covers this one).
        let rects: Vec<Option<vk::Rect2D>> = ui
            .backdrops
            .iter()
            .map(|b| pixel_rect(b.rect, ui.pixels_per_point, extent))
            .collect();
        let hashes: Vec<u64> = rects
            .iter()
            .enumerate()
            .map(|(i, r)| r.map_or(0, |r| panel_hash(ui, &owners, i, r)))
            .collect();
        let mut drawn: Vec<bool> = rects
            .iter()
            .zip(&hashes)
            .map(|(r, &h)| r.is_some_and(|r| !cache.held.contains(&(r, h))))
            .collect();
        for i in 0..rects.len() {
            if let (true, Some(outer)) = (drawn[i], rects[i]) {
                for (j, r) in rects.iter().enumerate() {
                    if r.is_some_and(|r| contains(&outer, &r)) {
                        drawn[j] = true;
                    }
                }
            }
        }
        let mut draw = Vec::new();
        let mut drawn_rects = Vec::new();
        let mut copied = Vec::new();
        for (i, r) in rects.iter().enumerate() {
            let Some(r) = *r else { continue };
            if drawn[i] {
                draw.push(i);
                drawn_rects.push((r, hashes[i]));
            } else {
                copied.push(r);
            }
        }
        // One copy per outermost rectangle (those inside it come with it).
        let copy: Vec<vk::Rect2D> = copied
            .iter()
            .enumerate()
            .filter(|(i, r)| {
                !copied
                    .iter()
                    .enumerate()
                    .any(|(j, o)| j != *i && contains(o, r) && (o != *r || j < *i))
            })
            .map(|(_, r)| *r)
            .collect();
        let (cache_image, cache_layout) = (cache.image.raw, cache.layout);
        let device = self.device.clone();
        let d = &device.raw;
        let colour = vk::ImageAspectFlags::COLOR;
        let attach = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
        let src = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
        let dst = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
        let written = (
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
            vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
        );
        let drawing = (
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
            vk::AccessFlags::COLOR_ATTACHMENT_READ | vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
        );
        let read = (
            vk::PipelineStageFlags::TRANSFER,
            vk::AccessFlags::TRANSFER_READ,
        );
        let write = (
            vk::PipelineStageFlags::TRANSFER,
            vk::AccessFlags::TRANSFER_WRITE,
        );
        let regions = |rects: &[vk::Rect2D]| -> Vec<vk::ImageCopy> {
            rects.iter().map(|r| colour_copy(*r)).collect()
        };
        if !copy.is_empty() {
            transition(d, cmd, image, colour, attach, dst, written, write);
            // SAFETY: recording outside a pass; the cache is in the source layout (left so
            // below), the target in the destination layout (barrier above); the regions lie
            // inside both images, which share their extent and format.
            unsafe { d.cmd_copy_image(cmd, cache_image, src, image, dst, &regions(&copy)) };
            transition(d, cmd, image, colour, dst, attach, write, drawing);
        }
        let drawn_points: Vec<egui::Rect> = draw
            .iter()
            .filter_map(|&i| ui.backdrops.get(i).map(|b| b.rect))
            .collect();
        let mut primitives = Vec::new();
        for ((p, o), e) in ui.primitives.iter().zip(&owners).zip(&extents) {
            if draw.contains(o) {
                primitives.push(p.clone());
                continue;
            }
            // A kept panel's primitive reaching into a panel drawn now (one inside it): that
            // panel's clear covered it there, so it is drawn again, clipped to that panel.
            for r in &drawn_points {
                if e.intersect(*r).is_positive() {
                    let mut again = p.clone();
                    again.clip_rect = p.clip_rect.intersect(*r);
                    primitives.push(again);
                }
            }
        }
        self.draw(cmd, view, extent, ui, &draw, &primitives)?;
        if !drawn_rects.is_empty() {
            let rects: Vec<vk::Rect2D> = drawn_rects.iter().map(|(r, _)| *r).collect();
            transition(d, cmd, image, colour, attach, src, written, read);
            // After earlier frames' copies out of the cache (write after read); the other
            // rectangles keep their contents.
            transition(d, cmd, cache_image, colour, cache_layout, dst, read, write);
            // SAFETY: as above, with the roles swapped.
            unsafe { d.cmd_copy_image(cmd, image, src, cache_image, dst, &regions(&rects)) };
            transition(d, cmd, cache_image, colour, dst, src, write, read);
            transition(d, cmd, image, colour, src, attach, read, drawing);
            if let Some(p) = self.panels.as_mut() {
                p.layout = src;
                // A rectangle holding a redrawn one stays valid (whatever is inside it is
                // copied or drawn after it); one redrawn now holds only its new pixels.
                p.held.retain(|(r, _)| {
                    !drawn_rects
                        .iter()
                        .any(|(w, _)| overlap(r, w) && (!contains(r, w) || r == w))
                });
                p.held.extend(drawn_rects);
            }
        }
        self.stats.panels_drawn += draw.len() as u64;
        self.stats.panels_copied += (rects.iter().flatten().count() - draw.len()) as u64;
        self.draw_overlay(cmd, view, extent, ui)
    }

    /// One pass over `view`: the backdrops `backdrops` cleared, then `primitives` drawn.
    fn draw(
        &mut self,
        cmd: vk::CommandBuffer,
        view: vk::ImageView,
        extent: vk::Extent2D,
        ui: &UiFrame<'_>,
        backdrops: &[usize],
        primitives: &[egui::ClippedPrimitive],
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
        // Outer backdrops first: the ones inside them are cleared over them.
        let rect_of = |i: usize| {
            ui.backdrops
                .get(i)
                .and_then(|b| pixel_rect(b.rect, ui.pixels_per_point, extent))
        };
        let mut order: Vec<(usize, vk::Rect2D)> = backdrops
            .iter()
            .filter_map(|&i| Some((i, rect_of(i)?)))
            .collect();
        let depth = |r: &vk::Rect2D| {
            (0..ui.backdrops.len())
                .filter_map(rect_of)
                .filter(|o| contains(o, r))
                .count()
        };
        order.sort_by_key(|(_, r)| depth(r));
        for (i, rect) in order {
            let Some(b) = ui.backdrops.get(i) else {
                continue;
            };
            let rect = vk::ClearRect {
                rect,
                base_array_layer: 0,
                layer_count: 1,
            };
            let [r, g, bl, a] = b.colour.to_array().map(|c| c as f32 / 255.0);
            let clear = [vk::ClearAttachment {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                color_attachment: 0,
                clear_value: vk::ClearValue {
                    color: vk::ClearColorValue {
                        float32: [r, g, bl, a],
                    },
                },
            }];
            // SAFETY: inside the pass begun above; the rectangle lies inside the render area.
            unsafe { d.cmd_clear_attachments(cmd, &clear, &[rect]) };
        }
        let drawn = self
            .renderer
            .cmd_draw(cmd, extent, ui.pixels_per_point, primitives);
        // SAFETY: closes the rendering begun above.
        unsafe { d.cmd_end_rendering(cmd) };
        drawn.map_err(ui_err("recording"))
    }
}

/// Where a primitive can draw: its clip rectangle, and for a mesh only where its vertices are.
fn extent_of(p: &egui::ClippedPrimitive) -> egui::Rect {
    match &p.primitive {
        egui::epaint::Primitive::Mesh(m) => m.calc_bounds().intersect(p.clip_rect),
        egui::epaint::Primitive::Callback(_) => p.clip_rect,
    }
}

/// For every primitive (drawing within `extents`), the innermost backdrop whose rectangle holds
/// its extent (so it draws nowhere else); `None` when one lies in none (a floating window, a
/// tooltip): then the panels cannot be cached apart from the rest.
fn panel_of_each(ui: &UiFrame<'_>, extents: &[egui::Rect]) -> Option<Vec<usize>> {
    let eps = 1e-3;
    extents
        .iter()
        .map(|&c| {
            // The innermost backdrop holding the extent (the smallest).
            ui.backdrops
                .iter()
                .enumerate()
                .filter(|(_, b)| {
                    let r = b.rect;
                    c.min.x >= r.min.x - eps
                        && c.min.y >= r.min.y - eps
                        && c.max.x <= r.max.x + eps
                        && c.max.y <= r.max.y + eps
                })
                .min_by(|(_, a), (_, b)| a.rect.area().total_cmp(&b.rect.area()))
                .map(|(i, _)| i)
        })
        .collect()
}

/// A hash of backdrop `panel` (its pixels and colour) and the primitives inside it.
fn panel_hash(ui: &UiFrame<'_>, owners: &[usize], panel: usize, rect: vk::Rect2D) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    (
        rect.offset.x,
        rect.offset.y,
        rect.extent.width,
        rect.extent.height,
    )
        .hash(&mut h);
    ui.pixels_per_point.to_bits().hash(&mut h);
    if let Some(b) = ui.backdrops.get(panel) {
        b.colour.to_array().hash(&mut h);
    }
    for (p, _) in ui
        .primitives
        .iter()
        .zip(owners)
        .filter(|(_, &o)| o == panel)
    {
        let c = p.clip_rect;
        [c.min.x, c.min.y, c.max.x, c.max.y]
            .map(f32::to_bits)
            .hash(&mut h);
        match &p.primitive {
            egui::epaint::Primitive::Mesh(m) => {
                m.texture_id.hash(&mut h);
                m.indices.hash(&mut h);
                for v in &m.vertices {
                    [v.pos.x, v.pos.y, v.uv.x, v.uv.y]
                        .map(f32::to_bits)
                        .hash(&mut h);
                    v.color.to_array().hash(&mut h);
                }
            }
            // Painted by a callback, which may change without its primitive changing.
            egui::epaint::Primitive::Callback(_) => std::ptr::addr_of!(*p).hash(&mut h),
        }
    }
    h.finish()
}

/// Whether `outer` holds every pixel of `inner`.
fn contains(outer: &vk::Rect2D, inner: &vk::Rect2D) -> bool {
    let (ox, oy) = (outer.offset.x as i64, outer.offset.y as i64);
    let (ix, iy) = (inner.offset.x as i64, inner.offset.y as i64);
    ix >= ox
        && iy >= oy
        && ix + inner.extent.width as i64 <= ox + outer.extent.width as i64
        && iy + inner.extent.height as i64 <= oy + outer.extent.height as i64
}

fn overlap(a: &vk::Rect2D, b: &vk::Rect2D) -> bool {
    let (ax, ay) = (a.offset.x as i64, a.offset.y as i64);
    let (bx, by) = (b.offset.x as i64, b.offset.y as i64);
    ax < bx + b.extent.width as i64
        && bx < ax + a.extent.width as i64
        && ay < by + b.extent.height as i64
        && by < ay + a.extent.height as i64
}

/// The pixels of `rect` (points) inside `extent`: every pixel it touches (egui's scissors
/// round the same way); `None` when there are none.
pub fn pixel_rect(
    rect: egui::Rect,
    pixels_per_point: f32,
    extent: vk::Extent2D,
) -> Option<vk::Rect2D> {
    let lo = |v: f32, max: u32| ((v * pixels_per_point).floor().max(0.0) as u32).min(max);
    let hi = |v: f32, max: u32| ((v * pixels_per_point).ceil().max(0.0) as u32).min(max);
    let (x0, x1) = (lo(rect.min.x, extent.width), hi(rect.max.x, extent.width));
    let (y0, y1) = (lo(rect.min.y, extent.height), hi(rect.max.y, extent.height));
    rect_between(x0, y0, x1, y1)
}
