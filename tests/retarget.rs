//! Retargeting through the real binary (`take retarget`, `take export --retarget`) between the
//! built-in humanoid and copies of it written by the tests: the same rig (identity), the rig
//! scaled uniformly, a rig of other proportions (there and back), feet on the ground staying
//! on the target's ground, and bad input refused with nothing written.

mod rig_common;

use std::path::{Path, PathBuf};

use airpuppet::core::{Effector, Take};
use airpuppet::io::take_file;
use glam::{DVec3, Vec3};
use rig_common::{airpuppet, Gltf};

const DEMO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/recordings/demo.take.json");
const BUILTIN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/humanoid.glb");

fn retarget(take: &Path, from: &Path, to: &Path, out: &Path, extra: &[&str]) -> (i32, String) {
    let (t, f, o, p) = (
        take.display().to_string(),
        from.display().to_string(),
        to.display().to_string(),
        out.display().to_string(),
    );
    let mut args = vec![
        "take", "retarget", &t, "--from", &f, "--to", &o, "--out", &p,
    ];
    args.extend_from_slice(extra);
    let (code, _, err) = airpuppet(&args);
    (code, err)
}

fn load(p: &Path) -> Take {
    take_file::load(p).unwrap_or_else(|e| panic!("{e}"))
}

/// Largest distance between `f(key of a)` and the same key of `b`; times and rotations equal.
fn worst(a: &Take, b: &Take, f: impl Fn(DVec3) -> DVec3) -> f64 {
    let mut w: f64 = 0.0;
    for (e, ta) in a.tracks() {
        let tb = b.track(e).unwrap_or_else(|| panic!("{e} missing"));
        assert_eq!(ta.len(), tb.len(), "{e}");
        for (ka, kb) in ta.keys().iter().zip(tb.keys()) {
            assert_eq!(ka.t, kb.t, "{e}: times unchanged");
            assert!(
                ka.rot.dot(kb.rot).abs() > 1.0 - 1e-12,
                "{e}: rotations unchanged"
            );
            w = w.max(f(ka.pos).distance(kb.pos));
        }
    }
    w
}

/// The built-in humanoid with longer legs, shorter forearms and a longer torso, standing on
/// the same ground.
fn other_proportions(dir: &Path) -> PathBuf {
    let mut g = Gltf::builtin();
    let w = g.world();
    let node = |n: &str| g.node(n);
    let (upper, foot) = (node("upper_leg.L"), node("foot.L"));
    let lift = Vec3::Y * 0.2 * (w[upper].w_axis.y - w[foot].w_axis.y);
    let legs: Vec<usize> = ["lower_leg", "foot", "toes"]
        .iter()
        .flat_map(|b| [node(&format!("{b}.L")), node(&format!("{b}.R"))])
        .collect();
    let arms: Vec<usize> = ["lower_arm", "hand"]
        .iter()
        .flat_map(|b| [node(&format!("{b}.L")), node(&format!("{b}.R"))])
        .collect();
    let torso: Vec<usize> = ["spine", "chest", "neck", "head"]
        .iter()
        .map(|b| node(b))
        .collect();
    g.reshape(
        |i| {
            if legs.contains(&i) {
                1.2
            } else if arms.contains(&i) {
                0.85
            } else if torso.contains(&i) {
                1.1
            } else {
                1.0
            }
        },
        lift,
    );
    g.write(dir, "other")
}

#[test]
fn onto_the_same_rig_nothing_moves() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("same.take.json");
    let (code, err) = retarget(
        Path::new(DEMO),
        Path::new(BUILTIN),
        Path::new(BUILTIN),
        &out,
        &[],
    );
    assert_eq!(code, 0, "{err}");
    let (a, b) = (load(Path::new(DEMO)), load(&out));
    assert!(worst(&a, &b, |p| p) < 1e-9);
    assert_eq!(b.body.as_ref().map(|b| b.name.as_str()), Some("humanoid"));
    // Edits keep the body the take remembers.
    let edited = tmp.path().join("edited.take.json").display().to_string();
    let o = out.display().to_string();
    for args in [
        vec![
            "take",
            "transform",
            &o,
            "--effector",
            "all",
            "--translate",
            "0.1,0,0",
            "--out",
            &edited,
        ],
        vec![
            "take", "layer", "add", &edited, "--name", "x", "--out", &edited,
        ],
    ] {
        let (code, _, err) = airpuppet(&args);
        assert_eq!(code, 0, "{err}");
    }
    let (code, text, _) = airpuppet(&["take", "info", &edited]);
    assert_eq!(code, 0);
    assert!(text.contains("acted on humanoid"), "{text}");
}

#[test]
fn onto_a_uniformly_scaled_rig_every_position_scales_about_the_floor_below_the_hips() {
    let tmp = tempfile::tempdir().unwrap();
    let demo = load(Path::new(DEMO));
    // The built-in rig's rest hips stand above the origin: scaled about the floor point there.
    for k in [0.7f32, 1.3, 100.0] {
        let mut g = Gltf::builtin();
        g.scale_about(k, Vec3::ZERO);
        let rig = g.write(tmp.path(), &format!("scaled{k}"));
        let out = tmp.path().join("scaled.take.json");
        let (code, err) = retarget(Path::new(DEMO), Path::new(BUILTIN), &rig, &out, &[]);
        assert_eq!(code, 0, "{err}");
        let got = load(&out);
        let k = k as f64;
        let w = worst(&demo, &got, |p| p * k);
        assert!(w < 1e-5 * k, "k {k}: {w}");
    }
}

#[test]
fn there_and_back_through_other_proportions_within_a_millimetre() {
    let tmp = tempfile::tempdir().unwrap();
    let other = other_proportions(tmp.path());
    let (there, back) = (
        tmp.path().join("there.take.json"),
        tmp.path().join("back.take.json"),
    );
    let (code, err) = retarget(Path::new(DEMO), Path::new(BUILTIN), &other, &there, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("legs ×"), "{err}");
    let (code, err) = retarget(&there, &other, Path::new(BUILTIN), &back, &[]);
    assert_eq!(code, 0, "{err}");
    let (a, b, c) = (load(Path::new(DEMO)), load(&there), load(&back));
    assert!(
        worst(&a, &b, |p| p) > 0.05,
        "the other rig is not the same body"
    );
    assert!(worst(&a, &c, |p| p) < 1e-3);
    assert_eq!(b.body.as_ref().map(|b| b.name.as_str()), Some("other"));
    assert_eq!(c.body.as_ref().map(|b| b.name.as_str()), Some("humanoid"));
}

/// World position of an effector's joint at rest, from `rig solve`.
fn rest_of(rig: &Path, e: Effector) -> Vec3 {
    let (code, out, err) = airpuppet(&[
        "rig",
        "solve",
        "--rig",
        &rig.display().to_string(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let p = &v["effectors"][e.name()]["position"];
    let f = |i: usize| p[i].as_f64().unwrap() as f32;
    Vec3::new(f(0), f(1), f(2))
}

/// A straight walk on the built-in rig: the root goes forward, the left foot is planted, lifted
/// and planted again further on.
fn walk(dir: &Path) -> (PathBuf, [std::ops::Range<usize>; 2]) {
    let hips = rest_of(Path::new(BUILTIN), Effector::Root);
    let foot = rest_of(Path::new(BUILTIN), Effector::LeftFoot);
    let root: Vec<String> = (0..=20)
        .map(|i| {
            let t = i as f32 * 0.1;
            format!(
                "[{t}, {}, {}, {}, 0, 0, 0, 1]",
                hips.x,
                hips.y - 0.02 * (t * 6.0).sin().abs(),
                hips.z + 0.6 * t
            )
        })
        .collect();
    let mut feet = Vec::new();
    for i in 0..=20 {
        let t = i as f32 * 0.1;
        let (z, y) = match i {
            0..=7 => (foot.z + 0.3, foot.y),
            8..=12 => (
                foot.z + 0.3 + 0.6 * (i - 7) as f32 / 5.0,
                foot.y + 0.1 * ((i - 7) as f32 * 0.6).sin(),
            ),
            _ => (foot.z + 0.9, foot.y),
        };
        feet.push(format!("[{t}, {}, {y}, {z}, 0, 0, 0, 1]", foot.x));
    }
    let text = format!(
        r#"{{"format": "airpuppet.take", "version": 1, "name": "walk", "tracks": {{"root": {{"keys": [{}]}}, "left_foot": {{"keys": [{}]}}}}}}"#,
        root.join(","),
        feet.join(",")
    );
    let path = dir.join("walk.take.json");
    std::fs::write(&path, text).unwrap();
    (path, [0..8, 13..21])
}

#[test]
fn feet_on_the_ground_stay_on_the_targets_ground_without_sliding() {
    let tmp = tempfile::tempdir().unwrap();
    let (walk, planted) = walk(tmp.path());
    let other = other_proportions(tmp.path());
    let ground = rest_of(&other, Effector::LeftFoot).y as f64;
    let out = tmp.path().join("walk_other.take.json");
    let (code, err) = retarget(&walk, Path::new(BUILTIN), &other, &out, &[]);
    assert_eq!(code, 0, "{err}");
    let feet = load(&out);
    let keys = feet.track(Effector::LeftFoot).unwrap().keys();
    for contact in &planted {
        let first = keys[contact.start].pos;
        for k in &keys[contact.clone()] {
            assert!(
                (k.pos.y - ground).abs() < 1e-5,
                "at {}: y {} vs ground {ground}",
                k.t,
                k.pos.y
            );
            let slide = DVec3::new(k.pos.x - first.x, 0.0, k.pos.z - first.z).length();
            assert!(slide < 1e-6, "at {}: slid {slide} m", k.t);
        }
    }
    assert!(
        keys[10].pos.y > ground + 0.05,
        "the lifted foot stays lifted"
    );
    // The stride grows with the legs.
    let stride = |t: &Take| {
        let k = t.track(Effector::LeftFoot).unwrap().keys();
        k[20].pos.z - k[0].pos.z
    };
    let ratio = stride(&feet) / stride(&load(&walk));
    assert!(ratio > 1.05, "stride ×{ratio}");
}

/// `take export TAKE --format bvh [--rig RIG] [--retarget] --out OUT`; gives stderr.
fn export_bvh(take: &str, rig: Option<&str>, retarget: bool, out: &str) -> String {
    let mut args = vec!["take", "export", take, "--format", "bvh", "--out", out];
    if let Some(r) = rig {
        args.extend(["--rig", r]);
    }
    if retarget {
        args.push("--retarget");
    }
    let (code, _, err) = airpuppet(&args);
    assert_eq!(code, 0, "{args:?}: {err}");
    err
}

#[test]
fn export_retargets_when_asked_and_notes_another_body_otherwise() {
    let tmp = tempfile::tempdir().unwrap();
    let d = |n: &str| tmp.path().join(n).display().to_string();
    let read = |n: &str| std::fs::read(d(n)).unwrap();
    let other = other_proportions(tmp.path()).display().to_string();
    // The demo take remembers no body: it is taken as acted on the built-in humanoid.
    let err = export_bvh(DEMO, Some(&other), true, &d("a.bvh"));
    assert!(err.contains("does not say which body"), "{err}");
    let (code, err) = retarget(
        Path::new(DEMO),
        Path::new(BUILTIN),
        Path::new(&other),
        Path::new(&d("r.take.json")),
        &[],
    );
    assert_eq!(code, 0, "{err}");
    let err = export_bvh(&d("r.take.json"), Some(&other), false, &d("b.bvh"));
    assert!(!err.contains("note"), "{err}");
    assert_eq!(read("a.bvh"), read("b.bvh"));
    // Acted on the other body, exported on the built-in: a note, or the retargeted take.
    let err = export_bvh(&d("r.take.json"), None, false, &d("c.bvh"));
    assert!(
        err.contains("acted on other") && err.contains("--retarget"),
        "{err}"
    );
    export_bvh(&d("r.take.json"), None, true, &d("d.bvh"));
    let (code, err) = retarget(
        Path::new(&d("r.take.json")),
        Path::new(&other),
        Path::new(BUILTIN),
        Path::new(&d("e.take.json")),
        &[],
    );
    assert_eq!(code, 0, "{err}");
    export_bvh(&d("e.take.json"), None, false, &d("e.bvh"));
    assert_eq!(read("d.bvh"), read("e.bvh"));
    assert_ne!(read("c.bvh"), read("d.bvh"));
}

#[test]
fn bad_rigs_and_maps_are_refused_naming_the_file_and_writing_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let p = |n: &str| tmp.path().join(n);
    let two_joints = p("stick.gltf");
    std::fs::write(
        &two_joints,
        r#"{"asset":{"version":"2.0"},"nodes":[{"name":"a","children":[1]},{"name":"b","translation":[0,1,0]}],"skins":[{"joints":[0,1]}]}"#,
    )
    .unwrap();
    let bad_map = p("bad.bonemap.json");
    std::fs::write(&bad_map, r#"{"bones":{"left_hand":"no_such_joint"}}"#).unwrap();
    let good_map = p("good.bonemap.json");
    std::fs::write(&good_map, r#"{"bones":{"left_hand":"hand.L"}}"#).unwrap();
    let cargo = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml"));
    let builtin = Path::new(BUILTIN);
    let map = |m: &Path| m.display().to_string();
    /// What, RIG_A, RIG_B, extra arguments, what the one line of stderr must name.
    type Case<'a> = (&'a str, &'a Path, &'a Path, Vec<String>, Vec<String>);
    let cases: Vec<Case> = vec![
        (
            "not glTF",
            cargo,
            builtin,
            vec![],
            vec![cargo.display().to_string(), "not a glTF".into()],
        ),
        (
            "not glTF (to)",
            builtin,
            cargo,
            vec![],
            vec![cargo.display().to_string(), "not a glTF".into()],
        ),
        (
            "no humanoid",
            builtin,
            &two_joints,
            vec![],
            vec![
                two_joints.display().to_string(),
                "left_hand".into(),
                "hips".into(),
            ],
        ),
        (
            "missing rig",
            builtin,
            Path::new("no/such.glb"),
            vec![],
            vec!["no/such.glb".into()],
        ),
        (
            "map names a missing joint",
            builtin,
            builtin,
            vec!["--map-to".into(), map(&bad_map)],
            vec![map(&bad_map), "no_such_joint".into(), "humanoid.glb".into()],
        ),
        (
            "map-from names a missing joint",
            builtin,
            builtin,
            vec!["--map-from".into(), map(&bad_map)],
            vec![map(&bad_map), "no_such_joint".into()],
        ),
        (
            "missing map",
            builtin,
            builtin,
            vec!["--map-to".into(), map(&p("none.json"))],
            vec!["none.json".into()],
        ),
    ];
    for (what, from, to, extra, needles) in cases {
        for existing in [false, true] {
            let out = p("out.take.json");
            let _ = std::fs::remove_file(&out);
            if existing {
                std::fs::write(&out, "keep me").unwrap();
            }
            let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
            let (code, err) = retarget(Path::new(DEMO), from, to, &out, &extra);
            assert_eq!(code, 2, "{what}: {err}");
            assert_eq!(err.lines().count(), 1, "{what}: {err}");
            for n in &needles {
                assert!(err.contains(n.as_str()), "{what}: {err:?} lacks {n:?}");
            }
            match existing {
                true => assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me", "{what}"),
                false => assert!(!out.exists(), "{what}: wrote {}", out.display()),
            }
        }
    }
    // A take that the rescaling would carry beyond the scene's bounds (10 km): onto a rig a
    // hundred times the size, a root 150 m away lands 15 km away.
    let far = p("far.take.json");
    std::fs::write(
        &far,
        r#"{"format": "airpuppet.take", "version": 2, "name": "far", "tracks": {"root": {"keys": [[0, 0, 0.95, 0, 0, 0, 0, 1], [60, 0, 0.95, 150, 0, 0, 0, 1]]}}}"#,
    )
    .unwrap();
    let mut g = Gltf::builtin();
    g.scale_about(100.0, Vec3::ZERO);
    let giant = g.write(tmp.path(), "giant");
    let out = p("far_out.take.json");
    let (code, err) = retarget(&far, builtin, &giant, &out, &[]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("far.take.json") && err.contains("root"),
        "{err}"
    );
    assert!(!out.exists());
    // A valid override is taken.
    let out = p("ok.take.json");
    let (code, err) = retarget(
        Path::new(DEMO),
        builtin,
        builtin,
        &out,
        &["--map-to", &map(&good_map)],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.exists());
}

#[test]
fn layers_go_there_and_back_with_the_base() {
    let tmp = tempfile::tempdir().unwrap();
    let d = |n: &str| tmp.path().join(n).display().to_string();
    let log = d("reach.log");
    std::fs::write(&log, "0, 0.5, 1.2, 0.3, 0, 0, 0\n0.5, 0.55, 1.3, 0.35, 10, 0, 0\n0.5, 0.5, 1.25, 0.4, 0, 20, 0\n").unwrap();
    let offsets = d("offsets.log");
    std::fs::write(
        &offsets,
        "0, 0, 0.05, 0, 0, 0, 0\n1, 0.02, 0.1, 0, 0, 0, 0\n",
    )
    .unwrap();
    for args in [
        vec![
            "take",
            "layer",
            "add",
            DEMO,
            "--name",
            "fix",
            "--mode",
            "override",
            "--out",
            &d("l1.take.json"),
        ],
        vec![
            "take",
            "layer",
            "import-log",
            &d("l1.take.json"),
            "--layer",
            "fix",
            "--effector",
            "left_hand",
            &log,
            "--at",
            "1",
            "--out",
            &d("l2.take.json"),
        ],
        vec![
            "take",
            "layer",
            "add",
            &d("l2.take.json"),
            "--name",
            "lift",
            "--mode",
            "additive",
            "--out",
            &d("l3.take.json"),
        ],
        vec![
            "take",
            "layer",
            "import-log",
            &d("l3.take.json"),
            "--layer",
            "lift",
            "--effector",
            "right_foot",
            &offsets,
            "--at",
            "2",
            "--out",
            &d("layered.take.json"),
        ],
    ] {
        let (code, _, err) = airpuppet(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
    }
    let other = other_proportions(tmp.path());
    let (layered, there, back) = (
        tmp.path().join("layered.take.json"),
        tmp.path().join("there.take.json"),
        tmp.path().join("back.take.json"),
    );
    let (code, err) = retarget(&layered, Path::new(BUILTIN), &other, &there, &[]);
    assert_eq!(code, 0, "{err}");
    let (code, err) = retarget(&there, &other, Path::new(BUILTIN), &back, &[]);
    assert_eq!(code, 0, "{err}");
    let (a, b, c) = (load(&layered), load(&there), load(&back));
    assert_eq!(b.layers().len(), 2);
    for ((la, lb), lc) in a.layers().iter().zip(b.layers()).zip(c.layers()) {
        assert_eq!((&la.name, la.mode), (&lb.name, lb.mode));
        for (e, ta) in la.tracks() {
            let (tb, tc) = (lb.track(e).unwrap(), lc.track(e).unwrap());
            let moved = ta
                .keys()
                .iter()
                .zip(tb.keys())
                .map(|(x, y)| x.pos.distance(y.pos))
                .fold(0.0, f64::max);
            assert!(
                moved > 1e-3,
                "{} {e}: the layer's track was not rescaled",
                la.name
            );
            for (x, z) in ta.keys().iter().zip(tc.keys()) {
                assert!(x.pos.distance(z.pos) < 1e-3, "{} {e} at {}", la.name, x.t);
            }
        }
    }
}
