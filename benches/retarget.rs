//! Benchmark of retargeting (DESIGN §10: foot cleanup / cycle / retarget of a 1-hour take
//! < 1 s): a 1-hour, 120 Hz take of six tracks (432 000 keys each) rescaled from the built-in
//! humanoid to a body with other proportions.

use std::hint::black_box;
use std::time::Duration;

use airpuppet::core::retarget::{body_of, retarget, Body};
use airpuppet::core::{Effector, Key, Take, Track};
use airpuppet::io::gltf_rig::builtin_rig;
use criterion::{criterion_group, criterion_main, Criterion};
use glam::{DQuat, DVec3};

const RATE: f64 = 120.0;
const HOUR_KEYS: usize = 432_000;

/// A wandering motion with a turning root, `n` keys at 120 Hz.
fn track(n: usize, seed: f64) -> Track {
    let keys = (0..n)
        .map(|i| {
            let t = i as f64 / RATE;
            let p = DVec3::new(
                (t * 0.7 + seed).sin() * 0.3,
                1.0 + (t * 1.3).cos() * 0.2,
                (t * 0.4 + seed).sin() * 0.25,
            );
            Key::new(t, p, DQuat::from_rotation_y((t * 0.5 + seed).sin() * 3.0))
        })
        .collect();
    Track::new(keys).unwrap()
}

fn retargeting(c: &mut Criterion) {
    let mut take = Take::new("hour");
    for (i, e) in Effector::ALL.into_iter().enumerate() {
        take.set_track(e, track(HOUR_KEYS, i as f64));
    }
    let from = body_of(&builtin_rig().unwrap().rig);
    let to = Body {
        name: "taller".into(),
        leg: from.leg * 1.2,
        arm: from.arm * 0.9,
        torso: from.torso * 1.1,
        hips: from.hips * 1.15,
        shoulders: from.shoulders.map(|p| p * 1.15),
        hip_joints: from.hip_joints.map(|p| p * 1.15),
    };
    let mut g = c.benchmark_group("retarget");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("1h_120hz_6_tracks", |b| {
        b.iter(|| black_box(retarget(&take, &from, &to).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, retargeting);
criterion_main!(benches);
