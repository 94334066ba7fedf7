//! The session's K, Y, loop and retarget commands on synthetic takes: pinned contacts, keys
//! left alone, undo, the flatten offer, refusals, the cycle range and the retarget offer.

use glam::{DQuat, DVec3};

use super::*;
use crate::core::layer::{Layer, LayerMode};
use crate::core::{Effector, Key, Track};
use crate::editor::document::Document;
use crate::editor::SessionOptions;

/// Stride period, stance phase (s), slide of a planted foot (m/s) and how deep it sinks (m).
const STRIDE: f64 = 1.1;
const STANCE: f64 = 0.6;
const SLIDE: f64 = 0.03;
const SINK: f64 = 0.005;

/// A foot of phase `offset` at time `t`: planted (sliding at SLIDE, sunk SINK to SINK + 2 mm)
/// then swinging 12 cm high to the next plant.
fn foot(t: f64, offset: f64, x: f64) -> (DVec3, DQuat) {
    let c = ((t - offset) / STRIDE).floor();
    let tau = (t - offset) - c * STRIDE;
    let z0 = c * STRIDE;
    if tau < STANCE {
        let y = -SINK - 0.002 * (std::f64::consts::PI * tau / STANCE).sin();
        (DVec3::new(x, y, z0 + SLIDE * tau), DQuat::IDENTITY)
    } else {
        let u = (tau - STANCE) / (STRIDE - STANCE);
        let lift = (std::f64::consts::PI * u).sin();
        let ease = u * u * (3.0 - 2.0 * u);
        let z = z0 + SLIDE * STANCE + (STRIDE - SLIDE * STANCE) * ease;
        (
            DVec3::new(x, -SINK + 0.12 * lift, z),
            DQuat::from_rotation_x(0.3 * lift),
        )
    }
}

/// A 4.4 s walk at 1 m/s with 120 Hz keys: both feet, the root and the left hand.
fn walk() -> Take {
    let times: Vec<f64> = (0..=528).map(|i| i as f64 / 120.0).collect();
    let mut take = Take::new("walk");
    let track = |f: &dyn Fn(f64) -> (DVec3, DQuat)| {
        Track::new(
            times
                .iter()
                .map(|&t| {
                    let (p, q) = f(t);
                    Key::new(t, p, q)
                })
                .collect(),
        )
        .expect("track")
    };
    take.set_track(Effector::LeftFoot, track(&|t| foot(t, 0.0, 0.1)));
    take.set_track(Effector::RightFoot, track(&|t| foot(t, 0.55, -0.1)));
    take.set_track(
        Effector::Root,
        track(&|t| (DVec3::new(0.0, 0.95, t), DQuat::from_rotation_y(0.05 * t))),
    );
    take.set_track(
        Effector::LeftHand,
        track(&|t| (DVec3::new(0.3, 1.0 + 0.02 * t.sin(), t), DQuat::IDENTITY)),
    );
    take
}

fn session(take: Take) -> Session {
    Session::new(Document::new(take), SessionOptions::default())
}

fn messages(s: &mut Session) -> Vec<(String, bool)> {
    s.drain_effects()
        .into_iter()
        .filter_map(|e| match e {
            Effect::Message { text, error } => Some((text, error)),
            _ => None,
        })
        .collect()
}

fn keys(take: &Take, e: Effector) -> Vec<Key> {
    take.track(e).expect("track").keys().to_vec()
}

/// The largest distance of `track`, sampled at 120 Hz over `[a, b]`, from `p`.
fn spread(track: &Track, a: f64, b: f64, p: DVec3) -> f64 {
    let n = ((b - a) * 120.0).round().max(1.0) as usize;
    (0..=n)
        .map(|i| {
            track
                .sample(a + (b - a) * i as f64 / n as f64)
                .0
                .distance(p)
        })
        .fold(0.0, f64::max)
}

#[test]
fn k_pins_planted_feet_leaves_other_keys_alone_and_undoes_bit_for_bit() {
    let original = walk();
    let mut s = session(original.clone());
    s.command(Command::CleanFeet { flatten: false }, 0.0);
    let said = messages(&mut s);
    assert!(said.iter().all(|(_, e)| !e), "{said:?}");
    let contacts = s.contacts().to_vec();
    // Each foot is planted in every stance that lies inside the take.
    for e in FEET_OF_WALK {
        assert!(contacts.iter().filter(|c| c.foot == e).count() >= 3);
    }
    for c in &contacts {
        let cleaned = s.take().track(c.foot).expect("foot");
        let before = original.track(c.foot).expect("foot");
        // Sliding 3 cm/s over a stance moved the foot about 18 mm; pinned, under 1 mm.
        assert!(spread(before, c.start, c.end, c.position) > 0.005);
        assert!(spread(cleaned, c.start, c.end, c.position) < 0.001);
        // Pinned on the ground (the lowest foot key), never below it.
        let ground = FEET_OF_WALK
            .iter()
            .flat_map(|e| keys(&original, *e))
            .map(|k| k.pos.y)
            .fold(f64::INFINITY, f64::min);
        assert!(c.position.y >= ground - 1e-12);
        assert!(keys(s.take(), c.foot)
            .iter()
            .all(|k| k.pos.y >= ground - 1e-12));
    }
    // Keys outside the changed spans [start − B, end + B] are bit-identical.
    let blend = crate::core::cleanup::DEFAULT_BLEND;
    for e in FEET_OF_WALK {
        let after = keys(s.take(), e);
        let outside: Vec<Key> = keys(&original, e)
            .into_iter()
            .filter(|k| {
                contacts
                    .iter()
                    .filter(|c| c.foot == e)
                    .all(|c| k.t < c.start - blend - 1e-9 || k.t > c.end + blend + 1e-9)
            })
            .collect();
        assert!(!outside.is_empty());
        for k in &outside {
            assert!(after.contains(k), "{e}: the key at {} s changed", k.t);
        }
    }
    for e in [Effector::Root, Effector::LeftHand] {
        assert_eq!(keys(s.take(), e), keys(&original, e));
    }
    // One undo step gives the take back bit for bit, and the marks go with it.
    s.command(Command::Undo, 1.0);
    for e in original.effectors() {
        assert_eq!(keys(s.take(), e), keys(&original, e));
    }
    assert!(s.contacts().is_empty());
    assert!(!s.doc.can_undo());
}

const FEET_OF_WALK: [Effector; 2] = [Effector::LeftFoot, Effector::RightFoot];

#[test]
fn k_over_a_segment_cleans_only_the_contacts_in_it() {
    let mut whole = session(walk());
    whole.command(Command::CleanFeet { flatten: false }, 0.0);
    let all = whole.contacts().to_vec();
    let mut s = session(walk());
    s.command(
        Command::SetSegment {
            start: Some(1.5),
            end: Some(3.0),
        },
        0.0,
    );
    s.command(Command::CleanFeet { flatten: false }, 0.0);
    let inside = s.contacts().to_vec();
    assert!(!inside.is_empty() && inside.len() < all.len());
    assert!(inside
        .iter()
        .all(|c| c.start >= 1.5 - 1e-9 && c.end <= 3.0 + 1e-9));
    // A contact of the whole take outside the segment still slides there.
    let outside = all
        .iter()
        .find(|c| c.end < 1.5 - crate::core::cleanup::DEFAULT_BLEND)
        .expect("an early contact");
    let track = s.take().track(outside.foot).expect("foot");
    assert!(spread(track, outside.start, outside.end, outside.position) > 0.002);
}

/// The walk with an additive layer lifting the left foot by 1 cm.
fn walk_with_layer() -> Take {
    let mut take = walk();
    let mut layer = Layer::new("lift", LayerMode::Additive);
    let lift = |t: f64| Key::new(t, DVec3::new(0.0, 0.01, 0.0), DQuat::IDENTITY);
    layer.set_track(
        Effector::LeftFoot,
        Track::new(vec![lift(0.0), lift(4.4)]).expect("track"),
    );
    take.insert_layer(0, layer).expect("layer");
    take
}

#[test]
fn layers_over_the_feet_are_offered_for_flattening_and_nothing_happens_until_confirmed() {
    let original = walk_with_layer();
    let mut s = session(original.clone());
    let generation = s.doc.generation();
    s.command(Command::CleanFeet { flatten: false }, 0.0);
    let offer: Vec<Effect> = s
        .drain_effects()
        .into_iter()
        .filter(|e| matches!(e, Effect::OfferFlatten { .. }))
        .collect();
    assert_eq!(
        offer,
        vec![Effect::OfferFlatten {
            layers: vec!["lift".into()],
            then: Command::CleanFeet { flatten: true },
        }]
    );
    assert_eq!(s.doc.generation(), generation);
    assert!(!s.doc.can_undo() && s.contacts().is_empty());
    assert_eq!(s.take().layers().len(), 1);
    // Confirmed: the layer is baked into the base, then the feet cleaned, as one step.
    s.command(Command::CleanFeet { flatten: true }, 1.0);
    assert!(messages(&mut s).iter().all(|(_, e)| !e));
    assert!(s.take().layers().is_empty());
    let c = *s
        .contacts()
        .iter()
        .find(|c| c.foot == Effector::LeftFoot)
        .expect("a left contact");
    // The pinned foot includes the lift: it was flattened before the cleanup.
    let lifted = original.sample_effector(Effector::LeftFoot, 0.5 * (c.start + c.end));
    assert!((c.position.y - lifted.expect("composed").0.y).abs() < 0.003);
    assert_eq!(s.doc.undo_label(), Some("flatten lift, clean feet"));
    s.command(Command::Undo, 2.0);
    assert_eq!(s.take().layers().len(), 1);
    assert_eq!(
        keys(s.take(), Effector::LeftFoot),
        keys(&original, Effector::LeftFoot)
    );
    assert!(!s.doc.can_undo());
    // A muted layer is not in the way.
    s.command(
        Command::SetLayer {
            index: 0,
            change: crate::editor::layers::LayerChange::Muted(true),
        },
        3.0,
    );
    s.drain_effects();
    s.command(Command::CleanFeet { flatten: false }, 4.0);
    assert!(s
        .drain_effects()
        .iter()
        .all(|e| !matches!(e, Effect::OfferFlatten { .. })));
    assert_eq!(s.take().layers().len(), 1);
    assert!(!s.contacts().is_empty());
}

#[test]
fn y_needs_a_closed_segment_and_makes_a_looping_cycle_undone_in_one_step() {
    let original = walk();
    let mut s = session(original.clone());
    let cycle = |flatten| Command::MakeCycle {
        repeat: 3,
        in_place: false,
        flatten,
    };
    s.command(cycle(false), 0.0);
    let said = messages(&mut s);
    assert!(said
        .last()
        .is_some_and(|(t, e)| *e && t.contains("segment")));
    assert!(!s.doc.can_undo());
    s.command(
        Command::SetSegment {
            start: Some(1.0),
            end: None,
        },
        0.0,
    );
    s.command(cycle(false), 0.0);
    assert!(messages(&mut s).last().is_some_and(|(_, e)| *e));
    assert!(!s.doc.can_undo());
    s.command(
        Command::SetSegment {
            start: Some(1.0),
            end: Some(3.2),
        },
        0.0,
    );
    assert!(!s.looping());
    s.command(cycle(false), 0.0);
    assert!(messages(&mut s).iter().all(|(_, e)| !e));
    let expected = crate::core::cycle::cycle(
        &original,
        &CycleParams {
            repeat: 3,
            ..CycleParams::new(1.0, 3.2)
        },
    )
    .expect("cycle");
    for e in original.effectors() {
        assert_eq!(keys(s.take(), e), keys(&expected.take, e));
    }
    assert!((s.take().duration() - 3.0 * 2.2).abs() < 1e-9);
    let range = s.cycle_range().expect("the cycle range");
    assert!((range.end() - s.take().duration()).abs() < 1e-9 && range.repeat == 3);
    assert!(s.looping() && s.time() == 0.0);
    assert_eq!(s.doc.segment_end, None);
    // Playback wraps at the end of the loop instead of stopping.
    s.command(Command::SetTime(6.5), 1.0);
    s.command(Command::TogglePlay, 1.0);
    s.tick(1.0);
    s.tick(1.2);
    assert!(s.playing() && (s.time() - 0.1).abs() < 1e-9, "{}", s.time());
    s.command(Command::ToggleLoop, 1.3);
    s.command(Command::SetTime(6.5), 1.3);
    s.tick(1.4);
    s.tick(1.6);
    assert!(!s.playing() && (s.time() - 6.6).abs() < 1e-9);
    s.command(Command::Undo, 2.0);
    for e in original.effectors() {
        assert_eq!(keys(s.take(), e), keys(&original, e));
    }
    assert!(s.cycle_range().is_none());
}

#[test]
fn motion_commands_are_refused_while_recording() {
    let mut s = session(walk());
    s.command(
        Command::SetSegment {
            start: Some(1.0),
            end: Some(3.0),
        },
        0.0,
    );
    s.command(Command::Select(Effector::LeftHand), 0.0);
    s.command(Command::Record, 0.0);
    assert!(s.recording().is_some());
    s.drain_effects();
    for c in [
        Command::CleanFeet { flatten: false },
        Command::MakeCycle {
            repeat: 1,
            in_place: true,
            flatten: false,
        },
        Command::Retarget,
    ] {
        s.command(c, 0.1);
        assert!(messages(&mut s).last().is_some_and(|(_, e)| *e));
    }
    assert!(!s.doc.can_undo());
}

fn body(name: &str, k: f64) -> Body {
    Body {
        name: name.into(),
        leg: 0.87 * k,
        arm: 0.52 * k,
        torso: 0.58 * k,
        hips: DVec3::new(0.0, 0.95, 0.0) * k,
        shoulders: [
            DVec3::new(0.18, 1.41, 0.0) * k,
            DVec3::new(-0.18, 1.41, 0.0) * k,
        ],
        hip_joints: [
            DVec3::new(0.1, 0.92, 0.0) * k,
            DVec3::new(-0.1, 0.92, 0.0) * k,
        ],
    }
}

#[test]
fn the_retarget_offer_rescales_to_the_rigs_body_and_goes_away() {
    let mut take = walk();
    take.body = Some(body("small", 1.0));
    let mut s = session(take.clone());
    assert!(s.retarget_offer().is_none(), "no rig body known yet");
    s.set_rig_body(Some(body("small", 1.0)));
    assert!(s.retarget_offer().is_none(), "the same body");
    s.command(Command::Retarget, 0.0);
    assert!(!s.doc.can_undo());
    let tall = body("tall", 1.3);
    s.set_rig_body(Some(tall.clone()));
    let offer = s.retarget_offer().expect("an offer");
    assert_eq!(offer.to, tall);
    s.command(Command::Retarget, 0.0);
    let expected = retarget::retarget(&take, &body("small", 1.0), &tall).expect("retarget");
    for e in take.effectors() {
        assert_eq!(keys(s.take(), e), keys(&expected, e));
    }
    assert_eq!(s.take().body.as_ref(), Some(&tall));
    assert!(s.retarget_offer().is_none());
    s.command(Command::Undo, 1.0);
    assert!(s.retarget_offer().is_some());
    assert_eq!(keys(s.take(), Effector::Root), keys(&take, Effector::Root));
}

#[test]
fn contacts_are_forgotten_when_the_take_changes_otherwise() {
    let mut s = session(walk());
    s.command(Command::CleanFeet { flatten: false }, 0.0);
    assert!(!s.contacts().is_empty());
    s.command(Command::Select(Effector::LeftHand), 0.0);
    s.command(Command::Copy, 0.0);
    s.command(Command::Select(Effector::RightHand), 0.0);
    s.command(Command::PasteMirrored, 0.0);
    assert!(s.contacts().is_empty());
}
