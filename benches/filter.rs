//! Throughput of the 1€ filter (budget: more than 10 million samples per second).
//! Run: `cargo bench --bench filter`.

use std::hint::black_box;

use airpuppet::core::filter::{FilterMode, FilterParams, HandFilter, OneEuro};
use airpuppet::core::hand::{HandSample, Handedness};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::{Quat, Vec3};

const N: usize = 100_000;

fn stream() -> (Vec<f64>, Vec<Vec3>, Vec<Quat>) {
    let t = (0..N).map(|i| i as f64 / 120.0).collect();
    let x = (0..N)
        .map(|i| {
            let a = i as f32 * 0.01;
            Vec3::new(
                100.0 * a.sin(),
                250.0 + 50.0 * a.cos(),
                (i % 7) as f32 * 0.1,
            )
        })
        .collect();
    let q = (0..N)
        .map(|i| Quat::from_rotation_y(i as f32 * 0.001))
        .collect();
    (t, x, q)
}

fn bench(c: &mut Criterion) {
    let (t, x, q) = stream();
    let mut g = c.benchmark_group("one_euro");
    g.throughput(Throughput::Elements(N as u64));
    for (name, mode) in [("vector", FilterMode::Vector), ("axis", FilterMode::Axis)] {
        let p = FilterParams {
            mode,
            ..FilterParams::default()
        };
        g.bench_function(format!("{name}/position"), |b| {
            b.iter(|| {
                let mut f = OneEuro::new(p);
                let mut acc = Vec3::ZERO;
                for (t, x) in t.iter().zip(&x) {
                    acc += f.filter(*t, *x);
                }
                black_box(acc)
            })
        });
        g.bench_function(format!("{name}/position+rotation"), |b| {
            b.iter(|| {
                let mut f = OneEuro::new(p);
                let mut acc = Vec3::ZERO;
                for ((t, x), q) in t.iter().zip(&x).zip(&q) {
                    let (p, r) = f.filter_pose(*t, *x, *q);
                    acc += p + r.xyz();
                }
                black_box(acc)
            })
        });
    }
    g.bench_function("hand_filter/sample", |b| {
        let samples: Vec<HandSample> = t
            .iter()
            .zip(&x)
            .zip(&q)
            .map(|((t, x), q)| HandSample {
                t: *t,
                id: 1,
                handedness: Handedness::Right,
                palm_source: *x,
                palm_scene: Vec3::ZERO,
                rot: *q,
                grab: 0.0,
                pinch: 0.0,
            })
            .collect();
        b.iter(|| {
            let mut f = HandFilter::new(FilterParams::default());
            let mut acc = Vec3::ZERO;
            for s in &samples {
                let mut s = *s;
                f.apply(&mut s);
                acc += s.palm_source;
            }
            black_box(acc)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
