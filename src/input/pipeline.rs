//! The input stage shared by the editor, VR and the CLI: frame -> hand selection -> jitter
//! filter -> scene mapping, on the source's clock. Must not touch: devices, threads, files,
//! recording (callers feed the result to the recorder or the grab logic).

use crate::core::filter::{FilterParams, HandFilter};
use crate::core::hand::{HandFrame, HandSample, HandSelector, Handedness, SceneMapping};

/// Turns the frames of one source into the poses of the one hand that drives an effector.
#[derive(Clone, Debug)]
pub struct HandPipeline {
    selector: HandSelector,
    filter: Option<HandFilter>,
    pub mapping: SceneMapping,
    clock: SourceClock,
    /// Frames whose time was not after the previous frame's (dropped).
    pub out_of_order: u64,
}

impl HandPipeline {
    /// `want`: the side to follow (any when `None`); `filter`: `None` for raw positions.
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
        }
    }

    /// The followed hand of `frame`, filtered and mapped (its `t` on the source's clock made
    /// monotonic), or `None` when the frame has no such hand or is out of order.
    pub fn process(&mut self, frame: &HandFrame) -> Option<HandSample> {
        self.process_both(frame).map(|(_, filtered)| filtered)
    }

    /// Like [`Self::process`], also returning the selected sample before filtering (mapped
    /// with this pipeline's mapping, on the same clock).
    pub fn process_both(&mut self, frame: &HandFrame) -> Option<(HandSample, HandSample)> {
        let Some(t) = self.clock.map(frame.t) else {
            self.out_of_order += 1;
            return None;
        };
        let mut raw = *self.selector.select(frame)?;
        raw.t = t;
        raw.palm_scene = self.mapping.to_scene(raw.palm_source);
        let mut s = raw;
        if let Some(f) = self.filter.as_mut() {
            f.apply(&mut s);
            s.palm_scene = self.mapping.to_scene(s.palm_source);
        }
        Some((raw, s))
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
