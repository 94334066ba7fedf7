//! Frame time of the editor scene (built-in rig posed by IK, six trajectories of 10 000 points) at 1280x720
//! offscreen, next to an empty frame (clear only) of the same renderer; plus the CPU time per
//! frame spent in this crate's code. Run: `cargo bench --bench render`.

use std::time::Duration;

use airpuppet::core::camera::OrbitCamera;
use airpuppet::core::{Effector, Key, Take, Track};
use airpuppet::gpu::offscreen::Headless;
use airpuppet::gpu::scene::{
    CharacterPose, EffectorCube, EffectorState, FrameInput, Trajectories, TrajectoryView,
};
use airpuppet::gpu::take_scene::{upload_character, Posing, RigPosing};
use airpuppet::gpu::{RenderOptions, Validation};
use criterion::{criterion_group, criterion_main, Criterion};
use glam::{DQuat, DVec3, Mat4};

const W: u32 = 1280;
const H: u32 = 720;
const POINTS: usize = 10_000;

/// Six tracks of 10 000 keys at 120 Hz (one key per path point: no subdivision at that rate).
fn big_take() -> Take {
    let mut take = Take::new("bench");
    for (i, e) in Effector::ALL.into_iter().enumerate() {
        let points = std::env::var("AIRPUPPET_BENCH_POINTS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(POINTS);
        let keys = (0..points)
            .map(|k| {
                let t = k as f64 / 120.0;
                let a = t * (0.7 + i as f64 * 0.13);
                let p = DVec3::new(
                    0.5 * a.cos() + (i as f64 - 2.5) * 0.2,
                    1.0 + 0.4 * (1.3 * a).sin(),
                    0.4 * a.sin(),
                );
                Key::new(t, p, DQuat::IDENTITY)
            })
            .collect();
        take.set_track(e, Track::new(keys).expect("valid keys"));
    }
    take
}

fn bench(c: &mut Criterion) {
    // The renderer's switches of the environment (AIRPUPPET_GPU, AIRPUPPET_MSAA, ...), as
    // the binary reads them, with validation off.
    let opts = RenderOptions {
        validation: Validation::Off,
        ..airpuppet::app::switches::render_options()
    };
    let mut h = match Headless::new(&opts, W, H) {
        Ok(h) => h,
        Err(e) => {
            eprintln!("render bench skipped: {e}");
            return;
        }
    };
    println!("device: {}", h.device.name());
    let take = big_take();
    let trajectories = Trajectories::from_take(&take, 1);
    println!("trajectory points: {}", trajectories.point_count());
    // `AIRPUPPET_BENCH_RIG=FILE`: another character (a textured one) instead of the built-in.
    let rig = match std::env::var_os("AIRPUPPET_BENCH_RIG").filter(|p| !p.is_empty()) {
        Some(p) => airpuppet::io::gltf_rig::load_rig(std::path::Path::new(&p), None),
        None => airpuppet::io::gltf_rig::builtin_rig(),
    };
    let rig = match rig {
        Ok(r) => r.rig,
        Err(e) => panic!("rig: {e}"),
    };
    // `AIRPUPPET_BENCH_PLAIN=1`: the rig without its materials (base colours only).
    let rig = if std::env::var_os("AIRPUPPET_BENCH_PLAIN").is_some() {
        rig.with_appearance(Default::default())
            .expect("no appearance")
    } else {
        rig
    };
    println!(
        "rig: {} ({} materials)",
        rig.name,
        rig.appearance().materials.len()
    );
    let mut posing = RigPosing::new(rig);
    let meshes = upload_character(&mut h.renderer, &posing).expect("character");
    let posing = std::cell::RefCell::new(&mut posing);
    let camera = OrbitCamera::default();
    let mut group = c.benchmark_group("frame_1280x720");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(2));

    group.bench_function("empty_clear_only", |b| {
        let input = FrameInput::empty(camera);
        b.iter(|| {
            h.offscreen
                .render(&mut h.renderer, &input, false)
                .expect("frame")
        });
    });

    // The editor scene: pose from the take each frame, cubes, grid, selected path in full and
    // the five others faded, playhead marker.
    let mut time = 0.0f64;
    let editor_frame = |h: &mut Headless, time: f64, paths: bool, camera: OrbitCamera| {
        let start = std::time::Instant::now();
        let targets = take.sample(time);
        let (skinning, complete) = posing.borrow_mut().pose(&targets);
        let cubes: Vec<EffectorCube> = Effector::ALL
            .iter()
            .map(|&e| EffectorCube {
                effector: e,
                position: complete[e.index()].0,
                rotation: complete[e.index()].1,
                state: if e == Effector::LeftHand {
                    EffectorState::Selected
                } else {
                    EffectorState::Normal
                },
            })
            .collect();
        let input = FrameInput {
            grid: std::env::var_os("AIRPUPPET_BENCH_NO_GRID").is_none(),
            character: Some(CharacterPose {
                meshes: &meshes,
                skinning: &skinning,
                world_from_model: Mat4::IDENTITY,
            }),
            cubes: &cubes,
            trajectories: paths.then_some(&trajectories),
            view: TrajectoryView {
                time,
                selected: Some(Effector::LeftHand),
                segment: Some((10.0, 30.0)),
                ..TrajectoryView::default()
            },
            ..FrameInput::empty(camera)
        };
        let scene_build = start.elapsed();
        h.offscreen
            .render(&mut h.renderer, &input, false)
            .expect("frame");
        scene_build + h.offscreen.last_cpu_time()
    };
    group.bench_function("editor_scene_without_paths", |b| {
        b.iter(|| {
            time = (time + 1.0 / 60.0) % 80.0;
            editor_frame(&mut h, time, false, camera)
        })
    });
    // Playback with the camera still: the grid and paths come from the renderer's cached
    // layer, built once.
    group.bench_function("editor_scene", |b| {
        b.iter(|| {
            time = (time + 1.0 / 60.0) % 80.0;
            editor_frame(&mut h, time, true, camera)
        })
    });
    let still = h.renderer.layer_stats();
    // Playback while orbiting (the view changes every frame): everything drawn every frame.
    let mut orbit = camera;
    group.bench_function("editor_scene_orbiting", |b| {
        b.iter(|| {
            time = (time + 1.0 / 60.0) % 80.0;
            orbit.orbit(0.002, 0.0);
            editor_frame(&mut h, time, true, orbit)
        })
    });
    group.bench_function("editor_scene_cpu_in_our_code", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                time = (time + 1.0 / 60.0) % 80.0;
                total += editor_frame(&mut h, time, true, camera);
            }
            total
        })
    });
    group.finish();
    let all = h.renderer.layer_stats();
    println!(
        "cached layer: still camera {} frames from it, {} builds; orbiting {} drawn directly",
        still.hits,
        still.builds,
        all.direct - still.direct
    );
    assert_eq!(
        h.renderer.trajectory_uploads(),
        1,
        "trajectories uploaded once"
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
