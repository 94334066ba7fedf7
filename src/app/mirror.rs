//! The VR session's desktop mirror window: the scene seen from the headset's left eye with the
//! editor's egui UI on top, and the keyboard and mouse going to the same dispatch as in the
//! desktop editor (so every shortcut works during a VR session). Driven by the VR loop with
//! `pump_app_events`; owns its window and the renderer drawing into it (dropped first).
//! Must not touch OpenXR.

use std::sync::Arc;
use std::time::Instant;

use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::ModifiersState;
use winit::platform::pump_events::EventLoopExtPumpEvents;
use winit::window::{Window, WindowId};

use super::editor::Editor;
use super::events::{self, AppEvent};
use super::scene::{SceneBuilder, SceneFrame};
use super::ui;
use crate::gpu::device::Device;
use crate::gpu::instance::Instance;
use crate::gpu::scene::MeshId;
use crate::gpu::surface::Surface;
use crate::gpu::take_scene::Posing;
use crate::gpu::ui::UiFrame;
use crate::gpu::window::WindowRenderer;
use crate::gpu::{EyeView, RenderOptions};

/// Collects the window's events between two pumps.
struct Handler {
    window: Option<Window>,
    events: Vec<AppEvent>,
    modifiers: ModifiersState,
    resized: Option<(u32, u32)>,
    error: Option<String>,
}

impl ApplicationHandler for Handler {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() || self.error.is_some() {
            return;
        }
        let attrs = Window::default_attributes()
            .with_title("airpuppet — VR mirror (left eye)")
            .with_inner_size(PhysicalSize::new(960, 540));
        match event_loop.create_window(attrs) {
            Ok(w) => self.window = Some(w),
            Err(e) => self.error = Some(format!("cannot open the mirror window: {e}")),
        }
    }

    fn window_event(&mut self, _: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        match &event {
            WindowEvent::Resized(s) => self.resized = Some((s.width, s.height)),
            WindowEvent::ModifiersChanged(m) => self.modifiers = m.state(),
            _ => {}
        }
        if let Some(ev) = events::from_window_event(&event, self.modifiers) {
            self.events.push(ev);
        }
    }
}

/// The mirror's window, before a device exists (the device must be able to present to it).
pub struct MirrorWindow {
    handler: Handler,
    event_loop: EventLoop<()>,
}

impl MirrorWindow {
    /// Opens the window when there is a display; `None` (with the reason) otherwise.
    pub fn open() -> Result<MirrorWindow, String> {
        let no_env = std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty())
            && std::env::var_os("WAYLAND_DISPLAY").is_none_or(|d| d.is_empty());
        if no_env {
            return Err("no display".into());
        }
        let mut event_loop = EventLoop::new().map_err(|e| e.to_string())?;
        let mut handler = Handler {
            window: None,
            events: Vec::new(),
            modifiers: ModifiersState::empty(),
            resized: None,
            error: None,
        };
        for _ in 0..100 {
            event_loop.pump_app_events(Some(std::time::Duration::from_millis(10)), &mut handler);
            if handler.window.is_some() || handler.error.is_some() {
                break;
            }
        }
        if let Some(e) = handler.error.take() {
            return Err(e);
        }
        if handler.window.is_none() {
            return Err("the window did not open".into());
        }
        Ok(MirrorWindow {
            handler,
            event_loop,
        })
    }

    pub fn display(&self) -> Option<raw_window_handle::RawDisplayHandle> {
        self.event_loop.display_handle().ok().map(|d| d.as_raw())
    }

    /// The window's surface on `instance` (created with this display's extensions).
    pub fn surface(&self, instance: &Arc<Instance>) -> Result<Surface, String> {
        let w = self.handler.window.as_ref().ok_or("no window")?;
        let (Ok(d), Ok(h)) = (w.display_handle(), w.window_handle()) else {
            return Err("the window has no raw handle".into());
        };
        // SAFETY: the window outlives the surface: `Mirror` drops its renderer (which owns the
        // surface) before this window.
        unsafe { Surface::new(instance.clone(), d.as_raw(), h.as_raw()) }.map_err(|e| e.to_string())
    }

    /// The mirror on `device` (which can present to `surface`), with the character's meshes.
    pub fn into_mirror(
        self,
        device: Arc<Device>,
        surface: Surface,
        posing: &dyn Posing,
        options: &RenderOptions,
    ) -> Result<Mirror, String> {
        let size = self
            .handler
            .window
            .as_ref()
            .map_or(PhysicalSize::new(960, 540), |w| w.inner_size());
        let mut renderer =
            WindowRenderer::with_device(device, surface, size.width, size.height, options)
                .map_err(|e| e.to_string())?;
        let meshes = crate::gpu::take_scene::upload_character(&mut renderer.renderer, posing)
            .map_err(|e| e.to_string())?;
        Ok(Mirror {
            renderer: Some(renderer),
            meshes,
            handler: self.handler,
            event_loop: self.event_loop,
            egui: egui::Context::default(),
            egui_events: Vec::new(),
            opened: Instant::now(),
        })
    }
}

pub struct Mirror {
    // Dropped in this order: the renderer (and its surface) before the window.
    renderer: Option<WindowRenderer>,
    meshes: Vec<MeshId>,
    handler: Handler,
    event_loop: EventLoop<()>,
    egui: egui::Context,
    egui_events: Vec<egui::Event>,
    opened: Instant,
}

impl Mirror {
    /// Handles the window's pending events through the editor's dispatch (and egui); closing
    /// the window asks the editor to close (and so ends the VR session).
    pub fn pump(&mut self, ed: &mut Editor) {
        self.event_loop
            .pump_app_events(Some(std::time::Duration::ZERO), &mut self.handler);
        if let Some((w, h)) = self.handler.resized.take() {
            ed.size = (w.max(1), h.max(1));
            if let Some(r) = self.renderer.as_mut() {
                r.resize(w, h);
            }
        }
        let ppp = self.ppp();
        for ev in std::mem::take(&mut self.handler.events) {
            let (pointer, wants_keyboard) = (ed.pointer, ed.ui_wants_keyboard);
            ed.dispatch(&ev);
            ui::egui_events(
                &ev,
                ppp,
                pointer,
                wants_keyboard,
                ed.modifiers(),
                &mut self.egui_events,
            );
        }
    }

    fn ppp(&self) -> f32 {
        self.handler
            .window
            .as_ref()
            .map_or(1.0, |w| w.scale_factor() as f32)
            .max(0.1)
    }

    /// Draws `scene` seen by `eye` (its matrices made for the window's size by `view_for`) with
    /// the editor's UI, and presents it.
    pub fn draw(
        &mut self,
        ed: &mut Editor,
        builder: &SceneBuilder,
        scene: &SceneFrame,
        view_for: impl Fn(u32, u32) -> EyeView,
    ) -> Result<(), String> {
        let Some(window) = self.handler.window.as_ref() else {
            return Ok(());
        };
        let size = window.inner_size();
        let ppp = self.ppp();
        let raw = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(size.width as f32 / ppp, size.height as f32 / ppp),
            )),
            time: Some(self.opened.elapsed().as_secs_f64()),
            events: std::mem::take(&mut self.egui_events),
            ..egui::RawInput::default()
        };
        self.egui.set_pixels_per_point(ppp);
        let mut built = ui::Built::default();
        let mut out = self.egui.run_ui(raw, |u| built = ui::build(u, ed));
        ed.ui_wants_pointer = self.egui.is_pointer_over_egui() || self.egui.egui_is_using_pointer();
        ed.ui_wants_keyboard = self.egui.egui_wants_keyboard_input();
        for a in std::mem::take(&mut built.actions) {
            ed.apply(a);
        }
        let (primitives, overlay) = ui::tessellate(&self.egui, &mut out, &mut built);
        let Some(renderer) = self.renderer.as_mut() else {
            return Ok(());
        };
        renderer.resize(size.width, size.height);
        let mut frame = UiFrame {
            primitives: &primitives,
            textures: &mut out.textures_delta,
            pixels_per_point: out.pixels_per_point,
            backdrops: &built.deferred.backdrops,
            overlay: &overlay,
        };
        let eye = view_for(size.width.max(1), size.height.max(1));
        scene
            .with_input(builder, &self.meshes, ed.camera, |input| {
                let input = crate::gpu::FrameInput {
                    eye: Some(eye),
                    ..*input
                };
                renderer.render_with_ui(&input, Some(&mut frame))
            })
            .map(|_| ())
            .map_err(|e| format!("mirror window: {e}"))
    }
}

impl Mirror {
    /// The event loop and the window, for the desktop editor to continue in (the renderer,
    /// which drew with the headset's device, is dropped first).
    pub fn into_desktop(self) -> Option<(EventLoop<()>, Window)> {
        let Mirror {
            renderer,
            handler,
            event_loop,
            ..
        } = self;
        drop(renderer);
        Some((event_loop, handler.window?))
    }
}
