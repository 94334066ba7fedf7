//! The editor's controls for foot cleanup, cycles and retargeting (DESIGN §3.10–§3.12, §5): the
//! cycle dialog (Y: repeat count, in place), the flatten offer, the loop toggle's label, the
//! side panel's buttons and retarget offer, the VR panel's buttons, and the contact and cycle
//! marks of the dopesheet. Builds widgets and returns [`Action`]s; must not edit the document
//! (the session's commands do) nor hold motion maths.

use egui::{Color32, Pos2, Rect, Stroke};

use super::dopesheet::TimeAxis;
use super::editor::{Action, Editor};
use crate::core::cleanup::FEET;
use crate::editor::Command;

/// Bar under a foot's lane over each contact of the last cleanup (tests look for it).
pub const CONTACT_BAR: Color32 = Color32::from_rgb(70, 210, 110);
/// The cycle range on the ruler, and the wraps between its repetitions.
pub const CYCLE_MARK: Color32 = Color32::from_rgb(90, 200, 255);
/// The retarget offer's note (tests look for it).
pub const OFFER_NOTE: Color32 = Color32::from_rgb(255, 200, 90);
/// Height of a contact bar, points.
const CONTACT_BAR_H: f32 = 3.0;
/// Most repetitions the dialog offers.
pub const MAX_REPEAT: u32 = 1000;

/// What the cycle dialog and the flatten offer ask of the editor.
#[derive(Clone, Debug, PartialEq)]
pub enum MotionAction {
    /// Y: open the cycle dialog (refused without a closed segment).
    OpenCycle,
    /// The dialog's OK: make the cycle.
    CycleOk,
    /// Close the dialog or decline the offer.
    Cancel,
    /// Flatten the layers in the way, then run the command that met them.
    FlattenOk,
}

/// The cycle dialog's fields.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleDialog {
    /// Repetitions N, 1 ..= [`MAX_REPEAT`].
    pub repeat: u32,
    /// Take the root's travel out (a walk on the spot) instead of keeping it per repetition.
    pub in_place: bool,
}

impl Default for CycleDialog {
    fn default() -> Self {
        CycleDialog {
            repeat: 1,
            in_place: false,
        }
    }
}

/// The dialogs open now.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MotionDialogs {
    pub cycle: Option<CycleDialog>,
    /// The layers in the way (names) and the command to run once they are flattened.
    pub offer: Option<(Vec<String>, Command)>,
    /// The dialog's fields as last confirmed, for the next Y.
    last: CycleDialog,
}

impl Editor {
    /// Carries out a [`MotionAction`].
    pub(super) fn motion_action(&mut self, a: MotionAction) {
        match a {
            MotionAction::OpenCycle => {
                if self.recording().is_some() {
                    return self.error("cycle: finish the recording first (F)");
                }
                if self.doc().segment_end.is_none() {
                    return self
                        .error("cycle: set a closed segment first (1 at its start, 2 at its end)");
                }
                self.motion.offer = None;
                self.motion.cycle = Some(self.motion.last);
            }
            MotionAction::CycleOk => {
                if let Some(d) = self.motion.cycle.take() {
                    self.motion.last = d;
                    self.command(Command::MakeCycle {
                        repeat: d.repeat.clamp(1, MAX_REPEAT),
                        in_place: d.in_place,
                        flatten: false,
                    });
                }
            }
            MotionAction::Cancel => {
                self.motion.cycle = None;
                self.motion.offer = None;
            }
            MotionAction::FlattenOk => {
                if let Some((_, then)) = self.motion.offer.take() {
                    self.command(then);
                }
            }
        }
    }

    /// A key pressed while a dialog is open goes to it (true: taken): Enter confirms, Escape
    /// cancels, Up / Down change the cycle's repeat count, I toggles in place; other keys wait.
    pub(super) fn dialog_key(&mut self, key: &str) -> bool {
        if let Some(d) = self.motion.cycle.as_mut() {
            match key {
                "up" => d.repeat = (d.repeat + 1).min(MAX_REPEAT),
                "down" => d.repeat = d.repeat.saturating_sub(1).max(1),
                "i" => d.in_place = !d.in_place,
                "enter" => self.motion_action(MotionAction::CycleOk),
                "escape" => self.motion_action(MotionAction::Cancel),
                _ => {}
            }
            return true;
        }
        if self.motion.offer.is_some() {
            match key {
                "enter" => self.motion_action(MotionAction::FlattenOk),
                "escape" => self.motion_action(MotionAction::Cancel),
                _ => {}
            }
            return true;
        }
        false
    }
}

/// The cycle dialog and the flatten offer, when open.
pub fn dialogs(ctx: &egui::Context, ed: &mut Editor, out: &mut Vec<Action>) {
    let segment = (ed.doc().segment_start.unwrap_or(0.0), ed.doc().segment_end);
    if let Some(d) = ed.motion.cycle.as_mut() {
        egui::Window::new("Make cycle (Y)")
            .collapsible(false)
            .resizable(false)
            .show(ctx, |ui| {
                if let (s, Some(e)) = segment {
                    ui.label(format!("segment {s:.3} s to {e:.3} s"));
                }
                ui.add(
                    egui::DragValue::new(&mut d.repeat)
                        .range(1..=MAX_REPEAT)
                        .prefix("repeat ×"),
                );
                ui.checkbox(&mut d.in_place, "in place (I)");
                ui.horizontal(|ui| {
                    if ui.button("OK (Enter)").clicked() {
                        out.push(Action::Motion(MotionAction::CycleOk));
                    }
                    if ui.button("Cancel (Esc)").clicked() {
                        out.push(Action::Motion(MotionAction::Cancel));
                    }
                });
            });
    }
    if let Some((layers, _)) = &ed.motion.offer {
        egui::Window::new("Layers in the way")
            .collapsible(false)
            .resizable(false)
            .show(ctx, |ui| {
                ui.label(format!(
                    "Flatten layer{} {} into the base first?",
                    if layers.len() > 1 { "s" } else { "" },
                    layers.join(", ")
                ));
                ui.horizontal(|ui| {
                    if ui.button("Flatten and go on (Enter)").clicked() {
                        out.push(Action::Motion(MotionAction::FlattenOk));
                    }
                    if ui.button("Cancel (Esc)").clicked() {
                        out.push(Action::Motion(MotionAction::Cancel));
                    }
                });
            });
    }
}

/// The loop toggle's label beside play.
pub fn loop_label(ed: &Editor) -> &'static str {
    if ed.session.looping() {
        "🔁 Loop: on"
    } else {
        "🔁 Loop: off"
    }
}

/// The side panel's file section: the retarget offer (note and button) while the take
/// remembers another body than the loaded rig's.
pub fn file_section(ui: &mut egui::Ui, ed: &Editor, out: &mut Vec<Action>) {
    if let Some(o) = ed.session.retarget_offer() {
        ui.colored_label(OFFER_NOTE, format!("take {o}"));
        let enabled = ed.recording().is_none();
        if ui
            .add_enabled(enabled, egui::Button::new("Retarget to this rig"))
            .clicked()
        {
            out.push(Action::Edit(Command::Retarget));
        }
    }
}

/// The side panel's motion section: K and Y as buttons.
pub fn side_section(ui: &mut egui::Ui, ed: &Editor, out: &mut Vec<Action>) {
    ui.separator();
    ui.heading("Motion");
    let enabled = ed.recording().is_none();
    ui.horizontal(|ui| {
        if ui
            .add_enabled(enabled, egui::Button::new("Clean feet (K)"))
            .clicked()
        {
            out.push(Action::Edit(Command::CleanFeet { flatten: false }));
        }
        if ui
            .add_enabled(enabled, egui::Button::new("Cycle… (Y)"))
            .clicked()
        {
            out.push(Action::Motion(MotionAction::OpenCycle));
        }
    });
    let n = ed.session.contacts().len();
    if n > 0 {
        ui.label(format!("{n} foot contacts marked"));
    }
    if let Some(c) = ed.session.cycle_range() {
        ui.label(format!(
            "cycle: {:.3} s × {} = {:.3} s",
            c.period,
            c.repeat,
            c.end()
        ));
    }
}

/// The status row's note while the take was acted on another body.
pub fn status_note(ui: &mut egui::Ui, ed: &Editor) {
    if let Some(o) = ed.session.retarget_offer() {
        ui.separator();
        ui.colored_label(
            OFFER_NOTE,
            format!(
                "acted on {}, shown on {}: retarget?",
                o.from.name, o.to.name
            ),
        );
    }
}

/// The VR panel's row: clean feet, a cycle of the segment (once, root motion kept), and the
/// flatten offer's answer while it is open.
pub fn vr_buttons(ui: &mut egui::Ui, ed: &Editor, out: &mut Vec<Action>) {
    ui.horizontal(|ui| {
        if ui.button("Clean feet").clicked() {
            out.push(Action::Edit(Command::CleanFeet { flatten: false }));
        }
        if ui.button("Cycle").clicked() {
            out.push(Action::Edit(Command::MakeCycle {
                repeat: 1,
                in_place: false,
                flatten: false,
            }));
        }
        if ui.button(loop_label(ed)).clicked() {
            out.push(Action::Edit(Command::ToggleLoop));
        }
        if ed.motion.offer.is_some() {
            if ui.button("Flatten first").clicked() {
                out.push(Action::Motion(MotionAction::FlattenOk));
            }
            if ui.button("Cancel").clicked() {
                out.push(Action::Motion(MotionAction::Cancel));
            }
        }
    });
}

/// The dopesheet's marks: a bar under each foot lane over every contact of the last cleanup,
/// and the cycle range along the bottom of the ruler with a tick at each wrap. `lane_rect(i)`
/// is lane `i`'s rectangle; `lanes` the effectors of the lanes in order.
pub fn dopesheet_marks(
    painter: &egui::Painter,
    ed: &Editor,
    axis: &TimeAxis,
    lanes: &[crate::core::Effector],
    lane_rect: &dyn Fn(usize) -> Rect,
    ruler: Rect,
) {
    let right = axis.left + axis.width;
    let span = |a: f64, b: f64| {
        let (x0, x1) = (axis.x_of(a).max(axis.left), axis.x_of(b).min(right));
        (x1 > x0).then_some((x0, x1.max(x0 + 1.0)))
    };
    for c in ed.session.contacts() {
        let Some(i) = lanes.iter().position(|e| *e == c.foot && FEET.contains(e)) else {
            continue;
        };
        let r = lane_rect(i);
        if let Some((x0, x1)) = span(c.start, c.end) {
            painter.rect_filled(
                Rect::from_min_max(
                    Pos2::new(x0, r.bottom() - CONTACT_BAR_H),
                    Pos2::new(x1, r.bottom()),
                ),
                0.0,
                CONTACT_BAR,
            );
        }
    }
    if let Some(c) = ed.session.cycle_range() {
        if let Some((x0, x1)) = span(0.0, c.end()) {
            painter.rect_filled(
                Rect::from_min_max(
                    Pos2::new(x0, ruler.bottom() - 3.0),
                    Pos2::new(x1, ruler.bottom()),
                ),
                0.0,
                CYCLE_MARK,
            );
        }
        for k in 0..=c.repeat.min(MAX_REPEAT) {
            let x = axis.x_of(c.period * f64::from(k));
            if (axis.left..=right).contains(&x) {
                painter.line_segment(
                    [
                        Pos2::new(x, ruler.top() + 2.0),
                        Pos2::new(x, ruler.bottom()),
                    ],
                    Stroke::new(1.5, CYCLE_MARK),
                );
            }
        }
    }
}
