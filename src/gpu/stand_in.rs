//! A stand-in character of boxes (one rigid joint per box) posed straight from effector
//! targets, for rendering before a rigged glTF humanoid is loaded. Its own tiny two-bone
//! solver is only good for this figure; the product's IK lives in `core`. Must not touch Vulkan.

use glam::{Mat4, Quat, Vec3};

use super::renderer::MeshData;
use crate::core::take::EffectorTargets;
use crate::core::Effector;

/// Bones of the figure: (name, half thickness in metres).
const BONES: [(&str, f32); 11] = [
    ("pelvis", 0.09),
    ("torso", 0.11),
    ("head", 0.09),
    ("left_upper_arm", 0.04),
    ("left_forearm", 0.035),
    ("right_upper_arm", 0.04),
    ("right_forearm", 0.035),
    ("left_thigh", 0.055),
    ("left_shin", 0.045),
    ("right_thigh", 0.055),
    ("right_shin", 0.045),
];

const UPPER_ARM: f32 = 0.30;
const FOREARM: f32 = 0.28;
const THIGH: f32 = 0.44;
const SHIN: f32 = 0.44;

/// Number of joints (skinning matrices) of the figure.
pub const JOINT_COUNT: usize = BONES.len();

/// Where each effector is when its track is missing (standing at the origin, facing +Z).
pub fn rest_target(e: Effector) -> (Vec3, Quat) {
    let p = match e {
        Effector::LeftHand => Vec3::new(0.32, 0.85, 0.05),
        Effector::RightHand => Vec3::new(-0.32, 0.85, 0.05),
        Effector::LeftFoot => Vec3::new(0.11, 0.05, 0.0),
        Effector::RightFoot => Vec3::new(-0.11, 0.05, 0.0),
        Effector::Head => Vec3::new(0.0, 1.6, 1.0),
        Effector::Root => Vec3::new(0.0, 0.95, 0.0),
    };
    (p, Quat::IDENTITY)
}

/// Targets with the rest target filled in for every effector without a track.
pub fn complete(targets: &EffectorTargets) -> [(Vec3, Quat); 6] {
    Effector::ALL.map(|e| targets[e.index()].unwrap_or_else(|| rest_target(e)))
}

/// The figure's mesh: one box per bone, from y = 0 to y = 1 in bind space (skinning scales
/// it to the bone's length), skinned rigidly to its bone.
pub fn mesh() -> MeshData {
    let mut m = MeshData {
        base_colour: [0.78, 0.74, 0.68, 1.0],
        ..MeshData::default()
    };
    for (joint, &(_, half)) in BONES.iter().enumerate() {
        let lo = Vec3::new(-half, 0.0, -half);
        let hi = Vec3::new(half, 1.0, half);
        let faces: [(Vec3, [Vec3; 4]); 6] = [
            (
                Vec3::X,
                [
                    Vec3::new(hi.x, lo.y, lo.z),
                    Vec3::new(hi.x, hi.y, lo.z),
                    Vec3::new(hi.x, hi.y, hi.z),
                    Vec3::new(hi.x, lo.y, hi.z),
                ],
            ),
            (
                -Vec3::X,
                [
                    Vec3::new(lo.x, lo.y, hi.z),
                    Vec3::new(lo.x, hi.y, hi.z),
                    Vec3::new(lo.x, hi.y, lo.z),
                    Vec3::new(lo.x, lo.y, lo.z),
                ],
            ),
            (
                Vec3::Y,
                [
                    Vec3::new(lo.x, hi.y, lo.z),
                    Vec3::new(lo.x, hi.y, hi.z),
                    Vec3::new(hi.x, hi.y, hi.z),
                    Vec3::new(hi.x, hi.y, lo.z),
                ],
            ),
            (
                -Vec3::Y,
                [
                    Vec3::new(lo.x, lo.y, hi.z),
                    Vec3::new(lo.x, lo.y, lo.z),
                    Vec3::new(hi.x, lo.y, lo.z),
                    Vec3::new(hi.x, lo.y, hi.z),
                ],
            ),
            (
                Vec3::Z,
                [
                    Vec3::new(hi.x, lo.y, hi.z),
                    Vec3::new(hi.x, hi.y, hi.z),
                    Vec3::new(lo.x, hi.y, hi.z),
                    Vec3::new(lo.x, lo.y, hi.z),
                ],
            ),
            (
                -Vec3::Z,
                [
                    Vec3::new(lo.x, lo.y, lo.z),
                    Vec3::new(lo.x, hi.y, lo.z),
                    Vec3::new(hi.x, hi.y, lo.z),
                    Vec3::new(hi.x, lo.y, lo.z),
                ],
            ),
        ];
        for (n, quad) in faces {
            let base = m.positions.len() as u32;
            for p in quad {
                m.positions.push(p.to_array());
                m.normals.push(n.to_array());
                m.joints.push([joint as u16, 0, 0, 0]);
                m.weights.push([1.0, 0.0, 0.0, 0.0]);
            }
            m.indices
                .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    m
}

/// `model_from_bind` of a box bone from `a` to `b` (its +Y runs along a -> b).
fn bone(a: Vec3, b: Vec3, facing: Quat) -> Mat4 {
    let d = b - a;
    let len = d.length();
    let rot = match d.try_normalize() {
        Some(dir) => Quat::from_rotation_arc(Vec3::Y, dir),
        None => facing,
    };
    Mat4::from_scale_rotation_translation(Vec3::new(1.0, len.max(1e-4), 1.0), rot, a)
}

/// The middle joint of a two-bone chain from `root` towards `target`, bending towards `pole`.
fn knee(root: Vec3, target: Vec3, l1: f32, l2: f32, pole: Vec3) -> Vec3 {
    let to = target - root;
    let dist = to.length().clamp(1e-4, (l1 + l2) * 0.9999);
    let Some(dir) = to.try_normalize() else {
        return root + pole * l1;
    };
    let along = (l1 * l1 - l2 * l2 + dist * dist) / (2.0 * dist);
    let up = (l1 * l1 - along * along).max(0.0).sqrt();
    let side = (pole - dir * pole.dot(dir))
        .try_normalize()
        .unwrap_or_else(|| dir.any_orthonormal_vector());
    root + dir * along + side * up
}

/// Skinning matrices (one per bone, [`JOINT_COUNT`]) for effector targets.
pub fn skinning(targets: &EffectorTargets) -> Vec<Mat4> {
    let t = complete(targets);
    let (hips, root_rot) = t[Effector::Root.index()];
    // Only the root's heading turns the figure.
    let fwd = (root_rot * Vec3::Z)
        .with_y(0.0)
        .try_normalize()
        .unwrap_or(Vec3::Z);
    let facing = Quat::from_rotation_arc(Vec3::Z, fwd);
    let off = |v: Vec3| hips + facing * v;
    let chest = off(Vec3::new(0.0, 0.45, 0.0));
    let neck = off(Vec3::new(0.0, 0.52, 0.0));
    let look = (t[Effector::Head.index()].0 - neck)
        .try_normalize()
        .unwrap_or(fwd);
    let head_up = (Vec3::Y + look * 0.25).try_normalize().unwrap_or(Vec3::Y);
    let back = facing * -Vec3::Z;
    let front = facing * Vec3::Z;
    let mut m = Vec::with_capacity(JOINT_COUNT);
    m.push(bone(
        off(Vec3::new(0.0, -0.08, 0.0)),
        off(Vec3::new(0.0, 0.06, 0.0)),
        facing,
    ));
    m.push(bone(off(Vec3::new(0.0, 0.06, 0.0)), chest, facing));
    m.push(bone(neck, neck + head_up * 0.24, facing));
    for (side, hand) in [(1.0f32, Effector::LeftHand), (-1.0, Effector::RightHand)] {
        let shoulder = off(Vec3::new(0.19 * side, 0.42, 0.0));
        let target = t[hand.index()].0;
        let elbow = knee(
            shoulder,
            target,
            UPPER_ARM,
            FOREARM,
            back + Vec3::NEG_Y * 0.3,
        );
        let reach = (target - elbow).try_normalize().unwrap_or(Vec3::NEG_Y);
        m.push(bone(shoulder, elbow, facing));
        m.push(bone(elbow, elbow + reach * FOREARM, facing));
    }
    for (side, foot) in [(1.0f32, Effector::LeftFoot), (-1.0, Effector::RightFoot)] {
        let hip = off(Vec3::new(0.1 * side, -0.06, 0.0));
        let target = t[foot.index()].0;
        let k = knee(hip, target, THIGH, SHIN, front);
        let reach = (target - k).try_normalize().unwrap_or(Vec3::NEG_Y);
        m.push(bone(hip, k, facing));
        m.push(bone(k, k + reach * SHIN, facing));
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_and_skinning_agree_and_hands_reach_targets() {
        let mesh = mesh();
        assert!(mesh.validate().is_ok());
        assert!(mesh.joints.iter().all(|j| (j[0] as usize) < JOINT_COUNT));
        let mut targets: EffectorTargets = [None; 6];
        targets[Effector::LeftHand.index()] = Some((Vec3::new(0.4, 1.2, 0.3), Quat::IDENTITY));
        let s = skinning(&targets);
        assert_eq!(s.len(), JOINT_COUNT);
        assert!(s.iter().all(|m| m.is_finite()));
        // The left forearm's far end (bind y = 1) lands on the reachable hand target.
        let tip = s[4].transform_point3(Vec3::Y);
        assert!(
            (tip - Vec3::new(0.4, 1.2, 0.3)).length() < 1e-3,
            "tip {tip}"
        );
        // Unreachable and degenerate targets stay finite.
        targets[Effector::RightHand.index()] = Some((Vec3::new(-5.0, 1.0, 0.0), Quat::IDENTITY));
        targets[Effector::Root.index()] =
            Some((Vec3::new(0.0, 0.95, 0.0), Quat::from_rotation_x(1.5707964)));
        assert!(skinning(&targets).iter().all(|m| m.is_finite()));
    }
}
