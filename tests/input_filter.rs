//! The 1€ filter against naive references written here: `axis` mode is the authors' reference
//! implementation (Casiez, OneEuroFilter.py), `vector` mode the same with one cutoff from the
//! velocity norm.

use airpuppet::core::filter::{FilterMode, FilterParams, OneEuro};
use glam::Vec3;
use proptest::prelude::*;

/// The reference implementation, transcribed: per-axis, doubles, derivative against the
/// previous filtered value, first output = first input.
struct Reference {
    min_cutoff: f64,
    beta: f64,
    d_cutoff: f64,
    x_prev: f64,
    dx_prev: f64,
    t_prev: f64,
}

fn smoothing_factor(t_e: f64, cutoff: f64) -> f64 {
    let r = 2.0 * std::f64::consts::PI * cutoff * t_e;
    r / (r + 1.0)
}

fn exponential_smoothing(a: f64, x: f64, x_prev: f64) -> f64 {
    a * x + (1.0 - a) * x_prev
}

impl Reference {
    fn new(t0: f64, x0: f64, min_cutoff: f64, beta: f64, d_cutoff: f64) -> Reference {
        Reference {
            min_cutoff,
            beta,
            d_cutoff,
            x_prev: x0,
            dx_prev: 0.0,
            t_prev: t0,
        }
    }

    fn call(&mut self, t: f64, x: f64) -> f64 {
        let t_e = t - self.t_prev;
        let a_d = smoothing_factor(t_e, self.d_cutoff);
        let dx = (x - self.x_prev) / t_e;
        let dx_hat = exponential_smoothing(a_d, dx, self.dx_prev);
        let cutoff = self.min_cutoff + self.beta * dx_hat.abs();
        let a = smoothing_factor(t_e, cutoff);
        let x_hat = exponential_smoothing(a, x, self.x_prev);
        self.x_prev = x_hat;
        self.dx_prev = dx_hat;
        self.t_prev = t;
        x_hat
    }
}

/// The vector variant, naively: one cutoff from |dx̂|.
fn vector_reference(times: &[f64], xs: &[[f64; 3]], p: (f64, f64, f64)) -> Vec<[f64; 3]> {
    let (min_cutoff, beta, d_cutoff) = p;
    let mut out = vec![xs[0]];
    let (mut x_prev, mut dx_prev, mut t_prev) = (xs[0], [0.0; 3], times[0]);
    for (t, x) in times.iter().zip(xs).skip(1) {
        let t_e = t - t_prev;
        let a_d = smoothing_factor(t_e, d_cutoff);
        let mut dx_hat = [0.0; 3];
        for i in 0..3 {
            dx_hat[i] = exponential_smoothing(a_d, (x[i] - x_prev[i]) / t_e, dx_prev[i]);
        }
        let speed = (dx_hat[0] * dx_hat[0] + dx_hat[1] * dx_hat[1] + dx_hat[2] * dx_hat[2]).sqrt();
        let a = smoothing_factor(t_e, min_cutoff + beta * speed);
        let mut x_hat = [0.0; 3];
        for i in 0..3 {
            x_hat[i] = exponential_smoothing(a, x[i], x_prev[i]);
        }
        out.push(x_hat);
        (x_prev, dx_prev, t_prev) = (x_hat, dx_hat, *t);
    }
    out
}

fn stream() -> impl Strategy<Value = (Vec<f64>, Vec<[f64; 3]>)> {
    (2usize..200).prop_flat_map(|n| {
        (
            prop::collection::vec(0.002f64..0.05, n),
            // Values the filter's f32 inputs hold exactly, so both sides see the same stream.
            prop::collection::vec(
                prop::array::uniform3((-400.0f64..400.0).prop_map(|v| v as f32 as f64)),
                n,
            ),
        )
            .prop_map(|(dts, xs)| {
                let mut t = 3.0;
                let times = dts
                    .iter()
                    .map(|dt| {
                        t += dt;
                        t
                    })
                    .collect();
                (times, xs)
            })
    })
}

/// Parameters as the filter's f32 fields hold them.
fn params() -> impl Strategy<Value = (f64, f64, f64)> {
    (0.05f64..10.0, 0.0f64..0.5, 0.1f64..5.0)
        .prop_map(|(a, b, c)| (a as f32 as f64, b as f32 as f64, c as f32 as f64))
}

fn close(a: f32, b: f64) -> bool {
    ((a as f64) - b).abs() <= 1e-5 * (1.0 + b.abs())
}

proptest! {
    #[test]
    fn axis_mode_is_the_reference_implementation((times, xs) in stream(), (mc, beta, dc) in params()) {
        let mut f = OneEuro::new(FilterParams { min_cutoff: mc as f32, beta: beta as f32, d_cutoff: dc as f32, mode: FilterMode::Axis });
        let mut refs: Vec<Reference> = (0..3).map(|i| Reference::new(times[0], xs[0][i], mc, beta, dc)).collect();
        for (k, (t, x)) in times.iter().zip(&xs).enumerate() {
            let out = f.filter(*t, Vec3::new(x[0] as f32, x[1] as f32, x[2] as f32));
            for i in 0..3 {
                let want = if k == 0 { x[i] } else { refs[i].call(*t, x[i]) };
                prop_assert!(close(out[i], want), "sample {k} axis {i}: {} vs {want}", out[i]);
            }
        }
    }

    #[test]
    fn vector_mode_matches_the_naive_vector_filter((times, xs) in stream(), p in params()) {
        let mut f = OneEuro::new(FilterParams { min_cutoff: p.0 as f32, beta: p.1 as f32, d_cutoff: p.2 as f32, mode: FilterMode::Vector });
        let want = vector_reference(&times, &xs, p);
        for (k, (t, x)) in times.iter().zip(&xs).enumerate() {
            let out = f.filter(*t, Vec3::new(x[0] as f32, x[1] as f32, x[2] as f32));
            for i in 0..3 {
                prop_assert!(close(out[i], want[k][i]), "sample {k} axis {i}: {} vs {}", out[i], want[k][i]);
            }
        }
    }
}

#[test]
fn first_output_is_the_first_input_in_both_modes() {
    for mode in [FilterMode::Axis, FilterMode::Vector] {
        let mut f = OneEuro::new(FilterParams {
            mode,
            ..FilterParams::default()
        });
        let x = Vec3::new(12.5, 301.0, -44.0);
        assert_eq!(f.filter(1234.5, x), x);
    }
}

#[test]
fn the_modes_differ_off_axis_and_agree_on_one_axis() {
    let p = FilterParams {
        min_cutoff: 1.0,
        beta: 0.05,
        d_cutoff: 1.0,
        mode: FilterMode::Axis,
    };
    let mut axis = OneEuro::new(p);
    let mut vector = OneEuro::new(FilterParams {
        mode: FilterMode::Vector,
        ..p
    });
    // Motion along x only: |v| = |v_x|, the same cutoff.
    for i in 0..100 {
        let t = i as f64 / 120.0;
        let x = Vec3::new((i * i) as f32 * 0.1, 0.0, 0.0);
        assert!((axis.filter(t, x) - vector.filter(t, x)).length() < 1e-4);
    }
    // Motion along x with a still y: axis mode filters y with the rest cutoff, vector mode
    // with the fast one; both keep y where it is.
    let (mut axis, mut vector) = (
        OneEuro::new(p),
        OneEuro::new(FilterParams {
            mode: FilterMode::Vector,
            ..p
        }),
    );
    let mut diverged = false;
    for i in 0..100 {
        let t = i as f64 / 120.0;
        let x = Vec3::new(i as f32 * 5.0, if i == 50 { 3.0 } else { 0.0 }, 0.0);
        let (a, v) = (axis.filter(t, x), vector.filter(t, x));
        diverged |= (a.y - v.y).abs() > 0.01;
    }
    assert!(
        diverged,
        "a y blip is smoothed differently when x moves fast"
    );
}
