//! What the offscreen rendering tests share: a headless renderer on whatever Vulkan device
//! exists (lavapipe without a GPU) with the environment's switches, validation required, and
//! the questions they ask of its pixels.
#![allow(dead_code)]

use airpuppet::core::camera::OrbitCamera;
use airpuppet::core::Effector;
use airpuppet::gpu::offscreen::{Headless, RgbaImage};
use airpuppet::gpu::scene::{
    path_colour, ContactMark, FrameInput, Trajectories, TrajectoryView, BACKGROUND,
};
use airpuppet::gpu::{RenderOptions, Validation};
use glam::Vec2;

/// A `w` x `h` headless renderer with the renderer's switches of the environment
/// (`AIRPUPPET_GPU`, `AIRPUPPET_MSAA`, …, as the binary reads them) and validation required.
pub fn headless(w: u32, h: u32) -> Headless {
    let opts = RenderOptions {
        validation: Validation::Required,
        ..airpuppet::app::switches::render_options()
    };
    match Headless::new(&opts, w, h) {
        Ok(h) => h,
        Err(e) => panic!("no Vulkan device for the rendering tests: {e}"),
    }
}

/// The paths of `tr` seen from `camera` with the playhead at `time`, `selected`'s path in full
/// and the others faded, and `contacts` marked.
pub fn render_paths(
    h: &mut Headless,
    camera: OrbitCamera,
    tr: &Trajectories,
    (time, selected): (f64, Effector),
    contacts: &[ContactMark],
) -> RgbaImage {
    let input = FrameInput {
        trajectories: Some(tr),
        view: TrajectoryView {
            time,
            selected: Some(selected),
            ..TrajectoryView::default()
        },
        contacts,
        ..FrameInput::empty(camera)
    };
    h.render(&input).expect("render")
}

/// Whether a pixel within `radius` px of `at` is accepted by `f`.
pub fn near(img: &RgbaImage, at: Vec2, radius: i64, f: impl Fn([u8; 4]) -> bool) -> bool {
    let (cx, cy) = (at.x.floor() as i64, at.y.floor() as i64);
    (-radius..=radius)
        .any(|dy| (-radius..=radius).any(|dx| img.pixel(cx + dx, cy + dy).is_some_and(&f)))
}

/// How many of `points` have a pixel within 1 px that `f` accepts.
pub fn hits(img: &RgbaImage, points: &[Vec2], f: impl Fn([u8; 4]) -> bool) -> usize {
    points.iter().filter(|p| near(img, **p, 1, &f)).count()
}

/// Within 6 (of 255) of the background colour on every channel.
pub fn is_background(p: [u8; 4]) -> bool {
    (0..3).all(|k| (p[k] as f32 - BACKGROUND[k] * 255.0).abs() <= 6.0)
}

/// Within 30 (of 255) of some colour of the path gradient: a path drawn in full, not faded.
pub fn is_full_path_colour(p: [u8; 4]) -> bool {
    (0..=100).any(|i| {
        let c = path_colour(i as f32 / 100.0);
        (0..3).all(|k| (p[k] as f32 - c[k] * 255.0).abs() <= 30.0)
    })
}
