//! The front end's dispatch: keys, the mouse and the camera, files; the session behind it is
//! tested on its own in `tests/session.rs`.

use glam::{Quat, Vec3};

use super::*;
use crate::app::events::KeyName;
use crate::core::demo::{demo_take, RestTargets};
use crate::core::hand::{Handedness, SceneMapping};
use crate::editor::{Input, SessionOptions};

fn editor(input: Input) -> Editor {
    let take = demo_take(&RestTargets::default());
    let session = Session::new(
        Document::new(take),
        SessionOptions {
            input,
            ..SessionOptions::default()
        },
    );
    let mut ed = Editor::new(
        session,
        None,
        LiveSource::Mouse,
        HandPipeline::new(None, None, SceneMapping::default()),
        false,
    );
    ed.journal_dir = None;
    ed.autosave_dir = None;
    ed
}

fn key(ed: &mut Editor, chord: &str) {
    let (mods, k) = crate::app::events::parse_chord(chord).expect("chord");
    for pressed in [true, false] {
        ed.dispatch(&AppEvent::Key {
            key: KeyName(k.0.clone()),
            pressed,
            mods,
            text: None,
        });
    }
}

fn last_is_error(ed: &Editor) -> bool {
    ed.messages.back().is_some_and(|m| m.error)
}

#[test]
fn keys_select_copy_paste_undo_redo() {
    let mut ed = editor(Input::Pointer);
    key(&mut ed, "tab");
    assert_eq!(ed.doc().selected, Some(Effector::LeftHand));
    key(&mut ed, "c");
    key(&mut ed, "tab");
    assert_eq!(ed.doc().selected, Some(Effector::RightHand));
    let before = ed.take().track(Effector::RightHand).cloned();
    key(&mut ed, "v");
    assert!(ed.doc().is_dirty());
    assert_ne!(ed.take().track(Effector::RightHand).cloned(), before);
    key(&mut ed, "ctrl+z");
    assert_eq!(ed.take().track(Effector::RightHand).cloned(), before);
    key(&mut ed, "ctrl+shift+z");
    assert_ne!(ed.take().track(Effector::RightHand).cloned(), before);
    key(&mut ed, "o");
    assert!(last_is_error(&ed), "nothing to smooth is an error");
    key(&mut ed, "m");
    assert_eq!(ed.smoothing.method, SmoothingMethod::Retime);
}

#[test]
fn mouse_recording_and_segment_markers() {
    let mut ed = editor(Input::Pointer);
    key(&mut ed, "shift+right");
    key(&mut ed, "1");
    assert_eq!(ed.doc().segment_start, Some(1.0));
    key(&mut ed, "left");
    key(&mut ed, "2");
    assert!(last_is_error(&ed), "end before start");
    key(&mut ed, "r");
    assert!(
        ed.recording().is_none() && ed.session.playing(),
        "R without a selection replays"
    );
    key(&mut ed, "space");
    key(&mut ed, "tab");
    key(&mut ed, "r");
    assert!(ed.recording().is_some());
    assert_eq!(
        ed.session.time(),
        1.0,
        "recording starts at the segment start"
    );
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_millis(120) {
        ed.update();
        std::thread::sleep(Duration::from_millis(10));
    }
    key(&mut ed, "f");
    assert!(ed.recording().is_none());
    let lh = ed.take().track(Effector::LeftHand).expect("track");
    // The open segment from 1 s: the track now ends shortly after 1 s.
    assert!(
        lh.end_time() > 1.0 && lh.end_time() < 1.5,
        "{}",
        lh.end_time()
    );
    assert_eq!(ed.doc().undo_label(), Some("overwrite left_hand"));
}

#[test]
fn save_as_new_and_open() {
    let mut ed = editor(Input::Pointer);
    let dir = tempfile::tempdir().expect("tempdir");
    let p = dir.path().join("a.take.json");
    key(&mut ed, "tab");
    key(&mut ed, "c");
    key(&mut ed, "tab");
    key(&mut ed, "v");
    ed.apply(Action::NewTake);
    assert!(last_is_error(&ed), "unsaved changes refuse");
    ed.apply(Action::SaveAs(p.clone()));
    assert!(!ed.doc().is_dirty());
    let v = ed.take_version();
    ed.apply(Action::NewTake);
    assert!(ed.take().is_empty() && ed.take_path.is_none());
    assert_ne!(ed.take_version(), v);
    ed.apply(Action::Open(p.clone()));
    assert_eq!(ed.take_path.as_deref(), Some(p.as_path()));
    assert_eq!(ed.take().effectors().len(), 6);
    ed.apply(Action::Open(dir.path().join("missing.take.json")));
    assert!(last_is_error(&ed));
}

#[test]
fn mouse_picks_drags_and_pushes_in_depth_and_drives_the_camera() {
    let mut ed = editor(Input::Pointer);
    ed.size = (800, 600);
    for e in Effector::ALL {
        ed.session.places[e.index()] = (
            Vec3::new(e.index() as f32 * 0.3 - 0.75, 1.0, 0.0),
            Quat::IDENTITY,
        );
    }
    let target = ed.session.places[Effector::Head.index()].0;
    let px = ed
        .camera
        .world_to_pixel(target, 800, 600)
        .expect("on screen");
    ed.dispatch(&AppEvent::MouseMove { x: px.x, y: px.y });
    ed.dispatch(&AppEvent::MouseButton {
        button: Button::Left,
        pressed: true,
    });
    assert_eq!(ed.doc().selected, Some(Effector::Head));
    ed.dispatch(&AppEvent::MouseMove {
        x: px.x + 40.0,
        y: px.y,
    });
    let (e, p) = ed.session.dragged().expect("dragging");
    assert_eq!(e, Effector::Head);
    assert!(
        (p - target).dot(ed.camera.right()) > 0.01,
        "moved right on screen"
    );
    let before = p;
    ed.dispatch(&AppEvent::Scroll { dy: 2.0 });
    let (_, p) = ed.session.dragged().expect("dragging");
    assert!(
        (p - before).dot(-ed.camera.back()) > 0.05,
        "pushed away from the camera"
    );
    assert_eq!(
        ed.session.targets()[Effector::Head.index()].map(|t| t.0),
        Some(p)
    );
    ed.dispatch(&AppEvent::MouseButton {
        button: Button::Left,
        pressed: false,
    });
    assert!(ed.session.dragged().is_none() && ed.mouse_drag.is_none());
    // Camera: middle-drag orbits, Shift+middle pans, the wheel zooms, numpad 7 looks down.
    let cam = ed.camera;
    ed.dispatch(&AppEvent::MouseButton {
        button: Button::Middle,
        pressed: true,
    });
    ed.dispatch(&AppEvent::MouseMove {
        x: px.x + 140.0,
        y: px.y + 10.0,
    });
    assert_ne!(ed.camera.yaw, cam.yaw);
    let shift = |pressed| AppEvent::Key {
        key: KeyName("shift".into()),
        pressed,
        mods: Mods::default(),
        text: None,
    };
    ed.dispatch(&shift(true));
    let t = ed.camera.target;
    ed.dispatch(&AppEvent::MouseMove {
        x: px.x + 100.0,
        y: px.y + 10.0,
    });
    assert_ne!(ed.camera.target, t, "shift+middle pans");
    ed.dispatch(&shift(false));
    ed.dispatch(&AppEvent::MouseButton {
        button: Button::Middle,
        pressed: false,
    });
    let d = ed.camera.distance;
    ed.dispatch(&AppEvent::Scroll { dy: 1.0 });
    assert!(ed.camera.distance < d);
    key(&mut ed, "numpad7");
    assert!(ed.camera.back().y > 0.99);
}

#[test]
fn d_grabs_the_touched_effector_with_its_offset_and_releases() {
    let mut ed = editor(Input::Hand);
    key(&mut ed, "d");
    assert!(last_is_error(&ed), "no hand: an error");
    for e in Effector::ALL {
        ed.session.places[e.index()] = (Vec3::new(e.index() as f32, 1.0, 0.0), Quat::IDENTITY);
    }
    let hand = HandSample {
        t: 0.0,
        id: 1,
        handedness: Handedness::Right,
        palm_source: Vec3::ZERO,
        palm_scene: Vec3::new(2.05, 1.0, 0.0),
        rot: Quat::IDENTITY,
        grab: 0.0,
        pinch: 0.0,
    };
    ed.feed_hand(hand, false);
    let down = |pressed| AppEvent::Key {
        key: KeyName("d".into()),
        pressed,
        mods: Mods::default(),
        text: None,
    };
    ed.dispatch(&down(true));
    let g = *ed.session.grab().expect("grabbed");
    assert_eq!(g.effector, Effector::LeftFoot);
    assert_eq!(ed.doc().selected, Some(Effector::LeftFoot));
    assert!((g.position() - Vec3::new(2.0, 1.0, 0.0)).length() < 1e-6);
    ed.feed_hand(
        HandSample {
            t: 0.01,
            palm_scene: Vec3::new(2.15, 1.0, 0.0),
            ..hand
        },
        false,
    );
    let g = ed.session.grab().expect("held");
    assert!(
        (g.position() - Vec3::new(2.1, 1.0, 0.0)).length() < 1e-6,
        "the offset is kept"
    );
    ed.dispatch(&down(false));
    assert!(ed.session.grab().is_none());
    ed.feed_hand(
        HandSample {
            t: 0.02,
            palm_scene: Vec3::new(9.0, 9.0, 9.0),
            ..hand
        },
        false,
    );
    ed.dispatch(&down(true));
    assert!(ed.session.grab().is_none(), "nothing within reach");
}
