//! The winit application of `edit` / `inspect`: opens the window and the renderer, turns window
//! events and script lines into [`AppEvent`]s for the one dispatch function, feeds egui, draws
//! the scene of the take at the playhead with the UI on top, and redraws on demand (continuously
//! while playing, recording or scripted). Owns the drop order: renderer before window.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow};
use winit::keyboard::ModifiersState;
use winit::window::{Window, WindowId};

use super::editor::{Editor, FrameTiming};
use super::events::{self, AppEvent};
use super::scene::SceneBuilder;
use super::script::Script;
use super::ui;
use crate::gpu::scene::MeshId;
use crate::gpu::take_scene::Posing;
use crate::gpu::ui::UiFrame;
use crate::gpu::window::{FrameStatus, WindowRenderer};
use crate::gpu::RenderOptions;

/// How long leaving waits for pending screenshots.
const SCREENSHOT_TIMEOUT: Duration = Duration::from_secs(5);
/// Why the window loop ended badly.
#[derive(Debug)]
pub enum LoopError {
    /// No display could be opened.
    NoDisplay(String),
    Other(String),
}

pub struct WindowApp {
    // Dropped in this order: renderer (and its meshes) before the window it draws into.
    renderer: Option<WindowRenderer>,
    meshes: Vec<MeshId>,
    window: Option<Window>,
    /// A window opened elsewhere, waiting for its renderer.
    adopted: Option<Window>,
    pub editor: Editor,
    posing: Box<dyn Posing>,
    egui: egui::Context,
    egui_events: Vec<egui::Event>,
    scene: SceneBuilder,
    script: Script,
    next_event: usize,
    opened: Option<Instant>,
    last_frame: Option<Instant>,
    last_frame_end: Option<Instant>,
    quit_at: Option<Instant>,
    modifiers: ModifiersState,
    pub exit_after: Option<f64>,
    pub screenshot_at_exit: Option<PathBuf>,
    pending_shots: Vec<PathBuf>,
    pub error: Option<LoopError>,
    frames_presented: u64,
    /// When the newest input arrived (for the input-to-screen latency).
    input_at: Option<Instant>,
    pub log_frames: bool,
    title: String,
    /// What the renderer is made with (validation, device, caches).
    pub render: RenderOptions,
}

impl WindowApp {
    /// Validation messages reported by the Vulkan layers so far.
    /// The UI panel cache's counts (`None` before the window's renderer exists).
    pub fn ui_stats(&self) -> Option<crate::gpu::ui::UiStats> {
        self.renderer.as_ref().and_then(|r| r.ui_stats())
    }

    pub fn validation_messages(&self) -> Vec<String> {
        self.renderer
            .as_ref()
            .map(|r| r.instance.validation_log().messages())
            .unwrap_or_default()
    }
}

impl WindowApp {
    pub fn new(editor: Editor, posing: Box<dyn Posing>, script: Script, title: String) -> Self {
        WindowApp {
            renderer: None,
            meshes: Vec::new(),
            window: None,
            adopted: None,
            editor,
            posing,
            egui: egui::Context::default(),
            egui_events: Vec::new(),
            scene: SceneBuilder::default(),
            script,
            next_event: 0,
            opened: None,
            last_frame: None,
            last_frame_end: None,
            quit_at: None,
            modifiers: ModifiersState::empty(),
            exit_after: None,
            screenshot_at_exit: None,
            pending_shots: Vec::new(),
            error: None,
            frames_presented: 0,
            input_at: None,
            log_frames: false,
            title,
            render: RenderOptions::default(),
        }
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: LoopError) {
        self.error = Some(e);
        event_loop.exit();
    }

    fn ppp(&self) -> f32 {
        self.window
            .as_ref()
            .map_or(1.0, |w| w.scale_factor() as f32)
            .max(0.1)
    }

    /// The one path of every input event: egui's copy, then the editor's dispatch.
    fn dispatch(&mut self, ev: AppEvent) {
        self.input_at = Some(Instant::now());
        let ppp = self.ppp();
        let pointer = self.editor.pointer;
        let wants_keyboard = self.editor.ui_wants_keyboard;
        // egui sees the modifiers as they are after this event.
        self.editor.dispatch(&ev);
        let held = self.editor.modifiers();
        ui::egui_events(
            &ev,
            ppp,
            pointer,
            wants_keyboard,
            held,
            &mut self.egui_events,
        );
        if let Some(w) = &self.window {
            w.request_redraw();
        }
    }

    /// Takes over a window already open (the VR mirror's, when the session was lost); the
    /// renderer is created on the first event.
    pub fn adopt_window(&mut self, window: Window) {
        window.set_title(&self.title);
        self.adopted = Some(window);
    }

    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<(), LoopError> {
        let window = match self.adopted.take() {
            Some(w) => w,
            None => {
                let attrs = Window::default_attributes()
                    .with_title(self.title.clone())
                    .with_inner_size(PhysicalSize::new(1280, 720));
                event_loop
                    .create_window(attrs)
                    .map_err(|e| LoopError::NoDisplay(format!("cannot open a window: {e}")))?
            }
        };
        let (display, handle) = match (window.display_handle(), window.window_handle()) {
            (Ok(d), Ok(w)) => (d.as_raw(), w.as_raw()),
            _ => return Err(LoopError::NoDisplay("the window has no raw handle".into())),
        };
        let size = window.inner_size();
        // SAFETY: the window outlives the renderer: `renderer` is declared (and dropped) before
        // `window` in `WindowApp`, and `Drop` below drops it explicitly first.
        let mut renderer =
            unsafe { WindowRenderer::new(&self.render, display, handle, size.width, size.height) }
                .map_err(|e| LoopError::Other(format!("renderer: {e}")))?;
        let meshes =
            crate::gpu::take_scene::upload_character(&mut renderer.renderer, self.posing.as_ref())
                .map_err(|e| LoopError::Other(format!("uploading the character: {e}")))?;
        self.meshes = meshes;
        self.renderer = Some(renderer);
        self.editor.size = (size.width.max(1), size.height.max(1));
        self.window = Some(window);
        self.opened = Some(Instant::now());
        Ok(())
    }

    fn elapsed(&self) -> f64 {
        self.opened.map_or(0.0, |o| o.elapsed().as_secs_f64())
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) {
        let start = Instant::now();
        let Some(window) = self.window.as_ref() else {
            return;
        };
        let size = window.inner_size();
        let ppp = window.scale_factor() as f32;
        // egui
        let raw = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(size.width as f32 / ppp, size.height as f32 / ppp),
            )),
            time: Some(self.elapsed()),
            events: std::mem::take(&mut self.egui_events),
            ..egui::RawInput::default()
        };
        self.egui.set_pixels_per_point(ppp);
        let mut built = ui::Built::default();
        let ed = &mut self.editor;
        let mut out = self.egui.run_ui(raw, |ui| built = ui::build(ui, ed));
        self.editor.ui_wants_pointer =
            self.egui.is_pointer_over_egui() || self.egui.egui_is_using_pointer();
        self.editor.ui_wants_keyboard = self.egui.egui_wants_keyboard_input();
        for a in std::mem::take(&mut built.actions) {
            self.editor.apply(a);
        }
        let (primitives, overlay) = ui::tessellate(&self.egui, &mut out, &mut built);
        let ui_done = Instant::now();
        // Scene
        let frame = self
            .scene
            .prepare(&mut self.editor, self.posing.as_mut(), &[]);
        let scene_done = Instant::now();
        let Some(renderer) = self.renderer.as_mut() else {
            return;
        };
        renderer.resize(size.width, size.height);
        if !self.pending_shots.is_empty() {
            renderer.request_screenshot();
        }
        let pixels_per_point = out.pixels_per_point;
        let mut uiframe = UiFrame {
            primitives: &primitives,
            textures: &mut out.textures_delta,
            pixels_per_point,
            backdrops: &built.deferred.backdrops,
            overlay: &overlay,
        };
        let camera = self.editor.camera;
        // The scene is drawn between the panels only; their backdrops cover the rest.
        let window = ash::vk::Extent2D {
            width: size.width,
            height: size.height,
        };
        let visible = built
            .scene_rect
            .and_then(|r| crate::gpu::ui::pixel_rect(r, pixels_per_point, window))
            .map(|r| {
                let (x, y) = (r.offset.x as u32, r.offset.y as u32);
                (x, y, r.extent.width, r.extent.height)
            });
        let rendered = frame.with_input(&self.scene, &self.meshes, camera, |input| {
            let input = crate::gpu::FrameInput { visible, ..*input };
            renderer.render_with_ui(&input, Some(&mut uiframe))
        });
        match rendered {
            Ok(FrameStatus::Presented) => self.frames_presented += 1,
            Ok(_) => {}
            Err(e) => return self.fail(event_loop, LoopError::Other(format!("render: {e}"))),
        }
        if !self.pending_shots.is_empty() {
            if let Some(shot) = renderer.take_screenshot() {
                for p in std::mem::take(&mut self.pending_shots) {
                    match shot.write_png(&p) {
                        Ok(()) => self.editor.info(format!("screenshot {}", p.display())),
                        Err(e) => self
                            .editor
                            .error(format!("screenshot {}: {e}", p.display())),
                    }
                }
            }
        }
        let now = Instant::now();
        let interval = self
            .last_frame
            .map_or(0.0, |l| (now - l).as_secs_f64() * 1e3);
        self.last_frame = Some(now);
        if self.log_frames {
            // A hand sample drained since the previous frame: drained -> presented.
            let previous = self.last_frame_end;
            let latency = self
                .editor
                .hand_drained
                .filter(|at| previous.is_none_or(|p| *at > p))
                .map(|at| (now - at).as_secs_f64() * 1e3);
            let input_latency = self.input_at.take().map(|a| (now - a).as_secs_f64() * 1e3);
            self.editor.timings.push(FrameTiming {
                at: self.elapsed(),
                cpu_ms: (now - start).as_secs_f64() * 1e3,
                ui_ms: (ui_done - start).as_secs_f64() * 1e3,
                scene_ms: (scene_done - ui_done).as_secs_f64() * 1e3,
                interval_ms: interval,
                recording: self.editor.recording().is_some(),
                latency_ms: latency.or(input_latency),
            });
        }
        self.last_frame_end = Some(Instant::now());
        self.editor.dirty_view = false;
    }

    fn finish(&mut self, event_loop: &ActiveEventLoop) {
        event_loop.exit();
    }
}

impl ApplicationHandler for WindowApp {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        if let Err(e) = self.open(event_loop) {
            self.fail(event_loop, e);
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match &event {
            WindowEvent::RedrawRequested => {
                self.redraw(event_loop);
                return;
            }
            WindowEvent::Resized(size) => {
                self.editor.size = (size.width.max(1), size.height.max(1));
                if let Some(r) = self.renderer.as_mut() {
                    r.resize(size.width, size.height);
                }
                self.editor.dirty_view = true;
            }
            WindowEvent::ModifiersChanged(m) => self.modifiers = m.state(),
            WindowEvent::Focused(false) => {
                // Keys released while unfocused never arrive: let go of the grab.
                self.dispatch(AppEvent::Key {
                    key: events::KeyName("d".into()),
                    pressed: false,
                    mods: events::Mods::default(),
                    text: None,
                });
            }
            _ => {}
        }
        if let Some(ev) = events::from_window_event(&event, self.modifiers) {
            self.dispatch(ev);
        }
        if self.editor.quit {
            self.finish(event_loop);
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_none() && self.adopted.is_some() {
            // An event loop that already ran (the VR mirror's) sends no second `resumed`.
            if let Err(e) = self.open(event_loop) {
                return self.fail(event_loop, e);
            }
        }
        if self.window.is_none() {
            return;
        }
        let now = Instant::now();
        let t = self.elapsed();
        // Script events due now, in order, through the same dispatch as window events.
        while let Some((at, ev)) = self.script.events.get(self.next_event).cloned() {
            if at > t {
                break;
            }
            self.next_event += 1;
            if let AppEvent::Screenshot(p) = &ev {
                self.pending_shots.push(p.clone());
            }
            self.dispatch(ev);
        }
        for p in std::mem::take(&mut self.editor.screenshot_requests) {
            if !self.pending_shots.contains(&p) {
                self.pending_shots.push(p);
            }
        }
        self.editor.update();
        if self.exit_after.is_some_and(|s| t >= s) {
            self.editor.quit = true;
        }
        if self.editor.quit {
            if let Some(p) = self.screenshot_at_exit.take() {
                self.pending_shots.push(p);
            }
            let since = *self.quit_at.get_or_insert(now);
            if self.pending_shots.is_empty() {
                return self.finish(event_loop);
            }
            if since.elapsed() > SCREENSHOT_TIMEOUT {
                let shots: Vec<String> = self
                    .pending_shots
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect();
                return self.fail(
                    event_loop,
                    LoopError::Other(format!(
                        "screenshot {}: no frame could be captured from this surface",
                        shots.join(", ")
                    )),
                );
            }
        }
        let scripted = self.next_event < self.script.events.len();
        let streaming = !matches!(self.editor.source, crate::input::source::LiveSource::Mouse);
        let busy = self.editor.animating() || !self.pending_shots.is_empty() || self.editor.quit;
        if busy || self.editor.dirty_view {
            if let Some(w) = &self.window {
                w.request_redraw();
            }
        }
        // Wake for the next script event, the source's samples, or only on events when idle.
        let mut wake: Option<Instant> = None;
        if busy {
            wake = Some(now + Duration::from_millis(4));
        } else if streaming {
            wake = Some(now + Duration::from_millis(16));
        }
        if scripted {
            if let Some((at, _)) = self.script.events.get(self.next_event) {
                let due = self.opened.and_then(|o| at_offset(o, *at));
                wake = match (wake, due) {
                    (Some(a), Some(b)) => Some(a.min(b)),
                    (a, b) => a.or(b),
                };
            }
        }
        if let Some(s) = self.exit_after {
            let due = self.opened.and_then(|o| at_offset(o, s));
            wake = match (wake, due) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            };
        }
        if !self.editor.messages.is_empty() {
            let soon = now + Duration::from_millis(500);
            wake = Some(wake.map_or(soon, |w| w.min(soon)));
        }
        event_loop.set_control_flow(match wake {
            Some(w) => ControlFlow::WaitUntil(w.max(now)),
            None => ControlFlow::Wait,
        });
    }
}

impl Drop for WindowApp {
    fn drop(&mut self) {
        // The renderer waits for the device and is destroyed before the window.
        self.renderer = None;
        self.window = None;
    }
}

/// `start + secs`, or `None` when that is not representable (far future: no wake-up needed).
fn at_offset(start: Instant, secs: f64) -> Option<Instant> {
    Duration::try_from_secs_f64(secs)
        .ok()
        .and_then(|d| start.checked_add(d))
}
