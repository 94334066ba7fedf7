//! Skeletons and skinned-mesh data: joints in parent-before-child order, rest local TRS,
//! inverse bind matrices, and world / skinning matrix computation into caller-owned buffers.
//! Must not touch: files, glTF types, GPU types, clocks (pure glam + std).

use glam::{Affine3A, Mat4, Quat, Vec3};

/// Largest number of joints a skeleton may have (skin joint indices are `u16`).
pub const MAX_JOINTS: usize = 4096;

/// A local transform: `parent_from_joint = T(translation) * R(rotation) * S(scale)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trs {
    /// Offset from the parent joint, in the parent's space (metres for a metre-scale rig).
    pub translation: Vec3,
    /// Unit quaternion, parent from joint.
    pub rotation: Quat,
    pub scale: Vec3,
}

impl Default for Trs {
    fn default() -> Self {
        Trs::IDENTITY
    }
}

impl Trs {
    pub const IDENTITY: Trs = Trs {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
    };

    pub fn new(translation: Vec3, rotation: Quat, scale: Vec3) -> Trs {
        Trs {
            translation,
            rotation,
            scale,
        }
    }

    /// `parent_from_joint` as an affine matrix.
    pub fn to_affine(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

/// One joint of a skeleton.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub name: String,
    /// Index of the parent joint; always smaller than this joint's own index. `None` for a root.
    pub parent: Option<usize>,
    /// Rest pose, parent from joint. For a root joint the parent is the scene (+Y up, metres):
    /// whatever transforms sat above the skeleton in its file are already folded in.
    pub rest: Trs,
}

/// Why joints do not form a valid skeleton.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SkeletonError {
    #[error("a skeleton needs at least one joint")]
    Empty,
    #[error("{count} joints is more than the limit of {MAX_JOINTS}")]
    TooManyJoints { count: usize },
    #[error("joint {index} ({name}): parent {parent} does not come before it")]
    BadParent {
        index: usize,
        name: String,
        parent: usize,
    },
    #[error("joint {index} ({name}): {field} is not finite")]
    NonFinite {
        index: usize,
        name: String,
        field: &'static str,
    },
    #[error("joint {index} ({name}): rotation is not a unit quaternion")]
    NotUnit { index: usize, name: String },
    #[error("joint {index} ({name}): scale has a zero component")]
    ZeroScale { index: usize, name: String },
    #[error("skin joint {slot} refers to joint {joint}, but there are only {count} joints")]
    BadSkinJoint {
        slot: usize,
        joint: usize,
        count: usize,
    },
    #[error("skin has {joints} joints but {matrices} inverse bind matrices")]
    BindCount { joints: usize, matrices: usize },
    #[error("inverse bind matrix {slot} is not finite")]
    BindNonFinite { slot: usize },
}

/// A validated skeleton. Joints are ordered so that every parent comes before its children,
/// which lets world transforms be computed in one forward pass.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    joints: Vec<Joint>,
    /// Skin slot -> joint index (JOINTS_0 values index this list).
    skin_joints: Vec<usize>,
    /// Per skin slot: `joint_from_mesh`, the inverse bind matrix (identity when the file has none).
    joint_from_mesh: Vec<Mat4>,
    children: Vec<Vec<usize>>,
}

impl Skeleton {
    /// Validates joints and the skin binding. Rotations within 1e-3 of unit length are renormalised.
    pub fn new(
        mut joints: Vec<Joint>,
        skin_joints: Vec<usize>,
        joint_from_mesh: Vec<Mat4>,
    ) -> Result<Skeleton, SkeletonError> {
        if joints.is_empty() {
            return Err(SkeletonError::Empty);
        }
        if joints.len() > MAX_JOINTS || skin_joints.len() > MAX_JOINTS {
            return Err(SkeletonError::TooManyJoints {
                count: joints.len().max(skin_joints.len()),
            });
        }
        for (index, j) in joints.iter_mut().enumerate() {
            let err_name = || j.name.clone();
            if let Some(parent) = j.parent {
                if parent >= index {
                    return Err(SkeletonError::BadParent {
                        index,
                        name: err_name(),
                        parent,
                    });
                }
            }
            if !j.rest.translation.is_finite() {
                return Err(SkeletonError::NonFinite {
                    index,
                    name: err_name(),
                    field: "translation",
                });
            }
            if !j.rest.rotation.is_finite() {
                return Err(SkeletonError::NonFinite {
                    index,
                    name: err_name(),
                    field: "rotation",
                });
            }
            if !j.rest.scale.is_finite() {
                return Err(SkeletonError::NonFinite {
                    index,
                    name: err_name(),
                    field: "scale",
                });
            }
            let len = j.rest.rotation.length();
            if (len - 1.0).abs() > 1e-3 {
                return Err(SkeletonError::NotUnit {
                    index,
                    name: err_name(),
                });
            }
            if j.rest.scale.abs().min_element() < 1e-12 {
                return Err(SkeletonError::ZeroScale {
                    index,
                    name: err_name(),
                });
            }
            j.rest.rotation /= len;
        }
        if skin_joints.len() != joint_from_mesh.len() {
            return Err(SkeletonError::BindCount {
                joints: skin_joints.len(),
                matrices: joint_from_mesh.len(),
            });
        }
        for (slot, &joint) in skin_joints.iter().enumerate() {
            if joint >= joints.len() {
                return Err(SkeletonError::BadSkinJoint {
                    slot,
                    joint,
                    count: joints.len(),
                });
            }
        }
        for (slot, m) in joint_from_mesh.iter().enumerate() {
            if !m.is_finite() {
                return Err(SkeletonError::BindNonFinite { slot });
            }
        }
        // Rest world transforms must stay finite too (huge offsets can overflow when composed).
        let mut world = vec![Affine3A::IDENTITY; joints.len()];
        for (i, j) in joints.iter().enumerate() {
            world[i] = match j.parent {
                Some(p) => world[p] * j.rest.to_affine(),
                None => j.rest.to_affine(),
            };
            if !world[i].is_finite() {
                return Err(SkeletonError::NonFinite {
                    index: i,
                    name: j.name.clone(),
                    field: "rest world transform",
                });
            }
        }
        let mut children = vec![Vec::new(); joints.len()];
        for (i, j) in joints.iter().enumerate() {
            if let Some(p) = j.parent {
                children[p].push(i);
            }
        }
        Ok(Skeleton {
            joints,
            skin_joints,
            joint_from_mesh,
            children,
        })
    }

    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Always false: a skeleton has at least one joint.
    pub fn is_empty(&self) -> bool {
        false
    }

    pub fn joint(&self, index: usize) -> &Joint {
        &self.joints[index]
    }

    pub fn parent(&self, index: usize) -> Option<usize> {
        self.joints[index].parent
    }

    pub fn children(&self, index: usize) -> &[usize] {
        &self.children[index]
    }

    /// Skin slot -> joint index.
    pub fn skin_joints(&self) -> &[usize] {
        &self.skin_joints
    }

    /// Per skin slot, the inverse bind matrix `joint_from_mesh`.
    pub fn joint_from_mesh(&self) -> &[Mat4] {
        &self.joint_from_mesh
    }

    /// The first joint with this exact name.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// True when `ancestor` is `joint` or one of its ancestors.
    pub fn is_ancestor_or_self(&self, ancestor: usize, joint: usize) -> bool {
        let mut j = Some(joint);
        while let Some(i) = j {
            if i == ancestor {
                return true;
            }
            if i < ancestor {
                return false;
            }
            j = self.joints[i].parent;
        }
        false
    }

    /// Joints from `from` (inclusive) down to `to` (inclusive), or `None` when `from` is not an
    /// ancestor of `to`.
    pub fn path(&self, from: usize, to: usize) -> Option<Vec<usize>> {
        let mut out = Vec::new();
        let mut j = Some(to);
        while let Some(i) = j {
            out.push(i);
            if i == from {
                out.reverse();
                return Some(out);
            }
            j = self.joints[i].parent;
        }
        None
    }

    /// Number of ancestors of a joint.
    pub fn depth(&self, index: usize) -> usize {
        let mut d = 0;
        let mut j = self.joints[index].parent;
        while let Some(i) = j {
            d += 1;
            j = self.joints[i].parent;
        }
        d
    }

    /// The same skeleton turned by `rotation` about the scene origin: every root joint's rest
    /// transform is pre-multiplied by it (how a Z-up file is stood up along +Y). Children, skin
    /// slots and inverse bind matrices are unchanged, so skinned meshes turn with it.
    pub fn turned(&self, rotation: Quat) -> Result<Skeleton, SkeletonError> {
        let mut joints = self.joints.clone();
        for j in joints.iter_mut().filter(|j| j.parent.is_none()) {
            j.rest.translation = rotation * j.rest.translation;
            j.rest.rotation = (rotation * j.rest.rotation).normalize();
        }
        Skeleton::new(
            joints,
            self.skin_joints.clone(),
            self.joint_from_mesh.clone(),
        )
    }

    /// The rest local transforms, one per joint.
    pub fn rest_locals(&self) -> Vec<Trs> {
        self.joints.iter().map(|j| j.rest).collect()
    }

    /// World transforms of the rest pose.
    pub fn rest_world(&self) -> Vec<Affine3A> {
        let mut out = vec![Affine3A::IDENTITY; self.len()];
        self.world_from_locals(Affine3A::IDENTITY, &self.rest_locals(), &mut out);
        out
    }

    /// Forward kinematics: `world_from_joint[i] = world_from_model * … * parent_from_joint[i]`.
    /// `locals` and `out` must have one entry per joint (extra entries are ignored).
    pub fn world_from_locals(
        &self,
        world_from_model: Affine3A,
        locals: &[Trs],
        out: &mut [Affine3A],
    ) {
        let n = self.len().min(locals.len()).min(out.len());
        for i in 0..n {
            let local = locals[i].to_affine();
            out[i] = match self.joints[i].parent {
                Some(p) => out[p] * local,
                None => world_from_model * local,
            };
        }
    }

    /// Skinning matrices, one per skin slot: `world_from_mesh = world_from_joint * joint_from_mesh`.
    pub fn skinning(&self, world_from_joint: &[Affine3A], out: &mut [Mat4]) {
        for (slot, (&joint, joint_from_mesh)) in self
            .skin_joints
            .iter()
            .zip(&self.joint_from_mesh)
            .enumerate()
        {
            if let (Some(w), Some(o)) = (world_from_joint.get(joint), out.get_mut(slot)) {
                *o = Mat4::from(*w) * *joint_from_mesh;
            }
        }
    }
}

/// Triangle mesh data bound to a skeleton's skin. Positions and normals are in mesh (bind)
/// space; skinning matrices map them to world space.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SkinnedMesh {
    pub name: String,
    pub positions: Vec<Vec3>,
    /// Unit normals (zero where a file's normal was degenerate).
    pub normals: Vec<Vec3>,
    /// JOINTS_0: skin slots (indices into [`Skeleton::skin_joints`]).
    pub joints: Vec<[u16; 4]>,
    /// WEIGHTS_0, normalised to sum 1.
    pub weights: Vec<[f32; 4]>,
    /// Triangle list.
    pub indices: Vec<u32>,
    /// Linear RGBA base colour of the material, when it has one.
    pub base_colour: Option<[f32; 4]>,
}

/// Why mesh data does not fit its skeleton.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error("mesh {mesh}: {what} has {got} entries for {vertices} vertices")]
    Length {
        mesh: String,
        what: &'static str,
        got: usize,
        vertices: usize,
    },
    #[error("mesh {mesh}: index {index} is out of range ({vertices} vertices)")]
    Index {
        mesh: String,
        index: u32,
        vertices: usize,
    },
    #[error("mesh {mesh}: index count {count} is not a multiple of 3")]
    NotTriangles { mesh: String, count: usize },
    #[error("mesh {mesh}: vertex {vertex} uses skin joint {slot}, but the skin has {slots}")]
    Joint {
        mesh: String,
        vertex: usize,
        slot: u16,
        slots: usize,
    },
    #[error("mesh {mesh}: vertex {vertex} has a non-finite {what}")]
    NonFinite {
        mesh: String,
        vertex: usize,
        what: &'static str,
    },
}

impl SkinnedMesh {
    /// Checks lengths, index and joint ranges and finiteness against a skin of `skin_slots` joints,
    /// and normalises weights (a vertex with zero total weight binds fully to its first joint).
    pub fn validate(&mut self, skin_slots: usize) -> Result<(), MeshError> {
        let n = self.positions.len();
        let mesh = || self.name.clone();
        for (what, got) in [
            ("normals", self.normals.len()),
            ("joints", self.joints.len()),
            ("weights", self.weights.len()),
        ] {
            if got != n {
                return Err(MeshError::Length {
                    mesh: mesh(),
                    what,
                    got,
                    vertices: n,
                });
            }
        }
        if self.indices.len() % 3 != 0 {
            return Err(MeshError::NotTriangles {
                mesh: mesh(),
                count: self.indices.len(),
            });
        }
        if let Some(&index) = self.indices.iter().find(|&&i| i as usize >= n) {
            return Err(MeshError::Index {
                mesh: mesh(),
                index,
                vertices: n,
            });
        }
        for v in 0..n {
            if !self.positions[v].is_finite() {
                return Err(MeshError::NonFinite {
                    mesh: mesh(),
                    vertex: v,
                    what: "position",
                });
            }
            if !self.normals[v].is_finite() {
                return Err(MeshError::NonFinite {
                    mesh: mesh(),
                    vertex: v,
                    what: "normal",
                });
            }
            let w = &mut self.weights[v];
            if w.iter().any(|x| !x.is_finite()) {
                return Err(MeshError::NonFinite {
                    mesh: self.name.clone(),
                    vertex: v,
                    what: "weight",
                });
            }
            for x in w.iter_mut() {
                *x = x.max(0.0);
            }
            let sum: f32 = w.iter().sum();
            if sum > 1e-12 {
                for x in w.iter_mut() {
                    *x /= sum;
                }
            } else {
                *w = [1.0, 0.0, 0.0, 0.0];
            }
            for (k, &slot) in self.joints[v].iter().enumerate() {
                if (slot as usize) >= skin_slots && self.weights[v][k] > 0.0 {
                    return Err(MeshError::Joint {
                        mesh: self.name.clone(),
                        vertex: v,
                        slot,
                        slots: skin_slots,
                    });
                }
            }
            // A zero-weight influence may name any slot; point it at slot 0 so that consumers can index blindly.
            for k in 0..4 {
                if self.weights[v][k] == 0.0 && (self.joints[v][k] as usize) >= skin_slots {
                    self.joints[v][k] = 0;
                }
            }
        }
        Ok(())
    }

    /// Position of vertex `v` under the given skinning matrices (linear blend skinning).
    pub fn skin_position(&self, v: usize, world_from_mesh: &[Mat4]) -> Vec3 {
        let p = self.positions[v];
        let mut out = Vec3::ZERO;
        for k in 0..4 {
            let w = self.weights[v][k];
            if w > 0.0 {
                if let Some(m) = world_from_mesh.get(self.joints[v][k] as usize) {
                    out += w * m.transform_point3(p);
                }
            }
        }
        out
    }
}

/// Rotation part of an affine transform with its scale removed (identity when degenerate).
pub fn rotation_of(m: &Affine3A) -> Quat {
    let x = m.matrix3.x_axis.normalize_or_zero();
    let y = m.matrix3.y_axis.normalize_or_zero();
    let z = m.matrix3.z_axis.normalize_or_zero();
    if x == glam::Vec3A::ZERO || y == glam::Vec3A::ZERO || z == glam::Vec3A::ZERO {
        return Quat::IDENTITY;
    }
    let q = Quat::from_mat3(&glam::Mat3::from_cols(x.into(), y.into(), z.into()));
    q.try_normalize().unwrap_or(Quat::IDENTITY)
}

/// Quaternion `try_normalize` equivalent (glam has none for `Quat`).
trait QuatExt {
    fn try_normalize(self) -> Option<Quat>;
}

impl QuatExt for Quat {
    fn try_normalize(self) -> Option<Quat> {
        let len = self.length();
        if len.is_finite() && len > 1e-12 {
            Some(self / len)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain() -> Skeleton {
        let joints = vec![
            Joint {
                name: "a".into(),
                parent: None,
                rest: Trs::new(Vec3::new(0.0, 1.0, 0.0), Quat::IDENTITY, Vec3::ONE),
            },
            Joint {
                name: "b".into(),
                parent: Some(0),
                rest: Trs::new(
                    Vec3::new(0.0, 0.5, 0.0),
                    Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
                    Vec3::ONE,
                ),
            },
            Joint {
                name: "c".into(),
                parent: Some(1),
                rest: Trs::new(Vec3::new(0.0, 0.5, 0.0), Quat::IDENTITY, Vec3::ONE),
            },
        ];
        Skeleton::new(joints, vec![0, 1, 2], vec![Mat4::IDENTITY; 3]).unwrap()
    }

    #[test]
    fn rejects_bad_input() {
        assert_eq!(
            Skeleton::new(vec![], vec![], vec![]),
            Err(SkeletonError::Empty)
        );
        let j = |parent| Joint {
            name: "x".into(),
            parent,
            rest: Trs::IDENTITY,
        };
        assert!(matches!(
            Skeleton::new(vec![j(Some(0))], vec![], vec![]),
            Err(SkeletonError::BadParent { .. })
        ));
        assert!(matches!(
            Skeleton::new(vec![j(None)], vec![3], vec![Mat4::IDENTITY]),
            Err(SkeletonError::BadSkinJoint { .. })
        ));
        assert!(matches!(
            Skeleton::new(vec![j(None)], vec![0], vec![]),
            Err(SkeletonError::BindCount { .. })
        ));
        let mut bad = j(None);
        bad.rest.translation.x = f32::NAN;
        assert!(matches!(
            Skeleton::new(vec![bad], vec![], vec![]),
            Err(SkeletonError::NonFinite { .. })
        ));
        let mut bad = j(None);
        bad.rest.rotation = Quat::from_xyzw(0.0, 0.0, 0.0, 2.0);
        assert!(matches!(
            Skeleton::new(vec![bad], vec![], vec![]),
            Err(SkeletonError::NotUnit { .. })
        ));
    }

    #[test]
    fn forward_kinematics_composes_parents() {
        let s = chain();
        let w = s.rest_world();
        assert!((w[1].translation - glam::Vec3A::new(0.0, 1.5, 0.0)).length() < 1e-6);
        // b is turned 90° about Z, so c's +Y offset becomes -X.
        assert!((w[2].translation - glam::Vec3A::new(-0.5, 1.5, 0.0)).length() < 1e-6);
        assert_eq!(s.path(0, 2), Some(vec![0, 1, 2]));
        assert_eq!(s.path(2, 0), None);
        assert!(s.is_ancestor_or_self(0, 2));
        assert!(!s.is_ancestor_or_self(2, 1));
        assert_eq!(s.depth(2), 2);
    }

    #[test]
    fn skinning_at_rest_with_inverse_bind_is_identity() {
        let s0 = chain();
        let rest = s0.rest_world();
        let ibm: Vec<Mat4> = rest.iter().map(|w| Mat4::from(*w).inverse()).collect();
        let s = Skeleton::new(s0.joints().to_vec(), vec![0, 1, 2], ibm).unwrap();
        let mut out = vec![Mat4::ZERO; 3];
        s.skinning(&rest, &mut out);
        for m in out {
            assert!(m.abs_diff_eq(Mat4::IDENTITY, 1e-5));
        }
    }

    #[test]
    fn mesh_validation_normalises_weights_and_checks_ranges() {
        let mut m = SkinnedMesh {
            name: "m".into(),
            positions: vec![Vec3::ZERO; 3],
            normals: vec![Vec3::Y; 3],
            joints: vec![[0, 1, 0, 0], [2, 0, 0, 0], [0, 0, 0, 9]],
            weights: vec![[2.0, 2.0, 0.0, 0.0], [0.0; 4], [1.0, 0.0, 0.0, 0.0]],
            indices: vec![0, 1, 2],
            base_colour: None,
        };
        m.validate(3).unwrap();
        assert_eq!(m.weights[0], [0.5, 0.5, 0.0, 0.0]);
        assert_eq!(m.weights[1], [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(m.joints[2][3], 0);
        m.indices = vec![0, 1, 5];
        assert!(matches!(m.validate(3), Err(MeshError::Index { .. })));
        m.indices = vec![0, 1, 2];
        m.joints[0] = [7, 0, 0, 0];
        assert!(matches!(m.validate(3), Err(MeshError::Joint { .. })));
    }
}
