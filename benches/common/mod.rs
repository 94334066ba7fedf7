//! Data the benchmarks share: hand-like wandering tracks at 120 Hz and takes of six of them
//! (an hour is 432 000 keys a track). Must not measure anything itself.

#![allow(dead_code)]

use airpuppet::core::{Effector, Key, Take, Track};
use glam::{DQuat, DVec3};

pub const RATE: f64 = 120.0;
pub const HOUR_KEYS: usize = 432_000;

/// A hand-like wandering motion, `n` keys at 120 Hz.
pub fn track(n: usize, seed: f64) -> Track {
    track_from(n, seed, 0.0, 1.0)
}

/// The same motion from `t0`, scaled by `amp` (offsets of a layer are small).
pub fn track_from(n: usize, seed: f64, t0: f64, amp: f64) -> Track {
    let keys = (0..n)
        .map(|i| {
            let t = t0 + i as f64 / RATE;
            let p = DVec3::new(
                (t * 0.7 + seed).sin() * 0.3,
                1.2 + (t * 1.3).cos() * 0.2,
                (t * 0.4 + seed).sin() * 0.25,
            ) * amp;
            Key::new(t, p, DQuat::from_rotation_y((t * 0.5).sin() * amp))
        })
        .collect();
    Track::new(keys).unwrap()
}

pub fn take(n: usize) -> Take {
    let mut take = Take::new("bench");
    for (i, e) in Effector::ALL.into_iter().enumerate() {
        take.set_track(e, track(n, i as f64));
    }
    take
}
