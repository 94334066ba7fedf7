//! Key edits of the dopesheet: move selected keys in time (clamped so times stay strictly
//! increasing) and delete them (a track keeps at least one key). Pure; slopes are updated
//! only next to the keys that changed.

use super::{Track, TrackError};

/// The smallest gap (seconds) a moved key keeps from its unmoved neighbours.
pub const MIN_GAP: f64 = 1e-3;

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum KeyEditError {
    #[error("no keys are selected")]
    Nothing,
    #[error("key {index} does not exist (the track has {len} keys)")]
    Missing { index: usize, len: usize },
    #[error("a track keeps at least one key: {0} of {0} keys were to be deleted")]
    All(usize),
    #[error("{0}")]
    Track(#[from] TrackError),
}

/// Sorted, unique, in range.
fn checked(track: &Track, indices: &[usize]) -> Result<Vec<usize>, KeyEditError> {
    let mut v = indices.to_vec();
    v.sort_unstable();
    v.dedup();
    if v.is_empty() {
        return Err(KeyEditError::Nothing);
    }
    let len = track.len();
    if let Some(&index) = v.iter().find(|&&i| i >= len) {
        return Err(KeyEditError::Missing { index, len });
    }
    Ok(v)
}

/// How far (`dt`, seconds, either sign) the keys at `indices` of `track` can move together:
/// `dt` itself, or less so that every moved key stays [`MIN_GAP`] from the unmoved keys
/// around it and no time goes below 0 (the timeline's start).
pub fn clamp_move(track: &Track, indices: &[usize], dt: f64) -> Result<f64, KeyEditError> {
    let idx = checked(track, indices)?;
    if !dt.is_finite() {
        return Ok(0.0);
    }
    let keys = track.keys();
    let selected = |i: usize| idx.binary_search(&i).is_ok();
    let mut dt = dt;
    for &i in &idx {
        let t = keys[i].t;
        if dt > 0.0 {
            if let Some(next) = keys.get(i + 1).filter(|_| !selected(i + 1)) {
                dt = dt.min((next.t - t - MIN_GAP).max(0.0));
            }
        } else if dt < 0.0 {
            let floor = match i.checked_sub(1).filter(|&p| !selected(p)) {
                Some(p) => keys[p].t + MIN_GAP,
                None if i == 0 || selected(i - 1) => 0.0f64.min(t),
                None => 0.0,
            };
            dt = dt.max((floor - t).min(0.0));
        }
    }
    Ok(dt)
}

/// The keys at `indices` moved by `dt` seconds (clamped by [`clamp_move`]); returns the
/// track and the move applied. Positions and rotations are unchanged, every other key is
/// bit-identical, and only the slopes next to moved keys are recomputed.
pub fn move_keys(track: &Track, indices: &[usize], dt: f64) -> Result<(Track, f64), KeyEditError> {
    let idx = checked(track, indices)?;
    let dt = clamp_move(track, &idx, dt)?;
    // Runs of consecutive selected keys: the ranges whose slopes change.
    let mut runs: Vec<std::ops::Range<usize>> = Vec::new();
    for &i in &idx {
        match runs.last_mut() {
            Some(r) if r.end == i => r.end = i + 1,
            _ => runs.push(i..i + 1),
        }
    }
    let moved = track.clone().edit_keys(&runs, |keys| {
        for &i in &idx {
            keys[i].t += dt;
        }
    })?;
    Ok((moved, dt))
}

/// The track without the keys at `indices`; refuses to delete every key.
pub fn delete_keys(track: &Track, indices: &[usize]) -> Result<Track, KeyEditError> {
    let idx = checked(track, indices)?;
    if idx.len() >= track.len() {
        return Err(KeyEditError::All(track.len()));
    }
    Ok(track.without_keys(&idx)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::Key;
    use glam::{DQuat, DVec3};

    fn track(ts: &[f64]) -> Track {
        Track::new(
            ts.iter()
                .map(|&t| Key::new(t, DVec3::new(t.sin(), t * t, -t), DQuat::IDENTITY))
                .collect(),
        )
        .expect("keys")
    }

    #[test]
    fn moves_are_clamped_by_the_unmoved_neighbours_and_the_start() {
        let t = track(&[0.0, 1.0, 2.0, 3.0, 4.0]);
        assert_eq!(clamp_move(&t, &[1, 2], 0.5), Ok(0.5));
        assert!((clamp_move(&t, &[1, 2], 5.0).unwrap() - (1.0 - MIN_GAP)).abs() < 1e-12);
        assert!((clamp_move(&t, &[1, 2], -5.0).unwrap() + (1.0 - MIN_GAP)).abs() < 1e-12);
        // The first key stops at 0; the whole track moves freely to the right.
        assert_eq!(clamp_move(&t, &[0, 1], -1.0), Ok(0.0));
        assert_eq!(clamp_move(&t, &[0, 1, 2, 3, 4], 7.0), Ok(7.0));
        assert_eq!(
            clamp_move(&t, &[9], 1.0),
            Err(KeyEditError::Missing { index: 9, len: 5 })
        );
        assert_eq!(clamp_move(&t, &[], 1.0), Err(KeyEditError::Nothing));
    }

    #[test]
    fn moving_keeps_other_keys_and_matches_a_rebuild() {
        let t = track(&[0.0, 0.4, 1.0, 1.3, 2.0, 2.2, 3.0]);
        let (m, dt) = move_keys(&t, &[2, 3, 5], 0.1).expect("move");
        assert_eq!(dt, 0.1);
        for (i, (a, b)) in t.keys().iter().zip(m.keys()).enumerate() {
            if [2, 3, 5].contains(&i) {
                assert_eq!((b.t, b.pos, b.rot), (a.t + 0.1, a.pos, a.rot));
            } else {
                assert_eq!(a, b, "key {i} untouched");
            }
        }
        // The incremental slopes are the ones a full rebuild computes.
        let rebuilt = Track::new(m.keys().to_vec()).expect("rebuild");
        for i in 0..m.len() {
            assert_eq!(m.slope(i), rebuilt.slope(i), "slope {i}");
        }
    }

    #[test]
    fn deleting_keeps_one_key_and_matches_a_rebuild() {
        let t = track(&[0.0, 0.5, 1.0, 1.5, 2.0, 2.5]);
        let d = delete_keys(&t, &[4, 1, 2]).expect("delete");
        let times: Vec<f64> = d.keys().iter().map(|k| k.t).collect();
        assert_eq!(times, vec![0.0, 1.5, 2.5]);
        let rebuilt = Track::new(d.keys().to_vec()).expect("rebuild");
        for i in 0..d.len() {
            assert_eq!(d.slope(i), rebuilt.slope(i), "slope {i}");
        }
        assert_eq!(
            delete_keys(&t, &[0, 1, 2, 3, 4, 5]),
            Err(KeyEditError::All(6))
        );
        assert_eq!(delete_keys(&t, &[0, 1, 2, 3, 4]).map(|t| t.len()), Ok(1));
    }
}
