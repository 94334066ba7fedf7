//! Cycles (DESIGN §3.11): a time range of a take made a loop clip that wraps with continuous
//! position and velocity, repeated with the root motion per cycle (or in place). Acts on the
//! base tracks of the take it is given and returns a new take; owns no files, layers or
//! playback looping (the editor's). Pure.

use glam::{DQuat, DVec3};

use super::cleanup::{REKEY_REDUCTION, SAMPLE_RATE};
use super::drag::KEY_TIME_TOLERANCE;
use super::pchip::{hermite_weights, smoothstep};
use super::reduce::reduce;
use super::{Effector, Key, Take, Track, TrackError};

/// Default blend B (s): the correction acts over the last B seconds of the range.
pub const DEFAULT_BLEND: f64 = 0.3;
/// Most keys one cycled track may have, so that a huge `repeat` is refused instead of
/// exhausting memory.
pub const MAX_KEYS: f64 = 50_000_000.0;

/// The settings of a cycle. Times in seconds.
#[derive(Clone, Debug, PartialEq)]
pub struct CycleParams {
    /// The range `[start, end]` that becomes the loop.
    pub start: f64,
    pub end: f64,
    /// Blend B: the wrap correction acts over the last B seconds (at most `end - start`).
    pub blend: f64,
    /// Repetitions N (at least 1).
    pub repeat: u32,
    /// Remove the root's travel instead of keeping it per repetition: the body stays in place.
    pub in_place: bool,
    /// The effector whose track is made to wrap; `None`: every track. The other tracks are cut
    /// and repeated with the same timing and offsets, uncorrected.
    pub effector: Option<Effector>,
}

impl CycleParams {
    pub fn new(start: f64, end: f64) -> CycleParams {
        CycleParams {
            start,
            end,
            blend: DEFAULT_BLEND,
            repeat: 1,
            in_place: false,
            effector: None,
        }
    }
}

/// What a cycle made.
#[derive(Clone, Debug, PartialEq)]
pub struct Cycle {
    /// The loop clip: starts at 0, lasts `repeat · (end − start)`.
    pub take: Take,
    /// The offset R between repetitions (x and z of root(end) − root(start); zero in place or
    /// without a root track).
    pub root_motion: DVec3,
    /// The blend used (B clamped to the range).
    pub blend: f64,
    /// The length of one repetition, `end − start`.
    pub period: f64,
}

/// Why a cycle cannot be made. `field` names the parameter at fault.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CycleError {
    #[error("{field}: {reason}")]
    Invalid { field: &'static str, reason: String },
    #[error("{effector}: the cycled track is not valid: {error}")]
    Track {
        effector: Effector,
        error: TrackError,
    },
}

fn invalid(field: &'static str, reason: String) -> CycleError {
    CycleError::Invalid { field, reason }
}

fn check(take: &Take, p: &CycleParams) -> Result<(), CycleError> {
    if take.is_empty() {
        return Err(invalid("take", "has no tracks".into()));
    }
    for (field, v) in [("start", p.start), ("end", p.end)] {
        if !v.is_finite() {
            return Err(invalid(field, format!("{v} is not a finite number")));
        }
    }
    if p.end <= p.start {
        return Err(invalid(
            "end",
            format!("{} s is not after the start {} s", p.end, p.start),
        ));
    }
    let d = take.duration();
    let tol = KEY_TIME_TOLERANCE;
    if p.start < -tol || p.end > d + tol {
        return Err(invalid(
            if p.start < -tol { "start" } else { "end" },
            format!(
                "the range {} .. {} s is outside the take (0 .. {d} s)",
                p.start, p.end
            ),
        ));
    }
    if !(p.blend.is_finite() && p.blend >= 0.0) {
        return Err(invalid(
            "blend",
            format!("{} is not a non-negative number of seconds", p.blend),
        ));
    }
    if p.repeat == 0 {
        return Err(invalid("repeat", "must be at least 1".into()));
    }
    if let Some(e) = p.effector {
        if take.track(e).is_none() {
            return Err(invalid("effector", format!("the take has no {e} track")));
        }
    }
    Ok(())
}

/// The layers in the way of a cycle: every layer that plays (a cycle re-times every track).
pub fn layers_in_the_way(take: &Take) -> Vec<usize> {
    super::cleanup::playing_layers_on(take, &Effector::ALL)
}

/// Makes `[start, end]` of `take` a loop clip (§3.11). In place (`in_place`), the root's
/// travel over the range, `D = root(end) − root(start)` in x and z, is taken out of every
/// track linearly in time (`p(t) − D · (t − start) / (end − start)`), so the body walks on the
/// spot and the wrap correction only meets what is left; R is then 0.
pub fn cycle(take: &Take, p: &CycleParams) -> Result<Cycle, CycleError> {
    check(take, p)?;
    let period = p.end - p.start;
    let blend = p.blend.min(period);
    if blend * SAMPLE_RATE > MAX_KEYS {
        return Err(invalid(
            "blend",
            format!("{blend} s at {SAMPLE_RATE} Hz is more than {MAX_KEYS} keys"),
        ));
    }
    let travel = take.track(Effector::Root).map_or(DVec3::ZERO, |root| {
        let d = root.position(p.end) - root.position(p.start);
        DVec3::new(d.x, 0.0, d.z)
    });
    let (root_motion, drift) = if p.in_place {
        (DVec3::ZERO, travel)
    } else {
        (travel, DVec3::ZERO)
    };
    let window = Window {
        start: p.start,
        end: p.end,
        blend,
        drift,
    };
    let mut out = take.clone();
    for (e, track) in take.tracks() {
        let correct = p.effector.is_none_or(|only| only == e);
        let clip = window.clip(track, root_motion, correct);
        if clip.len() as f64 * p.repeat as f64 > MAX_KEYS {
            return Err(invalid(
                "repeat",
                format!(
                    "{} repetitions of the {e} track make more than {MAX_KEYS} keys",
                    p.repeat
                ),
            ));
        }
        let keys = repeat(clip, period, root_motion, p.repeat);
        let cycled = Track::new(keys).map_err(|error| CycleError::Track { effector: e, error })?;
        out.set_track(e, cycled);
    }
    Ok(Cycle {
        take: out,
        root_motion,
        blend,
        period,
    })
}

/// The range being cycled, the blend window at its end, and the in-place drift.
struct Window {
    start: f64,
    end: f64,
    blend: f64,
    drift: DVec3,
}

impl Window {
    /// The drift taken out at `t` (zero unless in place).
    fn drift_at(&self, t: f64) -> DVec3 {
        self.drift * ((t - self.start) / (self.end - self.start))
    }

    /// One repetition of `track`, keys from `start` to `end` (not yet shifted): the key at
    /// `start`, the keys in `(start, end − B]` as they are (less the drift), then the blend
    /// window re-keyed at 120 Hz with the wrap correction (`correct`) and reduced.
    fn clip(&self, track: &Track, root_motion: DVec3, correct: bool) -> Vec<Key> {
        let tol = KEY_TIME_TOLERANCE;
        let (s, e, b) = (self.start, self.end, self.blend);
        let w0 = e - b;
        let keys = track.keys();
        let key_at = |t: f64| {
            let (pos, rot) = track.sample(t);
            Key::new(t, pos - self.drift_at(t), rot)
        };
        let head = key_at(s);
        let mut out = vec![head];
        let drifted = |k: &Key| Key {
            pos: k.pos - self.drift_at(k.t),
            ..*k
        };
        // Appends the keys with times in `(to.start, to.end)`.
        let copy = |out: &mut Vec<Key>, to: std::ops::Range<f64>| {
            let a = keys.partition_point(|k| k.t <= to.start);
            let z = keys.partition_point(|k| k.t < to.end).max(a);
            if self.drift == DVec3::ZERO {
                out.extend_from_slice(&keys[a..z]);
            } else {
                out.extend(keys[a..z].iter().map(drifted));
            }
        };
        if !correct || b <= tol {
            // No wrap correction: the range as it is, ending on the curve's value at E.
            copy(&mut out, s + tol..e - tol);
            out.push(key_at(e));
            return out;
        }
        // Keys in [S, E − B] as they are.
        copy(&mut out, s + tol..w0 + tol);
        // The anchor at E − B: the last copied key when it is there, else the curve's value.
        let anchor = match out.last() {
            Some(k) if (k.t - w0).abs() <= tol => *k,
            _ => {
                let k = key_at(w0);
                out.push(k);
                k
            }
        };
        // The Hermite correction h and the rotation fade (§3.11 step 2).
        let target = head.pos + root_motion;
        let (pe, qe) = (key_at(e).pos, track.sample(e).1);
        let dv = track.velocity(s) - track.velocity(e);
        let dp = target - pe;
        let turn = head.rot * qe.inverse();
        let mut samples = vec![anchor];
        let steps = ((e - anchor.t) * SAMPLE_RATE - 1e-6).ceil().max(1.0) as usize;
        for j in 1..steps {
            let t = anchor.t + j as f64 / SAMPLE_RATE;
            let u = (t - w0) / b;
            let [_, _, h01, h11] = hermite_weights(u);
            let k = key_at(t);
            let pos = k.pos + dp * h01 + dv * (b * h11);
            let rot = (DQuat::IDENTITY.slerp(turn, smoothstep(u)) * k.rot).normalize();
            samples.push(Key::new(t, pos, rot));
        }
        samples.push(Key::new(e, target, head.rot));
        out.extend(reduce(&samples, REKEY_REDUCTION).into_iter().skip(1));
        out
    }
}

/// `repeat` copies of one repetition's keys, shifted to start at 0, copy k at `k · period`
/// offset by `k · R`. Where copies meet, the next copy's first key is kept (the wrap). One
/// repetition is shifted in place.
fn repeat(mut clip: Vec<Key>, period: f64, root_motion: DVec3, repeat: u32) -> Vec<Key> {
    let start = clip[0].t;
    let n = repeat as usize;
    let mut out = if n == 1 {
        for key in &mut clip {
            key.t -= start;
        }
        clip
    } else {
        let mut out = Vec::with_capacity(clip.len() * n);
        for k in 0..n {
            let (dt, dp) = (k as f64 * period, root_motion * k as f64);
            let body = if k + 1 < n {
                &clip[..clip.len() - 1]
            } else {
                &clip[..]
            };
            out.extend(body.iter().map(|key| Key {
                t: (key.t - start) + dt,
                pos: key.pos + dp,
                rot: key.rot,
            }));
        }
        out
    };
    if let Some(last) = out.last_mut() {
        // The end lands exactly on N · period.
        last.t = n as f64 * period;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk() -> Take {
        // Root moving forward at 1 m/s, a hand swinging: 120 Hz keys over 3 s.
        let mut take = Take::new("walk");
        let keys = |f: &dyn Fn(f64) -> DVec3| {
            (0..=360)
                .map(|i| {
                    let t = i as f64 / 120.0;
                    Key::new(t, f(t), DQuat::from_rotation_y(0.1 * t))
                })
                .collect::<Vec<_>>()
        };
        let root = |t: f64| DVec3::new(0.1 * t.sin(), 1.0, t);
        let hand = |t: f64| DVec3::new(0.3, 1.2 + 0.1 * (3.0 * t).sin(), t + 0.2 * (2.0 * t).cos());
        take.set_track(Effector::Root, Track::new(keys(&root)).unwrap());
        take.set_track(Effector::LeftHand, Track::new(keys(&hand)).unwrap());
        take
    }

    #[test]
    fn the_loop_lasts_n_periods_and_wraps_onto_the_start_plus_r() {
        let take = walk();
        let mut p = CycleParams::new(0.5, 2.0);
        p.repeat = 3;
        let c = cycle(&take, &p).unwrap();
        assert!((c.period - 1.5).abs() < 1e-12);
        let root = take.track(Effector::Root).unwrap();
        let r = root.position(2.0) - root.position(0.5);
        assert_eq!(c.root_motion, DVec3::new(r.x, 0.0, r.z));
        for (e, t) in c.take.tracks() {
            assert!((t.end_time() - 4.5).abs() < 1e-12, "{e}");
            assert_eq!(t.start_time(), 0.0);
            let orig = take.track(e).unwrap();
            for k in 0..=3 {
                let (p, q) = t.sample(k as f64 * 1.5);
                let want = orig.position(0.5) + c.root_motion * k as f64;
                assert!(p.distance(want) < 1e-9, "{e} wrap {k}: {p} vs {want}");
                assert!(q.angle_between(orig.sample(0.5).1) < 1e-9);
            }
        }
    }

    #[test]
    fn keys_before_the_blend_window_are_copied_exactly() {
        let take = walk();
        let c = cycle(&take, &CycleParams::new(0.5, 2.0)).unwrap();
        let orig = take.track(Effector::LeftHand).unwrap().keys();
        let out = c.take.track(Effector::LeftHand).unwrap().keys();
        let copied: Vec<&Key> = orig
            .iter()
            .filter(|k| k.t >= 0.5 && k.t <= 2.0 - DEFAULT_BLEND)
            .collect();
        assert!(copied.len() > 100);
        for k in copied {
            let i = out
                .iter()
                .position(|o| (o.t - (k.t - 0.5)).abs() < 1e-12)
                .expect("shifted key");
            assert_eq!((out[i].pos, out[i].rot), (k.pos, k.rot));
        }
    }

    #[test]
    fn one_effector_wraps_and_the_others_repeat_as_they_are() {
        let take = walk();
        let mut p = CycleParams::new(0.5, 2.0);
        p.effector = Some(Effector::LeftHand);
        p.repeat = 2;
        let c = cycle(&take, &p).unwrap();
        let hand = c.take.track(Effector::LeftHand).unwrap();
        let want = take.track(Effector::LeftHand).unwrap().position(0.5) + c.root_motion;
        assert!(hand.position(1.5 - 1e-9).distance(want) < 1e-6);
        // The root is not corrected: its keys in the blend window are the acted ones, shifted.
        let orig = take.track(Effector::Root).unwrap();
        let root = c.take.track(Effector::Root).unwrap();
        for k in orig
            .keys()
            .iter()
            .filter(|k| k.t > 1.75 && k.t < 2.0 - 1e-6)
        {
            let i = root.interval(k.t - 0.5);
            assert_eq!((root.keys()[i].pos, root.keys()[i].rot), (k.pos, k.rot));
        }
        assert_eq!(root.end_time(), 3.0);
    }

    #[test]
    fn in_place_loops_the_root() {
        let take = walk();
        let mut p = CycleParams::new(0.5, 2.0);
        p.in_place = true;
        p.repeat = 2;
        let c = cycle(&take, &p).unwrap();
        assert_eq!(c.root_motion, DVec3::ZERO);
        let root = c.take.track(Effector::Root).unwrap();
        for t in [0.0, 1.5, 3.0] {
            assert!(root.position(t).distance(root.position(0.0)) < 1e-9);
        }
        // The body stays over the spot: the root never strays far from where it started.
        let far = (0..=300)
            .map(|i| root.position(i as f64 * 0.01).distance(root.position(0.0)))
            .fold(0.0, f64::max);
        assert!(far < 0.2, "{far}");
    }

    #[test]
    fn bad_settings_name_their_field() {
        let take = walk();
        let field = |p: CycleParams| match cycle(&take, &p) {
            Err(CycleError::Invalid { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(field(CycleParams::new(2.0, 1.0)), "end");
        assert_eq!(field(CycleParams::new(1.0, 1.0)), "end");
        assert_eq!(field(CycleParams::new(1.0, 9.0)), "end");
        assert_eq!(field(CycleParams::new(-1.0, 1.0)), "start");
        assert_eq!(field(CycleParams::new(f64::NAN, 1.0)), "start");
        let mut p = CycleParams::new(0.0, 1.0);
        p.repeat = 0;
        assert_eq!(field(p.clone()), "repeat");
        p.repeat = 1;
        p.blend = -0.1;
        assert_eq!(field(p.clone()), "blend");
        p.blend = 0.3;
        p.effector = Some(Effector::Head);
        assert_eq!(field(p), "effector");
    }
}
