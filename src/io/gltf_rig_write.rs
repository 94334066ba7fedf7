//! The glTF rig writer shared by every file this project writes with a character in it (the
//! built-in rig, take exports): the skeleton as nodes, its skin with the inverse bind matrices,
//! one mesh per skinned mesh (UVs, vertex colours) and the materials with their textures,
//! samplers and images. Owns the glTF layout of a rig only; must not
//! touch files, animations or the GPU.

use std::collections::BTreeMap;

use glam::{Mat4, Vec3};
use gltf_json as json;
use json::validation::{Checked, USize64};

use super::gltf_bin::{f32_bytes, Bin};
use crate::core::material::{AlphaMode, Appearance, Filter, MeshSurface, UvTransform, Wrap};
use crate::core::skeleton::{Skeleton, SkinnedMesh};

/// Base colour of a mesh that names none (linear RGBA).
pub const DEFAULT_BASE_COLOUR: [f32; 4] = [0.8, 0.8, 0.8, 1.0];

/// Adds an accessor over fresh bytes and returns its index.
#[allow(clippy::too_many_arguments)]
pub(crate) fn add_accessor(
    root: &mut json::Root,
    bin: &mut Bin,
    bytes: &[u8],
    target: Option<json::buffer::Target>,
    count: usize,
    component: json::accessor::ComponentType,
    type_: json::accessor::Type,
    minmax: Option<(Vec<f32>, Vec<f32>)>,
) -> json::Index<json::Accessor> {
    let view = bin.push(bytes, target);
    root.accessors.push(json::Accessor {
        buffer_view: Some(view),
        byte_offset: None,
        count: USize64(count as u64),
        component_type: Checked::Valid(json::accessor::GenericComponentType(component)),
        extensions: None,
        extras: Default::default(),
        type_: Checked::Valid(type_),
        min: minmax.as_ref().map(|(lo, _)| json::Value::from(lo.clone())),
        max: minmax.map(|(_, hi)| json::Value::from(hi)),
        name: None,
        normalized: false,
        sparse: None,
    });
    json::Index::new(root.accessors.len() as u32 - 1)
}

/// Component-wise minimum and maximum of `points` (POSITION accessors must carry them).
fn bounds(points: &[Vec3]) -> (Vec<f32>, Vec<f32>) {
    let mut lo = Vec3::splat(f32::MAX);
    let mut hi = Vec3::splat(f32::MIN);
    for p in points {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (lo.to_array().to_vec(), hi.to_array().to_vec())
}

/// Writes `skeleton` as nodes `0..n` in skeleton order (joint `j` is node `j`), its skin as
/// skin 0 named `name`, the appearance's materials with their textures and images (embedded or
/// as files, as `images.0` says; files are listed in `images.1`), and each of `meshes` as a
/// mesh with one triangle primitive (UVs and vertex colours from its surface), a node skinned
/// by skin 0 and its material (one made of its base colour when it has none). `root` must hold
/// no nodes, skins, meshes, materials or images yet.
/// Returns the scene's root nodes (the root joints, then the mesh nodes).
pub(crate) fn write_rig(
    root: &mut json::Root,
    bin: &mut Bin,
    name: &str,
    skeleton: &Skeleton,
    meshes: &[SkinnedMesh],
    appearance: &Appearance,
    images: &mut (Images<'_>, ImageFiles),
) -> Vec<json::Index<json::Node>> {
    use json::accessor::{ComponentType as C, Type as T};
    let s = skeleton;
    let n = s.len();
    for (i, joint) in s.joints().iter().enumerate() {
        let children: Vec<json::Index<json::Node>> = s
            .children(i)
            .iter()
            .map(|&c| json::Index::new(c as u32))
            .collect();
        let r = joint.rest;
        root.nodes.push(json::Node {
            name: Some(joint.name.clone()),
            translation: Some(r.translation.to_array()),
            rotation: Some(json::scene::UnitQuaternion(
                r.rotation.normalize().to_array(),
            )),
            scale: (r.scale != Vec3::ONE).then(|| r.scale.to_array()),
            children: (!children.is_empty()).then_some(children),
            ..Default::default()
        });
    }
    let mut scene_nodes: Vec<json::Index<json::Node>> = (0..n)
        .filter(|&i| s.parent(i).is_none())
        .map(|i| json::Index::new(i as u32))
        .collect();

    let slots = s.skin_joints().len();
    let ibm = f32_bytes(s.joint_from_mesh().iter().flat_map(Mat4::to_cols_array));
    let ibm_acc = add_accessor(root, bin, &ibm, None, slots, C::F32, T::Mat4, None);
    root.skins.push(json::Skin {
        extensions: None,
        extras: Default::default(),
        inverse_bind_matrices: Some(ibm_acc),
        joints: s
            .skin_joints()
            .iter()
            .map(|&j| json::Index::new(j as u32))
            .collect(),
        name: Some(name.to_string()),
        skeleton: None,
    });

    let materials = write_materials(root, bin, appearance, images);
    for (i, mesh) in meshes.iter().enumerate() {
        let surface = appearance.surface(i);
        let mut primitive = write_primitive(root, bin, mesh, surface);
        let material = match surface
            .and_then(|s| s.material)
            .and_then(|m| materials.get(m))
        {
            Some(&m) => m,
            None => {
                // A mesh without a material: its base colour alone.
                let mut material = json::Material {
                    name: Some(mesh.name.clone()),
                    ..Default::default()
                };
                material.pbr_metallic_roughness.base_color_factor =
                    json::material::PbrBaseColorFactor(
                        mesh.base_colour.unwrap_or(DEFAULT_BASE_COLOUR),
                    );
                material.pbr_metallic_roughness.metallic_factor =
                    json::material::StrengthFactor(0.0);
                root.materials.push(material);
                json::Index::new(root.materials.len() as u32 - 1)
            }
        };
        primitive.material = Some(material);
        root.meshes.push(json::Mesh {
            extensions: None,
            extras: Default::default(),
            name: Some(mesh.name.clone()),
            primitives: vec![primitive],
            weights: None,
        });
        scene_nodes.push(json::Index::new(root.nodes.len() as u32));
        root.nodes.push(json::Node {
            name: Some(mesh.name.clone()),
            mesh: Some(json::Index::new(root.meshes.len() as u32 - 1)),
            skin: Some(json::Index::new(0)),
            ..Default::default()
        });
    }
    scene_nodes
}

/// Where the images of a written rig go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Images<'a> {
    /// Into the binary buffer (GLB).
    Embedded,
    /// Into files beside the document, named `STEM_N.EXT` (`.gltf`): their names and bytes
    /// are returned by [`write_rig`]'s caller through [`ImageFiles`].
    Files { stem: &'a str },
}

/// The image files a `.gltf` document refers to: (file name, bytes).
pub(crate) type ImageFiles = Vec<(String, std::sync::Arc<Vec<u8>>)>;

fn filter_mag(f: Filter) -> json::texture::MagFilter {
    match f {
        Filter::Nearest => json::texture::MagFilter::Nearest,
        Filter::Linear => json::texture::MagFilter::Linear,
    }
}

fn filter_min(f: Filter, mipmap: Option<Filter>) -> json::texture::MinFilter {
    use json::texture::MinFilter as M;
    match (f, mipmap) {
        (Filter::Nearest, None) => M::Nearest,
        (Filter::Linear, None) => M::Linear,
        (Filter::Nearest, Some(Filter::Nearest)) => M::NearestMipmapNearest,
        (Filter::Linear, Some(Filter::Nearest)) => M::LinearMipmapNearest,
        (Filter::Nearest, Some(Filter::Linear)) => M::NearestMipmapLinear,
        (Filter::Linear, Some(Filter::Linear)) => M::LinearMipmapLinear,
    }
}

fn wrap(w: Wrap) -> json::texture::WrappingMode {
    match w {
        Wrap::Repeat => json::texture::WrappingMode::Repeat,
        Wrap::MirroredRepeat => json::texture::WrappingMode::MirroredRepeat,
        Wrap::ClampToEdge => json::texture::WrappingMode::ClampToEdge,
    }
}

/// Writes the appearance's images (as `images` says), samplers, textures and materials;
/// returns the glTF material of each appearance material.
fn write_materials(
    root: &mut json::Root,
    bin: &mut Bin,
    appearance: &Appearance,
    images: &mut (Images<'_>, ImageFiles),
) -> Vec<json::Index<json::Material>> {
    let first_image = root.images.len();
    for (i, im) in appearance.images.iter().enumerate() {
        let (buffer_view, uri) = match images.0 {
            Images::Embedded => (Some(bin.push(&im.encoded, None)), None),
            Images::Files { stem } => {
                let file = format!("{stem}_{i}.{}", im.format.extension());
                images.1.push((file.clone(), im.encoded.clone()));
                (None, Some(file))
            }
        };
        root.images.push(json::Image {
            buffer_view,
            mime_type: buffer_view.map(|_| json::image::MimeType(im.format.mime().into())),
            name: Some(im.name.clone()),
            uri,
            extensions: None,
            extras: Default::default(),
        });
    }
    let used = |root: &mut json::Root, ext: &str| {
        if !root.extensions_used.iter().any(|e| e == ext) {
            root.extensions_used.push(ext.to_string());
        }
    };
    let mut out = Vec::with_capacity(appearance.materials.len());
    for m in &appearance.materials {
        let mut material = json::Material {
            name: Some(m.name.clone()),
            double_sided: m.double_sided,
            ..Default::default()
        };
        let pbr = &mut material.pbr_metallic_roughness;
        pbr.base_color_factor = json::material::PbrBaseColorFactor(m.base_colour);
        pbr.metallic_factor = json::material::StrengthFactor(0.0);
        if let Some(t) = &m.base_texture {
            let sampler = &t.sampler;
            root.samplers.push(json::texture::Sampler {
                mag_filter: Some(Checked::Valid(filter_mag(sampler.mag))),
                min_filter: Some(Checked::Valid(filter_min(sampler.min, sampler.mipmap))),
                name: None,
                wrap_s: Checked::Valid(wrap(sampler.wrap_u)),
                wrap_t: Checked::Valid(wrap(sampler.wrap_v)),
                extensions: None,
                extras: Default::default(),
            });
            root.textures.push(json::Texture {
                name: None,
                sampler: Some(json::Index::new(root.samplers.len() as u32 - 1)),
                source: json::Index::new((first_image + t.image) as u32),
                extensions: None,
                extras: Default::default(),
            });
            let transform = (t.transform != UvTransform::IDENTITY).then(|| {
                json::extensions::texture::TextureTransform {
                    offset: json::extensions::texture::TextureTransformOffset(
                        t.transform.offset.to_array(),
                    ),
                    rotation: json::extensions::texture::TextureTransformRotation(
                        t.transform.rotation,
                    ),
                    scale: json::extensions::texture::TextureTransformScale(
                        t.transform.scale.to_array(),
                    ),
                    tex_coord: None,
                    extras: Default::default(),
                }
            });
            pbr.base_color_texture = Some(json::texture::Info {
                index: json::Index::new(root.textures.len() as u32 - 1),
                // The UV set the texture reads is written as TEXCOORD_0.
                tex_coord: 0,
                extensions: transform.map(|tt| json::extensions::texture::Info {
                    texture_transform: Some(tt),
                }),
                extras: Default::default(),
            });
            if pbr
                .base_color_texture
                .as_ref()
                .is_some_and(|i| i.extensions.is_some())
            {
                used(root, "KHR_texture_transform");
            }
        }
        match m.alpha {
            AlphaMode::Opaque => {}
            AlphaMode::Mask { cutoff } => {
                material.alpha_mode = Checked::Valid(json::material::AlphaMode::Mask);
                material.alpha_cutoff = Some(json::material::AlphaCutoff(cutoff));
            }
            AlphaMode::Blend => {
                material.alpha_mode = Checked::Valid(json::material::AlphaMode::Blend);
            }
        }
        if m.unlit {
            material.extensions = Some(json::extensions::material::Material {
                unlit: Some(json::extensions::material::Unlit {}),
            });
            used(root, "KHR_materials_unlit");
        }
        root.materials.push(material);
        out.push(json::Index::new(root.materials.len() as u32 - 1));
    }
    out
}

/// The vertex attributes and indices of `mesh` as a triangle primitive (no material yet).
/// Indices are 16-bit when every vertex index fits below the restart value.
fn write_primitive(
    root: &mut json::Root,
    bin: &mut Bin,
    mesh: &SkinnedMesh,
    surface: Option<&MeshSurface>,
) -> json::mesh::Primitive {
    use json::accessor::{ComponentType as C, Type as T};
    use json::mesh::Semantic as S;
    let count = mesh.positions.len();
    let target = Some(json::buffer::Target::ArrayBuffer);
    let mut attributes = BTreeMap::new();
    let mut attribute = |root: &mut json::Root, semantic, bytes: &[u8], c, t, minmax| {
        let acc = add_accessor(root, bin, bytes, target, count, c, t, minmax);
        attributes.insert(Checked::Valid(semantic), acc);
    };
    let pos = f32_bytes(mesh.positions.iter().flat_map(|p| p.to_array()));
    let minmax = Some(bounds(&mesh.positions));
    attribute(root, S::Positions, &pos, C::F32, T::Vec3, minmax);
    if mesh.normals.len() == count {
        let nb = f32_bytes(
            mesh.normals
                .iter()
                .flat_map(|v| v.try_normalize().unwrap_or(Vec3::Y).to_array()),
        );
        attribute(root, S::Normals, &nb, C::F32, T::Vec3, None);
    }
    let jb: Vec<u8> = mesh
        .joints
        .iter()
        .flatten()
        .flat_map(|j| j.to_le_bytes())
        .collect();
    attribute(root, S::Joints(0), &jb, C::U16, T::Vec4, None);
    let wb = f32_bytes(mesh.weights.iter().flatten().copied());
    attribute(root, S::Weights(0), &wb, C::F32, T::Vec4, None);
    if let Some(s) = surface {
        if s.uvs.len() == count {
            let ub = f32_bytes(s.uvs.iter().flatten().copied());
            attribute(root, S::TexCoords(0), &ub, C::F32, T::Vec2, None);
        }
        if s.colours.len() == count {
            let cb = f32_bytes(s.colours.iter().flatten().copied());
            attribute(root, S::Colors(0), &cb, C::F32, T::Vec4, None);
        }
    }
    let target = Some(json::buffer::Target::ElementArrayBuffer);
    let n = mesh.indices.len();
    // 65 535 is the primitive restart value, never an index.
    let indices = if count < u16::MAX as usize {
        let ib: Vec<u8> = mesh
            .indices
            .iter()
            .flat_map(|&i| (i as u16).to_le_bytes())
            .collect();
        add_accessor(root, bin, &ib, target, n, C::U16, T::Scalar, None)
    } else {
        let ib: Vec<u8> = mesh.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        add_accessor(root, bin, &ib, target, n, C::U32, T::Scalar, None)
    };
    json::mesh::Primitive {
        attributes,
        extensions: None,
        extras: Default::default(),
        indices: Some(indices),
        material: None,
        mode: Checked::Valid(json::mesh::Mode::Triangles),
        targets: None,
    }
}
