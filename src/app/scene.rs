//! The editor's scene for one frame, shared by the desktop window and the VR session: the
//! trajectories (rebuilt when the take changes, and a few times a second from a recording in
//! progress), the posed rig, the effector cubes, the hand cursors, the ghosts and the marks of
//! the last cleanup's foot contacts. Must not touch windows, swapchains or OpenXR.

use std::time::{Duration, Instant};

use glam::{Mat4, Vec3};

use super::editor::Editor;
use crate::core::Effector;
use crate::editor::session::Recording;
use crate::gpu::scene::MeshId;
use crate::gpu::scene::{CharacterPose, ContactMark, HandCursor, TrajectoryView};
use crate::gpu::take_scene::{self, Posing};
use crate::gpu::{EffectorCube, EffectorState, FrameInput, Trajectories};

/// How often the path of a recording in progress is redrawn.
const LIVE_PATH_EVERY: Duration = Duration::from_millis(200);
/// Trajectory generations of live paths (never equal to a document's).
const LIVE_GENERATION: u64 = 1 << 63;
/// A hand cursor is drawn while its newest sample is younger than this (seconds).
const CURSOR_TTL: f64 = 0.5;

/// The take with the recording so far placed where finishing it now would put it.
fn live_take(take: &crate::core::Take, rec: &Recording) -> Option<crate::core::Take> {
    let samples = rec.samples();
    if samples.len() < 2 {
        return None;
    }
    let track = crate::core::Track::new(samples.to_vec()).ok()?;
    let e = rec.effector();
    let placed = crate::editor::recording::place(
        take.track_in(rec.layer(), e),
        track,
        rec.start(),
        rec.end(),
        rec.segment(),
    )
    .ok()?;
    let mut live = take.clone();
    crate::editor::recording::apply_to_layer(&mut live, rec.layer(), e, placed).ok()?;
    Some(live)
}

/// What persists between frames: the trajectories drawn and when the live path was rebuilt.
#[derive(Default)]
pub struct SceneBuilder {
    trajectories: Option<Trajectories>,
    live_path_at: Option<Instant>,
    live_paths: u64,
    /// The document generation the live paths were built from.
    live_base: Option<u64>,
    /// The times of the dragged path evaluated again in the last frame of a path drag.
    drag_window: Option<(f64, f64)>,
}

/// One frame's scene data, owned; [`SceneFrame::with_input`] lends it as a `FrameInput`.
pub struct SceneFrame {
    skinning: Vec<Mat4>,
    cubes: Vec<EffectorCube>,
    cursors: Vec<HandCursor>,
    ghost_poses: Vec<Vec<Mat4>>,
    view: TrajectoryView,
    contacts: Vec<ContactMark>,
}

impl SceneBuilder {
    /// Poses the rig at the editor's playhead (with the live effectors) and gathers the
    /// frame; `extra_cursors` are drawn besides the editor's own hand (VR's second hand).
    pub fn prepare(
        &mut self,
        ed: &mut Editor,
        posing: &mut dyn Posing,
        extra_cursors: &[HandCursor],
    ) -> SceneFrame {
        let generation = ed.take_version();
        if let Some(rec) = ed.session.recording() {
            if self
                .live_path_at
                .is_none_or(|t| t.elapsed() >= LIVE_PATH_EVERY)
            {
                self.live_path_at = Some(Instant::now());
                self.live_paths += 1;
                if let Some(take) = live_take(ed.take(), rec) {
                    let live = LIVE_GENERATION | self.live_paths;
                    // The other tracks are the document's: their paths are kept when the ones
                    // drawn come from this document (or a live take of it).
                    let same_document = |t: &Trajectories| {
                        t.generation == generation
                            || (t.generation & LIVE_GENERATION != 0
                                && self.live_base == Some(generation))
                    };
                    self.trajectories = Some(match self.trajectories.take() {
                        Some(previous) if same_document(&previous) => {
                            Trajectories::rebuilt(&take, live, rec.effector(), previous)
                        }
                        _ => Trajectories::from_take(&take, live),
                    });
                    self.live_base = Some(generation);
                }
            }
        } else {
            // The faint path below the selected layer, of the selected effector.
            let below = ed
                .doc()
                .target()
                .zip(ed.doc().selected)
                .map(|(l, e)| (e, l));
            // A path drag changes only its track since it began, and that within a window of
            // time: the other paths, and the dragged one outside the window, are kept. (The
            // window of the last frame is evaluated too: W may have shrunk since.)
            let dragged = ed
                .session
                .path_drag()
                .map(|d| ed.take_version_of(d.began_at()));
            let now = ed.session.path_drag_window();
            let window = now.map(|(e, (a, b))| {
                let (a, b) = self
                    .drag_window
                    .map_or((a, b), |(pa, pb)| (a.min(pa), b.max(pb)));
                (e, (a, b))
            });
            if self
                .trajectories
                .as_ref()
                .is_none_or(|t| t.generation != generation)
            {
                self.drag_window = now.map(|(_, w)| w);
            }
            self.trajectories = Some(match self.trajectories.take() {
                Some(t) if t.generation == generation && t.below_of() == below => t,
                Some(t) if t.generation == generation => t.with_below(ed.take(), below),
                previous => {
                    self.live_path_at = None;
                    let rebuilt = match (previous, dragged, window) {
                        (Some(previous), Some(from), Some((e, window)))
                            if previous.generation & LIVE_GENERATION == 0
                                && previous.generation >= from
                                && previous.generation < generation =>
                        {
                            previous.respliced(ed.take(), generation, e, window)
                        }
                        _ => Trajectories::from_take(ed.take(), generation),
                    };
                    if rebuilt.below_of() == below {
                        rebuilt
                    } else {
                        rebuilt.with_below(ed.take(), below)
                    }
                }
            });
        }
        let targets = ed.session.targets();
        let (skinning, places) = posing.pose(&targets);
        ed.session.places = places;
        let session = &ed.session;
        let grabbed = session
            .grab()
            .map(|g| g.effector)
            .or(session.dragged().map(|d| d.0))
            .or(session.recording().map(|r| r.effector()));
        let selected = session.doc.selected;
        let cubes = Effector::ALL
            .iter()
            .map(|&e| EffectorCube {
                effector: e,
                position: places[e.index()].0,
                rotation: places[e.index()].1,
                state: if grabbed == Some(e) {
                    EffectorState::Grabbed
                } else if selected == Some(e) {
                    EffectorState::Selected
                } else {
                    EffectorState::Normal
                },
            })
            .collect();
        let now = ed.now();
        let holding = session.grab().is_some() || session.recording().is_some();
        let mut cursors: Vec<HandCursor> = session
            .hand()
            .filter(|h| now - h.at < CURSOR_TTL || (holding && session.hand_lost()))
            .map(|h| HandCursor {
                position: h.sample.palm_scene,
                grabbing: holding,
                lost: session.hand_lost(),
            })
            .into_iter()
            .collect();
        cursors.extend_from_slice(extra_cursors);
        let ghost_poses = if ed.inspect {
            take_scene::ghost_skinning(posing, ed.take(), 8)
        } else {
            Vec::new()
        };
        let view = TrajectoryView {
            time: session.time(),
            selected,
            segment: session
                .doc
                .segment_start
                .map(|s| (s, session.doc.segment_end.unwrap_or(-1.0))),
            inspect: ed.inspect,
            key_dots: true,
            drag_span: ed.path_highlight(),
        };
        SceneFrame {
            skinning,
            cubes,
            cursors,
            ghost_poses,
            view,
            contacts: session.contacts().iter().map(ContactMark::from).collect(),
        }
    }

    pub fn trajectories(&self) -> Option<&Trajectories> {
        self.trajectories.as_ref()
    }
}

impl SceneFrame {
    /// Lends the frame as a `FrameInput` seen by `ed`'s camera (VR replaces the view per eye).
    pub fn with_input<R>(
        &self,
        builder: &SceneBuilder,
        meshes: &[MeshId],
        camera: crate::core::camera::OrbitCamera,
        f: impl FnOnce(&FrameInput<'_>) -> R,
    ) -> R {
        let ghosts = take_scene::ghosts_of(&self.ghost_poses);
        let input = FrameInput {
            grid: true,
            character: (!meshes.is_empty()).then_some(CharacterPose {
                meshes,
                skinning: &self.skinning,
                world_from_model: Mat4::IDENTITY,
            }),
            ghosts: &ghosts,
            cubes: &self.cubes,
            cursors: &self.cursors,
            trajectories: builder.trajectories(),
            view: self.view,
            contacts: &self.contacts,
            ..FrameInput::empty(camera)
        };
        f(&input)
    }
}

/// A cursor for a hand at `position` (scene space).
pub fn cursor(position: Vec3, grabbing: bool) -> HandCursor {
    HandCursor {
        position,
        grabbing,
        lost: false,
    }
}
