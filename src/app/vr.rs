//! `airpuppet vr`: wires the OpenXR session (`xr`) to the editor: the headset's hands become
//! hand samples and commands of the same editor (grab, record, overwrite, play), and the
//! editor's scene is drawn in both eyes. Owns the drop order: session (every OpenXR handle),
//! then the Vulkan device and instance, then the OpenXR instance. Must not hold OpenXR or
//! Vulkan calls itself.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use glam::Vec3;

use super::dopesheet::Dopesheet;
use super::editor::{Action, Editor};
use super::mirror::MirrorWindow;
use super::path_pick::{nearest_in_space, PathHit, VR_GRAB_RADIUS};
use super::scene::{cursor, SceneBuilder};
use super::ui;
use super::AppError;
use crate::core::filter::FilterParams;
use crate::core::hand::{HandFrame, HandSample, Handedness, SceneMapping};
use crate::editor::document::Document;
use crate::editor::{Command, Session, SessionOptions};
use crate::gpu::instance::Validation;
use crate::gpu::ui::UiFrame;
use crate::gpu::EyeView;
use crate::input::pipeline::{HandPipeline, Tracking};
use crate::input::source::LiveSource;
use crate::xr::grab::{hand_index, VrEvent, HANDS};
use crate::xr::input::HandState;
use crate::xr::panel::{pointing_ray, Panel};
use crate::xr::session::{eye_view, Eye, XrSession};
use crate::xr::system::XrSystem;
use crate::xr::view::{Fov, Placement};
use crate::xr::XrError;

/// How long the session may take to reach EXITING once an exit was requested.
const EXIT_TIMEOUT: Duration = Duration::from_secs(5);

/// The mirror window is redrawn at most this often.
const MIRROR_EVERY: Duration = Duration::from_millis(33);

/// Falloff notches ([`crate::editor::path_drag::step_falloff`]) per second with the thumbstick
/// of the hand holding a path fully up: W × 1.25 every 0.25 s, from 0.5 s to 5 s in 2.6 s.
const STICK_NOTCHES_PER_SECOND: f64 = 4.0;
/// A thumbstick deflection under which the falloff stays (a stick at rest drifts).
const STICK_DEADZONE: f32 = 0.2;
/// The falloff changes in steps of this many notches (W × 1.057, 16 a second at full
/// deflection): smooth to the eye, one status message per step rather than per frame.
const STICK_STEP: f64 = 0.25;
/// A frame gap longer than this (a stall) counts as this long for the thumbstick.
const STICK_MAX_DT: f64 = 0.1;

/// The thumbstick of the hand holding a path, turned into falloff steps over time.
#[derive(Debug, Default)]
struct FalloffStick {
    /// Notches accumulated but not applied yet (under one step).
    pending: f64,
    /// The previous frame's time, seconds.
    last: Option<f64>,
}

impl FalloffStick {
    /// The stick at `y` (-1..1, up widens) at frame time `t` (seconds): the notches to step
    /// the falloff by now, in whole [`STICK_STEP`]s, or `None`.
    fn update(&mut self, y: f32, t: f64) -> Option<f64> {
        let dt = match self.last.replace(t) {
            Some(last) if t.is_finite() && last.is_finite() => (t - last).clamp(0.0, STICK_MAX_DT),
            _ => 0.0,
        };
        let y = if y.is_finite() {
            y.clamp(-1.0, 1.0)
        } else {
            0.0
        };
        let beyond = (y.abs() - STICK_DEADZONE).max(0.0) / (1.0 - STICK_DEADZONE);
        if beyond == 0.0 {
            // Let go of the stick: what was not a whole step yet is forgotten.
            self.pending = 0.0;
            return None;
        }
        self.pending += f64::from(beyond.copysign(y)) * STICK_NOTCHES_PER_SECOND * dt;
        let steps = (self.pending / STICK_STEP).trunc();
        if steps == 0.0 {
            return None;
        }
        self.pending -= steps * STICK_STEP;
        Some(steps * STICK_STEP)
    }
}

/// The left eye's view for a `width` x `height` window: the eye's pose, its vertical field of
/// view, and the window's aspect.
fn mirror_view(placement: &Placement, eye: &Eye, width: u32, height: u32) -> EyeView {
    let half_v = ((eye.fov.angle_up - eye.fov.angle_down) * 0.5).clamp(0.2, 1.4);
    let aspect = width as f32 / height.max(1) as f32;
    let half_h = (half_v.tan() * aspect).atan();
    let fov = Fov {
        angle_left: -half_h,
        angle_right: half_h,
        angle_up: half_v,
        angle_down: -half_v,
    };
    eye_view(placement, &eye.pose, &fov)
}

/// The in-headset panel's egui context and the hand pointing at it.
struct PanelUi {
    ctx: egui::Context,
    events: Vec<egui::Event>,
    visible: bool,
    /// The hand whose grab is a press on the panel (until it lets go).
    pressing: Option<Handedness>,
    hovering: bool,
    started: Instant,
    output: Option<egui::FullOutput>,
    /// The panel's own timeline view.
    dopesheet: Dopesheet,
}

/// One tessellated panel frame, lent to the session as a `UiFrame`.
struct PanelFrame {
    primitives: Vec<egui::ClippedPrimitive>,
    textures: egui::TexturesDelta,
}

impl PanelFrame {
    fn ui(&mut self) -> UiFrame<'_> {
        UiFrame {
            primitives: &self.primitives,
            textures: &mut self.textures,
            pixels_per_point: 1.0,
            backdrops: &[],
            overlay: &[],
        }
    }
}

impl PanelUi {
    fn new() -> PanelUi {
        PanelUi {
            ctx: egui::Context::default(),
            events: Vec::new(),
            visible: true,
            pressing: None,
            hovering: false,
            started: Instant::now(),
            output: None,
            dopesheet: Dopesheet::default(),
        }
    }

    /// Where a hand points on the panel (the pressing hand first, then the right, the left).
    fn point(&mut self, panel: &Panel, hands: &[HandState; 2]) -> Option<(Handedness, glam::Vec2)> {
        if !self.visible {
            return None;
        }
        // Right hand first, unless the left one is pressing.
        let order = if self.pressing == Some(Handedness::Left) {
            [&hands[0], &hands[1]]
        } else {
            [&hands[1], &hands[0]]
        };
        let hit = order.into_iter().find_map(|h| {
            let (o, d) = pointing_ray(h.pose.as_ref()?);
            panel.hit(o, d).map(|p| (h.hand, p))
        });
        match hit {
            Some((_, p)) => {
                self.events
                    .push(egui::Event::PointerMoved(egui::pos2(p.x, p.y)));
                self.hovering = true;
            }
            None if self.hovering => {
                self.events.push(egui::Event::PointerGone);
                self.hovering = false;
            }
            None => {}
        }
        hit
    }

    /// Turns a grab of the hand pointing at the panel into a press there (and its release);
    /// `true` when the event was the panel's.
    fn take_event(&mut self, ev: &VrEvent, pointer: Option<(Handedness, glam::Vec2)>) -> bool {
        let button = |pressed: bool, p: glam::Vec2| egui::Event::PointerButton {
            pos: egui::pos2(p.x, p.y),
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::default(),
        };
        match (*ev, pointer) {
            (VrEvent::TogglePanel, _) => {
                self.visible = !self.visible;
                true
            }
            (VrEvent::Grab(h), Some((ph, p))) if h == ph && self.pressing.is_none() => {
                self.pressing = Some(h);
                self.events.push(button(true, p));
                true
            }
            (VrEvent::Release(h), pointer) if self.pressing == Some(h) => {
                self.pressing = None;
                let p = pointer.map_or(glam::Vec2::splat(-1.0), |x| x.1);
                self.events.push(button(false, p));
                true
            }
            _ => false,
        }
    }

    /// Runs the panel's UI for this frame; returns the actions of its buttons.
    fn run(&mut self, panel: &Panel, ed: &Editor) -> Vec<Action> {
        if !self.visible {
            self.output = None;
            return Vec::new();
        }
        let raw = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(panel.pixels.0 as f32, panel.pixels.1 as f32),
            )),
            time: Some(self.started.elapsed().as_secs_f64()),
            events: std::mem::take(&mut self.events),
            ..egui::RawInput::default()
        };
        self.ctx.set_pixels_per_point(1.0);
        let mut actions = Vec::new();
        let ds = &mut self.dopesheet;
        self.output = Some(self.ctx.run_ui(raw, |u| {
            actions = ui::vr_panel(u, ed, ds);
            if let Some(drag) = ed.session.path_drag() {
                drag_badge(u.ctx(), drag);
            }
        }));
        actions
    }

    fn frame(&mut self) -> Option<PanelFrame> {
        let mut out = self.output.take()?;
        Some(PanelFrame {
            primitives: self
                .ctx
                .tessellate(std::mem::take(&mut out.shapes), out.pixels_per_point),
            textures: out.textures_delta,
        })
    }
}

/// The falloff of the path drag in progress, in the panel's corner (the thumbstick changes it).
fn drag_badge(ctx: &egui::Context, drag: &crate::editor::path_drag::PathDrag) {
    egui::Area::new(egui::Id::new("path-drag-falloff"))
        .anchor(egui::Align2::RIGHT_BOTTOM, egui::vec2(-10.0, -10.0))
        .interactable(false)
        .show(ctx, |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.label(
                    egui::RichText::new(format!(
                        "{} path: falloff {:.2} s, {} keys (thumbstick: wider / narrower)",
                        drag.effector(),
                        drag.falloff(),
                        drag.moved_keys()
                    ))
                    .size(16.0),
                );
            });
        });
}

/// The headset's hands on their way to the session: one input pipeline per side (hand
/// selection, the 1€ filter, the mapping), timed by the runtime's predicted display time, as
/// every other source. Positions enter in scene millimetres, so the filter's tuning applies.
struct VrHands {
    pipelines: [HandPipeline; 2],
    /// The hand that drives the session (the last one to grab).
    active: Handedness,
}

impl VrHands {
    fn new() -> VrHands {
        let mapping = SceneMapping::new(glam::Vec3::ZERO, 1.0);
        let side = |h| HandPipeline::new(Some(h), Some(FilterParams::default()), mapping);
        VrHands {
            pipelines: [side(Handedness::Left), side(Handedness::Right)],
            active: Handedness::Right,
        }
    }

    /// The located hands of one frame as the hand frame a tracker would send.
    fn frame(t: f64, hands: &[HandState; 2], placement: &Placement) -> HandFrame {
        let hands = hands
            .iter()
            .filter_map(|h| {
                let scene = placement.pose_to_scene(h.pose.as_ref()?);
                Some(HandSample {
                    t,
                    id: hand_index(h.hand) as i64,
                    handedness: h.hand,
                    palm_source: scene.position * 1000.0,
                    palm_scene: scene.position,
                    rot: scene.orientation,
                    grab: 0.0,
                    pinch: h.pinch,
                })
            })
            .collect();
        HandFrame { t, hands }
    }
}

/// What `vr` was asked to do.
#[derive(Clone, Debug, Default)]
pub struct VrOptions {
    pub take: Option<PathBuf>,
    pub rig: Option<PathBuf>,
    /// End the session cleanly after this many seconds.
    pub exit_after: Option<f64>,
    /// Save the take here (atomically) when leaving.
    pub save_on_exit: Option<PathBuf>,
    /// Key reduction precision of recordings, metres (default 5 mm).
    pub precision: Option<f64>,
    /// Set (by Ctrl+C) to end the session cleanly, as `exit_after` does.
    pub interrupted: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// The renderer's switches ([`super::switches::render_options`]).
    pub render: crate::gpu::RenderOptions,
}

/// How the session went: the summary line printed at the end.
#[derive(Clone, Debug)]
pub struct VrReport {
    pub summary: String,
    pub frames: u64,
}

/// Where hand `h` is in scene space this frame (palm or grip).
fn hand_position(hands: &[HandState; 2], placement: &Placement, h: Handedness) -> Option<Vec3> {
    let pose = hands[hand_index(h)].pose.as_ref()?;
    Some(placement.pose_to_scene(pose).position)
}

/// The path point a pinch or trigger at `p` grabs: the nearest of any path within
/// [`VR_GRAB_RADIUS`], unless the hand is on an effector cube (the effector grab keeps
/// priority there).
fn path_grab_at(ed: &Editor, builder: &SceneBuilder, p: Vec3) -> Option<(PathHit, Vec3)> {
    let on_cube = ed
        .session
        .places
        .iter()
        .any(|(c, _)| c.distance(p) <= crate::gpu::renderer::CUBE_SIZE);
    if on_cube {
        return None;
    }
    nearest_in_space(builder.trajectories()?, p, VR_GRAB_RADIUS).map(|hit| (hit, p))
}

fn xr_failure(e: XrError) -> AppError {
    AppError::Other(e.to_string())
}

/// Runs a VR session until the runtime ends it, the user quits or `exit_after` passes.
pub fn run(opts: VrOptions) -> Result<VrReport, AppError> {
    let sys = XrSystem::open().map_err(xr_failure)?;
    let (mut posing, rest, rig) = super::load_posing(opts.rig.as_deref())?;
    let (take, take_path) = super::open_take(opts.take.as_deref(), opts.rig.is_some(), &rest)?;
    // The mirror window opens first: the Vulkan instance needs its display's extensions and
    // the device must be able to present to it.
    let window = if std::env::var_os("AIRPUPPET_VR_MIRROR").is_some_and(|v| v == "0") {
        None
    } else {
        MirrorWindow::open()
            .map_err(|why| tracing::info!("no mirror window: {why}"))
            .ok()
    };
    let instance = sys
        .create_vulkan_instance(&opts.render, window.as_ref().and_then(|w| w.display()))
        .map_err(xr_failure)?;
    let mut surface = window.as_ref().and_then(|w| {
        w.surface(&instance)
            .map_err(|why| tracing::warn!("no mirror window: {why}"))
            .ok()
    });
    let device = match sys.create_vulkan_device(&instance, surface.as_ref(), &opts.render) {
        Ok(d) => d,
        Err(e) if surface.is_some() => {
            tracing::warn!("no mirror window: the headset's device cannot show it ({e})");
            surface = None;
            sys.create_vulkan_device(&instance, None, &opts.render)
                .map_err(xr_failure)?
        }
        Err(e) => return Err(xr_failure(e)),
    };
    let mut session = XrSession::new(&sys, &device, &opts.render).map_err(xr_failure)?;
    let mut mirror = match (window, surface) {
        (Some(w), Some(s)) => w
            .into_mirror(device.clone(), s, posing.as_ref(), &opts.render)
            .map_err(|why| tracing::warn!("no mirror window: {why}"))
            .ok(),
        _ => None,
    };
    let mut mirror_at: Option<Instant> = None;
    let mut mirror_frames = 0u64;
    tracing::info!(
        "VR on {} with {} (hand tracking: {}; bindings: {})",
        device.name(),
        sys.runtime,
        session.hand_tracking,
        session.profiles.join(", ")
    );
    let meshes = crate::gpu::take_scene::upload_character(&mut session.renderer, posing.as_ref())
        .map_err(|e| AppError::Other(format!("uploading the character: {e}")))?;
    let mut doc = Document::new(take);
    doc.mark_saved();
    // Grabs come from the pinch and trigger hysteresis of `xr::grab`, as commands.
    let editing = Session::new(
        doc,
        SessionOptions {
            grab_by_strength: false,
            reduction: super::reduction(opts.precision),
            ..SessionOptions::default()
        },
    );
    let unused = HandPipeline::new(None, None, SceneMapping::default());
    let mut ed = Editor::new(editing, take_path, LiveSource::OpenXr, unused, false);
    super::show_rig(&mut ed, rig);
    let mut hands = VrHands::new();
    let mut builder = SceneBuilder::default();
    let started = Instant::now();
    let mut exit_at: Option<Instant> = None;
    let mut panel_ui = PanelUi::new();
    let mut outcome: Result<(), XrError> = Ok(());
    // A path grabbed by a pinch or trigger: the hand and where it was at the grab.
    let mut path_grab: Option<(Handedness, Vec3)> = None;
    let mut stick = FalloffStick::default();
    loop {
        if let Some(m) = mirror.as_mut() {
            m.pump(&mut ed);
        }
        match session.poll(&sys.instance) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                outcome = Err(e);
                break;
            }
        }
        let due = opts
            .exit_after
            .is_some_and(|s| started.elapsed().as_secs_f64() >= s);
        let interrupted = opts
            .interrupted
            .as_ref()
            .is_some_and(|i| i.load(std::sync::atomic::Ordering::SeqCst));
        if (due || interrupted || ed.quit) && exit_at.is_none() {
            exit_at = Some(Instant::now());
            if let Err(e) = session.request_exit() {
                outcome = Err(e);
                break;
            }
            if session.lifecycle().should_exit() {
                break;
            }
        }
        if exit_at.is_some_and(|t| t.elapsed() > EXIT_TIMEOUT) {
            tracing::warn!("the OpenXR runtime did not end the session within 5 s");
            break;
        }
        if !session.running() {
            std::thread::sleep(Duration::from_millis(5));
            continue;
        }
        let frame = match session.begin_frame() {
            Ok(f) => f,
            Err(e) => {
                outcome = Err(e);
                break;
            }
        };
        ed.update();
        let placement = session.placement();
        let pointer = panel_ui.point(&session.panel, &frame.hands);
        // Grabs and releases of the hand that drives the session, after its sample of this
        // frame (a hand pressing on the panel grabs nothing: the panel took its event).
        let mut grabs = Vec::new();
        for ev in &frame.events {
            if panel_ui.take_event(ev, pointer) {
                continue;
            }
            match *ev {
                VrEvent::Grab(h) => {
                    if ed.session.grab().is_none() && ed.recording().is_none() {
                        hands.active = h;
                    }
                    if h == hands.active {
                        let at = hand_position(&frame.hands, &placement, h);
                        match at.and_then(|p| path_grab_at(&ed, &builder, p)) {
                            Some((hit, p)) if ed.recording().is_none() => {
                                ed.command(Command::Select(hit.effector));
                                if ed.session.begin_path_drag(hit.effector, hit.time) {
                                    path_grab = Some((h, p));
                                    stick = FalloffStick::default();
                                }
                                ed.carry_out();
                            }
                            _ => grabs.push(Command::GrabPress),
                        }
                    }
                }
                VrEvent::Release(h) if path_grab.is_some_and(|g| g.0 == h) => {
                    path_grab = None;
                    ed.session.commit_path_drag();
                    ed.carry_out();
                }
                VrEvent::Release(h) if h == hands.active => grabs.push(Command::GrabRelease),
                VrEvent::Record if ed.recording().is_some() => ed.command(Command::Finish),
                VrEvent::Record => ed.command(Command::Record),
                VrEvent::TogglePlay => ed.command(Command::TogglePlay),
                _ => {}
            }
        }
        // The grabbed path point follows the hand's displacement since the grab, in 3D; that
        // hand's thumbstick widens (up) or narrows (down) the falloff.
        if let Some((h, start)) = path_grab {
            if ed.session.path_drag().is_none() {
                path_grab = None;
            } else {
                let y = frame.hands[hand_index(h)].thumbstick_y;
                if let Some(notches) = stick.update(y, frame.time) {
                    ed.session.step_path_falloff(notches);
                }
                if let Some(p) = hand_position(&frame.hands, &placement, h) {
                    ed.session.move_path_drag((p - start).as_dvec3());
                }
                ed.carry_out();
            }
        }
        let located = VrHands::frame(frame.time, &frame.hands, &placement);
        let mut others = Vec::new();
        for side in HANDS {
            let tracking = hands.pipelines[hand_index(side)].track(&located);
            match (tracking, side == hands.active) {
                (Tracking::Hand { sample, returned }, true) => ed.feed_hand(sample, returned),
                (Tracking::Hand { sample, .. }, false) => {
                    let grabbing = frame.hands[hand_index(side)].grabbing;
                    others.push(cursor(sample.palm_scene, grabbing));
                }
                (Tracking::Missing { t, .. }, true) => ed.hand_missing(t),
                _ => {}
            }
        }
        for c in grabs {
            ed.command(c);
        }
        for a in panel_ui.run(&session.panel, &ed) {
            ed.apply(a);
        }
        let scene = builder.prepare(&mut ed, posing.as_mut(), &others);
        let mut panel_frame = panel_ui.frame();
        let mut panel_ui_frame = panel_frame.as_mut().map(|f| f.ui());
        let left_eye = frame.eyes.map(|e| e[0]);
        let ended = scene.with_input(&builder, &meshes, ed.camera, |input| {
            session.end_frame(frame, Some(input), panel_ui_frame.as_mut())
        });
        if let Err(e) = ended {
            outcome = Err(e);
            break;
        }
        // The mirror follows at a desktop rate, after the headset's frame is submitted.
        if let (Some(m), Some(eye)) = (mirror.as_mut(), left_eye) {
            if mirror_at.is_none_or(|t| t.elapsed() >= MIRROR_EVERY) {
                mirror_at = Some(Instant::now());
                let drawn = m.draw(&mut ed, &builder, &scene, |w, h| {
                    mirror_view(&placement, &eye, w, h)
                });
                match drawn {
                    Ok(()) => mirror_frames += 1,
                    Err(why) => {
                        tracing::warn!("{why}; the mirror window is closed");
                        mirror = None;
                    }
                }
            }
        }
    }
    if ed.recording().is_some() {
        ed.command(Command::Finish);
    }
    let mut summary = session.lifecycle().summary(session.frames_submitted);
    if let Some(t) = session.times.describe() {
        summary.push_str("; ");
        summary.push_str(&t);
    }
    if mirror_frames > 0 {
        summary.push_str(&format!("; mirror window {mirror_frames} frames"));
    }
    let frames = session.frames_submitted;
    let lost = session.lifecycle().lost() || matches!(outcome, Err(XrError::Lost(_)));
    // However the session ended (the runtime's menu, a loss, a failure), unsaved work is kept.
    if ed.doc().is_dirty() && opts.save_on_exit.is_none() {
        if let Some(p) = ed.autosave_now() {
            eprintln!(
                "airpuppet: unsaved changes written to {} (open it with `airpuppet edit`)",
                p.display()
            );
        }
    }
    let validation = instance.validation_log().messages();
    // With a display, a lost session continues in the desktop editor, in the mirror's window.
    let desktop = if lost {
        mirror.take().and_then(|m| m.into_desktop())
    } else {
        None
    };
    // OpenXR handles go before the Vulkan device and instance, which go before the runtime.
    drop(mirror);
    drop(session);
    drop(device);
    drop(instance);
    drop(sys);
    if let Some((event_loop, window)) = desktop {
        let why = match &outcome {
            Err(e) => e.to_string(),
            Ok(()) => "LOSS_PENDING".into(),
        };
        eprintln!(
            "airpuppet: the OpenXR session was lost ({why}); {summary}; continuing in the desktop editor"
        );
        let remaining = opts
            .exit_after
            .map(|s| (s - started.elapsed().as_secs_f64()).max(0.0));
        super::continue_on_desktop(
            ed,
            posing,
            event_loop,
            window,
            remaining,
            opts.save_on_exit.as_deref(),
            &opts.render,
        )?;
        summary.push_str("; continued in the desktop editor after the session was lost");
        return Ok(VrReport { summary, frames });
    }
    if let Some(p) = &opts.save_on_exit {
        ed.save_to(p)
            .map_err(|e| AppError::Other(format!("--save-on-exit: {e}")))?;
    }
    if let Err(e) = outcome {
        return Err(AppError::Other(format!("{e}; {summary}")));
    }
    if lost {
        return Err(AppError::Other(format!(
            "the OpenXR session was lost (headset or runtime gone); {summary}"
        )));
    }
    if !validation.is_empty() && opts.render.validation == Validation::Required {
        return Err(AppError::Other(format!(
            "{} Vulkan validation message(s), first: {}",
            validation.len(),
            validation[0]
        )));
    }
    Ok(VrReport { summary, frames })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::xr::view::Pose;
    use glam::{Quat, Vec3, Vec4Swizzles};

    fn eye() -> Eye {
        Eye {
            pose: Pose {
                orientation: Quat::IDENTITY,
                position: Vec3::new(-0.032, 1.6, 0.0),
            },
            fov: Fov {
                angle_left: -0.96,
                angle_right: 0.76,
                angle_up: 0.84,
                angle_down: -0.92,
            },
        }
    }

    fn ndc(v: &EyeView, p: Vec3) -> Vec3 {
        let c = v.clip_from_world * p.extend(1.0);
        c.xyz() / c.w
    }

    #[test]
    fn the_mirror_looks_where_the_left_eye_looks_at_the_window_aspect() {
        let placement = Placement::default();
        let e = eye();
        let v = mirror_view(&placement, &e, 1600, 900);
        // Straight ahead of the eye (scene: the stage's -Z) is the middle of the window.
        let ahead = placement.eye_in_scene(&e.pose) + Vec3::new(0.0, 0.0, -3.0);
        let c = ndc(&v, ahead);
        assert!(c.x.abs() < 1e-4 && c.y.abs() < 1e-4, "{c}");
        assert!((0.0..1.0).contains(&c.z));
        // The same angle up and sideways lands 16/9 times nearer the edge vertically.
        let off = 0.3;
        let side = ndc(&v, ahead + Vec3::new(off, 0.0, 0.0)).x;
        let up = -ndc(&v, ahead + Vec3::new(0.0, off, 0.0)).y;
        assert!((up / side - 16.0 / 9.0).abs() < 1e-3, "{up} {side}");
        assert_eq!(v.eye, placement.eye_in_scene(&e.pose));
        // The character (scene origin, 1 m up) is in view, in front of the eye.
        let c = ndc(&v, Vec3::new(0.0, 1.0, 0.0));
        assert!(
            c.x.abs() < 1.0 && c.y.abs() < 1.0 && (0.0..1.0).contains(&c.z),
            "{c}"
        );
    }

    /// The stick held at `y` for `secs` at 90 Hz: the notches stepped, summed.
    fn held(stick: &mut FalloffStick, y: f32, from: f64, secs: f64) -> f64 {
        let frames = (secs * 90.0).round() as usize;
        (0..=frames)
            .filter_map(|i| stick.update(y, from + i as f64 / 90.0))
            .sum()
    }

    #[test]
    fn the_thumbstick_steps_the_falloff_at_its_rate_past_the_deadzone() {
        let mut stick = FalloffStick::default();
        // Full up for 1 s: STICK_NOTCHES_PER_SECOND notches, in whole steps.
        let up = held(&mut stick, 1.0, 10.0, 1.0);
        assert!((up - STICK_NOTCHES_PER_SECOND).abs() <= STICK_STEP, "{up}");
        assert_eq!((up / STICK_STEP).fract(), 0.0);
        // Half way down (past the deadzone) for 2 s: the rescaled deflection's share.
        let share = (0.5 - STICK_DEADZONE) / (1.0 - STICK_DEADZONE);
        let mut stick = FalloffStick::default();
        let down = held(&mut stick, -0.5, 0.0, 2.0);
        let want = -f64::from(share) * STICK_NOTCHES_PER_SECOND * 2.0;
        assert!(
            down < 0.0 && (down - want).abs() <= STICK_STEP,
            "{down} {want}"
        );
        // Inside the deadzone, nothing at all, however long.
        let mut stick = FalloffStick::default();
        assert_eq!(held(&mut stick, STICK_DEADZONE * 0.9, 0.0, 5.0), 0.0);
        assert_eq!(held(&mut stick, -STICK_DEADZONE * 0.9, 5.0, 5.0), 0.0);
    }

    #[test]
    fn a_stall_or_a_bad_reading_does_not_jump_the_falloff() {
        let mut stick = FalloffStick::default();
        assert_eq!(
            stick.update(1.0, 0.0),
            None,
            "the first frame has no duration"
        );
        // A 10 s stall counts as STICK_MAX_DT.
        let n = stick.update(1.0, 10.0).unwrap_or(0.0);
        assert!(n <= STICK_MAX_DT * STICK_NOTCHES_PER_SECOND, "{n}");
        for (y, t) in [(f32::NAN, 10.1), (1.0, f64::NAN), (f32::INFINITY, 10.2)] {
            if let Some(n) = stick.update(y, t) {
                assert!(n.is_finite() && n.abs() <= 1.0, "{n}");
            }
        }
        // Time going backwards counts as no time.
        let mut stick = FalloffStick::default();
        stick.update(1.0, 5.0);
        assert_eq!(stick.update(1.0, 4.0), None);
    }

    #[test]
    fn a_degenerate_window_gives_a_finite_view() {
        let v = mirror_view(&Placement::default(), &eye(), 0, 0);
        assert!(v.clip_from_world.is_finite());
    }
}
