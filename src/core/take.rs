//! A take: one validated track per recorded effector, plus its name. Pure data; files live in `io`.

use std::collections::BTreeMap;
use std::sync::Arc;

use glam::{Quat, Vec3};

use super::retarget::Body;
use super::{Effector, Track, TrackCursor};

/// The unit of work. Tracks are shared (`Arc`) so that undo snapshots of a take
/// cost only the tracks an edit changed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Take {
    /// Free-form name shown in the editor (the file stem by default).
    pub name: String,
    tracks: BTreeMap<Effector, Arc<Track>>,
    /// The body the take was acted on, when known (`core::retarget`); `None` for takes that do
    /// not say.
    pub body: Option<Body>,
}

/// Where every effector is at one instant, in scene space (f32, as IK and the GPU
/// take it): `None` for an effector without a track. Indexed by [`Effector::index`].
pub type EffectorTargets = [Option<(Vec3, Quat)>; 6];

fn to_target((p, q): (glam::DVec3, glam::DQuat)) -> (Vec3, Quat) {
    (p.as_vec3(), q.as_quat())
}

impl Take {
    pub fn new(name: impl Into<String>) -> Take {
        Take {
            name: name.into(),
            tracks: BTreeMap::new(),
            body: None,
        }
    }

    pub fn track(&self, e: Effector) -> Option<&Track> {
        self.tracks.get(&e).map(|t| &**t)
    }

    /// The shared handle of a track (cheap to clone).
    pub fn track_arc(&self, e: Effector) -> Option<&Arc<Track>> {
        self.tracks.get(&e)
    }

    pub fn set_track(&mut self, e: Effector, track: Track) {
        self.tracks.insert(e, Arc::new(track));
    }

    pub fn set_track_arc(&mut self, e: Effector, track: Arc<Track>) {
        self.tracks.insert(e, track);
    }

    pub fn remove_track(&mut self, e: Effector) -> Option<Arc<Track>> {
        self.tracks.remove(&e)
    }

    /// The recorded effectors with their tracks, in Tab order.
    pub fn tracks(&self) -> impl Iterator<Item = (Effector, &Track)> {
        self.tracks.iter().map(|(e, t)| (*e, &**t))
    }

    pub fn effectors(&self) -> Vec<Effector> {
        self.tracks.keys().copied().collect()
    }

    pub fn is_empty(&self) -> bool {
        self.tracks.is_empty()
    }

    /// The time of the last key of any track (0 for an empty take).
    pub fn duration(&self) -> f64 {
        self.tracks
            .values()
            .map(|t| t.end_time())
            .fold(0.0, f64::max)
    }

    /// Evaluates every track at `t` (O(log n) each).
    pub fn sample(&self, t: f64) -> EffectorTargets {
        let mut out = [None; 6];
        for (e, track) in &self.tracks {
            out[e.index()] = Some(to_target(track.sample(t)));
        }
        out
    }
}

/// Forward playback of a whole take: one cursor per effector, amortised O(1) per track.
#[derive(Clone, Debug, Default)]
pub struct TakeCursor {
    cursors: [TrackCursor; 6],
}

impl TakeCursor {
    pub fn new() -> TakeCursor {
        TakeCursor::default()
    }

    /// Same result as [`Take::sample`].
    pub fn sample(&mut self, take: &Take, t: f64) -> EffectorTargets {
        let mut out = [None; 6];
        for (e, track) in &take.tracks {
            out[e.index()] = Some(to_target(self.cursors[e.index()].sample(track, t)));
        }
        out
    }
}
