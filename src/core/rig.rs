//! A rig: a validated skeleton, its humanoid map, skinned meshes and their appearance
//! (materials), and the IK set-up derived once
//! from the rest pose (limb chains with hinge axes and poles, head look-at frame, root, rest
//! effector targets). Built once; posing it cannot fail. Must not touch: files, glTF, GPU types.

use glam::{Affine3A, Quat, Vec3};

use super::effector::Effector;
use super::humanoid::{Axis, Bone, HumanoidMap, MapError};
use super::ik::{any_perpendicular, LookAt, LookAtLimits, RootMotion, TwoBoneChain};
use super::material::{Appearance, AppearanceError};
use super::skeleton::{rotation_of, MeshError, Skeleton, SkinnedMesh};

/// Angle (radians) under which the head counts as aimed at its target.
pub const LOOK_TOLERANCE: f32 = 1e-3;

/// Why a skeleton and meshes do not make a rig.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RigError {
    #[error(transparent)]
    Map(#[from] MapError),
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error(transparent)]
    Appearance(#[from] AppearanceError),
    #[error("standing the rig up: {0}")]
    Turn(#[from] super::skeleton::SkeletonError),
}

/// The four limbs, in effector order.
pub const LIMBS: [Effector; 4] = [
    Effector::LeftHand,
    Effector::RightHand,
    Effector::LeftFoot,
    Effector::RightFoot,
];

/// The humanoid bones (upper, lower, end) of a limb effector.
pub fn limb_bones(e: Effector) -> Option<[Bone; 3]> {
    Some(match e {
        Effector::LeftHand => [Bone::LeftUpperArm, Bone::LeftLowerArm, Bone::LeftHand],
        Effector::RightHand => [Bone::RightUpperArm, Bone::RightLowerArm, Bone::RightHand],
        Effector::LeftFoot => [Bone::LeftUpperLeg, Bone::LeftLowerLeg, Bone::LeftFoot],
        Effector::RightFoot => [Bone::RightUpperLeg, Bone::RightLowerLeg, Bone::RightFoot],
        Effector::Head | Effector::Root => return None,
    })
}

/// A character ready to be posed.
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    pub name: String,
    skeleton: Skeleton,
    map: HumanoidMap,
    meshes: Vec<SkinnedMesh>,
    /// Materials, textures and per-mesh surface attributes (empty: base colours only).
    appearance: Appearance,
    rest_world: Vec<Affine3A>,
    limbs: [TwoBoneChain; 4],
    /// World rotation of each limb's end joint at rest (effector rotation identity = this).
    rest_end_rotation: [Quat; 4],
    look: LookAt,
    root: RootMotion,
    forward: Vec3,
    rest_targets: [(Vec3, Quat); 6],
    height: f32,
    /// The turn applied to the skeleton to stand it along +Y (identity for a +Y-up rest pose).
    upright: Quat,
}

impl Rig {
    /// Finds the humanoid map (with `overrides` winning) and derives the IK set-up. A rest pose
    /// that stands along another axis (a Z-up file without a correcting root node) is first
    /// turned to stand along +Y ([`Rig::upright`]).
    pub fn new(
        name: impl Into<String>,
        skeleton: Skeleton,
        meshes: Vec<SkinnedMesh>,
        overrides: &[(Bone, String)],
    ) -> Result<Rig, RigError> {
        let rest_world = skeleton.rest_world();
        let pos: Vec<Vec3> = rest_world
            .iter()
            .map(|w| Vec3::from(w.translation))
            .collect();
        let map = HumanoidMap::detect(&skeleton, &pos, overrides)?;
        if map.up() == Axis::PosY {
            return Rig::with_map(name, skeleton, map, meshes);
        }
        let upright = map.up().rotation_to_y();
        let mut rig = Rig::with_map(name, skeleton.turned(upright)?, map.upright(), meshes)?;
        rig.upright = upright;
        Ok(rig)
    }

    /// Uses a map that is already checked.
    pub fn with_map(
        name: impl Into<String>,
        skeleton: Skeleton,
        map: HumanoidMap,
        mut meshes: Vec<SkinnedMesh>,
    ) -> Result<Rig, RigError> {
        map.validate_for(&skeleton)?;
        for m in &mut meshes {
            m.validate(skeleton.skin_joints().len())?;
        }
        let rest_world = skeleton.rest_world();
        let p = |j: usize| Vec3::from(rest_world[j].translation);
        let rot = |j: usize| rotation_of(&rest_world[j]);
        let parent_rot = |j: usize| skeleton.parent(j).map_or(Quat::IDENTITY, rot);
        let b = |bone: Bone| map.required(bone);

        let mut lateral = (p(b(Bone::LeftUpperArm)) - p(b(Bone::RightUpperArm)))
            + (p(b(Bone::LeftUpperLeg)) - p(b(Bone::RightUpperLeg)));
        lateral.y = 0.0;
        let forward = lateral.cross(Vec3::Y).try_normalize().unwrap_or(Vec3::Z);

        let mut limbs = [TwoBoneChain {
            root: 0,
            mid: 0,
            end: 0,
            mid_axis: Vec3::X,
            pole_in_parent: Vec3::Z,
        }; 4];
        let mut rest_end_rotation = [Quat::IDENTITY; 4];
        for (i, e) in LIMBS.into_iter().enumerate() {
            let Some([upper, lower, end]) = limb_bones(e) else {
                continue;
            };
            let (ri, mi, ei) = (b(upper), b(lower), b(end));
            let (a, m, c) = (p(ri), p(mi), p(ei));
            let (u, v) = (m - a, c - m);
            let is_arm = matches!(e, Effector::LeftHand | Effector::RightHand);
            // Elbows point back, knees forward, unless the rest pose bends the limb clearly otherwise.
            let default_pole = if is_arm { -forward } else { forward };
            let ac = (c - a).try_normalize().unwrap_or(Vec3::NEG_Y);
            let perp = u - u.dot(ac) * ac;
            let bent = perp.length() > 0.02 * u.length().max(1e-9);
            let rest_pole = perp.try_normalize().filter(|_| bent);
            let pole = match rest_pole {
                Some(rp)
                    if (is_arm && rp.dot(forward) < 0.5) || (!is_arm && rp.dot(forward) > -0.5) =>
                {
                    rp
                }
                _ => default_pole,
            };
            let axis = if bent {
                u.cross(v).try_normalize()
            } else {
                pole.cross(u).try_normalize()
            }
            .unwrap_or_else(|| any_perpendicular(u));
            limbs[i] = TwoBoneChain {
                root: ri,
                mid: mi,
                end: ei,
                mid_axis: rot(mi).inverse() * axis,
                pole_in_parent: parent_rot(ri).inverse() * pole,
            };
            rest_end_rotation[i] = rot(ei);
        }

        let head = b(Bone::Head);
        let look = LookAt {
            joint: head,
            forward_in_joint: rot(head).inverse() * forward,
            up_in_joint: rot(head).inverse() * Vec3::Y,
            limits: LookAtLimits::default(),
            tolerance: LOOK_TOLERANCE,
        };
        let hips = p(b(Bone::Hips));
        let ground = p(b(Bone::LeftFoot)).y.min(p(b(Bone::RightFoot)).y);
        // Height: from the lowest to the highest point of the skinned meshes at rest (joints
        // when there is no mesh).
        let mut skin = vec![glam::Mat4::IDENTITY; skeleton.skin_joints().len()];
        skeleton.skinning(&rest_world, &mut skin);
        let (mut lo, mut hi) = (f32::MAX, f32::MIN);
        for m in &meshes {
            for v in 0..m.positions.len() {
                let y = m.skin_position(v, &skin).y;
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
        if lo > hi {
            lo = ground;
            hi = pos_max_y(&rest_world);
        }
        let height = (hi - lo).max(p(head).y - ground).max(1e-3);
        let mut rest_targets = [(Vec3::ZERO, Quat::IDENTITY); 6];
        for (i, e) in LIMBS.into_iter().enumerate() {
            rest_targets[e.index()] = (p(limbs[i].end), Quat::IDENTITY);
        }
        rest_targets[Effector::Head.index()] =
            (p(head) + forward * (0.25 * height), Quat::IDENTITY);
        rest_targets[Effector::Root.index()] = (hips, Quat::IDENTITY);
        Ok(Rig {
            name: name.into(),
            skeleton,
            map,
            meshes,
            appearance: Appearance::default(),
            rest_world,
            limbs,
            rest_end_rotation,
            look,
            root: RootMotion {
                rest_position: hips,
            },
            forward,
            rest_targets,
            height,
            upright: Quat::IDENTITY,
        })
    }

    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    pub fn map(&self) -> &HumanoidMap {
        &self.map
    }

    pub fn meshes(&self) -> &[SkinnedMesh] {
        &self.meshes
    }

    /// How the meshes look: materials, textures, UVs and vertex colours.
    pub fn appearance(&self) -> &Appearance {
        &self.appearance
    }

    /// The rig with `appearance` (one surface per mesh, validated against the meshes).
    pub fn with_appearance(mut self, mut appearance: Appearance) -> Result<Rig, RigError> {
        let vertices: Vec<usize> = self.meshes.iter().map(|m| m.positions.len()).collect();
        appearance.validate(&vertices)?;
        self.appearance = appearance;
        Ok(self)
    }

    /// World transforms of the rest pose, per joint.
    pub fn rest_world(&self) -> &[Affine3A] {
        &self.rest_world
    }

    /// The limb chain of a hand or foot effector.
    pub fn limb(&self, e: Effector) -> Option<&TwoBoneChain> {
        LIMBS.iter().position(|&l| l == e).map(|i| &self.limbs[i])
    }

    /// World rotation of a limb's end joint at rest.
    pub fn rest_end_rotation(&self, e: Effector) -> Quat {
        LIMBS
            .iter()
            .position(|&l| l == e)
            .map_or(Quat::IDENTITY, |i| self.rest_end_rotation[i])
    }

    pub fn look_at(&self) -> &LookAt {
        &self.look
    }

    pub fn root_motion(&self) -> &RootMotion {
        &self.root
    }

    /// The direction the character faces at rest (horizontal unit vector; +Z for a glTF-facing rig).
    pub fn forward(&self) -> Vec3 {
        self.forward
    }

    /// The turn that stood the file's skeleton up along +Y: scene from file, about the origin
    /// (identity when the file's rest pose already stands along +Y).
    pub fn upright(&self) -> Quat {
        self.upright
    }

    /// Standing height at rest: mesh bounds, or joint bounds without a mesh (metres).
    pub fn height(&self) -> f32 {
        self.height
    }

    /// Where each effector is in the rest pose (scene space, rotation identity), indexed by
    /// [`Effector::index`]: hand / foot joints, a point ahead of the head, the hips.
    pub fn rest_targets(&self) -> &[(Vec3, Quat); 6] {
        &self.rest_targets
    }

    /// Total length of a limb chain at rest (upper + lower bone, metres).
    pub fn reach(&self, e: Effector) -> f32 {
        self.limb(e).map_or(0.0, |c| {
            let p = |j: usize| Vec3::from(self.rest_world[j].translation);
            p(c.root).distance(p(c.mid)) + p(c.mid).distance(p(c.end))
        })
    }
}

fn pos_max_y(world: &[Affine3A]) -> f32 {
    world
        .iter()
        .map(|w| w.translation.y)
        .fold(f32::MIN, f32::max)
}
