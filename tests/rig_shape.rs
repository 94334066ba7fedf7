//! Rigs mapped without names, stood up from other axes and units, in T-pose and with rotated
//! rest frames: copies of the built-in humanoid written by the tests (names stripped, joints
//! renamed `Bone.000`…, a Z-up centimetre copy, a T-pose copy, rest frames turned) map to the
//! same bones as the named original and `rig solve` reaches the same targets; and one test per
//! shared third-party model, named and with its names stripped (skipped without
//! `../shared/testdata`). Everything through the real binary.

mod rig_common;

use std::path::{Path, PathBuf};

use airpuppet::core::effector::Effector;
use airpuppet::io::gltf_rig::builtin_rig;
use glam::{Mat4, Quat, Vec3};
use rig_common::{airpuppet, models, Gltf};
use serde_json::Value;

/// `rig info --json` of a file.
fn info(path: &Path) -> Value {
    let (code, out, err) = airpuppet(&["rig", "info", &path.display().to_string(), "--json"]);
    assert_eq!(code, 0, "{}: {err}", path.display());
    serde_json::from_str(&out).unwrap()
}

/// Bone -> skeleton joint index, from `rig info --json` (joint names differ between copies).
fn bone_joints(v: &Value) -> Vec<(String, usize)> {
    let names: Vec<&str> = v["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    let mut out: Vec<(String, usize)> = v["humanoid"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(b, j)| {
            let j = j.as_str().unwrap();
            (b.clone(), names.iter().position(|n| *n == j).unwrap())
        })
        .collect();
    out.sort();
    out
}

/// Targets around the built-in rig's rest places, in metres, scene space.
fn targets() -> Vec<(Effector, Vec3)> {
    let rig = builtin_rig().unwrap().rig;
    let rest = |e: Effector| rig.rest_targets()[e.index()].0;
    vec![
        (
            Effector::Root,
            rest(Effector::Root) + Vec3::new(0.05, -0.08, 0.1),
        ),
        (
            Effector::LeftHand,
            rest(Effector::LeftHand) + Vec3::new(-0.15, 0.3, 0.3),
        ),
        (
            Effector::RightHand,
            rest(Effector::RightHand) + Vec3::new(0.1, 0.1, 0.25),
        ),
        (
            Effector::LeftFoot,
            rest(Effector::LeftFoot) + Vec3::new(0.05, 0.2, 0.25),
        ),
        (
            Effector::RightFoot,
            rest(Effector::RightFoot) + Vec3::new(0.0, -0.02, -0.1),
        ),
        (
            Effector::Head,
            rest(Effector::Head) + Vec3::new(0.3, 0.2, 0.0),
        ),
    ]
}

struct Solved {
    /// World position of every joint (skeleton order), in the rig's units.
    joints: Vec<Vec3>,
    json: Value,
}

fn v3(v: &Value) -> Vec3 {
    let f = |i: usize| v[i].as_f64().unwrap() as f32;
    Vec3::new(f(0), f(1), f(2))
}

/// `rig solve --json` with the targets in metres times `units`.
fn solve(path: &Path, targets: &[(Effector, Vec3)], units: f32) -> Solved {
    let args: Vec<String> = targets
        .iter()
        .map(|(e, p)| {
            let p = *p * units;
            format!("{e}={},{},{}", p.x, p.y, p.z)
        })
        .collect();
    let rig = path.display().to_string();
    let mut cmd = vec!["rig", "solve", "--rig", &rig, "--json"];
    for a in &args {
        cmd.push("--target");
        cmd.push(a);
    }
    let (code, out, err) = airpuppet(&cmd);
    assert_eq!(code, 0, "{}: {err}", path.display());
    let json: Value = serde_json::from_str(&out).unwrap();
    let joints = json["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| v3(&j["position"]))
        .collect();
    Solved { joints, json }
}

/// Every effector given a target reached it, within 1 mm (times `units`).
fn assert_reached(s: &Solved, targets: &[(Effector, Vec3)], units: f32, what: &str) {
    for (e, t) in targets {
        let eff = &s.json["effectors"][e.name()];
        assert_eq!(eff["reached"], true, "{what}: {e} not reached");
        if !matches!(e, Effector::Head | Effector::Root) {
            let at = v3(&eff["joint_position"]);
            assert!(
                at.distance(*t * units) <= 1e-3 * units,
                "{what}: {e} at {at:?}, target {:?}",
                *t * units
            );
        }
    }
}

/// Elbows point behind the shoulder-hand line and knees in front of the hip-ankle line (the
/// rig faces +Z).
fn assert_bends(path: &Path, s: &Solved, what: &str) {
    let v = info(path);
    let map: std::collections::HashMap<String, usize> = bone_joints(&v).into_iter().collect();
    for (side, limb) in [
        ("left", "arm"),
        ("right", "arm"),
        ("left", "leg"),
        ("right", "leg"),
    ] {
        let j = |b: &str| s.joints[map[&format!("{side}_{b}")]];
        let (a, m, c) = if limb == "arm" {
            (j("upper_arm"), j("lower_arm"), j("hand"))
        } else {
            (j("upper_leg"), j("lower_leg"), j("foot"))
        };
        let line = (c - a).normalize();
        let off = (m - a) - (m - a).dot(line) * line;
        let forward = off.dot(Vec3::Z);
        if limb == "arm" {
            assert!(
                forward < -1e-3,
                "{what}: {side} elbow points forward ({off:?})"
            );
        } else {
            assert!(forward > 1e-3, "{what}: {side} knee points back ({off:?})");
        }
    }
}

fn assert_same_joints(a: &Solved, b: &Solved, units: f32, what: &str) {
    assert_eq!(a.joints.len(), b.joints.len(), "{what}");
    for (i, (p, q)) in a.joints.iter().zip(&b.joints).enumerate() {
        assert!(
            (*q / units).distance(*p) <= 1e-3,
            "{what}: joint {i} at {:?} vs {p:?}",
            *q / units
        );
    }
}

/// Frames turned by a different rotation per joint, world positions and mesh unchanged.
fn turn_rest_frames(g: &mut Gltf) {
    let joints = g.joints();
    g.map_world(
        |i, w| match joints.iter().position(|&j| j == i) {
            Some(k) => {
                let axis = Vec3::new((k as f32).sin(), (2.0 * k as f32).cos(), 0.5).normalize();
                w * Mat4::from_quat(Quat::from_axis_angle(axis, 0.4 + 0.7 * k as f32))
            }
            None => w,
        },
        false,
    );
}

/// Arms raised to the horizontal about the shoulders and straightened (T-pose); the mesh
/// follows.
fn t_pose(g: &mut Gltf) {
    let w = g.world();
    for (side, angle) in [("L", 40f32), ("R", -40f32)] {
        let upper = g.node(&format!("upper_arm.{side}"));
        let lower = g.node(&format!("lower_arm.{side}"));
        let pivot = w[upper].w_axis.truncate();
        let turn = Mat4::from_translation(pivot)
            * Mat4::from_rotation_z(angle.to_radians())
            * Mat4::from_translation(-pivot);
        let arm = g.subtree(upper);
        g.map_world(|i, m| if arm.contains(&i) { turn * m } else { m }, true);
        // The elbow onto the shoulder-hand line: a straight arm, no rest bend to take a pole from.
        let straight = Mat4::from_translation(Vec3::new(0.0, 0.0, -w[lower].w_axis.z));
        g.map_world(|i, m| if i == lower { straight * m } else { m }, true);
    }
}

#[test]
fn copies_of_the_builtin_rig_map_the_same_bones_and_reach_the_same_targets() {
    let tmp = tempfile::tempdir().unwrap();
    let original = Gltf::builtin().write(tmp.path(), "original");
    let want_map = bone_joints(&info(&original));
    assert_eq!(want_map.len(), 19);
    let targets = targets();
    let want = solve(&original, &targets, 1.0);
    assert_reached(&want, &targets, 1.0, "original");

    // (name, file, units per metre, names kept, same rest pose)
    let mut copies: Vec<(&str, std::path::PathBuf, f32, bool)> = Vec::new();
    let mut g = Gltf::builtin();
    g.strip_names();
    copies.push((
        "names stripped",
        g.write(tmp.path(), "stripped"),
        1.0,
        false,
    ));
    let mut g = Gltf::builtin();
    let joints = g.joints();
    g.rename(|i| match joints.iter().position(|&j| j == i) {
        Some(k) => format!("Bone.{k:03}"),
        None => format!("Object.{i:03}"),
    });
    copies.push(("Bone.000 names", g.write(tmp.path(), "bones"), 1.0, false));
    let mut g = Gltf::builtin();
    g.stand_along_z(100.0);
    copies.push((
        "Z-up centimetres",
        g.write(tmp.path(), "zup_cm"),
        100.0,
        true,
    ));
    let mut g = Gltf::builtin();
    g.strip_names();
    g.stand_along_z(100.0);
    copies.push((
        "Z-up centimetres, no names",
        g.write(tmp.path(), "zup_cm_unnamed"),
        100.0,
        false,
    ));
    let mut g = Gltf::builtin();
    g.stand_along_z(100.0);
    g.add_root(
        Mat4::from_quat(Quat::from_rotation_x(-90f32.to_radians()))
            * Mat4::from_scale(Vec3::splat(0.01)),
        "Z_UP",
    );
    copies.push((
        "Z-up centimetres under a correcting node",
        g.write(tmp.path(), "zup_node"),
        1.0,
        true,
    ));
    let mut g = Gltf::builtin();
    turn_rest_frames(&mut g);
    copies.push((
        "rest frames turned",
        g.write(tmp.path(), "turned"),
        1.0,
        true,
    ));
    let mut g = Gltf::builtin();
    g.strip_names();
    turn_rest_frames(&mut g);
    copies.push((
        "rest frames turned, no names",
        g.write(tmp.path(), "turned_unnamed"),
        1.0,
        false,
    ));

    for (what, path, units, named) in &copies {
        let v = info(path);
        assert_eq!(bone_joints(&v), want_map, "{what}: the humanoid map");
        let found = v["found"].as_object().unwrap();
        let expect = if *named { "name" } else { "shape" };
        assert!(
            found.values().all(|f| f == expect),
            "{what}: found by {found:?}"
        );
        let zup = what.starts_with("Z-up centimetres") && !what.contains("node");
        assert_eq!(v["up_in_file"], if zup { "+Z" } else { "+Y" }, "{what}");
        let got = solve(path, &targets, *units);
        assert_reached(&got, &targets, *units, what);
        assert_same_joints(&want, &got, *units, what);
    }
}

#[test]
fn t_pose_copies_reach_with_elbows_back_and_knees_forward() {
    let tmp = tempfile::tempdir().unwrap();
    let original = Gltf::builtin().write(tmp.path(), "original");
    let want_map = bone_joints(&info(&original));
    let targets = targets();
    let mut variants = Vec::new();
    let mut g = Gltf::builtin();
    t_pose(&mut g);
    variants.push(("T-pose", g.write(tmp.path(), "tpose"), 1.0));
    let mut g = Gltf::builtin();
    t_pose(&mut g);
    g.strip_names();
    turn_rest_frames(&mut g);
    g.stand_along_z(100.0);
    variants.push((
        "T-pose, no names, rest frames turned, Z-up cm",
        g.write(tmp.path(), "tpose_all"),
        100.0,
    ));
    for (what, path, units) in &variants {
        let v = info(path);
        assert_eq!(bone_joints(&v), want_map, "{what}");
        // The arms lie straight out at rest: horizontal to within a degree.
        let rest = solve(path, &[], *units);
        let map: std::collections::HashMap<String, usize> = bone_joints(&v).into_iter().collect();
        let arm = rest.joints[map["left_hand"]] - rest.joints[map["left_upper_arm"]];
        assert!(
            arm.y.abs() < 0.02 * arm.length(),
            "{what}: arm at rest {arm:?}"
        );
        let got = solve(path, &targets, *units);
        assert_reached(&got, &targets, *units, what);
        assert_bends(path, &got, what);
    }
    assert_bends(&original, &solve(&original, &targets, 1.0), "original");
}

/// One shared model: it maps with these bones by name, and so does a copy without names (by
/// shape), and both reach the same targets near their own rest places.
fn shared_model(file: &str, expect: &[(&str, &str)], shape_differs: &[&str]) {
    let Some(dir) = models() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let path = dir.join(file);
    let v = info(&path);
    for (bone, joint) in expect {
        assert_eq!(v["humanoid"][bone], *joint, "{file} {bone}");
    }
    let named = bone_joints(&v);
    let mut g = Gltf::open(&path);
    g.strip_names();
    let stripped = g.write(tmp.path(), "stripped");
    let vs = info(&stripped);
    assert!(vs["found"]
        .as_object()
        .unwrap()
        .values()
        .all(|f| f == "shape"));
    let unnamed = bone_joints(&vs);
    for (bone, joint) in &named {
        let got = unnamed.iter().find(|(b, _)| b == bone).map(|(_, j)| *j);
        if shape_differs.contains(&bone.as_str()) {
            assert!(got.is_some(), "{file}: {bone} unmapped without names");
        } else {
            assert_eq!(got, Some(*joint), "{file}: {bone} without names");
        }
    }
    // Both solve: hands and feet a little way from rest.
    let rest = solve(&path, &[], 1.0);
    let map: std::collections::HashMap<String, usize> = named.into_iter().collect();
    let size = v["height"].as_f64().unwrap() as f32 / 1.7;
    let at = |b: &str| rest.joints[map[b]];
    let targets = [
        (
            Effector::LeftHand,
            at("left_hand") + 0.3 * (at("left_upper_arm") - at("left_hand")) + Vec3::Z * 0.1 * size,
        ),
        (
            Effector::RightFoot,
            at("right_foot") + Vec3::new(0.0, 0.1, 0.1) * size,
        ),
    ];
    for p in [&path, &stripped] {
        let got = solve(p, &targets, 1.0);
        assert_reached(&got, &targets, 1.0, file);
    }
}

/// RiggedFigure.gltf and a copy in `tmp` without its `Z_UP` root matrix (a raw Z-up file).
fn rigged_figure_without_z_up_node(models: &Path, tmp: &Path) -> (PathBuf, PathBuf) {
    let path = models.join("RiggedFigure.gltf");
    let mut g = Gltf::open(&path);
    let z_up = g.node("Z_UP");
    g.json["nodes"][z_up]
        .as_object_mut()
        .unwrap()
        .remove("matrix");
    let raw = g.write(tmp, "raw_z_up");
    (path, raw)
}

#[test]
fn shared_rigged_figure_maps_named_unnamed_and_without_its_z_up_node() {
    shared_model(
        "RiggedFigure.gltf",
        &[
            ("hips", "torso_joint_1"),
            ("head", "neck_joint_2"),
            ("left_hand", "arm_joint_L_3"),
            ("right_lower_arm", "arm_joint_R_2"),
            ("left_foot", "leg_joint_L_3"),
            ("right_upper_leg", "leg_joint_R_1"),
        ],
        &[],
    );
    let Some(dir) = models() else { return };
    // Without the Z_UP node the file stands along +Z: it maps the same and is stood up the same.
    let tmp = tempfile::tempdir().unwrap();
    let (path, raw) = rigged_figure_without_z_up_node(&dir, tmp.path());
    let (a, b) = (info(&path), info(&raw));
    assert_eq!(bone_joints(&a), bone_joints(&b));
    assert_eq!(b["up_in_file"], "+Z");
    assert_eq!(a["up_in_file"], "+Y");
    let targets = [(Effector::LeftHand, Vec3::new(0.3, 1.0, 0.25))];
    assert_same_joints(
        &solve(&path, &targets, 1.0),
        &solve(&raw, &targets, 1.0),
        1.0,
        "raw Z-up",
    );
}

#[test]
fn shared_kaykit_knight_maps_named_and_unnamed() {
    // Without names the hand is the wrist joint (the forearm's length), not the hand joint.
    shared_model(
        "KayKit_Knight.glb",
        &[
            ("hips", "hips"),
            ("head", "head"),
            ("left_hand", "hand.l"),
            ("right_lower_arm", "lowerarm.r"),
            ("left_foot", "foot.l"),
            ("right_upper_leg", "upperleg.r"),
        ],
        &["left_hand", "right_hand"],
    );
}

#[test]
fn shared_kaykit_rig_medium_maps_named_and_unnamed() {
    shared_model(
        "KayKit_Rig_Medium_MovementBasic.glb",
        &[
            ("hips", "hips"),
            ("chest", "chest"),
            ("left_upper_arm", "upperarm.l"),
            ("right_hand", "hand.r"),
            ("left_lower_leg", "lowerleg.l"),
            ("right_foot", "foot.r"),
        ],
        &["left_hand", "right_hand"],
    );
}

/// A non-humanoid, named or not: exit 2, one line naming the file and what is missing.
fn refused(file: &str, needles: &[&str]) {
    let Some(dir) = models() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let mut g = Gltf::open(&dir.join(file));
    g.strip_names();
    let stripped = g.write(tmp.path(), "stripped");
    for path in [dir.join(file), stripped] {
        let p = path.display().to_string();
        let (code, out, err) = airpuppet(&["rig", "info", &p]);
        assert_eq!(code, 2, "{p}: {err}");
        assert!(out.is_empty());
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(&p), "{err}");
        assert!(needles.iter().any(|n| err.contains(n)), "{err}");
    }
}

#[test]
fn shared_fox_is_refused_as_not_upright() {
    refused("Fox.glb", &["upright", "no recognisable humanoid"]);
}

#[test]
fn shared_rigged_simple_is_refused_naming_the_missing_limbs() {
    refused("RiggedSimple.gltf", &["left_hand"]);
}

#[test]
fn animations_of_z_up_files_import_standing() {
    let Some(dir) = models() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let (path, raw) = rigged_figure_without_z_up_node(&dir, tmp.path());
    let rest = solve(&path, &[], 1.0);
    let hips = rest.json["effectors"]["root"]["position"].clone();
    for (what, file) in [("with its Z_UP node", path), ("raw Z-up", raw)] {
        let out = tmp.path().join("t.take.json").display().to_string();
        let (code, _, err) = airpuppet(&[
            "take",
            "import-gltf",
            &file.display().to_string(),
            "--out",
            &out,
        ]);
        assert_eq!(code, 0, "{what}: {err}");
        let (code, csv, err) =
            airpuppet(&["take", "sample", &out, "--effector", "root", "--time", "0"]);
        assert_eq!(code, 0, "{err}");
        let row: Vec<f32> = csv
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect();
        let at = Vec3::new(row[1], row[2], row[3]);
        assert!(
            at.distance(v3(&hips)) < 1e-3,
            "{what}: root {at:?}, rest hips {hips}"
        );
        // Upright: the root's rotation turns +Y (nearly) to +Y.
        let q = Quat::from_xyzw(row[4], row[5], row[6], row[7]);
        assert!((q * Vec3::Y).y > 0.9, "{what}: root rotation {q:?}");
    }
}
