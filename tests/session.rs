//! The editing session without a window: the whole record -> overwrite -> smooth -> undo flow,
//! grabs, tracking loss and mouse recordings, driven by time-stamped samples and commands as
//! every front end drives it, checked on the take and on the effects it returns.

use airpuppet::core::demo::{demo_take, RestTargets};
use airpuppet::core::edit::{Smoothing, SmoothingMethod};
use airpuppet::core::hand::{HandSample, Handedness};
use airpuppet::core::reduce::Reduction;
use airpuppet::core::{Effector, Take, Track};
use airpuppet::editor::document::Document;
use airpuppet::editor::follow::Offset;
use airpuppet::editor::{Command, Effect, Input, Session, SessionOptions};
use glam::{Quat, Vec3};

const E: Effector = Effector::RightHand;

/// Every sample kept: the tests compare the recorded motion itself.
const ALL_SAMPLES: Reduction = Reduction::None;

fn session(take: Take, options: SessionOptions) -> Session {
    let mut doc = Document::new(take);
    doc.mark_saved();
    Session::new(doc, options)
}

/// A session on `take` with the effector from the hand at zero offset (and `options`),
/// recording [`E`] from t = 0.
fn recording_at_zero_offset(take: Take, options: SessionOptions) -> Session {
    let mut s = session(
        take,
        SessionOptions {
            offset: Offset::Zero,
            ..options
        },
    );
    s.command(Command::Select(E), 0.0);
    s.command(Command::Record, 0.0);
    s
}

fn hand(t: f64, id: i64, p: Vec3, grab: f32) -> HandSample {
    HandSample {
        t,
        id,
        handedness: Handedness::Right,
        palm_source: p * 1000.0,
        palm_scene: p,
        rot: Quat::IDENTITY,
        grab,
        pinch: 0.0,
    }
}

fn messages(effects: &[Effect]) -> Vec<String> {
    effects
        .iter()
        .filter_map(|e| match e {
            Effect::Message { text, .. } => Some(text.clone()),
            _ => None,
        })
        .collect()
}

fn keys_outside(track: &Track, start: f64, end: f64) -> Vec<airpuppet::core::Key> {
    track
        .keys()
        .iter()
        .filter(|k| k.t < start || k.t > end)
        .copied()
        .collect()
}

#[test]
fn record_overwrite_smooth_and_undo_through_the_session() {
    let take = demo_take(&RestTargets::default());
    let original = take.track(E).expect("right hand").clone();
    let mut s = session(
        take,
        SessionOptions {
            reduction: ALL_SAMPLES,
            ..SessionOptions::default()
        },
    );
    s.command(Command::Select(E), 0.0);
    s.command(Command::SetTime(1.0), 0.0);
    s.command(Command::SegmentStart, 0.0);
    s.command(Command::SetTime(2.0), 0.0);
    s.command(Command::SegmentEnd, 0.0);
    let place = Vec3::new(0.4, 1.3, 0.1);
    s.places[E.index()] = (place, Quat::IDENTITY);
    s.command(Command::Record, 0.5);
    let started = s.drain_effects();
    assert!(started.contains(&Effect::RecordingStarted {
        effector: E,
        start: 1.0,
        end: Some(2.0),
        segment: true,
        layer: None,
    }));
    assert_eq!(s.time(), 1.0, "recording starts at the segment start");
    // 1.5 s of a hand moving +x at 0.2 m/s, on its own clock (starting at 100 s), fed at
    // 120 Hz while the caller's clock runs at another rate: the segment fills on the source
    // clock and the recording finishes by itself.
    let origin = Vec3::new(-0.3, 1.0, 0.2);
    let mut recorded = 0;
    for i in 0..180 {
        let t = 100.0 + i as f64 / 120.0;
        let p = origin + Vec3::X * (0.2 * (t - 100.0)) as f32;
        s.hand_sample(hand(t, 3, p, 0.0), false, 0.5 + i as f64 / 30.0);
        recorded += s
            .drain_effects()
            .iter()
            .filter(|e| matches!(e, Effect::Recorded(_)))
            .count();
        if s.recording().is_none() {
            break;
        }
    }
    assert!(
        s.recording().is_none(),
        "the segment end finishes the recording"
    );
    assert_eq!(
        recorded, 121,
        "one journal line per sample up to the segment end"
    );
    assert_eq!(s.doc.undo_label(), Some("overwrite right_hand"));
    let over = s.take().track(E).expect("track").clone();
    // Inside the segment the effector followed the hand from where it was.
    let (p, _) = over.sample(1.5);
    let expected = place + Vec3::X * 0.1;
    assert!(
        (p.as_vec3() - expected).length() < 0.006,
        "{p} vs {expected}"
    );
    assert_eq!(
        keys_outside(&over, 1.0, 2.0),
        keys_outside(&original, 1.0, 2.0),
        "keys outside the segment are untouched"
    );
    // Smoothing the splice (blend) changes only keys inside the segment.
    s.command(Command::Smooth(SmoothingMethod::Blend.with(0.3, 10.0)), 7.0);
    assert!(messages(&s.drain_effects())
        .iter()
        .any(|m| m.contains("smoothed the last overwrite (blend)")));
    let smoothed = s.take().track(E).expect("track").clone();
    assert_ne!(smoothed, over);
    assert_eq!(
        keys_outside(&smoothed, 1.0, 2.0),
        keys_outside(&original, 1.0, 2.0)
    );
    // The seam meets the old motion.
    let before = original.sample(1.0).0;
    assert!((smoothed.sample(1.0).0 - before).length() < 1e-3);
    // A second smooth has nothing left to smooth.
    s.command(Command::Smooth(Smoothing::Blend { window: 0.3 }), 7.1);
    assert!(s
        .drain_effects()
        .iter()
        .any(|e| matches!(e, Effect::Message { error: true, .. })));
    s.command(Command::Undo, 8.0);
    assert_eq!(s.take().track(E), Some(&over));
    s.command(Command::Undo, 8.1);
    assert_eq!(s.take().track(E), Some(&original));
    s.command(Command::Redo, 8.2);
    assert_eq!(s.take().track(E), Some(&over));
}

#[test]
fn a_lost_hand_holds_and_the_returning_hand_continues_without_a_jump() {
    let mut s = recording_at_zero_offset(
        Take::new("t"),
        SessionOptions {
            reduction: ALL_SAMPLES,
            ..SessionOptions::default()
        },
    );
    // 0.5 s moving +x, then 0.9 s of frames without the hand, then the hand back 2 m away
    // under a new id, moving +x again.
    let mut t = 0.0;
    while t <= 0.5 {
        s.hand_sample(
            hand(t, 1, Vec3::new(t as f32 * 0.2, 1.0, 0.0), 0.0),
            false,
            t,
        );
        t += 1.0 / 120.0;
    }
    let held = s.recording().expect("recording").pose().0;
    let lost_at = t - 1.0 / 120.0;
    while t < lost_at + 0.9 {
        s.hand_missing(t, t);
        s.tick(t);
        t += 1.0 / 120.0;
    }
    let effects = s.drain_effects();
    assert!(
        messages(&effects).iter().any(|m| m.contains("hand lost")),
        "{effects:?}"
    );
    assert!(s.hand_lost());
    let back = t;
    while t < back + 0.5 {
        let x = 2.0 + (t - back) as f32 * 0.2;
        s.hand_sample(hand(t, 9, Vec3::new(x, 1.0, 0.0), 0.0), false, t);
        t += 1.0 / 120.0;
    }
    assert!(!s.hand_lost());
    assert!(messages(&s.drain_effects())
        .iter()
        .any(|m| m.contains("hand back")));
    s.command(Command::Finish, t);
    let track = s.take().track(E).expect("recorded");
    // Through the gap the played track holds exactly where the hand was lost.
    for i in 0..=20 {
        let u = lost_at + (back - lost_at) * i as f64 / 20.0;
        let p = track.sample(u).0.as_vec3();
        assert!((p - held).length() < 1e-5, "at {u}: {p} vs held {held}");
    }
    // After the return it continues from the held place with the hand's motion, no jump.
    let after = track.sample(back + 0.4).0.as_vec3();
    assert!(
        (after - (held + Vec3::X * 0.08)).length() < 0.006,
        "{after} vs {}",
        held + Vec3::X * 0.08
    );
}

#[test]
fn a_grab_keeps_its_offset_follows_a_closing_hand_and_ends_after_a_long_loss() {
    let mut s = session(Take::new("t"), SessionOptions::default());
    for e in Effector::ALL {
        s.places[e.index()] = (Vec3::new(e.index() as f32, 1.0, 0.0), Quat::IDENTITY);
    }
    // D with no hand is an error.
    s.command(Command::GrabPress, 0.0);
    assert!(s
        .drain_effects()
        .iter()
        .any(|e| matches!(e, Effect::Message { error: true, .. })));
    // A fist near the left foot (index 2) grabs it with the offset of that moment.
    s.hand_sample(hand(0.0, 1, Vec3::new(2.05, 1.0, 0.0), 0.9), false, 0.0);
    let g = s.grab().expect("grabbed by the closing hand");
    assert_eq!(g.effector, Effector::LeftFoot);
    assert_eq!(s.doc.selected, Some(Effector::LeftFoot));
    assert!((g.position() - Vec3::new(2.0, 1.0, 0.0)).length() < 1e-6);
    s.hand_sample(hand(0.01, 1, Vec3::new(2.25, 1.1, 0.0), 0.9), false, 0.01);
    let at = s.targets()[Effector::LeftFoot.index()].expect("target").0;
    assert!((at - Vec3::new(2.2, 1.1, 0.0)).length() < 1e-5, "{at}");
    // Opening the hand lets go.
    s.hand_sample(hand(0.02, 1, Vec3::new(2.25, 1.1, 0.0), 0.2), false, 0.02);
    assert!(s.grab().is_none());
    // Grab again, then lose the hand for longer than 5 s: the grab ends, with a message.
    s.hand_sample(hand(0.03, 1, Vec3::new(2.0, 1.0, 0.0), 0.9), false, 0.03);
    assert!(s.grab().is_some());
    s.drain_effects();
    s.tick(1.0);
    assert!(s.hand_lost() && s.grab().is_some(), "lost, still held");
    s.tick(6.0);
    assert!(s.grab().is_none(), "the grab ended after 5 s");
    assert!(messages(&s.drain_effects())
        .iter()
        .any(|m| m.contains("the grab ended")));
}

#[test]
fn mouse_recordings_use_event_times_and_hold_between_drags() {
    let mut take = Take::new("t");
    take.set_track(
        E,
        Track::constant(0.0, glam::DVec3::new(0.3, 1.0, 0.0), glam::DQuat::IDENTITY)
            .expect("track"),
    );
    let mut s = session(
        take,
        SessionOptions {
            input: Input::Pointer,
            ..SessionOptions::default()
        },
    );
    s.places[E.index()] = (Vec3::new(0.3, 1.0, 0.0), Quat::IDENTITY);
    s.command(Command::Select(E), 10.0);
    s.command(Command::Record, 10.0);
    // Frames at 60 Hz; drag events in between at their own times.
    s.tick(10.0);
    s.tick(10.016);
    s.drag(E, Vec3::new(0.4, 1.0, 0.0), 10.02);
    s.tick(10.033);
    s.drag(E, Vec3::new(0.5, 1.0, 0.0), 10.041);
    s.end_drag();
    for i in 3..40 {
        s.tick(10.0 + i as f64 / 60.0);
    }
    s.command(Command::Finish, 10.66);
    let track = s.take().track(E).expect("track");
    // The drag's second position at its event time (0.041 s after the first sample), then a
    // hold until the recording ended.
    let at = |t: f64| track.sample(t).0.as_vec3();
    assert!((at(0.041) - Vec3::new(0.5, 1.0, 0.0)).length() < 0.006);
    assert!((at(0.3) - Vec3::new(0.5, 1.0, 0.0)).length() < 1e-9);
    assert!(
        (track.end_time() - 0.65).abs() < 0.02,
        "{}",
        track.end_time()
    );
}

#[test]
fn headless_binding_puts_the_effector_on_the_hand_and_commands_refuse_mid_recording() {
    let mut s = recording_at_zero_offset(
        demo_take(&RestTargets::default()),
        SessionOptions {
            grab_by_strength: false,
            ..SessionOptions::default()
        },
    );
    s.hand_sample(hand(5.0, 1, Vec3::new(0.1, 0.9, 0.3), 1.0), false, 5.0);
    assert!(s.grab().is_none(), "no gesture grabs when they are off");
    assert_eq!(
        s.targets()[E.index()].map(|t| t.0),
        Some(Vec3::new(0.1, 0.9, 0.3))
    );
    s.drain_effects();
    s.command(Command::NextEffector, 5.0);
    s.command(Command::TogglePlay, 5.0);
    let errors = s
        .drain_effects()
        .iter()
        .filter(|e| matches!(e, Effect::Message { error: true, .. }))
        .count();
    assert_eq!(errors, 2, "Tab and Space wait for F");
    assert_eq!(s.doc.selected, Some(E));
    s.command(Command::Finish, 5.1);
    // A recording from the take's start replaces the track.
    let t = s.take().track(E).expect("track");
    assert_eq!(t.len(), 1);
    assert!(s
        .drain_effects()
        .contains(&Effect::RecordingEnded { keep: false }));
}

#[test]
fn recording_into_an_additive_layer_keeps_the_base_and_records_offsets() {
    use airpuppet::core::layer::LayerMode;
    let take = demo_take(&RestTargets::default());
    let base = take.clone();
    let mut s = session(
        take,
        SessionOptions {
            reduction: ALL_SAMPLES,
            ..SessionOptions::default()
        },
    );
    s.command(Command::NewLayer(LayerMode::Additive), 0.0);
    assert_eq!(s.doc.target(), Some(0));
    s.command(Command::Select(E), 0.0);
    s.command(Command::SetTime(1.0), 0.0);
    s.places[E.index()] = (Vec3::new(0.5, 1.2, 0.0), Quat::IDENTITY);
    s.command(Command::Record, 0.0);
    let started = s.drain_effects();
    assert!(started.iter().any(|e| matches!(
        e,
        Effect::RecordingStarted { layer: Some((name, LayerMode::Additive)), .. } if name == "layer 1"
    )));
    // The hand moves +y 0.2 m/s for 1.5 s.
    for i in 0..=180 {
        let t = 50.0 + i as f64 / 120.0;
        let p = Vec3::new(0.1, 1.0 + 0.2 * (t - 50.0) as f32, 0.3);
        s.hand_sample(hand(t, 1, p, 0.0), false, t - 50.0);
        if i == 60 {
            // Shown: the motion below plus the offset so far (0.1 m up after 0.5 s).
            let shown = s.targets()[E.index()].expect("shown").0;
            let below = base.sample(s.time())[E.index()].expect("base").0;
            assert!(
                (shown - below - Vec3::Y * 0.1).length() < 0.01,
                "{shown} vs {below}"
            );
        }
    }
    s.command(Command::Finish, 2.0);
    assert_eq!(s.take().track(E), base.track(E), "the base is untouched");
    let layer = &s.take().layers()[0];
    let offsets = layer.track(E).expect("a layer track");
    assert!(offsets.first().pos.length() < 1e-6, "offsets start at zero");
    assert!((offsets.last().pos - glam::DVec3::Y * 0.3).length() < 1e-3);
    assert!((offsets.start_time() - 1.0).abs() < 1e-9);
    // The composition is the base plus the offset where the fade is complete.
    let t = 2.0;
    let composed = s.take().sample_effector(E, t).expect("composed").0;
    let below = base.sample_effector(E, t).expect("base").0;
    assert!((composed - below - glam::DVec3::Y * 0.2).length() < 1e-3);
    s.command(Command::Undo, 3.0);
    assert!(s.take().layers()[0].track(E).is_none());
}
