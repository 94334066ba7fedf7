//! The humanoid bone map: which skeleton joint plays hips, spine, chest, neck, head and each
//! side's shoulder, arm and leg bones. Found from joint names (Mixamo, Blender, Unity/VRM, Unreal,
//! 3ds Max biped) and topology (numbered chains such as `arm_joint_L_3`), checked against the rest
//! pose, and overridable bone by bone. Must not touch: files (overrides arrive as name pairs).

use std::fmt;

use glam::Vec3;

use super::skeleton::Skeleton;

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

/// A validated humanoid map: every required bone names a joint, limbs are chains in the skeleton.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HumanoidMap {
    joints: [Option<usize>; Bone::COUNT],
}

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

    /// Builds a map from explicit assignments and checks it (see [`HumanoidMap::detect`]).
    pub fn from_joints(
        skeleton: &Skeleton,
        joints: [Option<usize>; Bone::COUNT],
    ) -> Result<HumanoidMap, MapError> {
        let map = HumanoidMap { joints };
        map.check(skeleton)?;
        Ok(map)
    }

    /// Finds the map from joint names and topology. `overrides` (bone, joint name) win over
    /// detection. `world_rest` holds the rest-pose world position of every joint (scene space,
    /// +Y up); it is used to check that the result stands like a humanoid.
    pub fn detect(
        skeleton: &Skeleton,
        world_rest: &[Vec3],
        overrides: &[(Bone, String)],
    ) -> Result<HumanoidMap, MapError> {
        let mut fixed: [Option<usize>; Bone::COUNT] = [None; Bone::COUNT];
        for (bone, name) in overrides {
            let j = skeleton.find(name).ok_or_else(|| MapError::UnknownJoint {
                bone: *bone,
                joint: name.clone(),
            })?;
            fixed[bone.index()] = Some(j);
        }
        let names: Vec<NameInfo> = skeleton
            .joints()
            .iter()
            .map(|j| NameInfo::parse(&j.name))
            .collect();
        let mut d = Detector {
            s: skeleton,
            names: &names,
            pos: world_rest,
            map: fixed,
        };
        d.run();
        let missing: Vec<Bone> = Bone::REQUIRED
            .into_iter()
            .filter(|b| d.map[b.index()].is_none())
            .collect();
        if !missing.is_empty() {
            return Err(MapError::Missing { missing });
        }
        let map = HumanoidMap { joints: d.map };
        map.check(skeleton)?;
        map.check_stance(skeleton, world_rest)?;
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

    /// Rest-pose checks: the head is above the hips and the feet below them (a humanoid stands).
    fn check_stance(&self, s: &Skeleton, pos: &[Vec3]) -> Result<(), MapError> {
        let at = |b: Bone| pos.get(self.required(b)).copied().unwrap_or(Vec3::ZERO);
        let name = |b: Bone| s.joint(self.required(b)).name.clone();
        let hips = at(Bone::Hips);
        let head = at(Bone::Head);
        let feet = 0.5 * (at(Bone::LeftFoot) + at(Bone::RightFoot));
        let up = head - hips;
        let down = feet - hips;
        let scale = (up.length() + down.length()).max(1e-9);
        // The head must sit above the hips and the feet below them, in +Y-up scene space.
        if up.y < 0.5 * up.length() || up.y < 0.05 * scale {
            return Err(MapError::NotHumanoid(format!(
                "the torso is not upright: head {} is not above hips {} in the rest pose (up is +Y){}",
                name(Bone::Head),
                name(Bone::Hips),
                if down.y < -0.5 * down.length() { "; four-legged?" } else { "" }
            )));
        }
        if down.y > -0.5 * down.length() {
            return Err(MapError::NotHumanoid(format!(
                "the legs do not stand: feet {} / {} are not below hips {} in the rest pose",
                name(Bone::LeftFoot),
                name(Bone::RightFoot),
                name(Bone::Hips)
            )));
        }
        Ok(())
    }
}

/// A joint name split into words with its side and trailing number.
#[derive(Clone, Debug, PartialEq)]
struct NameInfo {
    side: Option<Side>,
    /// Words other than side and number markers and generic prefixes, joined ("upperarm").
    stem: String,
    number: Option<u32>,
}

/// Generic words that carry no meaning for the role (prefixes of exporters and rigs).
const NOISE: &[&str] = &[
    "mixamorig",
    "bip",
    "bip01",
    "bip001",
    "b",
    "j",
    "bn",
    "def",
    "org",
    "jnt",
    "joint",
    "bone",
    "c",
    "sk",
    "ik",
    "fk",
    "drv",
    "rig",
];

impl NameInfo {
    fn parse(raw: &str) -> NameInfo {
        // Drop namespaces: "mixamorig:LeftHand", "Armature|hand.L".
        let base = raw.rsplit([':', '|']).next().unwrap_or(raw);
        let words = split_words(base);
        let mut side = None;
        let mut number = None;
        let mut stem = String::new();
        for w in &words {
            match w.as_str() {
                "l" | "left" | "lft" => side = side.or(Some(Side::Left)),
                "r" | "right" | "rgt" | "rt" => side = side.or(Some(Side::Right)),
                _ if w.bytes().all(|b| b.is_ascii_digit()) => {
                    // "spine.001", "arm_joint_L_3", "b_Spine01_02": the first number names the joint.
                    if number.is_none() {
                        number = w.parse().ok();
                    }
                }
                _ if NOISE.contains(&w.as_str()) => {}
                _ => stem.push_str(w),
            }
        }
        // "LeftHand" written "Lefthand" or "hand_left": handled above; "lefthand" as one word:
        for (prefix, s) in [("left", Side::Left), ("right", Side::Right)] {
            if side.is_none() && stem.len() > prefix.len() && stem.starts_with(prefix) {
                side = Some(s);
                stem = stem[prefix.len()..].to_string();
            }
        }
        NameInfo { side, stem, number }
    }
}

/// Splits at separators, lower/upper-case changes and letter/digit changes; lowercases.
fn split_words(s: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut cur = String::new();
    let mut prev: Option<char> = None;
    let chars: Vec<char> = s.chars().collect();
    for (i, &c) in chars.iter().enumerate() {
        if !c.is_alphanumeric() {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            prev = None;
            continue;
        }
        if let Some(p) = prev {
            let next_lower = chars.get(i + 1).is_some_and(|n| n.is_lowercase());
            let boundary = (p.is_lowercase() && c.is_uppercase())
                || (p.is_uppercase() && c.is_uppercase() && next_lower)
                || (p.is_ascii_digit() != c.is_ascii_digit());
            if boundary && !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
        }
        cur.extend(c.to_lowercase());
        prev = Some(c);
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// What a name stem says about the role of a joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Hips,
    Spine,
    Chest,
    Neck,
    Head,
    Shoulder,
    UpperArm,
    LowerArm,
    Hand,
    Wrist,
    UpperLeg,
    LowerLeg,
    Foot,
    /// A member of a numbered or ambiguous arm chain ("arm_joint_L_3", "LeftArm").
    Arm,
    /// A member of a numbered or ambiguous leg chain ("leg_joint_L_1", mixamo "LeftLeg").
    Leg,
    /// A member of a numbered torso chain ("torso_joint_2").
    Torso,
}

fn role_of(stem: &str) -> Option<Role> {
    Some(match stem {
        "hips" | "pelvis" | "hip" => Role::Hips,
        "spine" | "abdomen" | "belly" | "waist" | "lowerspine" => Role::Spine,
        "chest" | "upperchest" | "thorax" | "ribcage" | "spineupper" | "upperspine" => Role::Chest,
        "torso" => Role::Torso,
        "neck" => Role::Neck,
        "head" => Role::Head,
        "shoulder" | "clavicle" | "collar" | "collarbone" | "clav" => Role::Shoulder,
        "upperarm" | "uparm" | "humerus" | "armupper" => Role::UpperArm,
        "lowerarm" | "forearm" | "lowarm" | "elbow" | "armlower" => Role::LowerArm,
        "hand" | "palm" => Role::Hand,
        "wrist" => Role::Wrist,
        "upperleg" | "upleg" | "thigh" | "legupper" | "femur" => Role::UpperLeg,
        "lowerleg" | "lowleg" | "calf" | "shin" | "knee" | "leglower" | "crus" => Role::LowerLeg,
        "foot" | "ankle" => Role::Foot,
        "arm" => Role::Arm,
        "leg" => Role::Leg,
        _ => return None,
    })
}

struct Detector<'a> {
    s: &'a Skeleton,
    names: &'a [NameInfo],
    pos: &'a [Vec3],
    map: [Option<usize>; Bone::COUNT],
}

impl Detector<'_> {
    fn role(&self, j: usize) -> Option<Role> {
        role_of(&self.names[j].stem)
    }

    fn get(&self, b: Bone) -> Option<usize> {
        self.map[b.index()]
    }

    fn set(&mut self, b: Bone, j: Option<usize>) {
        if self.map[b.index()].is_none() {
            self.map[b.index()] = j;
        }
    }

    fn used(&self, j: usize) -> bool {
        self.map.contains(&Some(j))
    }

    /// Joints with this role (and side), the one highest in the hierarchy first, then by number.
    fn candidates(&self, role: Role, side: Option<Side>) -> Vec<usize> {
        let mut v: Vec<usize> = (0..self.s.len())
            .filter(|&j| self.role(j) == Some(role) && self.names[j].side == side && !self.used(j))
            .collect();
        v.sort_by_key(|&j| (self.s.depth(j), self.names[j].number.unwrap_or(0), j));
        v
    }

    fn dist(&self, a: usize, b: usize) -> f32 {
        match (self.pos.get(a), self.pos.get(b)) {
            (Some(x), Some(y)) => x.distance(*y),
            _ => 0.0,
        }
    }

    fn run(&mut self) {
        for side in [Side::Left, Side::Right] {
            self.limbs(side);
        }
        self.torso();
    }

    fn limbs(&mut self, side: Side) {
        let [shoulder, upper_arm, lower_arm, hand, upper_leg, lower_leg, foot] =
            Bone::side_bones(side);
        // Explicitly named bones first.
        let first = |d: &Detector, r: Role| d.candidates(r, Some(side)).first().copied();
        let named_hand = first(self, Role::Hand).or_else(|| first(self, Role::Wrist));
        self.set(hand, named_hand);
        let f = first(self, Role::Foot);
        self.set(foot, f);
        // Arm: walk up from the hand looking for the named bones.
        if let Some(h) = self.get(hand) {
            let up = self.ancestors(h);
            let lower = up
                .iter()
                .copied()
                .find(|&j| matches!(self.role(j), Some(Role::LowerArm)));
            self.set(lower_arm, lower);
            let from = self.get(lower_arm).unwrap_or(h);
            let up2 = self.ancestors(from);
            let upper = up2
                .iter()
                .copied()
                .find(|&j| matches!(self.role(j), Some(Role::UpperArm | Role::Arm)));
            self.set(upper_arm, upper);
            if self.get(lower_arm).is_none() {
                // "LeftArm" / "LeftForeArm" style gave no lower arm: take the joint between upper arm and hand
                // that best splits the limb.
                if let Some(u) = self.get(upper_arm) {
                    let mid = self.split_joint(u, h);
                    self.set(lower_arm, mid);
                }
            }
            if let Some(u) = self.get(upper_arm) {
                let sh = self
                    .ancestors(u)
                    .into_iter()
                    .take(2)
                    .find(|&j| self.role(j) == Some(Role::Shoulder));
                self.set(shoulder, sh);
            }
        }
        if self.get(foot).is_some() {
            let fj = self.get(foot).unwrap_or(0);
            let up = self.ancestors(fj);
            let lower = up
                .iter()
                .copied()
                .find(|&j| self.role(j) == Some(Role::LowerLeg));
            self.set(lower_leg, lower);
            let from = self.get(lower_leg).unwrap_or(fj);
            let upper = self
                .ancestors(from)
                .into_iter()
                .find(|&j| matches!(self.role(j), Some(Role::UpperLeg)));
            self.set(upper_leg, upper);
            // Mixamo: "LeftUpLeg" -> "LeftLeg" -> "LeftFoot"; "leg" chains numbered 01, 02.
            let legs: Vec<usize> = self
                .ancestors(fj)
                .into_iter()
                .filter(|&j| self.role(j) == Some(Role::Leg))
                .collect();
            match (self.get(upper_leg), self.get(lower_leg)) {
                (Some(_), None) => {
                    let l = legs.first().copied();
                    self.set(lower_leg, l);
                }
                (None, Some(_)) => {
                    let u = legs.first().copied();
                    self.set(upper_leg, u);
                }
                (None, None) if legs.len() >= 2 => {
                    // legs are nearest-first: [.., lower, upper]
                    self.set(lower_leg, Some(legs[legs.len() - 2]));
                    self.set(upper_leg, Some(legs[legs.len() - 1]));
                }
                (None, None) if legs.len() == 1 => {
                    self.set(upper_leg, Some(legs[0]));
                    let mid = self.split_joint(legs[0], fj);
                    self.set(lower_leg, mid);
                }
                _ => {}
            }
        }
        // Numbered chains ("arm_joint_L_1" .. "_3", "leg_joint_L_1" .. "_5"): order by topology.
        if self.get(hand).is_none() {
            if let Some(chain) = self.numbered_chain(Role::Arm, side) {
                let short_first = chain.len() >= 4
                    && self.dist(chain[0], chain[1]) < 0.6 * self.dist(chain[1], chain[2]);
                let c = if short_first { &chain[1..] } else { &chain[..] };
                if short_first {
                    self.set(shoulder, Some(chain[0]));
                }
                if c.len() >= 3 {
                    self.set(upper_arm, Some(c[0]));
                    self.set(lower_arm, Some(c[1]));
                    self.set(hand, Some(c[2]));
                }
            }
        }
        if self.get(foot).is_none() {
            if let Some(chain) = self.numbered_chain(Role::Leg, side) {
                if chain.len() >= 3 {
                    self.set(upper_leg, Some(chain[0]));
                    self.set(lower_leg, Some(chain[1]));
                    self.set(foot, Some(chain[2]));
                }
            }
        }
    }

    /// Joints of one role and side that form a single parent-child line, top first.
    fn numbered_chain(&self, role: Role, side: Side) -> Option<Vec<usize>> {
        let mut members: Vec<usize> = (0..self.s.len())
            .filter(|&j| {
                self.role(j) == Some(role) && self.names[j].side == Some(side) && !self.used(j)
            })
            .collect();
        members.sort_by_key(|&j| self.s.depth(j));
        let top = *members.first()?;
        let mut chain = vec![top];
        let mut cur = top;
        loop {
            let next = self
                .s
                .children(cur)
                .iter()
                .copied()
                .find(|c| members.contains(c));
            match next {
                Some(n) => {
                    chain.push(n);
                    cur = n;
                }
                None => break,
            }
        }
        Some(chain)
    }

    /// Ancestors of `j`, nearest first (not including `j`).
    fn ancestors(&self, j: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut p = self.s.parent(j);
        while let Some(i) = p {
            out.push(i);
            p = self.s.parent(i);
        }
        out
    }

    /// The joint strictly between `top` and `end` that best splits the limb (the elbow or knee).
    fn split_joint(&self, top: usize, end: usize) -> Option<usize> {
        let path = self.s.path(top, end)?;
        path.iter()
            .copied()
            .filter(|&j| j != top && j != end)
            .max_by(|&a, &b| {
                let sa = self.dist(top, a).min(self.dist(a, end));
                let sb = self.dist(top, b).min(self.dist(b, end));
                sa.total_cmp(&sb)
            })
    }

    /// The nearest common ancestor of two joints.
    fn common(&self, a: usize, b: usize) -> Option<usize> {
        let mut x = Some(a);
        while let Some(i) = x {
            if self.s.is_ancestor_or_self(i, b) {
                return Some(i);
            }
            x = self.s.parent(i);
        }
        None
    }

    fn torso(&mut self) {
        let ul = self.get(Bone::LeftUpperLeg);
        let ur = self.get(Bone::RightUpperLeg);
        let al = self
            .get(Bone::LeftShoulder)
            .or(self.get(Bone::LeftUpperArm));
        let ar = self
            .get(Bone::RightShoulder)
            .or(self.get(Bone::RightUpperArm));
        // Hips: named, else where the legs meet.
        let named_hips = self.candidates(Role::Hips, None).first().copied();
        self.set(Bone::Hips, named_hips);
        if self.get(Bone::Hips).is_none() {
            if let (Some(l), Some(r)) = (ul, ur) {
                let c = self.common(l, r);
                self.set(Bone::Hips, c);
            }
        }
        // A named "hips" that the legs do not hang from (an extra root above): keep it only when it is
        // an ancestor of the legs.
        let Some(hips) = self.get(Bone::Hips) else {
            return;
        };
        // Chest: named, else where the arms meet.
        let chest_named = self
            .candidates(Role::Chest, None)
            .into_iter()
            .find(|&c| al.is_none_or(|a| self.s.is_ancestor_or_self(c, a)));
        self.set(Bone::Chest, chest_named);
        let arms_meet = match (al, ar) {
            (Some(l), Some(r)) => self.common(l, r),
            _ => None,
        };
        if self.get(Bone::Chest).is_none() {
            if let Some(c) = arms_meet.filter(|&c| c != hips && self.s.is_ancestor_or_self(hips, c))
            {
                self.set(Bone::Chest, Some(c));
            }
        }
        // Head: named, else the end of the branch above the chest that is not an arm.
        let head_named = self
            .candidates(Role::Head, None)
            .into_iter()
            .find(|&h| self.s.is_ancestor_or_self(hips, h));
        self.set(Bone::Head, head_named);
        let top = self.get(Bone::Chest).or(arms_meet).unwrap_or(hips);
        if self.get(Bone::Head).is_none() {
            let branch = self.s.children(top).iter().copied().find(|&c| {
                ![al, ar, ul, ur]
                    .iter()
                    .flatten()
                    .any(|&limb| self.s.is_ancestor_or_self(c, limb))
                    && matches!(
                        self.role(c),
                        Some(Role::Neck | Role::Head | Role::Torso | Role::Spine) | None
                    )
            });
            if let Some(first) = branch {
                // Follow single children: neck_1 -> neck_2 (head).
                let mut chain = vec![first];
                while let [only] = self.s.children(chain[chain.len() - 1]) {
                    if self.names[*only].stem.contains("end")
                        || self.names[*only].stem.contains("top")
                    {
                        break;
                    }
                    chain.push(*only);
                    if chain.len() > 4 {
                        break;
                    }
                }
                if chain.len() >= 2 {
                    self.set(Bone::Neck, Some(chain[0]));
                    self.set(Bone::Head, Some(chain[1]));
                } else {
                    self.set(Bone::Head, Some(chain[0]));
                }
            }
        }
        let Some(head) = self.get(Bone::Head) else {
            return;
        };
        // Neck: named, else the head's parent when it lies above the chest.
        let neck_named = self.candidates(Role::Neck, None).into_iter().find(|&n| {
            n != head && self.s.is_ancestor_or_self(n, head) && self.s.is_ancestor_or_self(hips, n)
        });
        self.set(Bone::Neck, neck_named);
        if self.get(Bone::Neck).is_none() {
            if let Some(p) = self.s.parent(head) {
                if p != hips
                    && Some(p) != self.get(Bone::Chest)
                    && Some(p) != arms_meet
                    && !self.used(p)
                {
                    self.set(Bone::Neck, Some(p));
                }
            }
        }
        // Spine: named, else the first joint on the way from the hips to the chest.
        let spine_named = self
            .candidates(Role::Spine, None)
            .into_iter()
            .chain(self.candidates(Role::Torso, None))
            .find(|&sp| {
                sp != hips
                    && self.s.is_ancestor_or_self(hips, sp)
                    && self.s.is_ancestor_or_self(sp, head)
            });
        self.set(Bone::Spine, spine_named);
        if self.get(Bone::Spine).is_none() {
            let target = self.get(Bone::Chest).unwrap_or(head);
            if let Some(path) = self.s.path(hips, target) {
                if path.len() >= 3 {
                    let sp = path[1];
                    if !self.used(sp) {
                        self.set(Bone::Spine, Some(sp));
                    }
                }
            }
        }
        if self.get(Bone::Chest).is_none() {
            // Several spine joints and no chest ("Spine", "Spine1", "Spine2"): the last one the arms hang from.
            if let (Some(sp), Some(meet)) = (self.get(Bone::Spine), arms_meet) {
                if meet != sp
                    && self.s.is_ancestor_or_self(sp, meet)
                    && self.s.is_ancestor_or_self(meet, head)
                {
                    self.set(Bone::Chest, Some(meet));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::skeleton::{Joint, Trs};
    use glam::{Mat4, Quat};

    #[test]
    fn names_split_into_side_stem_and_number() {
        let p = NameInfo::parse;
        assert_eq!(
            p("mixamorig:LeftHand"),
            NameInfo {
                side: Some(Side::Left),
                stem: "hand".into(),
                number: None
            }
        );
        assert_eq!(
            p("hand.L"),
            NameInfo {
                side: Some(Side::Left),
                stem: "hand".into(),
                number: None
            }
        );
        assert_eq!(
            p("hand_r"),
            NameInfo {
                side: Some(Side::Right),
                stem: "hand".into(),
                number: None
            }
        );
        assert_eq!(p("upperarm.l").stem, "upperarm");
        assert_eq!(p("upper_arm.L").stem, "upperarm");
        assert_eq!(p("LeftUpperArm").stem, "upperarm");
        assert_eq!(
            p("arm_joint_L_3"),
            NameInfo {
                side: Some(Side::Left),
                stem: "arm".into(),
                number: Some(3)
            }
        );
        assert_eq!(
            p("J_Bip_R_LowerLeg"),
            NameInfo {
                side: Some(Side::Right),
                stem: "lowerleg".into(),
                number: None
            }
        );
        assert_eq!(
            p("Bip01 L Forearm"),
            NameInfo {
                side: Some(Side::Left),
                stem: "forearm".into(),
                number: Some(1)
            }
        );
        assert_eq!(p("spine.001").number, Some(1));
        assert_eq!(p("mixamorig:LeftHandIndex1").stem, "handindex");
        assert_eq!(p("HeadTop_End").stem, "headtopend");
        assert_eq!(
            p("b_LeftLeg01_015"),
            NameInfo {
                side: Some(Side::Left),
                stem: "leg".into(),
                number: Some(1)
            }
        );
        assert_eq!(p("Lefthand").side, Some(Side::Left));
    }

    /// A humanoid skeleton with the given names, in T-pose, 1.7 m, facing +Z.
    fn skeleton(names: &[(&str, Option<&str>, [f32; 3])]) -> (Skeleton, Vec<Vec3>) {
        let mut joints = Vec::new();
        for (name, parent, t) in names {
            let parent = parent.map(|p| {
                joints
                    .iter()
                    .position(|j: &Joint| j.name == p)
                    .expect("parent listed first")
            });
            joints.push(Joint {
                name: name.to_string(),
                parent,
                rest: Trs::new(Vec3::from(*t), Quat::IDENTITY, Vec3::ONE),
            });
        }
        let n = joints.len();
        let s = Skeleton::new(joints, (0..n).collect(), vec![Mat4::IDENTITY; n]).unwrap();
        let pos = s
            .rest_world()
            .iter()
            .map(|a| Vec3::from(a.translation))
            .collect();
        (s, pos)
    }

    fn body(
        f: impl Fn(&str, Option<Side>) -> String,
        numbered_spine: bool,
    ) -> Vec<(String, Option<String>, [f32; 3])> {
        let mut v: Vec<(String, Option<String>, [f32; 3])> = Vec::new();
        let mut add = |n: String, p: Option<String>, t: [f32; 3]| v.push((n, p, t));
        add(f("hips", None), None, [0.0, 1.0, 0.0]);
        if numbered_spine {
            add(f("spine", None), Some(f("hips", None)), [0.0, 0.1, 0.0]);
            add(f("spine1", None), Some(f("spine", None)), [0.0, 0.15, 0.0]);
            add(f("spine2", None), Some(f("spine1", None)), [0.0, 0.15, 0.0]);
        } else {
            add(f("spine", None), Some(f("hips", None)), [0.0, 0.15, 0.0]);
            add(f("chest", None), Some(f("spine", None)), [0.0, 0.2, 0.0]);
        }
        let chest = if numbered_spine {
            f("spine2", None)
        } else {
            f("chest", None)
        };
        add(f("neck", None), Some(chest.clone()), [0.0, 0.15, 0.0]);
        add(f("head", None), Some(f("neck", None)), [0.0, 0.1, 0.0]);
        for (side, sx) in [(Side::Left, 1.0), (Side::Right, -1.0)] {
            let s = Some(side);
            add(f("shoulder", s), Some(chest.clone()), [0.05 * sx, 0.1, 0.0]);
            add(
                f("upperarm", s),
                Some(f("shoulder", s)),
                [0.12 * sx, 0.0, 0.0],
            );
            add(
                f("lowerarm", s),
                Some(f("upperarm", s)),
                [0.28 * sx, 0.0, 0.0],
            );
            add(f("hand", s), Some(f("lowerarm", s)), [0.25 * sx, 0.0, 0.0]);
            add(
                f("upperleg", s),
                Some(f("hips", None)),
                [0.1 * sx, -0.05, 0.0],
            );
            add(f("lowerleg", s), Some(f("upperleg", s)), [0.0, -0.45, 0.0]);
            add(f("foot", s), Some(f("lowerleg", s)), [0.0, -0.42, 0.0]);
        }
        v
    }

    fn detect_with(
        f: impl Fn(&str, Option<Side>) -> String,
        numbered_spine: bool,
    ) -> (HumanoidMap, Skeleton) {
        let b = body(&f, numbered_spine);
        let refs: Vec<(&str, Option<&str>, [f32; 3])> = b
            .iter()
            .map(|(n, p, t)| (n.as_str(), p.as_deref(), *t))
            .collect();
        let (s, pos) = skeleton(&refs);
        let m = HumanoidMap::detect(&s, &pos, &[])
            .unwrap_or_else(|e| panic!("{e}: {:?}", refs.iter().map(|r| r.0).collect::<Vec<_>>()));
        (m, s)
    }

    fn assert_full(m: &HumanoidMap, s: &Skeleton, expect: impl Fn(&str, Option<Side>) -> String) {
        let generic = |b: Bone| -> (&'static str, Option<Side>) {
            match b {
                Bone::Hips => ("hips", None),
                Bone::Spine => ("spine", None),
                Bone::Chest => ("chest", None),
                Bone::Neck => ("neck", None),
                Bone::Head => ("head", None),
                Bone::LeftShoulder => ("shoulder", Some(Side::Left)),
                Bone::LeftUpperArm => ("upperarm", Some(Side::Left)),
                Bone::LeftLowerArm => ("lowerarm", Some(Side::Left)),
                Bone::LeftHand => ("hand", Some(Side::Left)),
                Bone::RightShoulder => ("shoulder", Some(Side::Right)),
                Bone::RightUpperArm => ("upperarm", Some(Side::Right)),
                Bone::RightLowerArm => ("lowerarm", Some(Side::Right)),
                Bone::RightHand => ("hand", Some(Side::Right)),
                Bone::LeftUpperLeg => ("upperleg", Some(Side::Left)),
                Bone::LeftLowerLeg => ("lowerleg", Some(Side::Left)),
                Bone::LeftFoot => ("foot", Some(Side::Left)),
                Bone::RightUpperLeg => ("upperleg", Some(Side::Right)),
                Bone::RightLowerLeg => ("lowerleg", Some(Side::Right)),
                Bone::RightFoot => ("foot", Some(Side::Right)),
            }
        };
        for b in Bone::ALL {
            let (g, side) = generic(b);
            let want = expect(g, side);
            let got = m.get(b).map(|j| s.joint(j).name.clone());
            assert_eq!(got.as_deref(), Some(want.as_str()), "{b}");
        }
    }

    fn side_word(side: Option<Side>, l: &str, r: &str) -> String {
        match side {
            Some(Side::Left) => l.to_string(),
            Some(Side::Right) => r.to_string(),
            None => String::new(),
        }
    }

    #[test]
    fn detects_mixamo_names() {
        let f = |g: &str, side: Option<Side>| {
            let base = match g {
                "hips" => "Hips",
                "spine" => "Spine",
                "spine1" => "Spine1",
                "spine2" => "Spine2",
                "neck" => "Neck",
                "head" => "Head",
                "shoulder" => "Shoulder",
                "upperarm" => "Arm",
                "lowerarm" => "ForeArm",
                "hand" => "Hand",
                "upperleg" => "UpLeg",
                "lowerleg" => "Leg",
                "foot" => "Foot",
                "chest" => "Spine2",
                _ => unreachable!(),
            };
            format!("mixamorig:{}{}", side_word(side, "Left", "Right"), base)
        };
        let (m, s) = detect_with(f, true);
        assert_full(&m, &s, f);
    }

    #[test]
    fn detects_blender_unity_unreal_names() {
        let blender = |g: &str, side: Option<Side>| {
            let base = match g {
                "upperarm" => "upper_arm",
                "lowerarm" => "forearm",
                "upperleg" => "thigh",
                "lowerleg" => "shin",
                other => other,
            };
            format!("{base}{}", side_word(side, ".L", ".R"))
        };
        let (m, s) = detect_with(blender, false);
        assert_full(&m, &s, blender);
        let unity = |g: &str, side: Option<Side>| {
            let base = match g {
                "upperarm" => "UpperArm",
                "lowerarm" => "LowerArm",
                "upperleg" => "UpperLeg",
                "lowerleg" => "LowerLeg",
                "upperchest" => "UpperChest",
                other => {
                    let mut c = other.chars();
                    let first = c.next().map(|x| x.to_ascii_uppercase()).unwrap_or('X');
                    return format!("{}{first}{}", side_word(side, "Left", "Right"), c.as_str());
                }
            };
            format!("{}{base}", side_word(side, "Left", "Right"))
        };
        let (m, s) = detect_with(unity, false);
        assert_full(&m, &s, unity);
        let unreal = |g: &str, side: Option<Side>| {
            let base = match g {
                "hips" => "pelvis",
                "spine" => "spine_01",
                "chest" => "spine_03",
                "shoulder" => "clavicle",
                "upperleg" => "thigh",
                "lowerleg" => "calf",
                other => other,
            };
            format!("{base}{}", side_word(side, "_l", "_r"))
        };
        let (m, s) = detect_with(unreal, false);
        assert_full(&m, &s, unreal);
    }

    #[test]
    fn detects_vrm_and_biped_names() {
        let vrm = |g: &str, side: Option<Side>| {
            let base = match g {
                "hips" => "Hips",
                "spine" => "Spine",
                "chest" => "UpperChest",
                "neck" => "Neck",
                "head" => "Head",
                "shoulder" => "Shoulder",
                "upperarm" => "UpperArm",
                "lowerarm" => "LowerArm",
                "hand" => "Hand",
                "upperleg" => "UpperLeg",
                "lowerleg" => "LowerLeg",
                _ => "Foot",
            };
            format!(
                "J_Bip_{}_{base}",
                side_word(side, "L", "R").chars().next().unwrap_or('C')
            )
        };
        let (m, s) = detect_with(vrm, false);
        assert_full(&m, &s, vrm);
        let biped = |g: &str, side: Option<Side>| {
            let base = match g {
                "hips" => "Pelvis",
                "spine" => "Spine",
                "chest" => "Spine2",
                "neck" => "Neck",
                "head" => "Head",
                "shoulder" => "Clavicle",
                "upperarm" => "UpperArm",
                "lowerarm" => "Forearm",
                "hand" => "Hand",
                "upperleg" => "Thigh",
                "lowerleg" => "Calf",
                _ => "Foot",
            };
            match side {
                None => format!("Bip01 {base}"),
                Some(_) => format!("Bip01 {} {base}", side_word(side, "L", "R")),
            }
        };
        let (m, s) = detect_with(biped, false);
        assert_full(&m, &s, biped);
    }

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
        let refs: Vec<(&str, Option<&str>, [f32; 3])> = b
            .iter()
            .map(|(n, p, t)| (n.as_str(), p.as_deref(), *t))
            .collect();
        let (s, pos) = skeleton(&refs);
        let m = HumanoidMap::detect(&s, &pos, &[(Bone::Neck, "chest".into())]).unwrap_err();
        // The neck overridden to the chest joint: the chest is then missing its place in the chain.
        assert!(
            matches!(m, MapError::NotBelow { .. } | MapError::Shared { .. }),
            "{m}"
        );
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
    fn a_skeleton_lying_down_is_refused() {
        let f = |g: &str, side: Option<Side>| format!("{g}{}", side_word(side, "_l", "_r"));
        let b = body(f, false);
        let refs: Vec<(&str, Option<&str>, [f32; 3])> = b
            .iter()
            .map(|(n, p, t)| (n.as_str(), p.as_deref(), *t))
            .collect();
        let (s, pos) = skeleton(&refs);
        // Swap Y and Z: head along +Z from the hips.
        let lying: Vec<Vec3> = pos.iter().map(|p| Vec3::new(p.x, p.z, p.y)).collect();
        let err = HumanoidMap::detect(&s, &lying, &[]).unwrap_err();
        assert!(err.to_string().contains("upright"), "{err}");
    }
}
