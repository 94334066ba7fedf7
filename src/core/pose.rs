//! Posing a rig from effector targets: root motion, two-bone IK for hands and feet, head look-at,
//! then world and skinning matrices, all into a caller-owned [`Pose`] (no allocation per frame).
//! The function the editor, renderer and exporters call. Must not touch: files, clocks, GPU types.

use glam::{Affine3A, Mat4, Quat, Vec3};

use super::effector::Effector;
use super::ik::{PoseState, TwoBoneIk};
use super::rig::{Rig, LIMBS};
use super::skeleton::Trs;
use super::take::{EffectorTargets, Take, TakeCursor};

/// How targets are applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseOptions {
    /// Hands take the target rotation (relative to their rest orientation: identity = rest).
    pub hand_rotation: bool,
    /// Feet take the target rotation (same convention).
    pub foot_rotation: bool,
    pub two_bone: TwoBoneIk,
}

impl Default for PoseOptions {
    fn default() -> Self {
        PoseOptions {
            hand_rotation: true,
            foot_rotation: true,
            two_bone: TwoBoneIk::default(),
        }
    }
}

/// A solved pose. Allocate once per rig with [`Pose::new`]; [`solve_pose`] overwrites it.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    /// Parent from joint, per joint.
    pub locals: Vec<Trs>,
    /// World (scene) from joint, per joint.
    pub world_from_joint: Vec<Affine3A>,
    /// Skinning matrices, per skin slot: world from mesh (bind) space.
    pub world_from_mesh: Vec<Mat4>,
    /// Scene from the skeleton's model space (the root motion).
    pub world_from_model: Affine3A,
    /// Per effector (by [`Effector::index`]): the target was met. An effector without a target is
    /// held at rest and counts as reached.
    pub reached: [bool; 6],
    /// Where each effector is in this pose (scene space): the target when one was given, else its
    /// rest place carried along by the root motion.
    pub effectors: [(Vec3, Quat); 6],
}

impl Pose {
    pub fn new(rig: &Rig) -> Pose {
        let n = rig.skeleton().len();
        Pose {
            locals: rig.skeleton().rest_locals(),
            world_from_joint: rig.rest_world().to_vec(),
            world_from_mesh: vec![Mat4::IDENTITY; rig.skeleton().skin_joints().len()],
            world_from_model: Affine3A::IDENTITY,
            reached: [true; 6],
            effectors: *rig.rest_targets(),
        }
        .sized(n)
    }

    fn sized(mut self, n: usize) -> Pose {
        self.locals.resize(n, Trs::IDENTITY);
        self.world_from_joint.resize(n, Affine3A::IDENTITY);
        self
    }

    /// World position of a joint.
    pub fn joint_position(&self, j: usize) -> Vec3 {
        self.world_from_joint
            .get(j)
            .map_or(Vec3::ZERO, |w| Vec3::from(w.translation))
    }
}

/// Solves the pose for `targets` (indexed by [`Effector::index`]; `None` holds an effector at rest).
/// Order: root motion, then the four limbs, then the head; finally world and skinning matrices.
pub fn solve_pose(rig: &Rig, targets: &EffectorTargets, options: &PoseOptions, pose: &mut Pose) {
    let skeleton = rig.skeleton();
    if pose.locals.len() != skeleton.len()
        || pose.world_from_mesh.len() != skeleton.skin_joints().len()
    {
        *pose = Pose::new(rig);
    }
    for (local, joint) in pose.locals.iter_mut().zip(skeleton.joints()) {
        *local = joint.rest;
    }
    pose.reached = [true; 6];
    let root_target =
        targets[Effector::Root.index()].filter(|(p, q)| p.is_finite() && q.is_finite());
    pose.world_from_model = match root_target {
        Some((p, q)) => rig.root_motion().world_from_model(p, q),
        None => Affine3A::IDENTITY,
    };
    if targets[Effector::Root.index()].is_some() && root_target.is_none() {
        pose.reached[Effector::Root.index()] = false;
    }
    let mut state = PoseState {
        skeleton,
        world_from_model: pose.world_from_model,
        locals: &mut pose.locals,
        world_from_joint: &mut pose.world_from_joint,
    };
    state.update_all();
    for e in LIMBS {
        let (Some((target, rotation)), Some(chain)) = (targets[e.index()], rig.limb(e)) else {
            continue;
        };
        let use_rotation = match e {
            Effector::LeftHand | Effector::RightHand => options.hand_rotation,
            _ => options.foot_rotation,
        };
        let goal = use_rotation.then(|| rotation * rig.rest_end_rotation(e));
        let report = options.two_bone.solve(&mut state, chain, target, goal);
        pose.reached[e.index()] = report.reached;
    }
    if let Some((target, _)) = targets[Effector::Head.index()] {
        let report = rig.look_at().solve(&mut state, target);
        pose.reached[Effector::Head.index()] = report.reached;
    }
    state.update_all();
    skeleton.skinning(&pose.world_from_joint, &mut pose.world_from_mesh);
    let rest = rig.rest_targets();
    let m = pose.world_from_model;
    let (_, m_rot, _) = m.to_scale_rotation_translation();
    for e in Effector::ALL {
        pose.effectors[e.index()] = match targets[e.index()] {
            Some(t) if t.0.is_finite() && t.1.is_finite() => t,
            _ => (
                m.transform_point3(rest[e.index()].0),
                m_rot * rest[e.index()].1,
            ),
        };
    }
}

/// Evaluates every track of `take` at time `t` (seconds) and solves the pose.
pub fn pose_take(rig: &Rig, take: &Take, t: f64, options: &PoseOptions, pose: &mut Pose) {
    let targets = take.sample(t);
    solve_pose(rig, &targets, options, pose);
}

/// Same as [`pose_take`], amortised O(1) per track for forward playback.
pub fn pose_take_cursor(
    rig: &Rig,
    take: &Take,
    cursor: &mut TakeCursor,
    t: f64,
    options: &PoseOptions,
    pose: &mut Pose,
) {
    let targets = cursor.sample(take, t);
    solve_pose(rig, &targets, options, pose);
}
