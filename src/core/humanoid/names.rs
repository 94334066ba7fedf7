//! Humanoid bones from joint names: names split into words, side words and numbers; role words
//! of the common conventions (Mixamo, Blender/Rigify, Unity/VRM, Unreal, 3ds Max biped, KayKit)
//! and numbered chains ordered by topology. Must not touch: the shape-only mapping (`shape`),
//! files.

use glam::Vec3;

use super::{Bone, Joints, Side};
use crate::core::skeleton::Skeleton;

/// Joints per bone found from names, starting from `fixed` (overrides), which are kept.
pub(super) fn detect(skeleton: &Skeleton, world_rest: &[Vec3], fixed: &Joints) -> Joints {
    let names: Vec<NameInfo> = skeleton
        .joints()
        .iter()
        .map(|j| NameInfo::parse(&j.name))
        .collect();
    let mut d = Detector {
        s: skeleton,
        names: &names,
        pos: world_rest,
        map: *fixed,
    };
    d.run();
    d.map
}

/// True when a joint name itself says the bone: a role word of that bone, on the bone's side
/// (`LeftArm` says upper arm; a numbered `arm_joint_L_2` says only "arm", found by topology).
pub(super) fn says(bone: Bone, joint_name: &str) -> bool {
    let n = NameInfo::parse(joint_name);
    let Some(role) = role_of(&n.stem) else {
        return false;
    };
    let side_of = |b: Bone| {
        if Bone::side_bones(Side::Left).contains(&b) {
            Some(Side::Left)
        } else if Bone::side_bones(Side::Right).contains(&b) {
            Some(Side::Right)
        } else {
            None
        }
    };
    if n.side != side_of(bone) {
        return false;
    }
    let plain = n.number.is_none();
    match bone {
        Bone::Hips => role == Role::Hips,
        Bone::Spine => role == Role::Spine,
        Bone::Chest => role == Role::Chest,
        Bone::Neck => role == Role::Neck,
        Bone::Head => role == Role::Head,
        Bone::LeftShoulder | Bone::RightShoulder => role == Role::Shoulder,
        Bone::LeftUpperArm | Bone::RightUpperArm => {
            role == Role::UpperArm || (role == Role::Arm && plain)
        }
        Bone::LeftLowerArm | Bone::RightLowerArm => role == Role::LowerArm,
        Bone::LeftHand | Bone::RightHand => matches!(role, Role::Hand | Role::Wrist),
        Bone::LeftUpperLeg | Bone::RightUpperLeg => {
            role == Role::UpperLeg || (role == Role::Leg && plain)
        }
        Bone::LeftLowerLeg | Bone::RightLowerLeg => {
            role == Role::LowerLeg || (role == Role::Leg && plain)
        }
        Bone::LeftFoot | Bone::RightFoot => role == Role::Foot,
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
    use super::super::test_bodies::{assert_full, detect_with, side_word};
    use super::*;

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
    fn names_say_their_bones_and_numbered_chains_do_not() {
        assert!(says(Bone::LeftHand, "mixamorig:LeftHand"));
        assert!(says(Bone::LeftUpperArm, "mixamorig:LeftArm"));
        assert!(says(Bone::RightLowerLeg, "mixamorig:RightLeg"));
        assert!(says(Bone::LeftHand, "wrist.l"));
        assert!(!says(Bone::RightHand, "hand.L"), "wrong side");
        assert!(!says(Bone::LeftHand, "arm_joint_L_3"));
        assert!(!says(Bone::Head, "neck_joint_2"));
        assert!(!says(Bone::Hips, "Bone.000"));
        assert!(!says(Bone::Hips, "node3"));
    }
}
