//! Direct path editing (DESIGN §3.9): drag the point of a track at time T by a displacement,
//! the neighbouring keys following with a falloff along time. Owns the drag's maths only; the
//! pointer, the camera plane, undo and the highlight are the editor's. Pure.
//!
//! A drag is two steps so that the editor's live preview costs only the keys that move:
//! [`LiveDrag::begin`] makes the editable copy of the track (with the key at T inserted when
//! none is there), then [`LiveDrag::apply`] sets the moved keys for the pointer's current
//! displacement, in place, recomputing only the slopes next to them. Each `apply` starts from
//! the positions before the drag, so applying the same drag again and again never drifts, and
//! the last `apply` is the commit. [`drag`] does both at once.

use std::ops::Range;

use glam::DVec3;

use super::track::{in_bounds, POSITION_BOUND};
use super::{Key, Track, TrackError};

/// Default falloff W, seconds.
pub const DEFAULT_FALLOFF: f64 = 0.5;
/// A key this close to T (seconds) is the key at T; otherwise one is inserted there.
pub const KEY_TIME_TOLERANCE: f64 = 1e-9;

/// How the displacement fades with the distance in time from T, `x = |t − T| / W` in `[0, 1)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Profile {
    /// `(1 − x²)²`: flat at T and at the edge (the default).
    #[default]
    Smooth,
    /// `1 − x`.
    Linear,
    /// `1`: every key within W moves by the whole displacement.
    Constant,
}

impl Profile {
    pub const ALL: [Profile; 3] = [Profile::Smooth, Profile::Linear, Profile::Constant];

    /// The weight `g(x)` for `x = |t − T| / W`; 0 from `x = 1` on.
    pub fn weight(self, x: f64) -> f64 {
        if x.is_nan() || x >= 1.0 {
            return 0.0;
        }
        match self {
            Profile::Smooth => {
                let a = 1.0 - x * x;
                a * a
            }
            Profile::Linear => 1.0 - x,
            Profile::Constant => 1.0,
        }
    }

    /// The name used on the command line (`smooth`, `linear`, `constant`).
    pub fn name(self) -> &'static str {
        match self {
            Profile::Smooth => "smooth",
            Profile::Linear => "linear",
            Profile::Constant => "constant",
        }
    }

    pub fn from_name(name: &str) -> Option<Profile> {
        Profile::ALL.into_iter().find(|p| p.name() == name)
    }
}

/// Why a drag cannot be made. `field` names the parameter at fault.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DragError {
    #[error("{field}: {reason}")]
    Invalid { field: &'static str, reason: String },
    #[error("the dragged track is not valid: {0}")]
    Track(#[from] TrackError),
}

fn invalid(field: &'static str, reason: String) -> DragError {
    DragError::Invalid { field, reason }
}

/// Where a drag at `time` with falloff `falloff` acts on a track, before anything is inserted:
/// what the editor highlights while the pointer hovers a path.
#[derive(Clone, Debug, PartialEq)]
pub struct DragSpan {
    /// The existing keys that move (indices into the track), the key at T included.
    pub keys: Range<usize>,
    /// The existing key at T (within [`KEY_TIME_TOLERANCE`]), if there is one.
    pub at: Option<usize>,
    /// Where a key would be inserted for T when there is none (the index it would take).
    pub insert_at: usize,
    /// The time interval that moves, `[T − W, T + W]` clipped to the track.
    pub times: (f64, f64),
}

/// Checks T (within the track's keys) and W (finite, not negative).
fn check(track: &Track, time: f64, falloff: f64) -> Result<(), DragError> {
    if !time.is_finite() {
        return Err(invalid("time", format!("{time} is not a finite number")));
    }
    let (a, b) = (track.start_time(), track.end_time());
    if time < a - KEY_TIME_TOLERANCE || time > b + KEY_TIME_TOLERANCE {
        return Err(invalid(
            "time",
            format!("{time} s is outside the track's keys ({a} .. {b} s)"),
        ));
    }
    if !(falloff.is_finite() && falloff >= 0.0) {
        return Err(invalid(
            "falloff",
            format!("{falloff} is not a non-negative number of seconds"),
        ));
    }
    Ok(())
}

/// The key nearest `time` when it lies within [`KEY_TIME_TOLERANCE`], and the index a key at
/// `time` takes in the track (the first key after it).
fn key_at(keys: &[Key], time: f64) -> (Option<usize>, usize) {
    let after = keys.partition_point(|k| k.t <= time);
    let near = |i: usize| (keys[i].t - time).abs();
    let best = [after.checked_sub(1), (after < keys.len()).then_some(after)]
        .into_iter()
        .flatten()
        .filter(|&i| near(i) <= KEY_TIME_TOLERANCE)
        .min_by(|&i, &j| near(i).total_cmp(&near(j)));
    (best, after)
}

/// The keys `k` with `|t_k − T| < W`, as an index range (times are increasing, so they are
/// contiguous). Empty for `W = 0`.
fn within(keys: &[Key], time: f64, falloff: f64) -> Range<usize> {
    let lo = keys.partition_point(|k| time - k.t >= falloff);
    let hi = keys.partition_point(|k| k.t - time < falloff);
    lo..hi.max(lo)
}

impl DragSpan {
    /// The span of a drag at `time` with falloff `falloff` (seconds) on `track`.
    pub fn of(track: &Track, time: f64, falloff: f64) -> Result<DragSpan, DragError> {
        check(track, time, falloff)?;
        let keys = track.keys();
        let (at, insert_at) = key_at(keys, time);
        let mut span = within(keys, time, falloff);
        if let Some(i) = at {
            span = span.start.min(i)..span.end.max(i + 1);
        }
        let times = (
            (time - falloff).max(track.start_time()),
            (time + falloff).min(track.end_time()),
        );
        Ok(DragSpan {
            keys: span,
            at,
            insert_at,
            times,
        })
    }
}

/// A drag in progress: which keys of the begun track move, by what fraction of the
/// displacement, and where they were before the drag.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveDrag {
    time: f64,
    falloff: f64,
    profile: Profile,
    /// The key at T in the begun track, and its time.
    picked: usize,
    picked_time: f64,
    /// Whether `begin` inserted the key at T.
    inserted: bool,
    /// The keys that move, in the begun track.
    span: Range<usize>,
    /// Their positions before the drag and their weights `g`, one per key of `span`.
    origins: Vec<DVec3>,
    weights: Vec<f64>,
}

impl LiveDrag {
    /// Starts a drag at `time` (within the track's keys) with falloff `falloff` (seconds,
    /// `>= 0`) and `profile`. Returns the drag and the track it edits: a copy of `track` with a
    /// key inserted at `time` (the track's evaluated position and rotation there) when no key
    /// lies within [`KEY_TIME_TOLERANCE`] of it. That copy is the only O(n) step.
    pub fn begin(
        track: &Track,
        time: f64,
        falloff: f64,
        profile: Profile,
    ) -> Result<(LiveDrag, Track), DragError> {
        let span = DragSpan::of(track, time, falloff)?;
        let (begun, picked, inserted) = match span.at {
            Some(i) => (track.clone(), i, false),
            None => {
                let (pos, rot) = track.sample(time);
                let key = Key::new(time, pos, rot);
                let i = span.insert_at;
                (track.splice_keys(i, 0, &[key])?, i, true)
            }
        };
        let drag = LiveDrag::plan(&begun, time, falloff, profile, picked, inserted);
        Ok((drag, begun))
    }

    /// The keys of `begun` that move, their weights and their positions now.
    fn plan(
        begun: &Track,
        time: f64,
        falloff: f64,
        profile: Profile,
        picked: usize,
        inserted: bool,
    ) -> LiveDrag {
        let keys = begun.keys();
        let within = within(keys, time, falloff);
        let span = within.start.min(picked)..within.end.max(picked + 1);
        let origins = keys[span.clone()].iter().map(|k| k.pos).collect();
        let weights = span
            .clone()
            .map(|i| {
                if i == picked {
                    1.0
                } else if falloff > 0.0 {
                    profile.weight((keys[i].t - time).abs() / falloff)
                } else {
                    0.0
                }
            })
            .collect();
        LiveDrag {
            time,
            falloff,
            profile,
            picked,
            picked_time: keys[picked].t,
            inserted,
            span,
            origins,
            weights,
        }
    }

    /// Moves the keys of the drag to their positions before the drag plus `by` times their
    /// weight, in `track` (the track [`LiveDrag::begin`] returned, as earlier calls left it),
    /// and recomputes only the slopes next to them. Keys of weight 0 are not written, so every
    /// key outside the falloff stays bit-identical. O(moved keys). On an error (a displacement
    /// that is not finite or carries a key out of the scene, another track) `track` is left as
    /// it was.
    pub fn apply(&self, track: &mut Track, by: DVec3) -> Result<(), DragError> {
        if !by.is_finite() {
            return Err(invalid(
                "displacement",
                format!("{by} is not three finite numbers"),
            ));
        }
        if let Some((_, p)) = self
            .moved(by)
            .find(|&(_, p)| !(p.is_finite() && in_bounds(p)))
        {
            return Err(invalid(
                "displacement",
                format!("{by} moves a key to {p}, beyond the scene's ±{POSITION_BOUND} m"),
            ));
        }
        self.write(track, |p, g| p + by * g)
    }

    /// Puts the moved keys back where they were before the drag (Esc), bit for bit.
    pub fn restore(&self, track: &mut Track) -> Result<(), DragError> {
        self.write(track, |p, _| p)
    }

    /// Sets each moved key of non-zero weight to `place(origin, weight)`. Only positions
    /// change, and the callers have checked them, so the edit cannot fail half-way.
    fn write(
        &self,
        track: &mut Track,
        place: impl Fn(DVec3, f64) -> DVec3,
    ) -> Result<(), DragError> {
        if track.len() < self.span.end || track.keys()[self.picked].t != self.picked_time {
            return Err(invalid(
                "track",
                "is not the track this drag began on".to_string(),
            ));
        }
        let start = self.span.start;
        let stand_in = Track::constant(self.time, DVec3::ZERO, glam::DQuat::IDENTITY)?;
        let owned = std::mem::replace(track, stand_in);
        *track = owned.edit_keys(std::slice::from_ref(&self.span), |keys| {
            for (j, (&p, &g)) in self.origins.iter().zip(&self.weights).enumerate() {
                if g != 0.0 {
                    keys[start + j].pos = place(p, g);
                }
            }
        })?;
        Ok(())
    }

    /// The positions the moved keys take for displacement `by`, with their indices in the
    /// begun track (for a preview that draws only what moves).
    pub fn moved(&self, by: DVec3) -> impl Iterator<Item = (usize, DVec3)> + '_ {
        let start = self.span.start;
        self.origins
            .iter()
            .zip(&self.weights)
            .enumerate()
            .map(move |(j, (&p, &g))| (start + j, if g != 0.0 { p + by * g } else { p }))
    }

    /// The keys that move, as indices into the begun track (the key at T included).
    pub fn span(&self) -> Range<usize> {
        self.span.clone()
    }

    /// The index of the key at T in the begun track.
    pub fn picked(&self) -> usize {
        self.picked
    }

    /// Whether [`LiveDrag::begin`] inserted the key at T (undo then removes it too).
    pub fn inserted(&self) -> bool {
        self.inserted
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn falloff(&self) -> f64 {
        self.falloff
    }

    pub fn profile(&self) -> Profile {
        self.profile
    }

    /// The same drag with another falloff (the wheel while dragging): the keys of `track` are
    /// put back, and the drag returned acts as if it had begun with `falloff`. O(moved keys);
    /// no copy of the track.
    pub fn with_falloff(&self, track: &mut Track, falloff: f64) -> Result<LiveDrag, DragError> {
        check(track, self.time, falloff)?;
        self.restore(track)?;
        Ok(LiveDrag::plan(
            track,
            self.time,
            falloff,
            self.profile,
            self.picked,
            self.inserted,
        ))
    }
}

/// The whole drag of DESIGN §3.9 at once: a key at `time` if none is there, every key within
/// `falloff` seconds moved by `by` times the profile's weight, times and rotations unchanged,
/// every other key bit-identical.
pub fn drag(
    track: &Track,
    time: f64,
    by: DVec3,
    falloff: f64,
    profile: Profile,
) -> Result<Track, DragError> {
    if !by.is_finite() {
        return Err(invalid(
            "displacement",
            format!("{by} is not three finite numbers"),
        ));
    }
    let (live, mut begun) = LiveDrag::begin(track, time, falloff, profile)?;
    live.apply(&mut begun, by)?;
    Ok(begun)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DQuat;

    fn track(n: usize) -> Track {
        Track::new(
            (0..n)
                .map(|i| {
                    let t = i as f64 * 0.1;
                    Key::new(
                        t,
                        DVec3::new(t.sin(), t * 0.5, (3.0 * t).cos()),
                        DQuat::from_rotation_y(t),
                    )
                })
                .collect(),
        )
        .unwrap()
    }

    #[test]
    fn profiles_are_one_at_t_and_zero_at_the_edge() {
        for p in Profile::ALL {
            assert_eq!(p.weight(0.0), 1.0, "{p:?}");
            assert_eq!(p.weight(1.0), 0.0, "{p:?}");
            assert_eq!(p.weight(f64::NAN), 0.0, "{p:?}");
            assert_eq!(Profile::from_name(p.name()), Some(p));
        }
        assert_eq!(Profile::Smooth.weight(0.5), 0.5625);
        assert_eq!(Profile::Linear.weight(0.25), 0.75);
        assert_eq!(Profile::Constant.weight(0.99), 1.0);
        assert_eq!(Profile::from_name("cubic"), None);
    }

    #[test]
    fn a_drag_between_keys_inserts_one_that_moves_by_exactly_d() {
        let t = track(30);
        let d = DVec3::new(0.1, -0.2, 0.3);
        let (before, rot) = t.sample(1.234);
        let out = drag(&t, 1.234, d, 0.3, Profile::Smooth).unwrap();
        assert_eq!(out.len(), t.len() + 1);
        let i = out.keys().iter().position(|k| k.t == 1.234).unwrap();
        assert_eq!(out.keys()[i].pos, before + d);
        assert_eq!(out.keys()[i].rot, rot);
        assert_eq!(out.position(1.234), before + d);
    }

    #[test]
    fn repeated_applies_equal_one_drag_and_falloff_changes_restart_cleanly() {
        let t = track(40);
        let (live, mut work) = LiveDrag::begin(&t, 2.05, 0.4, Profile::Linear).unwrap();
        for step in 0..10 {
            live.apply(&mut work, DVec3::splat(step as f64 * 0.01))
                .unwrap();
        }
        let last = DVec3::new(0.05, 0.0, -0.1);
        live.apply(&mut work, last).unwrap();
        assert_eq!(work, drag(&t, 2.05, last, 0.4, Profile::Linear).unwrap());
        let wider = live.with_falloff(&mut work, 0.8).unwrap();
        assert!(wider.span().len() > live.span().len());
        assert!(wider.inserted());
        wider.apply(&mut work, last).unwrap();
        assert_eq!(work, drag(&t, 2.05, last, 0.8, Profile::Linear).unwrap());
        // A move that would leave the scene is refused and leaves the track as it was.
        let before = work.clone();
        let far = DVec3::new(2.0e4, 0.0, 0.0);
        assert!(matches!(
            wider.apply(&mut work, far),
            Err(DragError::Invalid {
                field: "displacement",
                ..
            })
        ));
        assert_eq!(work, before);
    }

    #[test]
    fn the_span_lists_the_keys_that_move() {
        let t = track(40);
        let span = DragSpan::of(&t, 2.0, 0.25).unwrap();
        // Keys at 1.8 .. 2.2 are within 0.25 s of 2.0 (1.75 and 2.25 are not keys).
        assert_eq!(span.keys, 18..23);
        assert_eq!(span.at, Some(20));
        let zero = DragSpan::of(&t, 2.05, 0.0).unwrap();
        assert_eq!((zero.keys.len(), zero.at, zero.insert_at), (0, None, 21));
    }

    #[test]
    fn bad_drags_name_their_field() {
        let t = track(10);
        let field = |r: Result<Track, DragError>| match r {
            Err(DragError::Invalid { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let d = DVec3::X;
        assert_eq!(field(drag(&t, 0.5, d, -1.0, Profile::Smooth)), "falloff");
        assert_eq!(
            field(drag(&t, 0.5, d, f64::NAN, Profile::Smooth)),
            "falloff"
        );
        assert_eq!(field(drag(&t, 5.0, d, 0.1, Profile::Smooth)), "time");
        assert_eq!(field(drag(&t, f64::NAN, d, 0.1, Profile::Smooth)), "time");
        let nan = DVec3::new(0.0, f64::NAN, 0.0);
        assert_eq!(
            field(drag(&t, 0.5, nan, 0.1, Profile::Smooth)),
            "displacement"
        );
    }
}
