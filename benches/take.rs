//! Benchmarks of the motion core (DESIGN §10): evaluation per track (forward and random),
//! overwrite + smoothing on a 1-hour 120 Hz track, load/save of a take with six such tracks,
//! forward evaluation through layers and flattening a 1-hour 120 Hz layer.

use std::hint::black_box;
use std::time::Duration;

use airpuppet::core::edit::{self, Segment, Smoothing};
use airpuppet::core::layer::{self, Layer, LayerMode};
use airpuppet::core::take::TakeCursor;
use airpuppet::core::{Effector, Take};
use airpuppet::io::take_file;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};

mod common;

use common::{take, track, track_from, HOUR_KEYS, RATE};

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

/// Six 1-hour base tracks under four layers, each with a 1-hour track for every effector:
/// additive at weight 1, override at 0.6, additive at 0.5, override at 1 (fade 0.2 s).
fn layered_take() -> Take {
    let mut take = take(HOUR_KEYS);
    for (i, (mode, weight)) in [
        (LayerMode::Additive, 1.0),
        (LayerMode::Override, 0.6),
        (LayerMode::Additive, 0.5),
        (LayerMode::Override, 1.0),
    ]
    .into_iter()
    .enumerate()
    {
        let mut l = Layer::new(format!("layer {i}"), mode);
        l.weight = weight;
        let amp = if mode == LayerMode::Additive {
            0.1
        } else {
            1.0
        };
        for (j, e) in Effector::ALL.into_iter().enumerate() {
            let phase = (i + 1) as f64 / (RATE * 5.0);
            l.set_track(e, track_from(HOUR_KEYS - 1, (i * 6 + j) as f64, phase, amp));
        }
        take.insert_layer(i, l).unwrap();
    }
    take
}

fn layers(c: &mut Criterion) {
    let mut take = layered_take();
    let duration = take.duration();
    let mut g = c.benchmark_group("layers");
    // One step of forward playback at 144 fps: 6 effectors, each through 4 layers; the top
    // override at weight 1 replaces what is below it, and then at 0.9, so that every layer
    // and the base are evaluated and composed.
    for (name, top_weight) in [
        ("forward_6_effectors_4_layers", 1.0),
        ("forward_6_effectors_4_layers_all_blended", 0.9),
    ] {
        take.layer_mut(3).unwrap().set_weight(top_weight).unwrap();
        g.bench_function(name, |b| {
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
    }
    drop(take);
    // One effector's 1-hour base and a 1-hour 120 Hz additive layer track over it, its keys
    // half a frame off the base's (so the flattened span holds twice the keys), and the same
    // with the layer's keys on the base's frames.
    for (name, phase) in [
        ("flatten_1h_120hz_layer", 0.5 / RATE),
        ("flatten_1h_120hz_layer_aligned", 0.0),
    ] {
        let mut take = Take::new("flatten");
        take.set_track(Effector::LeftHand, track(HOUR_KEYS, 0.0));
        let mut l = Layer::new("fix", LayerMode::Additive);
        l.set_track(
            Effector::LeftHand,
            track_from(HOUR_KEYS - 1, 3.0, phase, 0.1),
        );
        take.insert_layer(0, l).unwrap();
        g.sample_size(10).measurement_time(Duration::from_secs(15));
        g.bench_function(name, |b| {
            b.iter(|| black_box(layer::flatten(&take, &[0]).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, evaluation, overwrite_and_smooth, files, layers);
criterion_main!(benches);
