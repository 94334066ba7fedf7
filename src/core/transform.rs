//! Trajectory transforms (DESIGN §3.5): speed, translate, rotate-xoy, scale and the sagittal
//! mirror, over a time range of one track. Pure; each returns a new validated track.

use glam::{DQuat, DVec3};

use super::{Key, Track, TrackError};

/// The keys a transform touches: `t` in `[start, end]`; `end: None` runs to the end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    pub start: f64,
    pub end: Option<f64>,
}

impl Range {
    /// The whole track.
    pub const ALL: Range = Range {
        start: f64::NEG_INFINITY,
        end: None,
    };

    pub fn contains(&self, t: f64) -> bool {
        t >= self.start && self.end.is_none_or(|e| t <= e)
    }
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TransformError {
    #[error("{0}")]
    Invalid(String),
    #[error("the result is not a valid track: {0}")]
    Track(#[from] TrackError),
}

/// Mean position of the keys of `tracks` inside `range` (`None` when no key is inside).
pub fn mean_position<'a>(
    tracks: impl IntoIterator<Item = &'a Track>,
    range: Range,
) -> Option<DVec3> {
    let (mut sum, mut n) = (DVec3::ZERO, 0usize);
    for track in tracks {
        for k in track.keys().iter().filter(|k| range.contains(k.t)) {
            sum += k.pos;
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64)
}

fn map_keys(track: &Track, range: Range, f: impl Fn(&Key) -> Key) -> Result<Track, TransformError> {
    let keys = track
        .keys()
        .iter()
        .map(|k| if range.contains(k.t) { f(k) } else { *k })
        .collect();
    Ok(Track::new(keys)?)
}

/// `speed k`: key times in `[s, e]` map to `s + (t - s) / k`; keys after `e` shift by
/// `(e - s) * (1/k - 1)`. An open range speeds up everything after `s`.
pub fn speed(track: &Track, range: Range, k: f64) -> Result<Track, TransformError> {
    if !(k.is_finite() && k > 0.0) {
        return Err(TransformError::Invalid(format!(
            "speed factor must be a positive number, not {k}"
        )));
    }
    let s = range.start.max(track.start_time());
    let e = range.end.unwrap_or(f64::INFINITY);
    let keys = track
        .keys()
        .iter()
        .map(|key| {
            let t = if key.t < s {
                key.t
            } else if key.t <= e {
                s + (key.t - s) / k
            } else {
                key.t + (e - s) * (1.0 / k - 1.0)
            };
            Key { t, ..*key }
        })
        .collect();
    Ok(Track::new(keys)?)
}

/// `translate d`: positions in range += `d`.
pub fn translate(track: &Track, range: Range, d: DVec3) -> Result<Track, TransformError> {
    map_keys(track, range, |k| Key {
        pos: k.pos + d,
        ..*k
    })
}

/// `rotate-xoy deg`: rotates positions about the axis parallel to Z through `pivot`, and
/// pre-multiplies rotations by the same rotation.
pub fn rotate_xoy(
    track: &Track,
    range: Range,
    degrees: f64,
    pivot: DVec3,
) -> Result<Track, TransformError> {
    let r = DQuat::from_rotation_z(degrees.to_radians());
    map_keys(track, range, |k| Key {
        pos: pivot + r * (k.pos - pivot),
        rot: (r * k.rot).normalize(),
        ..*k
    })
}

/// `scale k`: positions = pivot + k (p - pivot) (extend k > 1, compress k < 1).
pub fn scale(track: &Track, range: Range, k: f64, pivot: DVec3) -> Result<Track, TransformError> {
    if !(k.is_finite() && k > 0.0) {
        return Err(TransformError::Invalid(format!(
            "scale factor must be a positive number, not {k}"
        )));
    }
    map_keys(track, range, |key| Key {
        pos: pivot + (key.pos - pivot) * k,
        ..*key
    })
}

/// Reflection in the character's sagittal plane (x = 0 at rest) of one key:
/// `(x, y, z) -> (-x, y, z)`, quaternion `(x, y, z, w) -> (x, -y, -z, w)`.
pub fn mirror_key(k: &Key) -> Key {
    Key {
        t: k.t,
        pos: DVec3::new(-k.pos.x, k.pos.y, k.pos.z),
        rot: DQuat::from_xyzw(k.rot.x, -k.rot.y, -k.rot.z, k.rot.w),
    }
}

/// The whole track reflected in the sagittal plane (to be set on the opposite effector).
pub fn mirror(track: &Track) -> Track {
    // A reflection keeps times, finiteness and unit length: the result is valid.
    let keys: Vec<Key> = track.keys().iter().map(mirror_key).collect();
    Track::new(keys).unwrap_or_else(|_| track.clone())
}

/// Several transforms applied together to one or more tracks, in a fixed order: speed (times),
/// then scale, rotate-xoy and translate (positions) over the range as the speed change left it.
/// One pivot serves every track: the given one, or the mean position of all their keys in range
/// (so `all` turns or scales the whole body about one point, keeping the limbs together).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    pub range: Range,
    pub speed: Option<f64>,
    pub scale: Option<f64>,
    pub rotate_xoy: Option<f64>,
    pub translate: Option<DVec3>,
    pub pivot: Option<DVec3>,
}

/// Applies `plan` to each track; results are in the order of `tracks`.
pub fn apply_plan(tracks: &[&Track], plan: &Plan) -> Result<Vec<Track>, TransformError> {
    let mut out: Vec<Track> = tracks.iter().map(|t| (*t).clone()).collect();
    let mut range = plan.range;
    if let Some(k) = plan.speed {
        for t in out.iter_mut() {
            *t = speed(t, plan.range, k)?;
        }
        if let (Some(e), true) = (plan.range.end, plan.range.start.is_finite()) {
            range.end = Some(plan.range.start + (e - plan.range.start) / k);
        }
    }
    if plan.scale.is_some() || plan.rotate_xoy.is_some() {
        let pivot = match plan.pivot {
            Some(p) => p,
            None => mean_position(out.iter(), range)
                .ok_or_else(|| TransformError::Invalid("no key lies inside the range".into()))?,
        };
        for t in out.iter_mut() {
            if let Some(k) = plan.scale {
                *t = scale(t, range, k, pivot)?;
            }
            if let Some(deg) = plan.rotate_xoy {
                *t = rotate_xoy(t, range, deg, pivot)?;
            }
        }
    }
    if let Some(d) = plan.translate {
        for t in out.iter_mut() {
            *t = translate(t, range, d)?;
        }
    }
    Ok(out)
}
