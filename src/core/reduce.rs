//! Key reduction: turns a recording's samples into keys (DESIGN §3.2). Pure, no state; must not
//! evaluate tracks its own way (the error is measured on `Track`, the evaluation playback uses).

use std::f64::consts::TAU;

use glam::DVec3;

use super::{Key, Track};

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
    /// Error-bounded (the default): the track as it plays (PCHIP positions, slerp rotations,
    /// DESIGN §3.1) stays within `eps` metres and `eps_rot_deg` degrees of every dropped
    /// sample. First and last kept; holds (runs of equal samples) stay exactly flat.
    /// `eps_rot_deg <= 0` ignores rotations.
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

/// Spans of more than twice this many samples are first searched on about this many evenly
/// spaced ones: a long span is almost always out of tolerance somewhere, and splitting it at
/// the worst of those is nearly as good as at the worst of all, for a fraction of the cost.
/// A span is accepted only after every one of its samples was checked.
const PROBES: usize = 32;

/// A sample of span `a` (the samples strictly between `samples[i]` and `samples[j]`, the
/// track's keys `a` and `a + 1`) whose error against the track as it plays is over the
/// tolerance: the worst of the probes of a long span when one of them is over, else the worst
/// of all. `None` when every sample is within tolerance. Rotations are checked only when
/// `eps_rot` is `Some` (the span is new); they depend on the span's two keys alone.
fn worst(
    samples: &[Key],
    track: &Track,
    a: usize,
    (i, j): (usize, usize),
    eps: f64,
    eps_rot: Option<f64>,
) -> Option<usize> {
    let inside = j - i - 1;
    if inside > 2 * PROBES {
        let probes = (i + 1..j).step_by(inside / PROBES);
        if let Some(m) = worst_of(samples, track, a, probes, eps, eps_rot) {
            return Some(m);
        }
    }
    worst_of(samples, track, a, i + 1..j, eps, eps_rot)
}

/// The worst of the samples `at` (all in span `a`) when it is over the tolerance. Errors are
/// compared as multiples of the tolerance that are over 1 exactly when the error is over it
/// (`(d / eps)²`, and about `(angle / eps_rot)²`).
fn worst_of(
    samples: &[Key],
    track: &Track,
    a: usize,
    at: impl Iterator<Item = usize>,
    eps: f64,
    eps_rot: Option<f64>,
) -> Option<usize> {
    // An `eps` of 0 keeps every sample that is not exactly on the curve.
    let inv_eps2 = 1.0 / (eps * eps).max(f64::MIN_POSITIVE);
    // The angle between unit quaternions is 2 acos |q1 · q2|, so it is over `eps_rot` exactly
    // when 1 - |q1 · q2| is over 1 - cos(eps_rot / 2) = 2 sin²(eps_rot / 4); the ratio of the
    // two is about (angle / eps_rot)², like the squared ratio of the positions.
    let inv_rot = eps_rot.map(|e| 1.0 / (2.0 * (e.min(TAU) / 4.0).sin().powi(2)));
    let mut worst = (1.0, None);
    for m in at {
        let k = &samples[m];
        let e = match inv_rot {
            Some(inv_rot) => {
                let (p, q) = track.sample_in(a, k.t);
                let r = (1.0 - q.dot(k.rot).abs()) * inv_rot;
                (p.distance_squared(k.pos) * inv_eps2).max(r)
            }
            None => track.position_in(a, k.t).distance_squared(k.pos) * inv_eps2,
        };
        if e > worst.0 {
            worst = (e, Some(m));
        }
    }
    worst.1
}

/// The samples that are always keys: the first and the last, and both ends of every run of
/// equal positions or equal rotations (a hold), so that the curve through a hold is flat
/// (PCHIP slopes are 0 at keys next to a zero secant) and never a slow drift.
fn forced(samples: &[Key]) -> Vec<usize> {
    let n = samples.len();
    let mut out = vec![0];
    for (i, w) in samples.windows(3).enumerate() {
        let edge = |same_before: bool, same_after: bool| same_before != same_after;
        if edge(w[0].pos == w[1].pos, w[1].pos == w[2].pos)
            || edge(w[0].rot == w[1].rot, w[1].rot == w[2].rot)
        {
            out.push(i + 1);
        }
    }
    out.push(n - 1);
    out
}

/// Samples per block of the first pass of [`bounded`] (about 34 s at 120 Hz).
const BLOCK: usize = 4096;

/// Error-bounded against the track as it plays (DESIGN §3.2): starting from the forced keys,
/// every span between kept keys whose worst sample is out of tolerance gets a sample as a
/// key (see [`refine`]) until the [`Track`] built from the kept keys (the same evaluation as
/// playback: PCHIP positions, slerp rotations) is within tolerance at every sample.
///
/// Long recordings are first reduced in blocks of [`BLOCK`] samples, each on a track of its
/// own keys (its two ends kept), so that every round rebuilds a small track; then the whole
/// track is refined, where only the spans next to the block ends (whose slopes now see the
/// neighbouring block) need checking again. Samples that do not make a valid track (times not
/// increasing, values not finite) are returned as they are, for the caller's validation to
/// report.
fn bounded(samples: &[Key], eps: f64, eps_rot: f64) -> Vec<Key> {
    bounded_in_blocks(samples, eps, eps_rot, BLOCK)
}

/// [`bounded`] with blocks of `block` samples.
fn bounded_in_blocks(samples: &[Key], eps: f64, eps_rot: f64, block: usize) -> Vec<Key> {
    let n = samples.len();
    if n <= 2 {
        return samples.to_vec();
    }
    let tol = Tolerance {
        eps,
        eps_rot: (eps_rot > 0.0).then_some(eps_rot),
    };
    let forced = forced(samples);
    let (mut kept, mut slopes) = (Vec::new(), Vec::new());
    let (mut lo, mut blocks, mut next_forced) = (0, 0, 0);
    while lo < n - 1 {
        blocks += 1;
        let hi = (lo + block.max(2)).min(n - 1);
        let mut init = vec![lo];
        while next_forced < forced.len() && forced[next_forced] <= lo {
            next_forced += 1;
        }
        init.extend(forced[next_forced..].iter().take_while(|&&i| i < hi));
        init.push(hi);
        let Some((reduced, reduced_slopes)) = refine(samples, init, tol) else {
            return samples.to_vec();
        };
        if lo > 0 {
            // The block's first key ends the block before: its slope on the whole track
            // depends on both blocks.
            slopes.pop();
            slopes.push(DVec3::NAN);
            kept.extend_from_slice(&reduced[1..]);
            slopes.extend_from_slice(&reduced_slopes[1..]);
        } else {
            (kept, slopes) = (reduced, reduced_slopes);
        }
        lo = hi;
    }
    if blocks > 1 {
        let old = vec![false; kept.len()];
        let Some((all, _)) = refine_from(samples, kept, old, slopes, tol) else {
            return samples.to_vec();
        };
        kept = all;
    }
    kept.iter().map(|&i| samples[i]).collect()
}

/// The precision of a reduction: metres, and radians (`None`: rotations ignored).
#[derive(Clone, Copy, Debug)]
struct Tolerance {
    eps: f64,
    eps_rot: Option<f64>,
}

/// Adds keys to `kept` (sample indices, sorted) until the track through them is
/// within tolerance at every sample between its first and last key. Returns the kept indices
/// and the final track's slopes; `None` when the samples do not make a track.
fn refine(samples: &[Key], kept: Vec<usize>, tol: Tolerance) -> Option<(Vec<usize>, Vec<DVec3>)> {
    let (new, slopes) = (vec![true; kept.len()], vec![DVec3::ZERO; kept.len()]);
    refine_from(samples, kept, new, slopes, tol)
}

/// [`refine`] from a state where the spans between old keys (not `new`) were checked against
/// a track whose slopes at them were `slopes` (NaN: unknown): in rounds, each span next to a
/// new key or a key whose slope changed is checked again (rotations only in new spans: slerp
/// depends on the span's two keys alone), and one sample of each span out of tolerance becomes
/// a key. A new key changes the PCHIP slopes of its neighbours (and of the end keys near the
/// ends), which is why the spans beside it are checked again.
fn refine_from(
    samples: &[Key],
    mut kept: Vec<usize>,
    mut new: Vec<bool>,
    mut slopes: Vec<DVec3>,
    tol: Tolerance,
) -> Option<(Vec<usize>, Vec<DVec3>)> {
    loop {
        let track = Track::new(kept.iter().map(|&i| samples[i]).collect()).ok()?;
        let changed: Vec<bool> = (0..kept.len())
            .map(|k| new[k] || track.slope(k) != slopes[k])
            .collect();
        let mut add = Vec::new();
        for a in 0..kept.len() - 1 {
            if !(changed[a] || changed[a + 1]) {
                continue;
            }
            let rot = tol.eps_rot.filter(|_| new[a] || new[a + 1]);
            if let Some(m) = worst(samples, &track, a, (kept[a], kept[a + 1]), tol.eps, rot) {
                add.push((a, m));
            }
        }
        if add.is_empty() {
            let slopes = (0..kept.len()).map(|k| track.slope(k)).collect();
            return Some((kept, slopes));
        }
        let len = kept.len() + add.len();
        let (mut next_kept, mut next_new, mut next_slopes) = (
            Vec::with_capacity(len),
            Vec::with_capacity(len),
            Vec::with_capacity(len),
        );
        let mut add = add.into_iter().peekable();
        for (k, &i) in kept.iter().enumerate() {
            next_kept.push(i);
            next_new.push(false);
            next_slopes.push(track.slope(k));
            if let Some((_, m)) = add.next_if(|&(a, _)| a == k) {
                next_kept.push(m);
                next_new.push(true);
                next_slopes.push(DVec3::ZERO);
            }
        }
        (kept, new, slopes) = (next_kept, next_new, next_slopes);
    }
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

    /// The track as it plays, sampled every millisecond over `[t0, t1]`.
    fn played(keys: &[Key], t0: f64, t1: f64) -> Vec<(f64, DVec3, DQuat)> {
        let track = Track::new(keys.to_vec()).unwrap();
        let steps = ((t1 - t0) * 1000.0).ceil() as usize;
        (0..=steps)
            .map(|i| {
                let t = (t0 + i as f64 * 1e-3).min(t1);
                let (p, q) = track.sample(t);
                (t, p, q)
            })
            .collect()
    }

    /// Worst position (m) and rotation (degrees) error of the track through `keys`, as it
    /// plays, against every sample.
    fn played_error(keys: &[Key], samples: &[Key]) -> (f64, f64) {
        let track = Track::new(keys.to_vec()).unwrap();
        samples.iter().fold((0.0, 0.0), |(ep, er), k| {
            let (p, q) = track.sample(k.t);
            (
                ep.max(p.distance(k.pos)),
                er.max(q.angle_between(k.rot).to_degrees()),
            )
        })
    }

    #[test]
    fn a_hold_stays_a_hold() {
        // Rest, a quick move, rest again, with a turn: the keys must not turn either rest
        // into a drift, at any time (not only at the samples).
        let mut s = Vec::new();
        for i in 0..100 {
            let t = i as f64 / 100.0;
            let u = ((t - 0.4) / 0.2).clamp(0.0, 1.0);
            let x = u * u * (3.0 - 2.0 * u);
            s.push(Key::new(
                t,
                DVec3::new(x, 1.0, 0.3 * x),
                DQuat::from_rotation_y(x),
            ));
        }
        let out = bounded(&s, 0.005, 1f64.to_radians());
        assert_eq!(out[0], s[0]);
        assert_eq!(out.last(), s.last());
        assert!(out.len() < 30, "{}", out.len());
        for (t, p, q) in played(&out, 0.0, 0.99) {
            let hold = if t <= 0.4 {
                s[0]
            } else if t >= 0.6 {
                s[99]
            } else {
                continue;
            };
            assert!(p.distance(hold.pos) < 1e-12, "position at {t}: {p}");
            assert!(q.angle_between(hold.rot) < 1e-12, "rotation at {t}: {q}");
        }
    }

    #[test]
    fn a_hold_between_noisy_motion_is_flat_and_the_rest_within_bounds() {
        // The effector held through a tracking loss (the same pose repeated) between jittery
        // motion: the hold plays exactly flat, everything else within the bounds.
        let mut s = Vec::new();
        for i in 0..360 {
            let t = i as f64 / 120.0;
            let jitter = ((i * 7919) % 13) as f64 * 1e-4;
            let held = (120..230).contains(&i);
            let x = if held {
                0.5
            } else {
                0.5 + (t - 1.0) * 0.8 + jitter
            };
            let y = if held {
                1.2
            } else {
                1.2 + (t * 5.0).sin() * 0.05
            };
            let rot = if held {
                DQuat::from_rotation_x(0.2)
            } else {
                DQuat::from_rotation_x(0.2 + (t - 1.0) * 0.3)
            };
            s.push(Key::new(t, DVec3::new(x, y, 0.0), rot));
        }
        let out = bounded(&s, 0.005, 1f64.to_radians());
        let (ep, er) = played_error(&out, &s);
        assert!(ep <= 0.005 && er <= 1.0 + 1e-9, "{ep} m, {er} degrees");
        for (t, p, _) in played(&out, s[120].t, s[229].t) {
            assert!(p.distance(s[120].pos) < 1e-12, "drift at {t}: {p}");
        }
        assert!(
            out.contains(&s[120]) && out.contains(&s[229]),
            "both ends of the hold"
        );
    }

    /// Douglas–Peucker on straight lines between keys (lerp positions): the reduction of
    /// DESIGN §3.2 before it checked the track as it plays.
    fn straight_line_reduction(samples: &[Key], eps: f64) -> Vec<Key> {
        let mut keep = vec![false; samples.len()];
        let last = samples.len() - 1;
        (keep[0], keep[last]) = (true, true);
        let mut spans = vec![(0, last)];
        while let Some((i, j)) = spans.pop() {
            let (a, b) = (samples[i], samples[j]);
            let far = (i + 1..j)
                .map(|m| {
                    let u = (samples[m].t - a.t) / (b.t - a.t);
                    (a.pos.lerp(b.pos, u).distance(samples[m].pos), m)
                })
                .fold((0.0, i), |w, e| if e.0 > w.0 { e } else { w });
            if far.0 > eps {
                keep[far.1] = true;
                spans.push((i, far.1));
                spans.push((far.1, j));
            }
        }
        samples
            .iter()
            .zip(keep)
            .filter_map(|(s, k)| k.then_some(*s))
            .collect()
    }

    /// A hook, as a punch that curves: 0.2 m along +x, a quarter turn of radius 0.1 m, 0.2 m
    /// up, at 2 m/s, reaching that speed in 50 ms and stopping as fast, between rests.
    fn hook(t: f64) -> DVec3 {
        let (r, straight, v, ramp) = (0.1, 0.2, 2.0, 0.05);
        let arc = r * std::f64::consts::FRAC_PI_2;
        let len = 2.0 * straight + arc;
        let duration = len / v + ramp;
        let x = (t - 0.3).clamp(0.0, duration);
        let l = if x < ramp {
            0.5 * v / ramp * x * x
        } else if x < duration - ramp {
            v * (x - 0.5 * ramp)
        } else {
            len - 0.5 * v / ramp * (duration - x).powi(2)
        };
        let base = DVec3::new(0.0, 1.2, 0.0);
        if l < straight {
            base + DVec3::new(l, 0.0, 0.0)
        } else if l < straight + arc {
            let a = (l - straight) / r;
            base + DVec3::new(straight + r * a.sin(), r * (1.0 - a.cos()), 0.0)
        } else {
            base + DVec3::new(straight + r, r + l - straight - arc, 0.0)
        }
    }

    #[test]
    fn a_fast_curved_gesture_plays_within_the_precision() {
        let eps = 0.005;
        let s: Vec<Key> = (0..120)
            .map(|i| {
                let t = i as f64 / 120.0;
                Key::new(t, hook(t), DQuat::from_rotation_z(hook(t).x * 2.0))
            })
            .collect();
        // Straight lines between the keys of a line-bounded reduction are within eps, but the
        // curve that plays through those keys is not.
        let lines = straight_line_reduction(&s, eps);
        let (line_played, _) = played_error(&lines, &s);
        assert!(line_played > eps, "played {line_played} m");
        let out = reduce(
            &s,
            Reduction::Bounded {
                eps,
                eps_rot_deg: 1.0,
            },
        );
        let (ep, er) = played_error(&out, &s);
        assert!(ep <= eps, "played {ep} m from the samples");
        assert!(er <= 1.0 + 1e-9, "played {er} degrees from the samples");
        assert!(
            out.len() <= lines.len() + lines.len() / 2,
            "economical: {} keys, {} for straight lines",
            out.len(),
            lines.len()
        );
    }

    #[test]
    fn zero_precision_keeps_every_sample_off_the_curve_and_bad_samples_pass_through() {
        let s: Vec<Key> = (0..50)
            .map(|i| key(i as f64 * 0.01, ((i * i) % 7) as f64 * 0.01))
            .collect();
        let out = reduce(
            &s,
            Reduction::Bounded {
                eps: 0.0,
                eps_rot_deg: 0.0,
            },
        );
        assert_eq!(played_error(&out, &s).0, 0.0);
        let mut bad = s.clone();
        bad[10].t = bad[9].t;
        assert_eq!(
            reduce(&bad, Reduction::default()),
            bad,
            "left for the caller to report"
        );
        bad[10].t = f64::NAN;
        assert_eq!(reduce(&bad, Reduction::default()).len(), bad.len());
    }

    /// A noisy, turning stream of `n` samples at 120 Hz with holds.
    fn stream(n: usize, seed: u64) -> Vec<Key> {
        let mut x = seed | 1;
        let mut rand = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut out: Vec<Key> = Vec::with_capacity(n);
        for i in 0..n {
            let t = i as f64 / 120.0;
            if i % 500 > 440 {
                let held = out[i - 1];
                out.push(Key { t, ..held });
                continue;
            }
            let p = DVec3::new((t * 1.3).sin() * 0.4, 1.0 + (t * 0.7).cos() * 0.3, t.sin())
                + DVec3::new(rand(), rand(), rand()) * 0.004;
            out.push(Key::new(
                t,
                p,
                DQuat::from_rotation_y((t * 0.9).sin() + rand() * 0.01),
            ));
        }
        out
    }

    #[test]
    fn blocks_of_any_size_give_a_track_within_the_bounds_across_their_ends() {
        let s = stream(3000, 5);
        let (eps, eps_rot) = (0.005, 1f64.to_radians());
        let whole = bounded_in_blocks(&s, eps, eps_rot, s.len());
        for block in [2, 3, 17, 64, 500, 2999] {
            let out = bounded_in_blocks(&s, eps, eps_rot, block);
            let (ep, er) = played_error(&out, &s);
            assert!(
                ep <= eps && er <= 1.0 + 1e-9,
                "block {block}: {ep} m, {er} degrees"
            );
            assert_eq!((out[0], out.last()), (s[0], s.last()));
            // Holds stay flat across the block ends too.
            let track = Track::new(out.clone()).unwrap();
            for w in s.windows(2).filter(|w| w[0].pos == w[1].pos) {
                let p = track.position(0.5 * (w[0].t + w[1].t));
                assert!(
                    p.distance(w[0].pos) < 1e-12,
                    "block {block}: drift at {}",
                    w[0].t
                );
            }
            // Only the block ends are extra keys, at most.
            let extra = s.len() / block + 1;
            assert!(
                out.len() <= whole.len() + extra + whole.len() / 20,
                "block {block}: {} keys, {} in one block",
                out.len(),
                whole.len()
            );
        }
    }
}
