//! One effector's keys `(t, position, rotation)`: validation at construction, then
//! infallible evaluation (PCHIP positions, shortest-arc slerp rotations). No I/O.

use glam::{DQuat, DVec3};

use super::pchip;

/// Largest accepted deviation of a key rotation's length from 1 (it is renormalised).
pub const UNIT_QUAT_TOLERANCE: f64 = 1e-3;

/// Scene bounds (DESIGN §2): every coordinate of a key position is within ±10 000 m. PCHIP
/// never overshoots its keys, so nothing evaluated from bounded keys can overflow.
pub const POSITION_BOUND: f64 = 10_000.0;

/// Key times are within ±`TIME_BOUND` seconds (about 32 years) and consecutive keys at least
/// [`MIN_KEY_GAP`] apart: with positions bounded too, no secant, slope or evaluation of the
/// curve can overflow (the largest intermediate, `(2 h0 + h1) m0` in the end slope, stays below
/// `6e9 · 2e4 / MIN_KEY_GAP`), so nothing accepted evaluates to NaN or infinity; and PCHIP never
/// overshoots its keys, so evaluated positions stay within the bounds too.
pub const TIME_BOUND: f64 = 1e9;
/// The smallest time between consecutive keys, seconds: far below any recording or edit (whose
/// rounding can leave keys 1e-16 s apart), far enough above the smallest double for the above.
pub const MIN_KEY_GAP: f64 = 1e-290;

/// True when `p` is finite and within [`POSITION_BOUND`] on every axis.
pub fn in_bounds(p: DVec3) -> bool {
    p.abs().max_element() <= POSITION_BOUND
}

/// A key: time in seconds since the take's start, position in scene space (metres),
/// rotation as a unit quaternion (scene from effector). Stored in f64 so that file
/// round trips and long edit chains lose nothing; the renderer and IK take f32.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Key {
    pub t: f64,
    pub pos: DVec3,
    pub rot: DQuat,
}

impl Key {
    pub fn new(t: f64, pos: DVec3, rot: DQuat) -> Key {
        Key { t, pos, rot }
    }
}

/// Why a list of keys is not a valid track. `index` is the key's position in the input.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TrackError {
    #[error("a track needs at least one key")]
    Empty,
    #[error("key {index}: {field} is not a finite number")]
    NonFinite { index: usize, field: &'static str },
    #[error("key {index}: time {t} is not after the previous key's time {prev}")]
    NotIncreasing { index: usize, t: f64, prev: f64 },
    #[error("key {index}: rotation is not a unit quaternion (length {length})")]
    NotUnit { index: usize, length: f64 },
    #[error("key {index}: position {} m is beyond ±10 000 m", short(*.value))]
    OutOfBounds { index: usize, value: f64 },
    #[error("key {index}: time {} s is beyond ±1e9 s", short(*.t))]
    TimeOutOfBounds { index: usize, t: f64 },
    #[error("key {index}: {} s after the previous key, closer than 1e-290 s", short(*.gap))]
    TooClose { index: usize, gap: f64 },
}

/// A number for a message: scientific notation when very large or very small.
fn short(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e7).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

impl TrackError {
    /// The index of the offending key, when there is one.
    pub fn index(&self) -> Option<usize> {
        match self {
            TrackError::Empty => None,
            TrackError::NonFinite { index, .. }
            | TrackError::NotIncreasing { index, .. }
            | TrackError::NotUnit { index, .. }
            | TrackError::OutOfBounds { index, .. }
            | TrackError::TimeOutOfBounds { index, .. }
            | TrackError::TooClose { index, .. } => Some(*index),
        }
    }
}

/// A validated track: at least one key, strictly increasing finite times, finite
/// positions, unit rotations. PCHIP slopes and the rotation arcs are computed once here.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    keys: Vec<Key>,
    /// d position / dt at every key (metres per second), per axis.
    slopes: Vec<DVec3>,
    /// The rotation arc from key `i` to key `i + 1` (the last entry is unused), so that the
    /// slerp of an evaluation costs one `sin_cos`.
    arcs: Vec<RotArc>,
}

/// The arc between two key rotations along the shorter way: the half-angle `theta` between
/// the quaternions and `1 / sin(theta)`; `theta = 0` where they are equal to rounding (the
/// slerp is then a normalised lerp, as glam's).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct RotArc {
    theta: f64,
    inv_sin: f64,
}

impl RotArc {
    fn between(a: DQuat, b: DQuat) -> RotArc {
        let d = a.dot(b);
        let b = if d < 0.0 { -b } else { b };
        if d.abs() > 1.0 - f64::EPSILON {
            return RotArc::default();
        }
        // Accurate at every angle, unlike acos near 1: |a - b| = 2 sin(θ/2), |a + b| = 2 cos(θ/2).
        let (minus, plus) = ((a - b).length(), (a + b).length());
        RotArc {
            theta: 2.0 * minus.atan2(plus),
            inv_sin: 2.0 / (minus * plus),
        }
    }

    /// The spherical linear interpolation from `a` (at 0) to `b` (at 1) along the shorter arc
    /// (the same function as `DQuat::slerp`, to rounding), `s` in [0, 1].
    #[inline]
    fn slerp(self, a: DQuat, b: DQuat, s: f64) -> DQuat {
        let d = a.dot(b);
        let (b, d) = if d < 0.0 { (-b, -d) } else { (b, d) };
        if self.theta == 0.0 {
            return a.lerp(b, s);
        }
        let (sin, cos) = super::trig::sin_cos(s * self.theta);
        let kb = sin * self.inv_sin;
        a * (cos - d * kb) + b * kb
    }
}

/// The arc of every interval of `keys` (one entry per key, the last unused).
fn all_arcs(keys: &[Key]) -> Vec<RotArc> {
    let mut arcs: Vec<RotArc> = keys
        .windows(2)
        .map(|w| RotArc::between(w[0].rot, w[1].rot))
        .collect();
    arcs.push(RotArc::default());
    arcs
}

impl Track {
    /// Validates `keys` and builds the track. Rotations within
    /// [`UNIT_QUAT_TOLERANCE`] of unit length are renormalised.
    pub fn new(mut keys: Vec<Key>) -> Result<Track, TrackError> {
        if keys.is_empty() {
            return Err(TrackError::Empty);
        }
        validate(&mut keys, 0..usize::MAX)?;
        let slopes = all_slopes(&keys);
        let arcs = all_arcs(&keys);
        Ok(Track { keys, slopes, arcs })
    }

    /// Edits the key times only (positions and rotations must be left as they are): checks
    /// the time order of the whole track and recomputes every slope in one pass. For edits
    /// that move every key (`retime`), this skips checking positions and rotations again.
    pub fn edit_times(self, edit: impl FnOnce(&mut [Key])) -> Result<Track, TrackError> {
        let Track {
            mut keys,
            mut slopes,
            arcs,
        } = self;
        edit(&mut keys);
        // The order is checked by the pass that refills the slopes (one pass over the keys).
        if let Some(bad) = fill_slopes(&keys, &mut slopes) {
            return Err(time_error(&keys, bad));
        }
        // The rotations, and so their arcs, are as they were.
        Ok(Track { keys, slopes, arcs })
    }

    /// This track with the keys `start .. start + remove` replaced by `insert`. Only the
    /// inserted keys are validated and only the slopes next to them recomputed, so an edit
    /// of a few seconds of an hour-long track costs a copy, not a rebuild.
    pub fn splice_keys(
        &self,
        start: usize,
        remove: usize,
        insert: &[Key],
    ) -> Result<Track, TrackError> {
        let n = self.keys.len();
        let start = start.min(n);
        let end = start.saturating_add(remove).min(n);
        let mut keys = Vec::with_capacity(n - (end - start) + insert.len());
        keys.extend_from_slice(&self.keys[..start]);
        keys.extend_from_slice(insert);
        keys.extend_from_slice(&self.keys[end..]);
        let mut slopes = Vec::with_capacity(keys.len());
        slopes.extend_from_slice(&self.slopes[..start]);
        slopes.resize(start + insert.len(), DVec3::ZERO);
        slopes.extend_from_slice(&self.slopes[end..]);
        let mut arcs = Vec::with_capacity(keys.len());
        arcs.extend_from_slice(&self.arcs[..start]);
        arcs.resize(start + insert.len(), RotArc::default());
        arcs.extend_from_slice(&self.arcs[end..]);
        Track::patched(
            keys,
            slopes,
            arcs,
            std::slice::from_ref(&(start..start + insert.len())),
        )
    }

    /// Edits the keys in place: `edit` may change keys inside the `changed` ranges only; those
    /// are validated again and the slopes next to them recomputed. No copy of the track is made,
    /// so smoothing an hour-long track right after an overwrite costs only the edited keys.
    pub fn edit_keys(
        self,
        changed: &[std::ops::Range<usize>],
        edit: impl FnOnce(&mut [Key]),
    ) -> Result<Track, TrackError> {
        let Track {
            mut keys,
            slopes,
            arcs,
        } = self;
        edit(&mut keys);
        Track::patched(keys, slopes, arcs, changed)
    }

    /// This track without the keys at `remove` (indices in increasing order, each once; at
    /// least one key must stay). Only the slopes next to the removed keys are recomputed.
    pub fn without_keys(&self, remove: &[usize]) -> Result<Track, TrackError> {
        let n = self.keys.len();
        let mut keys = Vec::with_capacity(n.saturating_sub(remove.len()));
        let mut slopes = Vec::with_capacity(keys.capacity());
        let mut arcs = Vec::with_capacity(keys.capacity());
        // Where each removal leaves a seam in the new track.
        let mut seams = Vec::with_capacity(remove.len());
        let mut next = remove.iter().copied().peekable();
        for i in 0..n {
            if next.peek() == Some(&i) {
                next.next();
                if seams.last() != Some(&(keys.len()..keys.len())) {
                    seams.push(keys.len()..keys.len());
                }
                continue;
            }
            keys.push(self.keys[i]);
            slopes.push(self.slopes[i]);
            arcs.push(self.arcs[i]);
        }
        Track::patched(keys, slopes, arcs, &seams)
    }

    /// Validates the keys of `changed` (and the order at their borders), then recomputes the
    /// slopes and arcs that depend on them.
    fn patched(
        mut keys: Vec<Key>,
        mut slopes: Vec<DVec3>,
        mut arcs: Vec<RotArc>,
        changed: &[std::ops::Range<usize>],
    ) -> Result<Track, TrackError> {
        if keys.is_empty() {
            return Err(TrackError::Empty);
        }
        let n = keys.len();
        for r in changed {
            // One key before the range checks the order at its start; one after, at its end.
            validate(&mut keys, r.start.saturating_sub(1)..(r.end + 1).min(n))?;
        }
        let mut redo = |lo: usize, hi: usize| {
            for k in lo..hi.min(n) {
                slopes[k] = slope_at(&keys, k);
            }
        };
        for r in changed {
            redo(r.start.saturating_sub(1), r.end + 1);
        }
        // End slopes depend on the first / last three keys; n == 2 makes both the secant.
        redo(0, 3);
        redo(n.saturating_sub(3), n);
        for r in changed {
            // The intervals on either side of every changed key.
            for i in r.start.saturating_sub(1)..r.end.min(n) {
                arcs[i] = match keys.get(i + 1) {
                    Some(next) => RotArc::between(keys[i].rot, next.rot),
                    None => RotArc::default(),
                };
            }
        }
        Ok(Track { keys, slopes, arcs })
    }
    /// A one-key track holding `pos`, `rot` at time `t`.
    pub fn constant(t: f64, pos: DVec3, rot: DQuat) -> Result<Track, TrackError> {
        Track::new(vec![Key::new(t, pos, rot)])
    }

    pub fn keys(&self) -> &[Key] {
        &self.keys
    }

    /// The keys, for building an edited track (which validates again).
    pub fn into_keys(self) -> Vec<Key> {
        self.keys
    }

    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// Always false: a track has at least one key.
    pub fn is_empty(&self) -> bool {
        false
    }

    pub fn first(&self) -> &Key {
        &self.keys[0]
    }

    pub fn last(&self) -> &Key {
        &self.keys[self.keys.len() - 1]
    }

    pub fn start_time(&self) -> f64 {
        self.first().t
    }

    pub fn end_time(&self) -> f64 {
        self.last().t
    }

    /// PCHIP slope of the position at key `i` (metres per second).
    pub fn slope(&self, i: usize) -> DVec3 {
        self.slopes[i]
    }

    /// The angle the rotation turns through from key `i` to key `i + 1` along the shorter arc
    /// (radians; 0 for the last key).
    pub fn turn(&self, i: usize) -> f64 {
        2.0 * self.arcs[i].theta
    }

    /// Index of the last key with `t_i <= t` (0 before the first key). O(log n).
    pub fn interval(&self, t: f64) -> usize {
        self.keys.partition_point(|k| k.t <= t).saturating_sub(1)
    }

    /// Position and rotation at time `t` (held outside the key range). O(log n).
    pub fn sample(&self, t: f64) -> (DVec3, DQuat) {
        self.sample_in(self.interval(t), t)
    }

    /// Position only (the rotation is not evaluated).
    pub fn position(&self, t: f64) -> DVec3 {
        self.position_in(self.interval(t), t)
    }

    /// The PCHIP derivative of the position at `t` (metres per second); zero outside the
    /// keys, where the track holds, and for a one-key track. O(log n).
    pub fn velocity(&self, t: f64) -> DVec3 {
        let keys = &self.keys;
        let n = keys.len();
        if n < 2 || t < self.start_time() || t > self.end_time() {
            return DVec3::ZERO;
        }
        let i = self.interval(t).min(n - 2);
        let (k0, k1) = (&keys[i], &keys[i + 1]);
        let h = k1.t - k0.t;
        let s = ((t - k0.t) / h).clamp(0.0, 1.0);
        let (d0, d1) = (self.slopes[i], self.slopes[i + 1]);
        let (a, b) = (k0.pos, k1.pos);
        DVec3::new(
            pchip::hermite_derivative(s, h, a.x, b.x, d0.x, d1.x),
            pchip::hermite_derivative(s, h, a.y, b.y, d0.y, d1.y),
            pchip::hermite_derivative(s, h, a.z, b.z, d0.z, d1.z),
        )
    }

    /// A playback cursor at the first key.
    pub fn cursor(&self) -> TrackCursor {
        TrackCursor { index: 0 }
    }

    /// Evaluates within interval `i`, which must be [`Self::interval`]`(t)`: for a caller that
    /// already knows the interval (it walks the keys), the same result as [`Self::sample`]
    /// without the search.
    #[inline(always)]
    pub fn sample_in(&self, i: usize, t: f64) -> (DVec3, DQuat) {
        match self.local(i, t) {
            None => (self.keys[i].pos, self.keys[i].rot),
            Some((s, h)) => {
                let (k0, k1) = (&self.keys[i], &self.keys[i + 1]);
                (self.hermite(i, s, h), self.arcs[i].slerp(k0.rot, k1.rot, s))
            }
        }
    }

    /// Reads the data of the interval [`AHEAD`] keys after `i`, which forward playback reaches
    /// soon: with a dozen tracks played at once, more streams run through memory than the
    /// processor follows by itself, and this brings them in while the current interval is
    /// evaluated. (A comparison that never holds keeps the reads.)
    #[inline(always)]
    fn touch_ahead(&self, i: usize) {
        let j = (i + AHEAD).min(self.keys.len() - 1);
        let seen = self.keys[j].t + self.slopes[j].x + self.arcs[j].theta;
        if seen.is_nan() {
            std::hint::black_box(seen);
        }
    }

    /// The position part of [`Self::sample_in`].
    pub fn position_in(&self, i: usize, t: f64) -> DVec3 {
        match self.local(i, t) {
            None => self.keys[i].pos,
            Some((s, h)) => self.hermite(i, s, h),
        }
    }

    /// The local parameter `s` in `[0, 1]` and the gap `h` of interval `i` at `t`; `None`
    /// where the track holds key `i` (at or before it, or after the last key).
    #[inline(always)]
    fn local(&self, i: usize, t: f64) -> Option<(f64, f64)> {
        let k0 = &self.keys[i];
        // A NaN time holds the first key too.
        if t.is_nan() || t <= k0.t || i + 1 >= self.keys.len() {
            return None;
        }
        let h = self.keys[i + 1].t - k0.t;
        Some((((t - k0.t) / h).clamp(0.0, 1.0), h))
    }

    /// PCHIP position on interval `i` at local parameter `s`.
    #[inline(always)]
    fn hermite(&self, i: usize, s: f64, h: f64) -> DVec3 {
        let (k0, k1) = (&self.keys[i], &self.keys[i + 1]);
        let [w00, w10, w01, w11] = pchip::hermite_weights(s);
        let (d0, d1) = (self.slopes[i], self.slopes[i + 1]);
        k0.pos * w00 + d0 * (w10 * h) + k1.pos * w01 + d1 * (w11 * h)
    }
}

/// Checks the keys at `range` (clamped to the slice); the key before the range is the
/// reference for the time order. Renormalises near-unit rotations.
fn validate(keys: &mut [Key], range: std::ops::Range<usize>) -> Result<(), TrackError> {
    let end = range.end.min(keys.len());
    let mut prev = if range.start > 0 {
        keys[range.start - 1].t
    } else {
        f64::NEG_INFINITY
    };
    for index in range.start..end {
        let k = &mut keys[index];
        check_time(index, k.t, prev)?;
        if !k.pos.is_finite() {
            return Err(TrackError::NonFinite {
                index,
                field: "position",
            });
        }
        if !in_bounds(k.pos) {
            let value =
                k.pos.to_array().into_iter().fold(
                    0.0,
                    |m: f64, x| {
                        if x.abs() > m.abs() {
                            x
                        } else {
                            m
                        }
                    },
                );
            return Err(TrackError::OutOfBounds { index, value });
        }
        if !k.rot.is_finite() {
            return Err(TrackError::NonFinite {
                index,
                field: "rotation",
            });
        }
        let length = k.rot.length();
        if (length - 1.0).abs() > UNIT_QUAT_TOLERANCE {
            return Err(TrackError::NotUnit { index, length });
        }
        // Renormalise only what is not already unit, so that rebuilding a track from
        // its own keys (every edit does) keeps untouched keys bit-identical.
        if (length - 1.0).abs() > 4.0 * f64::EPSILON {
            k.rot /= length;
        }
        prev = k.t;
    }
    Ok(())
}

/// The PCHIP slope of the position at key `k`, all three axes.
/// Every key's slope, each gap and secant computed once (the same arithmetic as
/// [`slope_at`], so a full rebuild and an incremental one agree bit for bit).
fn all_slopes(keys: &[Key]) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(keys.len());
    // `Track::new` has validated the keys.
    let _ = fill_slopes(keys, &mut out);
    out
}

/// Checks the time `t` of key `index`; `prev` is the previous key's (`-inf` for the first).
fn check_time(index: usize, t: f64, prev: f64) -> Result<(), TrackError> {
    if !t.is_finite() {
        return Err(TrackError::NonFinite { index, field: "t" });
    }
    if t.abs() > TIME_BOUND {
        return Err(TrackError::TimeOutOfBounds { index, t });
    }
    if t <= prev {
        return Err(TrackError::NotIncreasing { index, t, prev });
    }
    if t - prev < MIN_KEY_GAP {
        return Err(TrackError::TooClose {
            index,
            gap: t - prev,
        });
    }
    Ok(())
}

/// The error of the first key at or after gap `bad` (see [`fill_slopes`]) whose time is
/// refused by [`check_time`].
fn time_error(keys: &[Key], bad: usize) -> TrackError {
    for index in bad.saturating_sub(1)..keys.len() {
        let prev = if index > 0 {
            keys[index - 1].t
        } else {
            f64::NEG_INFINITY
        };
        if let Err(e) = check_time(index, keys[index].t, prev) {
            return e;
        }
    }
    TrackError::NonFinite {
        index: bad,
        field: "t",
    }
}

/// [`all_slopes`] into `out`, reusing its memory. Returns the index of the first key whose
/// time [`check_time`] refuses (out of order, too close, out of bounds or not finite), if any;
/// `out` is then incomplete.
fn fill_slopes(keys: &[Key], out: &mut Vec<DVec3>) -> Option<usize> {
    out.clear();
    let n = keys.len();
    let time_ok = |i: usize| {
        let prev = if i > 0 {
            keys[i - 1].t
        } else {
            f64::NEG_INFINITY
        };
        check_time(i, keys[i].t, prev).is_ok()
    };
    if let Some(i) = (0..n.min(3)).find(|&i| !time_ok(i)) {
        return Some(i);
    }
    if n < 3 {
        out.extend((0..n).map(|k| slope_at(keys, k)));
        return None;
    }
    let secant = |i: usize| {
        let h = keys[i + 1].t - keys[i].t;
        let inv = 1.0 / h;
        let (a, b) = (keys[i].pos, keys[i + 1].pos);
        let m = |d: f64| pchip::secant(d, inv);
        (h, DVec3::new(m(b.x - a.x), m(b.y - a.y), m(b.z - a.z)))
    };
    out.reserve(n);
    out.push(slope_at(keys, 0));
    let (mut h0, mut m0) = secant(0);
    for k in 1..n - 1 {
        let (h1, m1) = secant(k);
        if !(h1 >= MIN_KEY_GAP && keys[k + 1].t.abs() <= TIME_BOUND) {
            return Some(k + 1);
        }
        out.push(DVec3::new(
            pchip::interior(h0, h1, m0.x, m1.x),
            pchip::interior(h0, h1, m0.y, m1.y),
            pchip::interior(h0, h1, m0.z, m1.z),
        ));
        (h0, m0) = (h1, m1);
    }
    out.push(slope_at(keys, n - 1));
    None
}

fn slope_at(keys: &[Key], k: usize) -> DVec3 {
    let n = keys.len();
    let x = |i: usize| keys[i].t;
    DVec3::new(
        pchip::slope_at(n, k, x, |i| keys[i].pos.x),
        pchip::slope_at(n, k, x, |i| keys[i].pos.y),
        pchip::slope_at(n, k, x, |i| keys[i].pos.z),
    )
}

/// How far ahead of the current interval [`TrackCursor::sample`] reads, keys.
const AHEAD: usize = 4;

/// Caches the current interval so that forward playback is amortised O(1);
/// any jump falls back to a binary search. One cursor per track being played.
#[derive(Clone, Copy, Debug, Default)]
pub struct TrackCursor {
    index: usize,
}

impl TrackCursor {
    /// Number of neighbouring intervals tried before a binary search.
    const LINEAR_STEPS: usize = 4;

    /// Same result as [`Track::sample`].
    #[inline(always)]
    pub fn sample(&mut self, track: &Track, t: f64) -> (DVec3, DQuat) {
        self.seek(track, t);
        track.touch_ahead(self.index);
        track.sample_in(self.index, t)
    }

    /// Moves the cursor to the interval containing `t` and returns its first key index.
    #[inline]
    pub fn seek(&mut self, track: &Track, t: f64) -> usize {
        let keys = track.keys();
        let n = keys.len();
        let mut i = self.index.min(n - 1);
        if keys[i].t <= t {
            let mut steps = 0;
            while i + 1 < n && keys[i + 1].t <= t && steps < Self::LINEAR_STEPS {
                i += 1;
                steps += 1;
            }
            if i + 1 < n && keys[i + 1].t <= t {
                i = track.interval(t);
            }
        } else {
            i = track.interval(t);
        }
        self.index = i;
        i
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wiggly(n: usize) -> Vec<Key> {
        (0..n)
            .map(|i| {
                let t = i as f64 * 0.1 + (i as f64 * 1.7).sin().abs() * 0.05;
                let p = DVec3::new((t * 3.0).sin(), (t * 1.3).cos() * t, (i % 3) as f64);
                Key::new(t, p, DQuat::IDENTITY)
            })
            .collect()
    }

    #[test]
    fn the_one_pass_slopes_equal_the_per_key_slopes_bit_for_bit() {
        for n in [1, 2, 3, 4, 7, 50] {
            let keys = wiggly(n);
            let each: Vec<DVec3> = (0..n).map(|k| slope_at(&keys, k)).collect();
            assert_eq!(all_slopes(&keys), each, "n = {n}");
        }
    }

    #[test]
    fn editing_times_checks_the_order_and_matches_a_rebuild() {
        let track = Track::new(wiggly(20)).unwrap();
        let scaled = track
            .clone()
            .edit_times(|keys| keys.iter_mut().for_each(|k| k.t *= 2.0))
            .unwrap();
        assert_eq!(scaled, Track::new(scaled.keys().to_vec()).unwrap());
        let err = track
            .clone()
            .edit_times(|keys| keys[5].t = keys[4].t)
            .unwrap_err();
        assert_eq!(err.index(), Some(5));
        let err = track
            .clone()
            .edit_times(|keys| keys[0].t = f64::NAN)
            .unwrap_err();
        assert!(matches!(err, TrackError::NonFinite { index: 0, .. }));
        let err = track
            .clone()
            .edit_times(|keys| keys[10].t = f64::INFINITY)
            .unwrap_err();
        assert!(
            matches!(err, TrackError::NonFinite { index: 10, .. }),
            "{err:?}"
        );
        let err = track
            .edit_times(|keys| keys[19].t = keys[18].t - 1.0)
            .unwrap_err();
        assert!(
            matches!(err, TrackError::NotIncreasing { index: 19, .. }),
            "{err:?}"
        );
    }

    fn k(t: f64, x: f64) -> Key {
        Key::new(t, DVec3::new(x, 0.0, 0.0), DQuat::IDENTITY)
    }

    #[test]
    fn rejects_each_kind_of_bad_key() {
        assert_eq!(Track::new(vec![]), Err(TrackError::Empty));
        let e = Track::new(vec![k(0.0, 0.0), k(0.0, 1.0)]).unwrap_err();
        assert!(matches!(e, TrackError::NotIncreasing { index: 1, .. }));
        let e = Track::new(vec![k(0.0, 0.0), k(f64::NAN, 1.0)]).unwrap_err();
        assert_eq!(
            e,
            TrackError::NonFinite {
                index: 1,
                field: "t"
            }
        );
        let e = Track::new(vec![k(0.0, f64::INFINITY)]).unwrap_err();
        assert_eq!(
            e,
            TrackError::NonFinite {
                index: 0,
                field: "position"
            }
        );
        assert!(Track::new(vec![k(0.0, -POSITION_BOUND)]).is_ok());
        let e = Track::new(vec![k(0.0, 1.0), k(1.0, -1e308)]).unwrap_err();
        assert_eq!(
            e,
            TrackError::OutOfBounds {
                index: 1,
                value: -1e308
            }
        );
        let e = Track::new(vec![k(0.0, 0.0), k(1e308, 1.0)]).unwrap_err();
        assert_eq!(e, TrackError::TimeOutOfBounds { index: 1, t: 1e308 });
        assert!(e.to_string().contains("1e308 s"), "{e}");
        let e = Track::new(vec![k(0.0, 0.0), k(1e-300, 1.0)]).unwrap_err();
        assert!(matches!(e, TrackError::TooClose { index: 1, .. }), "{e:?}");
        // Rounding noise between keys is fine, and the slopes across it stay finite.
        let near = Track::new(vec![
            k(0.0, -1e4),
            k(1.1, 1e4),
            k(1.1 + 2e-16, -1e4),
            k(1e9, 1e4),
        ])
        .expect("near keys");
        for t in [0.5, 1.1 + 1e-16, 2.0, 5e8] {
            let p = near.position(t).x;
            assert!(p.abs() <= POSITION_BOUND, "t {t}: {p}");
        }
        assert!(Track::new(vec![k(-TIME_BOUND, 0.0), k(TIME_BOUND, 1.0)]).is_ok());
        let bad = Key::new(0.0, DVec3::ZERO, DQuat::from_xyzw(0.0, 0.0, 0.0, 2.0));
        assert!(matches!(
            Track::new(vec![bad]),
            Err(TrackError::NotUnit { index: 0, .. })
        ));
    }

    #[test]
    fn one_key_is_constant_two_keys_are_linear_and_ends_hold() {
        let one = Track::new(vec![k(1.0, 3.0)]).unwrap();
        assert_eq!(one.position(-5.0).x, 3.0);
        assert_eq!(one.position(9.0).x, 3.0);
        let two = Track::new(vec![k(0.0, 0.0), k(2.0, 4.0)]).unwrap();
        assert!((two.position(0.5).x - 1.0).abs() < 1e-6);
        assert_eq!(two.position(-1.0).x, 0.0);
        assert_eq!(two.position(3.0).x, 4.0);
    }

    #[test]
    fn incremental_edits_equal_a_rebuild_and_the_slerp_is_glams() {
        let spun: Vec<Key> = wiggly(30)
            .into_iter()
            .enumerate()
            .map(|(i, k)| Key {
                rot: DQuat::from_rotation_y(i as f64 * 0.7) * DQuat::from_rotation_x(i as f64),
                ..k
            })
            .collect();
        let track = Track::new(spun.clone()).unwrap();
        for (start, remove) in [(0, 0), (0, 3), (12, 2), (12, 0), (28, 2), (29, 1), (30, 0)] {
            let before = if start > 0 { spun[start - 1].t } else { -1.0 };
            let after = spun.get(start + remove).map_or(before + 2.0, |k| k.t);
            let t = (before + after) / 2.0;
            let new = [Key::new(t, DVec3::ONE, DQuat::from_rotation_z(2.0))];
            let spliced = track.splice_keys(start, remove, &new).unwrap();
            assert_eq!(spliced, Track::new(spliced.keys().to_vec()).unwrap());
        }
        let removed = track.splice_keys(10, 3, &[]).unwrap();
        assert_eq!(removed, Track::new(removed.keys().to_vec()).unwrap());
        let edited = track
            .clone()
            .edit_keys(std::slice::from_ref(&(5..7)), |k| {
                k[6].rot = DQuat::from_rotation_x(-1.0)
            })
            .unwrap();
        assert_eq!(edited, Track::new(edited.keys().to_vec()).unwrap());
        for i in 0..300 {
            let t = i as f64 * 0.011;
            let j = track.interval(t).min(28);
            let (a, b) = (spun[j], spun[j + 1]);
            let s = ((t - a.t) / (b.t - a.t)).clamp(0.0, 1.0);
            let want = a.rot.slerp(b.rot, s);
            let got = track.sample(t).1;
            assert!(
                (got - want).length().min((got + want).length()) < 1e-14,
                "t {t}"
            );
        }
    }

    #[test]
    fn rotations_take_the_shorter_arc() {
        let a = DQuat::from_rotation_y(0.1);
        // The same orientation as rotation_y(-0.1), with the opposite sign.
        let b = -DQuat::from_rotation_y(-0.1);
        let t = Track::new(vec![
            Key::new(0.0, DVec3::ZERO, a),
            Key::new(1.0, DVec3::ZERO, b),
        ])
        .unwrap();
        let (_, mid) = t.sample(0.5);
        assert!(mid.angle_between(DQuat::IDENTITY) < 1e-9, "{mid:?}");
    }

    #[test]
    fn cursor_agrees_with_random_access_forwards_and_backwards() {
        let keys: Vec<Key> = (0..50)
            .map(|i| k(i as f64 * 0.1, ((i * 7) % 5) as f64))
            .collect();
        let t = Track::new(keys).unwrap();
        let mut c = t.cursor();
        for step in 0..300 {
            let time = -0.2 + step as f64 * 0.0187;
            assert_eq!(c.sample(&t, time), t.sample(time));
        }
        for time in [4.0, 0.3, 2.2, -1.0, 10.0, 1.0] {
            assert_eq!(c.sample(&t, time), t.sample(time));
        }
    }
}
