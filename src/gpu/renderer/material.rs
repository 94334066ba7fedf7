//! Materials on the GPU: a rig's texture images uploaded once (sRGB, full mip chains), their
//! samplers, one descriptor set per material (its texture and sampler, set 1 of the mesh
//! pipelines) and the per-draw parameters (factor, alpha mode, UV transform, unlit) pushed
//! with each mesh. Meshes without a material use the built-in plain material (no texture,
//! double-sided), which draws exactly as before materials existed. Must not record draws.

use ash::vk;

use super::super::device::Device;
use super::super::error::{vk_err, GpuError, GpuResult};
use super::super::image::Image;
use super::super::texture;
use super::Renderer;
use crate::core::material::{AlphaMode, Appearance, Material, Sampler, UvTransform};

/// A material uploaded with [`Renderer::upload_appearance`] (or the plain one).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MaterialId(pub(super) usize);

/// Shader flags of `MeshPush::params.z` (`mesh.frag`).
pub(super) const FLAG_UNLIT: u32 = 1;
pub(super) const FLAG_MASK: u32 = 2;
/// Ghosts: the push colour alone, no texture or vertex colour.
pub(super) const FLAG_FLAT: u32 = 4;
/// Keep the computed alpha (blended surfaces); else the output is opaque.
pub(super) const FLAG_BLEND: u32 = 8;
pub(super) const FLAG_TEXTURED: u32 = 16;

/// How a material is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct GpuMaterial {
    pub(super) set: vk::DescriptorSet,
    pub(super) colour: [f32; 4],
    pub(super) flags: u32,
    pub(super) cutoff: f32,
    /// Rows of the UV transform (`uv' = M · (u, v, 1)`).
    pub(super) uv_rows: [[f32; 4]; 2],
    pub(super) double_sided: bool,
    pub(super) blend: bool,
}

/// Textures, samplers and descriptor pools of every uploaded appearance (and the plain
/// material's white texel). Destroyed by the renderer after the device is idle.
#[derive(Default)]
pub(super) struct MaterialStore {
    pub(super) materials: Vec<GpuMaterial>,
    pub(super) textures: Vec<Image>,
    pub(super) samplers: Vec<vk::Sampler>,
    pub(super) pools: Vec<vk::DescriptorPool>,
}

impl MaterialStore {
    /// Destroys the samplers and pools (their sets with them).
    ///
    /// # Safety
    /// The device is idle and nothing will use the materials again.
    pub(super) unsafe fn destroy(&mut self, device: &Device) {
        for s in self.samplers.drain(..) {
            device.raw.destroy_sampler(s, None);
        }
        for p in self.pools.drain(..) {
            device.raw.destroy_descriptor_pool(p, None);
        }
        self.materials.clear();
        self.textures.clear();
    }
}

fn uv_rows(t: &UvTransform) -> [[f32; 4]; 2] {
    let m = t.matrix();
    // Column-major: row r is (m.x_axis[r], m.y_axis[r], m.z_axis[r]).
    let row = |r: usize| [m.x_axis[r], m.y_axis[r], m.z_axis[r], 0.0];
    [row(0), row(1)]
}

impl Renderer {
    /// The plain material: white, no texture, double-sided (the first material made).
    pub(super) fn plain_material(&mut self) -> GpuResult<MaterialId> {
        let plain = Material {
            double_sided: true,
            ..Material::default()
        };
        let white = texture::upload(&self.device, 1, 1, &[255; 4], "white texel")?;
        self.materials.textures.push(white);
        let view = self.materials.textures[self.materials.textures.len() - 1].view;
        let ids = self.make_materials(&[(&plain, view, Sampler::DEFAULT, 1)])?;
        ids.into_iter()
            .next()
            .ok_or_else(|| GpuError::Invalid("no plain material".into()))
    }

    /// Uploads an appearance's images once (sRGB, full mip chains) and makes one descriptor
    /// set per material; returns the materials' ids in order (index `i` is material `i`).
    pub fn upload_appearance(&mut self, appearance: &Appearance) -> GpuResult<Vec<MaterialId>> {
        let first = self.materials.textures.len();
        let mut levels = Vec::with_capacity(appearance.images.len());
        for (i, im) in appearance.images.iter().enumerate() {
            let name = format!("texture {i} ({})", im.name);
            let t = texture::upload(&self.device, im.width, im.height, &im.rgba, &name)?;
            levels.push(32 - im.width.max(im.height).leading_zeros());
            self.materials.textures.push(t);
        }
        let white = self
            .materials
            .textures
            .first()
            .map(|t| t.view)
            .ok_or_else(|| GpuError::Invalid("no white texel".into()))?;
        let sources: Vec<(&Material, vk::ImageView, Sampler, u32)> = appearance
            .materials
            .iter()
            .map(|m| match m.base_texture {
                Some(t) if t.image < levels.len() => (
                    m,
                    self.materials.textures[first + t.image].view,
                    t.sampler,
                    levels[t.image],
                ),
                _ => (m, white, Sampler::DEFAULT, 1),
            })
            .collect();
        self.make_materials(&sources)
    }

    /// One descriptor set (from a new pool) and sampler per material.
    fn make_materials(
        &mut self,
        sources: &[(&Material, vk::ImageView, Sampler, u32)],
    ) -> GpuResult<Vec<MaterialId>> {
        if sources.is_empty() {
            return Ok(Vec::new());
        }
        let d = &self.device.raw;
        let n = sources.len() as u32;
        let sizes = [
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::SAMPLED_IMAGE,
                descriptor_count: n,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::SAMPLER,
                descriptor_count: n,
            },
        ];
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(n)
            .pool_sizes(&sizes);
        // SAFETY: valid device; destroyed with the store.
        let pool = unsafe { d.create_descriptor_pool(&info, None) }
            .map_err(vk_err("vkCreateDescriptorPool (materials)"))?;
        self.materials.pools.push(pool);
        let layouts = vec![self.pipelines.layer_set_layout; sources.len()];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        // SAFETY: the pool has room for these sets.
        let sets = unsafe { d.allocate_descriptor_sets(&alloc) }
            .map_err(vk_err("vkAllocateDescriptorSets (materials)"))?;
        let mut ids = Vec::with_capacity(sources.len());
        for (&(m, view, sampler, levels), set) in sources.iter().zip(sets) {
            let sampler = texture::sampler(&self.device, &sampler, levels)?;
            self.materials.samplers.push(sampler);
            let image_info = [vk::DescriptorImageInfo {
                sampler: vk::Sampler::null(),
                image_view: view,
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            }];
            let sampler_info = [vk::DescriptorImageInfo {
                sampler,
                image_view: vk::ImageView::null(),
                image_layout: vk::ImageLayout::UNDEFINED,
            }];
            let writes = [
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(0)
                    .descriptor_type(vk::DescriptorType::SAMPLED_IMAGE)
                    .image_info(&image_info),
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(1)
                    .descriptor_type(vk::DescriptorType::SAMPLER)
                    .image_info(&sampler_info),
            ];
            // SAFETY: a fresh set, not in use.
            unsafe { d.update_descriptor_sets(&writes, &[]) };
            let textured = m.base_texture.is_some() && levels > 0 && view != self.white_view();
            let (mut flags, cutoff, blend) = match m.alpha {
                AlphaMode::Opaque => (0, 0.0, false),
                AlphaMode::Mask { cutoff } => (FLAG_MASK, cutoff, false),
                AlphaMode::Blend => (FLAG_BLEND, 0.0, true),
            };
            if m.unlit {
                flags |= FLAG_UNLIT;
            }
            if textured {
                flags |= FLAG_TEXTURED;
            }
            let transform = m
                .base_texture
                .map_or(UvTransform::IDENTITY, |t| t.transform);
            self.materials.materials.push(GpuMaterial {
                set,
                colour: m.base_colour,
                flags,
                cutoff,
                uv_rows: uv_rows(&transform),
                double_sided: m.double_sided,
                blend,
            });
            ids.push(MaterialId(self.materials.materials.len() - 1));
        }
        Ok(ids)
    }

    /// The white texel's view (the first texture).
    fn white_view(&self) -> vk::ImageView {
        self.materials
            .textures
            .first()
            .map_or(vk::ImageView::null(), |t| t.view)
    }

    pub(super) fn material(&self, id: Option<MaterialId>) -> Option<&GpuMaterial> {
        self.materials
            .materials
            .get(id.map_or(self.plain.0, |m| m.0))
    }
}
