//! Humanoid skeletons built in code for the map's unit tests (names chosen per test). Test-only;
//! must not be used by the map itself.

use glam::{Mat4, Quat, Vec3};

use super::{Bone, HumanoidMap, Side};
use crate::core::skeleton::{Joint, Skeleton, Trs};

/// [`skeleton`] of owned rows, as [`body`] gives them.
pub(crate) fn skeleton_of(rows: &[(String, Option<String>, [f32; 3])]) -> (Skeleton, Vec<Vec3>) {
    let refs: Vec<(&str, Option<&str>, [f32; 3])> = rows
        .iter()
        .map(|(n, p, t)| (n.as_str(), p.as_deref(), *t))
        .collect();
    skeleton(&refs)
}

/// A humanoid skeleton with the given names, in T-pose, 1.7 m, facing +Z.
pub(crate) fn skeleton(names: &[(&str, Option<&str>, [f32; 3])]) -> (Skeleton, Vec<Vec3>) {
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

pub(crate) fn body(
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

pub(crate) fn detect_with(
    f: impl Fn(&str, Option<Side>) -> String,
    numbered_spine: bool,
) -> (HumanoidMap, Skeleton) {
    let b = body(&f, numbered_spine);
    let (s, pos) = skeleton_of(&b);
    let m = HumanoidMap::detect(&s, &pos, &[])
        .unwrap_or_else(|e| panic!("{e}: {:?}", b.iter().map(|r| &r.0).collect::<Vec<_>>()));
    (m, s)
}

pub(crate) fn assert_full(
    m: &HumanoidMap,
    s: &Skeleton,
    expect: impl Fn(&str, Option<Side>) -> String,
) {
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

pub(crate) fn side_word(side: Option<Side>, l: &str, r: &str) -> String {
    match side {
        Some(Side::Left) => l.to_string(),
        Some(Side::Right) => r.to_string(),
        None => String::new(),
    }
}
