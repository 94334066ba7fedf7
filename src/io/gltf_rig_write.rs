//! The glTF rig writer shared by every file this project writes with a character in it (the
//! built-in rig, take exports): the skeleton as nodes, its skin with the inverse bind matrices,
//! and one mesh per skinned mesh with its material. Owns the glTF layout of a rig only; must not
//! touch files, animations or the GPU.

use std::collections::BTreeMap;

use glam::{Mat4, Vec3};
use gltf_json as json;
use json::validation::{Checked, USize64};

use super::gltf_bin::{f32_bytes, Bin};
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
/// skin 0 named `name`, and each of `meshes` as a mesh with one triangle primitive, a node
/// skinned by skin 0 and a material. `root` must hold no nodes, skins, meshes or materials yet.
/// Returns the scene's root nodes (the root joints, then the mesh nodes).
pub(crate) fn write_rig(
    root: &mut json::Root,
    bin: &mut Bin,
    name: &str,
    skeleton: &Skeleton,
    meshes: &[SkinnedMesh],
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

    for mesh in meshes {
        let primitive = write_primitive(root, bin, mesh);
        let mut material = json::Material {
            name: Some(mesh.name.clone()),
            ..Default::default()
        };
        material.pbr_metallic_roughness.base_color_factor =
            json::material::PbrBaseColorFactor(mesh.base_colour.unwrap_or(DEFAULT_BASE_COLOUR));
        material.pbr_metallic_roughness.metallic_factor = json::material::StrengthFactor(0.0);
        root.materials.push(material);
        let primitive = json::mesh::Primitive {
            material: Some(json::Index::new(root.materials.len() as u32 - 1)),
            ..primitive
        };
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

/// The vertex attributes and indices of `mesh` as a triangle primitive (no material yet).
/// Indices are 16-bit when every vertex index fits below the restart value.
fn write_primitive(
    root: &mut json::Root,
    bin: &mut Bin,
    mesh: &SkinnedMesh,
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
