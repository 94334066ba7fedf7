//! The scene renderer: pipelines, meshes, per-frame uniform and joint buffers, the trajectory
//! point buffer (re-uploaded only when the take's generation changes) and the recording of one
//! frame's draws into a command buffer. Knows nothing about where the image goes (offscreen
//! target or swapchain) and never touches windows or the editor.

use std::sync::Arc;

use ash::vk;
use glam::{Mat4, Quat, Vec3};
use gpu_allocator::MemoryLocation;

use super::buffer::Buffer;
use super::cover::{self, JointBox, PixelRect};
use super::device::Device;
use super::error::{vk_err, GpuError, GpuResult};
use super::image::{copy_into_attachment, transition, Image};
use super::lod;
use super::pipeline::{MeshVertex, Pipelines, PATH_BINDINGS, PATH_POINT_BYTES};
use super::scene::{self, EffectorCube, EffectorState, FrameInput, Trajectories};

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
    /// Bounds of the skinned mesh (`None`: it cannot be bounded, see `cover::joint_boxes`).
    joint_boxes: Option<Vec<JointBox>>,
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
    /// The image behind `colour` when it can be a copy destination (`TRANSFER_DST` usage):
    /// only then can the frame start from the cached layer.
    pub colour_image: Option<vk::Image>,
}

/// How a frame uses the cached layer.
#[derive(Clone, Copy, Debug, PartialEq)]
enum LayerUse {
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
struct LayerKey {
    extent: (u32, u32),
    clip_from_world: [f32; 16],
    eye: [f32; 4],
    background: [f32; 3],
    grid: bool,
    /// The generation of the trajectory points drawn (none: no paths).
    points: Option<u64>,
    selected: Option<crate::core::Effector>,
    segment: Option<(f64, f64)>,
    inspect: bool,
}

/// The cached layers (single-sample, in the targets' colour format) and what they hold.
struct LayerCache {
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

pub struct Renderer {
    // Declared in reverse order of creation: Rust drops fields top to bottom.
    layer: Option<LayerCache>,
    frames: Vec<FrameData>,
    points: Buffer,
    meshes: Vec<GpuMesh>,
    cube: MeshId,
    descriptor_pool: vk::DescriptorPool,
    /// Set 1 of the composite pipeline: the cached paths layer and `sampler`.
    layer_set: vk::DescriptorSet,
    sampler: vk::Sampler,
    pipelines: Pipelines,
    device: Arc<Device>,
    paths: Vec<PathRange>,
    /// Per path of the last upload: its points and their levels of detail.
    path_levels: Vec<(crate::core::Effector, Vec<[f32; 4]>, Vec<lod::Level>)>,
    points_generation: Option<u64>,
    /// Incremented on every points upload (descriptor sets compare with it).
    points_version: u64,
    uploads: u64,
    colour_format: vk::Format,
    samples: vk::SampleCountFlags,
    layer_cache_enabled: bool,
    last_layer_key: Option<LayerKey>,
    layer_stats: LayerStats,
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
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::SAMPLED_IMAGE,
                descriptor_count: 1,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::SAMPLER,
                descriptor_count: 1,
            },
        ];
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(n + 1)
            .pool_sizes(&sizes);
        // SAFETY: valid device.
        let descriptor_pool = unsafe { device.raw.create_descriptor_pool(&pool_info, None) }
            .map_err(vk_err("vkCreateDescriptorPool"))?;
        let mut renderer = Renderer {
            layer: None,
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
            layer_set: vk::DescriptorSet::null(),
            sampler: vk::Sampler::null(),
            pipelines,
            device: device.clone(),
            paths: Vec::new(),
            path_levels: Vec::new(),
            points_generation: None,
            points_version: 1,
            uploads: 0,
            colour_format,
            samples,
            layer_cache_enabled: std::env::var_os("AIRPUPPET_LAYER_CACHE").is_none_or(|v| v != "0"),
            last_layer_key: None,
            layer_stats: LayerStats::default(),
        };
        renderer.cube = renderer.upload_mesh(&cube_mesh())?;
        let sampler_info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::NEAREST)
            .min_filter(vk::Filter::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE);
        // SAFETY: valid device; destroyed in `Drop`.
        renderer.sampler = unsafe { device.raw.create_sampler(&sampler_info, None) }
            .map_err(vk_err("vkCreateSampler (cached layer)"))?;
        let layer_layouts = [renderer.pipelines.layer_set_layout];
        let layer_alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(descriptor_pool)
            .set_layouts(&layer_layouts);
        // SAFETY: the pool has room for this set.
        renderer.layer_set = unsafe { device.raw.allocate_descriptor_sets(&layer_alloc) }
            .map_err(vk_err("vkAllocateDescriptorSets (cached layer)"))?
            .into_iter()
            .next()
            .ok_or_else(|| GpuError::Invalid("no descriptor set for the cached layer".into()))?;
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

    /// Whether frames may start from a cached layer of the grid and paths (on unless
    /// `AIRPUPPET_LAYER_CACHE=0`); the pixels are the same either way (within rounding where a
    /// path crosses the character).
    pub fn set_layer_cache(&mut self, enabled: bool) {
        self.layer_cache_enabled = enabled;
        if !enabled {
            self.last_layer_key = None;
            if let Some(l) = self.layer.as_mut() {
                l.holds = None;
            }
        }
    }

    /// How frames have used the cached layer so far.
    pub fn layer_stats(&self) -> LayerStats {
        self.layer_stats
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
            joint_boxes: cover::joint_boxes(&data.positions, &data.joints, &data.weights),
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
        // A path equal to one of the last upload (a recording in progress changes one) keeps
        // its levels of detail.
        let mut previous = std::mem::take(&mut self.path_levels);
        for p in &tr.paths {
            let levels_of_p = match previous
                .iter()
                .position(|(e, points, _)| *e == p.effector && *points == p.points)
            {
                Some(i) => previous.swap_remove(i).2,
                None => lod::levels(&p.points),
            };
            let mut levels = Vec::new();
            for level in &levels_of_p {
                levels.push(LevelRange {
                    tolerance: level.tolerance,
                    first: data.len() as u32,
                    count: level.points.len() as u32,
                });
                data.extend_from_slice(&level.points);
            }
            self.path_levels
                .push((p.effector, p.points.clone(), levels_of_p));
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

    /// Writes frame `frame`'s uniforms and joints and records its passes into `cmd` (outside
    /// a pass). The caller has waited for this frame's previous submission and put the
    /// attachments in the attachment layouts, where they are left.
    ///
    /// When the grid and paths would come out as in the frame before (same view, take,
    /// selection, segment and size; no ghosts), they are drawn once into cache images and
    /// later frames start from a copy of them: the character and cubes are drawn over it and
    /// the cached paths composited over them only, so the pixels are those of drawing
    /// everything (within rounding where a path crosses the character).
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
        let ghosts_drawn = character.is_some() && !ghosts.is_empty();
        let layer = self.layer_use(input, targets, &uniforms, ghosts_drawn)?;
        if let LayerUse::Build(key) = layer {
            self.record_layer(cmd, set, input, targets, &uniforms, key)?;
        }
        if layer != LayerUse::Direct {
            if let Some(image) = targets.colour_image {
                self.copy_layer_into(cmd, image, extent);
            }
        }
        let d = &device.raw;
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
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
                    self.draw_mesh(cmd, id, &push);
                }
            }
            for cube in input.cubes {
                let colour = match cube.state {
                    EffectorState::Normal => [0.82, 0.83, 0.88, 1.0],
                    EffectorState::Selected => [1.0, 0.84, 0.15, 1.0],
                    EffectorState::Grabbed => [0.95, 0.22, 0.18, 1.0],
                };
                if let Some(world) = cube_world(cube) {
                    self.draw_mesh(
                        cmd,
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
                if ghosts_drawn {
                    d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.ghost);
                    for &(offset, alpha) in &ghosts {
                        let push = MeshPush {
                            world_from_model: world.to_cols_array(),
                            colour: [0.55, 0.68, 0.95, alpha],
                            params: [offset, 1, 0, 0],
                        };
                        for &id in meshes {
                            self.draw_mesh(cmd, id, &push);
                        }
                    }
                }
            }

            // Trajectories, on top of everything. The cached layer holds them already except
            // over what was drawn since: there they are composited from the paths layer.
            if layer == LayerUse::Direct {
                self.draw_paths(cmd, input, &uniforms);
            } else if character.is_some() || !input.cubes.is_empty() {
                // The cached paths over the pixels the character and cubes cover (those inside
                // a rectangle around them, when they can be bounded).
                let full = vk::Rect2D {
                    offset: vk::Offset2D { x: 0, y: 0 },
                    extent,
                };
                let scissor = match self.drawn_rect(input, &uniforms) {
                    None => Some(full),
                    Some(rect) => rect
                        .clamped(extent.width, extent.height)
                        .map(|(x, y, w, h)| vk::Rect2D {
                            offset: vk::Offset2D {
                                x: x as i32,
                                y: y as i32,
                            },
                            extent: vk::Extent2D {
                                width: w,
                                height: h,
                            },
                        }),
                };
                if let Some(scissor) = scissor {
                    d.cmd_set_scissor(cmd, 0, &[scissor]);
                    d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.composite);
                    d.cmd_bind_descriptor_sets(
                        cmd,
                        vk::PipelineBindPoint::GRAPHICS,
                        p.layout,
                        1,
                        &[self.layer_set],
                        &[],
                    );
                    d.cmd_draw(cmd, 3, 1, 0, 0);
                    d.cmd_set_scissor(cmd, 0, &[full]);
                }
            }

            // Markers, on top.
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.line);
            self.draw_path_markers(cmd, input);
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

    /// Decides how this frame uses the cached layer (the grid and the paths, which depend on
    /// the view but not on the playhead), making the cache image when it is to be built.
    /// A layer is built only once its view (the key without the take) has held for two frames
    /// in a row, so that frames whose view changes every time (an orbit drag, a headset) draw
    /// directly, as without it.
    fn layer_use(
        &mut self,
        input: &FrameInput<'_>,
        targets: &Attachments,
        uniforms: &FrameUniforms,
        ghosts_drawn: bool,
    ) -> GpuResult<LayerUse> {
        let view = &input.view;
        let points = input
            .trajectories
            .map(|t| t.generation)
            .filter(|&g| self.points_generation == Some(g));
        // Ghosts are blended over the character but under the paths, which a layer drawn
        // before the character cannot give.
        // Single-sample targets only: the composite reads the paths pixel for pixel.
        let cacheable = self.layer_cache_enabled
            && self.samples == vk::SampleCountFlags::TYPE_1
            && targets.colour_image.is_some()
            && !ghosts_drawn
            && (input.grid || points.is_some());
        let key = cacheable.then_some(LayerKey {
            extent: (targets.extent.width, targets.extent.height),
            clip_from_world: uniforms.clip_from_world,
            eye: uniforms.eye,
            background: input.background,
            grid: input.grid,
            points,
            selected: view.selected,
            segment: view.segment,
            inspect: view.inspect,
        });
        let previous = std::mem::replace(&mut self.last_layer_key, key);
        let Some(key) = key else {
            self.layer_stats.direct += 1;
            return Ok(LayerUse::Direct);
        };
        if self.layer.as_ref().is_some_and(|l| l.holds == Some(key)) {
            self.layer_stats.hits += 1;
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
            self.layer_stats.direct += 1;
            return Ok(LayerUse::Direct);
        }
        match &mut self.layer {
            Some(l) if l.scene.extent == targets.extent => l.holds = None,
            _ => {
                // A frame in flight may still read the old images.
                self.device.wait_idle()?;
                self.layer = None;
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
                    sampler: self.sampler,
                    image_view: vk::ImageView::null(),
                    image_layout: vk::ImageLayout::UNDEFINED,
                }];
                let writes = [
                    vk::WriteDescriptorSet::default()
                        .dst_set(self.layer_set)
                        .dst_binding(0)
                        .descriptor_type(vk::DescriptorType::SAMPLED_IMAGE)
                        .image_info(&image_info),
                    vk::WriteDescriptorSet::default()
                        .dst_set(self.layer_set)
                        .dst_binding(1)
                        .descriptor_type(vk::DescriptorType::SAMPLER)
                        .image_info(&sampler_info),
                ];
                // SAFETY: the device is idle, so the set is not in use.
                unsafe { self.device.raw.update_descriptor_sets(&writes, &[]) };
                self.layer = Some(layer);
            }
        }
        self.layer_stats.builds += 1;
        Ok(LayerUse::Build(key))
    }

    /// Records the cached layers: the grid with the paths over it (copied into targets), and
    /// the paths alone over transparent black, which blending leaves premultiplied
    /// (composited over the character).
    fn record_layer(
        &mut self,
        cmd: vk::CommandBuffer,
        set: vk::DescriptorSet,
        input: &FrameInput<'_>,
        targets: &Attachments,
        uniforms: &FrameUniforms,
        key: LayerKey,
    ) -> GpuResult<()> {
        let Some(layer) = self.layer.as_ref() else {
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
                self.draw_paths(cmd, input, uniforms);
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
        if let Some(l) = self.layer.as_mut() {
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
    fn copy_layer_into(&self, cmd: vk::CommandBuffer, image: vk::Image, extent: vk::Extent2D) {
        if let Some(layer) = self.layer.as_ref() {
            // The layer was left in the transfer source layout by `record_layer`.
            copy_into_attachment(
                &self.device.raw,
                cmd,
                layer.scene.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                image,
                extent,
            );
        }
    }

    /// Begins a pass drawing into `colour` (resolved as `targets` says; cleared to `clear` when
    /// `load` says so) with a cleared depth,
    /// and sets the viewport, scissor and descriptor set.
    fn begin_pass(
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
        let area = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent,
        };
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

    /// # Safety
    /// `cmd` is recording inside a pass begun by [`Renderer::begin_pass`], mesh pipeline bound.
    unsafe fn draw_mesh(&self, cmd: vk::CommandBuffer, id: MeshId, push: &MeshPush) {
        let d = &self.device.raw;
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let m = &self.meshes[id.0];
        d.cmd_bind_vertex_buffers(cmd, 0, &[m.vertices.raw], &[0]);
        d.cmd_bind_index_buffer(cmd, m.indices.raw, 0, vk::IndexType::UINT32);
        d.cmd_push_constants(
            cmd,
            self.pipelines.layout,
            stages,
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
    unsafe fn draw_grid(&self, cmd: vk::CommandBuffer, input: &FrameInput<'_>) {
        if !input.grid {
            return;
        }
        let d = &self.device.raw;
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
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

    /// Records the path strips. Full paths: every path
    /// in inspection mode, else only the selected one; the others are drawn faded underneath.
    /// Each path is drawn at the coarsest level of detail that stays within
    /// [`lod::MAX_ERROR_PX`] of the full path through this frame's `clip_from_world`.
    ///
    /// # Safety
    /// `cmd` is recording inside a pass begun by [`Renderer::begin_pass`].
    unsafe fn draw_paths(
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
        d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipelines.path);
        for r in self.paths.iter().filter(|r| !full(r.effector)) {
            push_path(r, true);
        }
        for r in self.paths.iter().filter(|r| full(r.effector)) {
            push_path(r, false);
        }
    }

    /// The markers of the full paths (line pipeline bound): a dot per key in inspection mode
    /// (when asked) and the playhead's point.
    ///
    /// # Safety
    /// `cmd` is recording inside a pass begun by [`Renderer::begin_pass`].
    unsafe fn draw_path_markers(&self, cmd: vk::CommandBuffer, input: &FrameInput<'_>) {
        let Some(tr) = input.trajectories else { return };
        if self.points_generation != Some(tr.generation) {
            return;
        }
        let d = &self.device.raw;
        let layout = self.pipelines.layout;
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let view = &input.view;
        let full = |e| view.inspect || view.selected == Some(e);
        for r in self.paths.iter().filter(|r| full(r.effector)) {
            if view.key_dots && view.inspect && r.keys_count <= 5000 {
                let push = LinePush {
                    colour: [0.92, 0.92, 0.95, 1.0],
                    shape: [1.2, 0.0, 0.0, 0.0],
                    params: [r.keys_first, MODE_DOTS, r.keys_count, 0],
                    ..LinePush::default()
                };
                d.cmd_push_constants(cmd, layout, stages, 0, bytemuck::bytes_of(&push));
                d.cmd_draw(cmd, 6 * r.keys_count, 1, 0, 0);
            }
            if let Some(p) = tr.point_at(r.effector, view.time) {
                let push = LinePush {
                    colour: [1.0, 1.0, 1.0, 1.0],
                    point: p.extend(1.0).to_array(),
                    shape: [4.0, 1.5, 0.0, 0.0],
                    params: [0, MODE_DISC, 1, 0],
                };
                d.cmd_push_constants(cmd, layout, stages, 0, bytemuck::bytes_of(&push));
                d.cmd_draw(cmd, 6, 1, 0, 0);
            }
        }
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

impl Drop for Renderer {
    fn drop(&mut self) {
        let _ = self.device.wait_idle();
        // SAFETY: the device is idle; sets are freed with their pool.
        unsafe {
            self.device
                .raw
                .destroy_descriptor_pool(self.descriptor_pool, None);
            if self.sampler != vk::Sampler::null() {
                self.device.raw.destroy_sampler(self.sampler, None);
            }
        };
        // Buffers, meshes and pipelines drop after this, each holding the device.
    }
}
