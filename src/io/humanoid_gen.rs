//! Generates the built-in rig `assets/humanoid.glb` with gltf-json: a 1.72 m low-poly skinned
//! humanoid facing +Z (left = +X), standard bone set, box limbs with flat normals, four materials.
//! Output is byte-for-byte deterministic (no transcendental maths, ordered maps).
//! Must not touch: the file system (callers write the bytes), GPU types.

use std::collections::BTreeMap;

use glam::{Mat4, Vec3};
use gltf_json as json;

use super::gltf_bin::{f32_bytes, glb, Bin};
use json::validation::{Checked, USize64};

/// The file the command writes and the binary embeds.
pub const BUILTIN_RIG_PATH: &str = "assets/humanoid.glb";

/// Joint names, parents and world rest positions (metres). Rotations are identity at rest.
const JOINTS: &[(&str, Option<&str>, [f32; 3])] = &[
    ("hips", None, [0.0, 0.95, 0.0]),
    ("spine", Some("hips"), [0.0, 1.06, 0.0]),
    ("chest", Some("spine"), [0.0, 1.25, 0.0]),
    ("neck", Some("chest"), [0.0, 1.45, 0.0]),
    ("head", Some("neck"), [0.0, 1.53, 0.0]),
    ("shoulder.L", Some("chest"), [0.04, 1.41, 0.0]),
    ("upper_arm.L", Some("shoulder.L"), [0.18, 1.41, 0.0]),
    // A-pose, 40° below horizontal; the elbow sits slightly back (the pole for the arm).
    ("lower_arm.L", Some("upper_arm.L"), [0.3945, 1.2300, -0.03]),
    ("hand.L", Some("lower_arm.L"), [0.5860, 1.0693, 0.0]),
    ("upper_leg.L", Some("hips"), [0.10, 0.92, 0.0]),
    // The knee sits slightly forward (the pole for the leg).
    ("lower_leg.L", Some("upper_leg.L"), [0.10, 0.50, 0.03]),
    ("foot.L", Some("lower_leg.L"), [0.10, 0.08, 0.0]),
    ("toes.L", Some("foot.L"), [0.10, 0.02, 0.12]),
    ("shoulder.R", Some("chest"), [-0.04, 1.41, 0.0]),
    ("upper_arm.R", Some("shoulder.R"), [-0.18, 1.41, 0.0]),
    ("lower_arm.R", Some("upper_arm.R"), [-0.3945, 1.2300, -0.03]),
    ("hand.R", Some("lower_arm.R"), [-0.5860, 1.0693, 0.0]),
    ("upper_leg.R", Some("hips"), [-0.10, 0.92, 0.0]),
    ("lower_leg.R", Some("upper_leg.R"), [-0.10, 0.50, 0.03]),
    ("foot.R", Some("lower_leg.R"), [-0.10, 0.08, 0.0]),
    ("toes.R", Some("foot.R"), [-0.10, 0.02, 0.12]),
];

/// Materials: name and linear RGBA base colour.
const MATERIALS: [(&str, [f32; 4]); 4] = [
    ("skin", [0.80, 0.55, 0.42, 1.0]),
    ("shirt", [0.16, 0.33, 0.62, 1.0]),
    ("trousers", [0.16, 0.16, 0.20, 1.0]),
    ("shoes", [0.07, 0.06, 0.05, 1.0]),
];

fn joint_index(name: &str) -> usize {
    JOINTS.iter().position(|j| j.0 == name).unwrap_or(0)
}

fn pos(name: &str) -> Vec3 {
    Vec3::from(JOINTS[joint_index(name)].2)
}

#[derive(Default)]
struct Part {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    joints: Vec<[u8; 4]>,
    indices: Vec<u16>,
}

impl Part {
    /// A closed box with eight corners (bottom four then top four, counter-clockwise seen from
    /// above the top), flat normals, bound rigidly to `joint`.
    fn hexahedron(&mut self, c: [Vec3; 8], joint: &str) {
        let centre = c.iter().fold(Vec3::ZERO, |a, &b| a + b) / 8.0;
        let faces = [
            [0, 3, 2, 1],
            [4, 5, 6, 7],
            [0, 1, 5, 4],
            [1, 2, 6, 5],
            [2, 3, 7, 6],
            [3, 0, 4, 7],
        ];
        let j = joint_index(joint) as u8;
        for f in faces {
            let q = [c[f[0]], c[f[1]], c[f[2]], c[f[3]]];
            let mut n = (q[1] - q[0]).cross(q[2] - q[0]) + (q[2] - q[0]).cross(q[3] - q[0]);
            let face_centre = (q[0] + q[1] + q[2] + q[3]) / 4.0;
            let order = if n.dot(face_centre - centre) < 0.0 {
                n = -n;
                [0, 3, 2, 1]
            } else {
                [0, 1, 2, 3]
            };
            let n = n.try_normalize().unwrap_or(Vec3::Y);
            let base = self.positions.len() as u16;
            for k in order {
                self.positions.push(q[k].to_array());
                self.normals.push(n.to_array());
                self.joints.push([j, 0, 0, 0]);
            }
            self.indices
                .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }

    /// A tapered box from `a` to `b`: half width / depth `(w0, d0)` at `a`, `(w1, d1)` at `b`.
    fn limb(&mut self, a: Vec3, b: Vec3, (w0, d0): (f32, f32), (w1, d1): (f32, f32), joint: &str) {
        let axis = (b - a).try_normalize().unwrap_or(Vec3::Y);
        let reference = if axis.z.abs() > 0.9 { Vec3::Y } else { Vec3::Z };
        let ew = reference.cross(axis).try_normalize().unwrap_or(Vec3::X);
        let ed = axis.cross(ew);
        let ring = |p: Vec3, w: f32, d: f32| {
            [
                p - ew * w - ed * d,
                p + ew * w - ed * d,
                p + ew * w + ed * d,
                p - ew * w + ed * d,
            ]
        };
        let r0 = ring(a, w0, d0);
        let r1 = ring(b, w1, d1);
        self.hexahedron(
            [r0[0], r0[1], r0[2], r0[3], r1[0], r1[1], r1[2], r1[3]],
            joint,
        );
    }

    /// An axis-aligned box.
    fn block(&mut self, min: Vec3, max: Vec3, joint: &str) {
        let c = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
        self.hexahedron(
            [
                c(min.x, min.y, min.z),
                c(max.x, min.y, min.z),
                c(max.x, min.y, max.z),
                c(min.x, min.y, max.z),
                c(min.x, max.y, min.z),
                c(max.x, max.y, min.z),
                c(max.x, max.y, max.z),
                c(min.x, max.y, max.z),
            ],
            joint,
        );
    }
}

/// The four parts, in [`MATERIALS`] order.
fn build_parts() -> [Part; 4] {
    let mut skin = Part::default();
    let mut shirt = Part::default();
    let mut trousers = Part::default();
    let mut shoes = Part::default();
    let v = Vec3::new;
    // Torso.
    trousers.block(v(-0.16, 0.86, -0.10), v(0.16, 1.06, 0.10), "hips");
    shirt.block(v(-0.15, 1.04, -0.09), v(0.15, 1.26, 0.09), "spine");
    shirt.limb(
        v(0.0, 1.24, 0.0),
        v(0.0, 1.45, 0.0),
        (0.16, 0.10),
        (0.20, 0.11),
        "chest",
    );
    skin.limb(
        v(0.0, 1.43, 0.0),
        v(0.0, 1.55, 0.0),
        (0.045, 0.045),
        (0.045, 0.045),
        "neck",
    );
    // Head with a nose, so the facing (+Z) reads at a glance.
    skin.limb(
        v(0.0, 1.53, 0.0),
        v(0.0, 1.72, 0.0),
        (0.085, 0.10),
        (0.095, 0.11),
        "head",
    );
    skin.block(v(-0.015, 1.59, 0.095), v(0.015, 1.63, 0.135), "head");
    for s in ["L", "R"] {
        let j = |n: &str| format!("{n}.{s}");
        let sx = if s == "L" { 1.0 } else { -1.0 };
        shirt.limb(
            pos(&j("shoulder")) + v(0.0, -0.02, 0.0),
            pos(&j("upper_arm")),
            (0.05, 0.06),
            (0.06, 0.06),
            &j("shoulder"),
        );
        shirt.limb(
            pos(&j("upper_arm")),
            pos(&j("lower_arm")),
            (0.055, 0.055),
            (0.045, 0.045),
            &j("upper_arm"),
        );
        shirt.limb(
            pos(&j("lower_arm")),
            pos(&j("hand")),
            (0.045, 0.045),
            (0.035, 0.035),
            &j("lower_arm"),
        );
        // Hand: continues the forearm, flat.
        let wrist = pos(&j("hand"));
        let dir = (wrist - pos(&j("lower_arm")))
            .try_normalize()
            .unwrap_or(Vec3::NEG_Y);
        skin.limb(
            wrist,
            wrist + dir * 0.17,
            (0.045, 0.018),
            (0.04, 0.014),
            &j("hand"),
        );
        trousers.limb(
            pos(&j("upper_leg")),
            pos(&j("lower_leg")),
            (0.075, 0.075),
            (0.055, 0.055),
            &j("upper_leg"),
        );
        trousers.limb(
            pos(&j("lower_leg")),
            pos(&j("foot")),
            (0.055, 0.055),
            (0.04, 0.04),
            &j("lower_leg"),
        );
        shoes.block(
            v(0.10 * sx - 0.05, 0.0, -0.05),
            v(0.10 * sx + 0.05, 0.10, 0.10),
            &j("foot"),
        );
        shoes.block(
            v(0.10 * sx - 0.045, 0.0, 0.10),
            v(0.10 * sx + 0.045, 0.05, 0.18),
            &j("toes"),
        );
    }
    [skin, shirt, trousers, shoes]
}

fn accessor(
    view: json::Index<json::buffer::View>,
    count: usize,
    component: json::accessor::ComponentType,
    type_: json::accessor::Type,
    minmax: Option<([f32; 3], [f32; 3])>,
) -> json::Accessor {
    json::Accessor {
        buffer_view: Some(view),
        byte_offset: None,
        count: USize64(count as u64),
        component_type: Checked::Valid(json::accessor::GenericComponentType(component)),
        extensions: None,
        extras: Default::default(),
        type_: Checked::Valid(type_),
        min: minmax.map(|(lo, _)| json::Value::from(lo.to_vec())),
        max: minmax.map(|(_, hi)| json::Value::from(hi.to_vec())),
        name: None,
        normalized: false,
        sparse: None,
    }
}

/// The built-in rig as `.glb` bytes.
pub fn generate_humanoid_glb() -> Vec<u8> {
    use json::accessor::{ComponentType as C, Type as T};
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some("airpuppet rig generate".into()),
            version: "2.0".into(),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut bin = Bin::default();

    // Nodes: 0 = the character (scene root), 1 = the mesh, 2.. = joints in JOINTS order.
    let joint_node = |i: usize| json::Index::<json::Node>::new(2 + i as u32);
    let mut nodes = vec![
        json::Node {
            name: Some("humanoid".into()),
            children: Some(vec![joint_node(0), json::Index::new(1)]),
            ..Default::default()
        },
        json::Node {
            name: Some("body".into()),
            mesh: Some(json::Index::new(0)),
            skin: Some(json::Index::new(0)),
            ..Default::default()
        },
    ];
    for (name, parent, p) in JOINTS.iter() {
        let local = match parent {
            Some(pn) => Vec3::from(*p) - pos(pn),
            None => Vec3::from(*p),
        };
        let children: Vec<_> = JOINTS
            .iter()
            .enumerate()
            .filter(|(_, j)| j.1 == Some(*name))
            .map(|(k, _)| joint_node(k))
            .collect();
        nodes.push(json::Node {
            name: Some((*name).into()),
            translation: Some(local.to_array()),
            children: (!children.is_empty()).then_some(children),
            ..Default::default()
        });
    }
    root.nodes = nodes;

    let ibm: Vec<f32> = JOINTS
        .iter()
        .flat_map(|j| Mat4::from_translation(-Vec3::from(j.2)).to_cols_array())
        .collect();
    let ibm_view = bin.push(&f32_bytes(ibm), None);
    root.accessors
        .push(accessor(ibm_view, JOINTS.len(), C::F32, T::Mat4, None));
    root.skins.push(json::Skin {
        extensions: None,
        extras: Default::default(),
        inverse_bind_matrices: Some(json::Index::new(0)),
        joints: (0..JOINTS.len()).map(joint_node).collect(),
        name: Some("humanoid".into()),
        skeleton: Some(joint_node(0)),
    });

    let mut primitives = Vec::new();
    for (m, part) in build_parts().iter().enumerate() {
        let (name, colour) = MATERIALS[m];
        let mut material = json::Material {
            name: Some(name.into()),
            ..Default::default()
        };
        material.pbr_metallic_roughness.base_color_factor =
            json::material::PbrBaseColorFactor(colour);
        material.pbr_metallic_roughness.metallic_factor = json::material::StrengthFactor(0.0);
        material.pbr_metallic_roughness.roughness_factor = json::material::StrengthFactor(0.8);
        root.materials.push(material);

        let n = part.positions.len();
        let mut lo = [f32::MAX; 3];
        let mut hi = [f32::MIN; 3];
        for p in &part.positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let target = Some(json::buffer::Target::ArrayBuffer);
        let mut attributes = BTreeMap::new();
        let mut add = |semantic, bytes: Vec<u8>, c, t, mm, root: &mut json::Root, bin: &mut Bin| {
            let view = bin.push(&bytes, target);
            root.accessors.push(accessor(view, n, c, t, mm));
            attributes.insert(
                Checked::Valid(semantic),
                json::Index::new(root.accessors.len() as u32 - 1),
            );
        };
        use json::mesh::Semantic as S;
        add(
            S::Positions,
            f32_bytes(part.positions.iter().flatten().copied()),
            C::F32,
            T::Vec3,
            Some((lo, hi)),
            &mut root,
            &mut bin,
        );
        add(
            S::Normals,
            f32_bytes(part.normals.iter().flatten().copied()),
            C::F32,
            T::Vec3,
            None,
            &mut root,
            &mut bin,
        );
        add(
            S::Joints(0),
            part.joints.iter().flatten().copied().collect(),
            C::U8,
            T::Vec4,
            None,
            &mut root,
            &mut bin,
        );
        add(
            S::Weights(0),
            f32_bytes(part.joints.iter().flat_map(|_| [1.0, 0.0, 0.0, 0.0])),
            C::F32,
            T::Vec4,
            None,
            &mut root,
            &mut bin,
        );
        let idx: Vec<u8> = part.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = bin.push(&idx, Some(json::buffer::Target::ElementArrayBuffer));
        root.accessors
            .push(accessor(view, part.indices.len(), C::U16, T::Scalar, None));
        primitives.push(json::mesh::Primitive {
            attributes,
            extensions: None,
            extras: Default::default(),
            indices: Some(json::Index::new(root.accessors.len() as u32 - 1)),
            material: Some(json::Index::new(m as u32)),
            mode: Checked::Valid(json::mesh::Mode::Triangles),
            targets: None,
        });
    }
    root.meshes.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: Some("body".into()),
        primitives,
        weights: None,
    });
    let data = bin.into_root(&mut root);
    root.scenes.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some("humanoid".into()),
        nodes: vec![json::Index::new(0)],
    });
    root.scene = Some(json::Index::new(0));

    // serde_json of plain structs cannot fail; an empty document would only mean a bug here.
    let mut json_bytes = root.to_vec().unwrap_or_default();
    while json_bytes.len() % 4 != 0 {
        json_bytes.push(b' ');
    }
    // The built-in rig is a few kilobytes, far below GLB's 4 GiB limit.
    glb(&json_bytes, &data).unwrap_or_default()
}
