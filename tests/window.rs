//! Swapchain smoke test in a real X11 window: under `Xvfb` (started here when `DISPLAY` is
//! unset and `Xvfb` is installed; skipped with a notice otherwise). Presents frames, resizes,
//! minimises (0x0 is skipped) and checks there were no validation messages.

use std::process::{Child, Command};
use std::time::{Duration, Instant};

use airpuppet::core::camera::OrbitCamera;
use airpuppet::gpu::scene::FrameInput;
use airpuppet::gpu::ui::{Backdrop, UiFrame, UiStats};
use airpuppet::gpu::window::{FrameStatus, WindowRenderer};
use airpuppet::gpu::{RenderOptions, Validation};
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::platform::x11::EventLoopBuilderExtX11;
use winit::window::{Window, WindowId};

struct Xvfb(Child);

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn start_xvfb() -> Option<Xvfb> {
    // A display nobody holds (a killed server leaves its lock and socket behind).
    let first = 90 + std::process::id() % 100;
    let n = (first..first + 100).find(|n| {
        !std::path::Path::new(&format!("/tmp/.X{n}-lock")).exists()
            && !std::path::Path::new(&format!("/tmp/.X11-unix/X{n}")).exists()
    })?;
    let child = Command::new("Xvfb")
        .arg(format!(":{n}"))
        .args(["-screen", "0", "1024x768x24", "-nolisten", "tcp"])
        .spawn()
        .ok()?;
    let guard = Xvfb(child);
    let socket = format!("/tmp/.X11-unix/X{n}");
    let start = Instant::now();
    while !std::path::Path::new(&socket).exists() {
        if start.elapsed() > Duration::from_secs(10) {
            return None;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    // SAFETY (edition 2021: safe fn): the only thread of this test binary that reads the
    // environment is this one, before the event loop starts.
    std::env::set_var("DISPLAY", format!(":{n}"));
    std::env::remove_var("WAYLAND_DISPLAY");
    Some(guard)
}

#[derive(Default)]
struct App {
    // The renderer is dropped before the window it draws into.
    renderer: Option<WindowRenderer>,
    window: Option<Window>,
    presented: u32,
    skipped: u32,
    resized: bool,
    minimised_checked: bool,
    error: Option<String>,
    started: Option<Instant>,
    egui: egui::Context,
    screenshot: Option<airpuppet::gpu::RgbaImage>,
    /// Frames presented after `screenshot`, all with the same UI.
    steady: u32,
    /// The steady UI with cached panels, and the same frame with the cache off.
    cached_shot: Option<airpuppet::gpu::RgbaImage>,
    live_shot: Option<airpuppet::gpu::RgbaImage>,
    stats_before_steady: Option<UiStats>,
}

const PANEL_FILL: egui::Color32 = egui::Color32::from_rgb(40, 44, 60);

const INNER_FILL: egui::Color32 = egui::Color32::from_rgb(20, 22, 30);

/// A top panel showing `label` and a right panel with a box inside showing `label` too, their
/// fills (the box's as well) left to the renderer as backdrops, as the editor's UI does. With
/// a `phase` (steady frames), the box also shows a digit of it and a line of the side panel
/// crosses the box (so the box is drawn alone while the panel around it is copied), and a line
/// over everything moves with it: the overlay, returned with the backdrops.
fn panels(
    ui: &mut egui::Ui,
    label: &str,
    phase: Option<u32>,
) -> (Vec<Backdrop>, Vec<egui::epaint::ClippedShape>) {
    let frame = egui::Frame::new()
        .fill(egui::Color32::TRANSPARENT)
        .inner_margin(4.0);
    let top = egui::Panel::top("top")
        .frame(frame)
        .show_separator_line(false)
        .show(ui, |ui| {
            ui.label(label);
            let _ = ui.button("record (R)");
        });
    let side = egui::Panel::right("side")
        .frame(frame)
        .show_separator_line(false)
        .show(ui, |ui| {
            ui.label("static panel");
            let _ = ui.button("save");
            let (rect, _) = ui.allocate_exact_size(egui::vec2(80.0, 24.0), egui::Sense::hover());
            ui.painter_at(rect).text(
                rect.left_center(),
                egui::Align2::LEFT_CENTER,
                label,
                egui::FontId::proportional(12.0),
                egui::Color32::WHITE,
            );
            if let Some(phase) = phase {
                // Two digits in turn (each new glyph is a texture change, which draws every
                // panel): once both are in the font texture, the box alone is drawn.
                let digit = ["1", "2"][phase.min(4) as usize % 2];
                ui.painter_at(rect).text(
                    rect.right_center(),
                    egui::Align2::RIGHT_CENTER,
                    digit,
                    egui::FontId::proportional(12.0),
                    egui::Color32::WHITE,
                );
                let across = ui.max_rect();
                ui.painter().line_segment(
                    [
                        egui::pos2(across.left(), rect.center().y),
                        egui::pos2(across.right(), rect.center().y),
                    ],
                    egui::Stroke::new(3.0, egui::Color32::YELLOW),
                );
            }
            rect
        });
    let mut backdrops: Vec<Backdrop> = [top.response.rect, side.response.rect]
        .map(|rect| Backdrop {
            rect,
            colour: PANEL_FILL,
        })
        .to_vec();
    backdrops.push(Backdrop {
        rect: side.inner,
        colour: INNER_FILL,
    });
    let overlay = phase.map(|phase| {
        let x = side.response.rect.left() + 10.0 + 7.0 * phase.min(4) as f32;
        let screen = ui.max_rect();
        egui::epaint::ClippedShape {
            clip_rect: screen,
            shape: egui::Shape::line_segment(
                [egui::pos2(x, screen.top()), egui::pos2(x, screen.bottom())],
                egui::Stroke::new(2.0, egui::Color32::from_rgb(255, 0, 255)),
            ),
        }
    });
    (backdrops, overlay.into_iter().collect())
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, msg: String) {
        self.error = Some(msg);
        event_loop.exit();
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        let attrs = Window::default_attributes()
            .with_title("airpuppet swapchain test")
            .with_inner_size(PhysicalSize::new(320, 240));
        let window = match event_loop.create_window(attrs) {
            Ok(w) => w,
            Err(e) => return self.fail(event_loop, format!("create_window: {e}")),
        };
        let (display, handle) = match (window.display_handle(), window.window_handle()) {
            (Ok(d), Ok(w)) => (d.as_raw(), w.as_raw()),
            _ => return self.fail(event_loop, "no raw window handle".into()),
        };
        let size = window.inner_size();
        // SAFETY: the window outlives the renderer (dropped first, see `App`).
        match unsafe {
            WindowRenderer::new(
                &RenderOptions {
                    validation: Validation::Required,
                    ..airpuppet::app::switches::render_options()
                },
                display,
                handle,
                size.width,
                size.height,
            )
        } {
            Ok(r) => self.renderer = Some(r),
            Err(e) => return self.fail(event_loop, format!("WindowRenderer::new: {e}")),
        }
        self.window = Some(window);
        self.started = Some(Instant::now());
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::Resized(size) => {
                if let Some(r) = &mut self.renderer {
                    r.resize(size.width, size.height);
                    if size.width == 480 {
                        self.resized = true;
                    }
                }
            }
            WindowEvent::CloseRequested => event_loop.exit(),
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(r) = &mut self.renderer else { return };
        if self
            .started
            .is_some_and(|s| s.elapsed() > Duration::from_secs(60))
        {
            return self.fail(event_loop, "timed out".into());
        }
        let input = FrameInput {
            grid: true,
            ..FrameInput::empty(OrbitCamera::default())
        };
        if self.presented == 5 && !self.minimised_checked {
            // Minimised: a 0x0 window draws nothing and is no error.
            r.resize(0, 0);
            match r.render(&input) {
                Ok(FrameStatus::Skipped) => self.skipped += 1,
                other => return self.fail(event_loop, format!("0x0 frame: {other:?}")),
            }
            self.minimised_checked = true;
            if let Some(w) = &self.window {
                let s = w.inner_size();
                r.resize(s.width, s.height);
                let _ = w.request_inner_size(PhysicalSize::new(480, 320));
            }
        }
        // Every other frame carries an egui UI (the editor's overlay pass).
        let size = self
            .window
            .as_ref()
            .map(|w| w.inner_size())
            .unwrap_or(PhysicalSize::new(1, 1));
        let raw = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(size.width as f32, size.height as f32),
            )),
            time: self.started.map(|s| s.elapsed().as_secs_f64()),
            ..egui::RawInput::default()
        };
        self.egui.set_pixels_per_point(1.0);
        // The label changes every UI frame until the first screenshot (the top panel is drawn
        // again each time, the side panel copied), then stays.
        let steady = self.screenshot.is_some();
        let label = if steady {
            "t = 1.25 s".to_string()
        } else {
            // Two labels in turn (UI frames are the even ones): once both were drawn their
            // glyphs are in the font texture (a texture change redraws every panel).
            format!("playing {}", 1 + self.presented % 4 / 2)
        };
        let (mut backdrops, mut overlay) = (Vec::new(), Vec::new());
        let phase = steady.then_some(self.steady);
        let mut out = self
            .egui
            .run_ui(raw, |ui| (backdrops, overlay) = panels(ui, &label, phase));
        let primitives = self
            .egui
            .tessellate(std::mem::take(&mut out.shapes), out.pixels_per_point);
        let overlay = self.egui.tessellate(overlay, out.pixels_per_point);
        let with_ui = steady || self.presented % 2 == 0 || !out.textures_delta.is_empty();
        let pixels_per_point = out.pixels_per_point;
        let mut ui = UiFrame {
            primitives: &primitives,
            textures: &mut out.textures_delta,
            pixels_per_point,
            backdrops: &backdrops,
            overlay: &overlay,
        };
        if steady {
            if self.steady == 0 {
                self.stats_before_steady = r.ui_stats();
            }
            if self.steady == 4 {
                r.request_screenshot();
            }
            if self.steady == 5 {
                if let Err(e) = r.set_ui_cache(false) {
                    return self.fail(event_loop, format!("set_ui_cache: {e}"));
                }
                r.request_screenshot();
            }
        }
        let result = if with_ui {
            r.render_with_ui(&input, Some(&mut ui))
        } else {
            r.render(&input)
        };
        match result {
            Ok(FrameStatus::Presented) => {
                self.presented += 1;
                if steady {
                    self.steady += 1;
                }
            }
            Ok(_) => {}
            Err(e) => return self.fail(event_loop, format!("render: {e}")),
        }
        if steady {
            match self.steady {
                5 if self.cached_shot.is_none() => self.cached_shot = r.take_screenshot(),
                6 if self.live_shot.is_none() => self.live_shot = r.take_screenshot(),
                _ => {}
            }
            if self.live_shot.is_some() || self.steady > 12 {
                event_loop.exit();
            }
        } else if self.resized && self.presented >= 12 {
            if self.presented % 2 == 0 {
                r.request_screenshot();
            }
            self.screenshot = r.take_screenshot();
        }
        if let Some(w) = &self.window {
            w.request_redraw();
        }
    }
}

#[test]
fn swapchain_presents_resizes_and_skips_when_minimised() {
    let _xvfb = if std::env::var_os("DISPLAY").is_some() {
        None
    } else {
        match start_xvfb() {
            Some(x) => Some(x),
            None => {
                println!(
                    "notice: no DISPLAY and no Xvfb (apt-get install xvfb): swapchain test skipped"
                );
                return;
            }
        }
    };
    let event_loop = match EventLoop::builder().with_any_thread(true).build() {
        Ok(l) => l,
        Err(e) => panic!("no X11 event loop: {e}"),
    };
    let mut app = App::default();
    event_loop.run_app(&mut app).expect("event loop");
    if let Some(e) = &app.error {
        panic!("{e}");
    }
    let r = app.renderer.as_ref().expect("renderer created");
    let log = r.instance.validation_log();
    assert_eq!(log.count(), 0, "validation messages: {:#?}", log.messages());
    assert!(app.presented >= 12 && app.skipped == 1 && app.resized);
    assert!(r.rebuilds() >= 1, "the resize rebuilt the swapchain");
    assert_eq!(r.extent(), Some((480, 320)));
    let shot = app
        .screenshot
        .as_ref()
        .expect("screenshot of a presented frame");
    assert_eq!((shot.width, shot.height), (480, 320));
    if let Ok(dir) = std::env::var("AIRPUPPET_TEST_PNG_DIR") {
        let _ = shot.write_png(&std::path::Path::new(&dir).join("window.png"));
    }
    let bright = |x0: i64, x1: i64, y0: i64, y1: i64| {
        (y0..y1).any(|y| {
            (x0..x1).any(|x| {
                shot.pixel(x, y)
                    .is_some_and(|p| p.iter().take(3).all(|&c| c > 110))
            })
        })
    };
    assert!(
        bright(0, 160, 0, 48),
        "the egui label and button are drawn at the top left"
    );
    let grid = (0..shot.height as i64).any(|y| {
        (0..shot.width as i64).any(|x| shot.pixel(x, y).is_some_and(|p| p[0].abs_diff(p[2]) > 20))
    });
    assert!(grid, "the grid's axis lines are drawn");
    // The view stays, so most frames start from the renderer's cached grid layer, copied into
    // the swapchain image (the screenshot above is one of them).
    let stats = r.renderer.layer_stats();
    assert!(stats.hits >= 6 && stats.builds >= 2, "{stats:?}");
    // UI frames drew the top panel (its label changed) and copied the side panel; the last
    // steady frames drew the box alone (its digit changed) and copied the panels around it;
    // and a frame with copied panels equals the same frame drawn in full.
    let before = app.stats_before_steady.expect("UI stats");
    assert!(
        before.panels_drawn >= 5 && before.panels_copied >= 3,
        "{before:?}"
    );
    let ui = r.ui_stats().expect("UI stats");
    assert!(ui.panels_copied >= before.panels_copied + 4, "{ui:?}");
    let cached = app
        .cached_shot
        .as_ref()
        .expect("screenshot of cached panels");
    let live = app.live_shot.as_ref().expect("screenshot of drawn panels");
    // The frame with the cache off was drawn in full.
    assert!(ui.live_frames > before.live_frames, "{ui:?}");
    let differing = cached
        .pixels
        .chunks_exact(4)
        .zip(live.pixels.chunks_exact(4))
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differing, 0, "cached panels differ from drawn ones");
    // Pixels of exactly the colour `c` in the drawn frame.
    let of_colour = |c: egui::Color32| {
        let c = c.to_array();
        live.pixels
            .chunks_exact(4)
            .filter(|p| p[..3] == c[..3])
            .count()
    };
    assert!(
        of_colour(egui::Color32::from_rgb(255, 0, 255)) >= 200,
        "the overlay's line"
    );
    assert!(
        of_colour(egui::Color32::YELLOW) >= 60,
        "the side panel's line"
    );
    let panel_pixels = of_colour(PANEL_FILL);
    assert!(
        panel_pixels > 480 * 10,
        "the panels' backdrops: {panel_pixels} pixels"
    );
    let box_pixels = of_colour(INNER_FILL);
    assert!(
        box_pixels > 40 * 10,
        "the box inside a panel: {box_pixels} pixels"
    );
    drop(app);
}
