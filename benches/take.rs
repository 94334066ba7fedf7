//! Benchmarks of the motion core (DESIGN §10): evaluation per track (forward and random),
//! overwrite + smoothing on a 1-hour 120 Hz track, load/save of a take with six such tracks.

use std::hint::black_box;
use std::time::Duration;

use airpuppet::core::edit::{self, Segment, Smoothing};
use airpuppet::core::take::TakeCursor;
use airpuppet::core::Effector;
use airpuppet::io::take_file;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};

mod common;

use common::{take, track, HOUR_KEYS};

fn evaluation(c: &mut Criterion) {
    let take = take(HOUR_KEYS);
    let duration = take.duration();
    let mut g = c.benchmark_group("evaluate");
    // One step of forward playback at 144 fps, all six tracks (divide by 6 for per track).
    g.bench_function("forward_6_tracks", |b| {
        let mut cursor = TakeCursor::new();
        let mut t = 0.0;
        b.iter(|| {
            t += 1.0 / 144.0;
            if t > duration {
                t = 0.0;
            }
            black_box(cursor.sample(&take, t))
        })
    });
    let track = take.track(Effector::LeftHand).unwrap();
    g.bench_function("random_access_1_track", |b| {
        let mut x = 0x9e3779b97f4a7c15u64;
        b.iter(|| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let t = (x % 1_000_000) as f64 / 1_000_000.0 * duration;
            black_box(track.sample(t))
        })
    });
    g.finish();
}

fn overwrite_and_smooth(c: &mut Criterion) {
    let old = track(HOUR_KEYS, 0.0);
    let new = track(1200, 2.0); // a 10 s re-recording
    let seg = Segment {
        start: 1800.0,
        end: Some(1810.0),
    };
    let mut g = c.benchmark_group("overwrite_1h_120hz");
    g.sample_size(20).measurement_time(Duration::from_secs(8));
    g.bench_function("overwrite", |b| {
        b.iter(|| black_box(edit::overwrite(&old, seg, &new).unwrap()))
    });
    for (name, how) in [
        ("overwrite+blend", Smoothing::Blend { window: 0.5 }),
        ("overwrite+retime", Smoothing::Retime { factor: 10.0 }),
        (
            "overwrite+retime_local",
            Smoothing::RetimeLocal {
                factor: 10.0,
                window: 0.5,
            },
        ),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let (t, splice) = edit::overwrite(&old, seg, &new).unwrap();
                black_box(edit::smooth(t, splice, how, &old).unwrap())
            })
        });
    }
    g.finish();
}

fn files(c: &mut Criterion) {
    let take = take(HOUR_KEYS);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("hour.take.json");
    take_file::save(&path, &take).unwrap();
    let mut g = c.benchmark_group("take_file_6x1h");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("save", |b| {
        b.iter(|| take_file::save(&path, black_box(&take)).unwrap())
    });
    g.bench_function("load", |b| {
        b.iter_batched(
            || (),
            |_| black_box(take_file::load(&path).unwrap()),
            BatchSize::PerIteration,
        )
    });
    g.finish();
}

criterion_group!(benches, evaluation, overwrite_and_smooth, files);
criterion_main!(benches);
