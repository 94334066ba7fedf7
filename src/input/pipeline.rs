//! The input stage shared by the editor, VR and the CLI: frame -> hand selection -> jitter
//! filter -> scene mapping, on the source's clock, and the loss of the followed hand (DESIGN §4).
//! Must not touch: devices, threads, files, recording, grabs (callers feed the result to the
//! recorder or the grab logic, which decide what a loss means for them).

use crate::core::filter::{FilterParams, HandFilter};
use crate::core::hand::{HandFrame, HandSample, HandSelector, Handedness, SceneMapping};

/// Seconds without a sample of the followed side after which the hand is lost: a grab holds,
/// and the hand that comes back is a new hand (its filter resets, a grab takes a new offset).
/// Frames arrive every 7–14 ms (74–144 frames/s), so this is several missed frames.
pub const LOSS_AFTER: f64 = 0.1;

/// What one frame says about the followed hand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tracking {
    /// No hand has been followed yet (or the frame was out of order).
    Nothing,
    /// The followed side's sample (selected, filtered, mapped). `returned`: the first sample
    /// after a loss (gap of more than [`LOSS_AFTER`] on the source clock, or a new id): the
    /// filter was reset on it and a grab must take a new offset.
    Hand { sample: HandSample, returned: bool },
    /// No sample of the followed side in this frame. `since`: source time of its last sample;
    /// `lost`: more than [`LOSS_AFTER`] has passed since then (on this frame's time `t`).
    Missing { t: f64, since: f64, lost: bool },
}

impl Tracking {
    /// The sample, for a frame that has one.
    pub fn hand(&self) -> Option<HandSample> {
        match self {
            Tracking::Hand { sample, .. } => Some(*sample),
            _ => None,
        }
    }
}

/// Turns the frames of one source into the poses of the one hand that drives an effector.
#[derive(Clone, Debug)]
pub struct HandPipeline {
    selector: HandSelector,
    filter: Option<HandFilter>,
    pub mapping: SceneMapping,
    clock: SourceClock,
    /// Frames whose time was not after the previous frame's (dropped).
    pub out_of_order: u64,
    /// Time (source clock) and id of the followed side's last sample.
    last: Option<(f64, i64)>,
    /// The last sample before filtering (mapped, on the source clock).
    raw: Option<HandSample>,
}

impl HandPipeline {
    /// `want`: the side to follow (without it, the side of the first hand seen); `filter`:
    /// `None` for raw positions.
    pub fn new(
        want: Option<Handedness>,
        filter: Option<FilterParams>,
        mapping: SceneMapping,
    ) -> HandPipeline {
        HandPipeline {
            selector: HandSelector::new(want),
            filter: filter.map(HandFilter::new),
            mapping,
            clock: SourceClock::default(),
            out_of_order: 0,
            last: None,
            raw: None,
        }
    }

    /// The followed hand's last sample before filtering (mapped, on the source clock).
    pub fn raw(&self) -> Option<HandSample> {
        self.raw
    }

    /// Lets the next hand seen choose the side again (see [`HandSelector::forget_side`]); the
    /// hand then followed is a new hand (`returned`, its filter reset) if its id differs.
    pub fn forget_side(&mut self) {
        self.selector.forget_side();
    }

    /// The side followed (`None` until a hand was seen when no side was asked for).
    pub fn side(&self) -> Option<Handedness> {
        self.selector.side()
    }

    /// What `frame` says about the followed hand: its sample (filtered and mapped, its `t` on
    /// the source's clock made monotonic), flagged when it returns after a loss; or how long
    /// it has been missing.
    pub fn track(&mut self, frame: &HandFrame) -> Tracking {
        let Some(t) = self.clock.map(frame.t) else {
            self.out_of_order += 1;
            return Tracking::Nothing;
        };
        let Some(chosen) = self.selector.select(frame) else {
            return match self.last {
                None => Tracking::Nothing,
                Some((since, _)) => Tracking::Missing {
                    t,
                    since,
                    lost: t - since > LOSS_AFTER,
                },
            };
        };
        let mut raw = *chosen;
        raw.t = t;
        raw.palm_scene = self.mapping.to_scene(raw.palm_source);
        let returned = self
            .last
            .is_some_and(|(since, id)| id != raw.id || t - since > LOSS_AFTER);
        self.last = Some((t, raw.id));
        self.raw = Some(raw);
        let mut sample = raw;
        if let Some(f) = self.filter.as_mut() {
            if returned {
                f.reset();
            }
            f.apply(&mut sample);
            sample.palm_scene = self.mapping.to_scene(sample.palm_source);
        }
        Tracking::Hand { sample, returned }
    }

    /// The followed hand of `frame`, filtered and mapped (its `t` on the source's clock made
    /// monotonic), or `None` when the frame has no such hand or is out of order.
    pub fn process(&mut self, frame: &HandFrame) -> Option<HandSample> {
        self.track(frame).hand()
    }

    /// Like [`Self::process`], also returning the selected sample before filtering (mapped
    /// with this pipeline's mapping, on the same clock).
    pub fn process_both(&mut self, frame: &HandFrame) -> Option<(HandSample, HandSample)> {
        let filtered = self.process(frame)?;
        Some((self.raw?, filtered))
    }
}

/// Makes source times strictly increasing. A small step back (a reordered or repeated frame)
/// drops the frame; a jump back of more than [`SourceClock::RESTART`] seconds is a restarted
/// service, whose clock continues one nominal frame after the last time seen.
#[derive(Clone, Copy, Debug, Default)]
pub struct SourceClock {
    last_raw: Option<f64>,
    offset: f64,
}

impl SourceClock {
    pub const RESTART: f64 = 1.0;
    /// Assumed period of the first frame after a restart.
    pub const NOMINAL_PERIOD: f64 = 1.0 / 120.0;

    /// The monotonic time of a frame at raw source time `t`, or `None` to drop it.
    pub fn map(&mut self, t: f64) -> Option<f64> {
        if !t.is_finite() {
            return None;
        }
        let Some(last) = self.last_raw else {
            self.last_raw = Some(t);
            return Some(t);
        };
        if t > last {
            self.last_raw = Some(t);
            return Some(t + self.offset);
        }
        if last - t > Self::RESTART {
            self.offset += last - t + Self::NOMINAL_PERIOD;
            self.last_raw = Some(t);
            return Some(t + self.offset);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3};

    fn frame(t: f64, x: f32) -> HandFrame {
        HandFrame {
            t,
            hands: vec![HandSample {
                t,
                id: 1,
                handedness: Handedness::Left,
                palm_source: Vec3::new(x, 250.0, 0.0),
                palm_scene: Vec3::ZERO,
                rot: Quat::IDENTITY,
                grab: 0.0,
                pinch: 0.0,
            }],
        }
    }

    #[test]
    fn maps_the_filtered_position() {
        let mut p = HandPipeline::new(None, Some(FilterParams::default()), SceneMapping::default());
        let a = p.process(&frame(0.0, 0.0)).unwrap();
        assert!((a.palm_scene - Vec3::new(0.0, 1.0, 0.0)).length() < 1e-6);
        let b = p.process(&frame(0.01, 100.0)).unwrap();
        assert!(b.palm_source.x > 0.0 && b.palm_source.x < 100.0);
        assert_eq!(b.palm_scene, p.mapping.to_scene(b.palm_source));
        let mut right = HandPipeline::new(Some(Handedness::Right), None, SceneMapping::default());
        assert!(right.process(&frame(0.0, 0.0)).is_none());
    }

    fn hand(id: i64, handedness: Handedness, x: f32) -> HandSample {
        HandSample {
            t: 0.0,
            id,
            handedness,
            palm_source: Vec3::new(x, 250.0, 0.0),
            palm_scene: Vec3::ZERO,
            rot: Quat::IDENTITY,
            grab: 0.0,
            pinch: 0.0,
        }
    }

    /// Frames at 100 Hz from `t0` for `secs`, each with the hands `at(t)` gives.
    fn frames(t0: f64, secs: f64, at: impl Fn(f64) -> Vec<HandSample>) -> Vec<HandFrame> {
        let n = (secs * 100.0).round() as usize;
        (0..n)
            .map(|i| {
                let t = t0 + i as f64 * 0.01;
                let hands = at(t).into_iter().map(|h| HandSample { t, ..h }).collect();
                HandFrame { t, hands }
            })
            .collect()
    }

    #[test]
    fn a_followed_hand_lost_while_the_other_stays_visible_is_missing_not_swapped() {
        use Handedness::{Left, Right};
        let right = |x: f32| hand(3, Right, x);
        let left = hand(4, Left, -150.0);
        let mut stream = frames(0.0, 0.2, |t| vec![right(100.0 + t as f32)]);
        stream.extend(frames(0.2, 0.8, |t| vec![left, right(100.0 + t as f32)]));
        // The right hand is lost for 0.36 s while the left stays in view, then comes back
        // under a new id.
        stream.extend(frames(1.0, 0.36, |_| vec![left]));
        stream.extend(frames(1.36, 0.5, |_| vec![left, hand(9, Right, 120.0)]));
        let mut p = HandPipeline::new(None, Some(FilterParams::default()), SceneMapping::default());
        let mut returned_at = Vec::new();
        let mut missing = Vec::new();
        for f in &stream {
            match p.track(f) {
                Tracking::Hand { sample, returned } => {
                    assert_eq!(sample.handedness, Right, "at {}", f.t);
                    assert!(sample.palm_source.x > 90.0, "at {}: {sample:?}", f.t);
                    if returned {
                        returned_at.push((f.t, sample.id));
                    }
                }
                Tracking::Missing { t, since, lost } => {
                    assert!((since - 0.99).abs() < 1e-9, "since {since}");
                    assert_eq!(lost, t - 0.99 > LOSS_AFTER, "at {t}");
                    missing.push(t);
                }
                Tracking::Nothing => panic!("a hand was followed from the first frame"),
            }
        }
        assert_eq!(missing.len(), 36, "every frame of the loss");
        assert_eq!(returned_at.len(), 1);
        assert!((returned_at[0].0 - 1.36).abs() < 1e-9 && returned_at[0].1 == 9);
        assert_eq!(p.side(), Some(Right));
        // `process` (no loss information) never gives the left hand either.
        let mut p = HandPipeline::new(None, None, SceneMapping::default());
        let got: Vec<_> = stream.iter().filter_map(|f| p.process(f)).collect();
        assert_eq!(got.len(), stream.len() - 36);
        assert!(got.iter().all(|s| s.handedness == Right));
    }

    #[test]
    fn a_long_loss_returning_elsewhere_under_a_new_id_is_a_new_hand() {
        use Handedness::Right;
        // The right hand sweeps, is lost for 0.9 s (frames keep coming, empty), and is found
        // 300 mm away under a new id.
        let mut stream = frames(0.0, 1.0, |t| vec![hand(3, Right, (t * 50.0) as f32)]);
        stream.extend(frames(1.0, 0.9, |_| vec![]));
        stream.extend(frames(1.9, 0.5, |t| {
            vec![hand(11, Right, 350.0 + ((t - 1.9) * 20.0) as f32)]
        }));
        let mut p = HandPipeline::new(None, Some(FilterParams::default()), SceneMapping::default());
        let mut lost_frames = 0;
        let mut after = Vec::new();
        for f in &stream {
            match p.track(f) {
                Tracking::Missing { t, since, lost } => {
                    assert!((since - 0.99).abs() < 1e-9);
                    assert_eq!(lost, t - since > LOSS_AFTER, "at {t}");
                    lost_frames += usize::from(lost);
                }
                Tracking::Hand { sample, returned } if f.t >= 1.9 => after.push((sample, returned)),
                Tracking::Hand { returned, .. } => assert!(!returned, "at {}", f.t),
                Tracking::Nothing => panic!("at {}", f.t),
            }
        }
        assert!(
            lost_frames >= 80,
            "lost for the last 0.8 s of 0.9: {lost_frames} frames"
        );
        let (first, returned) = after[0];
        assert!(returned && first.id == 11);
        // The filter starts over on the new hand: its first output is the new raw position
        // and the next ones stay with it (no glide from where the hand vanished, at 50 mm).
        assert_eq!(first.palm_source.x, 350.0);
        assert_eq!(first.palm_scene, p.mapping.to_scene(first.palm_source));
        for (s, returned) in &after[1..] {
            assert!(!returned);
            assert!(s.palm_source.x >= 349.0, "{}", s.palm_source.x);
        }
    }

    #[test]
    fn the_filter_resets_when_the_same_hand_returns_after_a_loss() {
        use Handedness::Left;
        // A loss of 0.3 s: too short for the filter's own reset (0.5 s), long enough to be a
        // loss. The same id comes back 200 mm away.
        let mut stream = frames(0.0, 0.5, |_| vec![hand(2, Left, 0.0)]);
        stream.extend(frames(0.5, 0.3, |_| vec![]));
        stream.extend(frames(0.8, 0.2, |_| vec![hand(2, Left, 200.0)]));
        let mut p = HandPipeline::new(None, Some(FilterParams::default()), SceneMapping::default());
        let out: Vec<Tracking> = stream.iter().map(|f| p.track(f)).collect();
        let Tracking::Hand { sample, returned } = out[80] else {
            panic!("{:?}", out[80]);
        };
        assert!(returned);
        assert_eq!(sample.palm_source.x, 200.0, "not a glide from 0");
        assert!(out[81..]
            .iter()
            .all(|o| o.hand().unwrap().palm_source.x == 200.0));
        // A missed frame or two is not a loss: the filter keeps its state.
        let mut stream = frames(0.0, 0.5, |_| vec![hand(2, Left, 0.0)]);
        stream.extend(frames(0.5, 0.05, |_| vec![]));
        stream.extend(frames(0.55, 0.2, |_| vec![hand(2, Left, 200.0)]));
        let mut p = HandPipeline::new(None, Some(FilterParams::default()), SceneMapping::default());
        let out: Vec<Tracking> = stream.iter().map(|f| p.track(f)).collect();
        assert!(matches!(out[52], Tracking::Missing { lost: false, .. }));
        let Tracking::Hand { sample, returned } = out[55] else {
            panic!("{:?}", out[55]);
        };
        assert!(!returned);
        assert!(
            sample.palm_source.x > 0.0 && sample.palm_source.x < 200.0,
            "filtered"
        );
    }

    #[test]
    fn nothing_before_the_first_hand_or_for_a_frame_out_of_order() {
        let mut p = HandPipeline::new(Some(Handedness::Right), None, SceneMapping::default());
        assert_eq!(p.track(&frame(0.0, 0.0)), Tracking::Nothing, "left only");
        assert_eq!(p.side(), Some(Handedness::Right));
        let right = HandFrame {
            t: 0.01,
            hands: vec![HandSample {
                t: 0.01,
                ..hand(5, Handedness::Right, 10.0)
            }],
        };
        assert!(matches!(
            p.track(&right),
            Tracking::Hand {
                returned: false,
                ..
            }
        ));
        assert_eq!(p.track(&right), Tracking::Nothing, "the same time again");
        assert_eq!(p.out_of_order, 1);
        assert_eq!(
            p.track(&frame(0.02, 0.0)),
            Tracking::Missing {
                t: 0.02,
                since: 0.01,
                lost: false
            }
        );
    }

    #[test]
    fn clock_drops_reordered_frames_and_survives_a_restart() {
        let mut c = SourceClock::default();
        assert_eq!(c.map(100.0), Some(100.0));
        assert_eq!(c.map(100.01), Some(100.01));
        assert_eq!(c.map(100.01), None);
        assert_eq!(c.map(100.0), None);
        assert_eq!(c.map(f64::NAN), None);
        let t = c.map(0.5).unwrap();
        assert!((t - (100.01 + SourceClock::NOMINAL_PERIOD)).abs() < 1e-9);
        let t2 = c.map(0.6).unwrap();
        assert!((t2 - t - 0.1).abs() < 1e-9);
    }
}
