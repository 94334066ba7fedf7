//! Path drags through the editing session, as the desktop window and VR drive them: the live
//! preview, the falloff changed during the drag, cancel, commit as one undoable edit, drags on
//! an additive layer, and the refusal while recording. Checked against `core::drag::drag` (the
//! command line's drag) and on the keys themselves, bit for bit.

use airpuppet::core::demo::{demo_take, RestTargets};
use airpuppet::core::drag::{drag, Profile, DEFAULT_FALLOFF};
use airpuppet::core::layer::LayerMode;
use airpuppet::core::{Effector, Key, Take, Track};
use airpuppet::editor::document::Document;
use airpuppet::editor::{Command, Effect, Session, SessionOptions};
use glam::{DQuat, DVec3};

const E: Effector = Effector::RightHand;

fn session(take: Take) -> Session {
    let mut doc = Document::new(take);
    doc.mark_saved();
    Session::new(doc, SessionOptions::default())
}

fn track(s: &Session, layer: Option<usize>) -> Track {
    s.take().track_in(layer, E).expect("track").clone()
}

/// A time between two keys of the demo's right hand, in its middle.
fn between_keys(t: &Track) -> f64 {
    let k = t.keys();
    let i = k.len() / 2;
    (k[i].t + k[i + 1].t) / 2.0
}

fn messages(s: &mut Session) -> Vec<String> {
    s.drain_effects()
        .into_iter()
        .filter_map(|e| match e {
            Effect::Message { text, .. } => Some(text),
            _ => None,
        })
        .collect()
}

#[test]
fn drag_previews_live_commits_once_and_undo_gives_back_the_keys() {
    let mut s = session(demo_take(&RestTargets::default()));
    let before = track(&s, None);
    let t = between_keys(&before);
    let (at_t, _) = before.sample(t);
    assert!(s.begin_path_drag(E, t));
    let d = DVec3::new(0.03, 0.08, -0.05);
    // The pointer moves in steps; each frame shows the keys for the displacement so far.
    for step in 1..=5 {
        let by = d * (step as f64 / 5.0);
        s.move_path_drag(by);
        let live = track(&s, None);
        assert_eq!(
            live.position(t),
            at_t + by,
            "the picked point follows at once"
        );
        assert!(!s.doc.can_undo(), "no history entry before the release");
    }
    // With the playhead at T, the rig's target is the dragged point (the take shows it).
    s.command(Command::SetTime(t), 0.5);
    let shown = s.targets()[E.index()].expect("target").0;
    assert!((shown.as_dvec3() - (at_t + d)).length() < 1e-5, "{shown}");
    s.commit_path_drag();
    let after = track(&s, None);
    let expected = drag(&before, t, d, DEFAULT_FALLOFF, Profile::Smooth).expect("drag");
    assert_eq!(
        after, expected,
        "the session's drag is the command line's drag"
    );
    // Keys beyond W are bit-identical; the key at T was inserted.
    assert_eq!(after.len(), before.len() + 1);
    for k in before
        .keys()
        .iter()
        .filter(|k| (k.t - t).abs() >= DEFAULT_FALLOFF)
    {
        assert!(after.keys().contains(k), "a key outside W changed: {k:?}");
    }
    assert!(s.doc.is_dirty());
    assert!(s.doc.undo_label().is_some_and(|l| l.contains("drag")));
    s.command(Command::Undo, 1.0);
    assert_eq!(track(&s, None).keys(), before.keys(), "undo: bit-identical");
    assert!(!s.doc.can_undo(), "one edit, one undo step");
    s.command(Command::Redo, 2.0);
    assert_eq!(track(&s, None), expected);
}

#[test]
fn cancel_leaves_the_take_untouched_and_saved() {
    let mut s = session(demo_take(&RestTargets::default()));
    let take = s.take().clone();
    let t = between_keys(&track(&s, None));
    assert!(s.begin_path_drag(E, t));
    s.move_path_drag(DVec3::new(0.2, 0.0, 0.1));
    s.step_path_falloff(3.0);
    assert_ne!(s.take(), &take, "the preview shows the drag");
    s.cancel_path_drag();
    assert_eq!(s.take(), &take, "cancel restores bit for bit");
    assert!(s.path_drag().is_none());
    assert!(
        !s.doc.is_dirty(),
        "a cancelled drag leaves a saved take saved"
    );
    assert!(!s.doc.can_undo());
    // A press and release without moving is no edit either.
    assert!(s.begin_path_drag(E, t));
    s.commit_path_drag();
    assert_eq!(s.take(), &take);
    assert!(!s.doc.can_undo());
}

#[test]
fn the_wheel_widens_the_moved_span_during_the_drag() {
    let mut s = session(demo_take(&RestTargets::default()));
    let before = track(&s, None);
    let t = before.keys()[before.len() / 2].t;
    assert!(s.begin_path_drag(E, t));
    let d = DVec3::new(0.0, 0.1, 0.0);
    s.move_path_drag(d);
    let narrow = s.path_drag().expect("dragging").moved_keys();
    s.step_path_falloff(4.0);
    let drag_now = s.path_drag().expect("dragging");
    let w = drag_now.falloff();
    assert!(w > DEFAULT_FALLOFF, "{w}");
    assert!(drag_now.moved_keys() > narrow);
    assert!(messages(&mut s)
        .iter()
        .any(|m| m.contains(&format!("falloff {w:.2} s"))));
    s.commit_path_drag();
    assert_eq!(
        track(&s, None),
        drag(&before, t, d, w, Profile::Smooth).expect("drag")
    );
    assert_eq!(s.path_falloff(), w, "the next drag starts with it");
    // W = 0: only the key at T moves.
    s.set_path_falloff(0.0);
    let base = track(&s, None);
    assert!(s.begin_path_drag(E, t));
    s.move_path_drag(d);
    s.commit_path_drag();
    let after = track(&s, None);
    let changed: Vec<usize> = (0..base.len())
        .filter(|&i| base.keys()[i] != after.keys()[i])
        .collect();
    assert_eq!(changed.len(), 1, "{changed:?}");
}

/// The window the renderer evaluates again during a drag holds every time where the curve
/// differs from the one at the press, whatever the falloff did meanwhile (and W = 0 too).
#[test]
fn the_drag_window_holds_every_change_of_the_curve() {
    let mut s = session(demo_take(&RestTargets::default()));
    let before = track(&s, None);
    let t = between_keys(&before);
    assert!(s.begin_path_drag(E, t));
    let (start, end) = (before.start_time(), before.end_time());
    for (w, by) in [
        (0.3, DVec3::new(0.05, 0.1, 0.0)),
        (0.8, DVec3::new(-0.02, 0.04, 0.1)),
        (0.0, DVec3::new(0.1, 0.0, 0.0)),
    ] {
        s.set_path_falloff(w);
        s.move_path_drag(by);
        let (e, (from, to)) = s.path_drag_window().expect("dragging");
        assert_eq!(e, E);
        assert!(from < t && t < to, "{from} {t} {to}");
        let live = track(&s, None);
        let n = 4000;
        let outside = (0..=n)
            .map(|i| start + (end - start) * i as f64 / n as f64)
            .filter(|&x| (x < from || x > to) && live.sample(x) != before.sample(x))
            .collect::<Vec<f64>>();
        assert!(
            outside.is_empty(),
            "W {w}: the curve changed outside [{from}, {to}] at {outside:?}"
        );
        let inside = (0..=n)
            .map(|i| from + (to - from) * i as f64 / n as f64)
            .any(|x| live.sample(x) != before.sample(x));
        assert!(inside, "W {w}: the drag moved the curve");
    }
    s.cancel_path_drag();
    assert!(s.path_drag_window().is_none());
}

#[test]
fn a_drag_on_an_additive_layer_moves_its_offsets_only() {
    let mut s = session(demo_take(&RestTargets::default()));
    let base = track(&s, None);
    s.command(Command::NewLayer(LayerMode::Additive), 0.0);
    let layer = s.doc.target().expect("the new layer is selected");
    // Zero offsets every 0.25 s over the take.
    let end = base.end_time();
    let keys: Vec<Key> = (0..=((end / 0.25) as usize))
        .map(|i| Key::new(i as f64 * 0.25, DVec3::ZERO, DQuat::IDENTITY))
        .collect();
    s.doc
        .set_track(E, Track::new(keys).expect("offsets"))
        .expect("layer track");
    let offsets = track(&s, Some(layer));
    let t = 1.0;
    assert!(s.begin_path_drag(E, t));
    assert_eq!(s.path_drag().expect("dragging").layer(), Some(layer));
    let d = DVec3::new(0.05, -0.02, 0.04);
    s.move_path_drag(d);
    s.commit_path_drag();
    assert_eq!(track(&s, None), base, "the base is bit-identical");
    let moved = track(&s, Some(layer));
    assert_eq!(
        moved,
        drag(&offsets, t, d, DEFAULT_FALLOFF, Profile::Smooth).expect("drag")
    );
    let composed = s.take().sample_effector(E, t).expect("composition").0;
    let (plain, _) = base.sample(t);
    assert!((composed - (plain + d)).length() < 1e-9, "full weight: +D");
    s.command(Command::Undo, 1.0);
    assert_eq!(track(&s, Some(layer)), offsets);
}

#[test]
fn refused_while_recording_and_without_a_track() {
    let mut s = session(demo_take(&RestTargets::default()));
    s.command(Command::Select(E), 0.0);
    s.command(Command::Record, 0.0);
    assert!(s.recording().is_some());
    let t = between_keys(&track(&s, None));
    assert!(!s.begin_path_drag(E, t));
    assert!(messages(&mut s).iter().any(|m| m.contains("recording")));
    s.command(Command::Finish, 0.1);
    let mut empty = session(Take::new("empty"));
    assert!(!empty.begin_path_drag(E, 0.0));
    assert!(empty.path_drag().is_none());
}
