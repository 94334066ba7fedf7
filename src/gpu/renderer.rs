//! The scene renderer: pipelines, meshes, per-frame uniform and joint buffers, the trajectory
//! point buffer (re-uploaded only when the take's generation changes) and the recording of one
//! frame's draws into a command buffer. Knows nothing about where the image goes (offscreen
//! target or swapchain) and never touches windows or the editor.

use std::sync::Arc;

use ash::vk;
use glam::{Mat4, Quat, Vec3};
use gpu_allocator::MemoryLocation;

use super::buffer::Buffer;
use super::device::Device;
use super::error::{vk_err, GpuError, GpuResult};
use super::lod;
use super::pipeline::{MeshVertex, Pipelines, PATH_BINDINGS, PATH_POINT_BYTES};
use super::scene::{self, EffectorState, FrameInput, Trajectories};

/// The depth attachment format of every target.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
/// Edge of an effector cube, metres.
pub const CUBE_SIZE: f32 = 0.07;
/// Half width of a full path / a faded path, pixels.
pub const PATH_HALF_WIDTH: f32 = 2.0;
pub const FADED_HALF_WIDTH: f32 = 1.25;

/// Mesh data as plain arrays (all per-vertex arrays the same length). `joints` index the
/// skinning matrices given each frame; `weights` should sum to 1.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub joints: Vec<[u16; 4]>,
    pub weights: Vec<[f32; 4]>,
    pub indices: Vec<u32>,
    /// Linear RGBA.
    pub base_colour: [f32; 4],
}

impl MeshData {
    /// Checks lengths, index range and finiteness.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.positions.len();
        if n == 0 || self.indices.is_empty() {
            return Err("mesh has no vertices or no triangles".into());
        }
        if self.normals.len() != n || self.joints.len() != n || self.weights.len() != n {
            return Err(format!(
                "mesh arrays differ in length: {n} positions, {} normals, {} joints, {} weights",
                self.normals.len(),
                self.joints.len(),
                self.weights.len()
            ));
        }
        if self.indices.len() % 3 != 0 {
            return Err(format!(
                "mesh has {} indices, not a multiple of 3",
                self.indices.len()
            ));
        }
        if let Some(i) = self.indices.iter().find(|&&i| i as usize >= n) {
            return Err(format!("mesh index {i} is out of range ({n} vertices)"));
        }
        let finite = |a: &[f32]| a.iter().all(|v| v.is_finite());
        if !self.positions.iter().all(|p| finite(p))
            || !self.normals.iter().all(|p| finite(p))
            || !self.weights.iter().all(|p| finite(p))
        {
            return Err("mesh has a non-finite position, normal or weight".into());
        }
        Ok(())
    }

    /// The largest joint index used, plus one.
    pub fn joint_count(&self) -> usize {
        self.joints
            .iter()
            .zip(&self.weights)
            .flat_map(|(j, w)| {
                (0..4)
                    .filter(move |&k| w[k] != 0.0)
                    .map(move |k| j[k] as usize + 1)
            })
            .max()
            .unwrap_or(0)
    }
}

/// A mesh uploaded with [`Renderer::upload_mesh`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MeshId(usize);

struct GpuMesh {
    vertices: Buffer,
    indices: Buffer,
    index_count: u32,
    joint_count: usize,
    colour: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct FrameUniforms {
    clip_from_world: [f32; 16],
    eye: [f32; 4],
    light_dir: [f32; 4],
    viewport: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct MeshPush {
    world_from_model: [f32; 16],
    colour: [f32; 4],
    params: [u32; 4],
}

/// Push constants of `line.vert` / `line.frag` (markers).
#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct LinePush {
    colour: [f32; 4],
    point: [f32; 4],
    shape: [f32; 4],
    params: [u32; 4],
}

/// Push constants of `grid.frag`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GridPush {
    background: [f32; 4],
}

/// Push constants of `path.vert` / `path.frag`.
#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct PathPush {
    colour0: [f32; 4],
    colour1: [f32; 4],
    highlight: [f32; 4],
    times: [f32; 4],
    shape: [f32; 4],
    params: [u32; 4],
}

const MODE_DISC: u32 = 1;
const MODE_RING: u32 = 2;
const MODE_DOTS: u32 = 3;

/// Per frame in flight: uniforms, joint matrices and the descriptor set pointing at them.
struct FrameData {
    uniforms: Buffer,
    joints: Buffer,
    set: vk::DescriptorSet,
    /// The points buffer generation this set points at.
    points_version: u64,
}

/// One level of detail of a path in the points buffer.
#[derive(Clone, Copy, Debug)]
struct LevelRange {
    /// Distance to the full path, metres.
    tolerance: f32,
    first: u32,
    count: u32,
}

/// Where a path's points (at every level of detail) and keys live in the points buffer.
#[derive(Clone, Debug)]
struct PathRange {
    effector: crate::core::Effector,
    /// Full detail first, then coarser.
    levels: Vec<LevelRange>,
    tolerances: Vec<f32>,
    bounds: Option<lod::Bounds>,
    keys_first: u32,
    keys_count: u32,
}

/// Where one frame is drawn: colour (multisampled or not), its resolve target, and depth.
#[derive(Clone, Copy, Debug)]
pub struct Attachments {
    pub colour: vk::ImageView,
    /// Single-sample image the colour is resolved into (when `colour` is multisampled).
    pub resolve: Option<vk::ImageView>,
    pub depth: vk::ImageView,
    pub extent: vk::Extent2D,
}

pub struct Renderer {
    // Declared in reverse order of creation: Rust drops fields top to bottom.
    frames: Vec<FrameData>,
    points: Buffer,
    meshes: Vec<GpuMesh>,
    cube: MeshId,
    descriptor_pool: vk::DescriptorPool,
    pipelines: Pipelines,
    device: Arc<Device>,
    paths: Vec<PathRange>,
    points_generation: Option<u64>,
    /// Incremented on every points upload (descriptor sets compare with it).
    points_version: u64,
    uploads: u64,
    colour_format: vk::Format,
    samples: vk::SampleCountFlags,
}

const INITIAL_JOINTS: usize = 256;

fn cube_mesh() -> MeshData {
    let mut m = MeshData {
        base_colour: [1.0; 4],
        ..MeshData::default()
    };
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let n = Vec3::from_array({
                let mut a = [0.0; 3];
                a[axis] = sign;
                a
            });
            let u = Vec3::from_array({
                let mut a = [0.0; 3];
                a[(axis + 1) % 3] = 1.0;
                a
            });
            let v = n.cross(u);
            let base = m.positions.len() as u32;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                m.positions
                    .push((n * 0.5 + u * 0.5 * a + v * 0.5 * b).to_array());
                m.normals.push(n.to_array());
                m.joints.push([0; 4]);
                m.weights.push([1.0, 0.0, 0.0, 0.0]);
            }
            m.indices
                .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    m
}

impl Renderer {
    /// Pipelines for `colour_format` at `samples` samples per pixel, with `frames_in_flight`
    /// sets of per-frame buffers.
    pub fn new(
        device: &Arc<Device>,
        colour_format: vk::Format,
        samples: vk::SampleCountFlags,
        frames_in_flight: usize,
    ) -> GpuResult<Renderer> {
        let frames_in_flight = frames_in_flight.max(1);
        let pipelines = Pipelines::new(device, colour_format, DEPTH_FORMAT, samples)?;
        let n = frames_in_flight as u32;
        let sizes = [
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::UNIFORM_BUFFER,
                descriptor_count: n,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::STORAGE_BUFFER,
                descriptor_count: 2 * n,
            },
        ];
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(n)
            .pool_sizes(&sizes);
        // SAFETY: valid device.
        let descriptor_pool = unsafe { device.raw.create_descriptor_pool(&pool_info, None) }
            .map_err(vk_err("vkCreateDescriptorPool"))?;
        let mut renderer = Renderer {
            frames: Vec::new(),
            points: Buffer::new(
                device,
                16,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::GpuOnly,
                "trajectory points (empty)",
            )?,
            meshes: Vec::new(),
            cube: MeshId(0),
            descriptor_pool,
            pipelines,
            device: device.clone(),
            paths: Vec::new(),
            points_generation: None,
            points_version: 1,
            uploads: 0,
            colour_format,
            samples,
        };
        renderer.cube = renderer.upload_mesh(&cube_mesh())?;
        let layouts = vec![renderer.pipelines.set_layout; frames_in_flight];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(descriptor_pool)
            .set_layouts(&layouts);
        // SAFETY: the pool has room for these sets.
        let sets = unsafe { device.raw.allocate_descriptor_sets(&alloc) }
            .map_err(vk_err("vkAllocateDescriptorSets"))?;
        for (i, set) in sets.into_iter().enumerate() {
            let uniforms = Buffer::new(
                device,
                std::mem::size_of::<FrameUniforms>() as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                MemoryLocation::CpuToGpu,
                &format!("frame uniforms {i}"),
            )?;
            let joints = Self::joint_buffer(device, INITIAL_JOINTS, i)?;
            renderer.frames.push(FrameData {
                uniforms,
                joints,
                set,
                points_version: 0,
            });
        }
        Ok(renderer)
    }

    fn joint_buffer(device: &Arc<Device>, count: usize, frame: usize) -> GpuResult<Buffer> {
        Buffer::new(
            device,
            (count * 64) as u64,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::CpuToGpu,
            &format!("joint matrices {frame}"),
        )
    }

    pub fn colour_format(&self) -> vk::Format {
        self.colour_format
    }

    pub fn samples(&self) -> vk::SampleCountFlags {
        self.samples
    }

    pub fn frames_in_flight(&self) -> usize {
        self.frames.len()
    }

    /// How many times trajectory points were uploaded (once per take generation).
    pub fn trajectory_uploads(&self) -> u64 {
        self.uploads
    }

    /// Uploads a mesh (validated first) into device-local buffers.
    pub fn upload_mesh(&mut self, data: &MeshData) -> GpuResult<MeshId> {
        data.validate().map_err(GpuError::Invalid)?;
        let vertices: Vec<MeshVertex> = (0..data.positions.len())
            .map(|i| MeshVertex {
                position: data.positions[i],
                normal: data.normals[i],
                joints: data.joints[i],
                weights: data.weights[i],
            })
            .collect();
        let vb = Buffer::with_data(
            &self.device,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            bytemuck::cast_slice(&vertices),
            "mesh vertices",
        )?;
        let ib = Buffer::with_data(
            &self.device,
            vk::BufferUsageFlags::INDEX_BUFFER,
            bytemuck::cast_slice(&data.indices),
            "mesh indices",
        )?;
        self.meshes.push(GpuMesh {
            vertices: vb,
            indices: ib,
            index_count: data.indices.len() as u32,
            joint_count: data.joint_count(),
            colour: data.base_colour,
        });
        Ok(MeshId(self.meshes.len() - 1))
    }

    /// Replaces the trajectory points when `trajectories.generation` differs from the last
    /// upload (waits for the device to be idle first, since in-flight frames read them).
    fn sync_trajectories(&mut self, trajectories: Option<&Trajectories>) -> GpuResult<()> {
        let Some(tr) = trajectories else {
            return Ok(());
        };
        if self.points_generation == Some(tr.generation) {
            return Ok(());
        }
        // Two points of padding at both ends: the path pipeline's vertex bindings start up to
        // 24 bytes before a level's first point and read 16 bytes past its last.
        const PAD: [[f32; 4]; 2] = [[0.0; 4]; 2];
        let mut data: Vec<[f32; 4]> = Vec::with_capacity(tr.point_count() * 4);
        data.extend_from_slice(&PAD);
        let mut paths = Vec::new();
        for p in &tr.paths {
            let mut levels = Vec::new();
            for level in lod::levels(&p.points) {
                levels.push(LevelRange {
                    tolerance: level.tolerance,
                    first: data.len() as u32,
                    count: level.points.len() as u32,
                });
                data.extend_from_slice(&level.points);
            }
            let keys_first = data.len() as u32;
            data.extend_from_slice(&p.keys);
            paths.push(PathRange {
                effector: p.effector,
                tolerances: levels.iter().map(|l| l.tolerance).collect(),
                levels,
                bounds: lod::Bounds::of(&p.points),
                keys_first,
                keys_count: p.keys.len() as u32,
            });
        }
        data.extend_from_slice(&PAD);
        if data.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(GpuError::Invalid("a trajectory point is not finite".into()));
        }
        let buffer = Buffer::with_data(
            &self.device,
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::VERTEX_BUFFER,
            bytemuck::cast_slice(&data),
            "trajectory points",
        )?;
        self.device.wait_idle()?;
        self.points = buffer;
        self.paths = paths;
        self.points_generation = Some(tr.generation);
        self.points_version += 1;
        self.uploads += 1;
        Ok(())
    }

    /// Writes frame `frame`'s uniforms and joints and records its draws into `cmd` (between
    /// begin/end rendering on `targets`). The caller has waited for this frame's previous
    /// submission and put the attachments in the attachment layouts.
    pub fn record(
        &mut self,
        cmd: vk::CommandBuffer,
        frame: usize,
        input: &FrameInput<'_>,
        targets: &Attachments,
    ) -> GpuResult<()> {
        let frame = frame % self.frames.len();
        self.sync_trajectories(input.trajectories)?;
        let extent = targets.extent;
        if extent.width == 0 || extent.height == 0 {
            return Err(GpuError::Invalid("cannot render to a 0x0 target".into()));
        }
        let camera = input.camera;
        let (clip_from_world, eye, right) = match input.eye {
            Some(v) => (v.clip_from_world, v.eye, v.right),
            None => (
                camera.clip_from_world(extent.width, extent.height),
                camera.eye(),
                camera.right(),
            ),
        };
        let light = (Vec3::new(0.4, 1.0, 0.6) + right * 0.3).normalize_or_zero();
        let uniforms = FrameUniforms {
            clip_from_world: clip_from_world.to_cols_array(),
            eye: eye.extend(1.0).to_array(),
            light_dir: light.extend(0.0).to_array(),
            viewport: [
                extent.width as f32,
                extent.height as f32,
                1.0 / extent.width as f32,
                1.0 / extent.height as f32,
            ],
        };

        // Joint matrices: the character first, then each ghost.
        let mut joints: Vec<[f32; 16]> = Vec::new();
        let mut character = None;
        let mut ghosts = Vec::new();
        if let Some(c) = &input.character {
            let mut needed = 0;
            for id in c.meshes {
                let mesh = self
                    .meshes
                    .get(id.0)
                    .ok_or_else(|| GpuError::Invalid("unknown mesh id".into()))?;
                needed = needed.max(mesh.joint_count);
            }
            let fits = |s: &[Mat4]| s.len() >= needed && s.iter().all(|m| m.is_finite());
            if !fits(c.skinning) {
                return Err(GpuError::Invalid(format!(
                    "the character needs {needed} finite skinning matrices, got {}",
                    c.skinning.len()
                )));
            }
            character = Some((c.meshes, 0u32, c.world_from_model));
            joints.extend(c.skinning.iter().map(Mat4::to_cols_array));
            for g in input.ghosts {
                if fits(g.skinning) {
                    ghosts.push((joints.len() as u32, g.alpha.clamp(0.0, 1.0)));
                    joints.extend(g.skinning.iter().map(Mat4::to_cols_array));
                }
            }
        }
        let device = self.device.clone();
        let points_version = self.points_version;
        let points_raw = self.points.raw;
        {
            let f = &mut self.frames[frame];
            f.uniforms.write(0, bytemuck::bytes_of(&uniforms))?;
            let mut rebind = f.points_version != points_version;
            if (f.joints.size() as usize) < joints.len() * 64 {
                f.joints = Self::joint_buffer(&device, joints.len().next_power_of_two(), frame)?;
                rebind = true;
            }
            if !joints.is_empty() {
                f.joints.write(0, bytemuck::cast_slice(&joints))?;
            }
            if rebind {
                let ub = [vk::DescriptorBufferInfo {
                    buffer: f.uniforms.raw,
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                }];
                let jb = [vk::DescriptorBufferInfo {
                    buffer: f.joints.raw,
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                }];
                let pb = [vk::DescriptorBufferInfo {
                    buffer: points_raw,
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                }];
                let writes = [
                    vk::WriteDescriptorSet::default()
                        .dst_set(f.set)
                        .dst_binding(0)
                        .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                        .buffer_info(&ub),
                    vk::WriteDescriptorSet::default()
                        .dst_set(f.set)
                        .dst_binding(1)
                        .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                        .buffer_info(&jb),
                    vk::WriteDescriptorSet::default()
                        .dst_set(f.set)
                        .dst_binding(2)
                        .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                        .buffer_info(&pb),
                ];
                // SAFETY: this frame's previous submission has completed (caller), so the set is
                // not in use.
                unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
                f.points_version = points_version;
            }
        }
        let set = self.frames[frame].set;
        let d = &device.raw;
        let bg = input.background;
        let colour_attachment = {
            let a = vk::RenderingAttachmentInfo::default()
                .image_view(targets.colour)
                .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(if targets.resolve.is_some() {
                    vk::AttachmentStoreOp::DONT_CARE
                } else {
                    vk::AttachmentStoreOp::STORE
                })
                .clear_value(vk::ClearValue {
                    color: vk::ClearColorValue {
                        float32: [bg[0], bg[1], bg[2], 1.0],
                    },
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
        let area = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent,
        };
        let rendering = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(&colour_attachments)
            .depth_attachment(&depth_attachment);
        let p = &self.pipelines;
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: extent.width as f32,
            height: extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        // SAFETY: `cmd` is recording (caller); every bound object lives until the frame's fence.
        unsafe {
            d.cmd_begin_rendering(cmd, &rendering);
            d.cmd_set_viewport(cmd, 0, &[viewport]);
            d.cmd_set_scissor(cmd, 0, &[area]);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                p.layout,
                0,
                &[set],
                &[],
            );

            let draw_mesh = |id: MeshId, push: &MeshPush| {
                let m = &self.meshes[id.0];
                d.cmd_bind_vertex_buffers(cmd, 0, &[m.vertices.raw], &[0]);
                d.cmd_bind_index_buffer(cmd, m.indices.raw, 0, vk::IndexType::UINT32);
                d.cmd_push_constants(cmd, p.layout, stages, 0, bytemuck::bytes_of(push));
                d.cmd_draw_indexed(cmd, m.index_count, 1, 0, 0, 0);
            };

            // The ground grid first, opaque over the clear colour (it blends with the background
            // in the shader, so it needs neither blending nor a depth test): everything else is
            // drawn over it.
            if input.grid {
                let push = GridPush {
                    background: [bg[0], bg[1], bg[2], 1.0],
                };
                d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.grid);
                d.cmd_push_constants(cmd, p.layout, stages, 0, bytemuck::bytes_of(&push));
                d.cmd_draw(cmd, 6, 1, 0, 0);
            }

            // Opaque: character, then the effector cubes.
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.mesh);
            if let Some((meshes, offset, world)) = character {
                for &id in meshes {
                    let colour = self.meshes[id.0].colour;
                    let push = MeshPush {
                        world_from_model: world.to_cols_array(),
                        colour,
                        params: [offset, 1, 0, 0],
                    };
                    draw_mesh(id, &push);
                }
            }
            for cube in input.cubes {
                let colour = match cube.state {
                    EffectorState::Normal => [0.82, 0.83, 0.88, 1.0],
                    EffectorState::Selected => [1.0, 0.84, 0.15, 1.0],
                    EffectorState::Grabbed => [0.95, 0.22, 0.18, 1.0],
                };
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
                let world =
                    Mat4::from_scale_rotation_translation(Vec3::splat(size), rot, cube.position);
                if world.is_finite() {
                    draw_mesh(
                        self.cube,
                        &MeshPush {
                            world_from_model: world.to_cols_array(),
                            colour,
                            params: [0, 0, 0, 0],
                        },
                    );
                }
            }

            // Ghosts (blended, depth-tested, no depth writes).
            if let Some((meshes, _, world)) = character {
                if !ghosts.is_empty() {
                    d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.ghost);
                    for &(offset, alpha) in &ghosts {
                        let push = MeshPush {
                            world_from_model: world.to_cols_array(),
                            colour: [0.55, 0.68, 0.95, alpha],
                            params: [offset, 1, 0, 0],
                        };
                        for &id in meshes {
                            draw_mesh(id, &push);
                        }
                    }
                }
            }

            // Trajectories and markers, on top of everything.
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.line);
            self.draw_trajectories(cmd, input, &uniforms);
            for c in input.cursors {
                if c.position.is_finite() {
                    let colour = if c.grabbing {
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
        Ok(())
    }

    /// Records the path draws (line pipeline bound). Full paths: every path in inspection mode,
    /// else only the selected one; the others are drawn faded underneath. Each path is drawn at
    /// the coarsest level of detail that stays within [`lod::MAX_ERROR_PX`] of the full path
    /// through this frame's `clip_from_world`.
    fn draw_trajectories(
        &self,
        cmd: vk::CommandBuffer,
        input: &FrameInput<'_>,
        frame: &FrameUniforms,
    ) {
        let Some(tr) = input.trajectories else { return };
        if self.points_generation != Some(tr.generation) {
            return;
        }
        let d = &self.device.raw;
        let layout = self.pipelines.layout;
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let view = &input.view;
        let duration = tr.duration.max(1e-6) as f32;
        let (seg_on, seg_start, seg_end) = match view.segment {
            Some((s, e)) => (1.0, s as f32, if e < 0.0 { -1.0 } else { e as f32 }),
            None => (0.0, 0.0, -1.0),
        };
        let full = |e| view.inspect || view.selected == Some(e);
        let bg = input.background;
        let clip_from_world = Mat4::from_cols_array(&frame.clip_from_world);
        let (width, height) = (frame.viewport[0], frame.viewport[1]);
        let push_path = |r: &PathRange, faded: bool| {
            let ppm = r
                .bounds
                .and_then(|b| lod::pixels_per_metre(clip_from_world, width, height, &b));
            let Some(level) = r.levels.get(lod::choose(&r.tolerances, ppm)) else {
                return;
            };
            if level.count < 2 {
                return;
            }
            let highlighted = !faded && (view.inspect || view.selected == Some(r.effector));
            // Faded paths are mixed towards the background rather than made transparent, so
            // that overlapping segments do not darken; the mix is linear in the colour, so the
            // gradient's ends and the highlight are mixed here.
            let fade = if faded { scene::FADE } else { 0.0 };
            let mixed = |c: [f32; 3], a: f32| {
                let m = |i: usize| c[i] + (bg[i] - c[i]) * fade;
                [m(0), m(1), m(2), a]
            };
            let push = PathPush {
                colour0: mixed(scene::PATH_START, 1.0),
                colour1: mixed(scene::PATH_END, 0.0),
                highlight: mixed(
                    scene::SEGMENT_HIGHLIGHT,
                    if highlighted { seg_on } else { 0.0 },
                ),
                times: [1.0 / duration, seg_start, seg_end, 0.0],
                shape: [
                    if faded {
                        FADED_HALF_WIDTH
                    } else {
                        PATH_HALF_WIDTH
                    },
                    0.0,
                    0.0,
                    0.0,
                ],
                params: [level.first, level.count, 0, 0],
            };
            let first = level.first as u64 * PATH_POINT_BYTES;
            let offsets: [u64; PATH_BINDINGS as usize] =
                std::array::from_fn(|b| first + b as u64 * PATH_POINT_BYTES / 2 - 3 * 8);
            let buffers = [self.points.raw; PATH_BINDINGS as usize];
            // SAFETY: recording; the level lies inside the points buffer with two points of
            // padding on each side, so every binding's reads stay inside it.
            unsafe {
                d.cmd_bind_vertex_buffers(cmd, 0, &buffers, &offsets);
                d.cmd_push_constants(cmd, layout, stages, 0, bytemuck::bytes_of(&push));
                d.cmd_draw(cmd, 2 * level.count, 1, 0, 0);
            }
        };
        // SAFETY: recording; the path pipeline shares the layout and descriptor set.
        unsafe { d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipelines.path) };
        for r in self.paths.iter().filter(|r| !full(r.effector)) {
            push_path(r, true);
        }
        for r in self.paths.iter().filter(|r| full(r.effector)) {
            push_path(r, false);
        }
        // SAFETY: as above; markers are triangle lists.
        unsafe { d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipelines.line) };
        for r in self.paths.iter().filter(|r| full(r.effector)) {
            if view.key_dots && view.inspect && r.keys_count <= 5000 {
                let push = LinePush {
                    colour: [0.92, 0.92, 0.95, 1.0],
                    shape: [1.2, 0.0, 0.0, 0.0],
                    params: [r.keys_first, MODE_DOTS, r.keys_count, 0],
                    ..LinePush::default()
                };
                // SAFETY: as above.
                unsafe {
                    d.cmd_push_constants(cmd, layout, stages, 0, bytemuck::bytes_of(&push));
                    d.cmd_draw(cmd, 6 * r.keys_count, 1, 0, 0);
                }
            }
            if let Some(p) = tr.point_at(r.effector, view.time) {
                let push = LinePush {
                    colour: [1.0, 1.0, 1.0, 1.0],
                    point: p.extend(1.0).to_array(),
                    shape: [4.0, 1.5, 0.0, 0.0],
                    params: [0, MODE_DISC, 1, 0],
                };
                // SAFETY: as above.
                unsafe {
                    d.cmd_push_constants(cmd, layout, stages, 0, bytemuck::bytes_of(&push));
                    d.cmd_draw(cmd, 6, 1, 0, 0);
                }
            }
        }
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        let _ = self.device.wait_idle();
        // SAFETY: the device is idle; sets are freed with their pool.
        unsafe {
            self.device
                .raw
                .destroy_descriptor_pool(self.descriptor_pool, None)
        };
        // Buffers, meshes and pipelines drop after this, each holding the device.
    }
}
