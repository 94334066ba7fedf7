//! Plain scene data that the editor and the CLI fill in each frame, and the trajectory
//! geometry built from a take (rebuilt only when the take changes). Must not hold Vulkan
//! objects.

use glam::{Mat4, Quat, Vec3};

use crate::core::camera::OrbitCamera;
use crate::core::{Effector, Take};

/// Colour of a path at its first instant (linear RGB, 0..1); paths blend to [`PATH_END`].
pub const PATH_START: [f32; 3] = [0.0, 0.85, 1.0];
/// Colour of a path at the end of the take.
pub const PATH_END: [f32; 3] = [1.0, 0.1, 0.85];
/// Colour of the selected segment `[start, end]` of a path.
pub const SEGMENT_HIGHLIGHT: [f32; 3] = [1.0, 0.72, 0.1];
/// Colour of the span a path drag moves (or would move, under the pointer).
pub const DRAG_HIGHLIGHT: [f32; 3] = [1.0, 0.95, 0.55];
/// Colour of a foot contact's mark on its path (the disc at the pinned position and the span of
/// the path within the contact): the bytes of the timeline's contact bars (`CONTACT_BAR`), as
/// the targets hold display values.
pub const CONTACT_MARK: [f32; 3] = [70.0 / 255.0, 210.0 / 255.0, 110.0 / 255.0];
/// Time ticks on the selected path: one every [`TICK_EVERY`] seconds, larger on whole seconds.
pub const TICK_EVERY: f64 = 0.1;
/// Background clear colour.
pub const BACKGROUND: [f32; 3] = [0.11, 0.12, 0.14];
/// How far faded paths are mixed towards the background (0: not at all, 1: invisible).
pub const FADE: f32 = 0.72;
/// Path points per second of take between keys (at most [`MAX_SUBDIVISIONS`] per interval).
pub const SAMPLES_PER_SECOND: f64 = 60.0;
pub const MAX_SUBDIVISIONS: usize = 16;
/// Path points are dropped where the polyline stays within this distance of them, metres
/// (0.5 mm: a tenth of a pixel at 4 m and 720 lines; dense recordings shrink many times over).
pub const PATH_TOLERANCE: f32 = 0.0005;
/// How far either side of a layer track's end its envelope's step is drawn (a layer without
/// fades starts and stops at once), seconds.
const STEP_EPS: f64 = 1e-4;

/// The point strictly between `a` and `b` farthest from the segment `a`-`b` (its squared
/// distance and index; `(0, a)` when there is none): Douglas-Peucker's split point.
pub(crate) fn farthest_from_chord(points: &[[f32; 4]], a: usize, b: usize) -> (f32, usize) {
    let v = |i: usize| Vec3::new(points[i][0], points[i][1], points[i][2]);
    let (pa, pb) = (v(a), v(b));
    let ab = pb - pa;
    let len2 = ab.length_squared();
    let mut worst = (0.0f32, a);
    for i in a + 1..b {
        let ap = v(i) - pa;
        let d2 = if len2 > 0.0 {
            let h = (ap.dot(ab) / len2).clamp(0.0, 1.0);
            (ap - ab * h).length_squared()
        } else {
            ap.length_squared()
        };
        if d2 > worst.0 {
            worst = (d2, i);
        }
    }
    worst
}

/// Douglas-Peucker simplification of a polyline `[x, y, z, t]`: keeps the first and last points
/// and every point needed to stay within `tolerance` (metres) of all dropped points.
pub fn simplify(points: &[[f32; 4]], tolerance: f32) -> Vec<[f32; 4]> {
    let n = points.len();
    if n <= 2 {
        return points.to_vec();
    }
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[n - 1] = true;
    let mut stack = vec![(0usize, n - 1)];
    let tol2 = tolerance * tolerance;
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let worst = farthest_from_chord(points, a, b);
        if worst.0 > tol2 {
            keep[worst.1] = true;
            stack.push((a, worst.1));
            stack.push((worst.1, b));
        }
    }
    points
        .iter()
        .zip(keep)
        .filter(|(_, k)| *k)
        .map(|(p, _)| *p)
        .collect()
}

/// The colour of a path at normalised time `s` in 0..1 (`t / duration`).
pub fn path_colour(s: f32) -> [f32; 3] {
    let s = if s.is_finite() {
        s.clamp(0.0, 1.0)
    } else {
        0.0
    };
    [0, 1, 2].map(|i| PATH_START[i] + (PATH_END[i] - PATH_START[i]) * s)
}

/// How an effector cube is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum EffectorState {
    #[default]
    Normal,
    /// The selected effector (Tab): highlighted.
    Selected,
    /// Held by a hand right now: a distinct colour.
    Grabbed,
}

/// One control cube.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EffectorCube {
    pub effector: Effector,
    /// World space, metres.
    pub position: Vec3,
    pub rotation: Quat,
    pub state: EffectorState,
}

/// A tracked hand's cursor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HandCursor {
    /// World space, metres.
    pub position: Vec3,
    pub grabbing: bool,
    /// The hand is lost: the cursor stays where it was seen last, greyed.
    pub lost: bool,
}

/// A mesh uploaded to a renderer (`Renderer::upload_mesh`): a plain handle, valid for the
/// renderer that returned it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MeshId(pub(crate) usize);

/// A skinned mesh in one pose.
#[derive(Clone, Copy, Debug)]
pub struct CharacterPose<'a> {
    /// The character's meshes, all skinned by the same matrices.
    pub meshes: &'a [MeshId],
    /// Per joint of the mesh's skin: `model_from_bind` (joint world matrix times inverse bind
    /// matrix), in the mesh's model space.
    pub skinning: &'a [Mat4],
    pub world_from_model: Mat4,
}

/// An onion-skin pose drawn with the character's mesh at reduced opacity.
#[derive(Clone, Copy, Debug)]
pub struct Ghost<'a> {
    pub skinning: &'a [Mat4],
    /// 0..1.
    pub alpha: f32,
}

/// What the trajectories show this frame (cheap to change every frame).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrajectoryView {
    /// The playhead, seconds.
    pub time: f64,
    /// The effector whose path is shown in full outside inspection mode.
    pub selected: Option<Effector>,
    /// The selected segment `[start, end]`, seconds; `end < 0` is open.
    pub segment: Option<(f64, f64)>,
    /// Inspection mode: every path in full (else only the selected one, the rest faded).
    pub inspect: bool,
    /// Draw the selected path's key dots and time ticks, and in inspection mode a dot at every
    /// key of every path (the editor always; `render` in inspection mode).
    pub key_dots: bool,
    /// The span of a path drag `(effector, start, end)`, seconds: highlighted on that path
    /// (over the segment's highlight).
    pub drag_span: Option<(Effector, f64, f64)>,
}

/// A foot contact marked on its effector's path (DESIGN §3.10): a disc at the pinned position
/// and the path within `[start, end]` in [`CONTACT_MARK`], on full and faded paths alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactMark {
    /// The foot; no mark is drawn when the trajectories have no path of it.
    pub effector: Effector,
    /// Where the foot is pinned, world space, metres (not finite: no disc).
    pub position: Vec3,
    /// The contact's first and last instants, seconds (`end < start`: no span).
    pub start: f64,
    pub end: f64,
}

impl From<&crate::core::cleanup::Contact> for ContactMark {
    fn from(c: &crate::core::cleanup::Contact) -> ContactMark {
        ContactMark {
            effector: c.foot,
            position: c.position.as_vec3(),
            start: c.start,
            end: c.end,
        }
    }
}

/// A view given by its matrices instead of the orbit camera (a headset eye).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EyeView {
    /// Scene -> Vulkan clip space (Y down, depth 0..1, standard depth), for this target.
    pub clip_from_world: Mat4,
    /// The eye's position in scene space.
    pub eye: Vec3,
    /// The eye's right direction in scene space (for the light).
    pub right: Vec3,
}

/// Everything a frame draws. The camera defines the view (unless `eye` is given); the viewport
/// size is the target's.
#[derive(Clone, Copy, Debug)]
pub struct FrameInput<'a> {
    pub camera: OrbitCamera,
    /// Overrides the camera (VR eyes, the mirror window).
    pub eye: Option<EyeView>,
    pub background: [f32; 3],
    pub grid: bool,
    pub character: Option<CharacterPose<'a>>,
    pub ghosts: &'a [Ghost<'a>],
    pub cubes: &'a [EffectorCube],
    pub cursors: &'a [HandCursor],
    /// Uploaded to the GPU only when its generation differs from the last one drawn.
    pub trajectories: Option<&'a Trajectories>,
    pub view: TrajectoryView,
    /// Foot contacts marked on the paths (drawn with the markers: not part of the cached layer).
    pub contacts: &'a [ContactMark],
    /// The pixels `(x, y, width, height)` the scene shows through when opaque UI panels cover
    /// the rest of the frame: only those are drawn (the others are left as they are, for the
    /// panels to cover). `None`: the whole frame.
    pub visible: Option<(u32, u32, u32, u32)>,
}

impl<'a> FrameInput<'a> {
    /// An empty scene (clear colour only) seen by `camera`.
    pub fn empty(camera: OrbitCamera) -> FrameInput<'a> {
        FrameInput {
            camera,
            eye: None,
            background: BACKGROUND,
            grid: false,
            character: None,
            ghosts: &[],
            cubes: &[],
            cursors: &[],
            trajectories: None,
            view: TrajectoryView::default(),
            contacts: &[],
            visible: None,
        }
    }
}

/// One effector's path: dense points along the evaluated curve, and its keys.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryPath {
    pub effector: Effector,
    /// `[x, y, z, t]`: world position (metres) and time (seconds), increasing `t`.
    pub points: Vec<[f32; 4]>,
    /// `[x, y, z, t]` of every key.
    pub keys: Vec<[f32; 4]>,
    /// `[x, y, z, t]` at every whole second within the track's keys.
    pub seconds: Vec<[f32; 4]>,
    /// `[x, y, z, t]` every [`TICK_EVERY`] seconds between the whole seconds.
    pub tenths: Vec<[f32; 4]>,
}

impl TrajectoryPath {
    /// `effector`'s path as `take` plays it: the base track composed with the active layers
    /// (DESIGN §3.8). Without an active layer track on `effector`, exactly [`Self::of`] its
    /// base track; `None` without a base track.
    pub fn composed(effector: Effector, take: &Take) -> Option<TrajectoryPath> {
        TrajectoryPath::below(effector, take, take.layers().len())
    }

    /// `effector`'s path of the base and the active layers strictly below `layer` (the motion
    /// an additive layer adds to); `layer >= layers().len()` is the whole composition.
    pub fn below(effector: Effector, take: &Take, layer: usize) -> Option<TrajectoryPath> {
        TrajectoryPath::below_within(effector, take, layer, ALL_TIME)
    }

    /// [`Self::below`] within the times `window` only (its ends included): points, keys and
    /// ticks there.
    fn below_within(
        effector: Effector,
        take: &Take,
        layer: usize,
        window: (f64, f64),
    ) -> Option<TrajectoryPath> {
        let base = take.track(effector)?;
        let playing: Vec<(&crate::core::Track, f64)> = (0..take.layers().len().min(layer))
            .filter(|&i| take.is_active(i))
            .filter_map(|i| {
                let l = &take.layers()[i];
                let track = l.track(effector)?;
                (l.effective_weight() > 0.0).then_some((track, l.effective_fade()))
            })
            .collect();
        if playing.is_empty() {
            return Some(TrajectoryPath::of_within(effector, base, window));
        }
        // The composition is smooth between these times: every key of every track involved,
        // and the ends of each layer track's fades (its envelope steps there when it has no
        // fade, so the path gets a point on either side).
        let mut keys: Vec<f64> = base.keys().iter().map(|k| k.t).collect();
        let mut breaks = vec![window.0, window.1];
        for (track, fade) in &playing {
            keys.extend(track.keys().iter().map(|k| k.t));
            let (a, b) = (track.start_time(), track.end_time());
            breaks.extend([a, b, a + fade, b - fade, a - STEP_EPS, b + STEP_EPS]);
        }
        let sorted = |mut v: Vec<f64>| {
            v.retain(|t| t.is_finite() && (window.0..=window.1).contains(t));
            v.sort_by(f64::total_cmp);
            v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
            v
        };
        let keys = sorted(keys);
        let mut times = keys.clone();
        times.extend(breaks);
        let times = sorted(times);
        let at = |t: f64| {
            let p = take
                .sample_below(effector, layer, t)
                .map_or(glam::DVec3::ZERO, |s| s.0);
            [p.x as f32, p.y as f32, p.z as f32, t as f32]
        };
        let mut points = Vec::with_capacity(times.len());
        for (i, &t) in times.iter().enumerate() {
            points.push(at(t));
            if let Some(&next) = times.get(i + 1) {
                let dt = next - t;
                let n = ((dt * SAMPLES_PER_SECOND).ceil() as usize).clamp(1, MAX_SUBDIVISIONS);
                points.extend((1..n).map(|j| at(t + dt * j as f64 / n as f64)));
            }
        }
        let (seconds, tenths) = match (times.first(), times.last()) {
            (Some(&first), Some(&last)) => ticks(first, last, at),
            _ => (Vec::new(), Vec::new()),
        };
        Some(TrajectoryPath {
            effector,
            points: simplify(&points, PATH_TOLERANCE),
            keys: keys.into_iter().map(at).collect(),
            seconds,
            tenths,
        })
    }

    /// `track` evaluated along its whole length (forward, amortised O(1) per point): each
    /// key, plus up to [`MAX_SUBDIVISIONS`] points per key interval, simplified within
    /// [`PATH_TOLERANCE`].
    pub fn of(effector: Effector, track: &crate::core::Track) -> TrajectoryPath {
        TrajectoryPath::of_within(effector, track, ALL_TIME)
    }

    /// [`Self::of`] for the keys within the times `window` and the intervals between them.
    fn of_within(
        effector: Effector,
        track: &crate::core::Track,
        window: (f64, f64),
    ) -> TrajectoryPath {
        let all = track.keys();
        let lo = all.partition_point(|k| k.t < window.0);
        let hi = all.partition_point(|k| k.t <= window.1);
        let keys = &all[lo..hi.max(lo)];
        let mut cursor = track.cursor();
        let mut points = Vec::with_capacity(keys.len());
        let at = |p: glam::DVec3, t: f64| [p.x as f32, p.y as f32, p.z as f32, t as f32];
        for (i, k) in keys.iter().enumerate() {
            points.push(at(k.pos, k.t));
            if let Some(next) = keys.get(i + 1) {
                let dt = next.t - k.t;
                let n = ((dt * SAMPLES_PER_SECOND).ceil() as usize).clamp(1, MAX_SUBDIVISIONS);
                for j in 1..n {
                    let t = k.t + dt * j as f64 / n as f64;
                    points.push(at(cursor.sample(track, t).0, t));
                }
            }
        }
        let mut cursor = track.cursor();
        let (from, to) = (
            keys.first().map_or(f64::INFINITY, |k| k.t),
            keys.last().map_or(f64::NEG_INFINITY, |k| k.t),
        );
        let (seconds, tenths) = ticks(from, to, |t| at(cursor.sample(track, t).0, t));
        TrajectoryPath {
            effector,
            points: simplify(&points, PATH_TOLERANCE),
            keys: keys.iter().map(|k| at(k.pos, k.t)).collect(),
            seconds,
            tenths,
        }
    }

    /// This path (of an earlier version of `take`) after `take` changed only within the
    /// times `[from, to]` of this effector's curve: that part evaluated again, the rest kept.
    /// Within tolerance of the path built in full (the parts are simplified apart).
    pub fn respliced(self, take: &Take, from: f64, to: f64) -> Option<TrajectoryPath> {
        let piece =
            TrajectoryPath::below_within(self.effector, take, take.layers().len(), (from, to))?;
        let (a, b) = (from as f32, to as f32);
        let splice = |kept: Vec<[f32; 4]>, new: Vec<[f32; 4]>| {
            let before = kept.partition_point(|p| p[3] < a);
            let after = kept.partition_point(|p| p[3] <= b);
            let mut out = Vec::with_capacity(kept.len() - (after - before) + new.len());
            out.extend_from_slice(&kept[..before]);
            out.extend(new);
            out.extend_from_slice(&kept[after.max(before)..]);
            out
        };
        Some(TrajectoryPath {
            effector: self.effector,
            points: splice(self.points, piece.points),
            keys: splice(self.keys, piece.keys),
            seconds: splice(self.seconds, piece.seconds),
            tenths: splice(self.tenths, piece.tenths),
        })
    }
}

/// Every time: the window of a whole path.
const ALL_TIME: (f64, f64) = (f64::NEG_INFINITY, f64::INFINITY);

/// Ticks on the tenths of the take's clock within `[start, end]` (`at` gives the point at a
/// time; called in increasing time): the whole seconds, then the other tenths.
fn ticks(start: f64, end: f64, mut at: impl FnMut(f64) -> [f32; 4]) -> TickPoints {
    let (mut seconds, mut tenths) = (Vec::new(), Vec::new());
    let first = (start / TICK_EVERY - 1e-6).ceil() as i64;
    let last = (end / TICK_EVERY + 1e-6).floor() as i64;
    for i in first..=last.max(first - 1) {
        let t = i as f64 * TICK_EVERY;
        let p = at(t);
        if i.rem_euclid(10) == 0 {
            seconds.push(p);
        } else {
            tenths.push(p);
        }
    }
    (seconds, tenths)
}

type TickPoints = (Vec<[f32; 4]>, Vec<[f32; 4]>);

/// The paths of every track of a take, tagged with the take's generation.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectories {
    /// Changes whenever the take changes; the renderer re-uploads only then.
    pub generation: u64,
    /// The take's duration, seconds (colours are normalised by it).
    pub duration: f64,
    pub paths: Vec<TrajectoryPath>,
    /// The path of the motion below the selected layer (drawn faint), and which effector and
    /// layer it is of.
    pub below: Option<(Effector, usize, TrajectoryPath)>,
    /// The effector whose path changes from frame to frame (a path drag or a recording in
    /// progress): the renderer draws it apart from its cached layer of the others.
    pub live: Option<Effector>,
}

impl Trajectories {
    /// Every effector's path as the take plays it (its base track composed with the active
    /// layers; [`TrajectoryPath::composed`]).
    pub fn from_take(take: &Take, generation: u64) -> Trajectories {
        Trajectories {
            generation,
            duration: take.duration(),
            paths: take
                .tracks()
                .filter_map(|(effector, _)| TrajectoryPath::composed(effector, take))
                .collect(),
            below: None,
            live: None,
        }
    }

    /// These paths with `below` = (effector, layer): the faint path of the motion below that
    /// layer ([`TrajectoryPath::below`]), or none.
    pub fn with_below(mut self, take: &Take, below: Option<(Effector, usize)>) -> Trajectories {
        self.below = below
            .and_then(|(e, layer)| TrajectoryPath::below(e, take, layer).map(|p| (e, layer, p)));
        self
    }

    /// Which effector and layer the faint path below is of.
    pub fn below_of(&self) -> Option<(Effector, usize)> {
        self.below.as_ref().map(|(e, l, _)| (*e, *l))
    }

    /// The paths of `take`, which differs from the take `previous` was built from only in
    /// `changed`'s track (a recording in progress): the other paths are moved over from
    /// `previous` instead of evaluated again.
    pub fn rebuilt(
        take: &Take,
        generation: u64,
        changed: Effector,
        mut previous: Trajectories,
    ) -> Trajectories {
        let paths = take
            .tracks()
            .filter_map(|(effector, _)| {
                let kept = (effector != changed)
                    .then(|| previous.paths.iter().position(|p| p.effector == effector))
                    .flatten();
                match kept {
                    Some(i) => Some(previous.paths.swap_remove(i)),
                    None => TrajectoryPath::composed(effector, take),
                }
            })
            .collect();
        // The motion below the selected layer is not what a recording changes.
        Trajectories {
            generation,
            duration: take.duration(),
            paths,
            below: previous.below,
            live: Some(changed),
        }
    }

    /// The paths of `take`, which differs from the take these were built from only in
    /// `changed`'s curve within the times `window` (a path drag in progress): that part of its
    /// path is evaluated again ([`TrajectoryPath::respliced`]), everything else kept.
    pub fn respliced(
        mut self,
        take: &Take,
        generation: u64,
        changed: Effector,
        window: (f64, f64),
    ) -> Trajectories {
        if let Some(i) = self.paths.iter().position(|p| p.effector == changed) {
            let old = self.paths.remove(i);
            if let Some(new) = old.respliced(take, window.0, window.1) {
                self.paths.insert(i, new);
            }
        }
        Trajectories {
            generation,
            duration: take.duration(),
            live: Some(changed),
            ..self
        }
    }

    pub fn path(&self, e: Effector) -> Option<&TrajectoryPath> {
        self.paths.iter().find(|p| p.effector == e)
    }

    /// The point of `e`'s path at time `t` (linear between path points; held at the ends).
    pub fn point_at(&self, e: Effector, t: f64) -> Option<Vec3> {
        let pts = &self.path(e)?.points;
        let first = pts.first()?;
        let t = t as f32;
        let i = pts.partition_point(|p| p[3] <= t);
        let v = |p: &[f32; 4]| Vec3::new(p[0], p[1], p[2]);
        if i == 0 {
            return Some(v(first));
        }
        let a = &pts[i - 1];
        let Some(b) = pts.get(i) else {
            return Some(v(a));
        };
        let span = b[3] - a[3];
        let s = if span > 0.0 { (t - a[3]) / span } else { 0.0 };
        Some(v(a).lerp(v(b), s))
    }

    /// Total number of points of all paths.
    pub fn point_count(&self) -> usize {
        self.paths.iter().map(|p| p.points.len()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::{Key, Track};

    /// Rebuilding after one track changed gives the paths of building the new take in full.
    #[test]
    fn rebuilt_paths_equal_the_paths_built_in_full() {
        let track = |phase: f64| {
            let keys = (0..40)
                .map(|i| {
                    let t = i as f64 * 0.05;
                    let a = t * 3.0 + phase;
                    Key::new(
                        t,
                        glam::DVec3::new(a.cos(), 1.0 + 0.3 * a.sin(), 0.1 * a),
                        glam::DQuat::IDENTITY,
                    )
                })
                .collect();
            Track::new(keys).expect("keys")
        };
        let mut take = Take::new("t");
        for (i, e) in [Effector::LeftHand, Effector::RightHand, Effector::Head]
            .into_iter()
            .enumerate()
        {
            take.set_track(e, track(i as f64));
        }
        let before = Trajectories::from_take(&take, 1);
        take.set_track(Effector::RightHand, track(5.0));
        let full = Trajectories::from_take(&take, 2);
        let rebuilt = Trajectories::rebuilt(&take, 2, Effector::RightHand, before.clone());
        assert_eq!(rebuilt.live, Some(Effector::RightHand));
        assert_eq!(
            rebuilt,
            Trajectories {
                live: Some(Effector::RightHand),
                ..full.clone()
            }
        );
        assert_ne!(
            before.path(Effector::RightHand),
            full.path(Effector::RightHand)
        );
    }

    #[test]
    fn paths_pass_through_every_key_in_time_order() {
        let mut take = Take::new("t");
        let keys = (0..5)
            .map(|i| {
                Key::new(
                    i as f64 * 0.5,
                    glam::DVec3::new(i as f64, 1.0 + (i % 2) as f64, 0.0),
                    glam::DQuat::IDENTITY,
                )
            })
            .collect();
        take.set_track(Effector::LeftHand, Track::new(keys).expect("valid keys"));
        let tr = Trajectories::from_take(&take, 7);
        let path = tr.path(Effector::LeftHand).expect("path");
        assert_eq!(path.keys.len(), 5);
        assert!(path.points.len() >= 5 && path.points.len() <= 4 * MAX_SUBDIVISIONS + 1);
        assert!(path.points.windows(2).all(|w| w[0][3] < w[1][3]));
        for k in &path.keys {
            assert!(path.points.contains(k), "the zig-zag's corners are kept");
        }
        let mid = tr.point_at(Effector::LeftHand, 1.0).expect("point");
        assert!((mid - Vec3::new(2.0, 1.0, 0.0)).length() < 1e-4, "{mid}");
        assert_eq!(
            tr.point_at(Effector::LeftHand, 99.0),
            Some(Vec3::new(4.0, 1.0, 0.0))
        );
        assert_eq!(tr.point_at(Effector::Head, 0.0), None);
        assert_eq!(path_colour(0.0), PATH_START);
    }

    /// Evaluating again only the window where a drag changed the curve gives the path built
    /// in full (keys and ticks exactly, points within the simplification's tolerance) and
    /// keeps the old path's points outside the window bit for bit; under a layer too.
    #[test]
    fn a_respliced_path_matches_the_path_built_in_full() {
        use crate::core::drag::{LiveDrag, Profile};
        use crate::core::layer::{Layer, LayerMode};
        let e = Effector::RightHand;
        let wavy = |n: usize, from: f64, scale: f64| {
            let keys = (0..n)
                .map(|i| {
                    let t = from + i as f64 * 0.01;
                    let p = glam::DVec3::new((t * 2.0).cos(), 1.0 + 0.3 * (t * 3.0).sin(), 0.2 * t);
                    Key::new(t, p * scale, glam::DQuat::IDENTITY)
                })
                .collect();
            Track::new(keys).expect("keys")
        };
        for layered in [false, true] {
            let mut take = Take::new("t");
            take.set_track(e, wavy(400, 0.0, 1.0));
            if layered {
                take.insert_layer(0, Layer::new("up", LayerMode::Additive))
                    .expect("layer");
                take.set_track_in(Some(0), e, wavy(150, 1.2, 0.05))
                    .expect("layer track");
            }
            let old = Trajectories::from_take(&take, 1);
            let before = take.track(e).expect("track").clone();
            let (live, mut dragged) =
                LiveDrag::begin(&before, 2.005, 0.3, Profile::Smooth).expect("drag");
            live.apply(&mut dragged, glam::DVec3::new(0.05, 0.1, -0.02))
                .expect("apply");
            // The keys that moved, found by comparison, and two keys either side.
            let keys = dragged.keys();
            let moved: Vec<usize> = (0..keys.len())
                .filter(|&i| keys[i].pos != before.sample(keys[i].t).0)
                .collect();
            let (first, last) = (moved[0], moved[moved.len() - 1]);
            let window = (keys[first - 2].t, keys[last + 2].t);
            take.set_track(e, dragged);
            let full = Trajectories::from_take(&take, 2);
            let re = old.clone().respliced(&take, 2, e, window);
            assert_eq!(re.generation, 2);
            let (r, f, o) = (
                re.path(e).expect("path"),
                full.path(e).expect("path"),
                old.path(e).expect("path"),
            );
            assert_eq!(
                (&r.keys, &r.seconds, &r.tenths),
                (&f.keys, &f.seconds, &f.tenths),
                "layered {layered}"
            );
            assert_ne!(r.keys, o.keys, "the drag moved keys");
            let (a, b) = (window.0 as f32, window.1 as f32);
            let outside = |p: &TrajectoryPath| -> Vec<[f32; 4]> {
                p.points
                    .iter()
                    .filter(|q| q[3] < a || q[3] > b)
                    .copied()
                    .collect()
            };
            assert_eq!(outside(r), outside(o), "layered {layered}");
            let v = |p: &[f32; 4]| Vec3::new(p[0], p[1], p[2]);
            for k in &f.keys {
                let i = r.points.partition_point(|q| q[3] <= k[3]);
                let d = r.points[i.saturating_sub(3)..(i + 3).min(r.points.len())]
                    .windows(2)
                    .map(|w| {
                        let (p, q) = (v(&w[0]), v(&w[1]));
                        let h = ((v(k) - p).dot(q - p) / (q - p).length_squared()).clamp(0.0, 1.0);
                        (v(k) - p - (q - p) * h).length()
                    })
                    .fold(f32::INFINITY, f32::min);
                assert!(
                    d <= 2.0 * PATH_TOLERANCE + 1e-6,
                    "layered {layered}: key at {}: {d}",
                    k[3]
                );
            }
        }
    }

    #[test]
    fn simplification_keeps_the_path_within_tolerance() {
        let pts: Vec<[f32; 4]> = (0..2000)
            .map(|i| {
                let a = i as f32 * 0.002;
                [a.cos(), (2.0 * a).sin() * 0.3, 0.0, i as f32]
            })
            .collect();
        let s = simplify(&pts, 0.0005);
        assert!(
            s.len() < pts.len() / 5 && s.len() > 10,
            "{} points",
            s.len()
        );
        assert_eq!(s.first(), pts.first());
        assert_eq!(s.last(), pts.last());
        assert!(s.windows(2).all(|w| w[0][3] < w[1][3]));
        let v = |p: &[f32; 4]| Vec3::new(p[0], p[1], p[2]);
        for p in &pts {
            let d = s
                .windows(2)
                .map(|w| {
                    let (a, b) = (v(&w[0]), v(&w[1]));
                    let h = ((v(p) - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                    (v(p) - a - (b - a) * h).length()
                })
                .fold(f32::INFINITY, f32::min);
            assert!(d <= 0.0005 + 1e-6, "{d}");
        }
        assert_eq!(simplify(&pts[..2], 0.1).len(), 2);
        assert_eq!(path_colour(f32::NAN), PATH_START);
    }
}
