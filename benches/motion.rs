//! Benchmarks of path drags, foot cleanup and cycles (DESIGN §10): committing a drag with
//! W = 1 s on a 1-hour 120 Hz track (< 1 ms), cleanup and cycle of a 1-hour take (< 1 s each).

use std::hint::black_box;
use std::time::Duration;

use airpuppet::core::cleanup::{cleanup, CleanupParams};
use airpuppet::core::cycle::{cycle, CycleParams};
use airpuppet::core::drag::{drag, LiveDrag, Profile};
use airpuppet::core::{Effector, Key, Take, Track};
use criterion::{criterion_group, criterion_main, Criterion};
use glam::{DQuat, DVec3};

const RATE: f64 = 120.0;
const HOUR: f64 = 3600.0;

/// An hour of walking at 1 m/s, every effector keyed at 120 Hz (432 001 keys per track): feet
/// planted 0.6 s (sliding 3 cm/s, 4 mm under the ground) then swinging 0.5 s.
fn walking_hour() -> Take {
    let n = (HOUR * RATE) as usize;
    let stride = 1.1;
    let foot = |t: f64, phase: f64| {
        let tau = (t + phase).rem_euclid(stride);
        let base = (t + phase - tau) + 0.03 * tau.min(0.6);
        if tau < 0.6 {
            DVec3::new(0.0, -0.004, base)
        } else {
            let u = (tau - 0.6) / 0.5;
            let lift = (std::f64::consts::PI * u).sin();
            DVec3::new(
                0.0,
                -0.004 + 0.12 * lift,
                base + (stride - 0.018) * u * u * (3.0 - 2.0 * u),
            )
        }
    };
    let mut take = Take::new("hour");
    for e in Effector::ALL {
        let keys = (0..=n)
            .map(|i| {
                let t = i as f64 / RATE;
                let w = t * std::f64::consts::TAU / stride;
                let p = match e {
                    Effector::LeftFoot => foot(t, 0.0) + DVec3::X * 0.1,
                    Effector::RightFoot => foot(t, stride / 2.0) - DVec3::X * 0.1,
                    Effector::Root => DVec3::new(0.02 * w.sin(), 0.95, t),
                    Effector::Head => DVec3::new(0.0, 1.6, t + 0.5),
                    Effector::LeftHand => DVec3::new(0.4, 1.0, t + 0.2 * w.sin()),
                    Effector::RightHand => DVec3::new(-0.4, 1.0, t - 0.2 * w.sin()),
                };
                Key::new(t, p, DQuat::from_rotation_y(0.05 * w.sin()))
            })
            .collect();
        take.set_track(e, Track::new(keys).unwrap());
    }
    take
}

fn drags(c: &mut Criterion) {
    let take = walking_hour();
    let track = take.track(Effector::LeftHand).unwrap().clone();
    let (time, by) = (1800.004, DVec3::new(0.05, 0.02, -0.03));
    let mut g = c.benchmark_group("drag_1h_120hz");
    // The commit at release: the last move of the live drag, on the copy the press made.
    g.bench_function("commit_w1s", |b| {
        let (live, mut work) = LiveDrag::begin(&track, time, 1.0, Profile::Smooth).unwrap();
        let mut k = 0.0;
        b.iter(|| {
            k += 1e-6;
            live.apply(&mut work, black_box(by * (1.0 + k))).unwrap();
        })
    });
    // The press: the editable copy of the track with the key at T inserted.
    g.bench_function("begin_w1s", |b| {
        b.iter(|| {
            black_box(LiveDrag::begin(
                &track,
                black_box(time),
                1.0,
                Profile::Smooth,
            ))
        })
    });
    // `take drag`: both at once.
    g.bench_function("one_shot_w1s", |b| {
        b.iter(|| black_box(drag(&track, black_box(time), by, 1.0, Profile::Smooth)))
    });
    g.finish();
}

fn cleanups_and_cycles(c: &mut Criterion) {
    let take = walking_hour();
    let mut g = c.benchmark_group("take_1h_120hz");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("cleanup_feet", |b| {
        let p = CleanupParams {
            ground: Some(0.0),
            ..Default::default()
        };
        b.iter(|| black_box(cleanup(&take, &p).unwrap()))
    });
    // The whole hour made one loop.
    g.bench_function("cycle_whole_take", |b| {
        let p = CycleParams::new(0.0, HOUR);
        b.iter(|| black_box(cycle(&take, &p).unwrap()))
    });
    // One 2.2 s stride repeated into an hour (1 637 repetitions).
    g.bench_function("cycle_stride_to_1h", |b| {
        let mut p = CycleParams::new(10.0, 12.2);
        p.repeat = 1637;
        b.iter(|| black_box(cycle(&take, &p).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, drags, cleanups_and_cycles);
criterion_main!(benches);
