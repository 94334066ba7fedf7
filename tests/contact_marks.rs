//! Foot contacts marked on the foot paths (DESIGN §3.10; lavapipe, validation required;
//! assertions on pixels): the contacts a cleanup finds are discs in the contact colour at their
//! projected pinned positions, on the selected foot's path and the faded one, and nowhere
//! without contacts; a contact's span of the path is drawn in that colour and only there; frames
//! started from the cached layer show the marks a frame drawn in full shows.

use airpuppet::core::camera::{project, OrbitCamera};
use airpuppet::core::cleanup::{cleanup, CleanupParams};
use airpuppet::core::{Effector, Key, Take, Track};
use airpuppet::gpu::offscreen::{Headless, RgbaImage};
use airpuppet::gpu::scene::{ContactMark, Trajectories, CONTACT_MARK};
use glam::{DQuat, DVec3, Vec2, Vec3};

mod render_common;
use render_common::{hits, is_background, is_full_path_colour, near, render_paths};

const W: u32 = 320;
const H: u32 = 240;
/// Horizontal speed of a swinging foot, m/s; its slide while planted, m/s.
const SWING: f64 = 0.6;
const SLIDE: f64 = 0.02;

fn headless() -> Headless {
    render_common::headless(W, H)
}

/// A foot moving along +x at `z`, planted (sliding slowly, 4 mm below 0) over `[a, b]` from
/// `x = at`, and 8 cm up while it swings (rising and landing over 0.2 s).
fn foot(t: f64, (a, b): (f64, f64), at: f64, z: f64) -> DVec3 {
    let lift = |dt: f64| -0.004 + 0.084 * (dt / 0.2).min(1.0);
    if t < a {
        DVec3::new(at - SWING * (a - t), lift(a - t), z)
    } else if t <= b {
        DVec3::new(at + SLIDE * (t - a), -0.004, z)
    } else {
        DVec3::new(at + SLIDE * (b - a) + SWING * (t - b), lift(t - b), z)
    }
}

fn left(t: f64) -> DVec3 {
    foot(t, (0.8, 1.6), -0.1, 0.0)
}

fn right(t: f64) -> DVec3 {
    foot(t, (1.6, 2.4), 0.2, -0.25)
}

/// 3 s of both feet at 120 Hz.
fn walk() -> Take {
    let track = |f: fn(f64) -> DVec3| {
        Track::new(
            (0..=360)
                .map(|i| Key::new(i as f64 / 120.0, f(i as f64 / 120.0), DQuat::IDENTITY))
                .collect(),
        )
        .expect("valid keys")
    };
    let mut take = Take::new("feet");
    take.set_track(Effector::LeftFoot, track(left));
    take.set_track(Effector::RightFoot, track(right));
    take
}

fn camera() -> OrbitCamera {
    OrbitCamera {
        target: Vec3::new(0.0, 0.05, 0.0),
        ..OrbitCamera::from_degrees(0.0, 25.0, 2.2)
    }
}

fn pixel(p: DVec3) -> Option<Vec2> {
    project(camera().clip_from_world(W, H), p.as_vec3(), W, H)
}

/// The left foot's path in full (selected), the right one's faded; the playhead at the start.
fn render(h: &mut Headless, tr: &Trajectories, contacts: &[ContactMark]) -> RgbaImage {
    let img = render_paths(h, camera(), tr, (0.0, Effector::LeftFoot), contacts);
    assert_eq!(h.validation_messages(), 0, "validation messages");
    img
}

fn is_mark(p: [u8; 4]) -> bool {
    (0..3).all(|k| (p[k] as f32 - CONTACT_MARK[k] * 255.0).abs() <= 8.0)
}

fn count(img: &RgbaImage, f: impl Fn([u8; 4]) -> bool) -> usize {
    img.pixels
        .chunks_exact(4)
        .filter(|p| f([p[0], p[1], p[2], p[3]]))
        .count()
}

/// The projections of `f` at times in `[a, b]` (every 10 ms), farther than `away` pixels from
/// every point of `avoid`.
fn along(f: fn(f64) -> DVec3, (a, b): (f64, f64), avoid: &[Vec2], away: f32) -> Vec<Vec2> {
    let n = ((b - a) * 100.0).round() as usize;
    (0..=n)
        .filter_map(|i| pixel(f(a + (b - a) * i as f64 / n as f64)))
        .filter(|p| avoid.iter().all(|q| q.distance(*p) > away))
        .collect()
}

/// The [`walk`] cleaned with the default parameters, and the marks of the contacts found.
fn cleaned_walk() -> (Take, Vec<ContactMark>) {
    let mut take = walk();
    let cleaned = cleanup(&take, &CleanupParams::default()).expect("cleanup");
    cleaned.apply_to(&mut take);
    let contacts = cleaned.contacts.iter().map(ContactMark::from).collect();
    (take, contacts)
}

#[test]
fn contacts_a_cleanup_finds_are_discs_at_their_pinned_positions_on_both_feet() {
    let (take, contacts) = cleaned_walk();
    for e in [Effector::LeftFoot, Effector::RightFoot] {
        assert_eq!(
            contacts.iter().filter(|c| c.effector == e).count(),
            1,
            "one contact of {e}: {contacts:?}"
        );
    }
    let mut h = headless();
    let tr = Trajectories::from_take(&take, 1);
    let marked = render(&mut h, &tr, &contacts);
    let plain = render(&mut h, &tr, &[]);
    if let Ok(dir) = std::env::var("AIRPUPPET_TEST_PNG_DIR") {
        let _ = marked.write_png(&std::path::Path::new(&dir).join("contact_marks.png"));
    }
    for c in &contacts {
        let at = pixel(c.position.as_dvec3()).expect("pinned position in view");
        assert!(
            at.x > 10.0 && at.x < W as f32 - 10.0 && at.y > 10.0 && at.y < H as f32 - 10.0,
            "{at}"
        );
        assert!(
            near(&marked, at, 1, is_mark),
            "{} contact marked at {at}",
            c.effector
        );
        assert!(!near(&plain, at, 1, is_mark), "no mark without contacts");
        assert!(
            near(&plain, at, 1, |p| !is_background(p)),
            "the path passes there"
        );
    }
    assert!(count(&marked, is_mark) >= 2 * 9, "two discs");
    assert_eq!(
        count(&plain, is_mark),
        0,
        "no contact colour without contacts"
    );
}

#[test]
fn a_contacts_span_of_the_path_is_drawn_in_the_mark_colour_and_only_there() {
    let take = walk();
    let tr = Trajectories::from_take(&take, 1);
    // Spans over swinging stretches (long on screen), given as a caller would give them.
    let spans = [
        (Effector::LeftFoot, left as fn(f64) -> DVec3, (0.1, 0.7)),
        (Effector::RightFoot, right, (0.2, 1.2)),
    ];
    let contacts: Vec<ContactMark> = spans
        .iter()
        .map(|&(effector, f, (start, end))| ContactMark {
            effector,
            position: f(1.2).as_vec3(),
            start,
            end,
        })
        .collect();
    let discs: Vec<Vec2> = contacts
        .iter()
        .filter_map(|c| pixel(c.position.as_dvec3()))
        .collect();
    let mut h = headless();
    let img = render(&mut h, &tr, &contacts);
    for &(e, f, (a, b)) in &spans {
        // Inside the span, away from its ends and the discs.
        let inside = along(f, (a + 0.05, b - 0.05), &discs, 10.0);
        assert!(inside.len() > 30, "{e}: the span is on screen");
        let on_mark = hits(&img, &inside, is_mark);
        assert!(
            on_mark * 10 >= inside.len() * 9,
            "{e}: {on_mark} of {} span points in the mark colour",
            inside.len()
        );
    }
    // The faded foot's path just after its span (which ends between two path points: the
    // swing is straight until 1.4 s, simplified to its ends) is not marked.
    let beyond = along(right, (1.3, 1.55), &discs, 10.0);
    assert!(
        beyond.len() > 10,
        "the faded path after the span is on screen"
    );
    assert!(
        beyond.iter().all(|p| !near(&img, *p, 1, is_mark)),
        "the span stops at the contact's end"
    );
    // The selected foot's path after its span is in the path's colours, not the mark's.
    let start = pixel(left(0.0)).expect("start in view");
    let after = along(
        left,
        (1.9, 2.8),
        &[discs.clone(), vec![start]].concat(),
        10.0,
    );
    assert!(after.len() > 30, "the path after the span is on screen");
    let marked = hits(&img, &after, is_mark);
    let path = hits(&img, &after, is_full_path_colour);
    assert_eq!(marked, 0, "no mark colour outside the span");
    assert!(path * 10 >= after.len() * 9, "{path} of {}", after.len());
}

#[test]
fn frames_from_the_cached_layer_show_the_marks_of_a_frame_drawn_in_full() {
    let (take, contacts) = cleaned_walk();
    let tr = Trajectories::from_take(&take, 1);
    let mut cached = headless();
    let mut direct = headless();
    direct.renderer.set_layer_cache(false);
    let reference = render(&mut direct, &tr, &contacts);
    // The first frame is drawn in full, the second builds the layer, the rest start from it;
    // the marks come and go while the layer stays.
    let frames: Vec<RgbaImage> = [true, true, true, false, true]
        .iter()
        .map(|&with| render(&mut cached, &tr, if with { &contacts } else { &[] }))
        .collect();
    let stats = cached.renderer.layer_stats();
    assert!(stats.hits >= 3, "{stats:?}");
    let marks = count(&reference, is_mark);
    assert!(marks > 0);
    for (n, (img, with)) in frames
        .iter()
        .zip([true, true, true, false, true])
        .enumerate()
    {
        let c = count(img, is_mark);
        if with {
            assert!(c.abs_diff(marks) <= marks / 10, "frame {n}: {c} vs {marks}");
        } else {
            assert_eq!(c, 0, "frame {n}: no contacts, no marks");
        }
    }
}
