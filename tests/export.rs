//! `take export`: BVH files re-parsed here (and by the Python `bvh` package where it is
//! installed), checked against the pose `core::pose` solves for the same take and rig.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glam::{DMat4, DQuat, DVec3};

use airpuppet::core::demo::{demo_take, RestTargets};
use airpuppet::core::humanoid::Bone;
use airpuppet::core::pose::{pose_take, Pose, PoseOptions};
use airpuppet::core::Take;
use airpuppet::io::gltf_rig::builtin_rig;
use airpuppet::io::{bvh, take_file};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_airpuppet"))
}

fn demo() -> (airpuppet::io::gltf_rig::RigFile, Take) {
    let rf = builtin_rig().expect("built-in rig");
    let rest = rf.rig.rest_targets().map(|(p, _)| p.as_dvec3());
    let take = demo_take(&RestTargets(rest));
    (rf, take)
}

/// One joint of a parsed BVH hierarchy.
#[derive(Debug)]
struct BvhJoint {
    name: String,
    parent: Option<usize>,
    offset: DVec3,
    channels: Vec<String>,
    /// Index of this joint's first value in a frame line.
    first: usize,
}

#[derive(Debug)]
struct Bvh {
    joints: Vec<BvhJoint>,
    frame_time: f64,
    frames: Vec<Vec<f64>>,
}

/// A strict parser of the BVH subset the exporter writes (End Sites are skipped).
fn parse_bvh(text: &str) -> Result<Bvh, String> {
    let mut tokens = text.split_whitespace().peekable();
    let mut next = || tokens.next().ok_or("unexpected end of file".to_string());
    let num = |s: &str| s.parse::<f64>().map_err(|e| format!("{s:?}: {e}"));
    if next()? != "HIERARCHY" {
        return Err("no HIERARCHY".into());
    }
    let mut joints: Vec<BvhJoint> = Vec::new();
    // Stack of open blocks: Some(joint) or None for an End Site.
    let mut stack: Vec<Option<usize>> = Vec::new();
    let mut channel_total = 0;
    loop {
        let tok = next()?;
        match tok {
            "ROOT" | "JOINT" => {
                if (tok == "ROOT") != stack.is_empty() {
                    return Err(format!("{tok} at depth {}", stack.len()));
                }
                let name = next()?.to_string();
                if next()? != "{" {
                    return Err("expected {".into());
                }
                if next()? != "OFFSET" {
                    return Err("expected OFFSET".into());
                }
                let offset = DVec3::new(num(next()?)?, num(next()?)?, num(next()?)?);
                if next()? != "CHANNELS" {
                    return Err("expected CHANNELS".into());
                }
                let n: usize = next()?.parse().map_err(|e| format!("channel count: {e}"))?;
                let channels: Vec<String> = (0..n)
                    .map(|_| next().map(str::to_string))
                    .collect::<Result<_, _>>()?;
                let parent = stack.last().copied().flatten();
                joints.push(BvhJoint {
                    name,
                    parent,
                    offset,
                    channels,
                    first: channel_total,
                });
                channel_total += n;
                stack.push(Some(joints.len() - 1));
            }
            "End" => {
                if next()? != "Site" || next()? != "{" || next()? != "OFFSET" {
                    return Err("bad End Site".into());
                }
                for _ in 0..3 {
                    num(next()?)?;
                }
                stack.push(None);
            }
            "}" => {
                stack.pop().ok_or("unbalanced }")?;
            }
            "MOTION" => {
                if !stack.is_empty() {
                    return Err("MOTION inside a block".into());
                }
                break;
            }
            other => return Err(format!("unexpected {other:?}")),
        }
    }
    if next()? != "Frames:" {
        return Err("expected Frames:".into());
    }
    let count: usize = next()?.parse().map_err(|e| format!("frames: {e}"))?;
    if next()? != "Frame" || next()? != "Time:" {
        return Err("expected Frame Time:".into());
    }
    let frame_time = num(next()?)?;
    let mut frames = Vec::with_capacity(count);
    for _ in 0..count {
        frames.push(
            (0..channel_total)
                .map(|_| next().and_then(&num))
                .collect::<Result<Vec<f64>, _>>()?,
        );
    }
    if tokens.peek().is_some() {
        return Err("values after the last frame".into());
    }
    Ok(Bvh {
        joints,
        frame_time,
        frames,
    })
}

/// Forward kinematics of one frame: world position of every joint, in metres. Position channels
/// are absolute (the root's OFFSET is its rest place); rotations apply in channel order.
fn bvh_positions(bvh: &Bvh, frame: usize) -> Vec<DVec3> {
    let values = &bvh.frames[frame];
    let mut world: Vec<DMat4> = Vec::with_capacity(bvh.joints.len());
    for j in &bvh.joints {
        let mut translation = j.offset;
        let mut rotation = DQuat::IDENTITY;
        for (k, c) in j.channels.iter().enumerate() {
            let v = values[j.first + k];
            match c.as_str() {
                "Xposition" => translation.x = v,
                "Yposition" => translation.y = v,
                "Zposition" => translation.z = v,
                "Xrotation" => rotation *= DQuat::from_rotation_x(v.to_radians()),
                "Yrotation" => rotation *= DQuat::from_rotation_y(v.to_radians()),
                "Zrotation" => rotation *= DQuat::from_rotation_z(v.to_radians()),
                other => panic!("unknown channel {other}"),
            }
        }
        let local = DMat4::from_rotation_translation(rotation, translation);
        world.push(match j.parent {
            Some(p) => world[p] * local,
            None => local,
        });
    }
    world.iter().map(|m| m.w_axis.truncate() / 100.0).collect()
}

/// The demo take saved as `demo.take.json` in `dir`.
fn demo_take_file(dir: &Path) -> PathBuf {
    let (_, take) = demo();
    let take_path = dir.join("demo.take.json");
    take_file::save(&take_path, &take).expect("save take");
    take_path
}

/// `airpuppet take export TAKE --format FORMAT --fps FPS [--rig RIG] --out OUT`.
fn export(take: &Path, format: &str, fps: &str, rig: Option<&Path>, out: &Path) -> Output {
    let mut cmd = bin();
    cmd.args(["take", "export"])
        .arg(take)
        .args(["--format", format, "--fps", fps]);
    if let Some(rig) = rig {
        cmd.arg("--rig").arg(rig);
    }
    cmd.arg("--out").arg(out).output().expect("run airpuppet")
}

/// Asserts that `o` exited successfully, `what` and its stderr in the message.
fn assert_success(o: &Output, what: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{what}: {err}");
}

/// The demo take exported as `format` at `fps` to `name` in `dir`, asserted to succeed.
fn export_demo(dir: &Path, name: &str, format: &str, fps: &str) -> PathBuf {
    let out = dir.join(name);
    let o = export(&demo_take_file(dir), format, fps, None, &out);
    assert_success(&o, "export failed");
    out
}

fn export_demo_bvh(dir: &Path, fps: &str) -> (String, PathBuf) {
    let out = export_demo(dir, "demo.bvh", "bvh", fps);
    let text = std::fs::read_to_string(&out).expect("read bvh");
    (text, out)
}

#[test]
fn bvh_reparses_with_the_rig_frames_and_hands_of_the_solved_pose() {
    let dir = tempfile::tempdir().unwrap();
    let (text, _) = export_demo_bvh(dir.path(), "24");
    let parsed = parse_bvh(&text).expect("parse bvh");
    let (rf, take) = demo();
    let rig = &rf.rig;
    let s = rig.skeleton();

    assert_eq!(parsed.joints.len(), s.len(), "one BVH joint per rig joint");
    assert_eq!(parsed.joints[0].channels.len(), 6);
    assert!(parsed.joints[1..].iter().all(|j| j.channels.len() == 3));
    let expected_frames = (take.duration() * 24.0).floor() as usize + 1;
    assert!(expected_frames > 24, "the demo take lasts over a second");
    assert_eq!(parsed.frames.len(), expected_frames);
    assert!((parsed.frame_time - 1.0 / 24.0).abs() < 1e-8);

    let by_name: HashMap<&str, usize> = parsed
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| (j.name.as_str(), i))
        .collect();
    let mut pose = Pose::new(rig);
    let options = PoseOptions::default();
    let mut moved = 0.0f64;
    let last = expected_frames - 1;
    for frame in [0, 1, last / 3, last / 2, 2 * last / 3, last] {
        pose_take(rig, &take, frame as f64 / 24.0, &options, &mut pose);
        let fk = bvh_positions(&parsed, frame);
        for bone in [Bone::LeftHand, Bone::RightHand, Bone::LeftFoot, Bone::Head] {
            let j = rig.map().get(bone).expect("mapped bone");
            let b = by_name[s.joint(j).name.as_str()];
            let want = pose.joint_position(j).as_dvec3();
            let err = (fk[b] - want).length();
            assert!(
                err < 1e-3,
                "frame {frame} {bone:?}: BVH {:?} vs pose {want:?} ({err} m)",
                fk[b]
            );
            moved = moved.max((want - rig.rest_world()[j].translation.as_dvec3()).length());
        }
    }
    assert!(moved > 0.05, "the take moves the hands ({moved} m)");
}

#[test]
fn bvh_rest_frame_offsets_are_rest_positions_in_centimetres() {
    let (rf, _) = demo();
    let rig = &rf.rig;
    // A take with no tracks holds every effector at rest: one frame, the rest pose.
    let take = Take::default();
    let mut buf = Vec::new();
    let summary = bvh::write_bvh(
        &mut buf,
        rig,
        &take,
        30.0,
        &PoseOptions::default(),
        &mut |_, _| true,
    )
    .unwrap();
    assert_eq!(summary.frames, 1);
    let parsed = parse_bvh(std::str::from_utf8(&buf).unwrap()).expect("parse");
    let fk = bvh_positions(&parsed, 0);
    let mut pose = Pose::new(rig);
    pose_take(rig, &take, 0.0, &PoseOptions::default(), &mut pose);
    for (i, j) in parsed.joints.iter().enumerate() {
        let k = rig.skeleton().find(&j.name).expect("joint name");
        let err = (fk[i] - pose.joint_position(k).as_dvec3()).length();
        assert!(err < 1e-4, "{}: {err} m off at rest", j.name);
    }
    let hips = rig.map().get(Bone::Hips).unwrap();
    let hips_rest = rig.rest_world()[hips].translation.as_dvec3() * 100.0;
    let root = &parsed.joints[0];
    assert_eq!(
        root.name,
        rig.skeleton().joint(hips).name,
        "the hips are the root"
    );
    assert!(
        (root.offset - hips_rest).length() < 1e-4 && hips_rest.length() > 10.0,
        "root offset {:?} is the rest hips in centimetres {hips_rest:?}",
        root.offset
    );
}

#[test]
fn bad_fps_is_bad_input_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let take_path = demo_take_file(dir.path());
    for fps in ["0", "-5", "NaN", "inf"] {
        let out = dir.path().join("x.bvh");
        let o = export(&take_path, "bvh", fps, None, &out);
        assert_eq!(o.status.code(), Some(2), "fps {fps}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        assert!(!out.exists(), "fps {fps} left a file");
    }
    let o = bin()
        .args(["take", "export"])
        .arg(dir.path().join("missing.take.json"))
        .args(["--format", "bvh", "--out"])
        .arg(dir.path().join("y.bvh"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn frame_count_is_floor_of_duration_times_fps_plus_one() {
    assert_eq!(bvh::frame_count(0.0, 30.0).unwrap(), 1);
    assert_eq!(bvh::frame_count(1.0, 30.0).unwrap(), 31);
    assert_eq!(bvh::frame_count(1.01, 30.0).unwrap(), 31);
    assert_eq!(bvh::frame_count(2.5, 24.0).unwrap(), 61);
    assert!(bvh::frame_count(1.0, 0.0).is_err());
    assert!(bvh::frame_count(1e12, 120.0).is_err());
}

/// The Python `bvh` package (PyPI) reads the file with the same joints, frames and frame time.
#[test]
fn bvh_parses_with_the_python_bvh_package() {
    let probe = Command::new("python3").args(["-c", "import bvh"]).output();
    match probe {
        Ok(o) if o.status.success() => {}
        _ => {
            eprintln!("note: skipping: python3 with the `bvh` package (pip install bvh) not found");
            return;
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let (text, out) = export_demo_bvh(dir.path(), "30");
    let parsed = parse_bvh(&text).expect("parse");
    let script = r#"
import sys
from bvh import Bvh
with open(sys.argv[1]) as f:
    m = Bvh(f.read())
names = m.get_joints_names()
print(len(names), m.nframes, repr(m.frame_time))
print(" ".join(m.joint_channels(names[0])))
print(m.frame_joint_channel(m.nframes - 1, names[-1], "Yrotation"))
"#;
    let o = Command::new("python3")
        .args(["-c", script])
        .arg(&out)
        .output()
        .unwrap();
    assert_success(&o, "python bvh failed");
    let stdout = String::from_utf8(o.stdout).unwrap();
    let mut lines = stdout.lines();
    let first: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
    assert_eq!(first[0].parse::<usize>().unwrap(), parsed.joints.len());
    assert_eq!(first[1].parse::<usize>().unwrap(), parsed.frames.len());
    assert!((first[2].parse::<f64>().unwrap() - 1.0 / 30.0).abs() < 1e-8);
    assert_eq!(
        lines.next().unwrap(),
        "Xposition Yposition Zposition Zrotation Xrotation Yrotation"
    );
    let last_joint = parsed.joints.last().unwrap();
    let y = parsed.frames.last().unwrap()[last_joint.first + 2];
    let py: f64 = lines.next().unwrap().trim().parse().unwrap();
    assert!((py - y).abs() < 1e-9, "python {py} vs {y}");
}

fn export_demo_gltf(dir: &Path, name: &str, fps: &str) -> PathBuf {
    export_demo(dir, name, "gltf", fps)
}

/// Reloads an exported glTF, evaluates its animation at sampled frames by forward kinematics of
/// the joint nodes, and compares the hands (and effector empties) with `core::pose`.
fn check_gltf(path: &Path, fps: f64) {
    let (rf, take) = demo();
    let rig = &rf.rig;
    let (doc, buffers, _) = gltf::import(path).expect("gltf crate loads the export");
    let anims: Vec<_> = doc.animations().collect();
    assert_eq!(anims.len(), 1);
    let anim = &anims[0];
    let frames = (take.duration() * fps).floor() as usize + 1;
    let extras = anim.extras().as_ref().expect("animation extras").get();
    let extras: serde_json::Value = serde_json::from_str(extras).unwrap();
    assert!((extras["airpuppet"]["duration"].as_f64().unwrap() - take.duration()).abs() < 1e-9);

    // Per node: translation / rotation outputs, one per frame.
    let mut trans: HashMap<usize, Vec<[f32; 3]>> = HashMap::new();
    let mut rot: HashMap<usize, Vec<[f32; 4]>> = HashMap::new();
    for ch in anim.channels() {
        let reader = ch.reader(|b| Some(&buffers[b.index()]));
        let input: Vec<f32> = reader.read_inputs().expect("inputs").collect();
        assert_eq!(input.len(), frames, "sampler input count = frame count");
        assert_eq!(
            ch.sampler().interpolation(),
            gltf::animation::Interpolation::Linear
        );
        let node = ch.target().node().index();
        match reader.read_outputs().expect("outputs") {
            gltf::animation::util::ReadOutputs::Translations(t) => {
                trans.insert(node, t.collect());
            }
            gltf::animation::util::ReadOutputs::Rotations(r) => {
                rot.insert(node, r.into_f32().collect());
            }
            _ => panic!("unexpected channel"),
        }
    }
    let effector_nodes: HashMap<String, usize> = doc
        .nodes()
        .filter_map(|n| {
            n.name()
                .and_then(airpuppet::core::Effector::from_name)
                .map(|e| (e.name().to_string(), n.index()))
        })
        .collect();
    assert_eq!(effector_nodes.len(), 6, "an empty node per effector");

    let mut parent: HashMap<usize, usize> = HashMap::new();
    for n in doc.nodes() {
        for c in n.children() {
            parent.insert(c.index(), n.index());
        }
    }
    let node_count = doc.nodes().count();
    let mut pose = Pose::new(rig);
    let last = frames - 1;
    for frame in [0, 1, last / 4, last / 2, 3 * last / 4, last] {
        pose_take(
            rig,
            &take,
            frame as f64 / fps,
            &PoseOptions::default(),
            &mut pose,
        );
        // Node world matrices by FK (node order: parents may come after children, so recurse).
        let mut world: Vec<Option<glam::Mat4>> = vec![None; node_count];
        fn world_of(
            i: usize,
            doc: &gltf::Document,
            parent: &HashMap<usize, usize>,
            trans: &HashMap<usize, Vec<[f32; 3]>>,
            rot: &HashMap<usize, Vec<[f32; 4]>>,
            frame: usize,
            world: &mut Vec<Option<glam::Mat4>>,
        ) -> glam::Mat4 {
            if let Some(m) = world[i] {
                return m;
            }
            let node = doc.nodes().nth(i).unwrap();
            let (t, r, s) = node.transform().decomposed();
            let t = trans.get(&i).map_or(t, |v| v[frame]);
            let r = rot.get(&i).map_or(r, |v| v[frame]);
            let local = glam::Mat4::from_scale_rotation_translation(
                glam::Vec3::from(s),
                glam::Quat::from_array(r),
                glam::Vec3::from(t),
            );
            let m = match parent.get(&i) {
                Some(&p) => world_of(p, doc, parent, trans, rot, frame, world) * local,
                None => local,
            };
            world[i] = Some(m);
            m
        }
        for bone in [Bone::LeftHand, Bone::RightHand, Bone::RightFoot, Bone::Head] {
            let j = rig.map().get(bone).unwrap();
            let name = &rig.skeleton().joint(j).name;
            let node = doc
                .nodes()
                .find(|n| n.name() == Some(name.as_str()))
                .expect("joint node")
                .index();
            let m = world_of(node, &doc, &parent, &trans, &rot, frame, &mut world);
            let got = m.w_axis.truncate();
            let want = pose.joint_position(j);
            let err = (got - want).length();
            assert!(
                err < 1e-3,
                "frame {frame} {bone:?}: {got:?} vs {want:?} ({err} m)"
            );
        }
        for e in airpuppet::core::Effector::ALL {
            let node = effector_nodes[e.name()];
            let got = glam::Vec3::from(trans[&node][frame]);
            let want = pose.effectors[e.index()].0;
            assert!((got - want).length() < 1e-4, "frame {frame} {e:?}");
        }
    }

    let loaded = airpuppet::io::gltf_rig::load_rig(path, None).expect("loads as a rig");
    assert_eq!(loaded.rig.skeleton().len(), rig.skeleton().len());
    assert_eq!(loaded.rig.meshes().len(), rig.meshes().len());
    for bone in [Bone::Hips, Bone::LeftHand, Bone::RightFoot] {
        assert!(loaded.rig.map().get(bone).is_some(), "{bone:?} found");
    }
}

#[test]
fn glb_export_reloads_as_a_rig_and_replays_the_solved_pose() {
    let dir = tempfile::tempdir().unwrap();
    let out = export_demo_gltf(dir.path(), "demo.glb", "30");
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[..4], b"glTF");
    check_gltf(&out, 30.0);
}

#[test]
fn gltf_text_export_embeds_its_buffer_and_replays_the_solved_pose() {
    let dir = tempfile::tempdir().unwrap();
    let out = export_demo_gltf(dir.path(), "demo.gltf", "12");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("data:application/octet-stream;base64,"));
    check_gltf(&out, 12.0);
}

/// The Khronos glTF validator (npm `gltf-validator`, installed under `target/npm` by
/// `make deps-test`), where it and node are installed.
fn gltf_validator() -> Option<PathBuf> {
    let validator =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("target/npm/node_modules/gltf-validator");
    let node_ok = Command::new("node")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    (node_ok && validator.join("package.json").exists()).then_some(validator)
}

/// The validator's report on `file`, asserted to have run (`what` names the file in the
/// messages): the parsed report and its text.
fn validation_report(validator: &Path, file: &Path, what: &str) -> (serde_json::Value, String) {
    let o = Command::new("node")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/support/validate_gltf.js"))
        .arg(validator)
        .arg(file)
        .output()
        .unwrap();
    let report = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{what}: {report} {}",
        String::from_utf8_lossy(&o.stderr)
    );
    (serde_json::from_str(report.trim()).unwrap(), report)
}

/// The validator reports zero errors and zero warnings on both export forms.
#[test]
fn exports_pass_the_khronos_gltf_validator() {
    let Some(validator) = gltf_validator() else {
        eprintln!(
            "note: skipping: node or target/npm/node_modules/gltf-validator missing \
             (make deps-test installs it)"
        );
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for name in ["demo.glb", "demo.gltf"] {
        let out = export_demo_gltf(dir.path(), name, "30");
        let (issues, report) = validation_report(&validator, &out, name);
        assert_eq!(issues["numErrors"], 0, "{name}: {report}");
        assert_eq!(issues["numWarnings"], 0, "{name}: {report}");
    }
}

/// A progress callback that cancels part-way stops both exports with nothing left behind, and
/// an existing file at the target is kept as it was.
#[test]
fn cancelled_exports_leave_no_file_and_keep_the_old_one() {
    let (rf, take) = demo();
    let dir = tempfile::tempdir().unwrap();
    let options = PoseOptions::default();
    let bvh_path = dir.path().join("a.bvh");
    let mut seen = Vec::new();
    let mut cancel = |done: usize, total: usize| {
        seen.push((done, total));
        done < 5
    };
    let r = bvh::export_bvh(&bvh_path, &rf.rig, &take, 30.0, &options, &mut cancel);
    assert!(matches!(r, Err(bvh::ExportError::Cancelled)), "{r:?}");
    assert_eq!(seen.len(), 5);
    assert!(seen[0].1 > 100, "total frames reported: {:?}", seen[0]);
    std::fs::write(dir.path().join("b.glb"), b"old").unwrap();
    let r = airpuppet::io::gltf_export::export_gltf(
        &dir.path().join("b.glb"),
        &rf.rig,
        &take,
        30.0,
        &options,
        &mut |done, _| done < 3,
    );
    assert!(matches!(r, Err(bvh::ExportError::Cancelled)), "{r:?}");
    assert_eq!(std::fs::read(dir.path().join("b.glb")).unwrap(), b"old");
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        names,
        vec![std::ffi::OsString::from("b.glb")],
        "no temporary left"
    );
}

/// `airpuppet take import-gltf INPUT MORE… --out OUT`.
fn import_gltf(input: &Path, more: &[&str], out: &Path) -> Output {
    bin()
        .args(["take", "import-gltf"])
        .arg(input)
        .args(more)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// Export to glTF, import the file back as a take: the hands, feet and root agree with the
/// original solved pose within 1 mm at every exported frame, and the head target points the
/// same way from the head.
#[test]
fn gltf_round_trip_through_import_gltf_keeps_the_effectors() {
    let dir = tempfile::tempdir().unwrap();
    let fps = 30.0;
    let glb = export_demo_gltf(dir.path(), "rt.glb", "30");
    let back = dir.path().join("back.take.json");
    assert_success(&import_gltf(&glb, &[], &back), "import failed");
    let imported = take_file::load(&back).expect("imported take loads");
    let (rf, take) = demo();
    let rig = &rf.rig;
    let frames = (take.duration() * fps).floor() as usize + 1;
    assert_eq!(imported.effectors().len(), 6);
    let mut pose = Pose::new(rig);
    let mut worst = 0.0f64;
    for i in 0..frames {
        let t = i as f64 / fps;
        pose_take(rig, &take, t, &PoseOptions::default(), &mut pose);
        let got = imported.sample(t);
        for e in [
            airpuppet::core::Effector::LeftHand,
            airpuppet::core::Effector::RightHand,
            airpuppet::core::Effector::LeftFoot,
            airpuppet::core::Effector::RightFoot,
            airpuppet::core::Effector::Root,
        ] {
            let (p, _) = got[e.index()].expect("imported track");
            let err = (p.as_dvec3() - pose.effectors[e.index()].0.as_dvec3()).length();
            worst = worst.max(err);
            assert!(err < 1e-3, "frame {i} {e:?}: {err} m");
        }
        let head = rig.map().get(Bone::Head).unwrap();
        let hp = pose.joint_position(head).as_dvec3();
        let (p, _) = got[airpuppet::core::Effector::Head.index()].unwrap();
        let want = (pose.effectors[airpuppet::core::Effector::Head.index()]
            .0
            .as_dvec3()
            - hp)
            .normalize();
        let dir_err = (p.as_dvec3() - hp).normalize().angle_between(want);
        assert!(dir_err < 0.02, "frame {i}: head aims {dir_err} rad off");
    }
    assert!(worst < 1e-3);

    let o = import_gltf(
        &glb,
        &["--animation", "nope"],
        &dir.path().join("x.take.json"),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no animation named"));
    assert!(!dir.path().join("x.take.json").exists());

    // The built-in rig has no animation; a file that is not glTF is bad input too.
    let garbage = dir.path().join("garbage.glb");
    std::fs::write(&garbage, b"not a gltf file").unwrap();
    for input in [
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/humanoid.glb"),
        garbage,
    ] {
        let o = import_gltf(&input, &[], &dir.path().join("y.take.json"));
        assert_eq!(o.status.code(), Some(2), "{}", input.display());
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        assert!(!dir.path().join("y.take.json").exists());
    }
}

/// The shared third-party humanoids (`../shared/testdata/models`): the demo fitted to each rig
/// exports as BVH whose forward kinematics puts the hands where `core::pose` does, and as GLB
/// that loads back as a rig and passes the Khronos validator (when installed).
#[test]
fn third_party_rigs_export_to_bvh_and_valid_glb() {
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/testdata/models");
    if !models.is_dir() {
        eprintln!("note: skipping: ../shared/testdata/models not present");
        return;
    }
    let validator = gltf_validator();
    if validator.is_none() {
        eprintln!("note: glTF validator not installed; checking reload only");
    }
    let dir = tempfile::tempdir().unwrap();
    for model in [
        "RiggedFigure.gltf",
        "KayKit_Knight.glb",
        "KayKit_Rig_Medium_MovementBasic.glb",
    ] {
        let rig_path = models.join(model);
        let rf = airpuppet::io::gltf_rig::load_rig(&rig_path, None).expect("model loads");
        let rig = &rf.rig;
        let rest = rig.rest_targets().map(|(p, _)| p.as_dvec3());
        let take = demo_take(&RestTargets(rest));
        let take_path = dir.path().join(format!("{model}.take.json"));
        take_file::save(&take_path, &take).unwrap();
        let export_to = |format: &str, out: &Path| {
            let o = export(&take_path, format, "20", Some(&rig_path), out);
            assert_success(&o, &format!("{model} {format}"));
        };
        let bvh_path = dir.path().join(format!("{model}.bvh"));
        export_to("bvh", &bvh_path);
        let parsed = parse_bvh(&std::fs::read_to_string(&bvh_path).unwrap()).expect("parse");
        let mut pose = Pose::new(rig);
        let last = parsed.frames.len() - 1;
        for frame in [0, last / 2, last] {
            pose_take(
                rig,
                &take,
                frame as f64 / 20.0,
                &PoseOptions::default(),
                &mut pose,
            );
            let fk = bvh_positions(&parsed, frame);
            for bone in [Bone::LeftHand, Bone::RightHand] {
                let j = rig.map().get(bone).unwrap();
                let name = &rig.skeleton().joint(j).name;
                let b = parsed
                    .joints
                    .iter()
                    .position(|x| x.name == name.replace(char::is_whitespace, "_"))
                    .expect("hand in BVH");
                let err = (fk[b] - pose.joint_position(j).as_dvec3()).length();
                assert!(err < 1e-3, "{model} frame {frame} {bone:?}: {err} m");
            }
        }
        let glb = dir.path().join(format!("{model}.out.glb"));
        export_to("gltf", &glb);
        let back = airpuppet::io::gltf_rig::load_rig(&glb, None).expect("export loads as a rig");
        assert_eq!(back.rig.skeleton().len(), rig.skeleton().len(), "{model}");
        if let Some(validator) = &validator {
            let (issues, report) = validation_report(validator, &glb, model);
            assert_eq!(issues["numWarnings"], 0, "{model}: {report}");
        }
    }
}
