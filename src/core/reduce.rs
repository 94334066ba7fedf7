//! Key reduction: turns a recording's samples into keys (DESIGN §3.2). Pure; owns no state.

use super::Key;

/// Default position precision, metres.
pub const DEFAULT_EPS: f64 = 0.005;
/// Default angular precision, degrees.
pub const DEFAULT_EPS_ROT_DEG: f64 = 1.0;

/// How samples become keys.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reduction {
    /// The original method: keep sample 0, then each sample more than `eps` metres from the
    /// last kept one, and always the last sample. Rotations are ignored.
    Threshold { eps: f64 },
    /// Error-bounded (the default): linear interpolation between kept keys stays within
    /// `eps` metres and `eps_rot_deg` degrees of every dropped sample. First and last kept.
    Bounded { eps: f64, eps_rot_deg: f64 },
    /// Keep every sample.
    None,
}

impl Default for Reduction {
    fn default() -> Self {
        Reduction::Bounded {
            eps: DEFAULT_EPS,
            eps_rot_deg: DEFAULT_EPS_ROT_DEG,
        }
    }
}

/// Reduces `samples` (strictly increasing times) to keys.
pub fn reduce(samples: &[Key], how: Reduction) -> Vec<Key> {
    match how {
        Reduction::Threshold { eps } => threshold(samples, eps),
        Reduction::Bounded { eps, eps_rot_deg } => bounded(samples, eps, eps_rot_deg.to_radians()),
        Reduction::None => samples.to_vec(),
    }
}

fn threshold(samples: &[Key], eps: f64) -> Vec<Key> {
    let Some((first, rest)) = samples.split_first() else {
        return Vec::new();
    };
    let mut out = vec![*first];
    let mut last = first.pos;
    for k in rest {
        if k.pos.distance(last) > eps {
            out.push(*k);
            last = k.pos;
        }
    }
    if let Some(end) = samples.last() {
        if out.last().map(|k| k.t) != Some(end.t) {
            out.push(*end);
        }
    }
    out
}

/// Worst error of the samples strictly between `i` and `j` against linear interpolation
/// (lerp positions, slerp rotations) of `i` and `j`, as a multiple of the tolerance, with
/// the index where it happens.
fn worst(samples: &[Key], i: usize, j: usize, eps: f64, eps_rot: f64) -> (f64, usize) {
    let (a, b) = (&samples[i], &samples[j]);
    let span = b.t - a.t;
    let mut worst = (0.0, i);
    for (m, k) in samples.iter().enumerate().take(j).skip(i + 1) {
        let u = (k.t - a.t) / span;
        let p = a.pos.lerp(b.pos, u);
        let mut e = p.distance(k.pos) / eps;
        if eps_rot > 0.0 {
            let q = a.rot.slerp(b.rot, u);
            e = e.max(q.angle_between(k.rot) / eps_rot);
        }
        if e > worst.0 {
            worst = (e, m);
        }
    }
    worst
}

/// Douglas–Peucker in time: split each span at its worst sample until every span is
/// within tolerance. Iterative, so long takes cannot overflow the stack.
fn bounded(samples: &[Key], eps: f64, eps_rot: f64) -> Vec<Key> {
    let n = samples.len();
    if n <= 2 {
        return samples.to_vec();
    }
    let eps = eps.max(f64::MIN_POSITIVE);
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[n - 1] = true;
    let mut stack = vec![(0usize, n - 1)];
    while let Some((i, j)) = stack.pop() {
        if j <= i + 1 {
            continue;
        }
        let (e, m) = worst(samples, i, j, eps, eps_rot);
        if e > 1.0 {
            keep[m] = true;
            stack.push((i, m));
            stack.push((m, j));
        }
    }
    samples
        .iter()
        .zip(keep)
        .filter(|(_, k)| *k)
        .map(|(s, _)| *s)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DQuat, DVec3};

    fn key(t: f64, x: f64) -> Key {
        Key::new(t, DVec3::new(x, 0.0, 0.0), DQuat::IDENTITY)
    }

    #[test]
    fn threshold_keeps_first_last_and_big_steps() {
        let s: Vec<Key> = [0.0, 0.001, 0.002, 0.01, 0.011, 0.012]
            .iter()
            .enumerate()
            .map(|(i, x)| key(i as f64, *x))
            .collect();
        let out = threshold(&s, 0.005);
        let xs: Vec<f64> = out.iter().map(|k| k.pos.x).collect();
        assert_eq!(xs, vec![0.0, 0.01, 0.012]);
    }

    #[test]
    fn a_hold_stays_a_hold() {
        // Rest, a quick move, rest again: the reduced keys must not turn the rest into a drift.
        let mut s = Vec::new();
        for i in 0..100 {
            let t = i as f64 / 100.0;
            let x = if t < 0.4 {
                0.0
            } else if t < 0.6 {
                (t - 0.4) / 0.2
            } else {
                1.0
            };
            s.push(key(t, x));
        }
        let out = bounded(&s, 0.005, 1f64.to_radians());
        let track = crate::core::Track::new(out.clone()).unwrap();
        for k in &s {
            if k.t < 0.4 || k.t > 0.6 {
                let p = lerp_at(&out, k.t);
                assert!((p - k.pos.x).abs() < 1e-12, "at {} got {p}", k.t);
            }
        }
        assert!(out.len() < 30, "{}", out.len());
        assert_eq!(track.first().t, 0.0);
        assert_eq!(track.last().t, s[99].t);
    }

    fn lerp_at(keys: &[Key], t: f64) -> f64 {
        let i = keys
            .partition_point(|k| k.t <= t)
            .saturating_sub(1)
            .min(keys.len() - 2);
        let (a, b) = (&keys[i], &keys[i + 1]);
        a.pos.x + (b.pos.x - a.pos.x) * (t - a.t) / (b.t - a.t)
    }
}
