//! Property tests of the motion core against naive reference implementations written here,
//! plus frozen reference values from scipy's PchipInterpolator.

use airpuppet::core::edit::{self, Segment, Smoothing, Splice};
use airpuppet::core::reduce::{reduce, Reduction};
use airpuppet::core::transform::{self, Range};
use airpuppet::core::{Key, Track};
use glam::{DQuat, DVec3};
use proptest::prelude::*;

// ---------- generators ----------

fn arb_quat() -> impl Strategy<Value = DQuat> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("non-degenerate", |(x, y, z, w)| {
            x * x + y * y + z * z + w * w > 0.05
        })
        .prop_map(|(x, y, z, w)| DQuat::from_xyzw(x, y, z, w).normalize())
}

fn arb_keys(min: usize, max: usize) -> impl Strategy<Value = Vec<Key>> {
    prop::collection::vec(
        (
            0.01f64..0.5,
            -2.0f64..2.0,
            -2.0f64..2.0,
            -2.0f64..2.0,
            arb_quat(),
        ),
        min..max,
    )
    .prop_map(|v| {
        let mut t = 0.0;
        v.into_iter()
            .enumerate()
            .map(|(i, (g, x, y, z, q))| {
                if i > 0 {
                    t += g;
                }
                Key::new(t, DVec3::new(x, y, z), q)
            })
            .collect()
    })
}

fn arb_track(min: usize, max: usize) -> impl Strategy<Value = Track> {
    arb_keys(min, max).prop_map(|k| Track::new(k).unwrap())
}

/// A recording-like stream: smooth motion (per axis a sum of two sines of random amplitude,
/// frequency and phase) with noise on top, one hold (the same pose repeated), rotations
/// turning smoothly with noise, 60–144 Hz with jittered timestamps.
fn arb_stream() -> impl Strategy<Value = Vec<Key>> {
    let wave = (0.0f64..0.4, 0.1f64..5.0, 0.0f64..6.3);
    (
        (20usize..400, 60.0f64..144.0, any::<u64>()),
        prop::array::uniform3((wave.clone(), wave)),
        (0.0f64..0.01, 0.0f64..0.05),
        (0.0f64..1.0, 0.0f64..0.5),
        (0.0f64..3.0, 0.1f64..3.0),
    )
        .prop_map(
            |((n, rate, seed), waves, (noise, rot_noise), (hold_at, hold_len), (turn, turn_hz))| {
                let mut x = seed | 1;
                let mut rand = move || {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                };
                let hold =
                    (hold_at * n as f64) as usize..((hold_at + hold_len) * n as f64) as usize;
                let mut out: Vec<Key> = Vec::with_capacity(n);
                let mut t = 0.0;
                for i in 0..n {
                    if i > 0 {
                        t += (1.0 + 0.2 * rand()) / rate;
                    }
                    if hold.contains(&i) && i > hold.start {
                        let held = out[i - 1];
                        out.push(Key { t, ..held });
                        continue;
                    }
                    let axis =
                        |((a0, f0, p0), (a1, f1, p1)): ((f64, f64, f64), (f64, f64, f64))| {
                            a0 * (std::f64::consts::TAU * f0 * t + p0).sin()
                                + a1 * (std::f64::consts::TAU * f1 * t + p1).sin()
                        };
                    let p = DVec3::new(axis(waves[0]), 1.0 + axis(waves[1]), axis(waves[2]))
                        + DVec3::new(rand(), rand(), rand()) * noise;
                    let angle =
                        turn * (std::f64::consts::TAU * turn_hz * t).sin() + rot_noise * rand();
                    let axis_dir = DVec3::new(0.3 + 0.1 * rand(), 1.0, 0.2).normalize();
                    out.push(Key::new(t, p, DQuat::from_axis_angle(axis_dir, angle)));
                }
                out
            },
        )
}

// ---------- naive PCHIP (written from the Fritsch–Carlson / scipy definition) ----------

fn naive_pchip(x: &[f64], y: &[f64], t: f64) -> f64 {
    let n = x.len();
    if n == 1 || t <= x[0] {
        return y[0];
    }
    if t >= x[n - 1] {
        return y[n - 1];
    }
    let h: Vec<f64> = (0..n - 1).map(|i| x[i + 1] - x[i]).collect();
    let m: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    let mut d = vec![0.0; n];
    if n == 2 {
        d[0] = m[0];
        d[1] = m[0];
    } else {
        for k in 1..n - 1 {
            if m[k - 1] * m[k] > 0.0 {
                let w1 = 2.0 * h[k] + h[k - 1];
                let w2 = h[k] + 2.0 * h[k - 1];
                d[k] = (w1 + w2) / (w1 / m[k - 1] + w2 / m[k]);
            }
        }
        let end = |h0: f64, h1: f64, m0: f64, m1: f64| {
            let v = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
            if v * m0 <= 0.0 && !(v == 0.0 && m0 == 0.0) {
                0.0
            } else if m0 * m1 < 0.0 && v.abs() > 3.0 * m0.abs() {
                3.0 * m0
            } else {
                v
            }
        };
        d[0] = end(h[0], h[1], m[0], m[1]);
        d[n - 1] = end(h[n - 2], h[n - 3], m[n - 2], m[n - 3]);
    }
    let i = (0..n - 1).rev().find(|&i| x[i] <= t).unwrap_or(0);
    let s = (t - x[i]) / h[i];
    // Cubic in power form: y = a + b s + c s^2 + e s^3 on the interval.
    let (y0, y1, d0, d1) = (y[i], y[i + 1], d[i] * h[i], d[i + 1] * h[i]);
    let c = 3.0 * (y1 - y0) - 2.0 * d0 - d1;
    let e = 2.0 * (y0 - y1) + d0 + d1;
    y0 + d0 * s + c * s * s + e * s * s * s
}

#[derive(serde::Deserialize)]
struct ScipyCase {
    x: Vec<f64>,
    y: Vec<f64>,
    xs: Vec<f64>,
    ys: Vec<f64>,
}

#[derive(serde::Deserialize)]
struct ScipyFile {
    cases: Vec<ScipyCase>,
}

#[test]
fn evaluation_matches_scipy_pchip() {
    let text = include_str!("fixtures/pchip_scipy.json");
    let file: ScipyFile = serde_json::from_str(text).unwrap();
    assert!(file.cases.len() >= 20);
    for case in &file.cases {
        let keys = case
            .x
            .iter()
            .zip(&case.y)
            .map(|(t, y)| Key::new(*t, DVec3::new(0.0, *y, -*y), DQuat::IDENTITY));
        let track = Track::new(keys.collect()).unwrap();
        for (t, want) in case.xs.iter().zip(&case.ys) {
            let p = track.position(*t);
            assert!(
                (p.y - want).abs() < 1e-9,
                "n={} t={t}: {} vs scipy {want}",
                case.x.len(),
                p.y
            );
            assert!((p.z + want).abs() < 1e-9);
        }
    }
}

fn slerp_ref(a: DQuat, b: DQuat, u: f64) -> DQuat {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    let theta = a.dot(b).clamp(-1.0, 1.0).acos();
    if theta < 1e-9 {
        return a;
    }
    let (sa, sb) = (
        ((1.0 - u) * theta).sin() / theta.sin(),
        (u * theta).sin() / theta.sin(),
    );
    (a * sa + b * sb).normalize()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn evaluation_matches_the_naive_pchip_and_slerp(track in arb_track(1, 30), us in prop::collection::vec(-0.1f64..1.1, 1..20)) {
        let keys = track.keys();
        let x: Vec<f64> = keys.iter().map(|k| k.t).collect();
        let span = track.end_time() - track.start_time();
        let mut cursor = track.cursor();
        for u in us {
            let t = track.start_time() + u * span.max(0.1);
            let (p, q) = track.sample(t);
            for axis in 0..3 {
                let y: Vec<f64> = keys.iter().map(|k| k.pos[axis]).collect();
                let want = naive_pchip(&x, &y, t);
                prop_assert!((p[axis] - want).abs() < 1e-9 * (1.0 + want.abs()), "axis {axis} t {t}: {} vs {want}", p[axis]);
            }
            let i = keys.partition_point(|k| k.t <= t).saturating_sub(1);
            let want_q = if i + 1 >= keys.len() || t <= keys[i].t {
                keys[i].rot
            } else {
                slerp_ref(keys[i].rot, keys[i + 1].rot, (t - keys[i].t) / (keys[i + 1].t - keys[i].t))
            };
            prop_assert!(q.angle_between(want_q) < 1e-6);
            prop_assert_eq!(cursor.sample(&track, t), (p, q));
        }
    }

    #[test]
    fn threshold_reduction_matches_its_definition(keys in arb_keys(1, 60), eps in 0.0f64..1.5) {
        let out = reduce(&keys, Reduction::Threshold { eps });
        let mut want = vec![keys[0]];
        for k in &keys[1..] {
            if (k.pos - want.last().unwrap().pos).length() > eps {
                want.push(*k);
            }
        }
        if want.last().unwrap().t != keys.last().unwrap().t {
            want.push(*keys.last().unwrap());
        }
        prop_assert_eq!(out, want);
    }

    #[test]
    fn bounded_reduction_plays_within_its_bounds(keys in prop_oneof![arb_keys(2, 80), arb_stream()], eps in 0.0005f64..0.2, eps_rot in 0.2f64..20.0) {
        let out = reduce(&keys, Reduction::Bounded { eps, eps_rot_deg: eps_rot });
        prop_assert_eq!(out[0], keys[0]);
        prop_assert_eq!(*out.last().unwrap(), *keys.last().unwrap());
        // Every kept key is one of the samples, in order.
        let mut j = 0;
        for k in &out {
            while keys[j] != *k { j += 1; }
        }
        // The reduced track as it plays (naive PCHIP and slerp, written here) at every sample.
        let x: Vec<f64> = out.iter().map(|k| k.t).collect();
        let axes: Vec<Vec<f64>> = (0..3).map(|a| out.iter().map(|k| k.pos[a]).collect()).collect();
        for k in &keys {
            let p = DVec3::new(naive_pchip(&x, &axes[0], k.t), naive_pchip(&x, &axes[1], k.t), naive_pchip(&x, &axes[2], k.t));
            prop_assert!((p - k.pos).length() <= eps + 1e-9, "position off by {} at {}", (p - k.pos).length(), k.t);
            let i = out.partition_point(|o| o.t <= k.t).saturating_sub(1).min(out.len() - 2);
            let (a, b) = (out[i], out[i + 1]);
            let q = slerp_ref(a.rot, b.rot, ((k.t - a.t) / (b.t - a.t)).clamp(0.0, 1.0));
            prop_assert!(q.angle_between(k.rot).to_degrees() <= eps_rot * (1.0 + 1e-6) + 1e-6);
        }
        // A hold (a run of equal positions) plays flat between its ends.
        for w in keys.windows(2).filter(|w| w[0].pos == w[1].pos) {
            for f in [0.25, 0.5, 0.75] {
                let t = w[0].t + f * (w[1].t - w[0].t);
                let p = DVec3::new(naive_pchip(&x, &axes[0], t), naive_pchip(&x, &axes[1], t), naive_pchip(&x, &axes[2], t));
                prop_assert!((p - w[0].pos).length() < 1e-9, "hold drifts by {} at {t}", (p - w[0].pos).length());
            }
        }
    }

    #[test]
    fn overwrite_matches_its_definition(old in arb_track(1, 40), new in arb_track(1, 20), s in -0.5f64..8.0, len in 0.0f64..4.0, open in any::<bool>()) {
        let end = if open { None } else { Some(s + len) };
        let seg = Segment { start: s, end };
        let result = edit::overwrite(&old, seg, &new);
        let mut want: Vec<Key> = old.keys().iter().copied().filter(|k| k.t < s).collect();
        let first = want.len();
        want.extend(new.keys().iter().map(|k| Key { t: k.t + s, ..*k }).filter(|k| end.is_none_or(|e| k.t <= e)));
        let last = want.len().wrapping_sub(1);
        if let Some(e) = end {
            want.extend(old.keys().iter().copied().filter(|k| k.t > e));
        }
        match result {
            Ok((track, splice)) => {
                prop_assert_eq!(track.keys(), &want[..]);
                // The incremental rebuild (copied slopes) equals a full rebuild.
                prop_assert_eq!(&track, &Track::new(want.clone()).unwrap());
                prop_assert_eq!(splice, Splice { first, last });
            }
            Err(_) => prop_assert_eq!(want.len(), old.keys().iter().filter(|k| k.t < s || end.is_some_and(|e| k.t > e)).count(), "refused only when no new key fits"),
        }
    }

    #[test]
    fn retime_matches_its_definition(track in arb_track(4, 40), a_frac in 0.0f64..1.0, len in 0usize..6, factor in 0.2f64..12.0) {
        let n = track.len();
        let a = ((a_frac * n as f64) as usize).min(n - 1);
        let b = (a + len).min(n - 1);
        let splice = Splice { first: a, last: b };
        let keys = track.keys();
        let gaps: Vec<f64> = (1..n).map(|i| keys[i].t - keys[i - 1].t).collect();
        let is_splice = |i: usize| (i == a && a > 0) || (i == b + 1 && b + 1 < n);
        let splice_sum: f64 = (1..n).filter(|&i| is_splice(i)).map(|i| gaps[i - 1]).sum();
        let total: f64 = gaps.iter().sum();
        let other = total - splice_sum;
        let c = (total - factor * splice_sum) / other;
        match edit::retime(track.clone(), splice, factor) {
            Ok(out) => {
                prop_assert!(c > 0.0);
                let mut t = keys[0].t;
                for i in 0..n {
                    if i > 0 { t += gaps[i - 1] * if is_splice(i) { factor } else { c }; }
                    prop_assert!((out.keys()[i].t - t).abs() < 1e-9, "key {i}");
                    prop_assert_eq!(out.keys()[i].pos, keys[i].pos);
                }
                prop_assert_eq!(out.end_time(), track.end_time());
            }
            Err(_) => prop_assert!(splice_sum == 0.0 || c.is_nan() || c <= 0.0 || other <= 0.0 || out_of_order(c, &gaps)),
        }
    }

    #[test]
    fn retime_local_leaves_keys_outside_the_windows_alone(track in arb_track(6, 60), a_frac in 0.1f64..0.9, len in 0usize..5, factor in 1.0f64..4.0, window in 0.2f64..2.0) {
        let n = track.len();
        let a = ((a_frac * n as f64) as usize).clamp(1, n - 1);
        let b = (a + len).min(n - 1);
        let splice = Splice { first: a, last: b };
        let keys = track.keys();
        if let Ok(out) = edit::retime_local(track.clone(), splice, factor, window) {
            prop_assert_eq!(&out, &Track::new(out.keys().to_vec()).unwrap());
            let mut windows = vec![(keys[a - 1].t - window, keys[a].t + window)];
            if b + 1 < n { windows.push((keys[b].t - window, keys[b + 1].t + window)); }
            for (i, (k, o)) in keys.iter().zip(out.keys()).enumerate() {
                if !windows.iter().any(|(lo, hi)| k.t > *lo && k.t < *hi) {
                    prop_assert_eq!(k.t.to_bits(), o.t.to_bits(), "key {} moved", i);
                }
                prop_assert_eq!(k.pos, o.pos);
            }
            let g = |ks: &[Key], i: usize| ks[i].t - ks[i - 1].t;
            // The splice gaps are stretched by the factor (the last gap of a window absorbs rounding).
            prop_assert!((g(out.keys(), a) - factor * g(keys, a)).abs() < 1e-9);
            if b + 1 < n {
                prop_assert!((g(out.keys(), b + 1) - factor * g(keys, b + 1)).abs() < 1e-9);
            }
            prop_assert_eq!(out.end_time().to_bits(), track.end_time().to_bits());
        }
    }

    #[test]
    fn blend_meets_the_old_motion_and_touches_nothing_outside(old in arb_track(6, 40), new in arb_track(2, 20), s_frac in 0.2f64..0.6, window in 0.05f64..1.0) {
        let s = old.start_time() + s_frac * (old.end_time() - old.start_time());
        let e = s + new.end_time() + 1e-3;
        let Ok((track, splice)) = edit::overwrite(&old, Segment { start: s, end: Some(e) }, &new) else { return Ok(()); };
        let Ok(out) = edit::blend(track.clone(), splice, &old, window) else { return Ok(()); };
        prop_assert_eq!(&out, &Track::new(out.keys().to_vec()).unwrap());
        let (a, b) = (splice.first, splice.last);
        for (i, (k, o)) in track.keys().iter().zip(out.keys()).enumerate() {
            prop_assert_eq!(k.t.to_bits(), o.t.to_bits());
            if i < a || i > b {
                prop_assert_eq!(k, o, "key {} outside the new segment changed", i);
            }
        }
        if a > 0 {
            let want = old.position(track.keys()[a].t);
            prop_assert!((out.keys()[a].pos - want).length() < 1e-9, "start seam does not meet the old motion");
        }
        if b + 1 < track.len() {
            let want = old.position(track.keys()[b].t);
            prop_assert!((out.keys()[b].pos - want).length() < 1e-9, "end seam does not meet the old motion");
        }
        // Beyond the fade from both seams, the new keys are as recorded.
        let (ta, tb) = (track.keys()[a].t, track.keys()[b].t);
        let w = window.min(tb - ta);
        for i in a..=b {
            let t = track.keys()[i].t;
            if t - ta >= w && tb - t >= w {
                prop_assert_eq!(track.keys()[i], out.keys()[i]);
            }
        }
    }

    #[test]
    fn transforms_match_their_formulas(track in arb_track(1, 40), s in -0.5f64..6.0, len in 0.0f64..6.0, k in 0.1f64..5.0, d in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), deg in -360.0f64..360.0) {
        let range = Range { start: s, end: Some(s + len) };
        let e = s + len;
        let inside = |t: f64| t >= s && t <= e;
        let pivot = DVec3::new(0.3, -0.2, 1.0);
        let d = DVec3::new(d.0, d.1, d.2);
        // speed
        let out = transform::speed(&track, range, k).unwrap();
        let s_eff = s.max(track.start_time());
        for (a, b) in track.keys().iter().zip(out.keys()) {
            let want = if a.t < s_eff { a.t } else if a.t <= e { s_eff + (a.t - s_eff) / k } else { a.t + (e - s_eff) * (1.0 / k - 1.0) };
            prop_assert!((b.t - want).abs() < 1e-9);
            prop_assert_eq!(a.pos, b.pos);
        }
        // translate
        let out = transform::translate(&track, range, d).unwrap();
        for (a, b) in track.keys().iter().zip(out.keys()) {
            let want = if inside(a.t) { a.pos + d } else { a.pos };
            prop_assert_eq!(b.pos, want);
        }
        // scale
        let out = transform::scale(&track, range, k, pivot).unwrap();
        for (a, b) in track.keys().iter().zip(out.keys()) {
            let want = if inside(a.t) { pivot + (a.pos - pivot) * k } else { a.pos };
            prop_assert!((b.pos - want).length() < 1e-12);
        }
        // rotate-xoy: about the axis parallel to Z through the pivot
        let out = transform::rotate_xoy(&track, range, deg, pivot).unwrap();
        let (sn, cs) = deg.to_radians().sin_cos();
        for (a, b) in track.keys().iter().zip(out.keys()) {
            if inside(a.t) {
                let r = a.pos - pivot;
                let want = pivot + DVec3::new(cs * r.x - sn * r.y, sn * r.x + cs * r.y, r.z);
                prop_assert!((b.pos - want).length() < 1e-9);
                let want_q = DQuat::from_axis_angle(DVec3::Z, deg.to_radians()) * a.rot;
                prop_assert!(b.rot.angle_between(want_q) < 1e-6);
            } else {
                prop_assert_eq!(a, b);
            }
        }
        // mirror: (x, y, z) -> (-x, y, z), (qx, qy, qz, qw) -> (qx, -qy, -qz, qw), and back again
        let m = transform::mirror(&track);
        for (a, b) in track.keys().iter().zip(m.keys()) {
            prop_assert_eq!(b.pos, DVec3::new(-a.pos.x, a.pos.y, a.pos.z));
            prop_assert_eq!(b.rot, DQuat::from_xyzw(a.rot.x, -a.rot.y, -a.rot.z, a.rot.w));
        }
        let back = transform::mirror(&m);
        prop_assert_eq!(back.keys(), track.keys());
    }
}

/// Retime refuses when a scaled gap would vanish (keys must stay strictly increasing).
fn out_of_order(c: f64, gaps: &[f64]) -> bool {
    gaps.iter().any(|g| g * c <= 0.0)
}

#[test]
fn retime_refuses_with_a_clear_error_when_the_stretch_cannot_fit() {
    let keys: Vec<Key> = (0..10)
        .map(|i| Key::new(i as f64, DVec3::splat(i as f64), DQuat::IDENTITY))
        .collect();
    let track = Track::new(keys).unwrap();
    let err = edit::retime(track.clone(), Splice { first: 3, last: 5 }, 10.0).unwrap_err();
    assert!(err.to_string().contains("cannot retime"), "{err}");
    let ok = edit::retime(track.clone(), Splice { first: 3, last: 5 }, 2.0).unwrap();
    assert!((ok.keys()[3].t - ok.keys()[2].t - 2.0).abs() < 1e-12);
    assert!((ok.keys()[1].t - ok.keys()[0].t - 5.0 / 7.0).abs() < 1e-12);
    assert_eq!(ok.end_time(), 9.0);
}

#[test]
fn smoothing_dispatch_uses_each_method() {
    let keys: Vec<Key> = (0..30)
        .map(|i| {
            Key::new(
                i as f64 * 0.1,
                DVec3::new(i as f64, 0.0, 0.0),
                DQuat::IDENTITY,
            )
        })
        .collect();
    let old = Track::new(keys).unwrap();
    let new = Track::new(vec![
        Key::new(0.0, DVec3::new(50.0, 0.0, 0.0), DQuat::IDENTITY),
        Key::new(0.5, DVec3::new(55.0, 0.0, 0.0), DQuat::IDENTITY),
    ])
    .unwrap();
    let (track, splice) = edit::overwrite(
        &old,
        Segment {
            start: 1.0,
            end: Some(1.6),
        },
        &new,
    )
    .unwrap();
    let smoothed = |how: Smoothing| edit::smooth(track.clone(), splice, how, &old).unwrap();
    let r = smoothed(Smoothing::Retime { factor: 3.0 });
    let l = smoothed(Smoothing::RetimeLocal {
        factor: 3.0,
        window: 0.5,
    });
    let b = smoothed(Smoothing::Blend { window: 0.5 });
    assert_ne!(r, l);
    assert_eq!(b.keys()[splice.first].pos.x, old.position(1.0).x);
    assert_eq!(l.keys()[0].t, 0.0);
    assert_eq!(l.end_time(), track.end_time());
}
