//! The cached layers of the grid and paths: what they depend on ([`LayerKey`]), when a frame
//! builds, reuses or bypasses them, their recording and the copy that starts a frame from
//! them. Must not draw the character or cubes.

use ash::vk;

use super::super::device::Device;
use super::super::error::{vk_err, GpuError, GpuResult};
use super::super::image::{copy_into_attachment, transition, Image};
use super::super::scene::FrameInput;
use super::paths::PathsDrawn;
use super::{Attachments, FrameUniforms, Renderer};

/// How a frame uses the cached layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum LayerUse {
    /// Everything drawn into the cleared target.
    Direct,
    /// The layer of this key is drawn into the cache images, then used as for `Hit`.
    Build(LayerKey),
    /// The target starts as a copy of the cached layer; the character and cubes are drawn,
    /// the cached paths composited over them only, then the markers.
    Hit,
}

/// What the cached layer (grid and paths) depends on: equal keys draw equal pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct LayerKey {
    extent: (u32, u32),
    /// The pixels drawn (`Attachments::area`): offset and size.
    area: (i32, i32, u32, u32),
    clip_from_world: [f32; 16],
    eye: [f32; 4],
    background: [f32; 3],
    grid: bool,
    /// The version of the trajectory points drawn, the live path left out (none: no paths),
    /// and which effector's path is live.
    points: Option<(u64, Option<crate::core::Effector>)>,
    selected: Option<crate::core::Effector>,
    segment: Option<(f64, f64)>,
    drag_span: Option<(crate::core::Effector, f64, f64)>,
    inspect: bool,
}

/// The cached layers (single-sample, in the targets' colour format) and what they hold.
pub(super) struct LayerCache {
    /// The grid with the paths over it.
    scene: Image,
    /// The paths alone, premultiplied (read by the composite pipeline through `layer_set`).
    paths: Image,
    holds: Option<LayerKey>,
}

/// How frames used the cached layer of the grid and paths ([`Renderer::layer_stats`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LayerStats {
    /// Frames drawn without it.
    pub direct: u64,
    /// Frames that drew it into the cache image first.
    pub builds: u64,
    /// Frames that started from it.
    pub hits: u64,
}

/// The cache, its descriptor set and sampler (read by the composite pipeline), and the
/// decision state.
pub(super) struct LayerState {
    pub(super) cache: Option<LayerCache>,
    /// Set 1 of the composite pipeline: the cached paths layer and `sampler`.
    pub(super) set: vk::DescriptorSet,
    pub(super) sampler: vk::Sampler,
    pub(super) enabled: bool,
    last_key: Option<LayerKey>,
    pub(super) stats: LayerStats,
}

impl LayerState {
    /// The sampler and the set (from `pool`) of the composite pipeline; no cache image yet.
    pub(super) fn new(
        device: &Device,
        pool: vk::DescriptorPool,
        set_layout: vk::DescriptorSetLayout,
        enabled: bool,
    ) -> GpuResult<LayerState> {
        let sampler_info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::NEAREST)
            .min_filter(vk::Filter::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE);
        // SAFETY: valid device; destroyed in the renderer's `Drop`.
        let sampler = unsafe { device.raw.create_sampler(&sampler_info, None) }
            .map_err(vk_err("vkCreateSampler (cached layer)"))?;
        let layouts = [set_layout];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        // SAFETY: the pool has room for this set.
        let set = match unsafe { device.raw.allocate_descriptor_sets(&alloc) } {
            Ok(sets) => sets.into_iter().next(),
            Err(e) => {
                // SAFETY: created above, unused.
                unsafe { device.raw.destroy_sampler(sampler, None) };
                return Err(vk_err("vkAllocateDescriptorSets (cached layer)")(e));
            }
        };
        let Some(set) = set else {
            // SAFETY: created above, unused.
            unsafe { device.raw.destroy_sampler(sampler, None) };
            return Err(GpuError::Invalid(
                "no descriptor set for the cached layer".into(),
            ));
        };
        Ok(LayerState {
            cache: None,
            set,
            sampler,
            enabled,
            last_key: None,
            stats: LayerStats::default(),
        })
    }

    /// Turns the cache on or off (off: forgets what it holds).
    pub(super) fn set_enabled(&mut self, enabled: bool) {
        self.enabled = enabled;
        if !enabled {
            self.last_key = None;
            if let Some(l) = self.cache.as_mut() {
                l.holds = None;
            }
        }
    }
}

impl Renderer {
    /// Decides how this frame uses the cached layer (the grid and the paths, which depend on
    /// the view but not on the playhead), making the cache image when it is to be built.
    /// A layer is built only once its view (the key without the take) has held for two frames
    /// in a row, so that frames whose view changes every time (an orbit drag, a headset) draw
    /// directly, as without it.
    pub(super) fn layer_use(
        &mut self,
        input: &FrameInput<'_>,
        targets: &Attachments,
        uniforms: &FrameUniforms,
        ghosts_drawn: bool,
    ) -> GpuResult<LayerUse> {
        let view = &input.view;
        let points = input
            .trajectories
            .filter(|t| self.paths.holds(t))
            .map(|_| (self.paths.rest_version, self.paths.live));
        // Ghosts are blended over the character but under the paths, which a layer drawn
        // before the character cannot give.
        // Single-sample targets only: the composite reads the paths pixel for pixel.
        let cacheable = self.layer.enabled
            && self.samples == vk::SampleCountFlags::TYPE_1
            && targets.colour_image.is_some()
            && !ghosts_drawn
            && (input.grid || points.is_some());
        let a = targets.area;
        let key = cacheable.then_some(LayerKey {
            extent: (targets.extent.width, targets.extent.height),
            area: (a.offset.x, a.offset.y, a.extent.width, a.extent.height),
            clip_from_world: uniforms.clip_from_world,
            eye: uniforms.eye,
            background: input.background,
            grid: input.grid,
            points,
            selected: view.selected,
            segment: view.segment,
            drag_span: view.drag_span,
            inspect: view.inspect,
        });
        let previous = std::mem::replace(&mut self.layer.last_key, key);
        let Some(key) = key else {
            self.layer.stats.direct += 1;
            return Ok(LayerUse::Direct);
        };
        if self
            .layer
            .cache
            .as_ref()
            .is_some_and(|l| l.holds == Some(key))
        {
            self.layer.stats.hits += 1;
            return Ok(LayerUse::Hit);
        }
        // Only the take changed (a recording's live path, an edit): the view holds, so the
        // layer is built at once.
        let same_view = |p: &LayerKey| {
            LayerKey {
                points: key.points,
                ..*p
            } == key
        };
        if !previous.as_ref().is_some_and(same_view) {
            self.layer.stats.direct += 1;
            return Ok(LayerUse::Direct);
        }
        match &mut self.layer.cache {
            Some(l) if l.scene.extent == targets.extent => l.holds = None,
            _ => {
                // A frame in flight may still read the old images.
                self.device.wait_idle()?;
                self.layer.cache = None;
                let image = |usage, name| {
                    Image::new(
                        &self.device,
                        targets.extent,
                        self.colour_format,
                        vk::SampleCountFlags::TYPE_1,
                        vk::ImageUsageFlags::COLOR_ATTACHMENT | usage,
                        vk::ImageAspectFlags::COLOR,
                        name,
                    )
                };
                let layer = LayerCache {
                    scene: image(
                        vk::ImageUsageFlags::TRANSFER_SRC,
                        "cached layer (grid, paths)",
                    )?,
                    paths: image(vk::ImageUsageFlags::SAMPLED, "cached layer (paths)")?,
                    holds: None,
                };
                let image_info = [vk::DescriptorImageInfo {
                    sampler: vk::Sampler::null(),
                    image_view: layer.paths.view,
                    image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                }];
                let sampler_info = [vk::DescriptorImageInfo {
                    sampler: self.layer.sampler,
                    image_view: vk::ImageView::null(),
                    image_layout: vk::ImageLayout::UNDEFINED,
                }];
                let writes = [
                    vk::WriteDescriptorSet::default()
                        .dst_set(self.layer.set)
                        .dst_binding(0)
                        .descriptor_type(vk::DescriptorType::SAMPLED_IMAGE)
                        .image_info(&image_info),
                    vk::WriteDescriptorSet::default()
                        .dst_set(self.layer.set)
                        .dst_binding(1)
                        .descriptor_type(vk::DescriptorType::SAMPLER)
                        .image_info(&sampler_info),
                ];
                // SAFETY: the device is idle, so the set is not in use.
                unsafe { self.device.raw.update_descriptor_sets(&writes, &[]) };
                self.layer.cache = Some(layer);
            }
        }
        self.layer.stats.builds += 1;
        Ok(LayerUse::Build(key))
    }

    /// Records the cached layers: the grid with the paths over it (copied into targets), and
    /// the paths alone over transparent black, which blending leaves premultiplied
    /// (composited over the character).
    pub(super) fn record_layer(
        &mut self,
        cmd: vk::CommandBuffer,
        set: vk::DescriptorSet,
        input: &FrameInput<'_>,
        targets: &Attachments,
        uniforms: &FrameUniforms,
        key: LayerKey,
    ) -> GpuResult<()> {
        let Some(layer) = self.layer.cache.as_ref() else {
            return Err(GpuError::Invalid("no cache image to build".into()));
        };
        let d = &self.device.raw;
        let colour = vk::ImageAspectFlags::COLOR;
        let attach = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
        let colour_out = (
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
            vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
        );
        let bg = input.background;
        let passes = [
            (&layer.scene, [bg[0], bg[1], bg[2], 1.0], true),
            (&layer.paths, [0.0; 4], false),
        ];
        for (i, (image, clear, grid)) in passes.into_iter().enumerate() {
            // After any earlier frame's reads of it (write after read), from the stage that
            // reads it.
            let (read_stage, read_layout, read_access) = if grid {
                (
                    vk::PipelineStageFlags::TRANSFER,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    vk::AccessFlags::TRANSFER_READ,
                )
            } else {
                (
                    vk::PipelineStageFlags::FRAGMENT_SHADER,
                    vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                    vk::AccessFlags::SHADER_READ,
                )
            };
            transition(
                d,
                cmd,
                image.raw,
                colour,
                vk::ImageLayout::UNDEFINED,
                attach,
                (read_stage, vk::AccessFlags::empty()),
                colour_out,
            );
            if i > 0 {
                // The passes share the frame's depth image (cleared by each).
                self.depth_barrier(cmd);
            }
            let layer_targets = Attachments {
                colour: image.view,
                resolve: None,
                ..*targets
            };
            self.begin_pass(
                cmd,
                set,
                &layer_targets,
                image.view,
                vk::AttachmentLoadOp::CLEAR,
                clear,
            );
            // SAFETY: recording, inside the pass begun above.
            unsafe {
                if grid {
                    self.draw_grid(cmd, input);
                }
                self.draw_paths(cmd, input, uniforms, PathsDrawn::Cached);
                d.cmd_end_rendering(cmd);
            }
            transition(
                d,
                cmd,
                image.raw,
                colour,
                attach,
                read_layout,
                colour_out,
                (read_stage, read_access),
            );
        }
        self.depth_barrier(cmd);
        if let Some(l) = self.layer.cache.as_mut() {
            l.holds = Some(key);
        }
        Ok(())
    }

    /// Orders a pass's use of the depth image after the previous pass's.
    fn depth_barrier(&self, cmd: vk::CommandBuffer) {
        let depth = vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
        let barrier = vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE)
            .dst_access_mask(
                vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            );
        // SAFETY: recording, outside a pass.
        unsafe {
            self.device.raw.cmd_pipeline_barrier(
                cmd,
                depth,
                depth,
                vk::DependencyFlags::empty(),
                &[barrier],
                &[],
                &[],
            )
        };
    }

    /// Copies the cached layer into the frame's colour image (in the attachment layout, left
    /// in it).
    pub(super) fn copy_layer_into(
        &self,
        cmd: vk::CommandBuffer,
        image: vk::Image,
        area: vk::Rect2D,
    ) {
        if let Some(layer) = self.layer.cache.as_ref() {
            // The layer was left in the transfer source layout by `record_layer`.
            copy_into_attachment(
                &self.device.raw,
                cmd,
                layer.scene.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                image,
                area,
            );
        }
    }
}
