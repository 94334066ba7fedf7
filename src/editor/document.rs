//! The open document: the take, the selected effector and layer, the segment markers, the last
//! splice and the undo history. Every edit goes through [`Document::edit`], so every edit is
//! undoable; track edits go to the selected layer's track (the base when none is selected).

use std::sync::Arc;

use crate::core::edit::{self, EditError, Segment, Smoothing, Splice};
use crate::core::history::History;
use crate::core::keys::{self, KeyEditError};
use crate::core::layer::LayerError;
use crate::core::transform::{self, Plan, TransformError};
use crate::core::{Effector, Take, Track};

/// The splice left by the last overwrite, for smoothing it afterwards.
#[derive(Clone, Debug)]
pub struct LastSplice {
    pub effector: Effector,
    /// The layer whose track was overwritten (`None`: the base).
    pub layer: Option<usize>,
    pub splice: Splice,
    /// The track before the overwrite (the motion `blend` meets).
    pub before: Arc<Track>,
}

#[derive(Debug, thiserror::Error)]
pub enum DocError {
    #[error("no track for {0}")]
    NoTrack(Effector),
    #[error("nothing to undo")]
    NothingToUndo,
    #[error("nothing to redo")]
    NothingToRedo,
    #[error("no overwrite to smooth yet")]
    NoSplice,
    #[error("the clipboard is empty (copy a track first)")]
    EmptyClipboard,
    #[error(transparent)]
    Edit(#[from] EditError),
    #[error(transparent)]
    Transform(#[from] TransformError),
    #[error("{0}: {1}")]
    Keys(Effector, KeyEditError),
    #[error(transparent)]
    Layer(#[from] LayerError),
    #[error("no layer {0}")]
    NoLayer(usize),
}

/// One lane of the dopesheet: a base track (`layer: None`) or a layer's track.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct LaneId {
    pub effector: Effector,
    pub layer: Option<usize>,
}

impl LaneId {
    pub fn base(effector: Effector) -> LaneId {
        LaneId {
            effector,
            layer: None,
        }
    }
}

/// Selected keys: indices into each lane's track.
pub type KeySelection = Vec<(LaneId, Vec<usize>)>;

/// `History::undo` or `History::redo` on the document's states.
type HistoryStep = fn(&mut History<State>, State) -> Result<(String, State), State>;

#[derive(Clone, Debug, Default)]
pub(super) struct State {
    pub(super) take: Take,
    pub(super) last_splice: Option<LastSplice>,
}

/// A live preview's starting point ([`Document::begin_preview`]).
#[derive(Clone, Debug)]
pub(super) struct Preview {
    before: Take,
    clean: bool,
}

/// The document. Saving does not clear the history.
#[derive(Debug, Default)]
pub struct Document {
    pub(super) state: State,
    history: History<State>,
    /// An edit that later edits of the same label merge into (a slider being dragged).
    merging: Option<String>,
    pub selected: Option<Effector>,
    /// The layer edits and recordings go to (`None`: the base); see [`Document::target`].
    pub selected_layer: Option<usize>,
    pub segment_start: Option<f64>,
    pub segment_end: Option<f64>,
    clipboard: Option<Arc<Track>>,
    /// Bumped on every change of the take (for caches such as GPU trajectory buffers).
    generation: u64,
    saved_generation: u64,
}

impl Document {
    pub fn new(take: Take) -> Document {
        Document {
            state: State {
                take,
                last_splice: None,
            },
            ..Document::default()
        }
    }

    pub fn take(&self) -> &Take {
        &self.state.take
    }

    pub fn generation(&self) -> u64 {
        self.generation
    }

    pub fn is_dirty(&self) -> bool {
        self.generation != self.saved_generation
    }

    /// Marks the current state as saved (the history is kept).
    pub fn mark_saved(&mut self) {
        self.saved_generation = self.generation;
    }

    pub fn can_undo(&self) -> bool {
        self.history.can_undo()
    }

    pub fn can_redo(&self) -> bool {
        self.history.can_redo()
    }

    /// Label of the edit that undo would revert.
    pub fn undo_label(&self) -> Option<&str> {
        self.history.undo_label()
    }

    pub fn last_splice(&self) -> Option<&LastSplice> {
        self.state.last_splice.as_ref()
    }

    /// The segment of the markers (start defaults to 0, no end = open).
    pub fn segment(&self) -> Segment {
        Segment {
            start: self.segment_start.unwrap_or(0.0),
            end: self.segment_end,
        }
    }

    /// Tab: the next effector (the first Tab selects `left_hand`).
    pub fn select_next(&mut self) -> Effector {
        let next = self.selected.map_or(Effector::LeftHand, Effector::next);
        self.selected = Some(next);
        next
    }

    /// The layer track edits go to: the selected layer while it exists, else the base.
    pub fn target(&self) -> Option<usize> {
        self.selected_layer
            .filter(|&i| i < self.state.take.layers().len())
    }

    /// The target's name for messages: ` in NAME`, or nothing for the base.
    pub fn target_suffix(&self) -> String {
        match self.target().and_then(|i| self.state.take.layers().get(i)) {
            Some(l) => format!(" in {}", l.name),
            None => String::new(),
        }
    }

    /// Runs an undoable edit of the take.
    pub fn edit<E>(
        &mut self,
        label: &str,
        f: impl FnOnce(&mut Take) -> Result<Option<LastSplice>, E>,
    ) -> Result<(), E> {
        self.merging = None;
        self.edit_step(label, f)
    }

    /// An undoable edit that merges into the previous one when that had the same `label`
    /// and nothing came between (a slider dragged over many frames is one undo step).
    pub fn edit_merging<E>(
        &mut self,
        label: &str,
        f: impl FnOnce(&mut Take) -> Result<Option<LastSplice>, E>,
    ) -> Result<(), E> {
        if self.merging.as_deref() == Some(label) && self.history.undo_label() == Some(label) {
            let mut take = self.state.take.clone();
            let splice = f(&mut take)?;
            self.state = State {
                take,
                last_splice: splice,
            };
            self.generation += 1;
            return Ok(());
        }
        self.edit_step(label, f)?;
        self.merging = Some(label.to_string());
        Ok(())
    }

    fn edit_step<E>(
        &mut self,
        label: &str,
        f: impl FnOnce(&mut Take) -> Result<Option<LastSplice>, E>,
    ) -> Result<(), E> {
        let before = self.state.clone();
        let mut take = self.state.take.clone();
        let splice = f(&mut take)?;
        self.history.record(label, before);
        self.state = State {
            take,
            last_splice: splice,
        };
        self.generation += 1;
        Ok(())
    }

    /// Starts a live preview (a path drag in progress): what [`Document::preview`] changes
    /// until [`Document::commit_preview`] or [`Document::cancel_preview`].
    pub(super) fn begin_preview(&self) -> Preview {
        Preview {
            before: self.state.take.clone(),
            clean: !self.is_dirty(),
        }
    }

    /// Changes the take in place without a history entry (the preview's frames); the
    /// generation moves so that caches redraw.
    pub(super) fn preview<R>(&mut self, f: impl FnOnce(&mut Take) -> R) -> R {
        self.generation += 1;
        f(&mut self.state.take)
    }

    /// The previewed take becomes one undoable edit named `label` (undo gives back the take
    /// as it was at [`Document::begin_preview`]).
    pub(super) fn commit_preview(&mut self, label: &str, p: Preview) {
        self.merging = None;
        let before = State {
            take: p.before,
            last_splice: self.state.last_splice.take(),
        };
        self.history.record(label, before);
        self.generation += 1;
    }

    /// Puts the take back as it was at [`Document::begin_preview`], bit for bit; a document
    /// that was saved then is saved again.
    pub(super) fn cancel_preview(&mut self, p: Preview) {
        self.state.take = p.before;
        self.generation += 1;
        if p.clean {
            self.saved_generation = self.generation;
        }
    }

    pub fn undo(&mut self) -> Result<String, DocError> {
        self.step(History::undo, DocError::NothingToUndo)
    }

    pub fn redo(&mut self) -> Result<String, DocError> {
        self.step(History::redo, DocError::NothingToRedo)
    }

    /// One step through the history (undo or redo); `none` when there is nowhere to go.
    fn step(&mut self, go: HistoryStep, none: DocError) -> Result<String, DocError> {
        self.merging = None;
        let current = std::mem::take(&mut self.state);
        match go(&mut self.history, current) {
            Ok((label, s)) => {
                self.state = s;
                self.generation += 1;
                Ok(label)
            }
            Err(current) => {
                self.state = current;
                Err(none)
            }
        }
    }

    /// Sets (or replaces) a whole track of the target, e.g. a first recording.
    pub fn set_track(&mut self, e: Effector, track: Track) -> Result<(), DocError> {
        let layer = self.target();
        let label = format!("record {e}{}", self.target_suffix());
        self.edit::<DocError>(&label, |take| {
            take.set_track_in(layer, e, track)?;
            Ok(None)
        })
    }

    /// Overwrites `seg` of the target's track of `e` with `new` and remembers the splice
    /// for smoothing.
    pub fn overwrite(
        &mut self,
        e: Effector,
        seg: Segment,
        new: &Track,
    ) -> Result<Splice, DocError> {
        let layer = self.target();
        let before = self
            .state
            .take
            .track_arc_in(layer, e)
            .cloned()
            .ok_or(DocError::NoTrack(e))?;
        let (track, splice) = edit::overwrite(&before, seg, new)?;
        let label = format!("overwrite {e}{}", self.target_suffix());
        self.edit::<DocError>(&label, |take| {
            take.set_track_in(layer, e, track)?;
            Ok(Some(LastSplice {
                effector: e,
                layer,
                splice,
                before,
            }))
        })?;
        Ok(splice)
    }

    /// Smooths the splices of the last overwrite (in the track it overwrote).
    pub fn smooth_last(&mut self, how: Smoothing) -> Result<(), DocError> {
        let last = self.state.last_splice.clone().ok_or(DocError::NoSplice)?;
        let current = self
            .state
            .take
            .track_in(last.layer, last.effector)
            .ok_or(DocError::NoTrack(last.effector))?;
        let smoothed = edit::smooth(current.clone(), last.splice, how, &last.before)?;
        self.edit::<DocError>(&format!("smooth {}", last.effector), |take| {
            take.set_track_in(last.layer, last.effector, smoothed)?;
            // Smoothing twice would stretch twice: the splice is used up.
            Ok(None)
        })
    }

    /// C: copies the target's track of `e`.
    pub fn copy(&mut self, e: Effector) -> Result<(), DocError> {
        self.clipboard = Some(
            self.state
                .take
                .track_arc_in(self.target(), e)
                .cloned()
                .ok_or(DocError::NoTrack(e))?,
        );
        Ok(())
    }

    /// V: pastes the copied track onto the target's `e`, mirrored in the sagittal plane.
    pub fn paste_mirrored(&mut self, e: Effector) -> Result<(), DocError> {
        let src = self.clipboard.clone().ok_or(DocError::EmptyClipboard)?;
        let layer = self.target();
        let label = format!("paste mirrored onto {e}{}", self.target_suffix());
        self.edit::<DocError>(&label, |take| {
            take.set_track_in(layer, e, transform::mirror(&src))?;
            Ok(None)
        })
    }

    fn lane_track(&self, lane: LaneId) -> Result<&Track, DocError> {
        self.state
            .take
            .track_in(lane.layer, lane.effector)
            .ok_or(DocError::NoTrack(lane.effector))
    }

    /// Moves the selected keys of every lane by one common `dt` (clamped so each lane's
    /// times stay strictly increasing), as one undoable edit; returns the move applied.
    pub fn move_keys(&mut self, sel: &KeySelection, dt: f64) -> Result<f64, DocError> {
        let mut dt = dt;
        for (lane, idx) in sel {
            let t = self.lane_track(*lane)?;
            let d = keys::clamp_move(t, idx, dt).map_err(|e| DocError::Keys(lane.effector, e))?;
            if d.abs() < dt.abs() {
                dt = d;
            }
        }
        self.edit_lanes("move", sel, |t, idx| {
            keys::move_keys(t, idx, dt).map(|m| m.0)
        })?;
        Ok(dt)
    }

    /// Deletes the selected keys of every lane as one undoable edit; returns how many.
    pub fn delete_keys(&mut self, sel: &KeySelection) -> Result<usize, DocError> {
        self.edit_lanes("delete", sel, keys::delete_keys)
    }

    /// One undoable edit of the selected keys of every lane (`verb` names it); returns how
    /// many keys were selected.
    fn edit_lanes(
        &mut self,
        verb: &str,
        sel: &KeySelection,
        f: impl Fn(&Track, &[usize]) -> Result<Track, KeyEditError>,
    ) -> Result<usize, DocError> {
        let mut edited = Vec::with_capacity(sel.len());
        for (lane, idx) in sel {
            let t =
                f(self.lane_track(*lane)?, idx).map_err(|e| DocError::Keys(lane.effector, e))?;
            edited.push((lane.effector, t));
        }
        let n: usize = sel.iter().map(|(_, i)| i.len()).sum();
        self.edit::<DocError>(&format!("{verb} {n} key(s)"), |take| {
            for (e, t) in edited {
                take.set_track(e, t);
            }
            Ok(None)
        })?;
        Ok(n)
    }

    /// Applies a transform plan to the given effectors' tracks in the target.
    pub fn transform(&mut self, effectors: &[Effector], plan: &Plan) -> Result<(), DocError> {
        let layer = self.target();
        let tracks: Vec<&Track> = effectors
            .iter()
            .map(|e| {
                self.state
                    .take
                    .track_in(layer, *e)
                    .ok_or(DocError::NoTrack(*e))
            })
            .collect::<Result<_, _>>()?;
        let results = transform::apply_plan(&tracks, plan)?;
        let label = format!("transform{}", self.target_suffix());
        self.edit::<DocError>(&label, |take| {
            for (e, t) in effectors.iter().zip(results) {
                take.set_track_in(layer, *e, t)?;
            }
            Ok(None)
        })
    }
}
