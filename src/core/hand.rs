//! Plain hand-sample values shared by every input source, the choice of the tracked hand in a
//! frame, and the scene mapping of tracker positions. Must not touch: devices, files, clocks
//! or threads (glam + std only; sources in `input` build these values).

use glam::{Quat, Vec3};

/// Which hand a sample belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Handedness {
    Left,
    Right,
}

impl Handedness {
    /// The name used by the tracking service and on the command line (`left`, `right`).
    pub fn name(self) -> &'static str {
        match self {
            Handedness::Left => "left",
            Handedness::Right => "right",
        }
    }

    /// Parses `left` or `right`.
    pub fn from_name(name: &str) -> Option<Handedness> {
        match name {
            "left" => Some(Handedness::Left),
            "right" => Some(Handedness::Right),
            _ => None,
        }
    }
}

/// One hand at one instant, as a source reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HandSample {
    /// Source timestamp, seconds on the source's own clock (never the render loop's).
    pub t: f64,
    /// The source's id for this hand; a new id means a new hand (filters reset).
    pub id: i64,
    pub handedness: Handedness,
    /// Palm centre in the source's space, millimetres. Leap space: right-handed, origin on
    /// the device, +Y up, +Z towards the user. Other sources use the same convention.
    pub palm_source: Vec3,
    /// Palm centre in scene space (metres): `mapping.to_scene(palm_source)`.
    pub palm_scene: Vec3,
    /// Palm orientation, unit quaternion (source/scene from palm; the mapping does not
    /// rotate). Identity is the hand flat, palm down, fingers pointing away from the user.
    pub rot: Quat,
    /// How closed the hand is, 0 (open) ..= 1 (fist).
    pub grab: f32,
    /// How close thumb and index tips are, 0 ..= 1 (touching).
    pub pinch: f32,
}

/// Palm orientation from the palm normal (out of the palm) and the direction from the palm
/// towards the fingers, both in source space. The palm frame has +Y = -normal and
/// +Z = -direction (so a flat hand above the device, fingers away from the user, is the
/// identity); `normal` is made orthogonal to `direction`. `None` when either is zero or
/// they are parallel.
pub fn palm_rotation(normal: Vec3, direction: Vec3) -> Option<Quat> {
    let z = (-direction).try_normalize()?;
    let y = (-normal - z * (-normal).dot(z)).try_normalize()?;
    let x = y.cross(z);
    let q = Quat::from_mat3(&glam::Mat3::from_cols(x, y, z));
    let len = q.length();
    (len.is_finite() && len > 1e-6).then(|| q / len)
}

/// Scene mapping of tracker positions: `scene = offset + gain * source_mm / 1000`.
///
/// Defaults: the tracker's comfortable volume (about ±150 mm sideways, 100–450 mm above the
/// device, ±120 mm in depth) times [`SceneMapping::DEFAULT_GAIN`] = 6 spans ±0.9 m, 0.1–2.2 m
/// and ±0.72 m: the reach of a 1.7 m character standing at the origin (arm span 1.7 m,
/// overhead reach 2.1 m). The offset puts a hand 250 mm above the device at 1.0 m, the
/// middle of that reach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneMapping {
    /// Scene position (metres) of the source origin.
    pub offset: Vec3,
    /// Scene metres per source metre.
    pub gain: f32,
}

impl SceneMapping {
    pub const DEFAULT_GAIN: f32 = 6.0;
    pub const DEFAULT_OFFSET: Vec3 = Vec3::new(0.0, -0.5, 0.0);

    pub fn new(offset: Vec3, gain: f32) -> SceneMapping {
        SceneMapping { offset, gain }
    }

    /// Scene position (metres) of a source position (millimetres).
    pub fn to_scene(&self, source_mm: Vec3) -> Vec3 {
        self.offset + source_mm * (self.gain / 1000.0)
    }

    /// Source position (millimetres) of a scene position; the inverse of [`Self::to_scene`]
    /// (a zero gain maps everything to the source origin).
    pub fn to_source(&self, scene: Vec3) -> Vec3 {
        if self.gain == 0.0 {
            return Vec3::ZERO;
        }
        (scene - self.offset) * (1000.0 / self.gain)
    }
}

impl Default for SceneMapping {
    fn default() -> SceneMapping {
        SceneMapping {
            offset: Self::DEFAULT_OFFSET,
            gain: Self::DEFAULT_GAIN,
        }
    }
}

/// Every hand a source saw at one instant (possibly none: the hands left the view).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HandFrame {
    /// Source timestamp, seconds.
    pub t: f64,
    pub hands: Vec<HandSample>,
}

/// Picks the one hand that drives an effector from each frame (DESIGN §4, hand selection).
///
/// Only hands of the followed side are candidates: `want`, or without it the side of the first
/// hand seen (the first of its frame), kept from then on. Among them the hand with the id
/// followed so far while it is present, otherwise the first one: a hand of the same side under
/// a new id (the tracker lost and found it again) is followed and is a new hand, whose filter
/// starts over. A hand of the other side never takes over, even while the followed side is
/// absent. Keeps following one person's hand when a frame holds several.
#[derive(Clone, Copy, Debug, Default)]
pub struct HandSelector {
    /// The side asked for (`--hand`); `None`: the side of the first hand seen.
    pub want: Option<Handedness>,
    /// The side of the first hand seen, when `want` is `None`.
    seen: Option<Handedness>,
    followed: Option<i64>,
}

impl HandSelector {
    pub fn new(want: Option<Handedness>) -> HandSelector {
        HandSelector {
            want,
            seen: None,
            followed: None,
        }
    }

    /// The side followed: `want`, else the side of the first hand seen (`None` before it).
    pub fn side(&self) -> Option<Handedness> {
        self.want.or(self.seen)
    }

    /// Forgets the side learned from the first hand seen (not `want`): the next hand seen,
    /// of either side, is followed by its side. For a caller that lets the performer change
    /// hands while nothing is grabbed or recorded; never during a grab or a recording.
    pub fn forget_side(&mut self) {
        self.seen = None;
    }

    /// The id of the hand chosen last (kept while that side is absent).
    pub fn followed(&self) -> Option<i64> {
        self.followed
    }

    /// The chosen hand of `frame`, or `None` when no hand of the followed side is present.
    pub fn select<'a>(&mut self, frame: &'a HandFrame) -> Option<&'a HandSample> {
        let side = self.side();
        let mut fits = frame
            .hands
            .iter()
            .filter(|h| side.is_none_or(|s| h.handedness == s));
        let first = fits.clone().next()?;
        let chosen = self
            .followed
            .and_then(|id| fits.find(|h| h.id == id))
            .unwrap_or(first);
        self.seen = Some(chosen.handedness);
        self.followed = Some(chosen.id);
        Some(chosen)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(id: i64, handedness: Handedness) -> HandSample {
        HandSample {
            t: 0.0,
            id,
            handedness,
            palm_source: Vec3::ZERO,
            palm_scene: Vec3::ZERO,
            rot: Quat::IDENTITY,
            grab: 0.0,
            pinch: 0.0,
        }
    }

    #[test]
    fn flat_hand_is_identity_and_rotation_follows_the_vectors() {
        let q = palm_rotation(Vec3::NEG_Y, Vec3::NEG_Z).unwrap();
        assert!(q.angle_between(Quat::IDENTITY) < 1e-6);
        // Fingers pointing right (+X), palm down: a yaw of -90 degrees about +Y.
        let q = palm_rotation(Vec3::NEG_Y, Vec3::X).unwrap();
        assert!((q * Vec3::NEG_Z - Vec3::X).length() < 1e-6);
        assert!((q * Vec3::NEG_Y - Vec3::NEG_Y).length() < 1e-6);
        // A normal that is not quite orthogonal is straightened, not rejected.
        let q = palm_rotation(Vec3::new(0.0, -1.0, 0.2), Vec3::NEG_Z).unwrap();
        assert!((q.length() - 1.0).abs() < 1e-6);
        assert!((q * Vec3::NEG_Z - Vec3::NEG_Z).length() < 1e-6);
    }

    #[test]
    fn degenerate_palm_vectors_give_none_not_nan() {
        assert_eq!(palm_rotation(Vec3::ZERO, Vec3::NEG_Z), None);
        assert_eq!(palm_rotation(Vec3::NEG_Y, Vec3::ZERO), None);
        assert_eq!(palm_rotation(Vec3::Z, Vec3::NEG_Z), None);
        assert_eq!(palm_rotation(Vec3::NAN, Vec3::NEG_Z), None);
    }

    #[test]
    fn mapping_round_trips_and_defaults_cover_the_reach() {
        let m = SceneMapping::default();
        assert!(
            (m.to_scene(Vec3::new(0.0, 250.0, 0.0)) - Vec3::new(0.0, 1.0, 0.0)).length() < 1e-6
        );
        let low = m.to_scene(Vec3::new(-150.0, 100.0, -120.0));
        let high = m.to_scene(Vec3::new(150.0, 450.0, 120.0));
        assert!(low.x <= -0.85 && high.x >= 0.85, "arm span");
        assert!(low.y <= 0.15 && high.y >= 2.1, "floor to overhead reach");
        assert!(low.z <= -0.6 && high.z >= 0.6, "reach in front and behind");
        let p = Vec3::new(12.0, 345.0, -67.0);
        assert!((m.to_source(m.to_scene(p)) - p).length() < 1e-3);
    }

    #[test]
    fn selector_follows_one_id_among_several_hands() {
        let mut sel = HandSelector::new(Some(Handedness::Right));
        let f1 = HandFrame {
            t: 0.0,
            hands: vec![sample(1, Handedness::Left), sample(7, Handedness::Right)],
        };
        assert_eq!(sel.select(&f1).map(|h| h.id), Some(7));
        let f2 = HandFrame {
            t: 0.1,
            hands: vec![
                sample(9, Handedness::Right),
                sample(1, Handedness::Left),
                sample(7, Handedness::Right),
            ],
        };
        assert_eq!(
            sel.select(&f2).map(|h| h.id),
            Some(7),
            "keeps the followed hand"
        );
        let f3 = HandFrame {
            t: 0.2,
            hands: vec![sample(1, Handedness::Left)],
        };
        assert_eq!(sel.select(&f3).map(|h| h.id), None);
        assert_eq!(
            sel.select(&f2).map(|h| h.id),
            Some(7),
            "the same id found again is the same hand"
        );
        sel.select(&f3);
        let f4 = HandFrame {
            t: 0.3,
            hands: vec![sample(1, Handedness::Left), sample(9, Handedness::Right)],
        };
        assert_eq!(
            sel.select(&f4).map(|h| h.id),
            Some(9),
            "after losing it, the first one of its side"
        );
        let mut any = HandSelector::new(None);
        assert_eq!(any.select(&f3).map(|h| h.id), Some(1));
    }

    fn at(id: i64, handedness: Handedness, x: f32) -> HandSample {
        HandSample {
            palm_source: Vec3::new(x, 250.0, 0.0),
            ..sample(id, handedness)
        }
    }

    #[test]
    fn without_a_wanted_side_the_first_hand_seen_is_followed_by_its_side() {
        let mut sel = HandSelector::new(None);
        let frame = |hands: Vec<HandSample>| HandFrame { t: 0.0, hands };
        assert_eq!(sel.select(&frame(vec![])), None);
        assert_eq!(sel.side(), None);
        let right = frame(vec![at(3, Handedness::Right, 100.0)]);
        assert_eq!(sel.select(&right).map(|h| h.id), Some(3));
        assert_eq!(sel.side(), Some(Handedness::Right));
        // The left hand comes into view, then the right hand is lost: the left is ignored,
        // however long the right stays away.
        let both = frame(vec![
            at(5, Handedness::Left, -150.0),
            at(3, Handedness::Right, 100.0),
        ]);
        assert_eq!(sel.select(&both).map(|h| h.id), Some(3));
        let left_only = frame(vec![at(5, Handedness::Left, -150.0)]);
        for _ in 0..100 {
            assert_eq!(
                sel.select(&left_only),
                None,
                "the other side never takes over"
            );
        }
        // The right hand is found again under a new id: it is followed.
        let back = frame(vec![
            at(5, Handedness::Left, -150.0),
            at(8, Handedness::Right, 300.0),
        ]);
        assert_eq!(sel.select(&back).map(|h| h.id), Some(8));
        assert_eq!(sel.followed(), Some(8));
        assert_eq!(sel.side(), Some(Handedness::Right));
        // Told to forget the side, the selector takes the next hand seen, of either side.
        sel.forget_side();
        assert_eq!(sel.select(&left_only).map(|h| h.id), Some(5));
        assert_eq!(sel.side(), Some(Handedness::Left));
        assert_eq!(sel.select(&right), None);
        // A wanted side is followed from the start, whatever comes first.
        let mut left = HandSelector::new(Some(Handedness::Left));
        assert_eq!(left.select(&right), None);
        assert_eq!(left.select(&both).map(|h| h.id), Some(5));
        assert_eq!(left.select(&right), None);
        left.forget_side();
        assert_eq!(
            left.select(&right),
            None,
            "a wanted side is never forgotten"
        );
    }
}
