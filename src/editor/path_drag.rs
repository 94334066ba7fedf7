//! A path drag in the editing session (DESIGN §3.9): an effector's path grabbed at time T on
//! the target track (the selected layer's, else the base), moved by a displacement D while the
//! take shows it live, its falloff W changed on the way, then committed as one undoable edit or
//! cancelled bit for bit. Owns the drag's session state only; the maths is `core::drag`, the
//! pointer, the camera plane and the hand are the front ends'. Must not touch windows, the GPU,
//! files or a clock.
//!
//! The preview edits the take in place: at the press the target track is replaced by the drag's
//! editable copy ([`LiveDrag::begin`]), and every move sets only the keys that move
//! ([`LiveDrag::apply`]), so the rig and the path follow every frame for O(W) work. The take as
//! it was at the press is kept aside: it becomes the undo step at the release, or comes back on
//! a cancel.

use std::sync::Arc;

use glam::{DQuat, DVec3};

use super::document::{Document, Preview};
use super::session::Session;
use crate::core::drag::{DragSpan, LiveDrag, Profile};
use crate::core::{Effector, Track};

/// How much one wheel notch (or a quarter second of full thumbstick in VR) scales the falloff.
pub const FALLOFF_STEP: f64 = 1.25;
/// Below this falloff (seconds) a step down reaches 0, and a step up from 0 starts here.
pub const MIN_FALLOFF: f64 = 0.02;
/// The widest falloff the wheel reaches, seconds.
pub const MAX_FALLOFF: f64 = 120.0;

/// The falloff after `notches` wheel notches (positive: wider) from `w`: scaled by
/// [`FALLOFF_STEP`] per notch, so it grows as fast at 5 s as at 0.1 s; it reaches 0 (only
/// the key at T moves) under [`MIN_FALLOFF`] and stays within [`MAX_FALLOFF`]. Never NaN.
pub fn step_falloff(w: f64, notches: f64) -> f64 {
    let w = if w.is_finite() { w.max(0.0) } else { 0.0 };
    if !notches.is_finite() || notches == 0.0 {
        return w.min(MAX_FALLOFF);
    }
    let from = if w < MIN_FALLOFF && notches > 0.0 {
        MIN_FALLOFF / FALLOFF_STEP
    } else {
        w
    };
    let next = from * FALLOFF_STEP.powf(notches);
    if next < MIN_FALLOFF * 0.999 {
        0.0
    } else {
        next.min(MAX_FALLOFF)
    }
}

/// A path drag in progress.
#[derive(Debug)]
pub struct PathDrag {
    effector: Effector,
    /// The layer whose track moves (`None`: the base).
    layer: Option<usize>,
    live: LiveDrag,
    /// The displacement now, metres, scene space.
    by: DVec3,
    /// Where the picked point was at the press (the target track at T).
    origin: DVec3,
    preview: Preview,
    /// Stands in the take for a moment while the track is edited in place.
    stand_in: Arc<Track>,
    /// The document's generation at the press, before the preview.
    began_at: u64,
}

impl PathDrag {
    pub fn effector(&self) -> Effector {
        self.effector
    }

    /// The layer whose track moves (`None`: the base).
    pub fn layer(&self) -> Option<usize> {
        self.layer
    }

    /// T, seconds.
    pub fn time(&self) -> f64 {
        self.live.time()
    }

    /// W, seconds.
    pub fn falloff(&self) -> f64 {
        self.live.falloff()
    }

    pub fn profile(&self) -> Profile {
        self.live.profile()
    }

    /// The displacement now, metres.
    pub fn by(&self) -> DVec3 {
        self.by
    }

    /// The target track's point at T at the press (before the displacement).
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The time interval that moves, `[T − W, T + W]` (what the highlight shows).
    pub fn times(&self) -> (f64, f64) {
        let (t, w) = (self.time(), self.falloff());
        (t - w, t + w)
    }

    /// The document's generation at the press: the take differs from that one only in the
    /// dragged track while the drag lasts.
    pub fn began_at(&self) -> u64 {
        self.began_at
    }

    /// How many keys move.
    pub fn moved_keys(&self) -> usize {
        self.live.span().len()
    }

    /// Edits the dragged track in place in `doc`'s take (a copy only when an undo snapshot
    /// still shares it, which the drag's own copy never does).
    fn edit<R>(&self, doc: &mut Document, f: impl FnOnce(&mut Track) -> R) -> Option<R> {
        let (layer, e) = (self.layer, self.effector);
        doc.preview(|take| {
            let mut track = take.track_arc_in(layer, e)?.clone();
            take.set_track_arc_in(layer, e, self.stand_in.clone())
                .ok()?;
            let r = f(Arc::make_mut(&mut track));
            take.set_track_arc_in(layer, e, track).ok()?;
            Some(r)
        })
    }
}

impl Session {
    /// The path drag in progress.
    pub fn path_drag(&self) -> Option<&PathDrag> {
        self.path_drag.as_ref()
    }

    /// The falloff the next path drag starts with (the last one's), seconds.
    pub fn path_falloff(&self) -> f64 {
        self.path_falloff
    }

    /// Where a drag of `e`'s path at `time` would act (the hover highlight), on the target
    /// track, with the current falloff.
    pub fn path_span(&self, e: Effector, time: f64) -> Option<DragSpan> {
        let track = self.take().track_in(self.doc.target(), e)?;
        DragSpan::of(track, time, self.path_falloff).ok()
    }

    /// The drag in progress: its effector, and the times between which its curve can differ
    /// from the one at the press (the moved keys and two keys either side, whose slopes and
    /// intervals follow them).
    pub fn path_drag_window(&self) -> Option<(Effector, (f64, f64))> {
        let d = self.path_drag.as_ref()?;
        let keys = self.take().track_in(d.layer, d.effector)?.keys();
        let span = d.live.span();
        let first = keys.get(span.start.saturating_sub(2))?.t;
        let last = keys
            .get((span.end + 1).min(keys.len().saturating_sub(1)))?
            .t;
        Some((d.effector, (first, last)))
    }

    /// Grabs `e`'s path at `time` (seconds, within its keys) on the target track. Refused
    /// while recording, and where the target has no track of `e`. A drag still in progress
    /// is committed first. Returns whether the drag began.
    pub fn begin_path_drag(&mut self, e: Effector, time: f64) -> bool {
        self.commit_path_drag();
        if self.recording().is_some() {
            self.error("path drag: recording (press F to finish first)");
            return false;
        }
        let layer = self.doc.target();
        let Some(track) = self.take().track_in(layer, e) else {
            let into = self.doc.target_suffix();
            self.error(format!("path drag: no {e} track{into} to drag"));
            return false;
        };
        let (live, begun) = match LiveDrag::begin(track, time, self.path_falloff, Profile::Smooth) {
            Ok(x) => x,
            Err(err) => {
                self.error(format!("path drag {e}: {err}"));
                return false;
            }
        };
        let origin = begun.keys()[live.picked()].pos;
        let stand_in = match Track::constant(time, DVec3::ZERO, DQuat::IDENTITY) {
            Ok(t) => Arc::new(t),
            Err(err) => {
                self.error(format!("path drag {e}: {err}"));
                return false;
            }
        };
        let began_at = self.doc.generation();
        let preview = self.doc.begin_preview();
        let placed = self
            .doc
            .preview(|take| take.set_track_in(layer, e, begun).is_ok());
        if !placed {
            self.doc.cancel_preview(preview);
            self.error(format!("path drag: no {e} track to drag"));
            return false;
        }
        let drag = PathDrag {
            effector: e,
            layer,
            live,
            by: DVec3::ZERO,
            origin,
            preview,
            stand_in,
            began_at,
        };
        self.info(format!(
            "dragging {e}{} at {time:.3} s, falloff {:.2} s (wheel: falloff, Esc: cancel)",
            self.doc.target_suffix(),
            drag.falloff()
        ));
        self.path_drag = Some(drag);
        true
    }

    /// Moves the grabbed point by `by` (metres, scene space) from where it was at the press;
    /// the keys within the falloff follow. A displacement that is not finite or would carry a
    /// key out of the scene is ignored (the drag stays where it was).
    pub fn move_path_drag(&mut self, by: DVec3) {
        let Some(drag) = self.path_drag.take() else {
            return;
        };
        let moved = drag.edit(&mut self.doc, |t| drag.live.apply(t, by).is_ok());
        let by_now = if moved == Some(true) { by } else { drag.by };
        self.path_drag = Some(PathDrag { by: by_now, ..drag });
    }

    /// The wheel or thumbstick: the falloff scaled by `notches` steps ([`step_falloff`]),
    /// for the drag in progress (the moved span follows at once) and the next ones.
    pub fn step_path_falloff(&mut self, notches: f64) {
        let w = step_falloff(self.path_falloff, notches);
        self.set_path_falloff(w);
    }

    /// Sets the falloff W (seconds, `>= 0`; anything else is ignored).
    pub fn set_path_falloff(&mut self, w: f64) {
        if !(w.is_finite() && w >= 0.0) {
            return;
        }
        self.path_falloff = w.min(MAX_FALLOFF);
        let w = self.path_falloff;
        if let Some(drag) = self.path_drag.take() {
            let by = drag.by;
            let wider = drag.edit(&mut self.doc, |t| {
                let live = drag.live.with_falloff(t, w).ok()?;
                // The displacement was valid for the old span; where a wider one would carry
                // a key out of the scene, the keys stay put back and the drag restarts at 0.
                let applied = live.apply(t, by).is_ok();
                Some((live, applied))
            });
            let drag = match wider.flatten() {
                Some((live, true)) => PathDrag { live, ..drag },
                Some((live, false)) => PathDrag {
                    live,
                    by: DVec3::ZERO,
                    ..drag
                },
                None => drag,
            };
            let n = drag.moved_keys();
            self.path_drag = Some(drag);
            self.info(format!("falloff {w:.2} s ({n} keys move)"));
        } else {
            self.info(format!("falloff {w:.2} s"));
        }
    }

    /// Esc: the drag ends and the take is exactly as before the press.
    pub fn cancel_path_drag(&mut self) {
        if let Some(drag) = self.path_drag.take() {
            let e = drag.effector;
            self.doc.cancel_preview(drag.preview);
            self.info(format!("path drag of {e} cancelled"));
        }
    }

    /// The release: the drag becomes one undoable edit (none when it did not move).
    pub fn commit_path_drag(&mut self) {
        let Some(drag) = self.path_drag.take() else {
            return;
        };
        let e = drag.effector;
        if drag.by == DVec3::ZERO {
            self.doc.cancel_preview(drag.preview);
            return;
        }
        let label = format!("drag {e} path{}", self.doc.target_suffix());
        let (t, w, n, d) = (drag.time(), drag.falloff(), drag.moved_keys(), drag.by);
        self.doc.commit_preview(&label, drag.preview);
        self.info(format!(
            "dragged {e} at {t:.3} s by {:.1} mm (falloff {w:.2} s, {n} keys)",
            d.length() * 1000.0
        ));
    }

    /// Forgets a drag without touching the take (the document was replaced).
    pub(super) fn drop_path_drag(&mut self) {
        self.path_drag = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn falloff_steps_scale_reach_zero_and_come_back() {
        assert_eq!(step_falloff(0.5, 1.0), 0.5 * FALLOFF_STEP);
        assert!((step_falloff(step_falloff(0.5, 3.0), -3.0) - 0.5).abs() < 1e-12);
        let mut w = 0.5;
        for _ in 0..40 {
            w = step_falloff(w, -1.0);
        }
        assert_eq!(w, 0.0, "enough notches down reach 0");
        let up = step_falloff(0.0, 1.0);
        assert!((up - MIN_FALLOFF).abs() < 1e-12, "{up}");
        assert_eq!(step_falloff(100.0, 10.0), MAX_FALLOFF);
        assert_eq!(step_falloff(f64::NAN, f64::NAN), 0.0);
        assert_eq!(step_falloff(-1.0, 0.0), 0.0);
        assert!(step_falloff(0.3, f64::INFINITY).is_finite());
    }
}
