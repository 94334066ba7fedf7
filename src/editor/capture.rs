//! The recording in progress of the editing session: its state ([`Recording`]: recorder,
//! effector, segment, layer, live pose), where the recorded effector is shown while it records,
//! and the start and finish of a recording (placed by `recording`). Must not touch: windows,
//! the GPU, files or a clock.

use glam::{Quat, Vec3};

use super::follow::Follow;
use super::recording;
use super::session::{Effect, Input, Session};
use crate::core::layer::LayerMode;
use crate::core::recorder::Recorder;
use crate::core::{Effector, Key};

/// A recording in progress.
#[derive(Clone, Debug)]
pub struct Recording {
    pub(super) effector: Effector,
    pub(super) recorder: Recorder,
    /// Playhead at the start, seconds.
    pub(super) start: f64,
    pub(super) end: Option<f64>,
    pub(super) segment: bool,
    /// The effector's place when recording began.
    pub(super) base: (Vec3, Quat),
    pub(super) follow: Follow,
    pub(super) pointer: bool,
    pub(super) current: Option<(Vec3, Quat)>,
    /// A sample arrived past the segment's end.
    pub(super) full: bool,
    pub(super) last_flush: f64,
    /// Caller time at which the recording began: samples taken before are not part of it.
    pub(super) began: f64,
    /// Source time up to which the effector held after its hand was lost for good.
    pub(super) hold_until: Option<f64>,
    /// The layer recorded into (`None`: the base).
    pub(super) layer: Option<usize>,
    /// That layer is additive: the samples are offsets from the motion below (§3.8).
    pub(super) additive: bool,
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
    pub(super) fn take_time(&self, t: f64) -> f64 {
        self.start + self.recorder.origin().map_or(0.0, |o| t - o)
    }

    /// A closed segment is full: the recording has lasted `end - start` on its own clock.
    pub(super) fn reached_end(&self) -> bool {
        self.full
            || self
                .end
                .is_some_and(|e| self.recorder.duration() >= e - self.start - 1e-9)
    }
}

impl Session {
    /// Where a recording's effector is shown at take time `t`: its value, or for an
    /// additive layer the motion below plus the offset recorded.
    pub(super) fn shown(&self, rec: &Recording, t: f64) -> (Vec3, Quat) {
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
    pub(super) fn below(&self, rec: &Recording, t: f64) -> (Vec3, Quat) {
        rec.layer
            .filter(|_| rec.additive)
            .and_then(|layer| self.take().sample_below(rec.effector, layer, t))
            .map_or((Vec3::ZERO, Quat::IDENTITY), |(p, q)| {
                (p.as_vec3(), q.as_quat())
            })
    }

    pub(super) fn start_recording(&mut self) {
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

    pub(super) fn finish_recording(&mut self) {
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

    pub(super) fn finish_if_full(&mut self) {
        // The segment end is reached on the recording's clock, sample by sample, so a slow
        // frame never records past it.
        if self.recording.as_ref().is_some_and(Recording::reached_end) {
            self.info("segment end reached");
            self.finish_recording();
        }
    }

    // ----- per frame -----
}

/// Records one sample (a sample past a closed segment's end fills the segment instead).
pub(super) fn push_sample(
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
