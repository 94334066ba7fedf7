//! Retargeting a take from one body to another (DESIGN §3.12): the proportions of a rig as a
//! small plain [`Body`] (what a take remembers of the body it was acted on), and [`retarget`],
//! which rescales the root, hands, feet and head by the leg, arm and torso ratios about the
//! moving hips, shoulders, hip joints and the ground; rotations unchanged. Also what the editor
//! needs to offer it ([`offer`]). Must not touch: files, clocks, the rig's IK (it reads only
//! rest positions through [`body_of`]).

use std::fmt;

use glam::{DQuat, DVec3};

use super::effector::Effector;
use super::humanoid::Bone;
use super::layer::LayerMode;
use super::rig::Rig;
use super::take::{Take, TakeCursor};
use super::track::{Key, Track, TrackCursor};

/// Lengths under this (metres) count as zero: a ratio against one is 1.
pub const MIN_LENGTH: f64 = 1e-6;
/// Largest coordinate or length a body may hold (the scene's bounds, metres).
pub const MAX_COORDINATE: f64 = 10_000.0;

/// What retargeting needs of a rig, read off its rest pose: scene space (+Y up), metres.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// The rig's name (its file stem; `humanoid` for the built-in rig).
    pub name: String,
    /// Rest height of the hips above the ground (the lower foot joint).
    pub leg: f64,
    /// Upper-arm joint to hand rest length along the arm (upper + lower arm), mean of both sides.
    pub arm: f64,
    /// Rest distance from the hips to the head joint.
    pub torso: f64,
    /// Rest position of the hips: the root effector's rest place.
    pub hips: DVec3,
    /// Rest positions of the upper-arm joints (the shoulders the hands are scaled about), left
    /// then right.
    pub shoulders: [DVec3; 2],
    /// Rest positions of the upper-leg joints (the hips the feet are scaled about), left then
    /// right.
    pub hip_joints: [DVec3; 2],
}

/// The body of a rig: its rest hips, upper-arm and upper-leg joints, and lengths.
pub fn body_of(rig: &Rig) -> Body {
    let at = |b: Bone| {
        rig.map().get(b).map_or(DVec3::ZERO, |j| {
            glam::Vec3::from(rig.rest_world()[j].translation).as_dvec3()
        })
    };
    let hips = at(Bone::Hips);
    let ground = at(Bone::LeftFoot).y.min(at(Bone::RightFoot).y);
    let arm = 0.5 * (rig.reach(Effector::LeftHand) as f64 + rig.reach(Effector::RightHand) as f64);
    Body {
        name: rig.name.clone(),
        leg: hips.y - ground,
        arm,
        torso: hips.distance(at(Bone::Head)),
        hips,
        shoulders: [at(Bone::LeftUpperArm), at(Bone::RightUpperArm)],
        hip_joints: [at(Bone::LeftUpperLeg), at(Bone::RightUpperLeg)],
    }
}

impl Body {
    /// Height of the ground the body stands on: where its feet effectors rest.
    pub fn ground(&self) -> f64 {
        self.hips.y - self.leg
    }

    /// The ground point below the rest hips.
    pub fn floor_below_hips(&self) -> DVec3 {
        DVec3::new(self.hips.x, self.ground(), self.hips.z)
    }

    /// Checks a body read from a file: lengths positive, everything finite and within the
    /// scene's bounds. The error names the field.
    pub fn check(&self) -> Result<(), String> {
        for (field, v) in [("leg", self.leg), ("arm", self.arm), ("torso", self.torso)] {
            if !(v.is_finite() && v > 0.0 && v <= MAX_COORDINATE) {
                return Err(format!(
                    "{field}: {v} is not a length in (0, {MAX_COORDINATE}] metres"
                ));
            }
        }
        let points = [
            ("hips", self.hips),
            ("shoulders[0]", self.shoulders[0]),
            ("shoulders[1]", self.shoulders[1]),
            ("hip_joints[0]", self.hip_joints[0]),
            ("hip_joints[1]", self.hip_joints[1]),
        ];
        for (field, p) in points {
            if !(p.is_finite() && p.abs().max_element() <= MAX_COORDINATE) {
                return Err(format!(
                    "{field}: {p} is not a position within {MAX_COORDINATE} m of the origin"
                ));
            }
        }
        if !self.ground().is_finite() || self.ground().abs() > MAX_COORDINATE {
            return Err(format!(
                "leg: the ground (hips y - leg = {}) is out of bounds",
                self.ground()
            ));
        }
        Ok(())
    }

    /// True when a take acted on `self` plays on `other` unchanged: lengths agree within 0.5 %
    /// (or 1 mm) and the rest hips, shoulders and hip joints within 1 cm.
    pub fn matches(&self, other: &Body) -> bool {
        let close = |a: f64, b: f64| (a - b).abs() <= (0.005 * a.abs().max(b.abs())).max(1e-3);
        let near = |a: DVec3, b: DVec3| a.distance(b) <= 0.01;
        close(self.leg, other.leg)
            && close(self.arm, other.arm)
            && close(self.torso, other.torso)
            && near(self.hips, other.hips)
            && (0..2).all(|i| {
                near(self.shoulders[i], other.shoulders[i])
                    && near(self.hip_joints[i], other.hip_joints[i])
            })
    }
}

/// `to / from`, or 1 when `from` is (nearly) zero: never NaN or infinite.
fn ratio(to: f64, from: f64) -> f64 {
    let r = to / from;
    if from.abs() >= MIN_LENGTH && r.is_finite() {
        r
    } else {
        1.0
    }
}

/// The leg, arm and torso ratios from one body to another.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ratios {
    pub leg: f64,
    pub arm: f64,
    pub torso: f64,
}

impl Ratios {
    pub fn between(from: &Body, to: &Body) -> Ratios {
        Ratios {
            leg: ratio(to.leg, from.leg),
            arm: ratio(to.arm, from.arm),
            torso: ratio(to.torso, from.torso),
        }
    }
}

/// Why a take cannot be retargeted: a rescaled track is not a valid track (its keys would leave
/// the scene's bounds, say).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{effector}{}: after retargeting, {reason}", .layer.as_ref().map(|l| format!(" in layer {l:?}")).unwrap_or_default())]
pub struct RetargetError {
    pub effector: Effector,
    /// The layer of the track (`None`: the base track).
    pub layer: Option<String>,
    pub reason: String,
}

/// The facing of a root rotation: its turn about +Y, as the sine and cosine of the yaw that
/// root motion reads (`ik::facing_yaw`: +Z turned as the rotation turns it, tilt and roll
/// ignored; no turn when +Z points straight up or down). In f64, without trigonometry.
#[derive(Clone, Copy)]
struct Facing {
    sin: f64,
    cos: f64,
}

impl Facing {
    const NONE: Facing = Facing { sin: 0.0, cos: 1.0 };

    /// `q` is a unit quaternion (a track's keys and their slerps are).
    fn of(q: DQuat) -> Facing {
        // q * +Z, its x and z.
        let (x, z) = (
            2.0 * (q.x * q.z + q.w * q.y),
            1.0 - 2.0 * (q.x * q.x + q.y * q.y),
        );
        let len = (x * x + z * z).sqrt();
        if len > 0.0 && len.is_finite() {
            Facing {
                sin: x / len,
                cos: z / len,
            }
        } else {
            Facing::NONE
        }
    }

    /// `v` turned about +Y by the yaw.
    fn turn(&self, v: DVec3) -> DVec3 {
        DVec3::new(
            v.x * self.cos + v.z * self.sin,
            v.y,
            v.z * self.cos - v.x * self.sin,
        )
    }
}

/// What a key of one effector is rescaled by: `p_B = root_B + (p - root_A) k + turn(offset)`,
/// with `offset = (pivot_B - hips_B) - k (pivot_A - hips_A)` for the rest pivot it is scaled
/// about (shoulder, hip joint, hips); the same as carrying both pivots with their roots.
struct Scaling {
    k: f64,
    offset: DVec3,
    /// Heights measured from the ground (feet).
    grounded: bool,
}

impl Scaling {
    fn of(e: Effector, from: &Body, to: &Body, k: &Ratios) -> Scaling {
        let about = |a: DVec3, b: DVec3, k: f64, grounded: bool| Scaling {
            k,
            offset: (b - to.hips) - (a - from.hips) * k,
            grounded,
        };
        match e {
            Effector::LeftHand => about(from.shoulders[0], to.shoulders[0], k.arm, false),
            Effector::RightHand => about(from.shoulders[1], to.shoulders[1], k.arm, false),
            Effector::LeftFoot => about(from.hip_joints[0], to.hip_joints[0], k.leg, true),
            Effector::RightFoot => about(from.hip_joints[1], to.hip_joints[1], k.leg, true),
            Effector::Head | Effector::Root => about(from.hips, to.hips, k.torso, false),
        }
    }
}

/// Forward playback of the root as it plays: its base track alone when the take has no layers,
/// else the composition.
enum RootCursor<'a> {
    None,
    Base(&'a Track, TrackCursor),
    Composed(TakeCursor),
}

impl<'a> RootCursor<'a> {
    fn new(take: &'a Take) -> RootCursor<'a> {
        match take.track(Effector::Root) {
            None => RootCursor::None,
            Some(r) if take.layers().is_empty() => RootCursor::Base(r, r.cursor()),
            Some(_) => RootCursor::Composed(TakeCursor::new()),
        }
    }

    fn sample(&mut self, take: &Take, t: f64) -> Option<(DVec3, DQuat)> {
        match self {
            RootCursor::None => None,
            RootCursor::Base(r, c) => Some(c.sample(r, t)),
            RootCursor::Composed(c) => c.sample_effector(take, Effector::Root, t),
        }
    }
}

/// Rescales `take`, acted on `from`, for `to` (DESIGN §3.12). With `k` the ratio of `to`'s
/// length to `from`'s, and A's rest points moved with A's root effector (position and yaw) at
/// each key's time, B's with the retargeted root:
/// - root: `(p - floor_A) k_leg + floor_B`, the floors being the ground points below the rest
///   hips;
/// - hands: `shoulder_B(t) + (p - shoulder_A(t)) k_arm` (shoulder = upper-arm joint);
/// - feet: across the ground `hip_B(t) + (p - hip_A(t)) k_leg` (hip = upper-leg joint); the
///   height above the ground scales by `k_leg` (`ground_B + (y - ground_A) k_leg`), so a foot
///   on A's ground stays on B's (the literal formula differs from this by a constant height
///   when the hip joints sit lower below the hips on one body than its legs' ratio says);
/// - head: `hips_B(t) + (p - hips_A(t)) k_torso`;
/// - rotations and key times unchanged. The result remembers `to` as its body.
///
/// Layers: the root at time t is the root as it plays (the composition of §3.8); base and
/// override-layer keys are mapped as above, additive-layer offsets are scaled by the
/// effector's ratio (`k_arm`, `k_leg`, `k_torso`). Each map is affine with a uniform scale, so
/// at every key time the composition of the result is the composition of the take, mapped.
///
/// Retargeting onto the same body is the identity (to rounding); onto `from` scaled by `k`
/// about its floor point, every position scales by `k` about that point; A → B → A gives back
/// the take. One pass over the keys with a forward cursor on the root: O(keys). Fails only
/// when a rescaled track is not valid (keys beyond the scene's bounds).
pub fn retarget(take: &Take, from: &Body, to: &Body) -> Result<Take, RetargetError> {
    let k = Ratios::between(from, to);
    let (floor_a, floor_b) = (from.floor_below_hips(), to.floor_below_hips());
    let (ground_a, ground_b) = (from.ground(), to.ground());
    let map_root = |p: DVec3| (p - floor_a) * k.leg + floor_b;
    let mut out = take.clone();
    out.body = Some(to.clone());
    let layers = take.layers();
    for layer in std::iter::once(None).chain((0..layers.len()).map(Some)) {
        let (tracks, additive): (Vec<(Effector, &Track)>, bool) = match layer {
            None => (take.tracks().collect(), false),
            Some(i) => (
                layers[i].tracks().collect(),
                layers[i].mode == LayerMode::Additive,
            ),
        };
        for (e, track) in tracks {
            let s = Scaling::of(e, from, to, &k);
            let keys: Vec<Key> = if additive {
                let ratio = if e == Effector::Root { k.leg } else { s.k };
                track
                    .keys()
                    .iter()
                    .map(|key| Key {
                        pos: key.pos * ratio,
                        ..*key
                    })
                    .collect()
            } else if e == Effector::Root {
                track
                    .keys()
                    .iter()
                    .map(|key| Key {
                        pos: map_root(key.pos),
                        ..*key
                    })
                    .collect()
            } else {
                let mut cursor = RootCursor::new(take);
                track
                    .keys()
                    .iter()
                    .map(|key| {
                        let (root_a, facing) = match cursor.sample(take, key.t) {
                            Some((p, q)) => (p, Facing::of(q)),
                            None => (from.hips, Facing::NONE),
                        };
                        let mut pos =
                            map_root(root_a) + (key.pos - root_a) * s.k + facing.turn(s.offset);
                        if s.grounded {
                            pos.y = ground_b + (key.pos.y - ground_a) * s.k;
                        }
                        Key { pos, ..*key }
                    })
                    .collect()
            };
            let error = |reason: String| RetargetError {
                effector: e,
                layer: layer.map(|i| layers[i].name.clone()),
                reason,
            };
            let track = Track::new(keys).map_err(|err| error(err.to_string()))?;
            out.set_track_in(layer, e, track)
                .map_err(|err| error(err.to_string()))?;
        }
    }
    Ok(out)
}

/// What the editor offers when a take acted on one body is opened on another.
#[derive(Clone, Debug, PartialEq)]
pub struct Offer {
    /// The body the take was acted on.
    pub from: Body,
    /// The body it is now shown on.
    pub to: Body,
    pub ratios: Ratios,
}

/// `Some` when `take` remembers a body that does not match `rig_body` (see [`Body::matches`]):
/// the editor then shows the note and a button calling [`retarget`]`(take, &offer.from,
/// &offer.to)` (showing its error, if any, instead of replacing the take). `None` for a take without a body or acted on a matching one.
pub fn offer(take: &Take, rig_body: &Body) -> Option<Offer> {
    let from = take.body.as_ref()?;
    (!from.matches(rig_body)).then(|| Offer {
        from: from.clone(),
        to: rig_body.clone(),
        ratios: Ratios::between(from, rig_body),
    })
}

impl fmt::Display for Offer {
    /// One status-line note: `acted on humanoid (leg 0.870 m); on knight legs ×1.21, arms
    /// ×0.85, torso ×1.40: retarget?`
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "acted on {} (leg {:.3} m); on {} legs ×{:.2}, arms ×{:.2}, torso ×{:.2}: retarget?",
            self.from.name,
            self.from.leg,
            self.to.name,
            self.ratios.leg,
            self.ratios.arm,
            self.ratios.torso
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn body(name: &str, s: f64) -> Body {
        Body {
            name: name.into(),
            leg: 0.87 * s,
            arm: 0.52 * s,
            torso: 0.58 * s,
            hips: DVec3::new(0.0, 0.95, 0.0) * s,
            shoulders: [
                DVec3::new(0.18, 1.41, 0.0) * s,
                DVec3::new(-0.18, 1.41, 0.0) * s,
            ],
            hip_joints: [
                DVec3::new(0.1, 0.92, 0.0) * s,
                DVec3::new(-0.1, 0.92, 0.0) * s,
            ],
        }
    }

    /// Another body: longer legs, shorter arms, a longer torso, wider hips.
    fn other() -> Body {
        Body {
            name: "other".into(),
            leg: 1.05,
            arm: 0.44,
            torso: 0.7,
            hips: DVec3::new(0.02, 1.12, -0.01),
            shoulders: [DVec3::new(0.2, 1.7, 0.0), DVec3::new(-0.2, 1.7, 0.0)],
            hip_joints: [DVec3::new(0.14, 1.06, 0.0), DVec3::new(-0.14, 1.06, 0.0)],
        }
    }

    fn track(keys: &[(f64, [f64; 3], f64)]) -> Track {
        Track::new(
            keys.iter()
                .map(|&(t, p, yaw)| Key::new(t, DVec3::from(p), DQuat::from_rotation_y(yaw)))
                .collect(),
        )
        .unwrap()
    }

    fn take() -> Take {
        let mut t = Take::new("t");
        t.set_track(
            Effector::Root,
            track(&[
                (0.0, [0.0, 0.95, 0.0], 0.0),
                (1.0, [0.5, 0.9, 0.8], 1.2),
                (2.0, [1.0, 1.0, 1.0], 2.5),
            ]),
        );
        t.set_track(
            Effector::LeftHand,
            track(&[
                (0.1, [0.6, 1.1, 0.2], 0.3),
                (0.7, [0.7, 1.4, 0.5], 0.0),
                (1.9, [1.2, 1.2, 1.5], 0.0),
            ]),
        );
        t.set_track(
            Effector::RightFoot,
            track(&[(0.0, [-0.1, 0.08, 0.0], 0.0), (1.5, [0.6, 0.08, 1.0], 0.0)]),
        );
        t.set_track(
            Effector::Head,
            track(&[(0.3, [0.0, 1.6, 0.5], 0.0), (1.2, [0.4, 1.5, 1.2], 0.0)]),
        );
        t
    }

    fn max_difference(a: &Take, b: &Take) -> f64 {
        let mut worst: f64 = 0.0;
        for (e, ta) in a.tracks() {
            let tb = b.track(e).unwrap();
            assert_eq!(ta.len(), tb.len());
            for (ka, kb) in ta.keys().iter().zip(tb.keys()) {
                assert_eq!(ka.t, kb.t);
                assert_eq!(ka.rot, kb.rot, "rotations unchanged");
                worst = worst.max(ka.pos.distance(kb.pos));
            }
        }
        worst
    }

    #[test]
    fn onto_the_same_body_nothing_moves() {
        let a = body("a", 1.0);
        let t = take();
        let r = retarget(&t, &a, &a).unwrap();
        assert!(max_difference(&t, &r) < 1e-12);
        assert_eq!(r.body, Some(a));
    }

    #[test]
    fn onto_a_uniformly_scaled_body_every_position_scales_about_the_floor_point() {
        let a = body("a", 1.0);
        for k in [0.5, 1.3, 100.0] {
            // `a` scaled by k about the ground point below its rest hips.
            let floor = a.floor_below_hips();
            let shift = |p: DVec3| floor + (p - floor) * k;
            let b = Body {
                hips: shift(a.hips),
                shoulders: a.shoulders.map(shift),
                hip_joints: a.hip_joints.map(shift),
                ..body("b", k)
            };
            let t = take();
            let r = retarget(&t, &a, &b).unwrap();
            for (e, track) in t.tracks() {
                for (ka, kb) in track.keys().iter().zip(r.track(e).unwrap().keys()) {
                    let want = shift(ka.pos);
                    assert!(
                        kb.pos.distance(want) < 1e-9 * k,
                        "{e} k {k}: {} vs {want}",
                        kb.pos
                    );
                }
            }
        }
    }

    #[test]
    fn there_and_back_gives_the_take_back() {
        let (a, b) = (body("a", 1.0), other());
        let t = take();
        let back = retarget(&retarget(&t, &a, &b).unwrap(), &b, &a).unwrap();
        assert!(max_difference(&t, &back) < 1e-9);
        assert!(
            max_difference(&t, &retarget(&t, &a, &b).unwrap()) > 0.05,
            "the bodies differ"
        );
    }

    #[test]
    fn feet_on_the_ground_stay_on_the_ground_and_the_rest_pose_maps_to_rest() {
        let (a, b) = (body("a", 1.0), other());
        let mut t = Take::new("walk");
        t.set_track(
            Effector::Root,
            track(&[(0.0, [0.0, 0.95, 0.0], 0.0), (2.0, [0.3, 0.95, 2.0], 0.7)]),
        );
        t.set_track(
            Effector::LeftFoot,
            track(&[
                (0.0, [0.1, a.ground(), 0.0], 0.0),
                (0.5, [0.3, 0.2, 0.6], 0.0),
                (1.0, [0.4, a.ground(), 1.2], 0.0),
            ]),
        );
        let r = retarget(&t, &a, &b).unwrap();
        let feet = r.track(Effector::LeftFoot).unwrap().keys();
        assert!((feet[0].pos.y - b.ground()).abs() < 1e-12);
        assert!((feet[2].pos.y - b.ground()).abs() < 1e-12);
        assert!(
            feet[1].pos.y > b.ground() + 0.1,
            "a lifted foot stays lifted"
        );
        // The root at A's rest place lands at B's.
        let root = r.track(Effector::Root).unwrap().keys()[0].pos;
        assert!(root.distance(b.hips) < 1e-12, "{root}");
    }

    #[test]
    fn the_facing_is_the_yaw_root_motion_reads() {
        for (yaw, tilt, roll) in [
            (0.3, 0.0, 0.0),
            (-2.9, 0.4, 0.1),
            (1.6, -1.2, 2.0),
            (0.0, 1.2, 0.0),
        ] {
            let q = DQuat::from_rotation_y(yaw)
                * DQuat::from_rotation_x(tilt)
                * DQuat::from_rotation_z(roll);
            let f = Facing::of(q);
            let want = crate::core::ik::facing_yaw(q.as_quat()) as f64;
            assert!(
                (f.sin - want.sin()).abs() < 1e-5 && (f.cos - want.cos()).abs() < 1e-5,
                "{yaw} {tilt} {roll}"
            );
        }
        let none = Facing::of(DQuat::IDENTITY);
        assert_eq!((none.sin, none.cos), (0.0, 1.0));
    }

    #[test]
    fn a_degenerate_body_makes_no_nan() {
        let a = body("a", 1.0);
        let zero = Body {
            leg: 0.0,
            arm: 0.0,
            torso: 0.0,
            ..body("z", 1.0)
        };
        let r = retarget(&take(), &zero, &a).unwrap();
        assert!(r
            .tracks()
            .all(|(_, t)| t.keys().iter().all(|k| k.pos.is_finite())));
        assert!(zero.check().unwrap_err().starts_with("leg"));
        assert!(a.check().is_ok());
    }

    #[test]
    fn an_offer_only_for_another_body() {
        let (a, b) = (body("humanoid", 1.0), other());
        let mut t = take();
        assert_eq!(offer(&t, &b), None, "no body remembered");
        t.body = Some(a.clone());
        assert_eq!(offer(&t, &a), None);
        let o = offer(&t, &b).unwrap();
        assert_eq!(o.from, a);
        assert!((o.ratios.leg - 1.05 / 0.87).abs() < 1e-12);
        let text = o.to_string();
        assert!(
            text.contains("humanoid") && text.contains("other") && text.contains("×1.21"),
            "{text}"
        );
        let same = retarget(&t, &o.from, &o.to).unwrap();
        assert_eq!(same.body.as_ref(), Some(&b));
    }

    /// The formulas of DESIGN §3.12 written out directly for one point `p` of effector `e`, the
    /// root of A at `(ra, qa)`: rest points moved by 4×4 matrices, the yaw by `atan2`.
    fn formula(e: Effector, p: DVec3, (ra, qa): (DVec3, DQuat), from: &Body, to: &Body) -> DVec3 {
        use glam::DMat4;
        let (kl, ka, kt) = (to.leg / from.leg, to.arm / from.arm, to.torso / from.torso);
        let floor = |b: &Body| DVec3::new(b.hips.x, b.hips.y - b.leg, b.hips.z);
        let placed = |b: &Body, root: DVec3, yaw: f64| {
            DMat4::from_translation(root)
                * DMat4::from_rotation_y(yaw)
                * DMat4::from_translation(-b.hips)
        };
        let f = qa * DVec3::Z;
        let yaw = if f.x == 0.0 && f.z == 0.0 {
            0.0
        } else {
            f.x.atan2(f.z)
        };
        let rb = (ra - floor(from)) * kl + floor(to);
        let (ma, mb) = (placed(from, ra, yaw), placed(to, rb, yaw));
        match e {
            Effector::Root => (p - floor(from)) * kl + floor(to),
            Effector::Head => rb + (p - ra) * kt,
            Effector::LeftHand | Effector::RightHand => {
                let i = usize::from(e == Effector::RightHand);
                mb.transform_point3(to.shoulders[i])
                    + (p - ma.transform_point3(from.shoulders[i])) * ka
            }
            _ => {
                let i = usize::from(e == Effector::RightFoot);
                let q = mb.transform_point3(to.hip_joints[i])
                    + (p - ma.transform_point3(from.hip_joints[i])) * kl;
                DVec3::new(
                    q.x,
                    to.hips.y - to.leg + (p.y - (from.hips.y - from.leg)) * kl,
                    q.z,
                )
            }
        }
    }

    /// [`formula`] for every key of a take without layers, the root sampled without a cursor.
    fn reference(take: &Take, from: &Body, to: &Body) -> Vec<(Effector, Vec<DVec3>)> {
        take.tracks()
            .map(|(e, track)| {
                let keys = track
                    .keys()
                    .iter()
                    .map(|k| {
                        let root = take
                            .track(Effector::Root)
                            .map_or((from.hips, DQuat::IDENTITY), |r| r.sample(k.t));
                        formula(e, k.pos, root, from, to)
                    })
                    .collect();
                (e, keys)
            })
            .collect()
    }

    #[test]
    fn layers_are_retargeted_so_the_composition_maps_as_the_base_does() {
        use crate::core::layer::{Layer, LayerMode};
        let (a, b) = (body("a", 1.0), other());
        // Every track keyed at the same times, so the composition is exact at each of them.
        let at = |f: &dyn Fn(f64) -> ([f64; 3], f64), n: usize, t0: f64| {
            Track::new(
                (0..n)
                    .map(|i| {
                        let t = t0 + i as f64 * 0.1;
                        let (p, yaw) = f(t);
                        Key::new(t, DVec3::from(p), DQuat::from_rotation_y(yaw))
                    })
                    .collect(),
            )
            .unwrap()
        };
        let mut take = Take::new("layered");
        take.set_track(
            Effector::Root,
            at(&|t| ([0.3 * t, 0.95, 0.5 * t], 0.4 * t), 21, 0.0),
        );
        take.set_track(
            Effector::LeftHand,
            at(&|t| ([0.5 + 0.1 * t, 1.2, 0.3 * t], 0.0), 21, 0.0),
        );
        take.set_track(
            Effector::RightFoot,
            at(&|t| ([-0.1, 0.08 + 0.05 * t, 0.2 * t], 0.0), 21, 0.0),
        );
        let mut add = Layer::new("reach", LayerMode::Additive);
        add.weight = 0.7;
        add.set_track(
            Effector::LeftHand,
            at(&|t| ([0.0, 0.1 * t, 0.05], 0.2), 8, 0.5),
        );
        add.set_track(
            Effector::Root,
            at(&|t| ([0.02 * t, 0.0, 0.1], 0.3), 10, 0.3),
        );
        let mut over = Layer::new("fix", LayerMode::Override);
        over.fade = 0.3;
        over.set_track(
            Effector::RightFoot,
            at(&|t| ([0.0, 0.08, 0.4 * t], 0.0), 9, 1.0),
        );
        over.set_track(Effector::LeftHand, at(&|t| ([0.7, 1.4, 0.6], t), 6, 1.2));
        take.insert_layer(0, add).unwrap();
        take.insert_layer(1, over).unwrap();
        let got = retarget(&take, &a, &b).unwrap();
        assert_eq!(got.layers().len(), 2);
        for i in 0..=20 {
            let t = i as f64 * 0.1;
            let root = take.sample_effector(Effector::Root, t).unwrap();
            for e in [Effector::Root, Effector::LeftHand, Effector::RightFoot] {
                let (p, q) = take.sample_effector(e, t).unwrap();
                let (pb, qb) = got.sample_effector(e, t).unwrap();
                let want = formula(e, p, root, &a, &b);
                assert!(pb.distance(want) < 1e-9, "{e} at {t}: {pb} vs {want}");
                assert!(qb.dot(q).abs() > 1.0 - 1e-12, "{e} at {t}: rotation");
            }
        }
        let back = retarget(&got, &b, &a).unwrap();
        for (l, lb) in take.layers().iter().zip(back.layers()) {
            for (e, track) in l.tracks() {
                for (k, kb) in track.keys().iter().zip(lb.track(e).unwrap().keys()) {
                    assert!(k.pos.distance(kb.pos) < 1e-9, "{} {e}", l.name);
                }
            }
        }
    }

    fn arb_track() -> impl Strategy<Value = Track> {
        proptest::collection::vec(
            (
                0.01f64..0.5,
                -2.0f64..2.0,
                0.0f64..2.0,
                -2.0f64..2.0,
                -3.1f64..3.1,
                -0.5f64..0.5,
            ),
            1..12,
        )
        .prop_map(|v| {
            let mut t = 0.0;
            let keys = v
                .into_iter()
                .map(|(dt, x, y, z, yaw, tilt)| {
                    t += dt;
                    let q = DQuat::from_rotation_y(yaw) * DQuat::from_rotation_x(tilt);
                    Key::new(t, DVec3::new(x, y, z), q)
                })
                .collect();
            Track::new(keys).unwrap()
        })
    }

    fn arb_body() -> impl Strategy<Value = Body> {
        (
            0.3f64..3.0,
            0.3f64..2.0,
            0.3f64..2.0,
            -0.5f64..0.5,
            -0.5f64..0.5,
            0.05f64..0.4,
        )
            .prop_map(|(size, arm, torso, x, z, width)| {
                let hips = DVec3::new(x, size, z);
                Body {
                    name: "b".into(),
                    leg: size * 0.92,
                    arm: arm * size,
                    torso: torso * size,
                    hips,
                    shoulders: [
                        hips + DVec3::new(width, torso * size * 0.8, 0.0),
                        hips + DVec3::new(-width, torso * size * 0.8, 0.0),
                    ],
                    hip_joints: [
                        hips + DVec3::new(width * 0.5, -0.03, 0.0),
                        hips + DVec3::new(-width * 0.5, -0.03, 0.0),
                    ],
                }
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn matches_the_formulas_and_comes_back(root in proptest::option::of(arb_track()), tracks in proptest::collection::vec(arb_track(), 5),
            a in arb_body(), b in arb_body()) {
            let mut take = Take::new("p");
            if let Some(r) = root {
                take.set_track(Effector::Root, r);
            }
            for (e, t) in Effector::ALL[..5].iter().zip(tracks) {
                take.set_track(*e, t);
            }
            let got = retarget(&take, &a, &b).unwrap();
            for (e, want) in reference(&take, &a, &b) {
                let keys = got.track(e).unwrap().keys();
                for (k, w) in keys.iter().zip(&want) {
                    prop_assert!(k.pos.distance(*w) < 1e-9, "{e} at {}: {} vs {w}", k.t, k.pos);
                }
            }
            let back = retarget(&got, &b, &a).unwrap();
            prop_assert!(max_difference(&take, &back) < 1e-9);
        }
    }
}
