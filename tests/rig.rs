//! Rig import, humanoid maps and IK on the built-in rig and the shared third-party models,
//! the `rig` commands through the real binary, and mutated-file robustness of the importer.

mod rig_common;

use std::path::{Path, PathBuf};

use airpuppet::core::effector::Effector;
use airpuppet::core::humanoid::Bone;
use airpuppet::core::pose::{pose_take, solve_pose, Pose, PoseOptions};
use airpuppet::core::rig::{Rig, LIMBS};
use airpuppet::core::take::{EffectorTargets, Take};
use airpuppet::core::{Key, Track};
use airpuppet::io::gltf_rig::{builtin_rig, load_rig, load_rig_from_slice, BUILTIN_RIG_GLB};
use airpuppet::io::humanoid_gen::generate_humanoid_glb;
use glam::{Quat, Vec3};
use proptest::prelude::*;
use rig_common::{airpuppet, models};

const HUMANOIDS: [&str; 3] = [
    "RiggedFigure.gltf",
    "KayKit_Knight.glb",
    "KayKit_Rig_Medium_MovementBasic.glb",
];

fn builtin() -> Rig {
    builtin_rig().expect("built-in rig loads").rig
}

fn shared_rigs() -> Vec<Rig> {
    let Some(dir) = models() else {
        return Vec::new();
    };
    HUMANOIDS
        .iter()
        .map(|f| {
            load_rig(&dir.join(f), None)
                .unwrap_or_else(|e| panic!("{e}"))
                .rig
        })
        .collect()
}

fn bone_lengths(rig: &Rig, pose: &Pose) -> Vec<f32> {
    let s = rig.skeleton();
    (0..s.len())
        .map(|j| {
            s.parent(j).map_or(0.0, |p| {
                pose.joint_position(j).distance(pose.joint_position(p))
            })
        })
        .collect()
}

fn rest_lengths(rig: &Rig) -> Vec<f32> {
    let s = rig.skeleton();
    let p = |j: usize| Vec3::from(rig.rest_world()[j].translation);
    (0..s.len())
        .map(|j| s.parent(j).map_or(0.0, |q| p(j).distance(p(q))))
        .collect()
}

fn assert_lengths_kept(rig: &Rig, pose: &Pose) -> Result<(), TestCaseError> {
    for (j, (got, want)) in bone_lengths(rig, pose)
        .iter()
        .zip(rest_lengths(rig))
        .enumerate()
    {
        // 1e-5 relative, with a floor at f32 resolution for metre-scale coordinates.
        prop_assert!(
            (got - want).abs() <= 1e-5 * want + 2e-7,
            "{}: joint {j} length {got} vs rest {want}",
            rig.name
        );
    }
    Ok(())
}

fn limb_lengths(rig: &Rig, e: Effector) -> (f32, f32) {
    let c = rig.limb(e).expect("limb");
    let p = |j: usize| Vec3::from(rig.rest_world()[j].translation);
    (p(c.root).distance(p(c.mid)), p(c.mid).distance(p(c.end)))
}

fn direction(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z).try_normalize().unwrap_or(Vec3::X)
}

/// Solves one limb towards a target `frac` of the way through its reachable shell, after a root move.
fn check_reachable(
    rig: &Rig,
    e: Effector,
    dir: Vec3,
    frac: f32,
    root: Option<(Vec3, f32)>,
) -> Result<(), TestCaseError> {
    let mut targets: EffectorTargets = [None; 6];
    let rest_root = rig.rest_targets()[Effector::Root.index()].0;
    let model = match root {
        Some((offset, yaw)) => {
            targets[Effector::Root.index()] =
                Some((rest_root + offset, Quat::from_rotation_y(yaw)));
            rig.root_motion()
                .world_from_model(rest_root + offset, Quat::from_rotation_y(yaw))
        }
        None => glam::Affine3A::IDENTITY,
    };
    let c = rig.limb(e).expect("limb");
    let shoulder = model.transform_point3(Vec3::from(rig.rest_world()[c.root].translation));
    let (l1, l2) = limb_lengths(rig, e);
    let (lo, hi) = ((l1 - l2).abs(), l1 + l2);
    let target = shoulder + dir * (lo + (hi - lo) * frac);
    targets[e.index()] = Some((target, Quat::IDENTITY));
    let mut pose = Pose::new(rig);
    solve_pose(rig, &targets, &PoseOptions::default(), &mut pose);
    let end = pose.joint_position(c.end);
    prop_assert!(
        end.distance(target) < 1e-3,
        "{} {e}: end {end:?} target {target:?}",
        rig.name
    );
    prop_assert!(pose.reached[e.index()], "{} {e}: not reached", rig.name);
    prop_assert!(pose.world_from_joint.iter().all(|w| w.is_finite()));
    assert_lengths_kept(rig, &pose)
}

fn check_unreachable(rig: &Rig, e: Effector, dir: Vec3, times: f32) -> Result<(), TestCaseError> {
    let c = rig.limb(e).expect("limb");
    let shoulder = Vec3::from(rig.rest_world()[c.root].translation);
    let (l1, l2) = limb_lengths(rig, e);
    let target = shoulder + dir * (l1 + l2) * times;
    let mut targets: EffectorTargets = [None; 6];
    targets[e.index()] = Some((target, Quat::IDENTITY));
    let mut pose = Pose::new(rig);
    solve_pose(rig, &targets, &PoseOptions::default(), &mut pose);
    prop_assert!(
        !pose.reached[e.index()],
        "{} {e}: reported reached",
        rig.name
    );
    let (a, b, end) = (
        pose.joint_position(c.root),
        pose.joint_position(c.mid),
        pose.joint_position(c.end),
    );
    let want = (target - a).normalize();
    prop_assert!(
        (b - a).normalize().dot(want) > 1.0 - 1e-5,
        "{} {e}: upper bone not towards target",
        rig.name
    );
    prop_assert!(
        (end - b).normalize().dot(want) > 1.0 - 1e-5,
        "{} {e}: lower bone not towards target",
        rig.name
    );
    assert_lengths_kept(rig, &pose)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn builtin_limbs_reach_reachable_targets(limb in 0usize..4, x in -1f32..1.0, y in -1f32..1.0, z in -1f32..1.0, frac in 0.05f32..0.999) {
        check_reachable(&builtin(), LIMBS[limb], direction(x, y, z), frac, None)?;
    }

    #[test]
    fn builtin_limbs_reach_after_root_motion(limb in 0usize..4, x in -1f32..1.0, y in -1f32..1.0, z in -1f32..1.0, frac in 0.05f32..0.999,
        dx in -1f32..1.0, dy in -0.3f32..0.3, dz in -1f32..1.0, yaw in -3.1f32..3.1) {
        check_reachable(&builtin(), LIMBS[limb], direction(x, y, z), frac, Some((Vec3::new(dx, dy, dz), yaw)))?;
    }

    #[test]
    fn builtin_limbs_stretch_towards_unreachable_targets(limb in 0usize..4, x in -1f32..1.0, y in -1f32..1.0, z in -1f32..1.0, times in 1.01f32..5.0) {
        check_unreachable(&builtin(), LIMBS[limb], direction(x, y, z), times)?;
    }

    #[test]
    fn shared_models_reach_and_stretch(limb in 0usize..4, x in -1f32..1.0, y in -1f32..1.0, z in -1f32..1.0, frac in 0.05f32..0.999, times in 1.01f32..4.0,
        dx in -1f32..1.0, dz in -1f32..1.0, yaw in -3.1f32..3.1) {
        for rig in shared_rigs() {
            check_reachable(&rig, LIMBS[limb], direction(x, y, z), frac, None)?;
            check_reachable(&rig, LIMBS[limb], direction(x, y, z), frac, Some((Vec3::new(dx, 0.0, dz), yaw)))?;
            check_unreachable(&rig, LIMBS[limb], direction(x, y, z), times)?;
        }
    }

    /// Random bytes spliced into real files: the importer answers with an error or a rig, never a panic.
    #[test]
    fn mutated_files_never_panic(which in 0usize..4, edits in proptest::collection::vec((any::<u32>(), any::<u8>()), 1..16), cut in any::<u32>()) {
        let mut bytes = match which {
            0 => BUILTIN_RIG_GLB.to_vec(),
            n => match models() {
                Some(dir) => std::fs::read(dir.join(HUMANOIDS[n - 1])).unwrap_or_default(),
                None => BUILTIN_RIG_GLB.to_vec(),
            },
        };
        for (at, v) in edits {
            if !bytes.is_empty() {
                let i = at as usize % bytes.len();
                bytes[i] = v;
            }
        }
        if cut % 4 == 0 && !bytes.is_empty() {
            let n = cut as usize % bytes.len();
            bytes.truncate(n);
        }
        if let Ok(rf) = load_rig_from_slice(&bytes, "mutated", "mutated", None, &[]) {
            let mut pose = Pose::new(&rf.rig);
            let targets = rf.rig.rest_targets().map(Some);
            solve_pose(&rf.rig, &targets, &PoseOptions::default(), &mut pose);
            prop_assert!(pose.world_from_mesh.iter().all(|m| m.is_finite()));
        }
    }
}

#[test]
fn humanoid_maps_of_the_shared_models() {
    let Some(dir) = models() else { return };
    let expect: [(&str, [(Bone, &str); 6]); 3] = [
        (
            "RiggedFigure.gltf",
            [
                (Bone::Hips, "torso_joint_1"),
                (Bone::Head, "neck_joint_2"),
                (Bone::LeftHand, "arm_joint_L_3"),
                (Bone::RightLowerArm, "arm_joint_R_2"),
                (Bone::LeftFoot, "leg_joint_L_3"),
                (Bone::RightUpperLeg, "leg_joint_R_1"),
            ],
        ),
        (
            "KayKit_Knight.glb",
            [
                (Bone::Hips, "hips"),
                (Bone::Head, "head"),
                (Bone::LeftHand, "hand.l"),
                (Bone::RightLowerArm, "lowerarm.r"),
                (Bone::LeftFoot, "foot.l"),
                (Bone::RightUpperLeg, "upperleg.r"),
            ],
        ),
        (
            "KayKit_Rig_Medium_MovementBasic.glb",
            [
                (Bone::Hips, "hips"),
                (Bone::Chest, "chest"),
                (Bone::LeftUpperArm, "upperarm.l"),
                (Bone::RightHand, "hand.r"),
                (Bone::LeftLowerLeg, "lowerleg.l"),
                (Bone::RightFoot, "foot.r"),
            ],
        ),
    ];
    for (file, bones) in expect {
        let rf = load_rig(&dir.join(file), None).unwrap_or_else(|e| panic!("{e}"));
        let s = rf.rig.skeleton();
        for (bone, name) in bones {
            let got = rf.rig.map().get(bone).map(|j| s.joint(j).name.as_str());
            assert_eq!(got, Some(name), "{file} {bone}");
        }
        // Upright in +Y-up scene space (RiggedFigure's Z_UP root is folded in) and facing +Z.
        let hips = Vec3::from(rf.rig.rest_world()[rf.rig.map().required(Bone::Hips)].translation);
        let head = Vec3::from(rf.rig.rest_world()[rf.rig.map().required(Bone::Head)].translation);
        assert!(head.y > hips.y + 0.1, "{file}: head {head:?} hips {hips:?}");
        assert!(
            rf.rig.forward().dot(Vec3::Z) > 0.99,
            "{file}: forward {:?}",
            rf.rig.forward()
        );
        assert!(
            rf.rig.height() > 0.5 && rf.rig.height() < 3.0,
            "{file}: height {}",
            rf.rig.height()
        );
    }
}

#[test]
fn non_humanoids_are_refused_naming_what_is_missing() {
    let Some(dir) = models() else { return };
    let fox = load_rig(&dir.join("Fox.glb"), None).unwrap_err();
    let msg = fox.to_string();
    assert!(
        msg.contains("Fox.glb") && msg.contains("not a humanoid") && msg.contains("upright"),
        "{msg}"
    );
    let simple = load_rig(&dir.join("RiggedSimple.gltf"), None).unwrap_err();
    let msg = simple.to_string();
    for bone in ["hips", "head", "left_hand", "right_foot", "left_upper_arm"] {
        assert!(msg.contains(bone), "{msg}");
    }
    assert!(!msg.contains('\n'));
    assert!(fox.is_bad_input() && simple.is_bad_input());
}

#[test]
fn builtin_rig_is_the_generated_file() {
    let generated = generate_humanoid_glb();
    assert_eq!(
        generated, BUILTIN_RIG_GLB,
        "assets/humanoid.glb is stale: run `airpuppet rig generate`"
    );
    assert_eq!(
        generate_humanoid_glb(),
        generated,
        "generation is deterministic"
    );
    let on_disk = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/humanoid.glb"))
        .expect("asset present");
    assert_eq!(on_disk, generated);
}

#[test]
fn builtin_rig_stands_faces_z_and_skins_to_its_mesh() {
    let rig = builtin();
    assert_eq!(
        rig.map().iter().count(),
        Bone::COUNT,
        "every bone is mapped"
    );
    assert!(
        (rig.height() - 1.72).abs() < 0.02,
        "height {}",
        rig.height()
    );
    assert_eq!(rig.forward(), Vec3::Z);
    let left = Vec3::from(rig.rest_world()[rig.map().required(Bone::LeftHand)].translation);
    assert!(left.x > 0.3, "the left hand is on +X");
    // At rest, skinning leaves bind-space vertices where they are; a posed vertex follows its joint.
    let mut pose = Pose::new(&rig);
    solve_pose(&rig, &[None; 6], &PoseOptions::default(), &mut pose);
    for m in rig.meshes() {
        assert!(!m.indices.is_empty() && m.base_colour.is_some());
        for v in 0..m.positions.len() {
            assert!(
                m.skin_position(v, &pose.world_from_mesh)
                    .distance(m.positions[v])
                    < 1e-5
            );
            assert!((m.normals[v].length() - 1.0).abs() < 1e-5);
        }
    }
    let mut targets: EffectorTargets = [None; 6];
    targets[Effector::Root.index()] = Some((Vec3::new(1.0, 0.95, 2.0), Quat::IDENTITY));
    solve_pose(&rig, &targets, &PoseOptions::default(), &mut pose);
    let m = &rig.meshes()[0];
    assert!(
        (m.skin_position(0, &pose.world_from_mesh) - m.positions[0] - Vec3::new(1.0, 0.0, 2.0))
            .length()
            < 1e-5
    );
}

#[test]
fn head_looks_at_its_target_within_limits() {
    let rig = builtin();
    let head = rig.map().required(Bone::Head);
    let at = Vec3::from(rig.rest_world()[head].translation);
    let look = rig.look_at();
    for (target, reach) in [
        (at + Vec3::new(0.5, 0.2, 1.0), true),
        (at + Vec3::new(0.0, 0.0, -1.0), false),
        (at, false),
    ] {
        let mut t: EffectorTargets = [None; 6];
        t[Effector::Head.index()] = Some((target, Quat::IDENTITY));
        let mut pose = Pose::new(&rig);
        solve_pose(&rig, &t, &PoseOptions::default(), &mut pose);
        assert_eq!(pose.reached[Effector::Head.index()], reach, "{target:?}");
        if reach {
            let (_, r, _) = pose.world_from_joint[head].to_scale_rotation_translation();
            let aim = r * look.forward_in_joint;
            assert!(aim.dot((target - pose.joint_position(head)).normalize()) > 0.9999);
        }
        assert!(pose.world_from_joint.iter().all(|w| w.is_finite()));
    }
}

#[test]
fn degenerate_targets_never_make_nan() {
    let mut rigs = vec![builtin()];
    rigs.extend(shared_rigs());
    for rig in &rigs {
        for e in Effector::ALL {
            let shoulder = rig.limb(e).map_or(Vec3::ZERO, |c| {
                Vec3::from(rig.rest_world()[c.root].translation)
            });
            for p in [
                shoulder,
                Vec3::splat(f32::NAN),
                Vec3::splat(f32::INFINITY),
                Vec3::splat(1e30),
                Vec3::splat(-1e30),
            ] {
                let mut t: EffectorTargets = [None; 6];
                t[e.index()] = Some((p, Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)));
                let mut pose = Pose::new(rig);
                solve_pose(rig, &t, &PoseOptions::default(), &mut pose);
                assert!(
                    pose.world_from_joint.iter().all(|w| w.is_finite()),
                    "{} {e} {p:?}",
                    rig.name
                );
                assert!(
                    pose.world_from_mesh.iter().all(|m| m.is_finite()),
                    "{} {e} {p:?}",
                    rig.name
                );
                // Non-finite targets are never met; nor are far ones for the limbs (root motion has no limit).
                if !p.is_finite() || (rig.limb(e).is_some() && p.abs().max_element() > 1e20) {
                    assert!(!pose.reached[e.index()], "{} {e} {p:?}", rig.name);
                }
            }
        }
    }
}

#[test]
fn pose_from_a_take_reaches_the_track_values_and_holds_the_rest() {
    let rig = builtin();
    let rest_left = rig.rest_targets()[Effector::LeftHand.index()].0;
    let a = rest_left + Vec3::new(-0.1, 0.2, 0.2);
    let b = rest_left + Vec3::new(-0.2, 0.3, 0.3);
    let mut take = Take::new("t");
    take.set_track(
        Effector::LeftHand,
        Track::new(vec![
            Key::new(0.0, a.as_dvec3(), glam::DQuat::IDENTITY),
            Key::new(1.0, b.as_dvec3(), glam::DQuat::from_rotation_x(0.5)),
        ])
        .unwrap(),
    );
    let mut pose = Pose::new(&rig);
    let hand = rig.map().required(Bone::LeftHand);
    let right = rig.map().required(Bone::RightHand);
    for (t, want) in [(0.0, a), (1.0, b), (0.5, take.sample(0.5)[0].unwrap().0)] {
        pose_take(&rig, &take, t, &PoseOptions::default(), &mut pose);
        assert!(pose.joint_position(hand).distance(want) < 1e-3, "t={t}");
        assert!(pose.reached[Effector::LeftHand.index()]);
        // The right hand has no track: held at rest.
        assert!(
            pose.joint_position(right)
                .distance(Vec3::from(rig.rest_world()[right].translation))
                < 1e-6
        );
        assert_eq!(
            pose.effectors[Effector::RightHand.index()].0,
            rig.rest_targets()[Effector::RightHand.index()].0
        );
    }
    // The end rotation goal: identity = rest orientation, the key's rotation turns the hand.
    pose_take(&rig, &take, 1.0, &PoseOptions::default(), &mut pose);
    let (_, r, _) = pose.world_from_joint[hand].to_scale_rotation_translation();
    assert!(
        r.angle_between(Quat::from_rotation_x(0.5) * rig.rest_end_rotation(Effector::LeftHand))
            < 1e-3
    );
}

fn external_buffer_model(dir: &Path, uri: &str) -> PathBuf {
    // The built-in GLB, rewritten as .gltf JSON + a separate .bin file.
    let glb = gltf::binary::Glb::from_slice(BUILTIN_RIG_GLB).unwrap();
    let mut json: serde_json::Value = serde_json::from_slice(&glb.json).unwrap();
    json["buffers"][0]["uri"] = serde_json::Value::from(uri);
    std::fs::write(dir.join("humanoid.bin"), glb.bin.unwrap()).unwrap();
    let path = dir.join("model").join("humanoid.gltf");
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    path
}

#[test]
fn external_buffers_load_only_from_inside_the_model_folder() {
    let dir = tempfile::tempdir().unwrap();
    let model = external_buffer_model(dir.path(), "../humanoid.bin");
    let err = load_rig(&model, None).unwrap_err().to_string();
    assert!(
        err.contains("humanoid.gltf") && err.contains("refused") && err.contains(".."),
        "{err}"
    );
    std::fs::copy(
        dir.path().join("humanoid.bin"),
        dir.path().join("model/humanoid.bin"),
    )
    .unwrap();
    let model = external_buffer_model(dir.path(), "humanoid.bin");
    let rf = load_rig(&model, None).unwrap();
    assert_eq!(rf.rig.skeleton().len(), builtin().skeleton().len());
    let abs = dir.path().join("humanoid.bin").display().to_string();
    let model = external_buffer_model(dir.path(), &abs);
    assert!(load_rig(&model, None)
        .unwrap_err()
        .to_string()
        .contains("refused"));
}

#[test]
fn oversized_buffers_are_refused() {
    let glb = gltf::binary::Glb::from_slice(BUILTIN_RIG_GLB).unwrap();
    let mut json: serde_json::Value = serde_json::from_slice(&glb.json).unwrap();
    json["buffers"][0]["byteLength"] = serde_json::Value::from(1u64 << 40);
    json["buffers"][0]["uri"] =
        serde_json::Value::from("data:application/octet-stream;base64,AAAA");
    let err = load_rig_from_slice(
        &serde_json::to_vec(&json).unwrap(),
        "big.gltf",
        "big",
        None,
        &[],
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("big.gltf") && err.contains("over the limit"),
        "{err}"
    );
}

// ---- the binary ----

#[test]
fn cli_rig_info() {
    let (code, out, _) = airpuppet(&["rig", "info", "assets/humanoid.glb", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["joints"], 21);
    assert_eq!(v["skins"], 1);
    assert_eq!(v["humanoid"]["left_hand"], "hand.L");
    assert_eq!(v["humanoid"]["right_upper_leg"], "upper_leg.R");
    let (code, out, _) = airpuppet(&["rig", "info", "assets/humanoid.glb"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("joints: 21") && out.contains("left_lower_arm   lower_arm.L"),
        "{out}"
    );

    let (code, _, err) = airpuppet(&["rig", "info", "Cargo.toml"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("Cargo.toml") && err.contains("not a glTF") && err.lines().count() == 1,
        "{err}"
    );
    let (code, _, err) = airpuppet(&["rig", "info", "src"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("folder"), "{err}");
    let (code, _, err) = airpuppet(&["rig", "info", "no/such/file.glb"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no/such/file.glb"));

    let Some(dir) = models() else { return };
    for (file, needle) in [
        ("Fox.glb", "not a humanoid"),
        ("RiggedSimple.gltf", "left_hand"),
    ] {
        let path = dir.join(file).display().to_string();
        let (code, out, err) = airpuppet(&["rig", "info", &path]);
        assert_eq!(code, 2, "{file}");
        assert!(out.is_empty());
        assert!(
            err.contains(file) && err.contains(needle) && err.lines().count() == 1,
            "{err}"
        );
    }
    let path = dir.join("RiggedFigure.gltf").display().to_string();
    let (code, out, _) = airpuppet(&["rig", "info", &path, "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["joints"], 19);
    assert_eq!(v["humanoid"]["left_hand"], "arm_joint_L_3");
}

#[test]
fn cli_bone_map_override() {
    let Some(dir) = models() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let map = tmp.path().join("knight.bonemap.json");
    std::fs::write(
        &map,
        r#"{"format":"airpuppet-bonemap","version":1,"bones":{"left_hand":"wrist.l"}}"#,
    )
    .unwrap();
    let model = dir.join("KayKit_Knight.glb").display().to_string();
    let (code, out, err) = airpuppet(&[
        "rig",
        "info",
        &model,
        "--map",
        &map.display().to_string(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["humanoid"]["left_hand"], "wrist.l");
    assert_eq!(v["humanoid"]["right_hand"], "hand.r");
    std::fs::write(&map, r#"{"bones":{"left_hand":"no_such_joint"}}"#).unwrap();
    let (code, _, err) = airpuppet(&["rig", "info", &model, "--map", &map.display().to_string()]);
    assert_eq!(code, 2);
    assert!(err.contains("no_such_joint"), "{err}");
    std::fs::write(&map, r#"{"bones":{"left_paw":"wrist.l"}}"#).unwrap();
    let (code, _, err) = airpuppet(&["rig", "info", &model, "--map", &map.display().to_string()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("knight.bonemap.json") && err.contains("left_paw"),
        "{err}"
    );
}

#[test]
fn cli_rig_solve() {
    let rig = builtin();
    let rest = rig.rest_targets()[Effector::LeftHand.index()].0;
    let target = rest + Vec3::new(-0.2, 0.25, 0.3);
    let arg = format!("left_hand={},{},{}", target.x, target.y, target.z);
    let (code, out, err) = airpuppet(&[
        "rig",
        "solve",
        "--target",
        &arg,
        "--target",
        "right_foot=-0.1,0.2,5",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let joints = v["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 21);
    let hand = joints.iter().find(|j| j["name"] == "hand.L").unwrap();
    let p = Vec3::new(
        hand["position"][0].as_f64().unwrap() as f32,
        hand["position"][1].as_f64().unwrap() as f32,
        hand["position"][2].as_f64().unwrap() as f32,
    );
    assert!(p.distance(target) < 1e-3, "{p:?} vs {target:?}");
    assert_eq!(v["effectors"]["left_hand"]["reached"], true);
    assert_eq!(v["effectors"]["right_foot"]["reached"], false);
    assert_eq!(v["effectors"]["head"]["target"], serde_json::Value::Null);

    let (code, out, _) = airpuppet(&["rig", "solve", "--target", &arg]);
    assert_eq!(code, 0);
    assert!(
        out.lines().any(|l| l == "left_hand reached")
            && out.lines().any(|l| l == "right_hand rest"),
        "{out}"
    );

    for bad in [
        "left_paw=0,1,0",
        "left_hand=0,1",
        "left_hand=a,b,c",
        "left_hand=nan,0,0",
        "left_hand",
    ] {
        let (code, _, err) = airpuppet(&["rig", "solve", "--target", bad]);
        assert_eq!(code, 2, "{bad}");
        assert!(err.contains("--target"), "{err}");
    }
    let (code, _, err) = airpuppet(&[
        "rig",
        "solve",
        "--rig",
        "Cargo.toml",
        "--target",
        "head=0,1,1",
    ]);
    assert_eq!(code, 2, "{err}");

    let Some(dir) = models() else { return };
    let path = dir.join("RiggedFigure.gltf").display().to_string();
    let (code, out, err) = airpuppet(&[
        "rig",
        "solve",
        "--rig",
        &path,
        "--target",
        "left_foot=0.1,0.1,0.2",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["effectors"]["left_foot"]["joint"], "leg_joint_L_3");
}

#[test]
fn cli_rig_generate_writes_the_committed_asset() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sub").join("h.glb");
    let (code, stdout, err) = airpuppet(&["rig", "generate", "--out", &out.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("h.glb"));
    assert_eq!(std::fs::read(&out).unwrap(), BUILTIN_RIG_GLB);
}

#[test]
fn fabrik_poses_a_generic_chain_of_a_real_rig() {
    use airpuppet::core::ik::{Fabrik, PoseState};
    let rig = builtin();
    let s = rig.skeleton();
    let chain = s
        .path(
            rig.map().required(Bone::Spine),
            rig.map().required(Bone::Head),
        )
        .expect("spine to head");
    assert!(chain.len() >= 3);
    let mut locals = s.rest_locals();
    let mut world = rig.rest_world().to_vec();
    let head = Vec3::from(world[chain[chain.len() - 1]].translation);
    let solver = Fabrik {
        tolerance: 1e-4,
        max_iterations: 64,
    };
    let mut scratch = Vec::new();
    for (target, reach) in [
        (head + Vec3::new(0.15, -0.1, 0.15), true),
        (head + Vec3::new(0.0, 3.0, 0.0), false),
    ] {
        let mut state = PoseState {
            skeleton: s,
            world_from_model: glam::Affine3A::IDENTITY,
            locals: &mut locals,
            world_from_joint: &mut world,
        };
        let r = solver.solve_chain(&mut state, &chain, target, &mut scratch);
        assert_eq!(r.reached, reach, "{r:?}");
        state.update_all();
        let end = state.position(chain[chain.len() - 1]);
        if reach {
            assert!(end.distance(target) < 1e-3, "{end:?}");
        }
        let pose_lengths: Vec<f32> = (0..s.len())
            .map(|j| {
                s.parent(j)
                    .map_or(0.0, |p| state.position(j).distance(state.position(p)))
            })
            .collect();
        for (got, want) in pose_lengths.iter().zip(rest_lengths(&rig)) {
            assert!((got - want).abs() <= 1e-5 * want + 2e-7);
        }
        locals = s.rest_locals();
        world = rig.rest_world().to_vec();
    }
}
