//! The desktop and VR front end's state around the editing session: the camera, panels, help,
//! status messages, the mouse, the hand source and its input pipeline, and the one dispatch
//! function that turns every input event (window or script) and UI button into session
//! commands. It carries out the session's effects (journal, autosave, status line) and owns
//! the files (open, save). Must not touch: Vulkan, winit windows, motion maths.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use glam::Vec2;

use super::dopesheet::Dopesheet;
use super::events::{AppEvent, Button, Mods};
use super::keymap::shortcut;
use crate::core::camera::{OrbitCamera, ViewPreset};
use crate::core::edit::{self, SmoothingMethod};
use crate::core::hand::{HandFrame, HandSample};
use crate::core::transform::{Plan, Range};
use crate::core::{Effector, Take};
use crate::editor::document::Document;
use crate::editor::session::Recording;
use crate::editor::{Command, Effect, Session};
use crate::gpu::renderer::CUBE_SIZE;
use crate::input::mouse::{pick, MouseDrag, Ray};
use crate::input::pipeline::{HandPipeline, Tracking};
use crate::input::source::LiveSource;
use crate::io::journal::{JournalHeader, JournalWriter};

/// How long a status message stays on screen.
pub const MESSAGE_TTL: Duration = Duration::from_secs(8);
/// Mouse wheel depth step while dragging an effector, metres per notch.
pub const WHEEL_DEPTH_STEP: f32 = 0.05;

/// Every editor action: a session command, or something of the front end's own.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// A command of the editing session.
    Edit(Command),
    /// O: smooth the last overwrite with the smoothing panel's method.
    Smooth,
    /// M: the next smoothing method.
    NextSmoothing,
    /// Shift+S.
    Save,
    ToggleHelp,
    ToggleInspect,
    View(ViewPreset),
    /// Apply the transform panel.
    ApplyTransform,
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
    /// Delete: the keys selected in the dopesheet.
    DeleteKeys,
    /// The cycle dialog and the flatten offer (`super::motion_ui`).
    Motion(super::motion_ui::MotionAction),
}

/// The smoothing panel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothingPanel {
    pub method: SmoothingMethod,
    pub window: f64,
    pub factor: f64,
}

impl SmoothingPanel {
    pub fn smoothing(&self) -> edit::Smoothing {
        self.method.with(self.window, self.factor)
    }
}

impl Default for SmoothingPanel {
    fn default() -> Self {
        SmoothingPanel {
            method: SmoothingMethod::default(),
            window: edit::DEFAULT_WINDOW,
            factor: edit::DEFAULT_FACTOR,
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

impl TransformPanel {
    /// The panel's operations as a plan over the whole track or the segment `range`.
    pub fn plan(&self, range: Range) -> Plan {
        let t = glam::DVec3::from_array(self.translate);
        Plan {
            range: if self.in_segment { range } else { Range::ALL },
            speed: (self.speed != 1.0).then_some(self.speed),
            scale: (self.scale != 1.0).then_some(self.scale),
            rotate_xoy: (self.rotate_xoy != 0.0).then_some(self.rotate_xoy),
            translate: (t != glam::DVec3::ZERO).then_some(t),
            pivot: self.use_pivot.then(|| glam::DVec3::from_array(self.pivot)),
        }
    }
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
    pub session: Session,
    pub take_path: Option<PathBuf>,
    pub camera: OrbitCamera,
    pub inspect: bool,
    pub messages: VecDeque<Message>,
    /// The effector the mouse drags (its plane; the position is the session's).
    pub mouse_drag: Option<(Effector, MouseDrag)>,
    pub smoothing: SmoothingPanel,
    pub transform: TransformPanel,
    /// The timeline's view and key selection.
    pub dopesheet: Dopesheet,
    pub show_help: bool,
    pub confirm_close: bool,
    pub quit: bool,
    pub source: LiveSource,
    pipeline: HandPipeline,
    frames: Vec<HandFrame>,
    /// When the newest hand sample was drained from the source (for the latency log).
    pub hand_drained: Option<Instant>,
    d_held: bool,
    mods: Mods,
    pub pointer: Vec2,
    pressed: [bool; 3],
    last_pointer: Vec2,
    pub size: (u32, u32),
    /// Whether egui wants the pointer / keyboard (set by the UI each frame).
    pub ui_wants_pointer: bool,
    pub ui_wants_keyboard: bool,
    pub screenshot_requests: Vec<PathBuf>,
    pub autosave_dir: Option<PathBuf>,
    pub journal_dir: Option<PathBuf>,
    journal: Option<JournalWriter>,
    journal_seq: u32,
    /// Something changed: draw a frame.
    pub dirty_view: bool,
    pub timings: Vec<FrameTiming>,
    doc_epoch: u64,
    /// The file field of the UI.
    pub file_field: String,
    /// The session's clock: caller time 0.
    clock: Instant,
    /// The loaded rig, as the side panel names it.
    pub rig: Option<crate::io::gltf_rig::RigSummary>,
    /// The cycle dialog (Y) and the flatten offer, when open.
    pub motion: super::motion_ui::MotionDialogs,
    /// The path under the pointer and a path drag's press (`path_pick`).
    pub paths: super::path_pick::PathPointer,
}

impl Editor {
    pub fn new(
        session: Session,
        take_path: Option<PathBuf>,
        source: LiveSource,
        pipeline: HandPipeline,
        inspect: bool,
    ) -> Editor {
        let journal_dir = crate::io::journal::journal_dir();
        Editor {
            session,
            take_path,
            camera: OrbitCamera::default(),
            inspect,
            messages: VecDeque::new(),
            mouse_drag: None,
            smoothing: SmoothingPanel::default(),
            transform: TransformPanel::default(),
            dopesheet: Dopesheet::default(),
            show_help: false,
            confirm_close: false,
            quit: false,
            source,
            pipeline,
            frames: Vec::new(),
            hand_drained: None,
            d_held: false,
            mods: Mods::default(),
            pointer: Vec2::ZERO,
            pressed: [false; 3],
            last_pointer: Vec2::ZERO,
            size: (1, 1),
            ui_wants_pointer: false,
            ui_wants_keyboard: false,
            screenshot_requests: Vec::new(),
            autosave_dir: journal_dir.clone(),
            journal_dir,
            journal: None,
            journal_seq: 0,
            dirty_view: true,
            timings: Vec::new(),
            doc_epoch: 0,
            file_field: String::new(),
            clock: Instant::now(),
            rig: None,
            motion: Default::default(),
            paths: Default::default(),
        }
    }

    /// The modifier keys held now.
    pub fn modifiers(&self) -> Mods {
        self.mods
    }

    /// Seconds on the session's clock (since the editor was made).
    pub fn now(&self) -> f64 {
        self.clock.elapsed().as_secs_f64()
    }

    pub fn doc(&self) -> &Document {
        &self.session.doc
    }

    pub fn take(&self) -> &Take {
        self.session.take()
    }

    pub fn recording(&self) -> Option<&Recording> {
        self.session.recording()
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

    /// Whether frames must be drawn continuously.
    pub fn animating(&self) -> bool {
        self.session.animating()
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

    /// Runs a session command now and carries out what it asks for.
    pub fn command(&mut self, c: Command) {
        let now = self.now();
        self.session.command(c, now);
        self.carry_out();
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
                        self.command(Command::GrabPress);
                    } else if !*pressed {
                        self.d_held = false;
                        self.command(Command::GrabRelease);
                    }
                    return;
                }
                if !*pressed || (self.ui_wants_keyboard && key.0 != "escape") {
                    return;
                }
                if self.dialog_key(&key.0) || (key.0 == "escape" && self.path_escape()) {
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
                if let Some((e, drag)) = self.mouse_drag {
                    if let Some(pos) = self.ray(p).and_then(|ray| drag.update(&ray)) {
                        let now = self.now();
                        self.session.drag(e, pos, now);
                        self.carry_out();
                    }
                }
                self.path_pointer_moved(self.pressed[0]);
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
                        self.session.end_drag();
                        self.path_release();
                    }
                }
            }
            AppEvent::Scroll { dy } => {
                if self.ui_wants_pointer {
                    return;
                }
                if self.path_wheel(*dy) {
                    return;
                }
                if let Some((e, mut drag)) = self.mouse_drag {
                    if let Some(ray) = self.ray(self.pointer) {
                        if let Some(pos) = drag.wheel(*dy, WHEEL_DEPTH_STEP, &ray) {
                            self.mouse_drag = Some((e, drag));
                            let now = self.now();
                            self.session.drag(e, pos, now);
                            self.carry_out();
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
        let centres: Vec<glam::Vec3> = self.session.places.iter().map(|p| p.0).collect();
        if let Some((i, _)) = pick(&ray, &centres, CUBE_SIZE * 0.75) {
            let e = Effector::ALL[i];
            self.command(Command::Select(e));
            let forward = -self.camera.back();
            if let Some(drag) = MouseDrag::begin(&ray, centres[i], forward) {
                self.mouse_drag = Some((e, drag));
                let now = self.now();
                self.session.drag(e, centres[i], now);
                self.carry_out();
            }
            return;
        }
        // A press on a path jumps the playhead to its time and arms a path drag.
        self.path_press();
    }

    /// Applies an action.
    pub fn apply(&mut self, a: Action) {
        self.dirty_view = true;
        match a {
            Action::Edit(c) => {
                // What the hand did up to the command belongs before it (F keeps the motion
                // up to the key press, R starts after what was queued).
                if matches!(c, Command::Finish | Command::Record) {
                    self.drain_source();
                }
                self.command(c)
            }
            Action::Smooth => self.command(Command::Smooth(self.smoothing.smoothing())),
            Action::NextSmoothing => {
                self.smoothing.method = self.smoothing.method.next();
                let name = self.smoothing.method;
                self.info(format!("smoothing method {name}"));
            }
            Action::Save => self.save(),
            Action::ToggleHelp => self.show_help = !self.show_help,
            Action::ToggleInspect => self.inspect = !self.inspect,
            Action::View(v) => self.camera.set_view(v),
            Action::ApplyTransform => {
                let range = Range {
                    start: self.doc().segment_start.unwrap_or(0.0),
                    end: self.doc().segment_end,
                };
                let plan = self.transform.plan(range);
                let all = self.transform.all;
                self.command(Command::Transform { all, plan });
            }
            Action::Close { force } => {
                if force || !self.doc().is_dirty() {
                    self.quit = true;
                } else {
                    self.confirm_close = true;
                }
            }
            Action::SaveAndClose => {
                self.save();
                if !self.doc().is_dirty() {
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
                if self.doc().is_dirty() {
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
            Action::DeleteKeys => {
                if !self.dopesheet.has_selection() {
                    return self.error("delete: select keys in the timeline first");
                }
                let keys = self.dopesheet.selection();
                self.command(Command::DeleteKeys { keys });
            }
            Action::Motion(m) => self.motion_action(m),
        }
    }

    fn refuse_replace(&mut self, what: &str) -> bool {
        if self.recording().is_some() {
            self.error(format!("{what}: finish the recording first (F)"));
            return true;
        }
        if self.doc().is_dirty() {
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
        if let Err(e) = self.session.replace_document(doc) {
            return self.error(e);
        }
        self.doc_epoch += 1;
        self.take_path = path;
        self.mouse_drag = None;
    }

    /// Changes whenever the take changes, across documents (for GPU caches).
    pub fn take_version(&self) -> u64 {
        self.take_version_of(self.doc().generation())
    }

    /// [`Editor::take_version`] for another generation of this document.
    pub fn take_version_of(&self, generation: u64) -> u64 {
        (self.doc_epoch << 40) ^ generation
    }

    /// Shift+S: atomic save to the take's file (a new take goes to `NAME.take.json` here).
    pub fn save(&mut self) {
        let path = self.take_path.clone().unwrap_or_else(|| {
            let name = crate::io::journal::file_safe(&self.take().name);
            PathBuf::from(format!("{name}.take.json"))
        });
        match crate::io::take_file::save(&path, self.take()) {
            Ok(()) => {
                self.session.doc.mark_saved();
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

    // ----- the session's effects -----

    /// Carries out what the session asked for: the journal, autosave, the status line.
    pub fn carry_out(&mut self) {
        for effect in self.session.drain_effects() {
            match effect {
                Effect::Message { text, error } => self.push_message(text, error),
                Effect::RecordingStarted {
                    effector,
                    start,
                    end,
                    segment,
                    layer,
                } => self.open_journal(effector, start, end, segment, layer),
                Effect::Recorded(k) => {
                    if let Some(j) = self.journal.as_mut() {
                        if let Err(err) = j.push(k.t, k.pos, k.rot) {
                            tracing::warn!("journal: {err}");
                        }
                    }
                }
                Effect::FlushJournal => {
                    if let Some(j) = self.journal.as_mut() {
                        if let Err(err) = j.flush() {
                            tracing::warn!("journal flush: {err}");
                        }
                    }
                }
                Effect::RecordingEnded { keep } => {
                    if let Some(mut j) = self.journal.take() {
                        let _ = j.flush();
                        if !keep {
                            let _ = j.remove();
                        }
                    }
                }
                Effect::AutosaveDue => {
                    let _ = self.autosave();
                }
                Effect::OfferFlatten { layers, then } => self.motion.offer = Some((layers, then)),
            }
        }
    }

    fn open_journal(
        &mut self,
        e: Effector,
        start: f64,
        end: Option<f64>,
        segment: bool,
        layer: Option<(String, crate::core::layer::LayerMode)>,
    ) {
        let Some(dir) = self.journal_dir.clone() else {
            return;
        };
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
        let header = match layer {
            Some((name, mode)) => header.in_layer(&name, mode),
            None => header,
        };
        let name = format!(
            "{}-{}-{}",
            self.take_name(),
            std::process::id(),
            self.journal_seq
        );
        match JournalWriter::create(&dir, &name, &header) {
            Ok(j) => self.journal = Some(j),
            Err(err) => self.error(format!(
                "journal {}: {err} (recording continues)",
                dir.display()
            )),
        }
    }

    /// Writes the autosave file now (the VR session was lost, say).
    pub fn autosave_now(&mut self) -> Option<PathBuf> {
        self.autosave()
    }

    /// Writes `NAME.autosave.take.json` in the state directory; the path when it was written.
    fn autosave(&mut self) -> Option<PathBuf> {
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

    // ----- per frame -----

    /// Drains the source through the input pipeline into the session and advances it; never
    /// waits. Returns the number of hand samples.
    pub fn update(&mut self) -> usize {
        let n = self.drain_source();
        let now = self.now();
        self.session.tick(now);
        self.carry_out();
        self.messages.retain(|m| m.at.elapsed() < MESSAGE_TTL);
        n
    }

    /// Feeds the frames the source has queued to the session. Each sample is given the time
    /// it was taken on the session's clock, estimated from the newest frame (taken about
    /// now), so samples queued before a command (R, F) stay before it however late they
    /// are drained.
    fn drain_source(&mut self) -> usize {
        self.frames.clear();
        self.source.poll(&mut self.frames);
        let frames = std::mem::take(&mut self.frames);
        let newest = frames.iter().map(|f| f.t).fold(f64::NEG_INFINITY, f64::max);
        let now = self.now();
        let mut n = 0;
        for f in &frames {
            let taken = now - (newest - f.t).clamp(0.0, 10.0);
            match self.pipeline.track(f) {
                Tracking::Hand { sample, returned } => {
                    n += 1;
                    self.feed_hand_at(sample, returned, taken);
                }
                Tracking::Missing { t, .. } => {
                    self.session.hand_missing(t, taken);
                    self.carry_out();
                }
                Tracking::Nothing => {}
            }
        }
        self.frames = frames;
        if n > 0 {
            self.dirty_view = true;
        }
        n
    }

    /// One sample of the followed hand, out of an input pipeline (`returned`: after a loss),
    /// taken now.
    pub fn feed_hand(&mut self, s: HandSample, returned: bool) {
        let now = self.now();
        self.feed_hand_at(s, returned, now);
    }

    /// A frame of the source without the followed hand, at source time `t`, taken now.
    pub fn hand_missing(&mut self, t: f64) {
        let now = self.now();
        self.session.hand_missing(t, now);
        self.carry_out();
    }

    fn feed_hand_at(&mut self, s: HandSample, returned: bool, taken: f64) {
        self.hand_drained = Some(Instant::now());
        self.session.hand_sample(s, returned, taken);
        self.carry_out();
        self.dirty_view = true;
    }
}

#[cfg(test)]
#[path = "editor_tests.rs"]
mod tests;
