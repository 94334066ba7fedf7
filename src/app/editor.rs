//! The editor's session state and its one dispatch function: every input event (window or
//! script) and every UI button becomes an [`Action`] applied here to the document, the
//! playhead, the camera, the recording and the grab. Must not touch: Vulkan, winit windows
//! (the window loop owns those and calls in here).

use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use glam::{Quat, Vec2, Vec3};

use super::events::{AppEvent, Button, Mods};
use crate::core::camera::{OrbitCamera, ViewPreset};
use crate::core::edit::Smoothing;
use crate::core::hand::{HandFrame, HandSample};
use crate::core::recorder::Recorder;
use crate::core::reduce::Reduction;
use crate::core::transform::{Plan, Range};
use crate::core::{Effector, Take};
use crate::editor::document::Document;
use crate::editor::recording;
use crate::gpu::renderer::CUBE_SIZE;
use crate::input::mouse::{pick, MouseDrag, Ray};
use crate::input::pipeline::HandPipeline;
use crate::input::source::LiveSource;
use crate::io::journal::{JournalHeader, JournalWriter};

/// How close (metres) the hand cursor must be to a cube for D to grab it.
pub const GRAB_RADIUS: f32 = 0.15;
/// Grab strength (0..1) at which a closing hand grabs, and under which it lets go.
pub const GESTURE_GRAB: f32 = 0.8;
pub const GESTURE_RELEASE: f32 = 0.5;
/// The journal is flushed at least this often while recording.
pub const JOURNAL_FLUSH: Duration = Duration::from_millis(250);
/// Autosave period of a changed take.
pub const AUTOSAVE_EVERY: Duration = Duration::from_secs(30);
/// How long a status message stays on screen.
pub const MESSAGE_TTL: Duration = Duration::from_secs(8);
/// Mouse wheel depth step while dragging an effector, metres per notch.
pub const WHEEL_DEPTH_STEP: f32 = 0.05;

/// Every editor command (a shortcut or a button).
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// R: record the selected effector (or replay from the start when none is selected).
    Record,
    /// F: finish the recording.
    Finish,
    /// Space.
    TogglePlay,
    /// Jump the playhead to the start.
    Rewind,
    /// Move the playhead by this many seconds (arrow keys).
    Step(f64),
    /// M: the next smoothing method.
    NextSmoothing,
    SegmentStart,
    SegmentEnd,
    ClearSegment,
    /// O.
    Smooth,
    /// Shift+S.
    Save,
    Copy,
    PasteMirrored,
    Undo,
    Redo,
    /// Tab.
    NextEffector,
    Select(Effector),
    ToggleHelp,
    ToggleInspect,
    View(ViewPreset),
    /// Apply the transform panel.
    ApplyTransform,
    SetTime(f64),
    /// Leave (asks about unsaved changes unless forced).
    Close {
        force: bool,
    },
    /// Save, then leave.
    SaveAndClose,
    CancelClose,
    /// Open a take file (refused while there are unsaved changes).
    Open(PathBuf),
    /// Save to a new path, which becomes the take's file.
    SaveAs(PathBuf),
    /// Start an empty take (refused while there are unsaved changes).
    NewTake,
}

/// The smoothing panel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothingPanel {
    /// 0 blend, 1 retime, 2 retime-local.
    pub method: usize,
    pub window: f64,
    pub factor: f64,
}

impl SmoothingPanel {
    pub const METHODS: [&'static str; 3] = ["blend", "retime", "retime-local"];

    pub fn smoothing(&self) -> Smoothing {
        match self.method {
            1 => Smoothing::Retime {
                factor: self.factor,
            },
            2 => Smoothing::RetimeLocal {
                factor: self.factor,
                window: self.window,
            },
            _ => Smoothing::Blend {
                window: self.window,
            },
        }
    }
}

impl Default for SmoothingPanel {
    fn default() -> Self {
        SmoothingPanel {
            method: 0,
            window: 0.5,
            factor: 10.0,
        }
    }
}

/// The transform panel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransformPanel {
    pub all: bool,
    pub speed: f64,
    pub translate: [f64; 3],
    pub rotate_xoy: f64,
    pub scale: f64,
    pub use_pivot: bool,
    pub pivot: [f64; 3],
    /// Only the segment markers' range (else the whole track).
    pub in_segment: bool,
}

impl Default for TransformPanel {
    fn default() -> Self {
        TransformPanel {
            all: false,
            speed: 1.0,
            translate: [0.0; 3],
            rotate_xoy: 0.0,
            scale: 1.0,
            use_pivot: false,
            pivot: [0.0; 3],
            in_segment: false,
        }
    }
}

/// A recording in progress.
pub struct Recording {
    pub effector: Effector,
    pub recorder: Recorder,
    /// Playhead at the start, seconds.
    pub start: f64,
    pub end: Option<f64>,
    pub segment: bool,
    /// The effector's place when recording began (kept as an offset from the hand).
    pub base: (Vec3, Quat),
    /// Offsets fixed by the first hand sample: effector = hand + offset, rotation = hand * rot.
    offset: Option<(Vec3, Quat)>,
    /// The mouse drives the effector (wall clock samples).
    pub mouse: bool,
    wall_start: Instant,
    pub journal: Option<JournalWriter>,
    last_flush: Instant,
    /// Where the effector is now.
    pub current: Option<(Vec3, Quat)>,
    /// A sample arrived past the segment's end.
    full: bool,
}

impl Recording {
    /// A closed segment is full: the recording has lasted `end - start` on its own clock.
    pub fn reached_end(&self) -> bool {
        self.full
            || self
                .end
                .is_some_and(|e| self.recorder.duration() >= e - self.start - 1e-9)
    }
}

/// A grab: the effector follows the hand with the offset fixed at the grab.
#[derive(Clone, Copy, Debug)]
pub struct Grab {
    pub effector: Effector,
    pub offset: Vec3,
    pub current: Vec3,
}

/// A status line.
#[derive(Clone, Debug)]
pub struct Message {
    pub text: String,
    pub error: bool,
    pub at: Instant,
}

/// One frame's timing, for the frame log.
#[derive(Clone, Copy, Debug)]
pub struct FrameTiming {
    pub at: f64,
    /// Whole redraw: UI, scene, recording and submitting the frame, waiting for a free frame.
    pub cpu_ms: f64,
    /// Building and tessellating the egui UI.
    pub ui_ms: f64,
    /// Posing the rig and filling the scene.
    pub scene_ms: f64,
    pub interval_ms: f64,
    pub recording: bool,
    /// Source sample drained -> frame presented, for the newest sample of this frame.
    pub latency_ms: Option<f64>,
}

pub struct Editor {
    pub doc: Document,
    pub take_path: Option<PathBuf>,
    pub time: f64,
    pub playing: bool,
    pub camera: OrbitCamera,
    pub inspect: bool,
    pub messages: VecDeque<Message>,
    pub recording: Option<Recording>,
    pub grab: Option<Grab>,
    pub mouse_drag: Option<(Effector, MouseDrag, Vec3)>,
    pub smoothing: SmoothingPanel,
    pub transform: TransformPanel,
    pub show_help: bool,
    pub confirm_close: bool,
    pub quit: bool,
    pub source: LiveSource,
    pipeline: HandPipeline,
    frames: Vec<HandFrame>,
    /// The newest hand sample and when it was drained.
    pub hand: Option<(HandSample, Instant)>,
    pub d_held: bool,
    gesture_grab: bool,
    mods: Mods,
    pub pointer: Vec2,
    pressed: [bool; 3],
    last_pointer: Vec2,
    /// Where each effector is drawn (last frame's pose), for picking and grabbing.
    pub places: [(Vec3, Quat); 6],
    pub size: (u32, u32),
    /// Whether egui wants the pointer / keyboard (set by the UI each frame).
    pub ui_wants_pointer: bool,
    pub ui_wants_keyboard: bool,
    pub screenshot_requests: Vec<PathBuf>,
    last_autosave: Instant,
    pub autosave_dir: Option<PathBuf>,
    pub journal_dir: Option<PathBuf>,
    /// Something changed: draw a frame.
    pub dirty_view: bool,
    pub timings: Vec<FrameTiming>,
    journal_seq: u32,
    doc_epoch: u64,
    /// The file field of the UI.
    pub file_field: String,
    /// The loaded rig, as the side panel names it.
    pub rig: Option<crate::io::gltf_rig::RigSummary>,
}

impl Editor {
    pub fn new(
        doc: Document,
        take_path: Option<PathBuf>,
        source: LiveSource,
        pipeline: HandPipeline,
        inspect: bool,
    ) -> Editor {
        let journal_dir = crate::io::journal::journal_dir();
        Editor {
            doc,
            take_path,
            time: 0.0,
            playing: false,
            camera: OrbitCamera::default(),
            inspect,
            messages: VecDeque::new(),
            recording: None,
            grab: None,
            mouse_drag: None,
            smoothing: SmoothingPanel::default(),
            transform: TransformPanel::default(),
            show_help: false,
            confirm_close: false,
            quit: false,
            source,
            pipeline,
            frames: Vec::new(),
            hand: None,
            d_held: false,
            gesture_grab: false,
            mods: Mods::default(),
            pointer: Vec2::ZERO,
            pressed: [false; 3],
            last_pointer: Vec2::ZERO,
            places: [(Vec3::ZERO, Quat::IDENTITY); 6],
            size: (1, 1),
            ui_wants_pointer: false,
            ui_wants_keyboard: false,
            screenshot_requests: Vec::new(),
            last_autosave: Instant::now(),
            autosave_dir: journal_dir.clone(),
            journal_dir,
            dirty_view: true,
            timings: Vec::new(),
            journal_seq: 0,
            doc_epoch: 0,
            file_field: String::new(),
            rig: None,
        }
    }

    pub fn info(&mut self, text: impl Into<String>) {
        self.push_message(text.into(), false);
    }

    pub fn error(&mut self, text: impl Into<String>) {
        self.push_message(text.into(), true);
    }

    fn push_message(&mut self, text: String, error: bool) {
        // The status line also goes to stderr, for scripted sessions and logs.
        if error {
            eprintln!("airpuppet: error: {text}");
        } else {
            eprintln!("airpuppet: {text}");
        }
        self.messages.push_back(Message {
            text,
            error,
            at: Instant::now(),
        });
        while self.messages.len() > 6 {
            self.messages.pop_front();
        }
        self.dirty_view = true;
    }

    pub fn take(&self) -> &Take {
        self.doc.take()
    }

    /// Whether frames must be drawn continuously.
    pub fn animating(&self) -> bool {
        self.playing || self.recording.is_some() || self.grab.is_some()
    }

    /// The take's name for files.
    pub fn take_name(&self) -> String {
        match &self.take_path {
            Some(p) => crate::io::take_file::take_name(p),
            None => self.take().name.clone(),
        }
    }

    /// Source status for the UI: `leap ws://…: streaming`, `replay: ended`, `mouse`.
    pub fn source_status(&self) -> String {
        match self.source {
            LiveSource::Mouse => "mouse".into(),
            _ => format!("{}: {}", self.source.name(), self.source.state().name()),
        }
    }

    /// Index of the key at or before the playhead in the selected track, and the key count.
    pub fn key_index(&self) -> Option<(usize, usize)> {
        let track = self.take().track(self.doc.selected?)?;
        let keys = track.keys();
        let i = keys.partition_point(|k| k.t <= self.time).saturating_sub(1);
        Some((i, keys.len()))
    }

    // ----- the one dispatch function -----

    /// Handles one input event, from the window or a script.
    pub fn dispatch(&mut self, ev: &AppEvent) {
        self.dirty_view = true;
        match ev {
            AppEvent::Key {
                key, pressed, mods, ..
            } => {
                match key.0.as_str() {
                    "shift" => self.mods.shift = *pressed,
                    "ctrl" => self.mods.ctrl = *pressed,
                    "alt" => self.mods.alt = *pressed,
                    _ => {}
                }
                let mods = Mods {
                    shift: mods.shift || self.mods.shift,
                    ctrl: mods.ctrl || self.mods.ctrl,
                    alt: mods.alt || self.mods.alt,
                };
                if key.0 == "d" {
                    if *pressed && !self.d_held {
                        self.d_held = true;
                        self.try_grab();
                    } else if !*pressed {
                        self.d_held = false;
                        self.release_grab();
                    }
                    return;
                }
                if !*pressed || (self.ui_wants_keyboard && key.0 != "escape") {
                    return;
                }
                if let Some(a) = shortcut(&key.0, mods) {
                    self.apply(a);
                }
            }
            AppEvent::MouseMove { x, y } => {
                let p = Vec2::new(*x, *y);
                let d = p - self.last_pointer;
                self.pointer = p;
                self.last_pointer = p;
                let h = self.size.1.max(1) as f32;
                let orbit_button = self.pressed[1] || self.pressed[2];
                if orbit_button && self.mouse_drag.is_none() {
                    if self.pressed[1] && self.mods.shift {
                        self.camera.pan(-d.x / h, d.y / h);
                    } else {
                        self.camera.orbit(-d.x * 0.01, d.y * 0.01);
                    }
                }
                if let Some((e, drag, _)) = self.mouse_drag {
                    if let Some(ray) = self.ray(p) {
                        if let Some(pos) = drag.update(&ray) {
                            self.mouse_drag = Some((e, drag, pos));
                        }
                    }
                }
            }
            AppEvent::MouseButton { button, pressed } => {
                let i = match button {
                    Button::Left => 0,
                    Button::Middle => 1,
                    Button::Right => 2,
                };
                if *pressed && self.ui_wants_pointer {
                    return;
                }
                self.pressed[i] = *pressed;
                if *button == Button::Left {
                    if *pressed {
                        self.mouse_press();
                    } else {
                        self.mouse_drag = None;
                    }
                }
            }
            AppEvent::Scroll { dy } => {
                if self.ui_wants_pointer {
                    return;
                }
                if let Some((e, mut drag, _)) = self.mouse_drag {
                    if let Some(ray) = self.ray(self.pointer) {
                        if let Some(pos) = drag.wheel(*dy, WHEEL_DEPTH_STEP, &ray) {
                            self.mouse_drag = Some((e, drag, pos));
                        }
                    }
                } else {
                    self.camera.zoom(0.9f32.powf(*dy));
                }
            }
            AppEvent::Screenshot(p) => self.screenshot_requests.push(p.clone()),
            AppEvent::Quit => self.apply(Action::Close { force: true }),
            AppEvent::CloseRequested => self.apply(Action::Close { force: false }),
        }
    }

    /// A ray through pixel `p` (physical pixels) in scene space.
    pub fn ray(&self, p: Vec2) -> Option<Ray> {
        let (w, h) = self.size;
        let inv = self.camera.clip_from_world(w, h).inverse();
        let ndc = Vec2::new(
            p.x / w.max(1) as f32 * 2.0 - 1.0,
            p.y / h.max(1) as f32 * 2.0 - 1.0,
        );
        let near = inv.project_point3(ndc.extend(0.0));
        let far = inv.project_point3(ndc.extend(1.0));
        let dir = far - near;
        (near.is_finite() && dir.is_finite() && dir.length_squared() > 0.0)
            .then(|| Ray::new(near, dir))
    }

    fn mouse_press(&mut self) {
        let Some(ray) = self.ray(self.pointer) else {
            return;
        };
        let centres: Vec<Vec3> = self.places.iter().map(|p| p.0).collect();
        if let Some((i, _)) = pick(&ray, &centres, CUBE_SIZE * 0.75) {
            let e = Effector::ALL[i];
            self.doc.selected = Some(e);
            let forward = -self.camera.back();
            if let Some(drag) = MouseDrag::begin(&ray, centres[i], forward) {
                self.mouse_drag = Some((e, drag, centres[i]));
            }
            return;
        }
        // A click near a trajectory point jumps the playhead to its time.
        if let Some(t) = self.path_time_at(self.pointer) {
            self.set_time(t);
        }
    }

    fn path_time_at(&self, p: Vec2) -> Option<f64> {
        let (w, h) = self.size;
        let clip = self.camera.clip_from_world(w, h);
        let tr = crate::gpu::Trajectories::from_take(self.take(), 0);
        let mut best: Option<(f32, f64)> = None;
        for path in &tr.paths {
            if !self.inspect && Some(path.effector) != self.doc.selected {
                continue;
            }
            for q in &path.points {
                if let Some(s) =
                    crate::core::camera::project(clip, Vec3::new(q[0], q[1], q[2]), w, h)
                {
                    let d = s.distance(p);
                    if d < 8.0 && best.is_none_or(|b| d < b.0) {
                        best = Some((d, q[3] as f64));
                    }
                }
            }
        }
        best.map(|b| b.1)
    }

    fn try_grab(&mut self) {
        let Some((hand, _)) = self.hand else {
            self.error("D: no hand is tracked (the grab needs a hand cursor)");
            return;
        };
        let p = hand.palm_scene;
        let nearest = Effector::ALL
            .iter()
            .map(|&e| (e, self.places[e.index()].0.distance(p)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        match nearest {
            Some((e, d)) if d <= GRAB_RADIUS => {
                let place = self.places[e.index()].0;
                self.doc.selected = Some(e);
                self.grab = Some(Grab {
                    effector: e,
                    offset: place - p,
                    current: place,
                });
                self.info(format!("grabbed {e}"));
            }
            _ => self.info("D: the hand cursor touches no effector"),
        }
    }

    fn release_grab(&mut self) {
        self.grab = None;
    }

    pub fn set_time(&mut self, t: f64) {
        if self.recording.is_some() {
            return;
        }
        let end = self.take().duration().max(0.0);
        self.time = if t.is_finite() {
            t.clamp(0.0, end)
        } else {
            0.0
        };
        self.dirty_view = true;
    }

    /// Applies a command.
    pub fn apply(&mut self, a: Action) {
        self.dirty_view = true;
        match a {
            Action::Record => self.start_recording(),
            Action::Finish => self.finish_recording(),
            Action::TogglePlay => {
                if self.recording.is_some() {
                    return self.error("recording: press F to finish first");
                }
                self.playing = !self.playing;
                if self.playing && self.time >= self.take().duration() {
                    self.time = 0.0;
                }
            }
            Action::Rewind => self.set_time(0.0),
            Action::Step(dt) => self.set_time(self.time + dt),
            Action::NextSmoothing => {
                self.smoothing.method = (self.smoothing.method + 1) % SmoothingPanel::METHODS.len();
                let name = SmoothingPanel::METHODS[self.smoothing.method];
                self.info(format!("smoothing method {name}"));
            }
            Action::SegmentStart => {
                self.doc.segment_start = Some(self.time);
                if self.doc.segment_end.is_some_and(|e| e < self.time) {
                    self.doc.segment_end = None;
                }
                self.info(format!("segment start {:.3} s", self.time));
            }
            Action::SegmentEnd => {
                if self.doc.segment_start.is_some_and(|s| self.time < s) {
                    return self.error(format!(
                        "segment end {:.3} s is before its start",
                        self.time
                    ));
                }
                self.doc.segment_end = Some(self.time);
                if self.doc.segment_start.is_none() {
                    self.doc.segment_start = Some(0.0);
                }
                self.info(format!("segment end {:.3} s", self.time));
            }
            Action::ClearSegment => {
                self.doc.segment_start = None;
                self.doc.segment_end = None;
                self.info("segment cleared");
            }
            Action::Smooth => {
                let how = self.smoothing.smoothing();
                let name = SmoothingPanel::METHODS[self.smoothing.method.min(2)];
                match self.doc.smooth_last(how) {
                    Ok(()) => self.info(format!("smoothed the last overwrite ({name})")),
                    Err(e) => self.error(format!("smooth: {e}")),
                }
            }
            Action::Save => self.save(),
            Action::Copy => match self.doc.selected {
                None => self.error("copy: select an effector first (Tab)"),
                Some(e) => match self.doc.copy(e) {
                    Ok(()) => self.info(format!("copied {e}")),
                    Err(err) => self.error(format!("copy: {err}")),
                },
            },
            Action::PasteMirrored => match self.doc.selected {
                None => self.error("paste: select an effector first (Tab)"),
                Some(e) => match self.doc.paste_mirrored(e) {
                    Ok(()) => self.info(format!("pasted mirrored onto {e}")),
                    Err(err) => self.error(format!("paste: {err}")),
                },
            },
            Action::Undo => match self.doc.undo() {
                Ok(l) => self.info(format!("undid {l}")),
                Err(e) => self.error(format!("undo: {e}")),
            },
            Action::Redo => match self.doc.redo() {
                Ok(l) => self.info(format!("redid {l}")),
                Err(e) => self.error(format!("redo: {e}")),
            },
            Action::NextEffector => {
                if self.recording.is_some() {
                    return self.error("recording: press F to finish first");
                }
                let e = self.doc.select_next();
                self.info(format!("selected {e}"));
            }
            Action::Select(e) => self.doc.selected = Some(e),
            Action::ToggleHelp => self.show_help = !self.show_help,
            Action::ToggleInspect => self.inspect = !self.inspect,
            Action::View(v) => self.camera.set_view(v),
            Action::ApplyTransform => self.apply_transform(),
            Action::SetTime(t) => self.set_time(t),
            Action::Close { force } => {
                if force || !self.doc.is_dirty() {
                    self.quit = true;
                } else {
                    self.confirm_close = true;
                }
            }
            Action::SaveAndClose => {
                self.save();
                if !self.doc.is_dirty() {
                    self.quit = true;
                }
                self.confirm_close = false;
            }
            Action::CancelClose => self.confirm_close = false,
            Action::Open(p) => {
                if self.refuse_replace("open") {
                    return;
                }
                match crate::io::take_file::load(&p) {
                    Ok(take) => {
                        self.replace_document(take, Some(p.clone()));
                        self.info(format!("opened {}", p.display()));
                    }
                    Err(e) => self.error(format!("open: {e}")),
                }
            }
            Action::SaveAs(p) => {
                if p.as_os_str().is_empty() {
                    return self.error("save as: type a file name first");
                }
                let old = self.take_path.replace(p);
                self.save();
                if self.doc.is_dirty() {
                    self.take_path = old;
                }
            }
            Action::NewTake => {
                if self.refuse_replace("new take") {
                    return;
                }
                self.replace_document(Take::new("untitled"), None);
                self.info("new take");
            }
        }
    }

    fn refuse_replace(&mut self, what: &str) -> bool {
        if self.recording.is_some() {
            self.error(format!("{what}: finish the recording first (F)"));
            return true;
        }
        if self.doc.is_dirty() {
            self.error(format!(
                "{what}: the take has unsaved changes; save first (Shift+S)"
            ));
            return true;
        }
        false
    }

    fn replace_document(&mut self, take: Take, path: Option<PathBuf>) {
        let mut doc = Document::new(take);
        doc.mark_saved();
        self.doc = doc;
        self.doc_epoch += 1;
        self.take_path = path;
        self.time = 0.0;
        self.playing = false;
        self.grab = None;
        self.mouse_drag = None;
    }

    /// Changes whenever the take changes, across documents (for GPU caches).
    pub fn take_version(&self) -> u64 {
        (self.doc_epoch << 40) ^ self.doc.generation()
    }

    fn apply_transform(&mut self) {
        let p = self.transform;
        let effectors: Vec<Effector> = if p.all {
            self.take().effectors()
        } else {
            match self.doc.selected {
                Some(e) => vec![e],
                None => return self.error("transform: select an effector first (Tab)"),
            }
        };
        let range = if p.in_segment {
            Range {
                start: self.doc.segment_start.unwrap_or(0.0),
                end: self.doc.segment_end,
            }
        } else {
            Range::ALL
        };
        let t = glam::DVec3::from_array(p.translate);
        let plan = Plan {
            range,
            speed: (p.speed != 1.0).then_some(p.speed),
            scale: (p.scale != 1.0).then_some(p.scale),
            rotate_xoy: (p.rotate_xoy != 0.0).then_some(p.rotate_xoy),
            translate: (t != glam::DVec3::ZERO).then_some(t),
            pivot: p.use_pivot.then(|| glam::DVec3::from_array(p.pivot)),
        };
        match self.doc.transform(&effectors, &plan) {
            Ok(()) => self.info(format!("transformed {} track(s)", effectors.len())),
            Err(e) => self.error(format!("transform: {e}")),
        }
    }

    /// Shift+S: atomic save to the take's file (a new take goes to `NAME.take.json` here).
    pub fn save(&mut self) {
        let path = self.take_path.clone().unwrap_or_else(|| {
            let name = crate::io::journal::file_safe(&self.take().name);
            PathBuf::from(format!("{name}.take.json"))
        });
        match crate::io::take_file::save(&path, self.take()) {
            Ok(()) => {
                self.doc.mark_saved();
                self.take_path = Some(path.clone());
                self.info(format!("saved {}", path.display()));
            }
            Err(e) => self.error(format!("save: {e}")),
        }
    }

    /// Saves a copy to `path` (for `--save-on-exit`).
    pub fn save_to(&mut self, path: &std::path::Path) -> Result<(), String> {
        crate::io::take_file::save(path, self.take()).map_err(|e| e.to_string())
    }

    fn start_recording(&mut self) {
        if self.recording.is_some() {
            return self.error("already recording: press F to finish");
        }
        let Some(e) = self.doc.selected else {
            // R without a selection: replay from the start.
            self.time = 0.0;
            self.playing = true;
            return self.info("replay");
        };
        let segment = self.doc.segment_start.is_some() || self.doc.segment_end.is_some();
        let start = if segment {
            self.doc.segment_start.unwrap_or(0.0)
        } else {
            self.time
        };
        let end = if segment { self.doc.segment_end } else { None };
        self.time = start;
        self.playing = false;
        let mouse = matches!(self.source, LiveSource::Mouse);
        let base = match (self.grab, self.mouse_drag) {
            (Some(g), _) if g.effector == e => (g.current, self.places[e.index()].1),
            (_, Some((d, _, p))) if d == e => (p, self.places[e.index()].1),
            _ => self.places[e.index()],
        };
        let journal = self.journal_dir.clone().and_then(|dir| {
            self.journal_seq += 1;
            let header = JournalHeader::new(
                self.take_path
                    .clone()
                    .map(|p| std::path::absolute(&p).unwrap_or(p)),
                &self.take_name(),
                e,
                start,
                end,
                segment,
            );
            let name = format!(
                "{}-{}-{}",
                self.take_name(),
                std::process::id(),
                self.journal_seq
            );
            match JournalWriter::create(&dir, &name, &header) {
                Ok(j) => Some(j),
                Err(err) => {
                    self.error(format!(
                        "journal {}: {err} (recording continues)",
                        dir.display()
                    ));
                    None
                }
            }
        });
        self.recording = Some(Recording {
            effector: e,
            recorder: Recorder::new(),
            start,
            end,
            segment,
            base,
            offset: None,
            mouse,
            wall_start: Instant::now(),
            journal,
            last_flush: Instant::now(),
            current: None,
            full: false,
        });
        let until = match end {
            Some(t) => format!(" until {t:.3} s"),
            None => String::new(),
        };
        self.info(format!(
            "recording {e} from {start:.3} s{until} (F finishes)"
        ));
    }

    fn finish_recording(&mut self) {
        let Some(mut rec) = self.recording.take() else {
            return self.error("F: not recording (R starts)");
        };
        if let Some(j) = rec.journal.as_mut() {
            let _ = j.flush();
        }
        let e = rec.effector;
        let samples = rec.recorder.samples().len();
        let journal = rec.journal.take();
        let Some(track) = rec.recorder.finish(Reduction::default()) else {
            self.error(format!(
                "recording {e}: no hand sample arrived; nothing recorded"
            ));
            if let Some(j) = journal {
                let _ = j.remove();
            }
            return;
        };
        let placed = recording::place(self.take().track(e), track, rec.start, rec.end, rec.segment);
        let result = match placed {
            Ok(p) => recording::apply_to_document(&mut self.doc, e, p).map_err(|x| x.to_string()),
            Err(x) => Err(x.to_string()),
        };
        match result {
            Ok(()) => {
                let keys = self.take().track(e).map_or(0, |t| t.len());
                self.info(format!(
                    "recorded {e}: {samples} samples, track has {keys} keys"
                ));
                if let Some(j) = journal {
                    let _ = j.remove();
                }
            }
            Err(x) => self.error(format!("recording {e}: {x} (the journal is kept)")),
        }
        self.time = rec.start;
    }

    // ----- per frame -----

    /// Drains the source and advances the playhead; never waits. Returns the number of samples.
    pub fn update(&mut self, dt: f64, now: Instant) -> usize {
        self.frames.clear();
        self.source.poll(&mut self.frames);
        let frames = std::mem::take(&mut self.frames);
        let mut n = 0;
        for f in &frames {
            if let Some(s) = self.pipeline.process(f) {
                n += 1;
                self.feed_hand(s, now);
            }
        }
        self.frames = frames;
        if n > 0 {
            self.dirty_view = true;
        }
        if let Some((h, _)) = self.hand {
            if let Some(g) = self.grab.as_mut() {
                g.current = h.palm_scene + g.offset;
            }
        }
        // Mouse recordings are sampled on the wall clock, once per frame.
        if let Some(rec) = self.recording.as_mut() {
            if rec.mouse {
                let pos = match self.mouse_drag {
                    Some((e, _, p)) if e == rec.effector => p,
                    _ => rec.current.map_or(rec.base.0, |c| c.0),
                };
                let t = rec.wall_start.elapsed().as_secs_f64();
                push_sample(rec, t, pos, rec.base.1);
            }
        }
        if let Some(rec) = self.recording.as_mut() {
            self.time = rec.start + rec.recorder.duration();
            if rec.last_flush.elapsed() >= JOURNAL_FLUSH {
                rec.last_flush = Instant::now();
                if let Some(j) = rec.journal.as_mut() {
                    if let Err(err) = j.flush() {
                        tracing::warn!("journal flush: {err}");
                    }
                }
            }
            if rec.reached_end() {
                self.info("segment end reached");
                self.finish_recording();
            }
        } else if self.playing {
            self.time += dt;
            let d = self.take().duration();
            if self.time >= d {
                self.time = d.max(0.0);
                self.playing = false;
            }
        }
        self.messages.retain(|m| m.at.elapsed() < MESSAGE_TTL);
        if self.doc.is_dirty() && self.last_autosave.elapsed() >= AUTOSAVE_EVERY {
            let _ = self.autosave();
        }
        n
    }

    /// One hand sample in scene space (from the source pipeline, or from a VR hand): moves the
    /// cursor, grabs or lets go by its grab strength, and feeds a recording in progress.
    pub fn feed_hand(&mut self, s: HandSample, now: Instant) {
        self.hand = Some((s, now));
        self.on_gesture(&s);
        self.on_hand_sample(&s);
        // The segment end is reached on the source's clock, sample by sample, so a slow frame
        // never records past it.
        if self.recording.as_ref().is_some_and(Recording::reached_end) {
            self.info("segment end reached");
            self.finish_recording();
        }
        self.dirty_view = true;
    }

    /// Writes the autosave file now (the VR session was lost, say).
    pub fn autosave_now(&mut self) -> Option<PathBuf> {
        self.autosave()
    }

    /// Writes `NAME.autosave.take.json` in the state directory; the path when it was written.
    fn autosave(&mut self) -> Option<PathBuf> {
        self.last_autosave = Instant::now();
        let dir = self.autosave_dir.clone()?;
        let path = dir.join(format!(
            "{}.autosave.take.json",
            crate::io::journal::file_safe(&self.take_name())
        ));
        match std::fs::create_dir_all(&dir)
            .map_err(|e| e.to_string())
            .and_then(|_| crate::io::take_file::save(&path, self.take()).map_err(|e| e.to_string()))
        {
            Ok(()) => Some(path),
            Err(e) => {
                self.error(format!("autosave {}: {e}", path.display()));
                None
            }
        }
    }

    /// A closing hand (grab strength over [`GESTURE_GRAB`]) grabs like D; opening it
    /// (under [`GESTURE_RELEASE`]) lets go unless D is held.
    fn on_gesture(&mut self, s: &HandSample) {
        if !self.gesture_grab && s.grab >= GESTURE_GRAB {
            self.gesture_grab = true;
            if self.grab.is_none() {
                self.try_grab();
            }
        } else if self.gesture_grab && s.grab < GESTURE_RELEASE {
            self.gesture_grab = false;
            if !self.d_held {
                self.release_grab();
            }
        }
    }

    fn on_hand_sample(&mut self, s: &HandSample) {
        let Some(rec) = self.recording.as_mut() else {
            return;
        };
        if rec.mouse {
            return;
        }
        let (off_p, off_r) = *rec
            .offset
            .get_or_insert_with(|| (rec.base.0 - s.palm_scene, s.rot.inverse() * rec.base.1));
        let pos = s.palm_scene + off_p;
        let rot = (s.rot * off_r).normalize();
        push_sample(rec, s.t, pos, rot);
    }

    /// Effector targets at the playhead with the live ones (recording, grab, mouse drag).
    pub fn targets(&self) -> crate::core::take::EffectorTargets {
        let mut t = self.take().sample(self.time);
        if let Some(g) = self.grab {
            let rot = t[g.effector.index()].map_or(Quat::IDENTITY, |x| x.1);
            t[g.effector.index()] = Some((g.current, rot));
        }
        if let Some((e, _, p)) = self.mouse_drag {
            let rot = t[e.index()].map_or(self.places[e.index()].1, |x| x.1);
            t[e.index()] = Some((p, rot));
        }
        if let Some(rec) = &self.recording {
            t[rec.effector.index()] = Some(rec.current.unwrap_or(rec.base));
        }
        t
    }
}

fn push_sample(rec: &mut Recording, t_source: f64, pos: Vec3, rot: Quat) {
    // A sample past a closed segment's end is not recorded: the segment is full.
    if let (Some(e), Some(origin)) = (rec.end, rec.recorder.origin()) {
        if t_source - origin > e - rec.start + 1e-9 {
            rec.full = true;
            return;
        }
    }
    if rec.recorder.push(t_source, pos, rot) {
        rec.current = Some((pos, rot));
        if let (Some(j), Some(k)) = (rec.journal.as_mut(), rec.recorder.samples().last()) {
            if let Err(err) = j.push(k.t, k.pos, k.rot) {
                tracing::warn!("journal: {err}");
            }
        }
    }
}

/// The keyboard scheme of DESIGN §5.
pub fn shortcut(key: &str, m: Mods) -> Option<Action> {
    Some(match (key, m.ctrl, m.shift) {
        ("z", true, false) => Action::Undo,
        ("z", true, true) | ("y", true, false) => Action::Redo,
        ("s", false, true) => Action::Save,
        ("r", false, _) => Action::Record,
        ("f", false, _) => Action::Finish,
        ("1", false, _) => Action::SegmentStart,
        ("2", false, _) => Action::SegmentEnd,
        ("o", false, _) => Action::Smooth,
        ("c", false, _) => Action::Copy,
        ("v", false, _) => Action::PasteMirrored,
        ("tab", false, _) => Action::NextEffector,
        ("space", false, _) => Action::TogglePlay,
        ("home", false, _) => Action::Rewind,
        ("left", false, false) => Action::Step(-0.1),
        ("right", false, false) => Action::Step(0.1),
        ("left", false, true) => Action::Step(-1.0),
        ("right", false, true) => Action::Step(1.0),
        ("m", false, _) => Action::NextSmoothing,
        ("i", false, _) => Action::ToggleInspect,
        ("f1", _, _) => Action::ToggleHelp,
        ("numpad1", _, _) => Action::View(ViewPreset::Front),
        ("numpad3", _, _) => Action::View(ViewPreset::Right),
        ("numpad7", _, _) => Action::View(ViewPreset::Top),
        ("escape", _, _) => Action::CancelClose,
        _ => return None,
    })
}

/// Every shortcut, for the F1 help and the docs.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("D (hold)", "grab the effector the hand cursor touches"),
    (
        "R",
        "record the selected effector while the others play (no selection: replay)",
    ),
    ("F", "finish the recording and build its track"),
    (
        "1 / 2",
        "segment start / end at the playhead (no end = open, an extension)",
    ),
    (
        "O",
        "smooth the splices of the last overwrite (method in the panel)",
    ),
    ("Shift+S", "save the take"),
    (
        "C / V",
        "copy the selected track / paste it mirrored onto the selected effector",
    ),
    ("Ctrl+Z / Ctrl+Shift+Z", "undo / redo"),
    (
        "Tab",
        "next effector (left_hand, right_hand, left_foot, right_foot, head, root)",
    ),
    ("Space", "play / pause"),
    ("Home", "playhead to the start"),
    (
        "Left / Right (Shift)",
        "playhead back / forward 0.1 s (1 s)",
    ),
    ("M", "next smoothing method (blend, retime, retime-local)"),
    ("I", "inspection mode (every path, ghosts, key dots)"),
    ("F1", "this help"),
    ("middle-drag / right-drag", "orbit the camera"),
    ("Shift+middle-drag", "pan"),
    (
        "wheel",
        "zoom (while dragging an effector: push it in depth)",
    ),
    ("numpad 1 / 3 / 7", "front / side / top view"),
    (
        "left click",
        "select and drag an effector (mouse); on a path: jump to its time",
    ),
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::events::KeyName;
    use crate::core::demo::{demo_take, RestTargets};
    use crate::core::hand::SceneMapping;

    fn editor() -> Editor {
        let take = demo_take(&RestTargets::default());
        let mut ed = Editor::new(
            Document::new(take),
            None,
            LiveSource::Mouse,
            HandPipeline::new(None, None, SceneMapping::default()),
            false,
        );
        ed.journal_dir = None;
        ed.autosave_dir = None;
        ed
    }

    fn key(ed: &mut Editor, chord: &str) {
        let (mods, k) = crate::app::events::parse_chord(chord).expect("chord");
        for pressed in [true, false] {
            ed.dispatch(&AppEvent::Key {
                key: KeyName(k.0.clone()),
                pressed,
                mods,
                text: None,
            });
        }
    }

    #[test]
    fn keys_select_copy_paste_undo_redo() {
        let mut ed = editor();
        key(&mut ed, "tab");
        assert_eq!(ed.doc.selected, Some(Effector::LeftHand));
        key(&mut ed, "c");
        key(&mut ed, "tab");
        assert_eq!(ed.doc.selected, Some(Effector::RightHand));
        let before = ed.take().track(Effector::RightHand).cloned();
        key(&mut ed, "v");
        assert!(ed.doc.is_dirty());
        assert_ne!(ed.take().track(Effector::RightHand).cloned(), before);
        key(&mut ed, "ctrl+z");
        assert_eq!(ed.take().track(Effector::RightHand).cloned(), before);
        key(&mut ed, "ctrl+shift+z");
        assert_ne!(ed.take().track(Effector::RightHand).cloned(), before);
        key(&mut ed, "o");
        assert!(
            ed.messages.back().is_some_and(|m| m.error),
            "nothing to smooth is an error"
        );
    }

    #[test]
    fn mouse_recording_and_segment_markers() {
        let mut ed = editor();
        key(&mut ed, "shift+right");
        key(&mut ed, "1");
        assert_eq!(ed.doc.segment_start, Some(1.0));
        key(&mut ed, "left");
        key(&mut ed, "2");
        assert!(
            ed.messages.back().is_some_and(|m| m.error),
            "end before start"
        );
        key(&mut ed, "r");
        assert!(
            ed.recording.is_none() && ed.playing,
            "R without a selection replays"
        );
        key(&mut ed, "space");
        key(&mut ed, "tab");
        key(&mut ed, "r");
        assert!(ed.recording.is_some());
        assert_eq!(ed.time, 1.0, "recording starts at the segment start");
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_millis(120) {
            ed.update(0.016, Instant::now());
            std::thread::sleep(Duration::from_millis(10));
        }
        key(&mut ed, "f");
        assert!(ed.recording.is_none());
        let lh = ed.take().track(Effector::LeftHand).expect("track");
        // The open segment from 1 s: the track now ends shortly after 1 s.
        assert!(
            lh.end_time() > 1.0 && lh.end_time() < 1.5,
            "{}",
            lh.end_time()
        );
        assert_eq!(ed.doc.undo_label(), Some("overwrite left_hand"));
    }

    #[test]
    fn save_as_new_and_open() {
        let mut ed = editor();
        let dir = std::env::temp_dir().join(format!("airpuppet-ed-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let p = dir.join("a.take.json");
        key(&mut ed, "tab");
        key(&mut ed, "c");
        key(&mut ed, "tab");
        key(&mut ed, "v");
        ed.apply(Action::NewTake);
        assert!(
            ed.messages.back().is_some_and(|m| m.error),
            "unsaved changes refuse"
        );
        ed.apply(Action::SaveAs(p.clone()));
        assert!(!ed.doc.is_dirty());
        let v = ed.take_version();
        ed.apply(Action::NewTake);
        assert!(ed.take().is_empty() && ed.take_path.is_none());
        assert_ne!(ed.take_version(), v);
        ed.apply(Action::Open(p.clone()));
        assert_eq!(ed.take_path.as_deref(), Some(p.as_path()));
        assert_eq!(ed.take().effectors().len(), 6);
        ed.apply(Action::Open(dir.join("missing.take.json")));
        assert!(ed.messages.back().is_some_and(|m| m.error));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn mouse_picks_drags_and_pushes_in_depth_and_drives_the_camera() {
        let mut ed = editor();
        ed.size = (800, 600);
        for e in Effector::ALL {
            ed.places[e.index()] = (
                Vec3::new(e.index() as f32 * 0.3 - 0.75, 1.0, 0.0),
                Quat::IDENTITY,
            );
        }
        let target = ed.places[Effector::Head.index()].0;
        let px = ed
            .camera
            .world_to_pixel(target, 800, 600)
            .expect("on screen");
        ed.dispatch(&AppEvent::MouseMove { x: px.x, y: px.y });
        ed.dispatch(&AppEvent::MouseButton {
            button: Button::Left,
            pressed: true,
        });
        assert_eq!(ed.doc.selected, Some(Effector::Head));
        ed.dispatch(&AppEvent::MouseMove {
            x: px.x + 40.0,
            y: px.y,
        });
        let (e, _, p) = ed.mouse_drag.expect("dragging");
        assert_eq!(e, Effector::Head);
        assert!(
            (p - target).dot(ed.camera.right()) > 0.01,
            "moved right on screen"
        );
        let before = p;
        ed.dispatch(&AppEvent::Scroll { dy: 2.0 });
        let (_, _, p) = ed.mouse_drag.expect("dragging");
        assert!(
            (p - before).dot(-ed.camera.back()) > 0.05,
            "pushed away from the camera"
        );
        assert_eq!(ed.targets()[Effector::Head.index()].map(|t| t.0), Some(p));
        ed.dispatch(&AppEvent::MouseButton {
            button: Button::Left,
            pressed: false,
        });
        assert!(ed.mouse_drag.is_none());
        // Camera: middle-drag orbits, Shift+middle pans, the wheel zooms, numpad 7 looks down.
        let cam = ed.camera;
        ed.dispatch(&AppEvent::MouseButton {
            button: Button::Middle,
            pressed: true,
        });
        ed.dispatch(&AppEvent::MouseMove {
            x: px.x + 140.0,
            y: px.y + 10.0,
        });
        assert_ne!(ed.camera.yaw, cam.yaw);
        ed.dispatch(&AppEvent::Key {
            key: KeyName("shift".into()),
            pressed: true,
            mods: Mods::default(),
            text: None,
        });
        let t = ed.camera.target;
        ed.dispatch(&AppEvent::MouseMove {
            x: px.x + 100.0,
            y: px.y + 10.0,
        });
        assert_ne!(ed.camera.target, t, "shift+middle pans");
        ed.dispatch(&AppEvent::Key {
            key: KeyName("shift".into()),
            pressed: false,
            mods: Mods::default(),
            text: None,
        });
        ed.dispatch(&AppEvent::MouseButton {
            button: Button::Middle,
            pressed: false,
        });
        let d = ed.camera.distance;
        ed.dispatch(&AppEvent::Scroll { dy: 1.0 });
        assert!(ed.camera.distance < d);
        key(&mut ed, "numpad7");
        assert!(ed.camera.back().y > 0.99);
    }

    #[test]
    fn d_grabs_the_touched_effector_with_its_offset_and_releases() {
        let mut ed = editor();
        key(&mut ed, "d");
        assert!(
            ed.messages.back().is_some_and(|m| m.error),
            "no hand: an error"
        );
        for e in Effector::ALL {
            ed.places[e.index()] = (Vec3::new(e.index() as f32, 1.0, 0.0), Quat::IDENTITY);
        }
        let hand = HandSample {
            t: 0.0,
            id: 1,
            handedness: crate::core::hand::Handedness::Right,
            palm_source: Vec3::ZERO,
            palm_scene: Vec3::new(2.05, 1.0, 0.0),
            rot: Quat::IDENTITY,
            grab: 0.0,
            pinch: 0.0,
        };
        ed.hand = Some((hand, Instant::now()));
        let down = AppEvent::Key {
            key: KeyName("d".into()),
            pressed: true,
            mods: Mods::default(),
            text: None,
        };
        ed.dispatch(&down);
        let g = ed.grab.expect("grabbed");
        assert_eq!(g.effector, Effector::LeftFoot);
        assert_eq!(ed.doc.selected, Some(Effector::LeftFoot));
        assert!((g.offset - Vec3::new(-0.05, 0.0, 0.0)).length() < 1e-6);
        ed.update(0.0, Instant::now());
        assert!((ed.grab.expect("held").current - Vec3::new(2.0, 1.0, 0.0)).length() < 1e-6);
        ed.dispatch(&AppEvent::Key {
            key: KeyName("d".into()),
            pressed: false,
            mods: Mods::default(),
            text: None,
        });
        assert!(ed.grab.is_none());
        ed.hand = Some((
            HandSample {
                palm_scene: Vec3::new(9.0, 9.0, 9.0),
                ..hand
            },
            Instant::now(),
        ));
        ed.dispatch(&down);
        assert!(ed.grab.is_none(), "nothing within reach");
    }
}
