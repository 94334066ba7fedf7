//! The editor document: every edit is undoable and redoable, at least 100 levels deep, and
//! marking the document saved keeps the history.

use airpuppet::core::edit::{Segment, Smoothing};
use airpuppet::core::transform::{Plan, Range};
use airpuppet::core::{Effector, Key, Take, Track};
use airpuppet::editor::document::Document;
use glam::{DQuat, DVec3};

fn line(n: usize, dt: f64, x0: f64) -> Track {
    Track::new(
        (0..n)
            .map(|i| {
                Key::new(
                    i as f64 * dt,
                    DVec3::new(x0 + i as f64 * 0.01, 1.0, 0.0),
                    DQuat::IDENTITY,
                )
            })
            .collect(),
    )
    .unwrap()
}

fn doc() -> Document {
    let mut take = Take::new("t");
    take.set_track(Effector::LeftHand, line(100, 0.05, 0.0));
    take.set_track(Effector::RightFoot, line(50, 0.1, -0.5));
    Document::new(take)
}

#[test]
fn overwrite_smooth_undo_redo() {
    let mut d = doc();
    let original = d.take().clone();
    let seg = Segment {
        start: 1.0,
        end: Some(2.0),
    };
    let splice = d
        .overwrite(Effector::LeftHand, seg, &line(10, 0.05, 3.0))
        .unwrap();
    let overwritten = d.take().clone();
    assert_ne!(overwritten, original);
    assert_eq!(
        overwritten.track(Effector::RightFoot),
        original.track(Effector::RightFoot)
    );
    d.smooth_last(Smoothing::Blend { window: 0.2 }).unwrap();
    let smoothed = d.take().clone();
    let lh = smoothed.track(Effector::LeftHand).unwrap();
    assert!(
        (lh.keys()[splice.first].pos.x
            - original.track(Effector::LeftHand).unwrap().position(1.0).x)
            .abs()
            < 1e-9
    );
    assert!(
        d.smooth_last(Smoothing::Retime { factor: 2.0 }).is_err(),
        "a splice is smoothed once"
    );
    assert_eq!(d.undo().unwrap(), "smooth left_hand");
    assert_eq!(d.take(), &overwritten);
    // The splice comes back with the undo: a different method can now be tried.
    d.smooth_last(Smoothing::RetimeLocal {
        factor: 2.0,
        window: 0.5,
    })
    .unwrap();
    assert_ne!(d.take(), &smoothed);
    d.undo().unwrap();
    d.undo().unwrap();
    assert_eq!(d.take(), &original);
    assert!(d.undo().is_err());
    d.redo().unwrap();
    assert_eq!(d.take(), &overwritten);
}

#[test]
fn mirror_paste_and_transforms_are_undoable() {
    let mut d = doc();
    d.copy(Effector::LeftHand).unwrap();
    d.paste_mirrored(Effector::RightHand).unwrap();
    let l = d.take().track(Effector::LeftHand).unwrap().clone();
    let r = d.take().track(Effector::RightHand).unwrap().clone();
    for (a, b) in l.keys().iter().zip(r.keys()) {
        assert_eq!(b.pos, DVec3::new(-a.pos.x, a.pos.y, a.pos.z));
    }
    let plan = Plan {
        range: Range::ALL,
        speed: Some(2.0),
        scale: None,
        rotate_xoy: None,
        translate: None,
        pivot: None,
    };
    d.transform(&[Effector::LeftHand, Effector::RightFoot], &plan)
        .unwrap();
    assert!(
        (d.take().track(Effector::LeftHand).unwrap().end_time() - l.end_time() / 2.0).abs() < 1e-12
    );
    d.undo().unwrap();
    assert_eq!(d.take().track(Effector::LeftHand).unwrap(), &l);
    d.undo().unwrap();
    assert!(d.take().track(Effector::RightHand).is_none());
}

#[test]
fn at_least_a_hundred_levels_and_saving_keeps_history() {
    let mut d = doc();
    let mut states = vec![d.take().clone()];
    for i in 0..120 {
        let plan = Plan {
            range: Range::ALL,
            speed: None,
            scale: None,
            rotate_xoy: None,
            translate: Some(DVec3::new(0.01 * i as f64, 0.0, 0.0)),
            pivot: None,
        };
        d.transform(&[Effector::RightFoot], &plan).unwrap();
        states.push(d.take().clone());
        if i == 60 {
            d.mark_saved();
            assert!(!d.is_dirty());
        }
    }
    assert!(d.is_dirty());
    for want in states.iter().rev().skip(1) {
        d.undo().unwrap();
        assert_eq!(d.take(), want);
    }
    for want in states.iter().skip(1) {
        d.redo().unwrap();
        assert_eq!(d.take(), want);
    }
}

#[test]
fn tab_cycles_in_order_from_left_hand() {
    let mut d = doc();
    let order: Vec<Effector> = (0..7).map(|_| d.select_next()).collect();
    assert_eq!(&order[..6], &Effector::ALL);
    assert_eq!(order[6], Effector::LeftHand);
}
