//! Humanoid bones from the skeleton's shape alone, for rigs whose joint names say nothing
//! (`Bone.003`, `joint_7`, no names at all): two mirror-image limb pairs (the legs' branch above
//! the arms' branch), a head branch on the far side of the hips from the feet, each chain split
//! into upper, lower and end bones by its rest geometry, and left / right from the side of the
//! body a limb lies on in the rig's facing frame (feet → toes, else the knees' bend, else the
//! elbows', else the file's +Z). Any units, any axis up. Must not touch: names, files.

use glam::Vec3;

use super::{Bone, Joints, Side, OPPOSITE_COS};
use crate::core::skeleton::Skeleton;

/// Largest difference of the two reaches of a mirror pair, relative to the longer.
const PAIR_REACH: f32 = 0.1;
/// Largest distance between one limb's joints mirrored and the other limb's joints (and between
/// the branch joint and the mirror plane), relative to the reach.
const PAIR_MIRROR: f32 = 0.15;
/// Cosine above which the legs' and the arms' mirror planes count as one sagittal plane.
const SAME_PLANE_COS: f32 = 0.9;
/// A leg segment whose forward (or backward) part is at least this fraction of its length is
/// the foot: the joint it starts from is the ankle.
const FOOT_FORWARD: f32 = 0.35;
/// A first segment shorter than this fraction of the next is a shoulder (clavicle) or a
/// pelvis-side joint, not the upper bone.
const SHORT_FIRST_ARM: f32 = 0.6;
const SHORT_FIRST_LEG: f32 = 0.35;
/// A last head-branch segment longer than this fraction of the stature ends at the top of the
/// head (an end joint), so the head is the joint before it.
const HEAD_END: f32 = 0.08;
/// Forearm / upper-arm length ratios a hand joint with fingers may give.
const FINGER_HAND_RATIO: (f32, f32) = (0.55, 1.6);
/// Bends under this fraction of the limb's length are no bend.
const NO_BEND: f32 = 0.01;

/// Two sibling limbs that mirror each other.
struct Pair {
    /// The joint both hang from.
    branch: usize,
    /// Each limb from the branch's child down to its extremity (the joint farthest from the
    /// branch).
    chains: [Vec<usize>; 2],
    reach: f32,
    /// Unit normal of the mirror plane, pointing to chain 0's side.
    normal: Vec3,
    /// Midpoint of the two extremities (on the mirror plane).
    mid: Vec3,
}

/// The humanoid bones found from topology and rest positions (`pos`, one per joint), or `None`
/// when the skeleton has no two mirror pairs and a head branch arranged like a standing body.
pub(super) fn find(s: &Skeleton, pos: &[Vec3]) -> Option<Joints> {
    let n = s.len();
    if pos.len() < n || pos.iter().any(|p| !p.is_finite()) {
        return None;
    }
    let far = farthest_below(s, pos);
    let pairs = mirror_pairs(s, pos, &far);
    let body = best_body(s, pos, &far, &pairs)?;
    body.joints(s, pos, &far)
}

/// The two sides swapped: every left bone's joint plays the right bone, and the other way.
pub(super) fn mirrored(joints: &Joints) -> Joints {
    let mut out = *joints;
    for (l, r) in Bone::side_bones(Side::Left)
        .into_iter()
        .zip(Bone::side_bones(Side::Right))
    {
        out[l.index()] = joints[r.index()];
        out[r.index()] = joints[l.index()];
    }
    out
}

/// Per joint `c`: the joint of `c`'s subtree (itself included) farthest from `c`'s parent, and
/// that distance (0 for a root). One walk up from every joint: O(joints × depth).
fn farthest_below(s: &Skeleton, pos: &[Vec3]) -> Vec<(usize, f32)> {
    let n = s.len();
    let mut far: Vec<(usize, f32)> = (0..n)
        .map(|c| (c, s.parent(c).map_or(0.0, |p| pos[c].distance(pos[p]))))
        .collect();
    for k in 0..n {
        let mut cur = k;
        while let Some(p) = s.parent(cur) {
            let d = pos[k].distance(pos[p]);
            if d > far[cur].1 {
                far[cur] = (k, d);
            }
            cur = p;
        }
    }
    far
}

fn mirror_pairs(s: &Skeleton, pos: &[Vec3], far: &[(usize, f32)]) -> Vec<Pair> {
    let mut out = Vec::new();
    for b in 0..s.len() {
        let cs = s.children(b);
        for (i, &c0) in cs.iter().enumerate() {
            for &c1 in &cs[i + 1..] {
                if let Some(p) = pair(s, pos, far, b, [c0, c1]) {
                    out.push(p);
                }
            }
        }
    }
    out
}

/// `c[0]` and `c[1]` (children of `b`) as a mirror pair, if they are one.
fn pair(s: &Skeleton, pos: &[Vec3], far: &[(usize, f32)], b: usize, c: [usize; 2]) -> Option<Pair> {
    let (e0, r0) = far[c[0]];
    let (e1, r1) = far[c[1]];
    let reach = r0.max(r1);
    if r0.min(r1) <= 0.0 || (r0 - r1).abs() > PAIR_REACH * reach {
        return None;
    }
    let lateral = pos[e0] - pos[e1];
    if lateral.length() < 0.05 * reach {
        return None;
    }
    let normal = lateral.try_normalize()?;
    let mid = 0.5 * (pos[e0] + pos[e1]);
    let chains = [s.path(c[0], e0)?, s.path(c[1], e1)?];
    if chains[0].len() != chains[1].len() {
        return None;
    }
    let reflect = |p: Vec3| p - 2.0 * (p - mid).dot(normal) * normal;
    let tolerance = PAIR_MIRROR * reach;
    let mirrors = chains[0]
        .iter()
        .zip(&chains[1])
        .all(|(&a, &b)| reflect(pos[a]).distance(pos[b]) <= tolerance);
    if !mirrors || (pos[b] - mid).dot(normal).abs() > tolerance {
        return None;
    }
    Some(Pair {
        branch: b,
        chains,
        reach,
        normal,
        mid,
    })
}

/// The legs, the arms and the head branch that make the most of the skeleton a standing body.
struct Body<'a> {
    legs: &'a Pair,
    arms: &'a Pair,
    /// The child of the arms' branch that leads to the head.
    head: usize,
}

fn best_body<'a>(
    s: &Skeleton,
    pos: &[Vec3],
    far: &[(usize, f32)],
    pairs: &'a [Pair],
) -> Option<Body<'a>> {
    let mut best: Option<(f32, Body<'a>)> = None;
    for legs in pairs {
        let hips = pos[legs.branch];
        let Some(down) = (legs.mid - hips).try_normalize() else {
            continue;
        };
        for arms in pairs {
            let starts = |p: &Pair| [p.chains[0][0], p.chains[1][0]];
            let arm_starts = starts(arms);
            let leg_starts = starts(legs);
            let fits = !std::ptr::eq(legs, arms)
                && s.is_ancestor_or_self(legs.branch, arms.branch)
                && !leg_starts
                    .iter()
                    .any(|&l| s.is_ancestor_or_self(l, arms.branch))
                && !arm_starts.iter().any(|a| leg_starts.contains(a))
                && legs.normal.dot(arms.normal).abs() >= SAME_PLANE_COS
                && (arms.mid - legs.mid).dot(legs.normal).abs() <= PAIR_MIRROR * legs.reach;
            if !fits {
                continue;
            }
            for &h in s.children(arms.branch) {
                if arm_starts.contains(&h) || leg_starts.contains(&h) {
                    continue;
                }
                let (top, reach) = far[h];
                let Some(up) = (pos[top] - hips).try_normalize() else {
                    continue;
                };
                if up.dot(down) > OPPOSITE_COS {
                    continue;
                }
                let score = legs.reach + arms.reach + reach;
                if best.as_ref().is_none_or(|(b, _)| score > *b) {
                    best = Some((
                        score,
                        Body {
                            legs,
                            arms,
                            head: h,
                        },
                    ));
                }
            }
        }
    }
    best.map(|(_, b)| b)
}

/// Upper, lower and end joints of a limb, and an arm's shoulder (clavicle) when it has one.
struct Limb {
    shoulder: Option<usize>,
    upper: usize,
    lower: usize,
    end: usize,
}

impl Body<'_> {
    fn joints(&self, s: &Skeleton, pos: &[Vec3], far: &[(usize, f32)]) -> Option<Joints> {
        let hips_j = self.legs.branch;
        let hips = pos[hips_j];
        let feet = self.legs.mid;
        let top = pos[far[self.head].0];
        let lateral = self.legs.normal;
        let rough_up = (top - hips).try_normalize()? - (feet - hips).try_normalize()?;
        let up = (rough_up - rough_up.dot(lateral) * lateral).try_normalize()?;
        // The horizontal axis across the lateral one: forward up to its sign.
        let across = up.cross(lateral).try_normalize()?;

        let mut legs = Vec::with_capacity(2);
        let mut toes = 0.0;
        for chain in &self.legs.chains {
            let (limb, foot) = leg(pos, chain, across)?;
            toes += foot.unwrap_or(0.0);
            legs.push(limb);
        }
        let mut arms = Vec::with_capacity(2);
        for chain in &self.arms.chains {
            arms.push(arm(s, pos, chain)?);
        }
        // Facing: toes point forward; else knees bend forward; else elbows bend back; else +Z
        // (or -Y, the way Z-up files face) as far as it lies along the axis.
        let bend = |limbs: &[Limb]| -> f32 {
            limbs
                .iter()
                .map(|l| bend_along(pos, l, across))
                .sum::<f32>()
        };
        let sign = if toes != 0.0 {
            toes.signum()
        } else if bend(&legs) != 0.0 {
            bend(&legs).signum()
        } else if bend(&arms) != 0.0 {
            -bend(&arms).signum()
        } else if Vec3::Z.dot(across).abs() > 0.5 {
            Vec3::Z.dot(across).signum()
        } else if Vec3::NEG_Y.dot(across).abs() > 0.5 {
            Vec3::NEG_Y.dot(across).signum()
        } else {
            1.0
        };
        let forward = sign * across;
        let left = up.cross(forward);

        let mut j: Joints = [None; Bone::COUNT];
        let mut put = |b: Bone, joint: Option<usize>| j[b.index()] = joint;
        for (pair, limbs, is_arm) in [(self.legs, &legs, false), (self.arms, &arms, true)] {
            let chain0_left = pair.normal.dot(left) > 0.0;
            for (k, limb) in limbs.iter().enumerate() {
                let side = if (k == 0) == chain0_left {
                    Side::Left
                } else {
                    Side::Right
                };
                let [shoulder, upper_arm, lower_arm, hand, upper_leg, lower_leg, foot] =
                    Bone::side_bones(side);
                let (first, upper, lower, end) = if is_arm {
                    (Some(shoulder), upper_arm, lower_arm, hand)
                } else {
                    (None, upper_leg, lower_leg, foot)
                };
                if let Some(f) = first {
                    put(f, limb.shoulder);
                }
                put(upper, Some(limb.upper));
                put(lower, Some(limb.lower));
                put(end, Some(limb.end));
            }
        }
        put(Bone::Hips, Some(hips_j));
        let chest = self.arms.branch;
        if chest != hips_j {
            put(Bone::Chest, Some(chest));
            let spine = s.path(hips_j, chest)?;
            if spine.len() >= 3 {
                put(Bone::Spine, Some(spine[1]));
            }
        }
        let head_chain = s.path(self.head, far[self.head].0)?;
        let stature = (top - feet).dot(up).abs();
        let last = head_chain.len() - 1;
        let head = if last >= 1
            && pos[head_chain[last]].distance(pos[head_chain[last - 1]]) > HEAD_END * stature
        {
            head_chain[last - 1]
        } else {
            head_chain[last]
        };
        put(Bone::Head, Some(head));
        if head_chain[0] != head {
            put(Bone::Neck, Some(head_chain[0]));
        }
        Some(j)
    }
}

/// How far the middle joint of a limb sits off the line from its upper to its end joint, along
/// `axis` (0 under [`NO_BEND`] of the limb's length).
fn bend_along(pos: &[Vec3], l: &Limb, axis: Vec3) -> f32 {
    let (a, m, c) = (pos[l.upper], pos[l.lower], pos[l.end]);
    let Some(line) = (c - a).try_normalize() else {
        return 0.0;
    };
    let off = (m - a) - (m - a).dot(line) * line;
    let b = off.dot(axis);
    if b.abs() < NO_BEND * a.distance(c) {
        0.0
    } else {
        b
    }
}

fn seg(pos: &[Vec3], c: &[usize], i: usize) -> f32 {
    pos[c[i]].distance(pos[c[i + 1]])
}

/// The joint strictly inside `c` (a path from `c[0]` to its last joint) that best splits it: the
/// elbow or knee.
fn split(pos: &[Vec3], c: &[usize]) -> Option<usize> {
    let (top, end) = (pos[c[0]], pos[*c.last()?]);
    c.get(1..c.len().saturating_sub(1))?
        .iter()
        .copied()
        .max_by(|&a, &b| {
            let score = |j: usize| top.distance(pos[j]).min(pos[j].distance(end));
            score(a).total_cmp(&score(b))
        })
}

/// A leg chain: upper leg, knee, ankle (the joint the foot segment starts from, when a segment
/// points along `across`; else the chain's end), and the foot's forward component (unit length).
fn leg(pos: &[Vec3], chain: &[usize], across: Vec3) -> Option<(Limb, Option<f32>)> {
    let c = if chain.len() >= 4 && seg(pos, chain, 0) < SHORT_FIRST_LEG * seg(pos, chain, 1) {
        &chain[1..]
    } else {
        chain
    };
    if c.len() < 3 {
        return None;
    }
    let mut ankle = c.len() - 1;
    let mut foot = None;
    for i in 2..c.len() - 1 {
        let v = pos[c[i + 1]] - pos[c[i]];
        let len = v.length();
        if len > 0.0 && v.dot(across).abs() >= FOOT_FORWARD * len {
            ankle = i;
            foot = Some(v.dot(across) / len);
            break;
        }
    }
    let knee = split(pos, &c[..=ankle])?;
    Some((
        Limb {
            shoulder: None,
            upper: c[0],
            lower: knee,
            end: c[ankle],
        },
        foot,
    ))
}

/// An arm chain: shoulder (a short first segment), upper arm, elbow and hand. The hand is the
/// first joint where fingers branch off (at a plausible forearm length), else the joint that
/// makes the forearm as long as the upper arm.
fn arm(s: &Skeleton, pos: &[Vec3], chain: &[usize]) -> Option<Limb> {
    let (shoulder, c) =
        if chain.len() >= 4 && seg(pos, chain, 0) < SHORT_FIRST_ARM * seg(pos, chain, 1) {
            (Some(chain[0]), &chain[1..])
        } else {
            (None, chain)
        };
    if c.len() < 3 {
        return None;
    }
    let ratio = |i: usize| -> Option<(usize, f32)> {
        let elbow = split(pos, &c[..=i])?;
        let upper = pos[c[0]].distance(pos[elbow]);
        (upper > 0.0).then(|| (elbow, pos[elbow].distance(pos[c[i]]) / upper))
    };
    let fingers = (2..c.len()).find(|&i| {
        s.children(c[i]).len() >= 2
            && ratio(i).is_some_and(|(_, r)| r >= FINGER_HAND_RATIO.0 && r <= FINGER_HAND_RATIO.1)
    });
    let hand = match fingers {
        Some(i) => i,
        None => {
            (2..c.len())
                .filter_map(|i| ratio(i).map(|(_, r)| (i, (r - 1.0).abs())))
                .min_by(|a, b| a.1.total_cmp(&b.1))?
                .0
        }
    };
    let (elbow, _) = ratio(hand)?;
    Some(Limb {
        shoulder,
        upper: c[0],
        lower: elbow,
        end: c[hand],
    })
}

#[cfg(test)]
mod tests {
    use super::super::test_bodies::{body, skeleton, skeleton_of};
    use super::super::HumanoidMap;
    use super::*;
    use glam::Quat;

    fn unnamed(rotate: Quat, scale: f32) -> (Skeleton, Vec<Vec3>, Vec<String>) {
        let b = body(|g, side| format!("{g}{}", side_word(side)), false);
        let names: Vec<String> = b.iter().map(|(n, _, _)| n.clone()).collect();
        // Names replaced by their index: nothing left to read.
        let refs: Vec<(String, Option<String>, [f32; 3])> = b
            .iter()
            .map(|(n, p, t)| {
                let idx = |x: &str| names.iter().position(|m| m == x).unwrap_or(0);
                (
                    format!("Bone.{:03}", idx(n)),
                    p.as_ref().map(|p| format!("Bone.{:03}", idx(p))),
                    *t,
                )
            })
            .collect();
        let (s, pos) = skeleton_of(&refs);
        let pos = pos.iter().map(|p| rotate * (*p * scale)).collect();
        (s, pos, names)
    }

    fn side_word(side: Option<Side>) -> &'static str {
        match side {
            Some(Side::Left) => "_l",
            Some(Side::Right) => "_r",
            None => "",
        }
    }

    fn expected(bone: Bone) -> &'static str {
        match bone {
            Bone::Hips => "hips",
            Bone::Spine => "spine",
            Bone::Chest => "chest",
            Bone::Neck => "neck",
            Bone::Head => "head",
            Bone::LeftShoulder => "shoulder_l",
            Bone::LeftUpperArm => "upperarm_l",
            Bone::LeftLowerArm => "lowerarm_l",
            Bone::LeftHand => "hand_l",
            Bone::RightShoulder => "shoulder_r",
            Bone::RightUpperArm => "upperarm_r",
            Bone::RightLowerArm => "lowerarm_r",
            Bone::RightHand => "hand_r",
            Bone::LeftUpperLeg => "upperleg_l",
            Bone::LeftLowerLeg => "lowerleg_l",
            Bone::LeftFoot => "foot_l",
            Bone::RightUpperLeg => "upperleg_r",
            Bone::RightLowerLeg => "lowerleg_r",
            Bone::RightFoot => "foot_r",
        }
    }

    #[test]
    fn an_unnamed_body_maps_by_shape_in_any_orientation_and_units() {
        // The test body faces +Z (left on +X) with straight limbs: the facing comes from +Z.
        for (rotate, scale, up) in [
            (Quat::IDENTITY, 1.0, super::super::Axis::PosY),
            (
                Quat::from_rotation_x(90f32.to_radians()),
                100.0,
                super::super::Axis::PosZ,
            ),
            (
                Quat::from_rotation_z(90f32.to_radians()),
                0.01,
                super::super::Axis::NegX,
            ),
        ] {
            let (s, pos, names) = unnamed(rotate, scale);
            let m = HumanoidMap::detect(&s, &pos, &[]).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(m.up(), up);
            for b in Bone::ALL {
                let j = m.get(b).unwrap_or_else(|| panic!("{b} not found"));
                let got = s
                    .joint(j)
                    .name
                    .trim_start_matches("Bone.")
                    .parse::<usize>()
                    .unwrap();
                assert_eq!(names[got], expected(b), "{b} (up {up:?})");
                assert_eq!(m.found(b), Some(super::super::Found::Shape));
            }
        }
    }

    #[test]
    fn the_toes_say_which_way_the_body_faces() {
        // Toes pointing to -Z: the body faces -Z, so its left is on -X.
        let (s, mut pos, names) = unnamed(Quat::IDENTITY, 1.0);
        let mut joints: Vec<crate::core::skeleton::Joint> = s.joints().to_vec();
        for (i, side) in [("foot_l", 1.0), ("foot_r", -1.0)] {
            let foot = names.iter().position(|n| n == i).unwrap();
            joints.push(crate::core::skeleton::Joint {
                name: format!("Bone.{:03}", joints.len()),
                parent: Some(foot),
                rest: crate::core::skeleton::Trs::new(
                    Vec3::new(0.0, -0.06, -0.12),
                    Quat::IDENTITY,
                    Vec3::ONE,
                ),
            });
            pos.push(pos[foot] + Vec3::new(0.0 * side, -0.06, -0.12));
        }
        let n = joints.len();
        let s = Skeleton::new(joints, (0..n).collect(), vec![glam::Mat4::IDENTITY; n]).unwrap();
        let m = HumanoidMap::detect(&s, &pos, &[]).unwrap();
        let left_hand = pos[m.required(Bone::LeftHand)];
        assert!(left_hand.x < 0.0, "{left_hand:?}");
        let left_foot = m.required(Bone::LeftFoot);
        assert_eq!(names[left_foot], "foot_r");
    }

    #[test]
    fn without_toes_the_knees_say_which_way_the_body_faces_and_then_the_elbows() {
        // Knees bent towards -Z: the body faces -Z, its left is on -X.
        let (s, mut pos, names) = unnamed(Quat::IDENTITY, 1.0);
        let at = |n: &str| names.iter().position(|m| m == n).unwrap();
        for knee in ["lowerleg_l", "lowerleg_r"] {
            pos[at(knee)].z -= 0.05;
        }
        let m = HumanoidMap::detect(&s, &pos, &[]).unwrap();
        assert_eq!(names[m.required(Bone::LeftUpperLeg)], "upperleg_r");
        assert_eq!(names[m.required(Bone::LeftHand)], "hand_r");
        // Straight legs, elbows bent towards -Z (back): the body faces +Z.
        let (s, mut pos, names) = unnamed(Quat::IDENTITY, 1.0);
        for elbow in ["lowerarm_l", "lowerarm_r"] {
            pos[at(elbow)].z -= 0.05;
        }
        let m = HumanoidMap::detect(&s, &pos, &[]).unwrap();
        assert_eq!(names[m.required(Bone::LeftHand)], "hand_l");
        // Elbows bent towards +Z: it faces -Z.
        for elbow in ["lowerarm_l", "lowerarm_r"] {
            pos[at(elbow)].z += 0.1;
        }
        let m = HumanoidMap::detect(&s, &pos, &[]).unwrap();
        assert_eq!(names[m.required(Bone::LeftHand)], "hand_r");
    }

    #[test]
    fn a_four_legged_body_is_not_a_humanoid() {
        // Hind legs at the hips, front legs at the chest, the head ahead: every leg points down.
        let (s, pos) = skeleton(&[
            ("a", None, [0.0, 0.6, -0.4]),
            ("b", Some("a"), [0.0, 0.0, 0.4]),
            ("c", Some("b"), [0.0, 0.0, 0.4]),
            ("d", Some("c"), [0.0, 0.2, 0.2]),
            ("e", Some("d"), [0.0, 0.05, 0.1]),
            ("f", Some("c"), [0.1, -0.1, 0.0]),
            ("g", Some("f"), [0.0, -0.25, 0.0]),
            ("g2", Some("g"), [0.0, -0.25, 0.0]),
            ("h", Some("c"), [-0.1, -0.1, 0.0]),
            ("i", Some("h"), [0.0, -0.25, 0.0]),
            ("i2", Some("i"), [0.0, -0.25, 0.0]),
            ("j", Some("a"), [0.1, -0.1, 0.0]),
            ("k", Some("j"), [0.0, -0.25, 0.0]),
            ("k2", Some("k"), [0.0, -0.25, 0.0]),
            ("l", Some("a"), [-0.1, -0.1, 0.0]),
            ("m", Some("l"), [0.0, -0.25, 0.0]),
            ("m2", Some("m"), [0.0, -0.25, 0.0]),
        ]);
        assert!(find(&s, &pos).is_none());
        let err = HumanoidMap::detect(&s, &pos, &[]).unwrap_err();
        assert!(err.to_string().contains("hips"), "{err}");
    }
}
