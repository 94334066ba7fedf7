//! The built-in demo take: a few seconds of a simple dance for every effector, generated from
//! the rig's rest positions so that it fits whichever humanoid plays it. Pure.

use std::f64::consts::TAU;

use glam::{DQuat, DVec3};

use super::recorder::Recorder;
use super::reduce::Reduction;
use super::{Effector, Take};

/// Rest positions of the effectors in scene space (metres), indexed by [`Effector::index`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestTargets(pub [DVec3; 6]);

impl Default for RestTargets {
    /// A 1.7 m humanoid standing at the origin, facing +Z, arms hanging.
    fn default() -> Self {
        RestTargets([
            DVec3::new(0.25, 0.85, 0.0),
            DVec3::new(-0.25, 0.85, 0.0),
            DVec3::new(0.1, 0.08, 0.0),
            DVec3::new(-0.1, 0.08, 0.0),
            DVec3::new(0.0, 1.6, 1.0),
            DVec3::new(0.0, 0.95, 0.0),
        ])
    }
}

/// Length of the demo, seconds.
pub const DURATION: f64 = 8.0;
/// Sampling rate of the generated motion before key reduction, Hz.
const RATE: f64 = 120.0;

/// Position and rotation of `e` at time `t` of the dance (beat = 0.5 s).
fn dance(e: Effector, rest: &RestTargets, t: f64) -> (DVec3, DQuat) {
    let r = rest.0[e.index()];
    let beat = t / 0.5;
    let sway = (TAU * t / 2.0).sin();
    // Ease in and out of the dance over the first and last half second.
    let env = (t / 0.5).min((DURATION - t) / 0.5).clamp(0.0, 1.0);
    let env = env * env * (3.0 - 2.0 * env);
    let side = |e: Effector| {
        if matches!(e, Effector::LeftHand | Effector::LeftFoot) {
            1.0
        } else {
            -1.0
        }
    };
    match e {
        Effector::Root => {
            let bounce = -0.03 * (1.0 - (TAU * beat).cos()) / 2.0;
            let p = r + DVec3::new(0.06 * sway, bounce, 0.0) * env;
            (p, DQuat::from_rotation_y(0.2 * sway * env))
        }
        Effector::LeftHand | Effector::RightHand => {
            let s = side(e);
            // Circles in front of the chest, the two hands in opposite phase.
            let centre = DVec3::new(s * 0.3, r.y + 0.45, 0.3);
            let phase = TAU * t / 2.0 + if s > 0.0 { 0.0 } else { TAU / 2.0 };
            let circle = DVec3::new(
                s * 0.12 * phase.cos(),
                0.15 * phase.sin(),
                0.05 * phase.cos(),
            );
            let p = r.lerp(centre + circle, env);
            (p, DQuat::from_rotation_z(s * 0.4 * phase.sin() * env))
        }
        Effector::LeftFoot | Effector::RightFoot => {
            let s = side(e);
            // Alternate steps on the beat: lift, tap outwards, return.
            let own = (beat + if s > 0.0 { 0.0 } else { 1.0 }) % 2.0;
            let lift = if own < 1.0 {
                (std::f64::consts::PI * own).sin()
            } else {
                0.0
            };
            let p = r + DVec3::new(s * 0.08 * lift, 0.12 * lift, 0.05 * lift) * env;
            (p, DQuat::from_rotation_x(-0.3 * lift * env))
        }
        Effector::Head => {
            let p = r + DVec3::new(
                0.4 * (TAU * t / 4.0).sin(),
                0.15 * (TAU * t / 2.0).sin(),
                0.0,
            ) * env;
            (p, DQuat::IDENTITY)
        }
    }
}

/// The demo take, sampled at 120 Hz and reduced with the default (bounded) reduction.
pub fn demo_take(rest: &RestTargets) -> Take {
    let mut take = Take::new("demo");
    let n = (DURATION * RATE).round() as usize;
    for e in Effector::ALL {
        let mut rec = Recorder::new();
        for i in 0..=n {
            let t = i as f64 / RATE;
            let (p, q) = dance(e, rest, t);
            rec.push_f64(t, p, q);
        }
        if let Some(track) = rec.finish(Reduction::default()) {
            take.set_track(e, track);
        }
    }
    take
}
