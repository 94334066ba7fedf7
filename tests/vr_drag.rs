//! The path drag in VR end to end (DESIGN §3.9): the real binary against the headless OpenXR
//! runtime with Touch controllers. The trigger pulled within 3 cm of a point of the right-hand
//! path of the demo take's first cycle grabs it, the controller moves by a known displacement, the release
//! commits, and the take saved at exit shows the key there moved by that displacement in
//! scene space and every key outside the falloff unchanged; with the thumbstick held up during
//! the drag, the moved span is wider. Without the OpenXR loader, the tests skip with a notice.

#[macro_use]
mod vr_common;

use std::path::{Path, PathBuf};

use airpuppet::core::{Effector, Key, Take, Track};
use airpuppet::io::take_file;
use airpuppet::xr::view::Placement;
use glam::{DVec3, Vec3};
use vr_common::*;

/// The falloff a drag starts with (the editor's default).
const W: f64 = 0.5;
/// How far the controller moves during the drag, stage space, metres.
const BY_STAGE: Vec3 = Vec3::new(0.06, 0.08, -0.04);

/// The demo take's first two seconds, written to `dir`: the demo loops every 2 s, so over
/// the whole take each point of a path lies on it once a cycle; in one cycle, once.
fn first_cycle(dir: &Path) -> (PathBuf, Take) {
    let text = std::fs::read_to_string(demo_path()).expect("demo take");
    let mut json: serde_json::Value = serde_json::from_str(&text).expect("demo take parses");
    for track in json["tracks"].as_object_mut().expect("tracks").values_mut() {
        let keys = track["keys"].as_array_mut().expect("keys");
        keys.retain(|k| k[0].as_f64().is_some_and(|t| t < 2.05));
    }
    let path = dir.join("cycle.take.json");
    std::fs::write(&path, json.to_string()).expect("writing the take");
    let take = take_file::load(&path).expect("the first cycle loads");
    (path, take)
}

/// A key of the right-hand path to grab: well inside the take (W on both sides),
/// far from every effector cube at the playhead (t = 0, where a grab takes the cube) and
/// from every other path, and with no other stretch of its own path within the grab radius.
fn grab_key(take: &Take) -> Key {
    let track = take.track(Effector::RightHand).expect("right-hand track");
    let cubes: Vec<Vec3> = take.sample(0.0).iter().flatten().map(|(p, _)| *p).collect();
    let samples = |t: &Track| -> Vec<(f64, DVec3)> {
        let (a, b) = (t.start_time(), t.end_time());
        let n = ((b - a) * 120.0).ceil() as usize;
        (0..=n)
            .map(|i| {
                let s = a + (b - a) * i as f64 / n as f64;
                (s, t.sample(s).0)
            })
            .collect()
    };
    let others: Vec<DVec3> = Effector::ALL
        .iter()
        .filter(|e| **e != Effector::RightHand)
        .filter_map(|e| take.track(*e))
        .flat_map(|t| samples(t).into_iter().map(|(_, p)| p))
        .collect();
    let own = samples(track);
    let (start, end) = (track.start_time(), track.end_time());
    track
        .keys()
        .iter()
        .find(|k| {
            k.t > start + W + 0.2
                && k.t < end - W - 0.2
                && cubes.iter().all(|c| c.distance(k.pos.as_vec3()) > 0.2)
                && others.iter().all(|p| p.distance(k.pos) > 0.08)
                && own
                    .iter()
                    .all(|(t, p)| (t - k.t).abs() < 0.15 || p.distance(k.pos) > 0.05)
        })
        .copied()
        .expect("a right-hand key away from the cubes and the other paths")
}

/// Runs `airpuppet vr TAKE` with the right controller at `at` (stage space): trigger pulled at
/// 0.6 s, moved by [`BY_STAGE`] from 0.9 s to 1.7 s, released at 2.2 s; the thumbstick at
/// `stick_y` from 0.95 s to 1.9 s. Returns the saved take and stderr.
fn drag_in_vr(take: &Path, at: Vec3, stick_y: f32) -> (Take, String) {
    let to = at + BY_STAGE;
    let key = |t: f64, p: Vec3, trigger: f32, stick: f32| {
        serde_json::json!({"t": t, "pos": [p.x, p.y, p.z], "trigger": trigger,
            "thumbstick": [0.0, stick]})
    };
    let right = vec![
        key(0.0, at, 0.0, 0.0),
        key(0.5, at, 0.0, 0.0),
        key(0.6, at, 1.0, 0.0),
        key(0.9, at, 1.0, 0.0),
        key(0.95, at, 1.0, stick_y),
        key(1.7, to, 1.0, stick_y),
        key(1.9, to, 1.0, stick_y),
        key(1.95, to, 1.0, 0.0),
        key(2.1, to, 1.0, 0.0),
        key(2.2, to, 0.0, 0.0),
    ];
    let h = Headless::new().with_right_motion(false, right);
    let Saved {
        out, stderr, take, ..
    } = h.run_saving(&[take.to_str().expect("utf-8 path"), "--exit-after", "3"]);
    assert!(
        stderr.contains("dragged right_hand"),
        "the drag committed: {stderr}"
    );
    assert!(!stderr.contains("grabbed"), "no cube was grabbed: {stderr}");
    h.assert_no_violations();
    h.assert_xr_valid(&out);
    (take, stderr)
}

fn stage(p: DVec3) -> Vec3 {
    Placement::default()
        .stage_from_scene()
        .transform_point3(p.as_vec3())
}

/// The displacement in scene space for [`BY_STAGE`].
fn by_scene() -> DVec3 {
    Placement::default()
        .scene_from_stage()
        .transform_vector3(BY_STAGE)
        .as_dvec3()
}

fn bits(k: &Key) -> [u64; 8] {
    let (p, r) = (k.pos, k.rot);
    [k.t, p.x, p.y, p.z, r.x, r.y, r.z, r.w].map(f64::to_bits)
}

/// The original keys that the saved track no longer has bit for bit.
fn moved(before: &Track, after: &Track) -> Vec<Key> {
    let kept: std::collections::HashSet<[u64; 8]> = after.keys().iter().map(bits).collect();
    before
        .keys()
        .iter()
        .filter(|k| !kept.contains(&bits(k)))
        .copied()
        .collect()
}

/// The demo's first cycle dragged in VR from its [`grab_key`] with the thumbstick at
/// `stick_y`: the take before, the grabbed key, the saved take and stderr.
fn drag_first_cycle(stick_y: f32) -> (Take, Key, Take, String) {
    let dir = tempfile::tempdir().expect("temp dir");
    let (file, take) = first_cycle(dir.path());
    let k = grab_key(&take);
    let (saved, stderr) = drag_in_vr(&file, stage(k.pos), stick_y);
    (take, k, saved, stderr)
}

#[test]
fn a_trigger_on_a_path_grabs_it_and_the_controller_drags_the_key() {
    need_runtime!();
    let (take, k, saved, _) = drag_first_cycle(0.0);
    let before = take.track(Effector::RightHand).expect("track");
    let after = saved.track(Effector::RightHand).expect("saved track");
    // The key nearest the grabbed time moved by the controller's displacement, in scene space.
    let near = after
        .keys()
        .iter()
        .min_by(|a, b| (a.t - k.t).abs().total_cmp(&(b.t - k.t).abs()))
        .expect("keys");
    assert!(
        (near.t - k.t).abs() < 0.01,
        "grabbed at {} s, not {}",
        near.t,
        k.t
    );
    let want = before.sample(near.t).0 + by_scene();
    let off = near.pos.distance(want);
    assert!(
        off < 0.003,
        "the grabbed key is {:.1} mm from where the controller took it",
        off * 1000.0
    );
    // Only keys within the falloff moved; every other key, of every track, is bit-identical.
    let moved = moved(before, after);
    assert!(!moved.is_empty());
    for m in &moved {
        assert!(
            (m.t - k.t).abs() <= W + 0.01,
            "the key at {} s moved, outside {} ± {W} s",
            m.t,
            k.t
        );
    }
    assert!(after.keys().len() <= before.keys().len() + 1);
    for e in Effector::ALL
        .into_iter()
        .filter(|e| *e != Effector::RightHand)
    {
        let keys = |t: &Take| t.track(e).map(|t| t.keys().to_vec());
        assert_eq!(keys(&take), keys(&saved), "{e}");
    }
}

#[test]
fn the_thumbstick_up_during_a_drag_widens_the_moved_span() {
    need_runtime!();
    let (take, k, saved, stderr) = drag_first_cycle(1.0);
    assert!(
        stderr.contains("keys move)"),
        "the falloff changed: {stderr}"
    );
    let before = take.track(Effector::RightHand).expect("track");
    let moved = moved(
        before,
        saved.track(Effector::RightHand).expect("saved track"),
    );
    // Without the thumbstick the keys within W of the grab move (the test above); held up
    // for about a second, more keys move, some of them farther than W from it.
    let within_w = before
        .keys()
        .iter()
        .filter(|x| (x.t - k.t).abs() < W)
        .count();
    assert!(
        moved.len() > within_w,
        "{} keys moved, {within_w} within the starting falloff",
        moved.len()
    );
    assert!(
        moved.iter().any(|m| (m.t - k.t).abs() > W + 0.05),
        "no key beyond {W} s moved"
    );
}
