//! The hands and the pointer of the editing session: hand samples (filtered by the caller's
//! pipeline), losses and returns, grabs (D held or a closing hand) and the mouse-dragged
//! effector, fed to a grab or the recording in progress. Must not touch: windows, the GPU,
//! files or a clock.

use glam::Vec3;

use super::capture::push_sample;
use super::follow::{Follow, Offset, Step, GIVE_UP_AFTER};
use super::session::{
    Effect, Session, GESTURE_GRAB, GESTURE_RELEASE, GRAB_RADIUS, SHOW_LOST_AFTER,
};
use crate::core::hand::HandSample;
use crate::core::Effector;

/// A grab: the effector follows the hand with the offset fixed at the grab.
#[derive(Clone, Copy, Debug)]
pub struct Grab {
    pub effector: Effector,
    pub(super) follow: Follow,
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

impl Session {
    pub(super) fn try_grab(&mut self) {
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
    pub(super) fn push_pointer(&mut self, moved: Option<(Effector, Vec3)>) {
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
    pub(super) fn gesture(&mut self, s: &HandSample) {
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

    /// Notices, on the caller's clock, that the hand driving a grab or recording is gone,
    /// and ends the following after [`GIVE_UP_AFTER`].
    pub(super) fn watch_hand(&mut self) {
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
