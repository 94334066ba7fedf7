//! Recording uses the source's timestamps: a capture played in real time to a fast and to a
//! throttled consumer gives the same keys, and the same keys as the headless command.

mod input_common;
use input_common::{self as common, record, succeeded};

use std::path::{Path, PathBuf};
use std::time::Duration;

use airpuppet::core::filter::FilterParams;
use airpuppet::core::hand::SceneMapping;
use airpuppet::core::recorder::Recorder;
use airpuppet::core::reduce::Reduction;
use airpuppet::core::{Effector, Key};
use airpuppet::input::capture::CaptureReader;
use airpuppet::input::pipeline::HandPipeline;
use airpuppet::input::replay::{ReplayPlayer, ReplayState};

/// A capture of `n` frames at 120 Hz: a hand sweeping in a circle with a little noise, the
/// greeting and malformed lines mixed in.
fn write_capture(path: &Path, n: usize) {
    let mut lines = vec![common::GREETING.to_owned()];
    for i in 0..n {
        let us = 7_000_000 + i as u64 * 8333;
        let a = i as f64 * 0.05;
        let noise = ((i * 7919) % 13) as f64 * 0.05;
        let msg = common::frame(us, 100.0 * a.cos() + noise).replace(
            "250.0,-10.0",
            &format!("{:.3},{:.3}", 250.0 + 80.0 * a.sin(), -10.0 + noise),
        );
        lines.push(msg);
        if i % 17 == 5 {
            lines.push(common::MALFORMED[i % 4].to_owned());
        }
    }
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
}

fn record_realtime(path: &Path, poll_every: Duration) -> Vec<Key> {
    let player = ReplayPlayer::start(path, SceneMapping::default(), 1.0, 1024).unwrap();
    let mut pipeline =
        HandPipeline::new(None, Some(FilterParams::default()), SceneMapping::default());
    let mut rec = Recorder::new();
    let mut frames = Vec::new();
    loop {
        let ended = player.state() == ReplayState::Ended;
        frames.clear();
        player.drain_into(&mut frames);
        for f in &frames {
            if let Some(s) = pipeline.process(f) {
                rec.push(s.t, s.palm_scene, s.rot);
            }
        }
        if ended {
            break;
        }
        // The consumer's own pace: a fast render loop or a slow one.
        std::thread::sleep(poll_every);
    }
    assert_eq!(player.dropped(), 0);
    rec.finish(Reduction::default()).unwrap().keys().to_vec()
}

fn record_headless(path: &Path) -> Vec<Key> {
    let mut reader = CaptureReader::open(path, SceneMapping::default()).unwrap();
    let mut pipeline =
        HandPipeline::new(None, Some(FilterParams::default()), SceneMapping::default());
    let mut rec = Recorder::new();
    while let Some(f) = reader.next_frame().unwrap() {
        if let Some(s) = pipeline.process(&f) {
            rec.push(s.t, s.palm_scene, s.rot);
        }
    }
    rec.finish(Reduction::default()).unwrap().keys().to_vec()
}

#[test]
fn fast_and_throttled_consumers_record_identical_keys() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sweep.jsonl");
    write_capture(&path, 120);
    let p2 = path.clone();
    let slow = std::thread::spawn(move || record_realtime(&p2, Duration::from_millis(70)));
    let fast = record_realtime(&path, Duration::from_millis(1));
    let slow = slow.join().unwrap();
    let headless = record_headless(&path);
    assert!(
        fast.len() > 10,
        "a moving hand gives many keys: {}",
        fast.len()
    );
    assert_eq!(fast, slow, "15 fps and 1000 fps consumers");
    assert_eq!(fast, headless, "real time and as fast as possible");
    assert_eq!(fast[0].t, 0.0);
    let span = 119.0 * 8333e-6;
    assert!(
        (fast.last().unwrap().t - span).abs() < 1e-9,
        "times are the source's"
    );
}

/// Flags that keep every sample of a raw recording as a key.
const EVERY_SAMPLE: &str = "--no-filter --reduce threshold --precision 1e-9";

/// A temporary folder holding a sweep capture of `n` frames (see [`write_capture`]) and its
/// `replay:` source.
fn sweep(n: usize) -> (tempfile::TempDir, PathBuf, String) {
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("sweep.jsonl");
    write_capture(&cap, n);
    let replay = common::replay(&cap);
    (dir, cap, replay)
}

#[test]
fn record_command_writes_the_keys_of_the_pipeline() {
    let (dir, cap, replay) = sweep(120);
    let take = dir.path().join("t.take.json");
    succeeded(&record(&replay, "right_hand", &take, ""));
    let t = airpuppet::io::take_file::load(&take).unwrap();
    let keys = t.track(Effector::RightHand).unwrap().keys().to_vec();
    let want = record_headless(&cap);
    assert_eq!(keys.len(), want.len(), "the command runs the same pipeline");
    for (k, w) in keys.iter().zip(&want) {
        assert!(
            (k.t - w.t).abs() < 1e-12 && (k.pos - w.pos).length() < 1e-12,
            "{k:?} vs {w:?}"
        );
    }
    // Raw, every sample kept, another mapping: keys are exactly offset + gain * mm / 1000.
    let mapped = format!("{EVERY_SAMPLE} --leap-gain 2 --leap-offset 1,-0.5,0.25");
    succeeded(&record(&replay, "left_hand", &take, &mapped));
    let t = airpuppet::io::take_file::load(&take).unwrap();
    let keys = t.track(Effector::LeftHand).unwrap().keys();
    assert_eq!(keys.len(), 120);
    let x0 = 100.0; // frame 0: x = 100 cos 0 + 0 noise, y = 250, z = -10
    let want = glam::DVec3::new(
        1.0 + 2.0 * x0 / 1000.0,
        -0.5 + 2.0 * 250.0 / 1000.0,
        0.25 + 2.0 * -10.0 / 1000.0,
    );
    assert!(
        (keys[0].pos - want).length() < 1e-6,
        "{} vs {want}",
        keys[0].pos
    );
    assert!((keys[119].t - 119.0 * 8333e-6).abs() < 1e-9);
    // --duration counts the capture's own seconds.
    let more = format!("{EVERY_SAMPLE} --duration 0.5");
    succeeded(&record(&replay, "head", &take, &more));
    let t = airpuppet::io::take_file::load(&take).unwrap();
    let end = t.track(Effector::Head).unwrap().end_time();
    assert!(end <= 0.5 && end > 0.49, "{end}");
}

#[test]
fn record_into_a_base_take_overwrites_the_segment() {
    let (dir, _, replay) = sweep(120);
    let base = dir.path().join("base.take.json");
    succeeded(&record(&replay, "left_hand", &base, EVERY_SAMPLE));
    let out_path = dir.path().join("out.take.json");
    let b = base.display();
    let segment = format!("--base {b} --start 0.25 --end 0.5 --duration 0.1 {EVERY_SAMPLE}");
    succeeded(&record(&replay, "left_hand", &out_path, &segment));
    let old = airpuppet::io::take_file::load(&base).unwrap();
    let new = airpuppet::io::take_file::load(&out_path).unwrap();
    let (old, new) = (
        old.track(Effector::LeftHand).unwrap(),
        new.track(Effector::LeftHand).unwrap(),
    );
    let before: Vec<_> = old.keys().iter().filter(|k| k.t < 0.25).collect();
    let after: Vec<_> = old.keys().iter().filter(|k| k.t > 0.5).collect();
    assert_eq!(
        new.keys()[..before.len()].iter().collect::<Vec<_>>(),
        before
    );
    assert_eq!(
        new.keys()[new.len() - after.len()..]
            .iter()
            .collect::<Vec<_>>(),
        after
    );
    // The recording (0.1 s, 13 samples) sits at 0.25 s: the hand at its first frame.
    let first_new = &new.keys()[before.len()];
    assert!((first_new.t - 0.25).abs() < 1e-12);
    assert!((first_new.pos - old.keys()[0].pos).length() < 1e-9);
    assert_eq!(new.len(), before.len() + 13 + after.len());
    // A new effector in the base: its track starts at the segment start.
    let segment = format!("--base {b} --start 2 --end -1 {EVERY_SAMPLE}");
    succeeded(&record(&replay, "root", &out_path, &segment));
    let t = airpuppet::io::take_file::load(&out_path).unwrap();
    assert_eq!(t.track(Effector::Root).unwrap().start_time(), 2.0);
    assert!(
        t.track(Effector::LeftHand).is_some(),
        "the other tracks are kept"
    );
}

#[test]
fn record_refuses_bad_input_with_exit_2() {
    let (dir, _, replay) = sweep(20);
    let out = dir.path().join("o.take.json");
    let base_is_out = format!("--base {}", out.display());
    let missing = common::replay(&dir.path().join("nope.jsonl"));
    // (source, effector, further arguments, what the message names)
    let cases = [
        (&*replay, "left_elbow", "", "left_elbow"),
        ("kinect", "head", "", "kinect"),
        (&missing, "head", "", "nope.jsonl"),
        (&replay, "head", "--hand left", "left"),
        (&replay, "head", "--start 1", "--base"),
        (&replay, "head", &base_is_out, "--start"),
        (&replay, "head", "--precision 0", "--precision"),
        (&replay, "head", "--min-cutoff -1", "--min-cutoff"),
        (&replay, "head", "--leap-offset 1,2", "--leap-offset"),
        (&replay, "head", "--duration nan", "--duration"),
        ("mouse", "head", "", "mouse"),
    ];
    for (source, effector, more, needle) in cases {
        let args = (source, effector, more);
        let r = record(source, effector, &out, more);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        let last = err.trim().lines().last().unwrap_or("");
        assert!(
            last.starts_with("airpuppet: ") && last.contains(needle),
            "{args:?}: {err}"
        );
    }
    assert!(!out.exists(), "nothing written on bad input");
}

#[test]
fn live_recording_keeps_the_service_timestamps() {
    let (l, port) = common::listener();
    // 60 frames spanning 0.49 s of source time, sent as fast as the socket allows.
    let frames = common::frames(2_000_000, 60, 0.0);
    let (_server, _seen) = common::serve(l, vec![(common::with_noise(&frames), common::End::Hold)]);
    let dir = tempfile::tempdir().unwrap();
    let take = dir.path().join("live.take.json");
    let url = format!("leap:{}", common::leap_url(port));
    let more = format!("--duration 1.5 {EVERY_SAMPLE}");
    succeeded(&record(&url, "right_hand", &take, &more));
    let t = airpuppet::io::take_file::load(&take).unwrap();
    let keys = t.track(Effector::RightHand).unwrap().keys();
    assert_eq!(keys.len(), 60);
    assert!(
        (keys[59].t - 59.0 * 8333e-6).abs() < 1e-9,
        "source time, not wall time: {}",
        keys[59].t
    );
}

#[test]
fn live_recording_without_a_service_fails_with_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    let take = dir.path().join("none.take.json");
    let url = format!("leap:{}", common::unanswered_url());
    let r = record(&url, "head", &take, "--duration 0.5");
    assert_eq!(
        r.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(!take.exists());
}
