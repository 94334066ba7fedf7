//! The session's motion clean-up commands (DESIGN §3.10–§3.12, §5): K pins the foot contacts,
//! Y makes the segment a cycle, the retarget offer rescales the take to the loaded rig's body,
//! each one undoable edit; the flatten offer when layers play over the base tracks; the last
//! cleanup's contacts and the cycle range kept for display, and the loop of playback. Calls the
//! core's `cleanup`, `cycle`, `retarget` and `layer::flatten`; must not hold their maths, nor
//! touch files, windows, the GPU or a clock.

use super::session::{Command, Effect, Session};
use crate::core::cleanup::{self, CleanupParams, Contact};
use crate::core::cycle::{self, CycleParams};
use crate::core::layer;
use crate::core::retarget::{self, Body, Offer};
use crate::core::Take;

/// How close (seconds) the take's duration must stay to a cycle's `repeat · period` for the
/// take to still be that cycle.
const CYCLE_TOLERANCE: f64 = 1e-6;

/// The loop clip made by the last Y: `[0, repeat · period]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleRange {
    /// The length of one repetition (the segment's `end − start`), seconds.
    pub period: f64,
    pub repeat: u32,
}

impl CycleRange {
    /// The end of the loop (its start is 0): `repeat · period`.
    pub fn end(&self) -> f64 {
        self.period * f64::from(self.repeat)
    }
}

/// What the session keeps of its motion commands.
#[derive(Clone, Debug, Default)]
pub struct Motion {
    /// The last cleanup's contacts and the document generation they belong to.
    contacts: Option<(Vec<Contact>, u64)>,
    cycle: Option<CycleRange>,
    /// Playback wraps at the end of the take.
    pub(super) looping: bool,
    /// The body of the rig the take is shown on (retarget offer); `None`: not known.
    body: Option<Body>,
}

impl Motion {
    /// A new document: its contacts and cycle are not known.
    pub(super) fn forget(&mut self) {
        self.contacts = None;
        self.cycle = None;
    }
}

/// `names` of layers as a message lists them: `"a", "b"`.
fn listed(take: &Take, layers: &[usize]) -> Vec<String> {
    layers
        .iter()
        .filter_map(|&i| take.layers().get(i))
        .map(|l| l.name.clone())
        .collect()
}

impl Session {
    /// The contacts of the last cleanup (K), while the take is as that cleanup left it.
    pub fn contacts(&self) -> &[Contact] {
        match &self.motion.contacts {
            Some((c, generation)) if *generation == self.doc.generation() => c,
            _ => &[],
        }
    }

    /// The loop made by the last cycle (Y), while the take still lasts its `repeat · period`.
    pub fn cycle_range(&self) -> Option<CycleRange> {
        self.motion
            .cycle
            .filter(|c| (self.take().duration() - c.end()).abs() <= CYCLE_TOLERANCE)
    }

    /// Whether playback wraps to the start at the end of the take.
    pub fn looping(&self) -> bool {
        self.motion.looping
    }

    /// The body of the rig the take is shown on (for the retarget offer).
    pub fn set_rig_body(&mut self, body: Option<Body>) {
        self.motion.body = body;
    }

    /// `Some` while the take remembers another body than the loaded rig's (§3.12): the note
    /// and the "Retarget to this rig" button of the front end.
    pub fn retarget_offer(&self) -> Option<Offer> {
        retarget::offer(self.take(), self.motion.body.as_ref()?)
    }

    /// [`Command::CleanFeet`], [`Command::MakeCycle`], [`Command::Retarget`],
    /// [`Command::ToggleLoop`].
    pub(super) fn motion_command(&mut self, c: Command) {
        if self.recording.is_some() && c != Command::ToggleLoop {
            return self.error("recording: press F to finish first");
        }
        match c {
            Command::CleanFeet { flatten } => self.clean_feet(flatten),
            Command::MakeCycle {
                repeat,
                in_place,
                flatten,
            } => self.make_cycle(repeat, in_place, flatten),
            Command::Retarget => self.retarget_to_rig(),
            Command::ToggleLoop => {
                self.motion.looping = !self.motion.looping;
                let on = if self.motion.looping { "on" } else { "off" };
                self.info(format!("loop {on}"));
            }
            _ => {}
        }
    }

    /// The layers in the way of `what` (acting on the base tracks): `None` when there are none
    /// or `flatten` says to bake them; else the offer is made and `Some(())` says to stop.
    fn offer_flatten(
        &mut self,
        in_the_way: &[usize],
        flatten: bool,
        what: &str,
        then: Command,
    ) -> Option<()> {
        if in_the_way.is_empty() || flatten {
            return None;
        }
        let layers = listed(self.take(), in_the_way);
        let quoted: Vec<String> = layers.iter().map(|n| format!("{n:?}")).collect();
        self.info(format!(
            "{what} acts on the base tracks and layer{} {} play{} over them: flatten first?",
            if layers.len() > 1 { "s" } else { "" },
            quoted.join(", "),
            if layers.len() > 1 { "" } else { "s" },
        ));
        self.effects.push(Effect::OfferFlatten { layers, then });
        Some(())
    }

    /// The take with the layers `in_the_way` baked into its base (`Ok(None)`: none).
    fn flattened(&self, in_the_way: &[usize]) -> Result<Option<Take>, String> {
        if in_the_way.is_empty() {
            return Ok(None);
        }
        layer::flatten(self.take(), in_the_way)
            .map(Some)
            .map_err(|e| format!("flatten: {e}"))
    }

    /// The undo label's prefix for flattening `in_the_way` first.
    fn flatten_label(&self, in_the_way: &[usize]) -> String {
        let names = listed(self.take(), in_the_way);
        if names.is_empty() {
            String::new()
        } else {
            format!("flatten {}, ", names.join(", "))
        }
    }

    fn clean_feet(&mut self, flatten: bool) {
        let in_the_way = cleanup::layers_in_the_way(self.take());
        let then = Command::CleanFeet { flatten: true };
        if self
            .offer_flatten(&in_the_way, flatten, "cleanup", then)
            .is_some()
        {
            return;
        }
        let segment = self.doc.segment_start.is_some() || self.doc.segment_end.is_some();
        let params = CleanupParams {
            range: segment.then(|| (self.doc.segment_start.unwrap_or(0.0), self.doc.segment_end)),
            ..CleanupParams::default()
        };
        let flat = match self.flattened(&in_the_way) {
            Ok(f) => f,
            Err(e) => return self.error(format!("clean feet: {e}")),
        };
        let source = flat.as_ref().unwrap_or(self.take());
        let done = match cleanup::cleanup(source, &params) {
            Ok(d) => d,
            Err(e) => return self.error(format!("clean feet: {e}")),
        };
        let mut take = flat.unwrap_or_else(|| self.take().clone());
        if done.feet.is_empty() && in_the_way.is_empty() {
            self.motion.contacts = None;
            return self.info("clean feet: no foot contact found; nothing changed");
        }
        done.apply_to(&mut take);
        let label = format!("{}clean feet", self.flatten_label(&in_the_way));
        if let Err(e) = self.doc.edit::<String>(&label, |t| {
            *t = take;
            Ok(None)
        }) {
            return self.error(format!("clean feet: {e}"));
        }
        if !in_the_way.is_empty() {
            self.doc.selected_layer = None;
        }
        let n = done.contacts.len();
        let over = if segment { "the segment" } else { "the take" };
        self.info(format!(
            "cleaned feet over {over}: {n} contact{} pinned, ground at y = {:.3} m",
            if n == 1 { "" } else { "s" },
            done.ground
        ));
        self.motion.contacts = Some((done.contacts, self.doc.generation()));
    }

    fn make_cycle(&mut self, repeat: u32, in_place: bool, flatten: bool) {
        let (Some(start), Some(end)) = (self.doc.segment_start, self.doc.segment_end) else {
            return self.error("cycle: set a closed segment first (1 at its start, 2 at its end)");
        };
        let in_the_way = cycle::layers_in_the_way(self.take());
        let then = Command::MakeCycle {
            repeat,
            in_place,
            flatten: true,
        };
        if self
            .offer_flatten(&in_the_way, flatten, "a cycle", then)
            .is_some()
        {
            return;
        }
        let params = CycleParams {
            repeat,
            in_place,
            ..CycleParams::new(start, end)
        };
        let flat = match self.flattened(&in_the_way) {
            Ok(f) => f,
            Err(e) => return self.error(format!("cycle: {e}")),
        };
        let done = match cycle::cycle(flat.as_ref().unwrap_or(self.take()), &params) {
            Ok(d) => d,
            Err(e) => return self.error(format!("cycle: {e}")),
        };
        let label = format!("{}cycle", self.flatten_label(&in_the_way));
        let take = done.take;
        if let Err(e) = self.doc.edit::<String>(&label, |t| {
            *t = take;
            Ok(None)
        }) {
            return self.error(format!("cycle: {e}"));
        }
        // The old segment's times mean nothing in the loop clip, which starts at 0.
        self.doc.segment_start = None;
        self.doc.segment_end = None;
        self.doc.selected_layer = None;
        self.time = 0.0;
        self.motion.looping = true;
        let range = CycleRange {
            period: done.period,
            repeat,
        };
        self.motion.cycle = Some(range);
        let r = done.root_motion;
        self.info(format!(
            "cycle of {:.3} s × {repeat} ({:.3} s), root motion ({:.3}, {:.3}) m per repetition{}; loop on",
            done.period,
            range.end(),
            r.x,
            r.z,
            if in_place { ", in place" } else { "" }
        ));
    }

    fn retarget_to_rig(&mut self) {
        let Some(o) = self.retarget_offer() else {
            return self.info("retarget: the take already fits this rig");
        };
        let take = match retarget::retarget(self.take(), &o.from, &o.to) {
            Ok(t) => t,
            Err(e) => return self.error(format!("retarget: {e}")),
        };
        let label = format!("retarget to {}", o.to.name);
        if let Err(e) = self.doc.edit::<String>(&label, |t| {
            *t = take;
            Ok(None)
        }) {
            return self.error(format!("retarget: {e}"));
        }
        self.info(format!(
            "retargeted from {} to {}: legs ×{:.2}, arms ×{:.2}, torso ×{:.2}",
            o.from.name, o.to.name, o.ratios.leg, o.ratios.arm, o.ratios.torso
        ));
    }
}

#[cfg(test)]
#[path = "motion_tests.rs"]
mod tests;
