//! The 1€ jitter filter (Casiez, Roussel, Vogel, CHI 2012) for hand positions and rotations,
//! driven by the stream's own timestamps. Must not touch: clocks, devices, files (glam + std).
//!
//! Per sample with period `te` (seconds since the previous sample):
//! `alpha(fc) = r / (r + 1)` with `r = 2π·fc·te`;
//! `dx = (x - x̂_prev) / te`, `dx̂ = dx̂_prev + alpha(d_cutoff)·(dx - dx̂_prev)`;
//! `fc = min_cutoff + beta·|dx̂|`; `x̂ = x̂_prev + alpha(fc)·(x - x̂_prev)`.
//! The first sample is returned unchanged (with `dx̂ = 0`).

use glam::{DVec3, Quat, Vec3};

use super::hand::HandSample;

/// How the adaptive cutoff is shared between the three axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterMode {
    /// One scalar filter per axis, exactly as the authors' reference implementation.
    Axis,
    /// One cutoff for all axes from the norm of the smoothed velocity vector: the result does
    /// not depend on how the tracker is turned. Rotations use this cutoff too.
    Vector,
}

impl FilterMode {
    pub fn from_name(name: &str) -> Option<FilterMode> {
        match name {
            "axis" => Some(FilterMode::Axis),
            "vector" => Some(FilterMode::Vector),
            _ => None,
        }
    }
}

/// Filter parameters. Positions are in the source's millimetres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterParams {
    /// Cutoff at rest, Hz (> 0). Lower: less jitter at rest, more lag when slow.
    pub min_cutoff: f32,
    /// Cutoff increase per unit of speed, Hz per (mm/s) (>= 0). Higher: less lag when fast.
    pub beta: f32,
    /// Cutoff of the velocity estimate, Hz (> 0).
    pub d_cutoff: f32,
    pub mode: FilterMode,
}

impl FilterParams {
    /// Tuned on `cargo bench --bench filter_tuning` (table in `docs/input.md`).
    pub const DEFAULT_MIN_CUTOFF: f32 = 0.5;
    pub const DEFAULT_BETA: f32 = 0.02;
    pub const DEFAULT_D_CUTOFF: f32 = 8.0;

    /// Checks the ranges; the error names the offending parameter.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.min_cutoff.is_finite() && self.min_cutoff > 0.0) {
            return Err(format!(
                "min_cutoff must be a positive number of Hz, got {}",
                self.min_cutoff
            ));
        }
        if !(self.beta.is_finite() && self.beta >= 0.0) {
            return Err(format!("beta must be a number >= 0, got {}", self.beta));
        }
        if !(self.d_cutoff.is_finite() && self.d_cutoff > 0.0) {
            return Err(format!(
                "d_cutoff must be a positive number of Hz, got {}",
                self.d_cutoff
            ));
        }
        Ok(())
    }
}

impl Default for FilterParams {
    fn default() -> FilterParams {
        FilterParams {
            min_cutoff: Self::DEFAULT_MIN_CUTOFF,
            beta: Self::DEFAULT_BETA,
            d_cutoff: Self::DEFAULT_D_CUTOFF,
            mode: FilterMode::Vector,
        }
    }
}

/// Smoothing factor of a first-order low-pass with cutoff `cutoff` Hz at period `te` s.
#[inline]
pub fn smoothing_factor(te: f64, cutoff: f64) -> f64 {
    let r = std::f64::consts::TAU * cutoff * te;
    r / (r + 1.0)
}

/// One stream of positions (and optionally rotations) through the 1€ filter.
#[derive(Clone, Copy, Debug)]
pub struct OneEuro {
    pub params: FilterParams,
    state: Option<State>,
}

#[derive(Clone, Copy, Debug)]
struct State {
    t: f64,
    /// Last output and smoothed velocity, in doubles like the reference implementation.
    x: DVec3,
    dx: DVec3,
    rot: Quat,
}

impl OneEuro {
    pub fn new(params: FilterParams) -> OneEuro {
        OneEuro {
            params,
            state: None,
        }
    }

    /// Forgets the history: the next sample is returned unchanged.
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// Time of the last sample taken, if any.
    pub fn last_time(&self) -> Option<f64> {
        self.state.map(|s| s.t)
    }

    /// Filters position `x` at stream time `t` (seconds). A sample that is not after the
    /// previous one (or has a non-finite time or position) is not taken: the previous
    /// output is returned and the state is unchanged.
    pub fn filter(&mut self, t: f64, x: Vec3) -> Vec3 {
        self.filter_pose(t, x, Quat::IDENTITY).0
    }

    /// Filters a position and a rotation with the same adaptive cutoff (the rotation
    /// through slerp along the shorter arc). Rotations must be unit quaternions.
    pub fn filter_pose(&mut self, t: f64, x: Vec3, rot: Quat) -> (Vec3, Quat) {
        let Some(s) = self.state.as_mut() else {
            if t.is_finite() && x.is_finite() && rot.is_finite() {
                self.state = Some(State {
                    t,
                    x: x.as_dvec3(),
                    dx: DVec3::ZERO,
                    rot,
                });
            }
            return (x, rot);
        };
        let te = t - s.t;
        if !(te > 0.0 && te.is_finite() && x.is_finite() && rot.is_finite()) {
            return (s.x.as_vec3(), s.rot);
        }
        let x = x.as_dvec3();
        let p = &self.params;
        let (min_cutoff, beta) = (p.min_cutoff as f64, p.beta as f64);
        let a_d = smoothing_factor(te, p.d_cutoff as f64);
        let dx = (x - s.x) / te;
        let dx_hat = a_d * dx + (1.0 - a_d) * s.dx;
        let (x_hat, a_rot) = match p.mode {
            FilterMode::Axis => {
                let r =
                    (DVec3::splat(min_cutoff) + dx_hat.abs() * beta) * (std::f64::consts::TAU * te);
                let a = r / (r + DVec3::ONE);
                // Rotations have no axes of their own: they use the speed's cutoff.
                let a_rot = smoothing_factor(te, min_cutoff + beta * dx_hat.length());
                (a * x + (DVec3::ONE - a) * s.x, a_rot)
            }
            FilterMode::Vector => {
                let a = smoothing_factor(te, min_cutoff + beta * dx_hat.length());
                (a * x + (1.0 - a) * s.x, a)
            }
        };
        let rot_hat = s.rot.slerp(rot, a_rot as f32);
        *s = State {
            t,
            x: x_hat,
            dx: dx_hat,
            rot: rot_hat,
        };
        (x_hat.as_vec3(), rot_hat)
    }
}

/// A hand's filter with the resets of §3.6: a gap of more than [`HandFilter::LOST_AFTER`]
/// seconds or a new hand id starts over (the first sample after a reset is unchanged).
#[derive(Clone, Copy, Debug)]
pub struct HandFilter {
    filter: OneEuro,
    id: Option<i64>,
}

impl HandFilter {
    /// Seconds without the hand after which its filter resets.
    pub const LOST_AFTER: f64 = 0.5;

    pub fn new(params: FilterParams) -> HandFilter {
        HandFilter {
            filter: OneEuro::new(params),
            id: None,
        }
    }

    pub fn params(&self) -> FilterParams {
        self.filter.params
    }

    /// Starts over: the next sample is returned unchanged (a hand found again after a loss).
    pub fn reset(&mut self) {
        self.filter.reset();
        self.id = None;
    }

    /// Filters `sample.palm_source` and `sample.rot` in place; `palm_scene` is left for the
    /// caller to remap from the filtered position.
    pub fn apply(&mut self, sample: &mut HandSample) {
        let gap = self.filter.last_time().map(|t0| sample.t - t0);
        if self.id != Some(sample.id) || gap.is_some_and(|g| g > Self::LOST_AFTER) {
            self.filter.reset();
            self.id = Some(sample.id);
        }
        let (x, rot) = self
            .filter
            .filter_pose(sample.t, sample.palm_source, sample.rot);
        sample.palm_source = x;
        sample.rot = rot;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::hand::Handedness;

    fn params(mode: FilterMode) -> FilterParams {
        FilterParams {
            min_cutoff: 1.0,
            beta: 0.05,
            d_cutoff: 1.0,
            mode,
        }
    }

    #[test]
    fn first_output_is_the_first_input_and_constants_stay_constant() {
        for mode in [FilterMode::Axis, FilterMode::Vector] {
            let mut f = OneEuro::new(params(mode));
            let p = Vec3::new(1.0, -2.0, 3.0);
            assert_eq!(f.filter(10.0, p), p);
            for i in 1..100 {
                assert!((f.filter(10.0 + i as f64 / 120.0, p) - p).length() < 1e-6);
            }
        }
    }

    #[test]
    fn repeated_or_backward_timestamps_are_ignored_without_nan() {
        let mut f = OneEuro::new(params(FilterMode::Vector));
        f.filter(0.0, Vec3::ZERO);
        let a = f.filter(0.01, Vec3::X);
        assert_eq!(f.filter(0.01, Vec3::splat(100.0)), a);
        assert_eq!(f.filter(0.005, Vec3::splat(100.0)), a);
        assert_eq!(f.filter(f64::NAN, Vec3::splat(100.0)), a);
        assert_eq!(f.filter(0.02, Vec3::NAN), a);
        assert!(f.filter(0.02, Vec3::X).is_finite());
    }

    #[test]
    fn vector_mode_is_rotation_invariant() {
        let turn = Quat::from_rotation_arc(Vec3::X, Vec3::new(1.0, 1.0, 1.0).normalize());
        let mut a = OneEuro::new(params(FilterMode::Vector));
        let mut b = OneEuro::new(params(FilterMode::Vector));
        for i in 0..200 {
            let t = i as f64 / 120.0;
            let x = Vec3::new((t * 7.0).sin() as f32 * 80.0, (i % 3) as f32, 0.0);
            let fa = a.filter(t, x);
            let fb = b.filter(t, turn * x);
            assert!((turn * fa - fb).length() < 1e-3, "step {i}: {fa} vs {fb}");
        }
    }

    #[test]
    fn rotations_follow_the_shorter_arc_and_stay_unit() {
        let mut f = OneEuro::new(params(FilterMode::Vector));
        let q0 = Quat::from_rotation_y(0.1);
        f.filter_pose(0.0, Vec3::ZERO, q0);
        // The same orientation as rotation_y(-0.1) with the opposite sign.
        let q1 = -Quat::from_rotation_y(-0.1);
        let (_, r) = f.filter_pose(0.01, Vec3::ZERO, q1);
        assert!((r.length() - 1.0).abs() < 1e-5);
        let angle = r.angle_between(Quat::IDENTITY);
        assert!(angle < 0.1 + 1e-4, "went the long way: {angle}");
    }

    fn sample(t: f64, id: i64, x: f32) -> HandSample {
        HandSample {
            t,
            id,
            handedness: Handedness::Right,
            palm_source: Vec3::new(x, 0.0, 0.0),
            palm_scene: Vec3::ZERO,
            rot: Quat::IDENTITY,
            grab: 0.0,
            pinch: 0.0,
        }
    }

    #[test]
    fn hand_filter_resets_on_a_gap_or_a_new_id() {
        let mut f = HandFilter::new(params(FilterMode::Vector));
        let mut s = sample(0.0, 1, 0.0);
        f.apply(&mut s);
        let mut s = sample(0.01, 1, 100.0);
        f.apply(&mut s);
        assert!(s.palm_source.x < 100.0, "smoothed");
        let mut s = sample(0.02, 2, 100.0);
        f.apply(&mut s);
        assert_eq!(s.palm_source.x, 100.0, "new id resets");
        let mut s = sample(0.4, 2, 0.0);
        f.apply(&mut s);
        assert!(s.palm_source.x > 0.0, "0.38 s gap keeps the state");
        let mut s = sample(0.91, 2, 50.0);
        f.apply(&mut s);
        assert_eq!(s.palm_source.x, 50.0, "0.51 s gap resets");
    }

    #[test]
    fn params_are_validated_by_name() {
        assert!(FilterParams::default().validate().is_ok());
        let bad = FilterParams {
            min_cutoff: 0.0,
            ..FilterParams::default()
        };
        assert!(bad.validate().unwrap_err().contains("min_cutoff"));
        let bad = FilterParams {
            beta: -1.0,
            ..FilterParams::default()
        };
        assert!(bad.validate().unwrap_err().contains("beta"));
        let bad = FilterParams {
            d_cutoff: f32::NAN,
            ..FilterParams::default()
        };
        assert!(bad.validate().unwrap_err().contains("d_cutoff"));
    }
}
