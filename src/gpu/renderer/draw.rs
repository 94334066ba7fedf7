//! Draw recording of one frame's pass: push constants of every pipeline, beginning a pass on
//! the frame's attachments, the character (opaque, then ghosts), the effector cubes, the grid,
//! the cached paths composited over what was drawn since, the markers and hand cursors.
//! Must not upload anything.

use ash::vk;
use glam::{Mat4, Quat, Vec3};

use super::super::cover::{self, PixelRect};
use super::super::image::rect_between;
use super::super::pipeline::PUSH_STAGES;
use super::super::scene::{EffectorCube, EffectorState, FrameInput, MeshId};
use super::layer::LayerUse;
use super::material::{GpuMaterial, FLAG_BLEND, FLAG_FLAT, FLAG_MASK};
use super::paths::PathsDrawn;
use super::{Attachments, FrameUniforms, Renderer, CUBE_SIZE};

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct MeshPush {
    pub(super) world_from_model: [f32; 16],
    pub(super) colour: [f32; 4],
    /// First joint matrix, skinned (0 / 1), material flags, alpha cutoff (`f32` bits).
    pub(super) params: [u32; 4],
    /// The material's UV transform, two rows of a 2x3 matrix.
    pub(super) uv_rows: [[f32; 4]; 2],
}

impl MeshPush {
    fn new(world: Mat4, colour: [f32; 4], params: [u32; 4], material: &GpuMaterial) -> MeshPush {
        MeshPush {
            world_from_model: world.to_cols_array(),
            colour,
            params,
            uv_rows: material.uv_rows,
        }
    }
}

/// Push constants of `line.vert` / `line.frag` (markers).
#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct LinePush {
    pub(super) colour: [f32; 4],
    pub(super) point: [f32; 4],
    pub(super) shape: [f32; 4],
    pub(super) params: [u32; 4],
}

/// Push constants of `grid.frag`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct GridPush {
    pub(super) background: [f32; 4],
}

/// Push constants of `path.vert` / `path.frag`.
#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct PathPush {
    pub(super) colour0: [f32; 4],
    pub(super) colour1: [f32; 4],
    pub(super) highlight: [f32; 4],
    pub(super) times: [f32; 4],
    pub(super) shape: [f32; 4],
    pub(super) params: [u32; 4],
}

pub(super) const MODE_DISC: u32 = 1;
pub(super) const MODE_RING: u32 = 2;
pub(super) const MODE_DOTS: u32 = 3;

impl Renderer {
    /// Records the frame's pass: the grid (unless the frame starts from the cached layer), the
    /// character and cubes, the ghosts, the paths (drawn, or composited from the cached layer
    /// over what was drawn since), then the markers and cursors.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn record_pass(
        &self,
        cmd: vk::CommandBuffer,
        set: vk::DescriptorSet,
        input: &FrameInput<'_>,
        targets: &Attachments,
        uniforms: &FrameUniforms,
        layer: LayerUse,
        character: Option<(&[MeshId], u32, Mat4)>,
        ghosts: &[(u32, f32)],
    ) {
        let extent = targets.extent;
        let ghosts_drawn = character.is_some() && !ghosts.is_empty();
        let d = &self.device.raw;
        let stages = PUSH_STAGES;
        let load = if layer == LayerUse::Direct {
            vk::AttachmentLoadOp::CLEAR
        } else {
            vk::AttachmentLoadOp::LOAD
        };
        let bg = input.background;
        let clear = [bg[0], bg[1], bg[2], 1.0];
        self.begin_pass(cmd, set, targets, targets.colour, load, clear);
        let p = &self.pipelines;
        // SAFETY: `cmd` is recording (caller); every bound object lives until the frame's fence.
        unsafe {
            if layer == LayerUse::Direct {
                self.draw_grid(cmd, input);
            }

            // Opaque: character, then the effector cubes; alpha-tested materials after them
            // (their shader discards, which keeps depth from being tested before shading), then
            // blended ones.
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.mesh);
            let (mut masked, mut blended) = (Vec::new(), Vec::new());
            if let Some((meshes, offset, world)) = character {
                for &id in meshes {
                    let Some((push, material)) = self.character_push(id, world, offset) else {
                        continue;
                    };
                    if material.blend {
                        blended.push((id, push, material));
                    } else if material.flags & FLAG_MASK != 0 {
                        masked.push((id, push, material));
                    } else {
                        self.draw_mesh(cmd, id, &push, material);
                    }
                }
            }
            let plain = self.material(None);
            for cube in input.cubes {
                let colour = match cube.state {
                    EffectorState::Normal => [0.82, 0.83, 0.88, 1.0],
                    EffectorState::Selected => [1.0, 0.84, 0.15, 1.0],
                    EffectorState::Grabbed => [0.95, 0.22, 0.18, 1.0],
                };
                if let (Some(world), Some(plain)) = (cube_world(cube), plain) {
                    let push = MeshPush::new(world, colour, [0, 0, 0, 0], plain);
                    self.draw_mesh(cmd, self.cube, &push, plain);
                }
            }

            if !masked.is_empty() {
                d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.mesh_masked);
            }
            for (id, push, material) in masked {
                self.draw_mesh(cmd, id, &push, material);
            }

            // Blended materials, then ghosts (both blended, depth-tested, no depth writes).
            if !blended.is_empty() || ghosts_drawn {
                d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.ghost);
            }
            for (id, push, material) in blended {
                self.draw_mesh(cmd, id, &push, material);
            }
            if let (Some((meshes, _, world)), Some(plain)) = (character, plain) {
                if ghosts_drawn {
                    for &(offset, alpha) in ghosts {
                        let colour = [0.55, 0.68, 0.95, alpha];
                        let flags = FLAG_FLAT | FLAG_BLEND;
                        let push = MeshPush::new(world, colour, [offset, 1, flags, 0], plain);
                        for &id in meshes {
                            self.draw_mesh(cmd, id, &push, plain);
                        }
                    }
                }
            }

            // Trajectories, on top of everything. The cached layer holds them already except
            // over what was drawn since: there they are composited from the paths layer.
            if layer == LayerUse::Direct {
                self.draw_paths(cmd, input, uniforms, PathsDrawn::All);
            } else if character.is_some() || !input.cubes.is_empty() {
                // The cached paths over the pixels the character and cubes cover (those inside
                // a rectangle around them, when they can be bounded).
                let full = targets.area;
                let (ax, ay) = (full.offset.x as u32, full.offset.y as u32);
                let (aw, ah) = (ax + full.extent.width, ay + full.extent.height);
                let scissor = match self.drawn_rect(input, uniforms) {
                    None => Some(full),
                    Some(rect) => {
                        rect.clamped(extent.width, extent.height)
                            .and_then(|(x, y, w, h)| {
                                // Within the pixels drawn.
                                let (x1, y1) = ((x + w).min(aw), (y + h).min(ah));
                                rect_between(x.max(ax), y.max(ay), x1, y1)
                            })
                    }
                };
                if let Some(scissor) = scissor {
                    d.cmd_set_scissor(cmd, 0, &[scissor]);
                    d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.composite);
                    d.cmd_bind_descriptor_sets(
                        cmd,
                        vk::PipelineBindPoint::GRAPHICS,
                        p.layout,
                        1,
                        &[self.layer.set],
                        &[],
                    );
                    d.cmd_draw(cmd, 3, 1, 0, 0);
                    d.cmd_set_scissor(cmd, 0, &[full]);
                }
            }

            // The live path (not in the cached layer) over the others.
            if layer != LayerUse::Direct {
                self.draw_paths(cmd, input, uniforms, PathsDrawn::Live);
            }

            // Markers, on top.
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.line);
            self.draw_path_markers(cmd, input);
            for c in input.cursors {
                if c.position.is_finite() {
                    let colour = if c.lost {
                        [0.45, 0.45, 0.45]
                    } else if c.grabbing {
                        [0.3, 1.0, 0.4]
                    } else {
                        [0.95, 0.95, 0.95]
                    };
                    let push = LinePush {
                        colour: [colour[0], colour[1], colour[2], 1.0],
                        point: c.position.extend(1.0).to_array(),
                        shape: [if c.grabbing { 7.0 } else { 10.0 }, 2.5, 0.0, 0.0],
                        params: [0, MODE_RING, 1, 0],
                    };
                    d.cmd_push_constants(cmd, p.layout, stages, 0, bytemuck::bytes_of(&push));
                    d.cmd_draw(cmd, 6, 1, 0, 0);
                }
            }
            d.cmd_end_rendering(cmd);
        }
    }

    /// Begins a pass drawing into `colour` (resolved as `targets` says; cleared to `clear` when
    /// `load` says so) with a cleared depth, and sets the viewport, scissor and descriptor set.
    pub(super) fn begin_pass(
        &self,
        cmd: vk::CommandBuffer,
        set: vk::DescriptorSet,
        targets: &Attachments,
        colour: vk::ImageView,
        load: vk::AttachmentLoadOp,
        clear: [f32; 4],
    ) {
        let extent = targets.extent;
        let colour_attachment = {
            let a = vk::RenderingAttachmentInfo::default()
                .image_view(colour)
                .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .load_op(load)
                .store_op(if targets.resolve.is_some() {
                    vk::AttachmentStoreOp::DONT_CARE
                } else {
                    vk::AttachmentStoreOp::STORE
                })
                .clear_value(vk::ClearValue {
                    color: vk::ClearColorValue { float32: clear },
                });
            match targets.resolve {
                Some(view) => a
                    .resolve_mode(vk::ResolveModeFlags::AVERAGE)
                    .resolve_image_view(view)
                    .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
                None => a,
            }
        };
        let colour_attachments = [colour_attachment];
        let depth_attachment = vk::RenderingAttachmentInfo::default()
            .image_view(targets.depth)
            .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .clear_value(vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 1.0,
                    stencil: 0,
                },
            });
        let area = targets.area;
        let rendering = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(&colour_attachments)
            .depth_attachment(&depth_attachment);
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: extent.width as f32,
            height: extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let d = &self.device.raw;
        // SAFETY: `cmd` is recording outside a pass (caller); the attachments are in the
        // layouts named above.
        unsafe {
            d.cmd_begin_rendering(cmd, &rendering);
            d.cmd_set_viewport(cmd, 0, &[viewport]);
            d.cmd_set_scissor(cmd, 0, &[area]);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.pipelines.layout,
                0,
                &[set],
                &[],
            );
        }
    }

    /// The push constants and material of character mesh `id` (`None`: unknown mesh).
    fn character_push(
        &self,
        id: MeshId,
        world: Mat4,
        joints: u32,
    ) -> Option<(MeshPush, &GpuMaterial)> {
        let mesh = self.mesh(id)?;
        let material = self.material(mesh.material)?;
        let colour = if mesh.material.is_some() {
            material.colour
        } else {
            mesh.colour
        };
        let params = [joints, 1, material.flags, material.cutoff.to_bits()];
        Some((MeshPush::new(world, colour, params, material), material))
    }

    /// Draws mesh `id` with `material`'s texture, culling back faces unless it is
    /// double-sided.
    ///
    /// # Safety
    /// `cmd` is recording inside a pass begun by [`Renderer::begin_pass`], a mesh pipeline
    /// bound.
    unsafe fn draw_mesh(
        &self,
        cmd: vk::CommandBuffer,
        id: MeshId,
        push: &MeshPush,
        material: &GpuMaterial,
    ) {
        let d = &self.device.raw;
        let Some(m) = self.mesh(id) else {
            return;
        };
        let cull = if material.double_sided {
            vk::CullModeFlags::NONE
        } else {
            vk::CullModeFlags::BACK
        };
        d.cmd_set_cull_mode(cmd, cull);
        d.cmd_bind_descriptor_sets(
            cmd,
            vk::PipelineBindPoint::GRAPHICS,
            self.pipelines.layout,
            1,
            &[material.set],
            &[],
        );
        d.cmd_bind_vertex_buffers(cmd, 0, &[m.vertices.raw], &[0]);
        d.cmd_bind_index_buffer(cmd, m.indices.raw, 0, vk::IndexType::UINT32);
        d.cmd_push_constants(
            cmd,
            self.pipelines.layout,
            PUSH_STAGES,
            0,
            bytemuck::bytes_of(push),
        );
        d.cmd_draw_indexed(cmd, m.index_count, 1, 0, 0, 0);
    }

    /// The ground grid, opaque over the clear colour (it blends with the background in the
    /// shader, so it needs neither blending nor a depth test): everything else is drawn over it.
    ///
    /// # Safety
    /// `cmd` is recording inside a pass begun by [`Renderer::begin_pass`].
    pub(super) unsafe fn draw_grid(&self, cmd: vk::CommandBuffer, input: &FrameInput<'_>) {
        if !input.grid {
            return;
        }
        let d = &self.device.raw;
        let stages = PUSH_STAGES;
        let bg = input.background;
        let push = GridPush {
            background: [bg[0], bg[1], bg[2], 1.0],
        };
        d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipelines.grid);
        d.cmd_push_constants(
            cmd,
            self.pipelines.layout,
            stages,
            0,
            bytemuck::bytes_of(&push),
        );
        d.cmd_draw(cmd, 6, 1, 0, 0);
    }
    /// A rectangle holding every pixel the character and cubes can cover this frame (`None`:
    /// they cannot be bounded or reach behind the eye).
    fn drawn_rect(&self, input: &FrameInput<'_>, frame: &FrameUniforms) -> Option<PixelRect> {
        let mut points: Vec<Vec3> = Vec::new();
        if let Some(c) = &input.character {
            for id in c.meshes {
                for b in self.meshes.get(id.0)?.joint_boxes.as_ref()? {
                    let m = c.world_from_model * *c.skinning.get(b.joint as usize)?;
                    points.extend(b.corners().map(|p| m.transform_point3(p)));
                }
            }
        }
        for cube in input.cubes {
            if let Some(m) = cube_world(cube) {
                points.extend(
                    cover::box_corners(Vec3::splat(-0.5), Vec3::splat(0.5))
                        .map(|p| m.transform_point3(p)),
                );
            }
        }
        let clip_from_world = Mat4::from_cols_array(&frame.clip_from_world);
        cover::pixel_rect(
            clip_from_world,
            frame.viewport[0],
            frame.viewport[1],
            points,
        )
        .map(|r| r.expand(1.0))
    }
}

/// Where an effector cube is drawn (`None`: not finite).
fn cube_world(cube: &EffectorCube) -> Option<Mat4> {
    let size = if cube.state == EffectorState::Normal {
        CUBE_SIZE
    } else {
        CUBE_SIZE * 1.3
    };
    let rot = if cube.rotation.is_finite() {
        cube.rotation.normalize()
    } else {
        Quat::IDENTITY
    };
    let world = Mat4::from_scale_rotation_translation(Vec3::splat(size), rot, cube.position);
    world.is_finite().then_some(world)
}
