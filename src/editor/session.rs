//! The editing session shared by the desktop window, VR and headless `record`: the document,
//! the playhead and playback, the recording in progress (recorder, effector, segment, live
//! pose), grabs, the mouse-dragged effector, copy/paste, smoothing and transforms. It is fed
//! time-stamped hand samples and commands and returns [`Effect`]s for the caller to carry
//! out (journal lines, autosave, status messages). The recording in progress lives in
//! `capture`, hand and pointer input in `hands`, path drags in `path_drag`, cleanup and cycles
//! in `motion`. Must not touch: windows, the GPU, files or a clock — every entry point takes
//! `now`, seconds on the caller's clock.

use glam::{Quat, Vec3};

pub use super::capture::Recording;
pub use super::hands::{Grab, HandSeen};

use super::document::{Document, KeySelection};
use super::follow::Offset;
use super::layers::LayerChange;
use crate::core::edit::Smoothing;
use crate::core::layer::LayerMode;
use crate::core::reduce::Reduction;
use crate::core::take::EffectorTargets;
use crate::core::transform::Plan;
use crate::core::{Effector, Key, Take};

/// How close (metres) the hand cursor must be to an effector for a grab to take it.
pub const GRAB_RADIUS: f32 = 0.15;
/// Grab strength (0..1) at which a closing hand grabs, and under which it lets go.
pub const GESTURE_GRAB: f32 = 0.8;
pub const GESTURE_RELEASE: f32 = 0.5;
/// The journal is flushed at least this often while recording (caller seconds).
pub const JOURNAL_FLUSH: f64 = 0.25;
/// Autosave period of a changed take (caller seconds).
pub const AUTOSAVE_EVERY: f64 = 30.0;
/// Caller seconds without a sample of the followed hand after which a grab or recording
/// shows it as lost (the motion itself holds from [`super::follow::LOSS_AFTER`] of source
/// time, sample by sample).
pub const SHOW_LOST_AFTER: f64 = 0.25;

/// Every command of the session (a shortcut, a button, a VR gesture, a CLI step).
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// R: record the selected effector while the others play (no selection: replay).
    Record,
    /// F: finish the recording.
    Finish,
    TogglePlay,
    /// Playhead to the start.
    Rewind,
    /// Move the playhead by this many seconds.
    Step(f64),
    SetTime(f64),
    SegmentStart,
    SegmentEnd,
    ClearSegment,
    /// O: smooth the splices of the last overwrite.
    Smooth(Smoothing),
    Copy,
    PasteMirrored,
    Undo,
    Redo,
    /// Tab.
    NextEffector,
    Select(Effector),
    /// Apply a transform plan to the selected track, or to every track with `all`.
    Transform {
        all: bool,
        plan: Plan,
    },
    /// Set both segment markers (a marker dragged on the timeline); `end: None` is open.
    SetSegment {
        start: Option<f64>,
        end: Option<f64>,
    },
    /// Move the selected keys of the dopesheet in time (one undoable edit).
    MoveKeys {
        keys: KeySelection,
        by: f64,
    },
    /// Delete the selected keys of the dopesheet (one undoable edit).
    DeleteKeys {
        keys: KeySelection,
    },
    /// L / Shift+L: a new layer above the selected one, selected.
    NewLayer(LayerMode),
    /// `[` / `]`: the layer below / above (`-1` / `+1`; the base is at the bottom).
    LayerStep(i32),
    /// Select a layer by index (`None`: the base).
    SelectLayer(Option<usize>),
    /// H: mute or unmute the selected layer.
    ToggleMute,
    /// A layer's weight, fade, mute, solo or name.
    SetLayer {
        index: usize,
        change: LayerChange,
    },
    /// Delete a layer.
    RemoveLayer(usize),
    /// Ctrl+B: bake the selected layer into the base.
    FlattenLayer,
    /// D pressed, a fist closed, a VR pinch or trigger: grab the effector the hand touches.
    GrabPress,
    /// D released, the hand opened, the pinch or trigger let go.
    GrabRelease,
    /// K: pin the foot contacts (DESIGN §3.10) over the segment, or the whole take; with
    /// `flatten`, the layers in the way are baked into the base first (one undo step).
    CleanFeet {
        flatten: bool,
    },
    /// Y: the closed segment made a loop clip (§3.11), `repeat` times, root motion kept unless
    /// `in_place`; `flatten` as for [`Command::CleanFeet`].
    MakeCycle {
        repeat: u32,
        in_place: bool,
        flatten: bool,
    },
    /// The take rescaled from the body it remembers to the loaded rig's (§3.12).
    Retarget,
    /// Playback wraps to the start at the end of the take (a loop) or stops there.
    ToggleLoop,
}

/// What the caller must carry out after a call.
#[derive(Clone, Debug, PartialEq)]
pub enum Effect {
    /// A line for the status line (and the log).
    Message { text: String, error: bool },
    /// A recording began: open its journal.
    RecordingStarted {
        effector: Effector,
        start: f64,
        end: Option<f64>,
        segment: bool,
        /// The layer it goes into (name and mode; `None`: the base).
        layer: Option<(String, LayerMode)>,
    },
    /// A sample of the recording (time from its start): append it to the journal.
    Recorded(Key),
    /// Flush the journal (due every [`JOURNAL_FLUSH`]).
    FlushJournal,
    /// The recording ended: remove its journal, or keep it when the result could not be
    /// placed in the take (`keep`).
    RecordingEnded { keep: bool },
    /// The take has unsaved changes and the autosave period passed.
    AutosaveDue,
    /// A command that acts on the base tracks met layers that play over them: ask whether to
    /// flatten `layers` (their names) first, and if so run `then`.
    OfferFlatten { layers: Vec<String>, then: Command },
}

/// Where recordings take their samples from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Input {
    /// Hand samples on the source's clock (Leap, SpaceMouse, replay, VR).
    Hand,
    /// The mouse: the dragged effector's positions at their event times, held between them.
    Pointer,
}

/// How a session behaves; the front end chooses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SessionOptions {
    pub input: Input,
    /// Key reduction of finished recordings.
    pub reduction: Reduction,
    /// A closing hand (grab strength) grabs like D. Off in VR, whose pinch and trigger
    /// hysteresis sends [`Command::GrabPress`] / [`Command::GrabRelease`] itself.
    pub grab_by_strength: bool,
    /// How a recording binds the effector to the hand.
    pub offset: Offset,
    /// Autosave period; `None` never asks.
    pub autosave_every: Option<f64>,
}

impl Default for SessionOptions {
    fn default() -> Self {
        SessionOptions {
            input: Input::Hand,
            reduction: Reduction::default(),
            grab_by_strength: true,
            offset: Offset::Keep,
            autosave_every: Some(AUTOSAVE_EVERY),
        }
    }
}

/// The editing session. See the module documentation.
#[derive(Debug)]
pub struct Session {
    pub doc: Document,
    pub options: SessionOptions,
    pub(super) time: f64,
    pub(super) playing: bool,
    pub(super) now: f64,
    pub(super) last_tick: Option<f64>,
    pub(super) recording: Option<Recording>,
    pub(super) grab: Option<Grab>,
    pub(super) gesture_grab: bool,
    pub(super) hand: Option<HandSeen>,
    /// Caller time at which the followed hand was noticed lost.
    pub(super) lost: Option<f64>,
    /// The effector the mouse drags, and where.
    pub(super) pointer: Option<(Effector, Vec3)>,
    /// Where each effector is drawn (the last frame's pose), for grabs and recording starts.
    pub places: [(Vec3, Quat); 6],
    pub(super) effects: Vec<Effect>,
    pub(super) last_autosave: f64,
    /// Foot contacts, cycle range, loop and the rig's body (`super::motion`).
    pub(super) motion: super::motion::Motion,
    /// The path drag in progress (`path_drag`).
    pub(super) path_drag: Option<super::path_drag::PathDrag>,
    /// The falloff of path drags, seconds (kept from one drag to the next).
    pub(super) path_falloff: f64,
}

impl Session {
    pub fn new(doc: Document, options: SessionOptions) -> Session {
        let places = doc
            .take()
            .sample(0.0)
            .map(|p| p.unwrap_or((Vec3::ZERO, Quat::IDENTITY)));
        Session {
            doc,
            options,
            time: 0.0,
            playing: false,
            now: 0.0,
            last_tick: None,
            recording: None,
            grab: None,
            gesture_grab: false,
            hand: None,
            lost: None,
            pointer: None,
            places,
            effects: Vec::new(),
            last_autosave: 0.0,
            motion: super::motion::Motion::default(),
            path_drag: None,
            path_falloff: crate::core::drag::DEFAULT_FALLOFF,
        }
    }

    pub fn take(&self) -> &Take {
        self.doc.take()
    }

    /// The playhead, seconds.
    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn playing(&self) -> bool {
        self.playing
    }

    pub fn recording(&self) -> Option<&Recording> {
        self.recording.as_ref()
    }

    pub fn grab(&self) -> Option<&Grab> {
        self.grab.as_ref()
    }

    /// The newest hand sample (the cursor).
    pub fn hand(&self) -> Option<&HandSeen> {
        self.hand.as_ref()
    }

    /// Whether the hand that drives a grab or recording is lost right now.
    pub fn hand_lost(&self) -> bool {
        self.lost.is_some()
    }

    /// The effector the mouse drags, and its position.
    pub fn dragged(&self) -> Option<(Effector, Vec3)> {
        self.pointer
    }

    /// Whether frames must be drawn continuously.
    pub fn animating(&self) -> bool {
        self.playing || self.recording.is_some() || self.grab.is_some() || self.path_drag.is_some()
    }

    /// The effects of the calls so far, oldest first (the queue is emptied).
    pub fn drain_effects(&mut self) -> Vec<Effect> {
        std::mem::take(&mut self.effects)
    }

    pub(super) fn info(&mut self, text: impl Into<String>) {
        self.effects.push(Effect::Message {
            text: text.into(),
            error: false,
        });
    }

    pub(super) fn error(&mut self, text: impl Into<String>) {
        self.effects.push(Effect::Message {
            text: text.into(),
            error: true,
        });
    }

    pub(super) fn clock(&mut self, now: f64) {
        if now.is_finite() && now > self.now {
            self.now = now;
        }
    }

    /// Index of the key at or before the playhead in the selected track, and the key count.
    pub fn key_index(&self) -> Option<(usize, usize)> {
        let track = self.take().track(self.doc.selected?)?;
        let keys = track.keys();
        let i = keys.partition_point(|k| k.t <= self.time).saturating_sub(1);
        Some((i, keys.len()))
    }

    /// Replaces the document (open, new take); refused while recording.
    pub fn replace_document(&mut self, doc: Document) -> Result<(), String> {
        if self.recording.is_some() {
            return Err("finish the recording first (F)".into());
        }
        self.drop_path_drag();
        self.doc = doc;
        self.motion.forget();
        self.time = 0.0;
        self.playing = false;
        self.grab = None;
        self.pointer = None;
        Ok(())
    }

    /// Effector targets at the playhead with the live ones (recording, grab, mouse drag).
    pub fn targets(&self) -> EffectorTargets {
        let mut t = self.take().sample(self.time);
        if let Some(g) = &self.grab {
            let i = g.effector.index();
            let rot = t[i].map_or(self.places[i].1, |x| x.1);
            t[i] = Some((g.position(), rot));
        }
        if let Some((e, p)) = self.pointer {
            let i = e.index();
            let rot = t[i].map_or(self.places[i].1, |x| x.1);
            t[i] = Some((p, rot));
        }
        if let Some(rec) = &self.recording {
            t[rec.effector.index()] = Some(self.shown(rec, self.time));
        }
        t
    }

    pub fn set_time(&mut self, t: f64) {
        if self.recording.is_some() {
            return;
        }
        let end = self.take().duration().max(0.0);
        self.time = if t.is_finite() {
            t.clamp(0.0, end)
        } else {
            0.0
        };
    }

    // ----- commands -----

    /// Carries out a command at caller time `now`.
    pub fn command(&mut self, c: Command, now: f64) {
        self.clock(now);
        // A command that edits or records acts on the dragged path as released.
        let keeps_drag = matches!(
            c,
            Command::SetTime(_) | Command::Step(_) | Command::Rewind | Command::Select(_)
        );
        if !keeps_drag {
            self.commit_path_drag();
        }
        match c {
            Command::Record => self.start_recording(),
            Command::Finish => self.finish_recording(),
            Command::TogglePlay => {
                if self.recording.is_some() {
                    return self.error("recording: press F to finish first");
                }
                self.playing = !self.playing;
                if self.playing && self.time >= self.take().duration() {
                    self.time = 0.0;
                }
            }
            Command::Rewind => self.set_time(0.0),
            Command::Step(dt) => self.set_time(self.time + dt),
            Command::SetTime(t) => self.set_time(t),
            Command::SegmentStart => {
                self.doc.segment_start = Some(self.time);
                if self.doc.segment_end.is_some_and(|e| e < self.time) {
                    self.doc.segment_end = None;
                }
                self.info(format!("segment start {:.3} s", self.time));
            }
            Command::SegmentEnd => {
                if self.doc.segment_start.is_some_and(|s| self.time < s) {
                    return self.error(format!(
                        "segment end {:.3} s is before its start",
                        self.time
                    ));
                }
                self.doc.segment_end = Some(self.time);
                if self.doc.segment_start.is_none() {
                    self.doc.segment_start = Some(0.0);
                }
                self.info(format!("segment end {:.3} s", self.time));
            }
            Command::ClearSegment => {
                self.doc.segment_start = None;
                self.doc.segment_end = None;
                self.info("segment cleared");
            }
            Command::Smooth(how) => match self.doc.smooth_last(how) {
                Ok(()) => self.info(format!("smoothed the last overwrite ({})", how.method())),
                Err(e) => self.error(format!("smooth: {e}")),
            },
            Command::Copy => match self.doc.selected {
                None => self.error("copy: select an effector first (Tab)"),
                Some(e) => match self.doc.copy(e) {
                    Ok(()) => self.info(format!("copied {e}")),
                    Err(err) => self.error(format!("copy: {err}")),
                },
            },
            Command::PasteMirrored => match self.doc.selected {
                None => self.error("paste: select an effector first (Tab)"),
                Some(e) => match self.doc.paste_mirrored(e) {
                    Ok(()) => self.info(format!("pasted mirrored onto {e}")),
                    Err(err) => self.error(format!("paste: {err}")),
                },
            },
            Command::Undo => match self.doc.undo() {
                Ok(l) => self.info(format!("undid {l}")),
                Err(e) => self.error(format!("undo: {e}")),
            },
            Command::Redo => match self.doc.redo() {
                Ok(l) => self.info(format!("redid {l}")),
                Err(e) => self.error(format!("redo: {e}")),
            },
            Command::NextEffector => {
                if self.recording.is_some() {
                    return self.error("recording: press F to finish first");
                }
                let e = self.doc.select_next();
                self.info(format!("selected {e}"));
            }
            Command::Select(e) => {
                if self.recording.is_none() {
                    self.doc.selected = Some(e);
                }
            }
            Command::Transform { all, plan } => self.transform(all, &plan),
            Command::SetSegment { start, end } => {
                let clean = |t: Option<f64>| t.filter(|t| t.is_finite()).map(|t| t.max(0.0));
                let (start, end) = (clean(start), clean(end));
                if let (Some(s), Some(e)) = (start, end) {
                    if e < s {
                        return self.error(format!("segment end {e:.3} s is before its start"));
                    }
                }
                self.doc.segment_start = start.or(end.map(|_| 0.0));
                self.doc.segment_end = end;
                match (self.doc.segment_start, end) {
                    (Some(s), Some(e)) => self.info(format!("segment {s:.3} s to {e:.3} s")),
                    (Some(s), None) => self.info(format!("segment from {s:.3} s (open)")),
                    _ => self.info("segment cleared"),
                }
            }
            Command::MoveKeys { keys, by } => {
                if self.recording.is_some() {
                    return self.error("recording: press F to finish first");
                }
                match self.doc.move_keys(&keys, by) {
                    Ok(dt) => self.info(format!("moved the selected keys by {dt:+.3} s")),
                    Err(e) => self.error(format!("move keys: {e}")),
                }
            }
            Command::DeleteKeys { keys } => {
                if self.recording.is_some() {
                    return self.error("recording: press F to finish first");
                }
                match self.doc.delete_keys(&keys) {
                    Ok(n) => self.info(format!("deleted {n} key(s)")),
                    Err(e) => self.error(format!("delete keys: {e}")),
                }
            }
            Command::NewLayer(_)
            | Command::LayerStep(_)
            | Command::SelectLayer(_)
            | Command::ToggleMute
            | Command::SetLayer { .. }
            | Command::RemoveLayer(_)
            | Command::FlattenLayer
                if self.recording.is_some() =>
            {
                self.error("recording: press F to finish first")
            }
            Command::NewLayer(mode) => match self.doc.add_layer(mode) {
                Ok(name) => self.info(format!("new {} layer {name} (selected)", mode.name())),
                Err(e) => self.error(format!("new layer: {e}")),
            },
            Command::LayerStep(step) => {
                let name = self.doc.select_layer_step(step);
                self.info(format!("layer: {name}"));
            }
            Command::SelectLayer(i) => {
                self.doc.selected_layer = i.filter(|&i| i < self.take().layers().len());
            }
            Command::ToggleMute => match self.doc.target() {
                None => self.error("mute: select a layer first ([ / ])"),
                Some(i) => {
                    let muted = !self.take().layers()[i].muted;
                    match self.doc.set_layer(i, LayerChange::Muted(muted)) {
                        Ok(()) => self.info(format!(
                            "{} {}",
                            if muted { "muted" } else { "unmuted" },
                            self.doc.layer_name()
                        )),
                        Err(e) => self.error(format!("mute: {e}")),
                    }
                }
            },
            Command::SetLayer { index, change } => {
                if let Err(e) = self.doc.set_layer(index, change) {
                    self.error(format!("layer: {e}"));
                }
            }
            Command::RemoveLayer(i) => match self.doc.remove_layer(i) {
                Ok(name) => self.info(format!("deleted layer {name}")),
                Err(e) => self.error(format!("delete layer: {e}")),
            },
            Command::FlattenLayer => match self.doc.target() {
                None => self.error("flatten: select a layer first ([ / ])"),
                Some(i) => match self.doc.flatten_layer(i) {
                    Ok(name) => self.info(format!("flattened {name} into the base")),
                    Err(e) => self.error(format!("flatten: {e}")),
                },
            },
            Command::GrabPress => self.try_grab(),
            Command::GrabRelease => self.grab = None,
            Command::CleanFeet { .. }
            | Command::MakeCycle { .. }
            | Command::Retarget
            | Command::ToggleLoop => self.motion_command(c),
        }
    }

    fn transform(&mut self, all: bool, plan: &Plan) {
        let effectors: Vec<Effector> = if all {
            self.take().effectors()
        } else {
            match self.doc.selected {
                Some(e) => vec![e],
                None => return self.error("transform: select an effector first (Tab)"),
            }
        };
        match self.doc.transform(&effectors, plan) {
            Ok(()) => self.info(format!("transformed {} track(s)", effectors.len())),
            Err(e) => self.error(format!("transform: {e}")),
        }
    }

    /// Advances the session to caller time `now`: playback, a mouse recording's held
    /// samples, journal flushes, lost hands, the segment end, autosave.
    pub fn tick(&mut self, now: f64) {
        self.clock(now);
        let dt = self
            .last_tick
            .map_or(0.0, |l| (self.now - l).clamp(0.0, 0.25));
        self.last_tick = Some(self.now);
        self.watch_hand();
        let now = self.now;
        // The mouse records on the caller's clock: between drag events the effector holds.
        self.push_pointer(None);
        if let Some(rec) = self.recording.as_mut() {
            self.time = rec.start + rec.duration();
            if now - rec.last_flush >= JOURNAL_FLUSH {
                rec.last_flush = now;
                self.effects.push(Effect::FlushJournal);
            }
            self.finish_if_full();
        } else if self.playing {
            self.time += dt;
            let d = self.take().duration();
            if self.time >= d {
                if self.motion.looping && d > 0.0 {
                    self.time = (self.time - d).rem_euclid(d);
                } else {
                    self.time = d.max(0.0);
                    self.playing = false;
                }
            }
        }
        if let Some(every) = self.options.autosave_every {
            if self.doc.is_dirty() && now - self.last_autosave >= every {
                self.last_autosave = now;
                self.effects.push(Effect::AutosaveDue);
            }
        }
    }
}
