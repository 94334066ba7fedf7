//! Poses the loaded rig for the renderer: adapts `core::pose` (IK on the rig) to the renderer's
//! [`Posing`] trait, with the pose buffers owned here and reused every frame. Must not touch:
//! files, windows, Vulkan objects.

use glam::{Mat4, Quat, Vec3};

use crate::core::pose::{solve_pose, Pose, PoseOptions};
use crate::core::rig::Rig;
use crate::core::take::EffectorTargets;
use crate::gpu::renderer::MeshData;
use crate::gpu::take_scene::Posing;

/// A rig with its reusable pose.
pub struct RigPosing {
    pub rig: Rig,
    pose: Pose,
    options: PoseOptions,
}

impl RigPosing {
    pub fn new(rig: Rig) -> RigPosing {
        let pose = Pose::new(&rig);
        RigPosing {
            rig,
            pose,
            options: PoseOptions::default(),
        }
    }
}

impl Posing for RigPosing {
    fn meshes(&self) -> Vec<MeshData> {
        self.rig
            .meshes()
            .iter()
            .map(|m| MeshData {
                positions: m.positions.iter().map(|p| p.to_array()).collect(),
                normals: m.normals.iter().map(|n| n.to_array()).collect(),
                joints: m.joints.clone(),
                weights: m.weights.clone(),
                indices: m.indices.clone(),
                base_colour: m.base_colour.unwrap_or([0.72, 0.7, 0.66, 1.0]),
            })
            .collect()
    }

    fn pose(&mut self, targets: &EffectorTargets) -> (Vec<Mat4>, [(Vec3, Quat); 6]) {
        solve_pose(&self.rig, targets, &self.options, &mut self.pose);
        (self.pose.world_from_mesh.clone(), self.pose.effectors)
    }
}
