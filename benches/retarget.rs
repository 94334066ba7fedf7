//! Benchmark of retargeting (DESIGN §10: foot cleanup / cycle / retarget of a 1-hour take
//! < 1 s): a 1-hour, 120 Hz take of six tracks (432 000 keys each, the root turning as it
//! wanders) rescaled from the built-in humanoid to a body with other proportions.

use std::hint::black_box;
use std::time::Duration;

use airpuppet::core::retarget::{body_of, retarget, Body};
use airpuppet::io::gltf_rig::builtin_rig;
use criterion::{criterion_group, criterion_main, Criterion};

mod common;

use common::{take, HOUR_KEYS};

fn retargeting(c: &mut Criterion) {
    let take = take(HOUR_KEYS);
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
    // The share of that spent building the six new tracks (validation and PCHIP slopes).
    g.bench_function("rebuild_6_tracks_only", |b| {
        b.iter(|| {
            for (_, t) in take.tracks() {
                black_box(airpuppet::core::Track::new(t.keys().to_vec()).unwrap());
            }
        })
    });
    g.finish();
}

criterion_group!(benches, retargeting);
criterion_main!(benches);
