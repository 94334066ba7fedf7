//! Foot contact cleanup (DESIGN §3.10): contacts found on 120 Hz samples of the foot tracks,
//! the foot pinned in each (no sliding, never below the ground), the correction faded in and
//! out, the changed spans re-keyed and reduced. Acts on base tracks it is given; owns no take,
//! layers, files or marks on screen (the editor draws the [`Contact`]s it returns). Pure.

use glam::{DQuat, DVec3};

use super::pchip::smoothstep;
use super::reduce::{reduce, Reduction};
use super::{Effector, Key, Take, Track, TrackError};

/// Rate of the samples contacts are found on and changed spans are re-keyed at (Hz).
pub const SAMPLE_RATE: f64 = 120.0;
/// Default speed threshold V (m/s): slower samples may be planted.
pub const DEFAULT_SPEED: f64 = 0.15;
/// Default height H (m) above the ground below which a sample may be planted.
pub const DEFAULT_HEIGHT: f64 = 0.04;
/// Default minimum contact D (s), first to last planted sample.
pub const DEFAULT_MIN_CONTACT: f64 = 0.1;
/// Default blend B (s): the correction fades over this long on each side of a contact.
pub const DEFAULT_BLEND: f64 = 0.15;
/// The reduction of re-keyed spans: 0.5 mm and 0.1 degree.
pub const REKEY_REDUCTION: Reduction = Reduction::Bounded {
    eps: 0.0005,
    eps_rot_deg: 0.1,
};
/// Most samples one foot may need (about 116 hours at 120 Hz), so that a track with absurd
/// times is refused instead of exhausting memory.
pub const MAX_SAMPLES: f64 = 50_000_000.0;
/// Slack (in samples) when a time is turned into a sample index, against rounding.
const GRID_SLACK: f64 = 1e-6;

/// The feet, in the order they are cleaned.
pub const FEET: [Effector; 2] = [Effector::LeftFoot, Effector::RightFoot];

/// The settings of a cleanup. Distances in metres, times in seconds.
#[derive(Clone, Debug, PartialEq)]
pub struct CleanupParams {
    /// Ground height G; `None`: the lowest y of both foot tracks' keys.
    pub ground: Option<f64>,
    /// Speed threshold V (m/s).
    pub speed: f64,
    /// Height H above the ground.
    pub height: f64,
    /// Minimum contact duration D.
    pub min_contact: f64,
    /// Blend B on each side of a contact.
    pub blend: f64,
    /// Only contacts found on samples in `[start, end]` are cleaned (`end: None`: to the end of
    /// the take); their fades may reach B beyond it. `None`: the whole take.
    pub range: Option<(f64, Option<f64>)>,
}

impl Default for CleanupParams {
    fn default() -> Self {
        CleanupParams {
            ground: None,
            speed: DEFAULT_SPEED,
            height: DEFAULT_HEIGHT,
            min_contact: DEFAULT_MIN_CONTACT,
            blend: DEFAULT_BLEND,
            range: None,
        }
    }
}

/// A foot contact: the foot is planted from `start` to `end` (times of its first and last
/// planted samples) at `position` with `rotation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    pub foot: Effector,
    pub start: f64,
    pub end: f64,
    /// Where the foot is pinned: the mean of the contact's samples, y at least the ground.
    pub position: DVec3,
    /// The rotation at the contact's middle sample.
    pub rotation: DQuat,
}

/// What a cleanup made.
#[derive(Clone, Debug, PartialEq)]
pub struct Cleanup {
    /// The ground height used.
    pub ground: f64,
    /// The foot tracks that changed (the others are as they were).
    pub feet: Vec<(Effector, Track)>,
    /// Every contact found, in time order (both feet).
    pub contacts: Vec<Contact>,
}

impl Cleanup {
    /// Puts the cleaned foot tracks into `take` (its base tracks).
    pub fn apply_to(&self, take: &mut Take) {
        for (e, track) in &self.feet {
            take.set_track(*e, track.clone());
        }
    }
}

/// Why a cleanup cannot be made. `field` names the parameter at fault.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CleanupError {
    #[error("{field}: {reason}")]
    Invalid { field: &'static str, reason: String },
    #[error("the take has no left_foot or right_foot track")]
    NoFeet,
    #[error("{foot}: the cleaned track is not valid: {error}")]
    Track { foot: Effector, error: TrackError },
}

fn invalid(field: &'static str, reason: String) -> CleanupError {
    CleanupError::Invalid { field, reason }
}

fn check_params(p: &CleanupParams, duration: f64) -> Result<(), CleanupError> {
    if let Some(g) = p.ground {
        if !g.is_finite() {
            return Err(invalid("ground", format!("{g} is not a finite number")));
        }
    }
    for (field, v, unit) in [
        ("speed", p.speed, "m/s"),
        ("height", p.height, "m"),
        ("min-contact", p.min_contact, "s"),
        ("blend", p.blend, "s"),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid(
                field,
                format!("{v} is not a non-negative number of {unit}"),
            ));
        }
    }
    if let Some((s, e)) = p.range {
        let e_shown = e.map_or("the end".to_string(), |e| format!("{e} s"));
        let outside = || {
            invalid(
                "range",
                format!("{s} s .. {e_shown} is outside the take (0 .. {duration} s)"),
            )
        };
        if !s.is_finite() || e.is_some_and(|e| !e.is_finite()) {
            return Err(invalid("range", "bounds must be finite numbers".into()));
        }
        if e.is_some_and(|e| e <= s) {
            return Err(invalid(
                "range",
                format!("end {e_shown} is not after start {s} s"),
            ));
        }
        let tol = super::drag::KEY_TIME_TOLERANCE;
        if s < -tol || s > duration + tol || e.is_some_and(|e| e > duration + tol) {
            return Err(outside());
        }
    }
    Ok(())
}

/// The layers (indices, bottom up) that play with a track on one of `effectors`: what an edit
/// of those base tracks (cleanup, cycle) would leave still altering the motion. The command
/// line refuses them unless told to flatten them; the editor offers to flatten them first.
pub fn playing_layers_on(take: &Take, effectors: &[Effector]) -> Vec<usize> {
    (0..take.layers().len())
        .filter(|&i| take.is_active(i))
        .filter(|&i| {
            effectors
                .iter()
                .any(|&e| take.layers()[i].track(e).is_some())
        })
        .collect()
}

/// The layers in the way of a cleanup: those that play on a foot.
pub fn layers_in_the_way(take: &Take) -> Vec<usize> {
    playing_layers_on(take, &FEET)
}

/// Cleans the foot contacts of `take`'s `left_foot` and `right_foot` tracks (those it has).
pub fn cleanup(take: &Take, p: &CleanupParams) -> Result<Cleanup, CleanupError> {
    let feet: Vec<(Effector, &Track)> = FEET
        .iter()
        .filter_map(|&e| take.track(e).map(|t| (e, t)))
        .collect();
    if feet.is_empty() {
        return Err(CleanupError::NoFeet);
    }
    check_params(p, take.duration())?;
    let ground = p.ground.unwrap_or_else(|| {
        feet.iter()
            .flat_map(|(_, t)| t.keys().iter().map(|k| k.pos.y))
            .fold(f64::INFINITY, f64::min)
    });
    let mut out = Cleanup {
        ground,
        feet: Vec::new(),
        contacts: Vec::new(),
    };
    for (foot, track) in feet {
        let grid = Grid::of(track)?;
        let contacts = detect(track, &grid, foot, ground, p);
        let cleaned = clean(track, &grid, &contacts, ground, p)
            .map_err(|error| CleanupError::Track { foot, error })?;
        if let Some(t) = cleaned {
            out.feet.push((foot, t));
        }
        out.contacts.extend(contacts);
    }
    out.contacts.sort_by(|a, b| a.start.total_cmp(&b.start));
    Ok(out)
}

/// The 120 Hz sample times of a track: `t0 + i / 120` for `i` in `0..count`.
#[derive(Clone, Copy, Debug)]
struct Grid {
    t0: f64,
    count: usize,
}

impl Grid {
    fn of(track: &Track) -> Result<Grid, CleanupError> {
        let (t0, t1) = (track.start_time(), track.end_time());
        let n = ((t1 - t0) * SAMPLE_RATE + GRID_SLACK).floor();
        if n.is_nan() || n >= MAX_SAMPLES {
            return Err(invalid(
                "range",
                format!(
                    "a foot track spans {} s; at {SAMPLE_RATE} Hz that is more than {MAX_SAMPLES} samples",
                    t1 - t0
                ),
            ));
        }
        Ok(Grid {
            t0,
            count: n as usize + 1,
        })
    }

    fn time(&self, i: usize) -> f64 {
        self.t0 + i as f64 / SAMPLE_RATE
    }

    /// The first sample at or after `t` (clamped to the grid).
    fn at_or_after(&self, t: f64) -> usize {
        let i = ((t - self.t0) * SAMPLE_RATE - GRID_SLACK).ceil().max(0.0);
        (i as usize).min(self.count - 1)
    }

    /// The last sample at or before `t` (clamped to the grid).
    fn at_or_before(&self, t: f64) -> usize {
        let i = ((t - self.t0) * SAMPLE_RATE + GRID_SLACK).floor().max(0.0);
        (i as usize).min(self.count - 1)
    }
}

/// The contacts of one foot (step 1 of §3.10), with their pinned position and rotation.
fn detect(
    track: &Track,
    grid: &Grid,
    foot: Effector,
    ground: f64,
    p: &CleanupParams,
) -> Vec<Contact> {
    let (first, last) = match p.range {
        Some((s, e)) => (
            grid.at_or_after(s),
            e.map_or(grid.count - 1, |e| grid.at_or_before(e)),
        ),
        None => (0, grid.count - 1),
    };
    if first > last || grid.count < 2 {
        return Vec::new();
    }
    // Positions from one sample before the range to one after, for the central differences.
    let lo = first.saturating_sub(1);
    let hi = (last + 1).min(grid.count - 1);
    let mut cursor = track.cursor();
    let pos: Vec<DVec3> = (lo..=hi)
        .map(|i| cursor.sample(track, grid.time(i)).0)
        .collect();
    let at = |i: usize| pos[i - lo];
    let planted = |i: usize| {
        let (a, b, dt) = match (i == 0, i + 1 == grid.count) {
            (true, _) => (at(i), at(i + 1), 1.0),
            (_, true) => (at(i - 1), at(i), 1.0),
            _ => (at(i - 1), at(i + 1), 2.0),
        };
        let speed = (b - a).length() / (dt / SAMPLE_RATE);
        speed < p.speed && at(i).y - ground < p.height
    };
    let mut contacts = Vec::new();
    let mut run: Option<usize> = None;
    for i in first..=last + 1 {
        let on = i <= last && planted(i);
        match (on, run) {
            (true, None) => run = Some(i),
            (false, Some(a)) => {
                let b = i - 1;
                let (ta, tb) = (grid.time(a), grid.time(b));
                if tb - ta >= p.min_contact - GRID_SLACK / SAMPLE_RATE {
                    let sum: DVec3 = (a..=b).map(at).sum();
                    let mut position = sum / (b - a + 1) as f64;
                    position.y = position.y.max(ground);
                    let rotation = track.sample(grid.time((a + b) / 2)).1;
                    contacts.push(Contact {
                        foot,
                        start: ta,
                        end: tb,
                        position,
                        rotation,
                    });
                }
                run = None;
            }
            _ => {}
        }
    }
    contacts
}

/// The corrected pose at `t` (step 2): pinned inside a contact, blended towards the pin with a
/// smoothstep weight within `blend` of one, the nearer contact where two fades meet.
/// `next` is the index of the first contact that ends at or after `t`.
fn corrected(
    (p, q): (DVec3, DQuat),
    t: f64,
    contacts: &[Contact],
    next: usize,
    blend: f64,
) -> (DVec3, DQuat) {
    let after = contacts.get(next);
    if let Some(c) = after.filter(|c| c.start <= t) {
        return (c.position, c.rotation);
    }
    let before = next.checked_sub(1).map(|i| &contacts[i]);
    let gap_before = before.map_or(f64::INFINITY, |c| t - c.end);
    let gap_after = after.map_or(f64::INFINITY, |c| c.start - t);
    let (c, gap) = if gap_after < gap_before {
        (after, gap_after)
    } else {
        (before, gap_before)
    };
    match c {
        Some(c) if blend > 0.0 && gap < blend => {
            let w = smoothstep(1.0 - gap / blend);
            (p + (c.position - p) * w, q.slerp(c.rotation, w).normalize())
        }
        _ => (p, q),
    }
}

/// The cleaned track (steps 2 and 3), or `None` when nothing changed.
fn clean(
    track: &Track,
    grid: &Grid,
    contacts: &[Contact],
    ground: f64,
    p: &CleanupParams,
) -> Result<Option<Track>, TrackError> {
    let b = p.blend;
    // Changed spans as sample index ranges, widened to the grid and merged where they meet.
    let mut spans: Vec<(usize, usize)> = Vec::new();
    for c in contacts {
        let lo = grid.at_or_before(c.start - b);
        let hi = grid.at_or_after(c.end + b);
        match spans.last_mut() {
            Some(last) if lo <= last.1 => last.1 = last.1.max(hi),
            _ => spans.push((lo, hi)),
        }
    }
    let keys = track.keys();
    let (t_end, tol) = (track.end_time(), super::drag::KEY_TIME_TOLERANCE);
    let mut out: Vec<Key> = Vec::with_capacity(keys.len());
    let mut copied = 0;
    let mut cursor = track.cursor();
    let mut next = 0;
    let mut samples: Vec<Key> = Vec::new();
    let mut cuts: Vec<usize> = Vec::new();
    let mut pinned = contacts.iter().peekable();
    for &(lo, hi) in &spans {
        samples.clear();
        let mut times: Vec<f64> = (lo..=hi).map(|i| grid.time(i)).collect();
        // The grid may stop short of the last key: a span reaching the end ends there.
        if hi + 1 == grid.count && t_end > grid.time(hi) + tol {
            times.push(t_end);
        }
        for &t in &times {
            while next < contacts.len() && contacts[next].end < t {
                next += 1;
            }
            let (pos, rot) = corrected(cursor.sample(track, t), t, contacts, next, b);
            samples.push(Key::new(t, pos, rot));
        }
        // Each contact's first and last samples are kept, so the pin holds exactly between
        // them (two equal keys: PCHIP is flat there); the pieces between are reduced.
        cuts.clear();
        cuts.push(0);
        while let Some(c) = pinned.next_if(|c| grid.at_or_before(c.end) <= hi) {
            cuts.push(grid.at_or_after(c.start) - lo);
            cuts.push(grid.at_or_before(c.end) - lo);
        }
        cuts.push(samples.len() - 1);
        let (t_lo, t_hi) = (times[0], times[times.len() - 1]);
        let start = keys.partition_point(|k| k.t < t_lo);
        out.extend_from_slice(&keys[copied..start.max(copied)]);
        for (j, w) in cuts.windows(2).enumerate() {
            if w[1] <= w[0] && j > 0 {
                continue;
            }
            let piece = reduce(&samples[w[0]..=w[1]], REKEY_REDUCTION);
            // Consecutive pieces share their boundary sample.
            let skip = usize::from(j > 0 && out.last().map(|k| k.t) == piece.first().map(|k| k.t));
            out.extend_from_slice(&piece[skip.min(piece.len())..]);
        }
        copied = keys.partition_point(|k| k.t <= t_hi).max(copied);
    }
    out.extend_from_slice(&keys[copied..]);
    // No sample below the ground, where this cleanup acts (PCHIP never overshoots its keys).
    let (lo_t, hi_t) = match p.range {
        Some((s, e)) => (s - b, e.map_or(f64::INFINITY, |e| e + b)),
        None => (f64::NEG_INFINITY, f64::INFINITY),
    };
    let mut raised = false;
    for k in out.iter_mut() {
        if k.pos.y < ground && k.t >= lo_t && k.t <= hi_t {
            k.pos.y = ground;
            raised = true;
        }
    }
    if spans.is_empty() && !raised {
        return Ok(None);
    }
    Track::new(out).map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A foot at 120 Hz: x moves at `v(t)` m/s, y from `y(t)`.
    fn foot(seconds: f64, v: impl Fn(f64) -> f64, y: impl Fn(f64) -> f64) -> Track {
        let n = (seconds * 120.0) as usize;
        let mut x = 0.0;
        let keys = (0..=n)
            .map(|i| {
                let t = i as f64 / 120.0;
                x += v(t) / 120.0;
                Key::new(t, DVec3::new(x, y(t), 0.0), DQuat::IDENTITY)
            })
            .collect();
        Track::new(keys).unwrap()
    }

    fn take_with(e: Effector, t: Track) -> Take {
        let mut take = Take::new("t");
        take.set_track(e, t);
        take
    }

    #[test]
    fn a_slow_low_stretch_is_one_contact_and_is_pinned() {
        // Fast and high, then 0.5 s sliding at 3 cm/s on the ground, then fast and high again.
        let plant = |t: f64| (1.0..1.5).contains(&t);
        let t = foot(
            2.5,
            |t| if plant(t) { 0.03 } else { 1.0 },
            |t| if plant(t) { -0.004 } else { 0.2 },
        );
        let take = take_with(Effector::LeftFoot, t.clone());
        let p = CleanupParams {
            ground: Some(0.0),
            ..Default::default()
        };
        let out = cleanup(&take, &p).unwrap();
        assert_eq!(out.contacts.len(), 1, "{:?}", out.contacts);
        let c = out.contacts[0];
        assert!(
            (c.start - 1.0).abs() < 0.02 && (c.end - 1.49).abs() < 0.02,
            "{c:?}"
        );
        assert_eq!(c.position.y, 0.0, "pinned at the ground, not below");
        let cleaned = &out.feet[0].1;
        let first = cleaned.position(c.start);
        for i in 0..=60 {
            let s = c.start + (c.end - c.start) * i as f64 / 60.0;
            assert!(cleaned.position(s).distance(first) < 1e-4);
        }
        // Keys well away from the contact and its fades are the original keys.
        let far = |k: &&Key| k.t < c.start - 0.2 || k.t > c.end + 0.2;
        let a: Vec<&Key> = t.keys().iter().filter(far).collect();
        let b: Vec<&Key> = cleaned.keys().iter().filter(far).collect();
        assert_eq!(a, b);
    }

    #[test]
    fn short_or_high_stops_are_not_contacts() {
        let t = foot(
            2.0,
            |t| if (1.0..1.05).contains(&t) { 0.0 } else { 1.0 },
            |_| 0.0,
        );
        let take = take_with(Effector::RightFoot, t);
        let out = cleanup(&take, &CleanupParams::default()).unwrap();
        assert!(out.contacts.is_empty());
        assert!(out.feet.is_empty(), "nothing changed, nothing returned");
        let high = foot(2.0, |_| 0.0, |t| if t < 0.5 { 0.0 } else { 0.3 });
        let take = take_with(Effector::RightFoot, high);
        let out = cleanup(&take, &CleanupParams::default()).unwrap();
        assert_eq!(out.contacts.len(), 1);
        assert!(out.contacts[0].end < 0.5);
    }

    #[test]
    fn where_two_fades_meet_the_nearer_contact_wins() {
        let c = |start: f64, end: f64, x: f64| Contact {
            foot: Effector::LeftFoot,
            start,
            end,
            position: DVec3::new(x, 0.0, 0.0),
            rotation: DQuat::IDENTITY,
        };
        let cs = [c(0.0, 1.0, 1.0), c(1.2, 2.0, -1.0)];
        let orig = (DVec3::ZERO, DQuat::IDENTITY);
        // 0.05 s after the first: nearer the first, weight smoothstep(1 - 0.05 / 0.15).
        let (p, _) = corrected(orig, 1.05, &cs, 1, 0.15);
        assert!((p.x - smoothstep(1.0 - 0.05 / 0.15)).abs() < 1e-12);
        let (p, _) = corrected(orig, 1.16, &cs, 1, 0.15);
        assert!((p.x + smoothstep(1.0 - 0.04 / 0.15)).abs() < 1e-12);
        assert_eq!(corrected(orig, 1.5, &cs, 1, 0.15).0.x, -1.0);
        assert_eq!(corrected(orig, 3.0, &cs, 2, 0.15).0, DVec3::ZERO);
    }

    #[test]
    fn bad_settings_name_their_field() {
        let take = take_with(Effector::LeftFoot, foot(1.0, |_| 0.0, |_| 0.0));
        let field = |p: CleanupParams| match cleanup(&take, &p) {
            Err(CleanupError::Invalid { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let d = CleanupParams::default;
        assert_eq!(field(CleanupParams { speed: -1.0, ..d() }), "speed");
        assert_eq!(
            field(CleanupParams {
                height: f64::NAN,
                ..d()
            }),
            "height"
        );
        assert_eq!(
            field(CleanupParams {
                min_contact: -0.1,
                ..d()
            }),
            "min-contact"
        );
        assert_eq!(field(CleanupParams { blend: -0.1, ..d() }), "blend");
        let range = |s, e| CleanupParams {
            range: Some((s, e)),
            ..d()
        };
        assert_eq!(field(range(2.0, None)), "range");
        assert_eq!(field(range(0.5, Some(0.2))), "range");
        assert_eq!(field(range(0.0, Some(3.0))), "range");
        assert_eq!(
            cleanup(
                &take_with(Effector::Head, foot(1.0, |_| 0.0, |_| 0.0)),
                &d()
            ),
            Err(CleanupError::NoFeet)
        );
    }
}
