//! The desktop path drag (DESIGN §3.9, §5 "left-drag on a path"): which point of a drawn path
//! lies under the pointer (within [`PICK_RADIUS_PX`] of the projected polyline), the hover
//! highlight, and the press / move / wheel / Esc / release of a drag in the plane through the
//! point facing the camera, handed to the session. A press that does not move seeks the
//! playhead there. Must not touch: the GPU, the drag's maths (`core::drag`, through the
//! session), the document.

use glam::{Mat4, Vec2, Vec3};

use super::editor::Editor;
use crate::core::camera::project;
use crate::core::Effector;
use crate::editor::Command;
use crate::gpu::scene::{Trajectories, TrajectoryPath};
use crate::input::mouse::MouseDrag;

/// How close (pixels) the pointer must be to a projected path to hover or grab it.
pub const PICK_RADIUS_PX: f32 = 8.0;
/// How far (pixels) the pointer must move with the button held before a press on a path
/// becomes a drag (less is a click: it only seeks).
pub const DRAG_THRESHOLD_PX: f32 = 3.0;

/// A point of a drawn path under the pointer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathHit {
    pub effector: Effector,
    /// The path's time there, seconds.
    pub time: f64,
    /// The path's point there, scene space.
    pub point: Vec3,
    /// Distance from the pointer to the projected path, pixels (from the hand, metres, for
    /// [`nearest_in_space`]).
    pub distance: f32,
}

/// The point of `path` nearest pixel `p` on its projection through `clip_from_world` (a
/// `width` x `height` viewport), segment by segment, with the time interpolated along the
/// nearest segment. Points behind the camera are skipped.
pub fn nearest_on_path(
    clip_from_world: Mat4,
    width: u32,
    height: u32,
    path: &TrajectoryPath,
    p: Vec2,
) -> Option<PathHit> {
    let v = |q: &[f32; 4]| Vec3::new(q[0], q[1], q[2]);
    let projected: Vec<Option<Vec2>> = path
        .points
        .iter()
        .map(|q| project(clip_from_world, v(q), width, height))
        .collect();
    let mut best: Option<PathHit> = None;
    let mut consider = |d: f32, time: f64, point: Vec3| {
        if d.is_finite() && best.is_none_or(|b| d < b.distance) {
            best = Some(PathHit {
                effector: path.effector,
                time,
                point,
                distance: d,
            });
        }
    };
    for (i, q) in path.points.iter().enumerate() {
        let Some(a) = projected[i] else { continue };
        consider(a.distance(p), q[3] as f64, v(q));
        let (Some(Some(b)), Some(r)) = (projected.get(i + 1), path.points.get(i + 1)) else {
            continue;
        };
        let ab = *b - a;
        let len2 = ab.length_squared();
        if len2 <= 0.0 {
            continue;
        }
        let h = ((p - a).dot(ab) / len2).clamp(0.0, 1.0);
        // Interpolated in pixels: the time and point under the pointer on the drawn segment
        // (the perspective's non-linearity over one short segment is far below a pixel).
        let time = q[3] as f64 + (r[3] as f64 - q[3] as f64) * h as f64;
        consider((a + ab * h).distance(p), time, v(q).lerp(v(r), h));
    }
    best
}

/// The nearest point within [`PICK_RADIUS_PX`] of pixel `p` on the paths `which` accepts.
pub fn pick(
    clip_from_world: Mat4,
    width: u32,
    height: u32,
    trajectories: &Trajectories,
    which: impl Fn(Effector) -> bool,
    p: Vec2,
) -> Option<PathHit> {
    trajectories
        .paths
        .iter()
        .filter(|path| which(path.effector))
        .filter_map(|path| nearest_on_path(clip_from_world, width, height, path, p))
        .filter(|h| h.distance <= PICK_RADIUS_PX)
        .min_by(|a, b| a.distance.total_cmp(&b.distance))
}

/// How close (metres) a VR hand must be to a path for a pinch or trigger to grab it.
pub const VR_GRAB_RADIUS: f32 = 0.03;

/// The point of any path of `trajectories` nearest `p` in space (segment by segment, the time
/// interpolated along the nearest segment), when it lies within `radius` metres.
pub fn nearest_in_space(trajectories: &Trajectories, p: Vec3, radius: f32) -> Option<PathHit> {
    let v = |q: &[f32; 4]| Vec3::new(q[0], q[1], q[2]);
    let mut best: Option<PathHit> = None;
    for path in &trajectories.paths {
        for (i, q) in path.points.iter().enumerate() {
            let (a, ta) = (v(q), q[3] as f64);
            let (point, time) = match path.points.get(i + 1) {
                Some(r) => {
                    let ab = v(r) - a;
                    let len2 = ab.length_squared();
                    let h = if len2 > 0.0 {
                        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    (a + ab * h, ta + (r[3] as f64 - ta) * h as f64)
                }
                None => (a, ta),
            };
            let d = point.distance(p);
            if d.is_finite() && d <= radius && best.is_none_or(|b| d < b.distance) {
                best = Some(PathHit {
                    effector: path.effector,
                    time,
                    point,
                    distance: d,
                });
            }
        }
    }
    best
}

/// A left press on a path, until the release.
#[derive(Clone, Copy, Debug)]
struct Press {
    hit: PathHit,
    at: Vec2,
    plane: MouseDrag,
    /// The pointer moved past [`DRAG_THRESHOLD_PX`]: the session drags.
    dragging: bool,
}

/// The editor's path pointer: the paths as drawn (rebuilt when the take changes), the point
/// hovered and the press in progress.
#[derive(Default)]
pub struct PathPointer {
    cache: Option<Trajectories>,
    hover: Option<PathHit>,
    press: Option<Press>,
}

impl PathPointer {
    /// The point hovered (no press in progress).
    pub fn hover(&self) -> Option<PathHit> {
        self.hover
    }

    /// Whether a press on a path is held.
    pub fn pressed(&self) -> bool {
        self.press.is_some()
    }
}

impl Editor {
    /// The paths the pointer can take: the selected effector's, or every path in inspection
    /// mode.
    fn pickable(&self) -> impl Fn(Effector) -> bool {
        let (inspect, selected) = (self.inspect, self.doc().selected);
        move |e| inspect || selected == Some(e)
    }

    /// The point of a pickable path under pixel `p`.
    pub fn path_at(&mut self, p: Vec2) -> Option<PathHit> {
        let version = self.take_version();
        if self
            .paths
            .cache
            .as_ref()
            .is_none_or(|t| t.generation != version)
        {
            self.paths.cache = Some(Trajectories::from_take(self.take(), version));
        }
        let (w, h) = self.size;
        let clip = self.camera.clip_from_world(w, h);
        let which = self.pickable();
        pick(clip, w, h, self.paths.cache.as_ref()?, which, p)
    }

    /// The time span the highlight shows on a path: the drag's `[T − W, T + W]`, else the
    /// hovered point's span with the current falloff.
    pub fn path_highlight(&self) -> Option<(Effector, f64, f64)> {
        if let Some(d) = self.session.path_drag() {
            let (a, b) = d.times();
            return Some((d.effector(), a, b));
        }
        let hit = self.paths.hover?;
        let span = self.session.path_span(hit.effector, hit.time)?;
        Some((hit.effector, span.times.0, span.times.1))
    }

    /// A left press that no effector cube took: on a path, seeks the playhead to the point
    /// (selecting its effector in inspection mode) and arms a drag. Returns whether a path
    /// was hit.
    pub(super) fn path_press(&mut self) -> bool {
        let Some(hit) = self.path_at(self.pointer) else {
            return false;
        };
        if self.doc().selected != Some(hit.effector) {
            self.command(Command::Select(hit.effector));
        }
        self.command(Command::SetTime(hit.time));
        let forward = -self.camera.back();
        self.paths.hover = None;
        self.paths.press = self
            .ray(self.pointer)
            .and_then(|ray| MouseDrag::begin(&ray, hit.point, forward))
            .map(|plane| Press {
                hit,
                at: self.pointer,
                plane,
                dragging: false,
            });
        true
    }

    /// The pointer moved: the drag follows in the camera plane, or the hover is updated.
    pub(super) fn path_pointer_moved(&mut self, left_held: bool) {
        let Some(mut press) = self.paths.press else {
            self.paths.hover = if left_held || self.mouse_drag.is_some() {
                None
            } else {
                self.path_at(self.pointer)
            };
            return;
        };
        if !press.dragging {
            if self.pointer.distance(press.at) < DRAG_THRESHOLD_PX {
                return;
            }
            press.dragging = self
                .session
                .begin_path_drag(press.hit.effector, press.hit.time);
            self.carry_out();
            if !press.dragging {
                self.paths.press = None;
                return;
            }
            self.paths.press = Some(press);
        }
        let Some(pos) = self.ray(self.pointer).and_then(|r| press.plane.update(&r)) else {
            return;
        };
        let by = (pos - press.hit.point).as_dvec3();
        self.session.move_path_drag(by);
        self.carry_out();
    }

    /// The wheel while a path is dragged changes the falloff; returns whether it did.
    pub(super) fn path_wheel(&mut self, notches: f32) -> bool {
        if self.session.path_drag().is_none() {
            return false;
        }
        self.session.step_path_falloff(notches as f64);
        self.carry_out();
        true
    }

    /// Esc while a path is dragged cancels it; returns whether it did.
    pub(super) fn path_escape(&mut self) -> bool {
        if self.session.path_drag().is_none() {
            return false;
        }
        self.paths.press = None;
        self.session.cancel_path_drag();
        self.carry_out();
        true
    }

    /// The left button let go: a drag is committed (one undoable edit).
    pub(super) fn path_release(&mut self) {
        if self.paths.press.take().is_some_and(|p| p.dragging) {
            self.session.commit_path_drag();
            self.carry_out();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::camera::OrbitCamera;

    /// A straight path along +x at height 1, one point per 0.1 s.
    fn line() -> TrajectoryPath {
        let points: Vec<[f32; 4]> = (0..11)
            .map(|i| [i as f32 * 0.1 - 0.5, 1.0, 0.0, i as f32 * 0.1])
            .collect();
        TrajectoryPath {
            effector: Effector::LeftHand,
            keys: points.clone(),
            points,
            seconds: Vec::new(),
            tenths: Vec::new(),
        }
    }

    #[test]
    fn the_nearest_point_interpolates_time_along_the_projected_segment() {
        let cam = OrbitCamera {
            target: Vec3::new(0.0, 1.0, 0.0),
            ..OrbitCamera::default()
        };
        let (w, h) = (800, 600);
        let clip = cam.clip_from_world(w, h);
        let path = line();
        // A world point on the path between samples, seen 5 px off it.
        let on = Vec3::new(0.03, 1.0, 0.0);
        let px = cam.world_to_pixel(on, w, h).expect("visible");
        let along = cam
            .world_to_pixel(on + Vec3::X * 0.01, w, h)
            .expect("along")
            - px;
        let across = Vec2::new(-along.y, along.x).normalize();
        let off = px + across * 5.0;
        let hit = nearest_on_path(clip, w, h, &path, off).expect("hit");
        assert!((hit.distance - 5.0).abs() < 0.05, "{}", hit.distance);
        assert!((hit.time - 0.53).abs() < 1e-3, "{}", hit.time);
        assert!((hit.point - on).length() < 1e-3, "{}", hit.point);
        // Farther than the radius: nothing to pick.
        let tr = Trajectories {
            generation: 0,
            duration: 1.0,
            paths: vec![path],
            below: None,
            live: None,
        };
        let far = px + across * (PICK_RADIUS_PX + 2.0);
        assert!(pick(clip, w, h, &tr, |_| true, far).is_none());
        assert!(pick(clip, w, h, &tr, |_| true, off).is_some());
        assert!(pick(clip, w, h, &tr, |e| e != Effector::LeftHand, off).is_none());
    }

    fn editor() -> Editor {
        use crate::core::demo::{demo_take, RestTargets};
        use crate::core::hand::SceneMapping;
        use crate::editor::document::Document;
        use crate::editor::{Session, SessionOptions};
        use crate::input::pipeline::HandPipeline;
        use crate::input::source::LiveSource;
        let session = Session::new(
            Document::new(demo_take(&RestTargets::default())),
            SessionOptions::default(),
        );
        let mut ed = Editor::new(
            session,
            None,
            LiveSource::Mouse,
            HandPipeline::new(None, None, SceneMapping::default()),
            false,
        );
        ed.journal_dir = None;
        ed.autosave_dir = None;
        ed.size = (800, 600);
        ed
    }

    fn left(ed: &mut Editor, pressed: bool) {
        ed.dispatch(&crate::app::events::AppEvent::MouseButton {
            button: crate::app::events::Button::Left,
            pressed,
        });
    }

    fn move_to(ed: &mut Editor, p: Vec2) {
        ed.dispatch(&crate::app::events::AppEvent::MouseMove { x: p.x, y: p.y });
    }

    /// The pixel of the selected right hand's path at `t`, where no effector cube is.
    fn path_pixel(ed: &mut Editor, t: f64) -> Vec2 {
        let e = Effector::RightHand;
        ed.command(Command::Select(e));
        let p = ed.take().track(e).expect("track").position(t).as_vec3();
        for place in ed.session.places.iter_mut() {
            place.0 = Vec3::new(0.0, -50.0, 0.0);
        }
        ed.camera.world_to_pixel(p, 800, 600).expect("on screen")
    }

    #[test]
    fn a_left_drag_on_the_path_moves_it_in_the_camera_plane_and_a_click_seeks() {
        let mut ed = editor();
        let t = 2.0;
        let px = path_pixel(&mut ed, t);
        let before = ed.take().clone();
        // Hover: the point and its span are highlighted.
        move_to(&mut ed, px + Vec2::new(0.0, 2.0));
        let hover = ed.paths.hover().expect("hovered");
        // The demo dance repeats: the point hovered may be another pass through the same place.
        let at = |ed: &Editor, t: f64| {
            let p = ed
                .take()
                .track(Effector::RightHand)
                .expect("track")
                .position(t);
            ed.camera
                .world_to_pixel(p.as_vec3(), 800, 600)
                .expect("on screen")
        };
        assert!(at(&ed, hover.time).distance(px) < 2.5, "{}", hover.time);
        let (e, a, b) = ed.path_highlight().expect("highlight");
        assert_eq!(e, Effector::RightHand);
        assert!(a < hover.time && hover.time < b);
        // A click without moving seeks and changes nothing.
        move_to(&mut ed, px);
        left(&mut ed, true);
        left(&mut ed, false);
        let seek = ed.session.time();
        assert!(at(&ed, seek).distance(px) < 0.5, "{seek}");
        assert_eq!(ed.take(), &before);
        assert!(!ed.doc().can_undo());
        // A drag 40 px to the right: the point moves along the camera's right.
        left(&mut ed, true);
        move_to(&mut ed, px + Vec2::new(20.0, 0.0));
        move_to(&mut ed, px + Vec2::new(40.0, 0.0));
        let d = ed.session.path_drag().expect("dragging").by().as_vec3();
        assert!(d.dot(ed.camera.right()) > 0.02, "{d}");
        assert!(
            d.dot(ed.camera.back()).abs() < 1e-4,
            "in the plane facing the camera: {d}"
        );
        let (w, distance) = (ed.session.path_falloff(), ed.camera.distance);
        ed.dispatch(&crate::app::events::AppEvent::Scroll { dy: 2.0 });
        assert!(ed.session.path_falloff() > w, "the wheel widens W");
        assert_eq!(ed.camera.distance, distance, "and does not zoom");
        left(&mut ed, false);
        assert!(ed.session.path_drag().is_none());
        assert!(ed.doc().undo_label().is_some_and(|l| l.contains("drag")));
        ed.command(Command::Undo);
        assert_eq!(ed.take(), &before);
    }

    #[test]
    fn escape_cancels_a_path_drag() {
        let mut ed = editor();
        let px = path_pixel(&mut ed, 2.0);
        let before = ed.take().clone();
        let distance = ed.camera.distance;
        move_to(&mut ed, px);
        left(&mut ed, true);
        move_to(&mut ed, px + Vec2::new(0.0, -30.0));
        assert!(ed.session.path_drag().is_some());
        assert_ne!(ed.take(), &before);
        ed.dispatch(&crate::app::events::AppEvent::Scroll { dy: 1.0 });
        assert_eq!(ed.camera.distance, distance, "the wheel is the falloff's");
        ed.dispatch(&crate::app::events::AppEvent::Key {
            key: crate::app::events::KeyName("escape".into()),
            pressed: true,
            mods: Default::default(),
            text: None,
        });
        assert!(ed.session.path_drag().is_none());
        assert_eq!(ed.take(), &before);
        move_to(&mut ed, px + Vec2::new(0.0, -60.0));
        left(&mut ed, false);
        assert_eq!(ed.take(), &before, "the release after Esc commits nothing");
        assert!(!ed.doc().can_undo());
    }

    #[test]
    fn a_hand_within_3_cm_of_a_path_finds_its_nearest_point() {
        let tr = Trajectories {
            generation: 0,
            duration: 1.0,
            paths: vec![line()],
            below: None,
            live: None,
        };
        let hand = Vec3::new(0.07, 1.02, 0.01);
        let hit = nearest_in_space(&tr, hand, VR_GRAB_RADIUS).expect("near the line");
        assert_eq!(hit.effector, Effector::LeftHand);
        assert!((hit.time - 0.57).abs() < 1e-5, "{}", hit.time);
        assert!((hit.point - Vec3::new(0.07, 1.0, 0.0)).length() < 1e-5);
        assert!(nearest_in_space(&tr, Vec3::new(0.07, 1.05, 0.0), VR_GRAB_RADIUS).is_none());
    }

    #[test]
    fn inspection_mode_drags_any_path_and_selects_its_effector() {
        let mut ed = editor();
        let px = path_pixel(&mut ed, 2.0);
        ed.command(Command::Select(Effector::Head));
        // Outside inspection mode only the selected (head) path can be taken.
        move_to(&mut ed, px);
        assert!(ed
            .paths
            .hover()
            .is_none_or(|h| h.effector == Effector::Head));
        ed.inspect = true;
        move_to(&mut ed, px + Vec2::new(0.5, 0.0));
        left(&mut ed, true);
        move_to(&mut ed, px + Vec2::new(30.0, 10.0));
        let drag = ed.session.path_drag().expect("dragging");
        assert_eq!(drag.effector(), Effector::RightHand);
        assert_eq!(ed.doc().selected, Some(Effector::RightHand));
        left(&mut ed, false);
        assert!(ed.doc().can_undo());
    }
}
