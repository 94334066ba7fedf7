//! Scripted motion of the two hands/controllers (`AIRPUPPET_XR_HEADLESS_MOTION=FILE.json`):
//! parsing, validation and sampling at a time in seconds since xrBeginSession. Poses are
//! in STAGE space. It must not know about actions, spaces or sessions.

use std::path::Path;

use openxr_sys as xr;
use serde::Deserialize;

use crate::util::{lerp, qnorm, slerp, v3, IDENTITY};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct KeyIn {
    t: f64,
    pos: [f32; 3],
    rot: Option<[f32; 4]>,
    #[serde(default)]
    trigger: f32,
    #[serde(default)]
    squeeze: f32,
    #[serde(default)]
    a: bool,
    #[serde(default)]
    b: bool,
    #[serde(default)]
    menu: bool,
    #[serde(default)]
    thumbstick: [f32; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileIn {
    #[serde(default)]
    left: Vec<KeyIn>,
    #[serde(default)]
    right: Vec<KeyIn>,
}

/// A key of the motion file: the hand at time `t`.
#[derive(Clone, Copy, Debug)]
struct Key {
    t: f64,
    hand: HandSample,
}

/// One hand at one moment.
#[derive(Clone, Copy, Debug)]
pub struct HandSample {
    pub pose: xr::Posef,
    /// 0..1; also the hand-tracking pinch amount.
    pub trigger: f32,
    pub squeeze: f32,
    pub a: bool,
    pub b: bool,
    pub menu: bool,
    /// The thumbstick's deflection `[x, y]`, each -1..1 (up and right are positive).
    pub thumbstick: [f32; 2],
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Hand {
    Left,
    Right,
}

/// Where a hand rests without a motion file: near the hips, nothing pressed.
pub fn rest(hand: Hand) -> HandSample {
    let x = match hand {
        Hand::Left => -0.2,
        Hand::Right => 0.2,
    };
    HandSample {
        pose: xr::Posef {
            orientation: IDENTITY.orientation,
            position: v3(x, 0.95, -0.1),
        },
        trigger: 0.0,
        squeeze: 0.0,
        a: false,
        b: false,
        menu: false,
        thumbstick: [0.0, 0.0],
    }
}

#[derive(Default, Debug)]
pub struct Motion {
    left: Vec<Key>,
    right: Vec<Key>,
}

fn convert(keys: Vec<KeyIn>, side: &str) -> Result<Vec<Key>, String> {
    let mut out: Vec<Key> = Vec::with_capacity(keys.len());
    for (i, k) in keys.into_iter().enumerate() {
        if !k.t.is_finite() || k.t < 0.0 {
            return Err(format!("{side}[{i}].t must be a non-negative number"));
        }
        if let Some(prev) = out.last() {
            if k.t < prev.t {
                return Err(format!("{side}[{i}].t goes back in time"));
            }
        }
        if k.pos.iter().any(|v| !v.is_finite()) {
            return Err(format!("{side}[{i}].pos must be finite"));
        }
        let rot = k.rot.unwrap_or([0.0, 0.0, 0.0, 1.0]);
        let n = rot.iter().map(|v| v * v).sum::<f32>().sqrt();
        if !n.is_finite() || n < 1e-6 {
            return Err(format!("{side}[{i}].rot must be a non-zero quaternion"));
        }
        for (name, v) in [("trigger", k.trigger), ("squeeze", k.squeeze)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("{side}[{i}].{name} must be between 0 and 1"));
            }
        }
        for (axis, v) in ["x", "y"].into_iter().zip(k.thumbstick) {
            if !(-1.0..=1.0).contains(&v) {
                return Err(format!(
                    "{side}[{i}].thumbstick {axis} must be between -1 and 1"
                ));
            }
        }
        let pose = xr::Posef {
            orientation: qnorm(xr::Quaternionf {
                x: rot[0],
                y: rot[1],
                z: rot[2],
                w: rot[3],
            }),
            position: v3(k.pos[0], k.pos[1], k.pos[2]),
        };
        let hand = HandSample {
            pose,
            trigger: k.trigger,
            squeeze: k.squeeze,
            a: k.a,
            b: k.b,
            menu: k.menu,
            thumbstick: k.thumbstick,
        };
        out.push(Key { t: k.t, hand });
    }
    Ok(out)
}

impl Motion {
    pub fn parse(text: &str) -> Result<Motion, String> {
        let f: FileIn = serde_json::from_str(text).map_err(|e| e.to_string())?;
        Ok(Motion {
            left: convert(f.left, "left")?,
            right: convert(f.right, "right")?,
        })
    }

    /// Loads the motion file; a missing or malformed file is reported once and means no
    /// motion.
    pub fn load(path: Option<&Path>) -> Motion {
        let Some(path) = path else {
            return Motion::default();
        };
        let parsed = std::fs::read_to_string(path)
            .map_err(|e| e.to_string())
            .and_then(|t| Motion::parse(&t));
        match parsed {
            Ok(m) => m,
            Err(e) => {
                eprintln!(
                    "xr-headless: motion file {} is malformed ({e}); hands stay at rest",
                    path.display()
                );
                Motion::default()
            }
        }
    }

    /// The hand at `t` seconds since xrBeginSession: poses and values interpolate linearly
    /// between keys, buttons hold the state of the last key at or before `t`.
    pub fn sample(&self, hand: Hand, t: f64) -> HandSample {
        let keys = match hand {
            Hand::Left => &self.left,
            Hand::Right => &self.right,
        };
        let (Some(first), Some(last)) = (keys.first(), keys.last()) else {
            return rest(hand);
        };
        if t <= first.t {
            return first.hand;
        }
        if t >= last.t {
            return last.hand;
        }
        let i = keys.partition_point(|k| k.t <= t);
        let span = keys[i].t - keys[i - 1].t;
        let t0 = keys[i - 1].t;
        let (k0, k1) = (&keys[i - 1].hand, &keys[i].hand);
        let u = if span > 0.0 {
            ((t - t0) / span) as f32
        } else {
            1.0
        };
        let p0 = k0.pose.position;
        let p1 = k1.pose.position;
        HandSample {
            pose: xr::Posef {
                orientation: slerp(k0.pose.orientation, k1.pose.orientation, u),
                position: v3(
                    lerp(p0.x, p1.x, u),
                    lerp(p0.y, p1.y, u),
                    lerp(p0.z, p1.z, u),
                ),
            },
            trigger: lerp(k0.trigger, k1.trigger, u),
            squeeze: lerp(k0.squeeze, k1.squeeze, u),
            a: k0.a,
            b: k0.b,
            menu: k0.menu,
            thumbstick: [
                lerp(k0.thumbstick[0], k1.thumbstick[0], u),
                lerp(k0.thumbstick[1], k1.thumbstick[1], u),
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = r#"{"left": [
        {"t": 0.0, "pos": [0, 1, 0], "trigger": 0.0},
        {"t": 1.0, "pos": [1, 1, 0], "trigger": 1.0, "a": true},
        {"t": 2.0, "pos": [1, 2, 0], "rot": [0, 1, 0, 0], "menu": true, "thumbstick": [-1, 0.5]}
    ]}"#;

    #[test]
    fn interpolates_and_holds_buttons() {
        let m = Motion::parse(FILE).unwrap();
        let s = m.sample(Hand::Left, 0.5);
        assert!((s.pose.position.x - 0.5).abs() < 1e-6);
        assert!((s.trigger - 0.5).abs() < 1e-6);
        assert!(!s.a);
        assert_eq!(s.thumbstick, [0.0, 0.0]);
        let s = m.sample(Hand::Left, 1.5);
        assert!((s.thumbstick[0] + 0.5).abs() < 1e-6 && (s.thumbstick[1] - 0.25).abs() < 1e-6);
        assert!(s.a);
        assert!(!s.menu);
        assert!((s.pose.position.y - 1.5).abs() < 1e-6);
        let s = m.sample(Hand::Left, 9.0);
        assert!(s.menu && !s.a);
        assert!((s.pose.orientation.y.abs() - 1.0).abs() < 1e-6);
        let s = m.sample(Hand::Right, 1.0);
        assert_eq!(s.pose.position.x, rest(Hand::Right).pose.position.x);
    }

    #[test]
    fn rejects_malformed() {
        assert!(Motion::parse("{").is_err());
        assert!(Motion::parse(r#"{"left": [{"t": 0, "pos": [0, 0]}]}"#).is_err());
        assert!(
            Motion::parse(r#"{"left": [{"t": 1, "pos": [0,0,0]}, {"t": 0, "pos": [0,0,0]}]}"#)
                .is_err()
        );
        assert!(Motion::parse(r#"{"left": [{"t": 0, "pos": [0,0,0], "trigger": 2}]}"#).is_err());
        assert!(Motion::parse(r#"{"left": [{"t": 0, "pos": [0,0,0], "grip": 1}]}"#).is_err());
        assert!(Motion::parse(r#"{"middle": []}"#).is_err());
        assert!(
            Motion::parse(r#"{"left": [{"t": 0, "pos": [0,0,0], "thumbstick": [0, 1.5]}]}"#)
                .is_err()
        );
        assert!(
            Motion::parse(r#"{"left": [{"t": 0, "pos": [0,0,0], "thumbstick": [0]}]}"#).is_err()
        );
    }
}
