//! Benchmark of key reduction (DESIGN §3.2, §10): a 1-hour 120 Hz recording reduced by the
//! `bounded` method (the track as it plays within 5 mm and 1 degree of every sample), and how
//! many keys a typical recording keeps. The recording is made the way the editor makes one:
//! tracker-like samples (reaches between rests, sensor noise) through the jitter filter and
//! the scene mapping into the recorder.
//! Run: `cargo bench --bench reduce` (prints the key counts first).

use std::hint::black_box;
use std::time::Duration;

use airpuppet::core::filter::{FilterParams, HandFilter};
use airpuppet::core::hand::{HandSample, Handedness, SceneMapping};
use airpuppet::core::recorder::Recorder;
use airpuppet::core::reduce::{reduce, Reduction, DEFAULT_EPS, DEFAULT_EPS_ROT_DEG};
use airpuppet::core::{Key, Track};
use criterion::{criterion_group, criterion_main, Criterion};
use glam::{DVec3, Quat, Vec3};

const RATE: f64 = 120.0;
/// Sensor noise per axis (mm): at rest, and its growth with speed (per m/s); orientation
/// noise (degrees). The figures of `benches/filter_tuning.rs`.
const SIGMA_REST: f64 = 0.5;
const SIGMA_PER_MPS: f64 = 1.0;
const SIGMA_ROT_DEG: f64 = 0.5;

/// xorshift64*: uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }

    /// Roughly Gaussian (sum of four uniforms), unit variance.
    fn noise(&mut self) -> f64 {
        ((0..4).map(|_| self.next()).sum::<f64>() - 2.0) * 3f64.sqrt()
    }
}

/// A performance of `seconds`: rests of 0.3–2.5 s and minimum-jerk reaches of 0.35–1.2 s to
/// targets in the tracker's comfortable volume, the palm turning up to 40 degrees with each,
/// recorded as the editor records it (filtered, mapped, on the source clock).
fn recording(seconds: f64, seed: u64) -> Vec<Key> {
    let mut rng = Rng(seed | 1);
    let mut filter = HandFilter::new(FilterParams::default());
    let mapping = SceneMapping::default();
    let mut rec = Recorder::new();
    let target = |rng: &mut Rng| {
        (
            DVec3::new(
                rng.range(-150.0, 150.0),
                rng.range(120.0, 420.0),
                rng.range(-120.0, 120.0),
            ),
            DVec3::new(
                rng.range(-0.7, 0.7),
                rng.range(-0.7, 0.7),
                rng.range(-0.4, 0.4),
            ),
        )
    };
    let (mut from, mut to) = (target(&mut rng), target(&mut rng));
    let (mut start, mut rest, mut moving) = (0.0, rng.range(0.3, 2.5), rng.range(0.35, 1.2));
    let n = (seconds * RATE) as usize;
    for i in 0..n {
        let t = i as f64 / RATE + rng.range(-0.0005, 0.0005);
        while t > start + rest + moving {
            start += rest + moving;
            (from, to) = (to, target(&mut rng));
            (rest, moving) = (rng.range(0.3, 2.5), rng.range(0.35, 1.2));
        }
        let u = ((t - start - rest) / moving).clamp(0.0, 1.0);
        let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
        let speed = (to.0 - from.0).length() / 1000.0 / moving * 30.0 * u * u * (1.0 - u).powi(2);
        let sigma = SIGMA_REST + SIGMA_PER_MPS * speed;
        let noise = DVec3::new(rng.noise(), rng.noise(), rng.noise());
        let palm = from.0.lerp(to.0, s) + noise * sigma;
        let turn = from.1.lerp(to.1, s)
            + DVec3::new(rng.noise(), rng.noise(), rng.noise()) * SIGMA_ROT_DEG.to_radians();
        let rot = Quat::from_euler(
            glam::EulerRot::YXZ,
            turn.y as f32,
            turn.x as f32,
            turn.z as f32,
        );
        let mut sample = HandSample {
            t,
            id: 1,
            handedness: Handedness::Right,
            palm_source: palm.as_vec3(),
            palm_scene: Vec3::ZERO,
            rot,
            grab: 1.0,
            pinch: 0.0,
        };
        filter.apply(&mut sample);
        rec.push(t, mapping.to_scene(sample.palm_source), sample.rot);
    }
    rec.samples().to_vec()
}

/// Worst distance (mm) and angle (degrees) of the track through `keys`, as it plays, from the
/// samples.
fn played_error(keys: &[Key], samples: &[Key]) -> (f64, f64) {
    let track = Track::new(keys.to_vec()).expect("reduced keys are a track");
    let mut cursor = track.cursor();
    samples.iter().fold((0.0f64, 0.0f64), |(p, r), k| {
        let (pos, rot) = cursor.sample(&track, k.t);
        (
            p.max(pos.distance(k.pos) * 1000.0),
            r.max(rot.angle_between(k.rot).to_degrees()),
        )
    })
}

fn report(name: &str, samples: &[Key]) {
    let bounded = reduce(samples, Reduction::default());
    let threshold = reduce(samples, Reduction::Threshold { eps: DEFAULT_EPS });
    let (p, r) = played_error(&bounded, samples);
    let per_s = |keys: usize| keys as f64 / samples.last().map_or(1.0, |k| k.t.max(1e-9));
    println!(
        "{name}: {} samples -> bounded ({DEFAULT_EPS} m, {DEFAULT_EPS_ROT_DEG} deg) {} keys \
         ({:.1}%, {:.1} keys/s; played within {p:.2} mm, {r:.2} deg); threshold {} keys ({:.1}%)",
        samples.len(),
        bounded.len(),
        100.0 * bounded.len() as f64 / samples.len() as f64,
        per_s(bounded.len()),
        threshold.len(),
        100.0 * threshold.len() as f64 / samples.len() as f64,
    );
}

fn bench(c: &mut Criterion) {
    let minute = recording(60.0, 7);
    report("1 min", &minute);
    let hour = recording(3600.0, 11);
    report("1 h", &hour);
    let mut g = c.benchmark_group("reduce_1h_120hz");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("bounded", |b| {
        b.iter(|| black_box(reduce(black_box(&hour), Reduction::default())))
    });
    g.bench_function("threshold", |b| {
        b.iter(|| {
            black_box(reduce(
                black_box(&hour),
                Reduction::Threshold { eps: DEFAULT_EPS },
            ))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
