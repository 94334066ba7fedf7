//! The humanoid bone map: which skeleton joint plays hips, spine, chest, neck, head and each
//! side's shoulder, arm and leg bones, how each was found (override, name or shape) and which
//! axis the rest pose stands along. Overrides win, then names (`names`), then the skeleton's
//! shape (`shape`); the result is checked against the topology and the rest pose.
//! Must not touch: files (overrides arrive as name pairs).

use std::fmt;

use glam::Vec3;

use super::skeleton::Skeleton;

mod names;
mod shape;
#[cfg(test)]
mod test_bodies;

/// A humanoid bone. `Left` is the character's own left (+X for a character facing +Z).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Bone {
    Hips,
    Spine,
    Chest,
    Neck,
    Head,
    LeftShoulder,
    LeftUpperArm,
    LeftLowerArm,
    LeftHand,
    RightShoulder,
    RightUpperArm,
    RightLowerArm,
    RightHand,
    LeftUpperLeg,
    LeftLowerLeg,
    LeftFoot,
    RightUpperLeg,
    RightLowerLeg,
    RightFoot,
}

/// Which side of the body a bone or joint name is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

impl Bone {
    pub const COUNT: usize = 19;
    pub const ALL: [Bone; Bone::COUNT] = [
        Bone::Hips,
        Bone::Spine,
        Bone::Chest,
        Bone::Neck,
        Bone::Head,
        Bone::LeftShoulder,
        Bone::LeftUpperArm,
        Bone::LeftLowerArm,
        Bone::LeftHand,
        Bone::RightShoulder,
        Bone::RightUpperArm,
        Bone::RightLowerArm,
        Bone::RightHand,
        Bone::LeftUpperLeg,
        Bone::LeftLowerLeg,
        Bone::LeftFoot,
        Bone::RightUpperLeg,
        Bone::RightLowerLeg,
        Bone::RightFoot,
    ];

    /// Bones every rig must have; the others (spine, chest, neck, shoulders) are optional.
    pub const REQUIRED: [Bone; 14] = [
        Bone::Hips,
        Bone::Head,
        Bone::LeftUpperArm,
        Bone::LeftLowerArm,
        Bone::LeftHand,
        Bone::RightUpperArm,
        Bone::RightLowerArm,
        Bone::RightHand,
        Bone::LeftUpperLeg,
        Bone::LeftLowerLeg,
        Bone::LeftFoot,
        Bone::RightUpperLeg,
        Bone::RightLowerLeg,
        Bone::RightFoot,
    ];

    pub fn index(self) -> usize {
        self as usize
    }

    /// The name used in bone-map files and command output (`left_upper_arm` …).
    pub fn name(self) -> &'static str {
        match self {
            Bone::Hips => "hips",
            Bone::Spine => "spine",
            Bone::Chest => "chest",
            Bone::Neck => "neck",
            Bone::Head => "head",
            Bone::LeftShoulder => "left_shoulder",
            Bone::LeftUpperArm => "left_upper_arm",
            Bone::LeftLowerArm => "left_lower_arm",
            Bone::LeftHand => "left_hand",
            Bone::RightShoulder => "right_shoulder",
            Bone::RightUpperArm => "right_upper_arm",
            Bone::RightLowerArm => "right_lower_arm",
            Bone::RightHand => "right_hand",
            Bone::LeftUpperLeg => "left_upper_leg",
            Bone::LeftLowerLeg => "left_lower_leg",
            Bone::LeftFoot => "left_foot",
            Bone::RightUpperLeg => "right_upper_leg",
            Bone::RightLowerLeg => "right_lower_leg",
            Bone::RightFoot => "right_foot",
        }
    }

    pub fn from_name(name: &str) -> Option<Bone> {
        Bone::ALL.into_iter().find(|b| b.name() == name)
    }

    pub fn is_required(self) -> bool {
        Bone::REQUIRED.contains(&self)
    }

    /// The bones of one side: shoulder, upper arm, lower arm, hand, upper leg, lower leg, foot.
    pub fn side_bones(side: Side) -> [Bone; 7] {
        match side {
            Side::Left => [
                Bone::LeftShoulder,
                Bone::LeftUpperArm,
                Bone::LeftLowerArm,
                Bone::LeftHand,
                Bone::LeftUpperLeg,
                Bone::LeftLowerLeg,
                Bone::LeftFoot,
            ],
            Side::Right => [
                Bone::RightShoulder,
                Bone::RightUpperArm,
                Bone::RightLowerArm,
                Bone::RightHand,
                Bone::RightUpperLeg,
                Bone::RightLowerLeg,
                Bone::RightFoot,
            ],
        }
    }
}

impl fmt::Display for Bone {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why no humanoid map could be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MapError {
    #[error("no recognisable humanoid: found no joint for {}", list(.missing))]
    Missing { missing: Vec<Bone> },
    #[error("bone map override: no joint named {joint:?} (for {bone})")]
    UnknownJoint { bone: Bone, joint: String },
    #[error(
        "bone map: {child} ({child_joint}) is not below {parent} ({parent_joint}) in the skeleton"
    )]
    NotBelow {
        child: Bone,
        child_joint: String,
        parent: Bone,
        parent_joint: String,
    },
    #[error("bone map: {a} and {b} are the same joint ({joint})")]
    Shared { a: Bone, b: Bone, joint: String },
    #[error("not a humanoid: {0}")]
    NotHumanoid(String),
}

fn list(bones: &[Bone]) -> String {
    bones
        .iter()
        .map(|b| b.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// How the joint of a bone was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Found {
    /// Named in the bone-map override file.
    Override,
    /// Its joint name says the bone (`hand.L`, `mixamorig:LeftForeArm` …).
    Name,
    /// From the skeleton's topology and rest geometry (no name says it).
    Shape,
}

impl Found {
    /// The word used in `rig info` (`override`, `name`, `shape`).
    pub fn name(self) -> &'static str {
        match self {
            Found::Override => "override",
            Found::Name => "name",
            Found::Shape => "shape",
        }
    }
}

/// A coordinate axis with a sign: the direction a rig stands along in its rest pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    PosX,
    NegX,
    PosY,
    NegY,
    PosZ,
    NegZ,
}

impl Axis {
    pub const ALL: [Axis; 6] = [
        Axis::PosX,
        Axis::NegX,
        Axis::PosY,
        Axis::NegY,
        Axis::PosZ,
        Axis::NegZ,
    ];

    /// The unit vector of the axis.
    pub fn vec(self) -> Vec3 {
        match self {
            Axis::PosX => Vec3::X,
            Axis::NegX => Vec3::NEG_X,
            Axis::PosY => Vec3::Y,
            Axis::NegY => Vec3::NEG_Y,
            Axis::PosZ => Vec3::Z,
            Axis::NegZ => Vec3::NEG_Z,
        }
    }

    /// `+X`, `-Z` …
    pub fn name(self) -> &'static str {
        match self {
            Axis::PosX => "+X",
            Axis::NegX => "-X",
            Axis::PosY => "+Y",
            Axis::NegY => "-Y",
            Axis::PosZ => "+Z",
            Axis::NegZ => "-Z",
        }
    }

    /// The quarter (or half) turn that takes this axis to +Y: about Z for ±X and -Y, about X for
    /// ±Z, so a Z-up file's front stays its front.
    pub fn rotation_to_y(self) -> glam::Quat {
        use std::f32::consts::{FRAC_PI_2, PI};
        match self {
            Axis::PosY => glam::Quat::IDENTITY,
            Axis::NegY => glam::Quat::from_rotation_z(PI),
            Axis::PosX => glam::Quat::from_rotation_z(FRAC_PI_2),
            Axis::NegX => glam::Quat::from_rotation_z(-FRAC_PI_2),
            Axis::PosZ => glam::Quat::from_rotation_x(-FRAC_PI_2),
            Axis::NegZ => glam::Quat::from_rotation_x(FRAC_PI_2),
        }
    }

    /// The axis nearest to a unit direction, with the cosine of the angle between them.
    pub fn nearest(dir: Vec3) -> (Axis, f32) {
        Axis::ALL.into_iter().map(|a| (a, a.vec().dot(dir))).fold(
            (Axis::PosY, f32::MIN),
            |best, c| if c.1 > best.1 { c } else { best },
        )
    }
}

/// A validated humanoid map: every required bone names a joint, limbs are chains in the skeleton.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HumanoidMap {
    joints: [Option<usize>; Bone::COUNT],
    found: [Option<Found>; Bone::COUNT],
    up: Axis,
}

/// Joints per bone, before checking.
type Joints = [Option<usize>; Bone::COUNT];

/// Cosine under which the head and the feet, seen from the hips, count as opposite (120°).
const OPPOSITE_COS: f32 = -0.5;
/// Cosine above which the body's up direction counts as along an axis (about 35°).
const AXIS_COS: f32 = 0.8;

impl HumanoidMap {
    /// The joint playing `bone` (always `Some` for the required bones).
    pub fn get(&self, bone: Bone) -> Option<usize> {
        self.joints[bone.index()]
    }

    /// The joint of a required bone.
    pub fn required(&self, bone: Bone) -> usize {
        self.joints[bone.index()].unwrap_or(0)
    }

    /// Every mapped bone with its joint, in [`Bone::ALL`] order.
    pub fn iter(&self) -> impl Iterator<Item = (Bone, usize)> + '_ {
        Bone::ALL
            .into_iter()
            .filter_map(|b| self.joints[b.index()].map(|j| (b, j)))
    }

    /// How the joint of a mapped bone was found (`None` for an unmapped bone).
    pub fn found(&self, bone: Bone) -> Option<Found> {
        self.found[bone.index()]
    }

    /// The axis the rest pose stands along: the hips-to-head direction, away from the feet
    /// (`+Y` for a glTF-upright rig, `+Z` for a Z-up file without a correcting root node).
    pub fn up(&self) -> Axis {
        self.up
    }

    /// The same map for the skeleton turned so that it stands along +Y.
    pub fn upright(&self) -> HumanoidMap {
        HumanoidMap {
            up: Axis::PosY,
            ..self.clone()
        }
    }

    /// Builds a map from explicit assignments and checks it (see [`HumanoidMap::detect`]). The
    /// bones count as overrides; the rig is taken to stand along +Y.
    pub fn from_joints(skeleton: &Skeleton, joints: Joints) -> Result<HumanoidMap, MapError> {
        let map = HumanoidMap {
            joints,
            found: joints.map(|j| j.map(|_| Found::Override)),
            up: Axis::PosY,
        };
        map.check(skeleton)?;
        Ok(map)
    }

    /// Finds the map. `overrides` (bone, joint name) win; then joint names (conventions in
    /// `names`); where names say nothing or give no valid humanoid, the skeleton's shape
    /// (topology and rest geometry, `shape`) finds the rest, left and right taken from the side
    /// of the body each limb lies on. `world_rest` holds the rest-pose world position of every
    /// joint, in any units and with any axis up; the result must stand like a humanoid (head and
    /// feet on opposite sides of the hips, along an axis: [`HumanoidMap::up`]).
    pub fn detect(
        skeleton: &Skeleton,
        world_rest: &[Vec3],
        overrides: &[(Bone, String)],
    ) -> Result<HumanoidMap, MapError> {
        let mut fixed: Joints = [None; Bone::COUNT];
        for (bone, name) in overrides {
            let j = skeleton.find(name).ok_or_else(|| MapError::UnknownJoint {
                bone: *bone,
                joint: name.clone(),
            })?;
            fixed[bone.index()] = Some(j);
        }
        let by_name = names::detect(skeleton, world_rest, &fixed);
        let found_by_name = |joints: &Joints| -> [Option<Found>; Bone::COUNT] {
            let mut f = [None; Bone::COUNT];
            for b in Bone::ALL {
                f[b.index()] = joints[b.index()].map(|j| {
                    if fixed[b.index()] == Some(j) {
                        Found::Override
                    } else if names::says(b, &skeleton.joint(j).name) {
                        Found::Name
                    } else {
                        Found::Shape
                    }
                });
            }
            f
        };
        let names_error =
            match HumanoidMap::assemble(skeleton, world_rest, by_name, found_by_name(&by_name)) {
                Ok(map) => return Ok(map),
                Err(e) => e,
            };
        // The names give no valid humanoid: the shape of the skeleton fills in what they do not
        // say. Bones the names say stay; when their sides disagree with the shape's, the shape's
        // sides are swapped; failing both, the overrides and the shape alone.
        let Some(by_shape) = shape::find(skeleton, world_rest) else {
            return Err(names_error);
        };
        let said: Joints = {
            let f = found_by_name(&by_name);
            let mut s = [None; Bone::COUNT];
            for b in Bone::ALL {
                if matches!(f[b.index()], Some(Found::Override | Found::Name)) {
                    s[b.index()] = by_name[b.index()];
                }
            }
            s
        };
        let mirrored = shape::mirrored(&by_shape);
        for (keep, shape) in [(&said, &by_shape), (&said, &mirrored), (&fixed, &by_shape)] {
            let mut joints = *keep;
            let mut found = [None; Bone::COUNT];
            for b in Bone::ALL {
                let i = b.index();
                if joints[i].is_some() {
                    found[i] = Some(if fixed[i].is_some() {
                        Found::Override
                    } else {
                        Found::Name
                    });
                } else if let Some(j) = shape[i].filter(|j| !joints.contains(&Some(*j))) {
                    joints[i] = Some(j);
                    found[i] = Some(Found::Shape);
                }
            }
            if let Ok(map) = HumanoidMap::assemble(skeleton, world_rest, joints, found) {
                return Ok(map);
            }
        }
        Err(names_error)
    }

    /// A map from found joints: every required bone present, topology and stance checked.
    fn assemble(
        skeleton: &Skeleton,
        world_rest: &[Vec3],
        joints: Joints,
        found: [Option<Found>; Bone::COUNT],
    ) -> Result<HumanoidMap, MapError> {
        let missing: Vec<Bone> = Bone::REQUIRED
            .into_iter()
            .filter(|b| joints[b.index()].is_none())
            .collect();
        if !missing.is_empty() {
            return Err(MapError::Missing { missing });
        }
        let mut map = HumanoidMap {
            joints,
            found,
            up: Axis::PosY,
        };
        map.check(skeleton)?;
        map.up = map.stance(skeleton, world_rest)?;
        Ok(map)
    }

    /// Checks the map against a skeleton: joints exist, limbs are chains below their parent
    /// bones, no joint plays two bones.
    pub fn validate_for(&self, s: &Skeleton) -> Result<(), MapError> {
        self.check(s)
    }

    /// Topology checks: each limb is a chain below its parent bone, no joint plays two bones.
    fn check(&self, s: &Skeleton) -> Result<(), MapError> {
        if let Some(b) = Bone::ALL
            .into_iter()
            .find(|b| self.get(*b).is_some_and(|j| j >= s.len()))
        {
            return Err(MapError::NotHumanoid(format!(
                "{b} names joint {} of a {}-joint skeleton",
                self.required(b),
                s.len()
            )));
        }
        let missing: Vec<Bone> = Bone::REQUIRED
            .into_iter()
            .filter(|b| self.get(*b).is_none())
            .collect();
        if !missing.is_empty() {
            return Err(MapError::Missing { missing });
        }
        for (i, a) in Bone::ALL.into_iter().enumerate() {
            for b in Bone::ALL.into_iter().skip(i + 1) {
                if let (Some(x), Some(y)) = (self.get(a), self.get(b)) {
                    if x == y {
                        return Err(MapError::Shared {
                            a,
                            b,
                            joint: s.joint(x).name.clone(),
                        });
                    }
                }
            }
        }
        let order: [(Bone, Bone); 14] = [
            (Bone::Hips, Bone::Head),
            (Bone::LeftUpperArm, Bone::LeftLowerArm),
            (Bone::LeftLowerArm, Bone::LeftHand),
            (Bone::RightUpperArm, Bone::RightLowerArm),
            (Bone::RightLowerArm, Bone::RightHand),
            (Bone::LeftUpperLeg, Bone::LeftLowerLeg),
            (Bone::LeftLowerLeg, Bone::LeftFoot),
            (Bone::RightUpperLeg, Bone::RightLowerLeg),
            (Bone::RightLowerLeg, Bone::RightFoot),
            (Bone::Hips, Bone::LeftUpperArm),
            (Bone::Hips, Bone::RightUpperArm),
            (Bone::Hips, Bone::LeftUpperLeg),
            (Bone::Hips, Bone::RightUpperLeg),
            (Bone::LeftShoulder, Bone::LeftUpperArm),
        ];
        let optional_order = [
            (Bone::RightShoulder, Bone::RightUpperArm),
            (Bone::Hips, Bone::Spine),
            (Bone::Spine, Bone::Chest),
            (Bone::Chest, Bone::Neck),
            (Bone::Neck, Bone::Head),
            (Bone::Chest, Bone::Head),
            (Bone::Spine, Bone::Head),
        ];
        for (parent, child) in order.into_iter().chain(optional_order) {
            if let (Some(p), Some(c)) = (self.get(parent), self.get(child)) {
                if !s.is_ancestor_or_self(p, c) {
                    return Err(MapError::NotBelow {
                        child,
                        child_joint: s.joint(c).name.clone(),
                        parent,
                        parent_joint: s.joint(p).name.clone(),
                    });
                }
            }
        }
        // Arms must not hang below the legs, and the two sides must be separate chains.
        for (arm, leg) in [
            (Bone::LeftUpperArm, Bone::LeftUpperLeg),
            (Bone::RightUpperArm, Bone::RightUpperLeg),
        ] {
            let (a, l) = (self.required(arm), self.required(leg));
            if s.is_ancestor_or_self(l, a) {
                return Err(MapError::NotBelow {
                    child: arm,
                    child_joint: s.joint(a).name.clone(),
                    parent: Bone::Hips,
                    parent_joint: s.joint(self.required(Bone::Hips)).name.clone(),
                });
            }
        }
        for (l, r) in [
            (Bone::LeftUpperArm, Bone::RightUpperArm),
            (Bone::LeftUpperLeg, Bone::RightUpperLeg),
        ] {
            let (a, b) = (self.required(l), self.required(r));
            if s.is_ancestor_or_self(a, b) || s.is_ancestor_or_self(b, a) {
                return Err(MapError::NotHumanoid(format!(
                    "{l} and {r} are on one chain"
                )));
            }
        }
        Ok(())
    }

    /// Rest-pose check: seen from the hips, the head and the feet lie on opposite sides (a
    /// humanoid stands; a four-legged body has its head ahead of its hips), along an axis of
    /// the file. Gives that axis, pointing to the head.
    fn stance(&self, s: &Skeleton, pos: &[Vec3]) -> Result<Axis, MapError> {
        let at = |b: Bone| pos.get(self.required(b)).copied().unwrap_or(Vec3::ZERO);
        let name = |b: Bone| s.joint(self.required(b)).name.clone();
        let hips = at(Bone::Hips);
        let feet = 0.5 * (at(Bone::LeftFoot) + at(Bone::RightFoot));
        let (Some(up), Some(down)) = (
            (at(Bone::Head) - hips).try_normalize(),
            (feet - hips).try_normalize(),
        ) else {
            return Err(MapError::NotHumanoid(format!(
                "the torso is not upright: head {} or feet {} / {} sit on hips {} in the rest pose",
                name(Bone::Head),
                name(Bone::LeftFoot),
                name(Bone::RightFoot),
                name(Bone::Hips)
            )));
        };
        if up.dot(down) > OPPOSITE_COS {
            return Err(MapError::NotHumanoid(format!(
                "the torso is not upright: head {} is not above hips {} with feet {} / {} below them in the rest pose{}",
                name(Bone::Head),
                name(Bone::Hips),
                name(Bone::LeftFoot),
                name(Bone::RightFoot),
                if up.dot(down).abs() < 0.5 { "; four-legged?" } else { "" }
            )));
        }
        let dir = (up - down).try_normalize().unwrap_or(Vec3::Y);
        let (axis, cos) = Axis::nearest(dir);
        if cos < AXIS_COS {
            return Err(MapError::NotHumanoid(format!(
                "the torso is not upright: hips {} to head {} leans {:.0}° from the nearest axis ({}) in the rest pose; four-legged, or lying at an angle?",
                name(Bone::Hips),
                name(Bone::Head),
                cos.clamp(-1.0, 1.0).acos().to_degrees(),
                axis.name()
            )));
        }
        Ok(axis)
    }
}

#[cfg(test)]
mod tests {
    use super::test_bodies::{body, detect_with, side_word, skeleton, skeleton_of};
    use super::*;

    #[test]
    fn missing_limbs_are_named() {
        let (s, pos) = skeleton(&[
            ("Bone", None, [0.0, 0.0, 0.0]),
            ("Bone.001", Some("Bone"), [0.0, 1.0, 0.0]),
        ]);
        let err = HumanoidMap::detect(&s, &pos, &[]).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("left_hand") && msg.contains("right_foot") && msg.contains("hips"),
            "{msg}"
        );
    }

    #[test]
    fn overrides_win_and_unknown_names_are_refused() {
        let f = |g: &str, side: Option<Side>| format!("{g}{}", side_word(side, "_l", "_r"));
        let b = body(f, false);
        let (s, pos) = skeleton_of(&b);
        // The neck overridden to the chest joint: the override wins, the chest stays unmapped.
        let m = HumanoidMap::detect(&s, &pos, &[(Bone::Neck, "chest".into())]).unwrap();
        assert_eq!(m.get(Bone::Neck), s.find("chest"));
        assert_eq!(m.get(Bone::Chest), None);
        assert_eq!(m.get(Bone::Spine), s.find("spine"));
        let m = HumanoidMap::detect(&s, &pos, &[(Bone::LeftHand, "lowerarm_l".into())]);
        assert!(m.is_err());
        let err = HumanoidMap::detect(&s, &pos, &[(Bone::LeftHand, "nope".into())]).unwrap_err();
        assert_eq!(
            err,
            MapError::UnknownJoint {
                bone: Bone::LeftHand,
                joint: "nope".into()
            }
        );
        let ok = HumanoidMap::detect(
            &s,
            &pos,
            &[
                (Bone::Spine, "chest".into()),
                (Bone::Chest, "neck".into()),
                (Bone::Neck, "spine".into()),
            ],
        );
        assert!(ok.is_err(), "a spine chain out of order is refused");
    }

    #[test]
    fn a_z_up_skeleton_maps_the_same_bones_standing_along_z() {
        let f = |g: &str, side: Option<Side>| format!("{g}{}", side_word(side, "_l", "_r"));
        let (upright, s) = detect_with(f, false);
        assert_eq!(upright.up(), Axis::PosY);
        let b = body(f, false);
        let (_, pos) = skeleton_of(&b);
        // Swap Y and Z: the head along +Z from the hips, as a Z-up file without a root node.
        let lying: Vec<Vec3> = pos.iter().map(|p| Vec3::new(p.x, p.z, p.y)).collect();
        let m = HumanoidMap::detect(&s, &lying, &[]).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.up(), Axis::PosZ);
        assert_eq!(m.upright().up(), Axis::PosY);
        for b in Bone::ALL {
            assert_eq!(m.get(b), upright.get(b), "{b}");
        }
        // Head ahead of the hips with the feet below: refused, and named so.
        let ahead: Vec<Vec3> = pos
            .iter()
            .map(|p| {
                if p.y > 1.0 {
                    Vec3::new(p.x, 1.0, p.z + (p.y - 1.0))
                } else {
                    *p
                }
            })
            .collect();
        let err = HumanoidMap::detect(&s, &ahead, &[]).unwrap_err();
        assert!(err.to_string().contains("upright"), "{err}");
    }

    #[test]
    fn every_axis_turns_to_y() {
        for a in Axis::ALL {
            let v = a.rotation_to_y() * a.vec();
            assert!(v.distance(Vec3::Y) < 1e-6, "{a:?} -> {v:?}");
            assert_eq!(Axis::nearest(a.vec()).0, a);
        }
    }

    #[test]
    fn each_bone_says_how_it_was_found() {
        let f = |g: &str, side: Option<Side>| format!("{g}{}", side_word(side, "_l", "_r"));
        let b = body(f, false);
        let (s, pos) = skeleton_of(&b);
        let m = HumanoidMap::detect(&s, &pos, &[(Bone::LeftHand, "hand_l".into())]).unwrap();
        assert_eq!(m.found(Bone::LeftHand), Some(Found::Override));
        assert_eq!(m.found(Bone::RightHand), Some(Found::Name));
        assert_eq!(m.found(Bone::Hips), Some(Found::Name));
        // Renamed joints: only the ones still named say their bone, the shape finds the rest.
        let r = |x: &str| {
            let i = b.iter().position(|j| j.0 == x).unwrap_or(0);
            if x.starts_with("hand") {
                x.to_string()
            } else {
                format!("part{i}")
            }
        };
        let renamed: Vec<(String, Option<String>, [f32; 3])> = b
            .iter()
            .map(|(n, p, t)| (r(n), p.as_deref().map(r), *t))
            .collect();
        let (s2, pos2) = skeleton_of(&renamed);
        let m2 = HumanoidMap::detect(&s2, &pos2, &[]).unwrap_or_else(|e| panic!("{e}"));
        for b in Bone::ALL {
            assert_eq!(m2.get(b), m.get(b), "{b}");
        }
        assert_eq!(m2.found(Bone::LeftHand), Some(Found::Name));
        assert_eq!(m2.found(Bone::LeftLowerArm), Some(Found::Shape));
        assert_eq!(m2.found(Bone::Hips), Some(Found::Shape));
    }
}
