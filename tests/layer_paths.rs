//! The paths drawn from the take's composition of its layers, and the faint path of the motion
//! below the selected layer (lavapipe, validation required; assertions on pixels).

use airpuppet::core::camera::{project, OrbitCamera};
use airpuppet::core::layer::{Layer, LayerMode};
use airpuppet::core::{Effector, Key, Take, Track};
use airpuppet::gpu::offscreen::{Headless, RgbaImage};
use airpuppet::gpu::scene::Trajectories;
use glam::{DQuat, DVec3, Vec2, Vec3};

mod render_common;
use render_common::{hits, is_background, is_full_path_colour, render_paths};

const W: u32 = 320;
const H: u32 = 240;
const LIFT: f64 = 0.2;

fn headless() -> Headless {
    render_common::headless(W, H)
}

/// 11 keys over 2 s at `at(s)`, s in [0, 1].
fn track(at: impl Fn(f64) -> DVec3) -> Track {
    Track::new(
        (0..=10)
            .map(|i| Key::new(i as f64 * 0.2, at(i as f64 / 10.0), DQuat::IDENTITY))
            .collect(),
    )
    .expect("valid keys")
}

fn base_line(s: f64) -> DVec3 {
    DVec3::new(-0.5 + s, 1.0 + 0.1 * s, 0.0)
}

/// A right hand moving across, and an additive layer lifting it `LIFT` m all along.
fn lifted_take() -> Take {
    let mut take = Take::new("lift");
    take.set_track(Effector::RightHand, track(base_line));
    let mut layer = Layer::new("lift", LayerMode::Additive);
    layer.set_fade(0.0).expect("fade");
    layer.set_track(Effector::RightHand, track(|_| DVec3::new(0.0, LIFT, 0.0)));
    take.insert_layer(0, layer).expect("layer");
    take
}

fn camera() -> OrbitCamera {
    OrbitCamera::from_degrees(0.0, 5.0, 2.5)
}

/// The right hand's path selected, the playhead at 2 s.
fn render(h: &mut Headless, tr: &Trajectories) -> RgbaImage {
    render_paths(h, camera(), tr, (2.0, Effector::RightHand), &[])
}

/// Points of `at(s)` projected to pixels, away from both ends (the playhead's disc).
fn projected(at: impl Fn(f64) -> DVec3) -> Vec<Vec2> {
    let m = camera().clip_from_world(W, H);
    (10..=80)
        .filter_map(|i| project(m, at(i as f64 / 100.0).as_vec3(), W, H))
        .collect()
}

#[test]
fn a_layer_lifting_a_hand_draws_its_path_higher_and_the_motion_below_faintly() {
    let mut h = headless();
    let take = lifted_take();
    let lifted = projected(|s| base_line(s) + DVec3::new(0.0, LIFT, 0.0));
    let base = projected(base_line);
    assert!(
        lifted.len() > 60 && base.len() > 60,
        "the paths are in view"
    );
    assert!(
        (lifted[0].y - base[0].y).abs() > 10.0,
        "the lift is visible on screen"
    );

    // The path drawn is the composition: where the lifted curve projects, not the base.
    let tr = Trajectories::from_take(&take, 1);
    let img = render(&mut h, &tr);
    if let Ok(dir) = std::env::var("AIRPUPPET_TEST_PNG_DIR") {
        let _ = img.write_png(&std::path::Path::new(&dir).join("layer_path.png"));
    }
    assert!(
        hits(&img, &lifted, is_full_path_colour) >= lifted.len() * 9 / 10,
        "the composed path is drawn where base + layer projects"
    );
    assert_eq!(
        hits(&img, &base, |p| !is_background(p)),
        0,
        "nothing is drawn where the base alone would be"
    );

    // With the layer selected, the motion below it (the base here) is drawn faintly.
    let tr = Trajectories::from_take(&take, 1).with_below(&take, Some((Effector::RightHand, 0)));
    let img = render(&mut h, &tr);
    if let Ok(dir) = std::env::var("AIRPUPPET_TEST_PNG_DIR") {
        let _ = img.write_png(&std::path::Path::new(&dir).join("layer_path_below.png"));
    }
    let faint = |p: [u8; 4]| !is_background(p) && !is_full_path_colour(p);
    assert!(
        hits(&img, &base, faint) >= base.len() * 9 / 10,
        "the faint path below is where the base projects"
    );
    assert!(hits(&img, &lifted, is_full_path_colour) >= lifted.len() * 9 / 10);
    // A new below selection is a new upload even with the same take generation.
    assert_eq!(h.renderer.trajectory_uploads(), 2);

    // A muted layer plays nothing: the path is the base again.
    let mut muted = take.clone();
    muted.layer_mut(0).expect("layer").muted = true;
    let img = render(&mut h, &Trajectories::from_take(&muted, 2));
    assert!(hits(&img, &base, is_full_path_colour) >= base.len() * 9 / 10);
    assert_eq!(hits(&img, &lifted, |p| !is_background(p)), 0);

    let log = h.instance.validation_log();
    assert_eq!(log.count(), 0, "validation messages: {:#?}", log.messages());
}

#[test]
fn composed_paths_follow_the_composition_and_unlayered_paths_are_unchanged() {
    use airpuppet::gpu::scene::TrajectoryPath;
    let mut take = lifted_take();
    // A fading layer on the left hand only over part of the take.
    take.set_track(
        Effector::LeftHand,
        track(|s| DVec3::new(0.3, 1.0 + 0.3 * s, 0.2)),
    );
    let mut fade = Layer::new("wave", LayerMode::Additive);
    fade.set_fade(0.3).expect("fade");
    fade.set_track(
        Effector::LeftHand,
        Track::new(
            (0..=4)
                .map(|i| {
                    let t = 0.6 + i as f64 * 0.2;
                    Key::new(t, DVec3::new(0.0, 0.0, 0.1 * i as f64), DQuat::IDENTITY)
                })
                .collect(),
        )
        .expect("valid"),
    );
    take.insert_layer(1, fade).expect("layer");
    take.set_track(Effector::Head, track(|s| DVec3::new(0.0, 1.7, s)));
    for e in [Effector::LeftHand, Effector::RightHand] {
        let path = TrajectoryPath::composed(e, &take).expect("path");
        // Between the path's points, the drawn polyline stays within a few mm of the composed
        // curve.
        for i in 0..=400 {
            let t = i as f64 * 2.0 / 400.0;
            let want = take.sample_effector(e, t).expect("track").0.as_vec3();
            let got = polyline_at(&path.points, t as f32);
            assert!(
                (want - got).length() < 0.003,
                "{e} at {t}: drawn {got}, composed {want}"
            );
        }
    }
    let head = take.track(Effector::Head).expect("head");
    assert_eq!(
        TrajectoryPath::composed(Effector::Head, &take),
        Some(TrajectoryPath::of(Effector::Head, head)),
        "an effector without layer tracks draws exactly its base path"
    );
}

fn polyline_at(points: &[[f32; 4]], t: f32) -> Vec3 {
    let v = |p: &[f32; 4]| Vec3::new(p[0], p[1], p[2]);
    let i = points.partition_point(|p| p[3] <= t);
    if i == 0 {
        return v(&points[0]);
    }
    let Some(b) = points.get(i) else {
        return v(&points[i - 1]);
    };
    let a = &points[i - 1];
    let span = b[3] - a[3];
    v(a).lerp(v(b), if span > 0.0 { (t - a[3]) / span } else { 0.0 })
}
