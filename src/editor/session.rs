//! The editing session shared by the desktop window, VR and headless `record`: the document,
//! the playhead and playback, the recording in progress (recorder, effector, segment, live
//! pose), grabs, the mouse-dragged effector, copy/paste, smoothing and transforms. It is fed
//! time-stamped hand samples and commands and returns [`Effect`]s for the caller to carry
//! out (journal lines, autosave, status messages). Must not touch: windows, the GPU, files
//! or a clock — every entry point takes `now`, seconds on the caller's clock.

use glam::{Quat, Vec3};

use super::document::{Document, KeySelection};
use super::follow::{Follow, Offset, Step, GIVE_UP_AFTER};
use super::layers::LayerChange;
use super::recording;
use crate::core::edit::Smoothing;
use crate::core::hand::HandSample;
use crate::core::layer::LayerMode;
use crate::core::recorder::Recorder;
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

/// A recording in progress.
#[derive(Clone, Debug)]
pub struct Recording {
    effector: Effector,
    recorder: Recorder,
    /// Playhead at the start, seconds.
    start: f64,
    end: Option<f64>,
    segment: bool,
    /// The effector's place when recording began.
    base: (Vec3, Quat),
    follow: Follow,
    pointer: bool,
    current: Option<(Vec3, Quat)>,
    /// A sample arrived past the segment's end.
    full: bool,
    last_flush: f64,
    /// Caller time at which the recording began: samples taken before are not part of it.
    began: f64,
    /// Source time up to which the effector held after its hand was lost for good.
    hold_until: Option<f64>,
    /// The layer recorded into (`None`: the base).
    layer: Option<usize>,
    /// That layer is additive: the samples are offsets from the motion below (§3.8).
    additive: bool,
}

impl Recording {
    pub fn effector(&self) -> Effector {
        self.effector
    }

    /// Playhead at the start of the recording, seconds.
    pub fn start(&self) -> f64 {
        self.start
    }

    /// End of the segment being overwritten (`None`: open).
    pub fn end(&self) -> Option<f64> {
        self.end
    }

    /// Whether a segment was set when recording began.
    pub fn segment(&self) -> bool {
        self.segment
    }

    /// The layer recorded into (`None`: the base).
    pub fn layer(&self) -> Option<usize> {
        self.layer
    }

    /// The samples so far (times from the first one).
    pub fn samples(&self) -> &[Key] {
        self.recorder.samples()
    }

    /// Seconds recorded so far, including a hold while the hand is away.
    pub fn duration(&self) -> f64 {
        let held = match (self.hold_until, self.recorder.origin()) {
            (Some(t), Some(origin)) => t - origin,
            _ => 0.0,
        };
        let d = self.recorder.duration().max(held);
        match self.end {
            Some(e) => d.min(e - self.start),
            None => d,
        }
    }

    /// The newest recorded value: where the effector is, or for an additive layer its
    /// offset from the motion below.
    pub fn pose(&self) -> (Vec3, Quat) {
        self.current.unwrap_or(self.base)
    }

    /// Take time of a sample at source time `t` (or caller time, for the mouse).
    fn take_time(&self, t: f64) -> f64 {
        self.start + self.recorder.origin().map_or(0.0, |o| t - o)
    }

    /// A closed segment is full: the recording has lasted `end - start` on its own clock.
    fn reached_end(&self) -> bool {
        self.full
            || self
                .end
                .is_some_and(|e| self.recorder.duration() >= e - self.start - 1e-9)
    }
}

/// A grab: the effector follows the hand with the offset fixed at the grab.
#[derive(Clone, Copy, Debug)]
pub struct Grab {
    pub effector: Effector,
    follow: Follow,
}

impl Grab {
    /// Where the grabbed effector is now.
    pub fn position(&self) -> Vec3 {
        self.follow.pose().0
    }
}

/// The newest hand sample, and when it arrived on the caller's clock.
#[derive(Clone, Copy, Debug)]
pub struct HandSeen {
    pub sample: HandSample,
    pub at: f64,
}

/// The editing session. See the module documentation.
#[derive(Debug)]
pub struct Session {
    pub doc: Document,
    pub options: SessionOptions,
    pub(super) time: f64,
    pub(super) playing: bool,
    now: f64,
    last_tick: Option<f64>,
    pub(super) recording: Option<Recording>,
    grab: Option<Grab>,
    gesture_grab: bool,
    hand: Option<HandSeen>,
    /// Caller time at which the followed hand was noticed lost.
    lost: Option<f64>,
    /// The effector the mouse drags, and where.
    pointer: Option<(Effector, Vec3)>,
    /// Where each effector is drawn (the last frame's pose), for grabs and recording starts.
    pub places: [(Vec3, Quat); 6],
    pub(super) effects: Vec<Effect>,
    last_autosave: f64,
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

    fn clock(&mut self, now: f64) {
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

    /// Where a recording's effector is shown at take time `t`: its value, or for an
    /// additive layer the motion below plus the offset recorded.
    fn shown(&self, rec: &Recording, t: f64) -> (Vec3, Quat) {
        let (p, q) = rec.pose();
        match rec.layer.filter(|_| rec.additive) {
            Some(layer) => match self.take().sample_below(rec.effector, layer, t) {
                Some((bp, bq)) => (bp.as_vec3() + p, (q * bq.as_quat()).normalize()),
                None => (p, q),
            },
            None => (p, q),
        }
    }

    /// The motion below an additive recording at take time `t` (identity otherwise).
    fn below(&self, rec: &Recording, t: f64) -> (Vec3, Quat) {
        rec.layer
            .filter(|_| rec.additive)
            .and_then(|layer| self.take().sample_below(rec.effector, layer, t))
            .map_or((Vec3::ZERO, Quat::IDENTITY), |(p, q)| {
                (p.as_vec3(), q.as_quat())
            })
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

    fn try_grab(&mut self) {
        let Some(hand) = self.hand.map(|h| h.sample) else {
            return self.error("grab: no hand is tracked (the grab needs a hand cursor)");
        };
        let p = hand.palm_scene;
        let nearest = Effector::ALL
            .iter()
            .map(|&e| (e, self.places[e.index()].0.distance(p)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        match nearest {
            Some((e, d)) if d <= GRAB_RADIUS => {
                self.doc.selected = Some(e);
                let mut follow = Follow::new(self.places[e.index()], Offset::Keep);
                // The offset is the one at the moment of grabbing.
                follow.sample(&hand, false);
                self.grab = Some(Grab {
                    effector: e,
                    follow,
                });
                self.info(format!("grabbed {e}"));
            }
            _ => self.info("grab: the hand cursor touches no effector"),
        }
    }

    fn start_recording(&mut self) {
        if self.recording.is_some() {
            return self.error("already recording: press F to finish");
        }
        let Some(e) = self.doc.selected else {
            // R without a selection: replay from the start.
            self.time = 0.0;
            self.playing = true;
            return self.info("replay");
        };
        let segment = self.doc.segment_start.is_some() || self.doc.segment_end.is_some();
        let start = if segment {
            self.doc.segment_start.unwrap_or(0.0)
        } else {
            self.time
        };
        let end = if segment { self.doc.segment_end } else { None };
        self.time = start;
        self.playing = false;
        let i = e.index();
        let shown = match (self.grab, self.pointer) {
            (Some(g), _) if g.effector == e => (g.position(), self.places[i].1),
            (_, Some((d, p))) if d == e => (p, self.places[i].1),
            _ => self.places[i],
        };
        let layer = self.doc.target();
        let into = layer.and_then(|l| self.take().layers().get(l));
        if into.is_some() && self.take().track(e).is_none() {
            return self.error(format!(
                "a layer adds to the base: record {e} on the base first ([ selects it)"
            ));
        }
        let additive = into.is_some_and(|l| l.mode == LayerMode::Additive);
        // An additive recording follows the hand in offsets, from the layer's own offset at
        // the start (none on a new layer).
        let base = match into.filter(|_| additive) {
            Some(l) => l
                .track(e)
                .map(|t| t.sample(start))
                .map_or((Vec3::ZERO, Quat::IDENTITY), |(p, q)| {
                    (p.as_vec3(), q.as_quat())
                }),
            None => shown,
        };
        let layer_info = into.map(|l| (l.name.clone(), l.mode));
        self.effects.push(Effect::RecordingStarted {
            effector: e,
            start,
            end,
            segment,
            layer: layer_info.clone(),
        });
        self.recording = Some(Recording {
            effector: e,
            recorder: Recorder::new(),
            start,
            end,
            segment,
            base,
            follow: Follow::new(base, self.options.offset),
            pointer: self.options.input == Input::Pointer,
            current: None,
            full: false,
            last_flush: self.now,
            began: self.now,
            hold_until: None,
            layer,
            additive,
        });
        let until = match end {
            Some(t) => format!(" until {t:.3} s"),
            None => String::new(),
        };
        let into = match layer_info {
            Some((name, mode)) => format!(" into {} layer {name}", mode.name()),
            None => String::new(),
        };
        self.info(format!(
            "recording {e}{into} from {start:.3} s{until} (F finishes)"
        ));
    }

    fn finish_recording(&mut self) {
        let Some(mut rec) = self.recording.take() else {
            return self.error("F: not recording (R starts)");
        };
        let e = rec.effector;
        // A hand that is away held the effector until now: the track holds too (up to the
        // segment's end at most).
        if let Some(origin) = rec.recorder.origin() {
            let held = rec.duration();
            if held > rec.recorder.duration() {
                let (p, q) = rec.pose();
                rec.full = false;
                push_sample(&mut rec, &mut self.effects, origin + held, p, q);
            }
        }
        let samples = rec.recorder.samples().len();
        let (start, end, segment) = (rec.start, rec.end, rec.segment);
        let Some(track) = rec.recorder.finish(self.options.reduction) else {
            self.error(format!(
                "recording {e}: no hand sample arrived; nothing recorded"
            ));
            self.effects.push(Effect::RecordingEnded { keep: false });
            return;
        };
        let placed = recording::place(
            self.take().track_in(rec.layer, e),
            track,
            start,
            end,
            segment,
        );
        // The document's target is the layer recorded into (layer commands wait for F).
        self.doc.selected_layer = rec.layer;
        let result = match placed {
            Ok(p) => recording::apply_to_document(&mut self.doc, e, p).map_err(|x| x.to_string()),
            Err(x) => Err(x.to_string()),
        };
        match result {
            Ok(()) => {
                let keys = self.take().track(e).map_or(0, |t| t.len());
                self.info(format!(
                    "recorded {e}: {samples} samples, track has {keys} keys"
                ));
                self.effects.push(Effect::RecordingEnded { keep: false });
            }
            Err(x) => {
                self.error(format!("recording {e}: {x} (the journal is kept)"));
                self.effects.push(Effect::RecordingEnded { keep: true });
            }
        }
        self.time = start;
    }

    // ----- input -----

    /// One sample of the followed hand (from the input pipeline), taken at caller time `now`:
    /// moves the cursor, grabs or lets go by its grab strength (when enabled), moves a
    /// grabbed effector and feeds a recording in progress. `returned`: the pipeline saw
    /// the hand come back after a loss.
    pub fn hand_sample(&mut self, s: HandSample, returned: bool, now: f64) {
        self.clock(now);
        if let Some(since) = self.lost.take() {
            if self.grab.is_some() || self.recording.is_some() {
                self.info(format!(
                    "hand back after {:.2} s: the effector continues from where it held",
                    (now - since).max(0.0) + SHOW_LOST_AFTER
                ));
            }
        }
        self.hand = Some(HandSeen {
            sample: s,
            at: self.now,
        });
        if self.options.grab_by_strength {
            self.gesture(&s);
        }
        if let Some(g) = self.grab.as_mut() {
            if let Step::Ended { lost_at, gap, .. } = g.follow.sample(&s, returned) {
                let e = g.effector;
                self.grab = None;
                self.info(format!(
                    "{e}: the hand was lost for {gap:.1} s (source time {lost_at:.2} s); the grab ended"
                ));
            }
        }
        if let Some(rec) = self.recording.as_mut().filter(|r| now >= r.began) {
            if !rec.pointer {
                let held = rec.follow.ended();
                match rec.follow.sample(&s, returned) {
                    Step::Moved((p, q)) | Step::Resumed { pose: (p, q), .. } => {
                        push_sample(rec, &mut self.effects, s.t, p, q)
                    }
                    Step::Ended { pose: (p, q), .. } => {
                        push_sample(rec, &mut self.effects, s.t, p, q);
                        self.effects.push(Effect::Message {
                            text: format!(
                                "{}: the hand was lost for over {GIVE_UP_AFTER:.0} s; the effector holds (F finishes)",
                                rec.effector
                            ),
                            error: true,
                        });
                    }
                    Step::Ignored if held => rec.hold_until = Some(s.t),
                    Step::Ignored => {}
                }
            }
        }
        self.finish_if_full();
    }

    /// The mouse drags effector `e` to `pos` (scene space) at caller time `now`.
    pub fn drag(&mut self, e: Effector, pos: Vec3, now: f64) {
        self.clock(now);
        self.pointer = Some((e, pos));
        self.push_pointer(Some((e, pos)));
        self.finish_if_full();
    }

    /// A mouse recording's sample now: the effector where the mouse drags it (`moved`), or
    /// held where it was; for an additive layer, as the offset from the motion below.
    fn push_pointer(&mut self, moved: Option<(Effector, Vec3)>) {
        let Some(rec) = self.recording.as_ref().filter(|r| r.pointer) else {
            return;
        };
        let e = rec.effector;
        if moved.is_some_and(|(m, _)| m != e) {
            return;
        }
        let t = rec.take_time(self.now);
        let shown = match self.pointer {
            Some((d, p)) if d == e => Some(p),
            _ => None,
        };
        let (bp, _) = self.below(rec, t);
        let (p, q) = match shown {
            Some(p) if rec.additive => (p - bp, rec.base.1),
            Some(p) => (p, rec.base.1),
            None => rec.pose(),
        };
        let now = self.now;
        if let Some(rec) = self.recording.as_mut() {
            push_sample(rec, &mut self.effects, now, p, q);
        }
    }

    /// The mouse let go of the dragged effector.
    pub fn end_drag(&mut self) {
        self.pointer = None;
    }

    /// A closing hand (grab strength over [`GESTURE_GRAB`]) grabs like D; opening it
    /// (under [`GESTURE_RELEASE`]) lets go.
    fn gesture(&mut self, s: &HandSample) {
        if !self.gesture_grab && s.grab >= GESTURE_GRAB {
            self.gesture_grab = true;
            if self.grab.is_none() {
                self.try_grab();
            }
        } else if self.gesture_grab && s.grab < GESTURE_RELEASE {
            self.gesture_grab = false;
            self.grab = None;
        }
    }

    fn finish_if_full(&mut self) {
        // The segment end is reached on the recording's clock, sample by sample, so a slow
        // frame never records past it.
        if self.recording.as_ref().is_some_and(Recording::reached_end) {
            self.info("segment end reached");
            self.finish_recording();
        }
    }

    // ----- per frame -----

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

    /// Notices, on the caller's clock, that the hand driving a grab or recording is gone,
    /// and ends the following after [`GIVE_UP_AFTER`].
    fn watch_hand(&mut self) {
        let following = self.grab.is_some()
            || self
                .recording
                .as_ref()
                .is_some_and(|r| !r.pointer && r.recorder.origin().is_some());
        let Some(seen) = self.hand.filter(|_| following) else {
            return;
        };
        let quiet = self.now - seen.at;
        if quiet <= SHOW_LOST_AFTER {
            return;
        }
        if self.lost.is_none() {
            self.lost = Some(self.now);
            self.error(format!(
                "hand lost at {:.2} s: the effector holds until it returns",
                self.time
            ));
        }
        if quiet > GIVE_UP_AFTER {
            if let Some(g) = self.grab.take() {
                self.info(format!(
                    "{}: the hand was lost for over {GIVE_UP_AFTER:.0} s; the grab ended",
                    g.effector
                ));
            }
            let mut ended = None;
            if let Some(rec) = self.recording.as_mut() {
                if !rec.follow.ended() {
                    rec.follow.end();
                    ended = Some(rec.effector);
                }
            }
            if let Some(e) = ended {
                self.error(format!(
                    "{e}: the hand was lost for over {GIVE_UP_AFTER:.0} s; the effector holds (F finishes)"
                ));
            }
        }
    }

    /// A frame of the source without the followed hand, at source time `t` (caller time
    /// `now`): a recording's effector holds up to `t`, so its track holds through the gap and
    /// the playhead keeps moving under it.
    pub fn hand_missing(&mut self, t: f64, now: f64) {
        self.clock(now);
        if let Some(rec) = self.recording.as_mut() {
            let after_last = rec.follow.last_time().is_some_and(|last| t > last);
            if !rec.pointer && after_last && rec.hold_until.is_none_or(|h| t > h) {
                rec.hold_until = Some(t);
                let origin = rec.recorder.origin().unwrap_or(t);
                if rec.end.is_some_and(|e| t - origin >= e - rec.start) {
                    rec.full = true;
                }
            }
        }
        self.finish_if_full();
    }
}

/// Records one sample (a sample past a closed segment's end fills the segment instead).
fn push_sample(
    rec: &mut Recording,
    effects: &mut Vec<Effect>,
    t_source: f64,
    pos: Vec3,
    rot: Quat,
) {
    if let (Some(e), Some(origin)) = (rec.end, rec.recorder.origin()) {
        let end = origin + (e - rec.start);
        if t_source > end + 1e-9 {
            // The segment is full: the effector reaches its end where this sample puts it,
            // so the overwrite covers the segment exactly.
            if !rec.full && rec.recorder.push(end, pos, rot) {
                rec.current = Some((pos, rot));
                if let Some(k) = rec.recorder.samples().last() {
                    effects.push(Effect::Recorded(*k));
                }
            }
            rec.full = true;
            return;
        }
    }
    if rec.recorder.push(t_source, pos, rot) {
        rec.current = Some((pos, rot));
        if let Some(k) = rec.recorder.samples().last() {
            effects.push(Effect::Recorded(*k));
        }
    }
}
