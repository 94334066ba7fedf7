//! "The effector follows the hand": effector = hand + the offset fixed when the following
//! began, held through tracking loss (a clutch, DESIGN §4). Used by grabs and recordings of
//! every source. Must not touch: clocks, devices, the document (times come with the samples).

use glam::{Quat, Vec3};

use crate::core::hand::HandSample;

/// A gap (source seconds) without a sample of the followed hand after which it counts as lost.
pub const LOSS_AFTER: f64 = 0.1;
/// A loss longer than this (source seconds) ends the following: the effector keeps holding.
pub const GIVE_UP_AFTER: f64 = 5.0;

/// What one hand sample did to the effector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// The effector moved with the hand to this pose.
    Moved((Vec3, Quat)),
    /// The hand came back after a loss (a gap, or a new hand of the same side): the effector
    /// continues from where it held (`pose`, no jump) with a new offset. `lost_at` is the
    /// source time of the last sample before the loss.
    Resumed {
        pose: (Vec3, Quat),
        lost_at: f64,
        gap: f64,
    },
    /// The hand came back after more than [`GIVE_UP_AFTER`]: the following ended, the
    /// effector holds at `pose`.
    Ended {
        pose: (Vec3, Quat),
        lost_at: f64,
        gap: f64,
    },
    /// The following had already ended; the sample changed nothing.
    Ignored,
}

/// How the offset between hand and effector is fixed by the first sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Offset {
    /// Keep the effector where it is: offset = effector - hand (the editor's grabs and R).
    Keep,
    /// The effector jumps to the hand (headless `record`: bound from the first frame).
    Zero,
}

/// One effector following one hand.
#[derive(Clone, Copy, Debug)]
pub struct Follow {
    /// effector position = hand + `.0`; rotation = hand rotation * `.1`.
    offset: Option<(Vec3, Quat)>,
    first: Offset,
    pose: (Vec3, Quat),
    /// Source time and id of the newest sample followed.
    last: Option<(f64, i64)>,
    ended: bool,
}

impl Follow {
    /// Starts following with the effector at `pose` (scene space).
    pub fn new(pose: (Vec3, Quat), first: Offset) -> Follow {
        Follow {
            offset: None,
            first,
            pose,
            last: None,
            ended: false,
        }
    }

    /// Where the effector is now.
    pub fn pose(&self) -> (Vec3, Quat) {
        self.pose
    }

    /// Whether the following ended (a loss longer than [`GIVE_UP_AFTER`]).
    pub fn ended(&self) -> bool {
        self.ended
    }

    /// Source time of the newest sample followed.
    pub fn last_time(&self) -> Option<f64> {
        self.last.map(|l| l.0)
    }

    /// Ends the following now (the loss was noticed on the caller's clock); the effector holds.
    pub fn end(&mut self) {
        self.ended = true;
    }

    /// Feeds one sample of the followed hand. `returned`: the input pipeline saw the hand
    /// come back (its filter was reset), which counts as a loss whatever the gap.
    pub fn sample(&mut self, s: &HandSample, returned: bool) -> Step {
        if self.ended {
            return Step::Ignored;
        }
        let (pos, rot) = (s.palm_scene, s.rot);
        if let Some((t, id)) = self.last {
            let gap = s.t - t;
            if returned || id != s.id || gap > LOSS_AFTER {
                self.last = Some((s.t, s.id));
                if gap > GIVE_UP_AFTER {
                    self.ended = true;
                    return Step::Ended {
                        pose: self.pose,
                        lost_at: t,
                        gap,
                    };
                }
                self.offset = Some(offset_to(self.pose, pos, rot));
                return Step::Resumed {
                    pose: self.pose,
                    lost_at: t,
                    gap,
                };
            }
        }
        let (dp, dq) = *self.offset.get_or_insert_with(|| match self.first {
            Offset::Keep => offset_to(self.pose, pos, rot),
            Offset::Zero => (Vec3::ZERO, Quat::IDENTITY),
        });
        let q = (rot * dq).normalize();
        self.pose = (pos + dp, if q.is_finite() { q } else { self.pose.1 });
        self.last = Some((s.t, s.id));
        Step::Moved(self.pose)
    }
}

/// The offset that puts the effector at `pose` for a hand at (`pos`, `rot`).
fn offset_to(pose: (Vec3, Quat), pos: Vec3, rot: Quat) -> (Vec3, Quat) {
    let dq = (rot.inverse() * pose.1).normalize();
    (
        pose.0 - pos,
        if dq.is_finite() { dq } else { Quat::IDENTITY },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::hand::Handedness;

    fn hand(t: f64, id: i64, x: f32) -> HandSample {
        HandSample {
            t,
            id,
            handedness: Handedness::Right,
            palm_source: Vec3::ZERO,
            palm_scene: Vec3::new(x, 1.0, 0.0),
            rot: Quat::IDENTITY,
            grab: 0.0,
            pinch: 0.0,
        }
    }

    #[test]
    fn keeps_the_offset_holds_through_a_loss_and_resumes_without_a_jump() {
        let start = (Vec3::new(0.5, 1.2, 0.0), Quat::IDENTITY);
        let mut f = Follow::new(start, Offset::Keep);
        assert_eq!(f.sample(&hand(0.0, 1, 0.0), false), Step::Moved(start));
        let Step::Moved(p) = f.sample(&hand(0.01, 1, 0.1), false) else {
            panic!("moved")
        };
        assert!((p.0 - Vec3::new(0.6, 1.2, 0.0)).length() < 1e-6);
        // Lost for 0.9 s, back elsewhere under a new id: the effector continues from 0.6.
        let back = f.sample(&hand(0.91, 7, 2.0), false);
        assert!(
            matches!(back, Step::Resumed { pose, lost_at, .. } if (pose.0.x - 0.6).abs() < 1e-6 && lost_at == 0.01),
            "{back:?}"
        );
        let Step::Moved(p) = f.sample(&hand(0.92, 7, 2.05), false) else {
            panic!("moved")
        };
        assert!((p.0.x - 0.65).abs() < 1e-5, "{p:?}");
        // A new id without a gap is a new hand too.
        assert!(matches!(
            f.sample(&hand(0.93, 8, 5.0), false),
            Step::Resumed { .. }
        ));
        assert!((f.pose().0.x - 0.65).abs() < 1e-5);
    }

    #[test]
    fn a_long_loss_ends_the_following_with_the_effector_holding() {
        let mut f = Follow::new((Vec3::ZERO, Quat::IDENTITY), Offset::Zero);
        f.sample(&hand(0.0, 1, 0.3), false);
        let end = f.sample(&hand(6.0, 1, 1.0), false);
        assert!(
            matches!(end, Step::Ended { pose, gap, .. } if (pose.0.x - 0.3).abs() < 1e-6 && gap == 6.0)
        );
        assert!(f.ended());
        assert_eq!(f.sample(&hand(6.01, 1, 1.0), false), Step::Ignored);
        assert!((f.pose().0.x - 0.3).abs() < 1e-6);
    }

    #[test]
    fn zero_offset_binds_to_the_hand_and_rotations_follow() {
        let mut f = Follow::new((Vec3::splat(9.0), Quat::IDENTITY), Offset::Zero);
        let mut s = hand(0.0, 1, 0.2);
        s.rot = Quat::from_rotation_y(0.5);
        let Step::Moved((p, q)) = f.sample(&s, false) else {
            panic!("moved")
        };
        assert_eq!(p, s.palm_scene);
        assert!(q.angle_between(s.rot) < 1e-5);
        // The pipeline's "returned" flag forces a new offset even without a gap.
        assert!(matches!(
            f.sample(&hand(0.005, 1, 3.0), true),
            Step::Resumed { .. }
        ));
    }
}
