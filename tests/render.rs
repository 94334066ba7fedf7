//! Rendering tests on whatever Vulkan device exists (lavapipe without a GPU), validation layer
//! required and zero validation messages allowed; assertions on pixels.

use std::process::Command;

use airpuppet::core::camera::{project, OrbitCamera};
use airpuppet::core::{Effector, Key, Take, Track};
use airpuppet::gpu::offscreen::{Headless, RgbaImage};
use airpuppet::gpu::renderer::PATH_HALF_WIDTH;
use airpuppet::gpu::scene::{path_colour, CharacterPose, FrameInput, Trajectories, BACKGROUND};
use airpuppet::gpu::take_scene::{ShowOptions, StandIn, TakeScene};
use glam::{DQuat, Mat4, Vec2, Vec3};

mod render_common;
use render_common::{headless, near};

const W: u32 = 320;
const H: u32 = 240;

fn assert_no_validation(h: &Headless) {
    let log = h.instance.validation_log();
    assert!(h.instance.validation_enabled());
    assert_eq!(log.count(), 0, "validation messages: {:#?}", log.messages());
}

/// Writes `img` as `name` into `AIRPUPPET_TEST_PNG_DIR` when that is set, to look at.
fn keep_png(img: &RgbaImage, name: &str) {
    if let Ok(dir) = std::env::var("AIRPUPPET_TEST_PNG_DIR") {
        let _ = img.write_png(&std::path::Path::new(&dir).join(name));
    }
}

fn track(keys: impl Iterator<Item = (f64, Vec3)>) -> Track {
    Track::new(
        keys.map(|(t, p)| Key::new(t, p.as_dvec3(), DQuat::IDENTITY))
            .collect(),
    )
    .expect("valid keys")
}

/// A left hand sweeping an arc in front of the character over 2 s.
fn left_hand_arc() -> Track {
    track((0..=20).map(|i| {
        let s = i as f32 / 20.0;
        let a = s * std::f32::consts::PI;
        (
            i as f64 * 0.1,
            Vec3::new(0.25 + 0.35 * a.cos(), 1.0 + 0.35 * a.sin(), 0.35),
        )
    }))
}

fn full_take() -> Take {
    let mut take = Take::new("demo");
    take.set_track(Effector::LeftHand, left_hand_arc());
    let line = |from: Vec3, to: Vec3| {
        track((0..=10).map(move |i| (i as f64 * 0.2, from.lerp(to, i as f32 / 10.0))))
    };
    take.set_track(
        Effector::RightHand,
        line(Vec3::new(-0.35, 0.8, 0.2), Vec3::new(-0.6, 1.5, 0.1)),
    );
    take.set_track(
        Effector::LeftFoot,
        line(Vec3::new(0.12, 0.05, -0.2), Vec3::new(0.12, 0.3, 0.4)),
    );
    take.set_track(
        Effector::RightFoot,
        line(Vec3::new(-0.12, 0.05, 0.3), Vec3::new(-0.3, 0.05, -0.3)),
    );
    take.set_track(
        Effector::Head,
        line(Vec3::new(-0.5, 1.9, 0.8), Vec3::new(0.5, 1.9, 0.8)),
    );
    take.set_track(
        Effector::Root,
        line(Vec3::new(-0.3, 0.95, 0.0), Vec3::new(0.3, 0.95, 0.0)),
    );
    take
}

fn camera() -> OrbitCamera {
    OrbitCamera::from_degrees(20.0, 10.0, 3.2)
}

/// Within `tol` (0..255 per channel) of some colour of the path gradient.
fn is_path_colour(p: [u8; 4], tol: f32) -> bool {
    (0..=200).any(|i| {
        let c = path_colour(i as f32 / 200.0);
        (0..3).all(|k| (p[k] as f32 - c[k] * 255.0).abs() <= tol)
    })
}

fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let h = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - a - ab * h).length()
}

/// The track's curve projected to pixels (dense samples).
fn projected_curve(track: &Track, cam: &OrbitCamera) -> Vec<Vec2> {
    let m = cam.clip_from_world(W, H);
    let (t0, t1) = (track.start_time(), track.end_time());
    (0..=2000)
        .filter_map(|i| {
            project(
                m,
                track.position(t0 + (t1 - t0) * i as f64 / 2000.0).as_vec3(),
                W,
                H,
            )
        })
        .collect()
}

fn distance_to_curve(p: Vec2, curve: &[Vec2]) -> f32 {
    curve
        .windows(2)
        .map(|w| segment_distance(p, w[0], w[1]))
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn scene_renders_more_than_the_background_without_validation_messages() {
    let mut h = headless(W, H);
    let mut scene = TakeScene::new(&mut h, full_take(), StandIn, 1).expect("scene");
    let opts = ShowOptions {
        camera: camera(),
        time: 1.0,
        selected: Some(Effector::LeftHand),
        ..ShowOptions::default()
    };
    let img = scene.render(&mut h, &opts).expect("render");
    let bg = BACKGROUND.map(|c| (c * 255.0).round() as u8);
    let mut colours = std::collections::HashSet::new();
    let mut not_bg = 0;
    for p in img.pixels.chunks_exact(4) {
        colours.insert([p[0], p[1], p[2]]);
        if (0..3).any(|k| (p[k] as i32 - bg[k] as i32).abs() > 3) {
            not_bg += 1;
        }
    }
    assert!(colours.len() > 50, "only {} colours", colours.len());
    assert!(
        not_bg > (W * H / 50) as usize,
        "only {not_bg} pixels differ from the background"
    );
    assert!(
        img.pixels.chunks_exact(4).all(|p| p[3] == 255),
        "opaque output"
    );
    keep_png(&img, "scene.png");
    assert_no_validation(&h);
}

/// A take of the [`left_hand_arc`] alone, rendered from [`camera`] with the left hand
/// selected, at `time` with `segment`: the renderer, the arc and the image.
fn render_arc(time: f64, segment: Option<(f64, f64)>) -> (Headless, Track, RgbaImage) {
    let mut h = headless(W, H);
    let mut take = Take::new("arc");
    let arc = left_hand_arc();
    take.set_track(Effector::LeftHand, arc.clone());
    let mut scene = TakeScene::new(&mut h, take, StandIn, 1).expect("scene");
    let opts = ShowOptions {
        camera: camera(),
        time,
        selected: Some(Effector::LeftHand),
        segment,
        ..ShowOptions::default()
    };
    let img = scene.render(&mut h, &opts).expect("render");
    (h, arc, img)
}

#[test]
fn trajectory_colour_is_at_the_projected_keys_and_nowhere_else() {
    let (h, arc, img) = render_arc(0.0, None);
    keep_png(&img, "trajectory.png");
    let cam = camera();
    let m = cam.clip_from_world(W, H);
    let marker = project(m, arc.first().pos.as_vec3(), W, H).expect("first key visible");
    let duration = arc.end_time() as f32;
    let mut checked = 0;
    for k in arc.keys() {
        let p = project(m, k.pos.as_vec3(), W, H).expect("keys are in view");
        if (p - marker).length() < 10.0 {
            continue; // under the current-time marker
        }
        let expected = path_colour(k.t as f32 / duration);
        let close =
            |px: [u8; 4]| (0..3).all(|i| (px[i] as f32 - expected[i] * 255.0).abs() <= 40.0);
        assert!(
            near(&img, p, 1, close),
            "no path colour {expected:?} near key t={} at {p}",
            k.t
        );
        checked += 1;
    }
    assert!(checked >= 15);
    let curve = projected_curve(&arc, &cam);
    let mut path_pixels = 0;
    for y in 0..H {
        for x in 0..W {
            let px = img.pixel(x as i64, y as i64).expect("in image");
            if is_path_colour(px, 24.0) {
                path_pixels += 1;
                let d = distance_to_curve(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), &curve);
                assert!(
                    d <= PATH_HALF_WIDTH + 2.0,
                    "path colour {px:?} at ({x}, {y}), {d} px from the path"
                );
            }
        }
    }
    assert!(path_pixels > 100, "only {path_pixels} path pixels");
    assert_no_validation(&h);
}

#[test]
fn inspection_shows_every_path_and_other_modes_only_the_selected_one() {
    let mut h = headless(W, H);
    let take = full_take();
    let mut scene = TakeScene::new(&mut h, take.clone(), StandIn, 1).expect("scene");
    let cam = OrbitCamera::from_degrees(30.0, 15.0, 3.6);
    let m = cam.clip_from_world(W, H);
    let visible_fraction = |img: &RgbaImage, e: Effector| {
        let t = take.track(e).expect("track");
        let pts: Vec<Vec2> = (0..=40)
            .filter_map(|i| {
                project(
                    m,
                    t.position(t.end_time() * i as f64 / 40.0).as_vec3(),
                    W,
                    H,
                )
            })
            .collect();
        let hits = pts
            .iter()
            .filter(|&&p| near(img, p, 2, |px| is_path_colour(px, 30.0)))
            .count();
        hits as f32 / pts.len().max(1) as f32
    };
    let inspect = ShowOptions {
        camera: cam,
        time: 0.0,
        inspect: true,
        ..ShowOptions::default()
    };
    let img = scene.render(&mut h, &inspect).expect("render");
    keep_png(&img, "inspect.png");
    for e in Effector::ALL {
        let f = visible_fraction(&img, e);
        assert!(
            f > 0.6,
            "{e}: only {f} of its path shows in inspection mode"
        );
    }
    let edit = ShowOptions {
        inspect: false,
        selected: Some(Effector::Head),
        ..inspect
    };
    let img = scene.render(&mut h, &edit).expect("render");
    assert!(visible_fraction(&img, Effector::Head) > 0.6);
    for e in [Effector::LeftFoot, Effector::RightFoot] {
        let f = visible_fraction(&img, e);
        assert!(f < 0.2, "{e}: faded path shows in full ({f})");
    }
    assert_no_validation(&h);
}

#[test]
fn segment_is_highlighted() {
    let (h, arc, img) = render_arc(2.0, Some((0.5, 1.0)));
    let m = camera().clip_from_world(W, H);
    let hl = airpuppet::gpu::scene::SEGMENT_HIGHLIGHT;
    let is_hl = |px: [u8; 4]| (0..3).all(|i| (px[i] as f32 - hl[i] * 255.0).abs() <= 40.0);
    let at = |t: f64| project(m, arc.position(t).as_vec3(), W, H).expect("visible");
    assert!(near(&img, at(0.75), 1, is_hl), "inside the segment");
    assert!(!near(&img, at(0.2), 1, is_hl), "before the segment");
    assert!(!near(&img, at(1.5), 1, is_hl), "after the segment");
    assert!(near(&img, at(0.2), 1, |p| is_path_colour(p, 40.0)));
    assert_no_validation(&h);
}

fn centroid_of_non_background(img: &RgbaImage) -> Vec2 {
    let bg = BACKGROUND.map(|c| (c * 255.0).round() as i32);
    let mut sum = Vec2::ZERO;
    let mut n = 0.0;
    for y in 0..img.height {
        for x in 0..img.width {
            let p = img.pixel(x as i64, y as i64).expect("in image");
            if (0..3).any(|k| (p[k] as i32 - bg[k]).abs() > 6) {
                sum += Vec2::new(x as f32, y as f32);
                n += 1.0;
            }
        }
    }
    assert!(n > 100.0, "the character is visible");
    sum / n
}

#[test]
fn a_different_time_moves_the_character() {
    let mut h = headless(W, H);
    let take = full_take();
    let mesh = h
        .renderer
        .upload_mesh(&airpuppet::gpu::stand_in::mesh())
        .expect("mesh");
    let cam = OrbitCamera::from_degrees(0.0, 0.0, 3.5);
    let mut centres = Vec::new();
    for t in [0.0, 2.0] {
        let skinning = airpuppet::gpu::stand_in::skinning(&take.sample(t));
        let input = FrameInput {
            character: Some(CharacterPose {
                meshes: &[mesh],
                skinning: &skinning,
                world_from_model: Mat4::IDENTITY,
            }),
            ..FrameInput::empty(cam)
        };
        let img = h.render(&input).expect("render");
        centres.push(centroid_of_non_background(&img));
    }
    // The root moves 0.6 m along +X (screen right from the front).
    assert!(centres[1].x - centres[0].x > 15.0, "centroids {centres:?}");
    assert_no_validation(&h);
}

#[test]
fn trajectories_upload_only_when_the_take_changes() {
    let mut h = headless(64, 48);
    let take = full_take();
    let cam = camera();
    // (the take's generation, frames drawn with it, uploads so far)
    for (generation, frames, uploads) in [(1, 3, 1), (2, 2, 2)] {
        let tr = Trajectories::from_take(&take, generation);
        for _ in 0..frames {
            let input = FrameInput {
                trajectories: Some(&tr),
                ..FrameInput::empty(cam)
            };
            h.render(&input).expect("render");
        }
        assert_eq!(
            h.renderer.trajectory_uploads(),
            uploads,
            "after {frames} frames of generation {generation}"
        );
    }
    assert_no_validation(&h);
}

/// `airpuppet render`, its arguments to add.
fn render() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_airpuppet"));
    c.arg("render");
    c
}

/// Runs `cmd` with the validation layer on, asserting exit 0 and no validation output (`what`
/// names the run in the messages).
fn assert_renders(what: &str, cmd: &mut Command) {
    let r = cmd
        .env("AIRPUPPET_VALIDATION", "1")
        .output()
        .expect("run airpuppet");
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(0), "{what}: {stderr}");
    assert!(
        !stderr.contains("vulkan"),
        "{what}: validation output: {stderr}"
    );
}

/// Runs `cmd`, asserting that it is refused as bad input: exit code 2.
fn assert_refused(what: &str, cmd: &mut Command) {
    let r = cmd.output().expect("run airpuppet");
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{what}: {stderr}");
}

#[test]
fn render_without_a_vulkan_driver_exits_1_with_one_line() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("x.png");
    let result = render()
        .arg("--out")
        .arg(&out)
        .env("VK_ICD_FILENAMES", dir.path().join("missing_icd.json"))
        .env("VK_DRIVER_FILES", dir.path().join("missing_icd.json"))
        .env("RUST_BACKTRACE", "0")
        .output()
        .expect("run airpuppet");
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "one line: {stderr}");
    assert!(
        lines[0].contains("apt-get install mesa-vulkan-drivers libvulkan1"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn render_command_writes_a_png() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("rest.png");
    assert_renders(
        "the rest pose",
        render()
            .args(["--size", "96x64", "--camera", "10,5,3", "--out"])
            .arg(&out),
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&out).expect("png written"),
    ));
    let reader = decoder.read_info().expect("png header");
    assert_eq!((reader.info().width, reader.info().height), (96, 64));
    for bad in [["--size", "0x10"], ["--camera", "1,2"], ["--time", "nan"]] {
        assert_refused(
            &format!("{bad:?}"),
            render().arg("--out").arg(&out).args(bad),
        );
    }
}

fn read_png(path: &std::path::Path) -> RgbaImage {
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(path).expect("png written"),
    ));
    let mut reader = decoder.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("png data");
    buf.truncate(info.buffer_size());
    RgbaImage {
        width: info.width,
        height: info.height,
        pixels: buf,
    }
}

fn differing_pixels(a: &RgbaImage, b: &RgbaImage) -> usize {
    a.pixels
        .chunks_exact(4)
        .zip(b.pixels.chunks_exact(4))
        .filter(|(p, q)| (0..3).any(|k| p[k].abs_diff(q[k]) > 8))
        .count()
}

#[test]
fn render_command_draws_a_take_file_at_two_times_and_in_inspection_mode() {
    let dir = tempfile::tempdir().expect("temp dir");
    let take_path = dir.path().join("full.take.json");
    airpuppet::io::take_file::save(&take_path, &full_take()).expect("save take");
    let render_at = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        assert_renders(
            name,
            render()
                .arg(&take_path)
                .args(["--size", "200x150", "--camera", "20,10,3.5", "--out"])
                .arg(&out)
                .args(extra),
        );
        read_png(&out)
    };
    let a = render_at("a.png", &["--time", "0"]);
    let b = render_at("b.png", &["--time", "2"]);
    let inspect = render_at("i.png", &["--time", "0", "--inspect"]);
    assert_eq!((a.width, a.height), (200, 150));
    assert!(
        differing_pixels(&a, &b) > 300,
        "the character moved between t=0 and t=2"
    );
    let count_path = |img: &RgbaImage| {
        img.pixels
            .chunks_exact(4)
            .filter(|p| is_path_colour([p[0], p[1], p[2], 255], 24.0))
            .count()
    };
    assert!(
        count_path(&inspect) > count_path(&a) + 100,
        "inspection shows every path in full"
    );

    std::fs::write(dir.path().join("bad.take.json"), b"{ not json").expect("write");
    assert_refused(
        "bad.take.json",
        render()
            .arg(dir.path().join("bad.take.json"))
            .arg("--out")
            .arg(dir.path().join("bad.png")),
    );
}

#[test]
fn shared_third_party_models_render() {
    let dir = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/testdata/models"
    ));
    if !dir.is_dir() {
        println!(
            "notice: {} is absent: third-party model rendering skipped",
            dir.display()
        );
        return;
    }
    let out_dir = tempfile::tempdir().expect("temp dir");
    let bg = BACKGROUND.map(|c| (c * 255.0).round() as i32);
    for model in ["RiggedFigure.gltf", "KayKit_Knight.glb"] {
        let path = dir.join(model);
        if !path.is_file() {
            println!("notice: {} is absent: skipped", path.display());
            continue;
        }
        let mut images = Vec::new();
        for time in ["0", "2"] {
            let out = out_dir.path().join(format!("{model}-{time}.png"));
            assert_renders(
                model,
                render()
                    .arg("--rig")
                    .arg(&path)
                    .args(["--size", "240x180", "--time", time, "--out"])
                    .arg(&out),
            );
            images.push(read_png(&out));
        }
        let drawn = images[0]
            .pixels
            .chunks_exact(4)
            .filter(|p| (0..3).any(|k| (p[k] as i32 - bg[k]).abs() > 6))
            .count();
        assert!(drawn > 2500, "{model}: only {drawn} pixels drawn");
        assert!(
            differing_pixels(&images[0], &images[1]) > 200,
            "{model}: the pose changes with time"
        );
    }
    let fox = dir.join("Fox.glb");
    if fox.is_file() {
        assert_refused(
            "a four-legged model is no humanoid rig",
            render()
                .arg("--rig")
                .arg(&fox)
                .arg("--out")
                .arg(out_dir.path().join("fox.png")),
        );
    }
}

/// Frames that start from the cached layer of grid and paths look like frames drawn in full:
/// two renderers see the same sequence of frames (playback with a still camera, then a new
/// selection, segment, camera and take), one with the cache and one without. Pixels away from
/// the character are equal; where the paths are composited over it, within rounding.
#[test]
fn frames_from_the_cached_layer_match_frames_drawn_in_full() {
    let rig = match airpuppet::io::gltf_rig::builtin_rig() {
        Ok(r) => r.rig,
        Err(e) => panic!("built-in rig: {e}"),
    };
    let posing = || airpuppet::gpu::take_scene::RigPosing::new(rig.clone());
    let mut cached = headless(W, H);
    let mut direct = headless(W, H);
    direct.renderer.set_layer_cache(false);
    let mut scene_c = TakeScene::new(&mut cached, full_take(), posing(), 1).expect("scene");
    let mut scene_d = TakeScene::new(&mut direct, full_take(), posing(), 1).expect("scene");
    let base = ShowOptions {
        camera: OrbitCamera::from_degrees(0.0, 5.0, 2.6),
        selected: Some(Effector::LeftHand),
        ..ShowOptions::default()
    };
    let mut frames = Vec::new();
    for i in 0..4 {
        frames.push(ShowOptions {
            time: 0.3 + 0.4 * i as f64,
            ..base
        });
    }
    let other = ShowOptions {
        selected: Some(Effector::RightHand),
        segment: Some((0.4, 1.2)),
        ..base
    };
    for i in 0..3 {
        frames.push(ShowOptions {
            time: 0.5 + 0.5 * i as f64,
            ..other
        });
    }
    let turned = ShowOptions {
        camera: OrbitCamera::from_degrees(35.0, 15.0, 3.0),
        ..other
    };
    for i in 0..4 {
        frames.push(ShowOptions {
            time: 1.9 - 0.3 * i as f64,
            ..turned
        });
    }
    let mut images = Vec::new();
    for (n, opts) in frames.iter().enumerate() {
        if n == 8 {
            // A new take (generation) while the view stays.
            let mut take = full_take();
            take.set_track(Effector::LeftHand, left_hand_arc_lower());
            for s in [&mut scene_c.take, &mut scene_d.take] {
                *s = take.clone();
            }
            scene_c.trajectories = Trajectories::from_take(&take, 2);
            scene_d.trajectories = Trajectories::from_take(&take, 2);
        }
        let a = scene_c.render(&mut cached, opts).expect("cached frame");
        let b = scene_d.render(&mut direct, opts).expect("direct frame");
        assert_alike(n, &a, &b);
        images.push(a);
    }
    // A path drag of the left hand, selected: its path changes every frame and is drawn live
    // over the cached layer of the others, which (after one frame in full for the new
    // selection) is built once, the live path left out, and reused.
    let built = cached.renderer.layer_stats();
    let mut take = scene_c.take.clone();
    for k in 0..5 {
        let lowered = track(
            left_hand_arc()
                .keys()
                .iter()
                .map(|key| (key.t, key.pos.as_vec3() - Vec3::Y * (0.04 * k as f32))),
        );
        let window = (lowered.start_time(), lowered.end_time());
        take.set_track(Effector::LeftHand, lowered);
        let live =
            scene_c
                .trajectories
                .clone()
                .respliced(&take, 3 + k as u64, Effector::LeftHand, window);
        for (scene, tr) in [(&mut scene_c, live.clone()), (&mut scene_d, live)] {
            scene.take = take.clone();
            scene.trajectories = tr;
        }
        let opts = ShowOptions {
            time: 1.0,
            selected: Some(Effector::LeftHand),
            ..turned
        };
        let a = scene_c.render(&mut cached, &opts).expect("cached frame");
        let b = scene_d.render(&mut direct, &opts).expect("direct frame");
        assert_alike(11 + k, &a, &b);
        if k > 0 {
            assert!(
                differing_pixels(&a, &images[images.len() - 1]) > 50,
                "the path moved"
            );
        }
        images.push(a);
    }
    let live = cached.renderer.layer_stats();
    assert_eq!(
        (
            live.direct - built.direct,
            live.builds - built.builds,
            live.hits - built.hits
        ),
        (1, 1, 3),
        "{live:?}"
    );
    // The sequence means something: the character moved between frames, and most frames came
    // from the cache (after each change of view: one frame in full, one building it; after a
    // change of take alone: one building it).
    assert!(differing_pixels(&images[0], &images[1]) > 100);
    assert_eq!(built.builds, 3, "{built:?}");
    assert_eq!(built.hits, 2 + 1 + 2, "{built:?}");
    assert_eq!(direct.renderer.layer_stats().hits, 0);
    assert_no_validation(&cached);
    assert_no_validation(&direct);
}

/// Frame `n` from the cached layer against the same frame drawn in full: pixels away from the
/// character equal, where the paths are composited over it within rounding.
fn assert_alike(n: usize, a: &RgbaImage, b: &RgbaImage) {
    let mut worst = 0;
    let mut unequal = 0;
    for (pa, pb) in a.pixels.chunks_exact(4).zip(b.pixels.chunks_exact(4)) {
        let d = (0..4).map(|k| pa[k].abs_diff(pb[k])).max().unwrap_or(0);
        worst = worst.max(d);
        unequal += usize::from(d > 0);
    }
    assert!(worst <= 3, "frame {n}: a channel differs by {worst}");
    assert!(
        unequal < (W * H / 100) as usize,
        "frame {n}: {unequal} pixels differ"
    );
    keep_png(a, &format!("cached_{n}.png"));
}

/// The left hand's arc, 20 cm lower.
fn left_hand_arc_lower() -> Track {
    track(
        left_hand_arc()
            .keys()
            .iter()
            .map(|k| (k.t, k.pos.as_vec3() - Vec3::new(0.0, 0.2, 0.0))),
    )
}

/// With `visible`, the frame is drawn within that rectangle only, with the pixels of the
/// whole frame drawn there: directly, building the cached layer and from it.
#[test]
fn only_the_visible_rectangle_is_drawn() {
    let take = full_take();
    let tr = Trajectories::from_take(&take, 1);
    let background = [0.8, 0.2, 0.6];
    let frame = |visible| FrameInput {
        grid: true,
        background,
        trajectories: Some(&tr),
        view: airpuppet::gpu::scene::TrajectoryView {
            time: 1.0,
            selected: Some(Effector::LeftHand),
            ..Default::default()
        },
        visible,
        ..FrameInput::empty(OrbitCamera::from_degrees(0.0, 5.0, 2.6))
    };
    let mut whole = headless(W, H);
    let full = whole.render(&frame(None)).expect("whole frame");
    let mut part = headless(W, H);
    let (x0, y0, w, h) = (W / 4, H / 5, W / 2, H / 2);
    let inside = |i: usize| {
        let (x, y) = ((i as u32) % W, (i as u32) / W);
        (x0..x0 + w).contains(&x) && (y0..y0 + h).contains(&y)
    };
    let bg = background.map(|c| (c * 255.0).round() as u8);
    for n in 0..3 {
        let img = part.render(&frame(Some((x0, y0, w, h)))).expect("part");
        let (mut differ, mut cleared_outside) = (0, 0);
        for (i, (a, b)) in img
            .pixels
            .chunks_exact(4)
            .zip(full.pixels.chunks_exact(4))
            .enumerate()
        {
            if inside(i) {
                differ += usize::from((0..4).any(|k| a[k].abs_diff(b[k]) > 3));
            } else {
                cleared_outside += usize::from(a[..3] == bg);
            }
        }
        assert_eq!(
            differ, 0,
            "frame {n}: pixels inside differ from the whole frame's"
        );
        assert!(
            cleared_outside < (W * H / 100) as usize,
            "frame {n}: {cleared_outside} pixels outside were drawn"
        );
        if n == 0 {
            assert!(
                differing_pixels(&img, &full) > 0,
                "the whole frame has more than the rectangle"
            );
        }
    }
    let stats = part.renderer.layer_stats();
    assert_eq!(
        (stats.direct, stats.builds, stats.hits),
        (1, 1, 1),
        "{stats:?}"
    );
    assert_no_validation(&part);
}
