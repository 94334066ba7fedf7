//! The editor's egui overlay: toolbar with a button for every action (shortcut shown), the
//! timeline (scrubbing, segment markers, playhead, key index), status and messages, the
//! transform and smoothing panels, F1 help and the unsaved-changes modal. Builds widgets and
//! returns [`Action`]s and the panels' opaque fills as backdrops for the renderer; must not
//! edit the document itself.

use egui::{Color32, Pos2, Rect, Sense, Vec2};

use super::dopesheet::{self, Dopesheet};
use super::editor::{Action, Editor};
use super::events::{self, AppEvent, Button};
use super::keymap::SHORTCUTS;
use crate::core::camera::ViewPreset;
use crate::core::edit::SmoothingMethod;
use crate::core::Effector;
use crate::editor::Command;
use crate::gpu::ui::Backdrop;

/// Fill of the bottom timeline panel (tests look for it in screenshots).
pub const TIMELINE_FILL: Color32 = Color32::from_rgb(34, 40, 58);

/// What the UI of one frame asked for, and what it left to the renderer.
#[derive(Default)]
pub struct Built {
    pub actions: Vec<Action>,
    pub deferred: Deferred,
    /// Where the scene shows between the panels (points), when their backdrops cover all the
    /// rest of the window: the renderer draws the scene there only.
    pub scene_rect: Option<egui::Rect>,
}

/// What the panels leave to the renderer instead of painting it through egui: their opaque
/// fills ([`Backdrop`]), and the shapes that move every frame over panels that otherwise stay
/// the same (the playhead), drawn over everything and never cached (`UiFrame::overlay`).
#[derive(Default)]
pub struct Deferred {
    pub backdrops: Vec<Backdrop>,
    pub overlay: Vec<egui::epaint::ClippedShape>,
}

/// This frame's egui shapes and the overlay `built` left, tessellated (primitives, overlay).
pub fn tessellate(
    ctx: &egui::Context,
    out: &mut egui::FullOutput,
    built: &mut Built,
) -> (Vec<egui::ClippedPrimitive>, Vec<egui::ClippedPrimitive>) {
    let ppp = out.pixels_per_point;
    let overlay = std::mem::take(&mut built.deferred.overlay);
    (
        ctx.tessellate(std::mem::take(&mut out.shapes), ppp),
        ctx.tessellate(overlay, ppp),
    )
}

/// Shows `panel` in `frame`; an opaque fill is left to the renderer (a cleared rectangle,
/// see [`Backdrop`]) instead of being painted by egui: returned.
fn panel_over_backdrop(
    panel: egui::Panel,
    frame: egui::Frame,
    ui: &mut egui::Ui,
    add: impl FnOnce(&mut egui::Ui),
) -> Option<Backdrop> {
    let fill = frame.fill;
    let opaque = fill.a() == 255;
    let frame = if opaque {
        frame.fill(Color32::TRANSPARENT)
    } else {
        frame
    };
    // egui's separator line would lie outside the panel's rectangle.
    let shown = panel.frame(frame).show_separator_line(false).show(ui, add);
    opaque.then_some(Backdrop {
        rect: shown.response.rect,
        colour: fill,
    })
}

/// Builds the whole UI for this frame.
pub fn build(ui: &mut egui::Ui, ed: &mut Editor) -> Built {
    let mut actions = Vec::new();
    let mut deferred = Deferred::default();
    let panel_frame = egui::Frame::side_top_panel(ui.style());
    let toolbar = panel_over_backdrop(egui::Panel::top("toolbar"), panel_frame, ui, |ui| {
        toolbar(ui, ed, &mut actions)
    });
    deferred.backdrops.extend(toolbar);
    let mut inner = Deferred::default();
    let mut ds = std::mem::take(&mut ed.dopesheet);
    let timeline = panel_over_backdrop(
        egui::Panel::bottom("timeline").resizable(false),
        egui::Frame::new().fill(TIMELINE_FILL).inner_margin(6.0),
        ui,
        |ui| timeline(ui, ed, &mut ds, &mut actions, Some(&mut inner), false),
    );
    ed.dopesheet = ds;
    deferred.backdrops.extend(timeline);
    deferred.backdrops.extend(inner.backdrops);
    deferred.overlay.extend(inner.overlay);
    let side = panel_over_backdrop(
        egui::Panel::right("panels").default_size(230.0),
        panel_frame,
        ui,
        |ui| side(ui, ed, &mut actions),
    );
    let opaque = [&toolbar, &timeline, &side].iter().all(|b| b.is_some());
    let scene_rect = opaque.then(|| ui.available_rect_before_wrap());
    deferred.backdrops.extend(side);
    let ctx = ui.ctx().clone();
    if ed.show_help {
        let mut open = true;
        // Wide enough for the descriptions, never wider than the window; long ones wrap.
        let room = (ctx.content_rect().width() - 40.0).max(200.0);
        let width = room.min(760.0);
        // The keys in a column of their own (long ones wrap), the descriptions beside them.
        let key_width = (width * 0.36).min(260.0);
        let height = (ctx.content_rect().height() - 90.0).max(120.0);
        egui::Window::new("Shortcuts (F1)")
            .open(&mut open)
            .collapsible(false)
            .min_width(width)
            .max_width(width)
            .show(&ctx, |ui| {
                egui::ScrollArea::vertical()
                    .max_height(height)
                    .show(ui, |ui| {
                        for (k, what) in SHORTCUTS {
                            ui.horizontal_top(|ui| {
                                ui.allocate_ui(Vec2::new(key_width, 0.0), |ui| {
                                    ui.set_width(key_width);
                                    ui.add(
                                        egui::Label::new(egui::RichText::new(*k).strong()).wrap(),
                                    );
                                });
                                ui.add(egui::Label::new(*what).wrap());
                            });
                            ui.separator();
                        }
                    });
            });
        if !open {
            actions.push(Action::ToggleHelp);
        }
    }
    super::motion_ui::dialogs(&ctx, ed, &mut actions);
    if ed.confirm_close {
        egui::Modal::new(egui::Id::new("unsaved")).show(&ctx, |ui| {
            ui.heading("Unsaved changes");
            ui.label(format!(
                "{} has changes that are not saved.",
                ed.take_name()
            ));
            ui.horizontal(|ui| {
                if ui.button("Save and quit").clicked() {
                    actions.push(Action::SaveAndClose);
                }
                if ui.button("Quit without saving").clicked() {
                    actions.push(Action::Close { force: true });
                }
                if ui.button("Cancel (Esc)").clicked() {
                    actions.push(Action::CancelClose);
                }
            });
        });
    }
    Built {
        actions,
        deferred,
        scene_rect,
    }
}

fn toolbar(ui: &mut egui::Ui, ed: &Editor, out: &mut Vec<Action>) {
    ui.horizontal_wrapped(|ui| {
        let mut b = |ui: &mut egui::Ui, label: &str, a: Action, enabled: bool| {
            if ui.add_enabled(enabled, egui::Button::new(label)).clicked() {
                out.push(a);
            }
        };
        let rec = ed.recording().is_some();
        b(ui, "⏺ Record (R)", Action::Edit(Command::Record), !rec);
        b(ui, "⏹ Finish (F)", Action::Edit(Command::Finish), rec);
        let play = if ed.session.playing() {
            "⏸ Pause (Space)"
        } else {
            "▶ Play (Space)"
        };
        b(ui, play, Action::Edit(Command::TogglePlay), !rec);
        b(
            ui,
            super::motion_ui::loop_label(ed),
            Action::Edit(Command::ToggleLoop),
            true,
        );
        b(ui, "⏮ Start (Home)", Action::Edit(Command::Rewind), !rec);
        ui.separator();
        b(
            ui,
            "Seg start (1)",
            Action::Edit(Command::SegmentStart),
            !rec,
        );
        b(ui, "Seg end (2)", Action::Edit(Command::SegmentEnd), !rec);
        b(ui, "Clear seg", Action::Edit(Command::ClearSegment), !rec);
        b(
            ui,
            "Smooth (O)",
            Action::Smooth,
            ed.doc().last_splice().is_some(),
        );
        ui.separator();
        b(
            ui,
            "Copy (C)",
            Action::Edit(Command::Copy),
            ed.doc().selected.is_some(),
        );
        b(
            ui,
            "Paste mirrored (V)",
            Action::Edit(Command::PasteMirrored),
            ed.doc().selected.is_some(),
        );
        b(
            ui,
            "Undo (Ctrl+Z)",
            Action::Edit(Command::Undo),
            ed.doc().can_undo(),
        );
        b(
            ui,
            "Redo (Ctrl+Shift+Z)",
            Action::Edit(Command::Redo),
            ed.doc().can_redo(),
        );
        ui.separator();
        b(ui, "Next (Tab)", Action::Edit(Command::NextEffector), !rec);
        b(ui, "Save (Shift+S)", Action::Save, true);
        b(ui, "Inspect (I)", Action::ToggleInspect, true);
        b(ui, "Front (1)", Action::View(ViewPreset::Front), true);
        b(ui, "Side (3)", Action::View(ViewPreset::Right), true);
        b(ui, "Top (7)", Action::View(ViewPreset::Top), true);
        b(ui, "Help (F1)", Action::ToggleHelp, true);
    });
}

/// The status line, the dopesheet and the newest messages. With `deferred`, the backgrounds
/// (status line, ruler, lanes, messages) and the playhead are left to the renderer, else
/// painted; the status line changing every frame then leaves the lanes' pixels cached. The
/// messages have a fixed room, so the panel's height does not change when they come and go.
fn timeline(
    ui: &mut egui::Ui,
    ed: &Editor,
    ds: &mut Dopesheet,
    out: &mut Vec<Action>,
    mut deferred: Option<&mut Deferred>,
    compact: bool,
) {
    let duration = ed.take().duration().max(0.0);
    let full_width = |r: Rect, ui: &egui::Ui| {
        Rect::from_min_max(r.min, Pos2::new(ui.max_rect().right(), r.max.y))
    };
    let status = ui.horizontal(|ui| {
        let sel = ed
            .doc()
            .selected
            .map_or("none".to_string(), |e| e.to_string());
        let keys = ed.session.key_index();
        ui.label(format!(
            "t = {:.3} s / {:.3} s",
            ed.session.time(),
            duration
        ));
        match keys {
            Some((i, n)) => ui.label(format!("key {} / {n}", i + 1)),
            None => ui.label("key -"),
        };
        ui.separator();
        ui.label(format!(
            "selected: {sel} ({} keys)",
            keys.map_or(0, |k| k.1)
        ));
        ui.separator();
        ui.label(format!("layer: {}", ed.doc().layer_name()));
        ui.separator();
        ui.label(format!("source: {}", ed.source_status()));
        if ed.session.hand_lost() {
            ui.separator();
            ui.colored_label(Color32::from_rgb(255, 170, 60), "hand lost");
        }
        if let Some(r) = ed.recording() {
            ui.separator();
            ui.colored_label(
                Color32::from_rgb(255, 80, 80),
                format!(
                    "⏺ REC {} {:.2} s ({} samples)",
                    r.effector(),
                    r.duration(),
                    r.samples().len()
                ),
            );
        }
        if ed.doc().is_dirty() {
            ui.separator();
            ui.label("modified");
        }
        super::motion_ui::status_note(ui, ed);
        if !compact {
            ui.separator();
            if ui.button("Fit").clicked() {
                ds.fit();
            }
            ui.checkbox(&mut ds.frames, "frames (30 fps)");
        }
    });
    if let Some(d) = deferred.as_deref_mut() {
        // Half the spacing above and below: the glyphs reach a little past the row.
        let half = ui.spacing().item_spacing.y / 2.0;
        d.backdrops.push(Backdrop {
            rect: full_width(status.response.rect.expand2(Vec2::new(0.0, half)), ui),
            colour: TIMELINE_FILL,
        });
    }
    dopesheet::show(ui, ed, ds, out, deferred.as_deref_mut(), compact);
    if compact {
        return;
    }
    // The newest few messages (all of them also go to stderr), in a room of fixed height.
    let line = ui.text_style_height(&egui::TextStyle::Body) + ui.spacing().item_spacing.y;
    let (rect, _) = ui.allocate_exact_size(
        Vec2::new(ui.available_width(), line * MESSAGE_LINES as f32),
        Sense::hover(),
    );
    if let Some(d) = deferred {
        d.backdrops.push(Backdrop {
            rect: full_width(rect, ui),
            colour: TIMELINE_FILL,
        });
    }
    let painter = ui.painter_at(rect);
    let shown: Vec<_> = ed.messages.iter().rev().take(MESSAGE_LINES).rev().collect();
    for (i, m) in shown.iter().enumerate() {
        let colour = if m.error {
            Color32::from_rgb(255, 110, 110)
        } else {
            Color32::from_gray(210)
        };
        painter.text(
            Pos2::new(rect.left(), rect.top() + line * i as f32),
            egui::Align2::LEFT_TOP,
            &m.text,
            egui::TextStyle::Body.resolve(ui.style()),
            colour,
        );
    }
}

/// Status messages shown under the timeline.
const MESSAGE_LINES: usize = 3;

fn side(ui: &mut egui::Ui, ed: &mut Editor, out: &mut Vec<Action>) {
    // The scroll bar always shown: a bar that comes and goes changes the width the text wraps
    // in, which can change the height that decides the bar, frame after frame (and the panel,
    // drawn anew each time, is the most costly one to draw).
    egui::ScrollArea::vertical()
        .scroll_bar_visibility(egui::scroll_area::ScrollBarVisibility::AlwaysVisible)
        .show(ui, |ui| {
            ui.heading("File");
            ui.label(
                ed.take_path
                    .as_ref()
                    .map_or("(not saved yet)".to_string(), |p| p.display().to_string()),
            );
            if let Some(r) = &ed.rig {
                ui.label(format!(
                    "rig: {} ({} joints, {} material{})",
                    r.name,
                    r.joints,
                    r.materials,
                    if r.materials == 1 { "" } else { "s" }
                ));
            }
            super::motion_ui::file_section(ui, ed, out);
            ui.text_edit_singleline(&mut ed.file_field);
            ui.horizontal(|ui| {
                let path = std::path::PathBuf::from(ed.file_field.trim());
                if ui.button("Open").clicked() {
                    out.push(Action::Open(path.clone()));
                }
                if ui.button("Save as").clicked() {
                    out.push(Action::SaveAs(path));
                }
                if ui.button("New take").clicked() {
                    out.push(Action::NewTake);
                }
            });
            ui.separator();
            ui.heading("Effector");
            for e in Effector::ALL {
                let n = ed.take().track(e).map_or(0, |t| t.len());
                let label = format!("{e} ({n} keys)");
                if ui
                    .selectable_label(ed.doc().selected == Some(e), label)
                    .clicked()
                    && ed.recording().is_none()
                {
                    out.push(Action::Edit(Command::Select(e)));
                }
            }
            super::motion_ui::side_section(ui, ed, out);
            ui.separator();
            super::layer_ui::layers(ui, ed, out);
            ui.separator();
            ui.heading("Smoothing");
            let s = &mut ed.smoothing;
            egui::ComboBox::from_label("method")
                .selected_text(s.method.name())
                .show_ui(ui, |ui| {
                    for m in SmoothingMethod::ALL {
                        ui.selectable_value(&mut s.method, m, m.name());
                    }
                });
            ui.add(egui::Slider::new(&mut s.window, 0.05..=3.0).text("window s"));
            ui.add(egui::Slider::new(&mut s.factor, 1.0..=50.0).text("factor"));
            if ui.button("Smooth last overwrite (O)").clicked() {
                out.push(Action::Smooth);
            }
            ui.separator();
            ui.heading("Transform");
            let t = &mut ed.transform;
            ui.checkbox(&mut t.all, "all tracks (else the selected)");
            ui.checkbox(&mut t.in_segment, "only the segment range");
            ui.add(
                egui::Slider::new(&mut t.speed, 0.1..=10.0)
                    .logarithmic(true)
                    .text("speed"),
            );
            ui.horizontal(|ui| {
                ui.label("translate");
                for v in t.translate.iter_mut() {
                    ui.add(egui::DragValue::new(v).speed(0.01));
                }
            });
            ui.add(egui::Slider::new(&mut t.rotate_xoy, -180.0..=180.0).text("rotate-xoy °"));
            ui.add(
                egui::Slider::new(&mut t.scale, 0.1..=10.0)
                    .logarithmic(true)
                    .text("scale"),
            );
            ui.checkbox(&mut t.use_pivot, "pivot (else the mean position)");
            if t.use_pivot {
                ui.horizontal(|ui| {
                    for v in t.pivot.iter_mut() {
                        ui.add(egui::DragValue::new(v).speed(0.01));
                    }
                });
            }
            ui.horizontal(|ui| {
                if ui.button("Apply transform").clicked() {
                    out.push(Action::ApplyTransform);
                }
                if ui.button("Reset").clicked() {
                    *t = Default::default();
                }
            });
        });
}

/// The in-headset panel: play, record, segment markers, smoothing, undo and save in large
/// buttons for pointing at arm's length, a row for the layers (pick, mute, flatten, new),
/// over the timeline's lanes of every effector (point at a lane to select it; point and pull
/// to scrub).
pub fn vr_panel(ui: &mut egui::Ui, ed: &Editor, ds: &mut Dopesheet) -> Vec<Action> {
    let mut actions = Vec::new();
    egui::CentralPanel::default()
        .frame(
            egui::Frame::new()
                .fill(TIMELINE_FILL)
                .inner_margin(8.0)
                .corner_radius(8.0),
        )
        .show(ui, |ui| {
            ui.style_mut().spacing.button_padding = egui::vec2(10.0, 8.0);
            ui.style_mut()
                .text_styles
                .insert(egui::TextStyle::Button, egui::FontId::proportional(18.0));
            ui.horizontal(|ui| {
                let play = if ed.session.playing() {
                    "Pause"
                } else {
                    "Play"
                };
                if ui.button(play).clicked() {
                    actions.push(Action::Edit(Command::TogglePlay));
                }
                let rec = if ed.recording().is_some() {
                    "Finish"
                } else {
                    "Record"
                };
                if ui.button(rec).clicked() {
                    actions.push(if ed.recording().is_some() {
                        Action::Edit(Command::Finish)
                    } else {
                        Action::Edit(Command::Record)
                    });
                }
                if ui.button("|<").clicked() {
                    actions.push(Action::Edit(Command::Rewind));
                }
                if ui.button("[ Start").clicked() {
                    actions.push(Action::Edit(Command::SegmentStart));
                }
                if ui.button("End ]").clicked() {
                    actions.push(Action::Edit(Command::SegmentEnd));
                }
                if ui.button("Smooth").clicked() {
                    actions.push(Action::Smooth);
                }
                if ui.button("Undo").clicked() {
                    actions.push(Action::Edit(Command::Undo));
                }
                if ui.button("Save").clicked() {
                    actions.push(Action::Save);
                }
            });
            super::motion_ui::vr_buttons(ui, ed, &mut actions);
            ui.add_space(4.0);
            super::layer_ui::vr_layers(ui, ed, &mut actions);
            ui.add_space(4.0);
            timeline(ui, ed, ds, &mut actions, None, true);
        });
    actions
}

/// egui's modifiers for the editor's.
pub fn egui_modifiers(m: events::Mods) -> egui::Modifiers {
    egui::Modifiers {
        alt: m.alt,
        ctrl: m.ctrl,
        shift: m.shift,
        mac_cmd: false,
        command: m.ctrl,
    }
}

/// egui's copy of an editor input event (pointer in physical pixels, `ppp` pixels per point);
/// keys reach egui only while it edits text.
pub fn egui_events(
    ev: &AppEvent,
    ppp: f32,
    pointer: glam::Vec2,
    wants_keyboard: bool,
    held: events::Mods,
    out: &mut Vec<egui::Event>,
) {
    let pos = egui::pos2(pointer.x / ppp, pointer.y / ppp);
    let mods = egui_modifiers;
    match &ev {
        AppEvent::Key {
            key,
            pressed,
            mods: m,
            text,
        } => {
            if matches!(key.0.as_str(), "shift" | "ctrl" | "alt") {
                out.push(egui::Event::ModifiersChanged(mods(held)));
            }
            let name = match key.0.as_str() {
                k if k.len() == 1 => k.to_ascii_uppercase(),
                "tab" => "Tab".into(),
                "space" => "Space".into(),
                "escape" => "Escape".into(),
                "enter" => "Enter".into(),
                "backspace" => "Backspace".into(),
                "delete" => "Delete".into(),
                "left" => "ArrowLeft".into(),
                "right" => "ArrowRight".into(),
                "up" => "ArrowUp".into(),
                "down" => "ArrowDown".into(),
                "home" => "Home".into(),
                "end" => "End".into(),
                other => other.to_ascii_uppercase(),
            };
            // Keys reach egui only while it edits text (a focused field): the editor's
            // shortcuts (Tab, arrows, letters) must not move egui's focus.
            let to_egui = wants_keyboard && key.0 != "tab";
            if let (true, Some(k)) = (to_egui, egui::Key::from_name(&name)) {
                out.push(egui::Event::Key {
                    key: k,
                    physical_key: Some(k),
                    pressed: *pressed,
                    repeat: false,
                    modifiers: mods(*m),
                });
            }
            if let (true, true, Some(t)) = (to_egui, *pressed, text) {
                out.push(egui::Event::Text(t.clone()));
            }
        }
        AppEvent::MouseMove { x, y } => {
            out.push(egui::Event::PointerMoved(egui::pos2(x / ppp, y / ppp)))
        }
        AppEvent::MouseButton { button, pressed } => out.push(egui::Event::PointerButton {
            pos,
            button: match button {
                Button::Left => egui::PointerButton::Primary,
                Button::Right => egui::PointerButton::Secondary,
                Button::Middle => egui::PointerButton::Middle,
            },
            pressed: *pressed,
            modifiers: mods(held),
        }),
        AppEvent::Scroll { dy } => out.push(egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Line,
            delta: egui::vec2(0.0, *dy),
            phase: egui::TouchPhase::Move,
            modifiers: mods(held),
        }),
        _ => {}
    }
}
