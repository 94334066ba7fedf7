//! Where a finished recording goes in the take: a new or replaced track, or an overwrite of the
//! segment (DESIGN §3.3). Shared by the editor and `airpuppet recover`, so a recovered journal
//! lands exactly where the interrupted recording would have. Must not touch: files, windows,
//! devices, clocks.

use crate::core::edit::{EditError, Segment};
use crate::core::{Effector, Key, Take, Track};

use super::document::{DocError, Document};

/// What to do with a recorded track (keys from t = 0 at the recording's start).
#[derive(Clone, Debug, PartialEq)]
pub enum Placement {
    /// Replace (or create) the whole track with these keys (already shifted to the take's time).
    Replace(Track),
    /// Overwrite the segment with the recording.
    Overwrite(Segment, Track),
}

/// Decides the placement of `recorded` (times from 0) started at playhead `start`.
/// `segment`: a segment was set (`end`: its end, `None` open). Without a segment, a recording
/// from the take's start replaces the track and one from later extends it from there (an open
/// overwrite); an effector without a track gets the recording placed at `start`.
pub fn place(
    existing: Option<&Track>,
    recorded: Track,
    start: f64,
    end: Option<f64>,
    segment: bool,
) -> Result<Placement, EditError> {
    let start = if start.is_finite() {
        start.max(0.0)
    } else {
        0.0
    };
    let seg = Segment::new(start, if segment { end } else { None })?;
    match existing {
        None => {
            let keys: Vec<Key> = recorded
                .keys()
                .iter()
                .map(|k| Key {
                    t: k.t + start,
                    ..*k
                })
                .filter(|k| seg.contains(k.t))
                .collect();
            let track = Track::new(keys).map_err(|e| EditError::Invalid(e.to_string()))?;
            Ok(Placement::Replace(track))
        }
        Some(_) if !segment && start <= 0.0 => Ok(Placement::Replace(recorded)),
        Some(_) => Ok(Placement::Overwrite(seg, recorded)),
    }
}

/// Applies a placement to a plain take's base (for recovery).
pub fn apply_to_take(take: &mut Take, e: Effector, p: Placement) -> Result<(), EditError> {
    apply_to_layer(take, None, e, p)
}

/// Applies a placement to the track of `e` in `layer` (`None`: the base) of a plain take;
/// decide it with [`place`] from `take.track_in(layer, e)`. A layer track needs a base track.
pub fn apply_to_layer(
    take: &mut Take,
    layer: Option<usize>,
    e: Effector,
    p: Placement,
) -> Result<(), EditError> {
    let track = match p {
        Placement::Replace(t) => t,
        Placement::Overwrite(seg, new) => {
            let old = take
                .track_in(layer, e)
                .ok_or_else(|| EditError::Invalid(format!("no track for {e}")))?;
            crate::core::edit::overwrite(old, seg, &new)?.0
        }
    };
    take.set_track_in(layer, e, track)
        .map_err(|err| EditError::Invalid(err.to_string()))
}

/// Applies a placement to the document's target (the selected layer, or the base), as one
/// undoable edit.
pub fn apply_to_document(doc: &mut Document, e: Effector, p: Placement) -> Result<(), DocError> {
    match p {
        Placement::Replace(t) => doc.set_track(e, t),
        Placement::Overwrite(seg, new) => doc.overwrite(e, seg, &new).map(|_| ()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DQuat, DVec3};

    fn track(ts: &[f64]) -> Track {
        Track::new(
            ts.iter()
                .map(|&t| Key::new(t, DVec3::splat(t), DQuat::IDENTITY))
                .collect(),
        )
        .expect("keys")
    }

    #[test]
    fn placements() {
        let rec = track(&[0.0, 0.5, 1.0]);
        match place(None, rec.clone(), 2.0, None, false).expect("place") {
            Placement::Replace(t) => assert_eq!(t.keys()[0].t, 2.0),
            p => panic!("{p:?}"),
        }
        let old = track(&[0.0, 1.0, 2.0, 3.0]);
        assert_eq!(
            place(Some(&old), rec.clone(), 0.0, None, false).expect("place"),
            Placement::Replace(rec.clone())
        );
        match place(Some(&old), rec.clone(), 1.0, Some(1.5), true).expect("place") {
            Placement::Overwrite(s, _) => assert_eq!((s.start, s.end), (1.0, Some(1.5))),
            p => panic!("{p:?}"),
        }
        let mut take = Take::new("t");
        take.set_track(Effector::Head, old);
        let p = place(take.track(Effector::Head), rec, 1.0, None, false).expect("place");
        apply_to_take(&mut take, Effector::Head, p).expect("apply");
        assert_eq!(take.track(Effector::Head).map(|t| t.end_time()), Some(2.0));
    }
}
