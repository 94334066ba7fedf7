//! The recorder: collects every sample of the grabbed effector at the source's rate, on the
//! source's own clock, and turns them into a track. No clock of its own, no I/O.

use glam::{DQuat, DVec3, Quat, Vec3};

use super::reduce::{reduce, Reduction};
use super::track::{in_bounds, MIN_KEY_GAP, TIME_BOUND};
use super::{Key, Track};

/// Samples of one recording. Times are the source's timestamps, made relative to the
/// first accepted sample, so the render loop's rate never changes the result.
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    origin: Option<f64>,
    samples: Vec<Key>,
    /// Samples refused (non-finite values, beyond the scene bounds, time not after the
    /// previous sample).
    rejected: usize,
}

impl Recorder {
    pub fn new() -> Recorder {
        Recorder::default()
    }

    /// Adds a sample taken at source time `t_source` (seconds). Returns false (and counts
    /// it) when the sample is not finite, lies beyond the scene bounds (±10 000 m) or is not
    /// later than the previous one (by at least [`MIN_KEY_GAP`]).
    pub fn push(&mut self, t_source: f64, pos: Vec3, rot: Quat) -> bool {
        self.push_f64(t_source, pos.as_dvec3(), rot.as_dquat())
    }

    /// [`Recorder::push`] at full precision.
    pub fn push_f64(&mut self, t_source: f64, pos: DVec3, rot: DQuat) -> bool {
        let len = rot.length();
        if !t_source.is_finite() || !in_bounds(pos) || !len.is_finite() || len < 1e-6 {
            self.rejected += 1;
            return false;
        }
        let origin = *self.origin.get_or_insert(t_source);
        let t = t_source - origin;
        if t > TIME_BOUND || self.samples.last().is_some_and(|k| t - k.t < MIN_KEY_GAP) {
            self.rejected += 1;
            return false;
        }
        self.samples.push(Key::new(t, pos, rot / len));
        true
    }

    /// The samples so far, times relative to the first one.
    pub fn samples(&self) -> &[Key] {
        &self.samples
    }

    /// The source time of the first sample.
    pub fn origin(&self) -> Option<f64> {
        self.origin
    }

    pub fn rejected(&self) -> usize {
        self.rejected
    }

    /// Recorded duration in seconds.
    pub fn duration(&self) -> f64 {
        self.samples.last().map_or(0.0, |k| k.t)
    }

    /// Reduces the samples to keys; `None` when nothing was recorded.
    pub fn finish(self, how: Reduction) -> Option<Track> {
        Track::new(reduce(&self.samples, how)).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_are_relative_to_the_first_sample_and_out_of_order_samples_are_refused() {
        let mut r = Recorder::new();
        assert!(r.push(100.0, Vec3::ZERO, Quat::IDENTITY));
        assert!(r.push(100.5, Vec3::X, Quat::IDENTITY));
        assert!(!r.push(100.5, Vec3::Y, Quat::IDENTITY));
        assert!(!r.push(100.2, Vec3::Y, Quat::IDENTITY));
        assert!(!r.push(101.0, Vec3::NAN, Quat::IDENTITY));
        assert!(!r.push(101.0, Vec3::new(0.0, 2e4, 0.0), Quat::IDENTITY));
        assert_eq!(r.rejected(), 4);
        let track = r.finish(Reduction::None).unwrap();
        assert_eq!(
            track.keys().iter().map(|k| k.t).collect::<Vec<_>>(),
            vec![0.0, 0.5]
        );
        assert!(Recorder::new().finish(Reduction::default()).is_none());
    }
}
