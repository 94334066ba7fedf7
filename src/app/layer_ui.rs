//! The side panel's layer list (DESIGN §3.8, §5): the stack from the top layer down to the
//! base, each with its name, mode, weight slider, fade, mute and solo; the selected one can be
//! renamed, deleted and flattened; buttons for a new additive or override layer. Builds widgets
//! and returns [`Action`]s; must not edit the document itself.

use egui::{Color32, RichText};

use super::editor::{Action, Editor};
use crate::core::layer::LayerMode;
use crate::editor::layers::LayerChange;
use crate::editor::Command;

/// The colour that marks layer `i` in the list and the dopesheet's lanes.
pub fn layer_colour(i: usize) -> Color32 {
    const PALETTE: [Color32; 6] = [
        Color32::from_rgb(110, 190, 255),
        Color32::from_rgb(255, 170, 90),
        Color32::from_rgb(150, 230, 140),
        Color32::from_rgb(230, 130, 220),
        Color32::from_rgb(240, 220, 100),
        Color32::from_rgb(120, 220, 210),
    ];
    PALETTE[i % PALETTE.len()]
}

/// The layer list, for the side panel.
pub fn layers(ui: &mut egui::Ui, ed: &Editor, out: &mut Vec<Action>) {
    let edit = |c: Command| Action::Edit(c);
    ui.heading("Layers");
    ui.horizontal(|ui| {
        if ui.button("+ additive (L)").clicked() {
            out.push(edit(Command::NewLayer(LayerMode::Additive)));
        }
        if ui.button("+ override (Shift+L)").clicked() {
            out.push(edit(Command::NewLayer(LayerMode::Override)));
        }
    });
    let take = ed.take();
    let selected = ed.doc().target();
    for (i, layer) in take.layers().iter().enumerate().rev() {
        let set = |change| edit(Command::SetLayer { index: i, change });
        ui.horizontal(|ui| {
            let mut name = RichText::new(&layer.name).color(layer_colour(i));
            if layer.muted {
                name = name.strikethrough().weak();
            }
            if ui.selectable_label(selected == Some(i), name).clicked() {
                out.push(edit(Command::SelectLayer(Some(i))));
            }
            ui.label(RichText::new(layer.mode.name()).small().weak());
            let mut muted = layer.muted;
            if ui.checkbox(&mut muted, "mute").changed() {
                out.push(set(LayerChange::Muted(muted)));
            }
            let mut solo = layer.solo;
            if ui.checkbox(&mut solo, "solo").changed() {
                out.push(set(LayerChange::Solo(solo)));
            }
        });
        ui.horizontal(|ui| {
            ui.add_space(12.0);
            ui.spacing_mut().slider_width = 80.0;
            let mut weight = layer.weight;
            let slider = egui::Slider::new(&mut weight, 0.0..=1.0).text("weight");
            if ui.add(slider).changed() {
                out.push(set(LayerChange::Weight(weight)));
            }
            let mut fade = layer.fade;
            let drag = egui::DragValue::new(&mut fade)
                .speed(0.01)
                .range(0.0..=10.0)
                .suffix(" s fade");
            if ui.add(drag).changed() {
                out.push(set(LayerChange::Fade(fade)));
            }
        });
        if selected == Some(i) {
            selected_tools(ui, i, &layer.name, out);
        }
    }
    let base = RichText::new("base");
    if ui.selectable_label(selected.is_none(), base).clicked() {
        out.push(edit(Command::SelectLayer(None)));
    }
}

/// Rename, delete and flatten for the selected layer `i`.
fn selected_tools(ui: &mut egui::Ui, i: usize, name: &str, out: &mut Vec<Action>) {
    // The rename field keeps its text across frames, per layer, until applied.
    let id = ui.id().with(("layer-rename", i));
    let mut text = ui
        .data_mut(|d| d.get_temp::<String>(id))
        .unwrap_or_else(|| name.to_string());
    ui.horizontal(|ui| {
        ui.add_space(12.0);
        let field = ui.add(egui::TextEdit::singleline(&mut text).desired_width(80.0));
        let enter = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        let clicked = ui.button("Rename").clicked();
        if (enter || clicked) && !text.trim().is_empty() && text.trim() != name {
            out.push(Action::Edit(Command::SetLayer {
                index: i,
                change: LayerChange::Rename(text.trim().to_string()),
            }));
        }
        if ui.button("Flatten").on_hover_text("Ctrl+B").clicked() {
            out.push(Action::Edit(Command::FlattenLayer));
        }
        if ui
            .button(RichText::new("Delete").color(Color32::from_rgb(255, 120, 120)))
            .clicked()
        {
            out.push(Action::Edit(Command::RemoveLayer(i)));
        }
    });
    ui.data_mut(|d| d.insert_temp(id, text));
}

/// The VR panel's layer row: the selected layer (base at the bottom) stepped with `<` / `>`,
/// mute and flatten for it, and a new additive layer.
pub fn vr_layers(ui: &mut egui::Ui, ed: &Editor, out: &mut Vec<Action>) {
    let edit = |c: Command| Action::Edit(c);
    ui.horizontal(|ui| {
        if ui.button("<").clicked() {
            out.push(edit(Command::LayerStep(-1)));
        }
        let name = ed.doc().layer_name();
        let colour = ed
            .doc()
            .target()
            .map_or(Color32::from_gray(220), layer_colour);
        ui.label(
            RichText::new(format!("layer: {name}"))
                .color(colour)
                .size(18.0),
        );
        if ui.button(">").clicked() {
            out.push(edit(Command::LayerStep(1)));
        }
        if let Some(layer) = ed.doc().layer() {
            let mute = if layer.muted { "Unmute" } else { "Mute" };
            if ui.button(mute).clicked() {
                out.push(edit(Command::ToggleMute));
            }
            if ui.button("Flatten").clicked() {
                out.push(edit(Command::FlattenLayer));
            }
        }
        if ui.button("+ Layer").clicked() {
            out.push(edit(Command::NewLayer(LayerMode::Additive)));
        }
    });
}
