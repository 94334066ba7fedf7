//! VR grabbing and button events: hysteresis on triggers and pinches, and the mapping from
//! controller / hand-tracking states to [`VrEvent`]s. Must not touch: OpenXR actions or
//! spaces, the editor document or the clock (glam + std only; the session samples the
//! actions and feeds plain values in).
#![forbid(unsafe_code)]

use glam::Vec3;

use crate::core::hand::Handedness;

/// What one update of a detector did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Edge {
    None,
    Pressed,
    Released,
}

/// A press / release detector with hysteresis over a value where larger means more closed:
/// engages when the value reaches `on`, lets go when it falls to `off` (`off <= on`), and
/// keeps its state in between, so noise inside the band gives no edges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hysteresis {
    on: f32,
    off: f32,
    held: bool,
}

impl Hysteresis {
    /// A released detector. Thresholds given the wrong way round are swapped.
    pub fn new(on: f32, off: f32) -> Hysteresis {
        let (on, off) = if off > on { (off, on) } else { (on, off) };
        Hysteresis {
            on,
            off,
            held: false,
        }
    }

    /// Feeds one value; `None` or a value that is not finite means not tracked / inactive,
    /// which releases a held detector.
    pub fn update(&mut self, value: Option<f32>) -> Edge {
        match value.filter(|v| v.is_finite()) {
            None if self.held => {
                self.held = false;
                Edge::Released
            }
            None => Edge::None,
            Some(v) if !self.held && v >= self.on => {
                self.held = true;
                Edge::Pressed
            }
            Some(v) if self.held && v <= self.off => {
                self.held = false;
                Edge::Released
            }
            Some(_) => Edge::None,
        }
    }

    pub fn held(&self) -> bool {
        self.held
    }
}

/// Thumb-tip to index-tip distance at or below which a pinch engages, metres.
pub const PINCH_ON_M: f32 = 0.015;
/// Distance at or above which a pinch releases, metres.
pub const PINCH_OFF_M: f32 = 0.035;
/// Distance at and beyond which [`pinch_strength`] is 0, metres.
pub const PINCH_ZERO_M: f32 = 0.08;

/// Pinch detection from the thumb and index tips (XR_EXT_hand_tracking joint positions, any
/// one space, metres): a smaller distance is a tighter pinch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pinch {
    // Over the negated distance, so that larger means more closed.
    band: Hysteresis,
}

impl Pinch {
    pub fn new() -> Pinch {
        Pinch {
            band: Hysteresis::new(-PINCH_ON_M, -PINCH_OFF_M),
        }
    }

    /// Feeds one frame's tips; a missing or non-finite tip means the hand is not tracked
    /// (a held pinch releases).
    pub fn update(&mut self, thumb_tip: Option<Vec3>, index_tip: Option<Vec3>) -> Edge {
        let distance = match (thumb_tip, index_tip) {
            (Some(a), Some(b)) if a.is_finite() && b.is_finite() => Some(a.distance(b)),
            _ => None,
        };
        self.band.update(distance.map(|d| -d))
    }

    pub fn held(&self) -> bool {
        self.band.held()
    }
}

impl Default for Pinch {
    fn default() -> Pinch {
        Pinch::new()
    }
}

/// Pinch strength 0 ..= 1 from the tip distance (metres), like a tracker's `pinchStrength`:
/// 1 at or below [`PINCH_ON_M`], 0 at or beyond [`PINCH_ZERO_M`], linear in between; NaN
/// gives 0.
pub fn pinch_strength(distance: f32) -> f32 {
    if distance.is_nan() {
        return 0.0;
    }
    ((PINCH_ZERO_M - distance) / (PINCH_ZERO_M - PINCH_ON_M)).clamp(0.0, 1.0)
}

/// Trigger value (0 ..= 1) at or above which a controller grabs.
pub const TRIGGER_ON: f32 = 0.75;
/// Trigger value at or below which a grab ends.
pub const TRIGGER_OFF: f32 = 0.35;

/// Index of a hand in the per-hand arrays: left 0, right 1.
pub fn hand_index(hand: Handedness) -> usize {
    match hand {
        Handedness::Left => 0,
        Handedness::Right => 1,
    }
}

/// The hands in [`hand_index`] order.
pub const HANDS: [Handedness; 2] = [Handedness::Left, Handedness::Right];

/// One frame of controller action states, indexed by [`hand_index`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerSnapshot {
    /// Whether the hand's actions are active (a controller bound and the session focused).
    pub active: [bool; 2],
    /// Trigger value, 0 ..= 1.
    pub trigger: [f32; 2],
    /// A / X: start recording, or finish it.
    pub primary: [bool; 2],
    /// B / Y: play / pause.
    pub secondary: [bool; 2],
    /// Menu button: shows or hides the timeline panel.
    pub menu: bool,
}

/// What the VR input asks of the application.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VrEvent {
    Grab(Handedness),
    Release(Handedness),
    Record,
    TogglePlay,
    TogglePanel,
}

/// Controller action states -> events: each trigger through a [`Hysteresis`]
/// ([`TRIGGER_ON`] / [`TRIGGER_OFF`]), buttons on their rising edges only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerMapper {
    trigger: [Hysteresis; 2],
    primary: [bool; 2],
    secondary: [bool; 2],
    menu: bool,
}

impl ControllerMapper {
    pub fn new() -> ControllerMapper {
        ControllerMapper {
            trigger: [Hysteresis::new(TRIGGER_ON, TRIGGER_OFF); 2],
            primary: [false; 2],
            secondary: [false; 2],
            menu: false,
        }
    }

    /// The events of one frame, in this order: per hand (left, then right) `Grab` / `Release`;
    /// then `Record`, `TogglePlay`, `TogglePanel`. A button held across frames fires once.
    /// An inactive hand releases its grab and forgets its buttons without firing (a button
    /// still down when the hand comes back fires then). A NaN trigger counts as not tracked:
    /// it releases a grab, the hand's buttons still count. `Record` and `TogglePlay` fire at
    /// most once a frame, even when both hands press in the same frame.
    pub fn update(&mut self, s: &ControllerSnapshot) -> Vec<VrEvent> {
        let mut events = Vec::new();
        let mut record = false;
        let mut play = false;
        for hand in HANDS {
            let i = hand_index(hand);
            let active = s.active[i];
            let value = active.then_some(s.trigger[i]);
            match self.trigger[i].update(value) {
                Edge::Pressed => events.push(VrEvent::Grab(hand)),
                Edge::Released => events.push(VrEvent::Release(hand)),
                Edge::None => {}
            }
            record |= rising(&mut self.primary[i], active && s.primary[i]);
            play |= rising(&mut self.secondary[i], active && s.secondary[i]);
        }
        if record {
            events.push(VrEvent::Record);
        }
        if play {
            events.push(VrEvent::TogglePlay);
        }
        if rising(&mut self.menu, s.menu) {
            events.push(VrEvent::TogglePanel);
        }
        events
    }

    /// Whether `hand`'s trigger holds a grab.
    pub fn grabbing(&self, hand: Handedness) -> bool {
        self.trigger[hand_index(hand)].held()
    }
}

impl Default for ControllerMapper {
    fn default() -> ControllerMapper {
        ControllerMapper::new()
    }
}

/// Stores `now` and says whether it went from up to down.
fn rising(previous: &mut bool, now: bool) -> bool {
    let fired = now && !*previous;
    *previous = now;
    fired
}

/// Tracked hands (XR_EXT_hand_tracking) -> grab events, one [`Pinch`] per hand.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HandMapper {
    pinch: [Pinch; 2],
}

impl HandMapper {
    pub fn new() -> HandMapper {
        HandMapper::default()
    }

    /// One frame of one hand's tips (`None`: the joint is not tracked): `Grab` when a pinch
    /// engages, `Release` when it lets go or tracking is lost while pinching.
    pub fn update(
        &mut self,
        hand: Handedness,
        thumb_tip: Option<Vec3>,
        index_tip: Option<Vec3>,
    ) -> Option<VrEvent> {
        match self.pinch[hand_index(hand)].update(thumb_tip, index_tip) {
            Edge::Pressed => Some(VrEvent::Grab(hand)),
            Edge::Released => Some(VrEvent::Release(hand)),
            Edge::None => None,
        }
    }

    /// Whether `hand` holds a pinch.
    pub fn grabbing(&self, hand: Handedness) -> bool {
        self.pinch[hand_index(hand)].held()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two tips `distance` metres apart along an oblique direction.
    fn tips(distance: f32) -> (Option<Vec3>, Option<Vec3>) {
        let thumb = Vec3::new(0.12, 1.31, 1.05);
        let dir = Vec3::new(0.3, -0.5, 0.8).normalize();
        (Some(thumb), Some(thumb + dir * distance))
    }

    fn active_both() -> ControllerSnapshot {
        ControllerSnapshot {
            active: [true; 2],
            ..ControllerSnapshot::default()
        }
    }

    #[test]
    fn hysteresis_keeps_its_state_inside_the_band() {
        let mut h = Hysteresis::new(0.75, 0.35);
        let inside = [0.36, 0.5, 0.74, 0.4, 0.7, 0.5];
        for v in inside {
            assert_eq!(
                h.update(Some(v)),
                Edge::None,
                "released stays released at {v}"
            );
        }
        assert!(!h.held());
        assert_eq!(
            h.update(Some(0.75)),
            Edge::Pressed,
            "on threshold is inclusive"
        );
        assert_eq!(h.update(Some(0.9)), Edge::None);
        for v in inside {
            assert_eq!(h.update(Some(v)), Edge::None, "held stays held at {v}");
        }
        assert!(h.held());
        assert_eq!(
            h.update(Some(0.35)),
            Edge::Released,
            "off threshold is inclusive"
        );
        assert_eq!(h.update(Some(0.0)), Edge::None);
        // Thresholds swapped on construction behave the same.
        let mut s = Hysteresis::new(0.35, 0.75);
        assert_eq!(s.update(Some(0.5)), Edge::None);
        assert_eq!(s.update(Some(0.8)), Edge::Pressed);
        assert_eq!(s.update(Some(0.5)), Edge::None);
    }

    #[test]
    fn oscillation_in_the_band_gives_no_edges() {
        let (on, off) = (0.75, 0.35);
        for start_held in [false, true] {
            let mut h = Hysteresis::new(on, off);
            if start_held {
                assert_eq!(h.update(Some(1.0)), Edge::Pressed);
            }
            let mut edges = 0;
            for k in 0..1000 {
                let phase = k as f32 * 0.37;
                let v = off + (on - off) * (0.5 + 0.49 * phase.sin());
                if h.update(Some(v)) != Edge::None {
                    edges += 1;
                }
            }
            assert_eq!(edges, 0);
            assert_eq!(h.held(), start_held);
        }
    }

    #[test]
    fn tracking_loss_releases_once() {
        let mut h = Hysteresis::new(0.75, 0.35);
        assert_eq!(h.update(None), Edge::None, "nothing to release");
        assert_eq!(h.update(Some(0.8)), Edge::Pressed);
        assert_eq!(h.update(None), Edge::Released);
        assert_eq!(h.update(None), Edge::None);
        assert_eq!(
            h.update(Some(0.6)),
            Edge::None,
            "coming back inside the band"
        );
        assert_eq!(h.update(Some(0.8)), Edge::Pressed);
        assert_eq!(
            h.update(Some(f32::NAN)),
            Edge::Released,
            "NaN is not tracked"
        );
        assert_eq!(h.update(Some(f32::INFINITY)), Edge::None);
    }

    #[test]
    fn pinch_thresholds_are_in_metres() {
        let mut p = Pinch::new();
        let mut feed = |d: f32| {
            let (a, b) = tips(d);
            p.update(a, b)
        };
        assert_eq!(feed(0.05), Edge::None);
        assert_eq!(
            feed(PINCH_ON_M + 0.002),
            Edge::None,
            "17 mm is not yet a pinch"
        );
        assert_eq!(feed(PINCH_ON_M - 0.001), Edge::Pressed);
        assert_eq!(feed(0.0), Edge::None);
        assert_eq!(
            feed(PINCH_OFF_M - 0.002),
            Edge::None,
            "33 mm still pinching"
        );
        assert_eq!(feed(PINCH_OFF_M + 0.001), Edge::Released);
        assert_eq!(
            feed(PINCH_OFF_M - 0.002),
            Edge::None,
            "no re-engage inside the band"
        );
        assert_eq!(feed(PINCH_ON_M - 0.001), Edge::Pressed);
        let (thumb, _) = tips(0.0);
        assert_eq!(p.update(thumb, None), Edge::Released, "index tip lost");
        assert_eq!(p.update(thumb, Some(Vec3::NAN)), Edge::None);
        assert!(!p.held());
    }

    #[test]
    fn pinch_strength_is_linear_and_clamped() {
        let reference = |d: f32| {
            if d <= PINCH_ON_M {
                1.0
            } else if d >= PINCH_ZERO_M {
                0.0
            } else {
                1.0 - (d - PINCH_ON_M) / (PINCH_ZERO_M - PINCH_ON_M)
            }
        };
        let mut last = 2.0;
        for k in 0..=120 {
            let d = -0.01 + k as f32 * 0.001;
            let s = pinch_strength(d);
            assert!((s - reference(d)).abs() < 1e-5, "{d}: {s}");
            assert!((0.0..=1.0).contains(&s) && s <= last, "monotonic at {d}");
            last = s;
        }
        assert_eq!(pinch_strength(PINCH_ON_M), 1.0);
        assert_eq!(pinch_strength(PINCH_ZERO_M), 0.0);
        assert_eq!(pinch_strength(f32::NAN), 0.0);
        assert_eq!(pinch_strength(f32::INFINITY), 0.0);
    }

    #[test]
    fn buttons_fire_on_rising_edges_only() {
        let mut m = ControllerMapper::new();
        let mut s = active_both();
        assert!(m.update(&s).is_empty());
        s.primary[hand_index(Handedness::Right)] = true;
        assert_eq!(m.update(&s), vec![VrEvent::Record]);
        assert!(m.update(&s).is_empty(), "held across frames fires once");
        assert!(m.update(&s).is_empty());
        s.primary = [false; 2];
        assert!(m.update(&s).is_empty(), "release fires nothing");
        s.primary[hand_index(Handedness::Left)] = true;
        s.secondary[hand_index(Handedness::Right)] = true;
        s.menu = true;
        assert_eq!(
            m.update(&s),
            vec![VrEvent::Record, VrEvent::TogglePlay, VrEvent::TogglePanel]
        );
        assert!(m.update(&s).is_empty());
        // The other hand pressing while the first still holds is its own edge...
        s.secondary[hand_index(Handedness::Left)] = true;
        assert_eq!(m.update(&s), vec![VrEvent::TogglePlay]);
        // ...but both hands pressing in one frame toggle once.
        let mut m = ControllerMapper::new();
        let mut s = active_both();
        s.primary = [true; 2];
        assert_eq!(m.update(&s), vec![VrEvent::Record]);
    }

    #[test]
    fn inactive_hand_resets_without_firing() {
        let mut m = ControllerMapper::new();
        let mut s = active_both();
        let l = hand_index(Handedness::Left);
        s.primary[l] = true;
        s.trigger[l] = 0.9;
        assert_eq!(
            m.update(&s),
            vec![VrEvent::Grab(Handedness::Left), VrEvent::Record]
        );
        s.active[l] = false;
        assert_eq!(m.update(&s), vec![VrEvent::Release(Handedness::Left)]);
        assert!(m.update(&s).is_empty(), "still inactive: nothing more");
        assert!(!m.grabbing(Handedness::Left));
        // Back with the button and trigger still down: both count as new presses.
        s.active[l] = true;
        assert_eq!(
            m.update(&s),
            vec![VrEvent::Grab(Handedness::Left), VrEvent::Record]
        );
    }

    #[test]
    fn hands_are_independent() {
        let mut m = ControllerMapper::new();
        let mut s = active_both();
        let (l, r) = (hand_index(Handedness::Left), hand_index(Handedness::Right));
        s.trigger[r] = 0.8;
        assert_eq!(m.update(&s), vec![VrEvent::Grab(Handedness::Right)]);
        s.trigger[l] = 0.8;
        assert_eq!(m.update(&s), vec![VrEvent::Grab(Handedness::Left)]);
        assert!(m.grabbing(Handedness::Left) && m.grabbing(Handedness::Right));
        s.trigger[r] = 0.5;
        assert!(m.update(&s).is_empty(), "inside the band");
        s.trigger[r] = 0.2;
        assert_eq!(m.update(&s), vec![VrEvent::Release(Handedness::Right)]);
        assert!(m.grabbing(Handedness::Left) && !m.grabbing(Handedness::Right));
        s.active[r] = false;
        s.trigger[r] = 1.0;
        assert!(
            m.update(&s).is_empty(),
            "an inactive hand's trigger is ignored"
        );
        assert!(m.grabbing(Handedness::Left));
    }

    #[test]
    fn nan_trigger_counts_as_inactive() {
        let mut m = ControllerMapper::new();
        let mut s = active_both();
        let r = hand_index(Handedness::Right);
        s.trigger[r] = f32::NAN;
        assert!(m.update(&s).is_empty(), "NaN never grabs");
        s.trigger[r] = 0.9;
        assert_eq!(m.update(&s), vec![VrEvent::Grab(Handedness::Right)]);
        s.trigger[r] = f32::NAN;
        s.secondary[r] = true;
        assert_eq!(
            m.update(&s),
            vec![VrEvent::Release(Handedness::Right), VrEvent::TogglePlay],
            "released; the buttons still count"
        );
        assert!(m.update(&s).is_empty());
    }

    #[test]
    fn hand_mapper_pinches_per_hand() {
        let mut m = HandMapper::new();
        let (near_a, near_b) = tips(0.005);
        let (far_a, far_b) = tips(0.06);
        assert_eq!(m.update(Handedness::Left, far_a, far_b), None);
        assert_eq!(
            m.update(Handedness::Left, near_a, near_b),
            Some(VrEvent::Grab(Handedness::Left))
        );
        assert_eq!(m.update(Handedness::Right, far_a, far_b), None);
        assert!(m.grabbing(Handedness::Left) && !m.grabbing(Handedness::Right));
        assert_eq!(
            m.update(Handedness::Right, near_a, near_b),
            Some(VrEvent::Grab(Handedness::Right))
        );
        assert_eq!(
            m.update(Handedness::Left, None, None),
            Some(VrEvent::Release(Handedness::Left))
        );
        assert_eq!(m.update(Handedness::Left, None, None), None);
        assert!(m.grabbing(Handedness::Right));
        assert_eq!(
            m.update(Handedness::Right, far_a, far_b),
            Some(VrEvent::Release(Handedness::Right))
        );
    }
}
