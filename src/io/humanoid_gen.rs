//! Generates the built-in rig `assets/humanoid.glb` with gltf-json: a 1.72 m low-poly skinned
//! humanoid facing +Z (left = +X), standard bone set, box limbs with flat normals, four materials,
//! written by the rig writer every export uses (`gltf_rig_write`).
//! Output is byte-for-byte deterministic (no transcendental maths, ordered maps).
//! Must not touch: the file system (callers write the bytes), GPU types.

use glam::{Mat4, Quat, Vec3};
use gltf_json as json;

use super::gltf_bin::{glb, Bin};
use super::gltf_rig_write::{write_rig, Images};
use crate::core::material::{Appearance, Material, MeshSurface};
use crate::core::skeleton::{Joint, Skeleton, SkinnedMesh, Trs};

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

/// The built-in rig's skeleton: [`JOINTS`] in order, every joint in the skin, rotations
/// identity at rest.
fn skeleton() -> Skeleton {
    let joints = JOINTS
        .iter()
        .map(|(name, parent, p)| {
            let local = match parent {
                Some(pn) => Vec3::from(*p) - pos(pn),
                None => Vec3::from(*p),
            };
            Joint {
                name: (*name).into(),
                parent: parent.map(joint_index),
                rest: Trs::new(local, Quat::IDENTITY, Vec3::ONE),
            }
        })
        .collect();
    let ibm = JOINTS
        .iter()
        .map(|j| Mat4::from_translation(-Vec3::from(j.2)))
        .collect();
    // The table lists parents before children, finite and unscaled: always a valid skeleton.
    Skeleton::new(joints, (0..JOINTS.len()).collect(), ibm).unwrap_or_else(|e| {
        unreachable!("the built-in joint table is invalid: {e}");
    })
}

/// The built-in rig as `.glb` bytes.
pub fn generate_humanoid_glb() -> Vec<u8> {
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some("airpuppet rig generate".into()),
            version: "2.0".into(),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut bin = Bin::default();
    // Double-sided, as the renderer drew every mesh before materials were read: the built-in
    // rig looks as it always did.
    let appearance = Appearance {
        materials: MATERIALS
            .iter()
            .map(|&(name, colour)| Material {
                name: name.into(),
                base_colour: colour,
                double_sided: true,
                ..Material::default()
            })
            .collect(),
        images: Vec::new(),
        meshes: (0..MATERIALS.len())
            .map(|m| MeshSurface {
                material: Some(m),
                ..MeshSurface::default()
            })
            .collect(),
    };
    let meshes: Vec<SkinnedMesh> = build_parts()
        .into_iter()
        .zip(MATERIALS)
        .map(|(part, (name, colour))| SkinnedMesh {
            name: name.into(),
            weights: vec![[1.0, 0.0, 0.0, 0.0]; part.positions.len()],
            positions: part.positions.iter().map(|&p| Vec3::from(p)).collect(),
            normals: part.normals.iter().map(|&n| Vec3::from(n)).collect(),
            joints: part.joints.iter().map(|j| j.map(u16::from)).collect(),
            indices: part.indices.iter().map(|&i| u32::from(i)).collect(),
            base_colour: Some(colour),
        })
        .collect();
    let mut images = (Images::Embedded, Vec::new());
    let skeleton = skeleton();
    let scene_nodes = write_rig(
        &mut root,
        &mut bin,
        "humanoid",
        &skeleton,
        &meshes,
        &appearance,
        &mut images,
    );
    let data = bin.into_root(&mut root);
    root.scenes.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some("humanoid".into()),
        nodes: scene_nodes,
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
