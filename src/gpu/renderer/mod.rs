//! The scene renderer: pipelines, per-frame uniform and joint buffers and the recording of one
//! frame into a command buffer, split by concept into [`mesh`] (meshes), [`material`] (textures
//! and materials), [`paths`] (path upload and levels of detail), [`layer`] (the cached layers
//! of grid and paths), [`contacts`] (foot contacts marked on the paths) and [`draw`] (the
//! pass's draws). Knows nothing about where the image goes (offscreen target, swapchain or an
//! external image) and never touches windows or the editor.

mod contacts;
mod draw;
mod layer;
mod material;
mod mesh;
mod paths;

use std::sync::Arc;

use ash::vk;
use glam::{Mat4, Vec3};
use gpu_allocator::MemoryLocation;

use super::buffer::Buffer;
use super::device::Device;
use super::error::{vk_err, GpuError, GpuResult};
use super::options::RenderOptions;
use super::pipeline::Pipelines;
use super::scene::{FrameInput, MeshId};
use layer::{LayerState, LayerUse};
use material::MaterialStore;
use mesh::GpuMesh;
use paths::PathBuffer;

pub use layer::LayerStats;
pub use material::MaterialId;
pub use mesh::MeshData;

/// The depth attachment format of every target.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
/// Edge of an effector cube, metres.
pub const CUBE_SIZE: f32 = 0.07;
/// Half width of a full path / a faded path, pixels.
pub const PATH_HALF_WIDTH: f32 = 2.0;
pub const FADED_HALF_WIDTH: f32 = 1.25;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct FrameUniforms {
    clip_from_world: [f32; 16],
    eye: [f32; 4],
    light_dir: [f32; 4],
    viewport: [f32; 4],
}

/// Per frame in flight: uniforms, joint matrices and the descriptor set pointing at them.
struct FrameData {
    uniforms: Buffer,
    joints: Buffer,
    set: vk::DescriptorSet,
    /// The points buffer generation this set points at.
    points_version: u64,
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
    /// The pixels drawn (the whole extent unless [`FrameInput::visible`] says less).
    pub area: vk::Rect2D,
}

impl Attachments {
    /// The attachments drawing into `target` (single-sample): directly, or through the
    /// multisampled `msaa` resolved into it. `copy_in` is `target`'s image when it can be a
    /// copy destination (ignored with `msaa`: the cached layer is single-sample).
    pub fn new(
        target: vk::ImageView,
        msaa: Option<vk::ImageView>,
        depth: vk::ImageView,
        extent: vk::Extent2D,
        copy_in: Option<vk::Image>,
    ) -> Attachments {
        match msaa {
            Some(m) => Attachments {
                colour: m,
                resolve: Some(target),
                depth,
                extent,
                colour_image: None,
                area: whole(extent),
            },
            None => Attachments {
                colour: target,
                resolve: None,
                depth,
                extent,
                colour_image: copy_in,
                area: whole(extent),
            },
        }
    }

    /// These attachments drawing only `visible` (clamped to the extent; none: everything).
    fn within(&self, visible: Option<(u32, u32, u32, u32)>) -> Attachments {
        let (w, h) = (self.extent.width, self.extent.height);
        let area = visible
            .and_then(|(x, y, vw, vh)| {
                let (x1, y1) = (x.saturating_add(vw).min(w), y.saturating_add(vh).min(h));
                super::image::rect_between(x.min(w), y.min(h), x1, y1)
            })
            .unwrap_or(whole(self.extent));
        Attachments { area, ..*self }
    }
}

/// The whole of `extent`.
fn whole(extent: vk::Extent2D) -> vk::Rect2D {
    vk::Rect2D {
        offset: vk::Offset2D { x: 0, y: 0 },
        extent,
    }
}

pub struct Renderer {
    // Declared in reverse order of creation: Rust drops fields top to bottom.
    layer: LayerState,
    frames: Vec<FrameData>,
    paths: PathBuffer,
    meshes: Vec<GpuMesh>,
    cube: MeshId,
    materials: MaterialStore,
    /// The material of meshes without one (white, untextured, double-sided).
    plain: MaterialId,
    descriptor_pool: vk::DescriptorPool,
    pipelines: Pipelines,
    device: Arc<Device>,
    colour_format: vk::Format,
    samples: vk::SampleCountFlags,
}

const INITIAL_JOINTS: usize = 256;

impl Renderer {
    /// Pipelines for `colour_format` at `samples` samples per pixel, with `frames_in_flight`
    /// sets of per-frame buffers; the cached layers as `options.layer_cache` says.
    pub fn new(
        device: &Arc<Device>,
        colour_format: vk::Format,
        samples: vk::SampleCountFlags,
        frames_in_flight: usize,
        options: &RenderOptions,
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
        let layer = LayerState::new(
            device,
            descriptor_pool,
            pipelines.layer_set_layout,
            options.layer_cache,
        );
        let layer = match layer {
            Ok(l) => l,
            Err(e) => {
                // SAFETY: created above, unused.
                unsafe { device.raw.destroy_descriptor_pool(descriptor_pool, None) };
                return Err(e);
            }
        };
        let mut renderer = Renderer {
            layer,
            frames: Vec::new(),
            paths: PathBuffer::new(device)?,
            meshes: Vec::new(),
            cube: MeshId(0),
            materials: MaterialStore::default(),
            plain: MaterialId(0),
            descriptor_pool,
            pipelines,
            device: device.clone(),
            colour_format,
            samples,
        };
        renderer.plain = renderer.plain_material()?;
        renderer.cube = renderer.upload_mesh(&mesh::cube_mesh())?;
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

    /// Whether frames may start from a cached layer of the grid and paths (as
    /// [`RenderOptions::layer_cache`] said at creation until changed here); the pixels are the same either way (within rounding where a
    /// path crosses the character).
    pub fn set_layer_cache(&mut self, enabled: bool) {
        self.layer.set_enabled(enabled);
    }

    /// How frames have used the cached layer so far.
    pub fn layer_stats(&self) -> LayerStats {
        self.layer.stats
    }

    /// How many times trajectory points were uploaded (once per take generation).
    pub fn trajectory_uploads(&self) -> u64 {
        self.paths.uploads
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
        let targets = &targets.within(input.visible);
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
                    .mesh(*id)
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
        let points_version = self.paths.version;
        let points_raw = self.paths.points.raw;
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
                self.copy_layer_into(cmd, image, targets.area);
            }
        }
        self.record_pass(
            cmd, set, input, targets, &uniforms, layer, character, &ghosts,
        );
        Ok(())
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        let _ = self.device.wait_idle();
        // SAFETY: the device is idle; sets are freed with their pool.
        unsafe {
            self.device
                .raw
                .destroy_descriptor_pool(self.descriptor_pool, None);
            self.device.raw.destroy_sampler(self.layer.sampler, None);
            self.materials.destroy(&self.device);
        };
        // Buffers, meshes and pipelines drop after this, each holding the device.
    }
}
