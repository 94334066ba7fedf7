//! The document's layer operations (DESIGN §3.8, §5): a new additive or override layer above
//! the selected one, selection up and down the stack (the base at the bottom), weight, fade,
//! mute, solo, rename, delete and flatten, each one undoable edit. Must not touch: files,
//! windows, the GPU, clocks.

use super::document::{DocError, Document};
use crate::core::layer::{self, Layer, LayerMode};

/// A change of one layer's settings.
#[derive(Clone, Debug, PartialEq)]
pub enum LayerChange {
    Weight(f64),
    Fade(f64),
    Muted(bool),
    Solo(bool),
    Rename(String),
}

impl Document {
    /// The selected layer (`None`: the base), if it exists.
    pub fn layer(&self) -> Option<&Layer> {
        self.target().and_then(|i| self.take().layers().get(i))
    }

    /// The name shown for the selected layer: its name, or `base`.
    pub fn layer_name(&self) -> String {
        self.layer().map_or("base".into(), |l| l.name.clone())
    }

    /// L / Shift+L: a new layer of `mode` just above the selected one (above the base when
    /// none is), selected; returns its name (`layer 1`, `layer 2`… the first free).
    pub fn add_layer(&mut self, mode: LayerMode) -> Result<String, DocError> {
        let layers = self.take().layers();
        let name = (1..)
            .map(|n| format!("layer {n}"))
            .find(|n| layers.iter().all(|l| &l.name != n))
            .unwrap_or_default();
        let at = self.target().map_or(0, |i| i + 1);
        let new = Layer::new(name.clone(), mode);
        self.edit::<DocError>(&format!("new {} layer {name}", mode.name()), |take| {
            take.insert_layer(at, new)?;
            Ok(None)
        })?;
        self.selected_layer = Some(at);
        Ok(name)
    }

    /// `[` / `]`: the layer below or above the selected one (`-1` / `+1`); the base is below
    /// the first layer. Returns the name of the new selection.
    pub fn select_layer_step(&mut self, step: i32) -> String {
        let n = self.take().layers().len() as i64;
        // Base = -1, layers 0..n.
        let now = self.target().map_or(-1, |i| i as i64);
        let next = (now + step as i64).clamp(-1, n - 1);
        self.selected_layer = (next >= 0).then_some(next as usize);
        self.layer_name()
    }

    /// One layer's setting changed as an undoable edit. A weight or fade dragged over many
    /// frames is one undo step.
    pub fn set_layer(&mut self, i: usize, change: LayerChange) -> Result<(), DocError> {
        let name = self.layer_name_at(i)?;
        let label = match &change {
            LayerChange::Weight(_) => format!("weight of {name}"),
            LayerChange::Fade(_) => format!("fade of {name}"),
            LayerChange::Muted(true) => format!("mute {name}"),
            LayerChange::Muted(false) => format!("unmute {name}"),
            LayerChange::Solo(true) => format!("solo {name}"),
            LayerChange::Solo(false) => format!("unsolo {name}"),
            LayerChange::Rename(to) => format!("rename {name} to {to}"),
        };
        let apply = |take: &mut crate::core::Take| -> Result<_, DocError> {
            match &change {
                LayerChange::Rename(to) => take.rename_layer(i, to.clone())?,
                other => {
                    let l = take.layer_mut(i).ok_or(DocError::NoLayer(i))?;
                    match other {
                        LayerChange::Weight(w) => l.set_weight(*w)?,
                        LayerChange::Fade(f) => l.set_fade(*f)?,
                        LayerChange::Muted(m) => l.muted = *m,
                        LayerChange::Solo(s) => l.solo = *s,
                        LayerChange::Rename(_) => {}
                    }
                }
            }
            Ok(None)
        };
        match change {
            LayerChange::Weight(_) | LayerChange::Fade(_) => self.edit_merging(&label, apply),
            _ => self.edit(&label, apply),
        }
    }

    /// The name of layer `i`, or the error that it does not exist.
    fn layer_name_at(&self, i: usize) -> Result<String, DocError> {
        self.take()
            .layers()
            .get(i)
            .map(|l| l.name.clone())
            .ok_or(DocError::NoLayer(i))
    }

    /// Deletes layer `i`; the selection moves to the layer below it (or the base).
    pub fn remove_layer(&mut self, i: usize) -> Result<String, DocError> {
        let name = self.layer_name_at(i)?;
        self.edit::<DocError>(&format!("delete layer {name}"), |take| {
            take.remove_layer(i);
            Ok(None)
        })?;
        if let Some(s) = self.selected_layer {
            if s >= i {
                self.selected_layer = s.checked_sub(1);
            }
        }
        Ok(name)
    }

    /// Ctrl+B: bakes layer `i` into the base (the composition with the layers not chosen
    /// absent, `core::layer::flatten`) and removes it; the selection moves to the base.
    pub fn flatten_layer(&mut self, i: usize) -> Result<String, DocError> {
        let name = self.layer_name_at(i)?;
        let flat = layer::flatten(self.take(), &[i])?;
        self.edit::<DocError>(&format!("flatten {name}"), |take| {
            *take = flat;
            Ok(None)
        })?;
        self.selected_layer = None;
        Ok(name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::demo::{demo_take, RestTargets};
    use crate::core::Effector;

    #[test]
    fn layers_are_added_above_the_selection_edited_and_undone() {
        let mut doc = Document::new(demo_take(&RestTargets::default()));
        assert_eq!(doc.add_layer(LayerMode::Additive).expect("add"), "layer 1");
        assert_eq!(doc.add_layer(LayerMode::Override).expect("add"), "layer 2");
        doc.select_layer_step(-1);
        assert_eq!(doc.layer_name(), "layer 1");
        // A new layer goes just above the selected one.
        assert_eq!(doc.add_layer(LayerMode::Additive).expect("add"), "layer 3");
        let names: Vec<_> = doc.take().layers().iter().map(|l| l.name.clone()).collect();
        assert_eq!(names, ["layer 1", "layer 3", "layer 2"]);
        assert_eq!(doc.target(), Some(1));
        assert_eq!(doc.select_layer_step(-5), "base");
        assert_eq!(doc.select_layer_step(9), "layer 2");
        // A dragged weight is one undo step.
        for w in [0.9, 0.7, 0.5] {
            doc.set_layer(0, LayerChange::Weight(w)).expect("weight");
        }
        assert_eq!(doc.take().layers()[0].weight, 0.5);
        doc.undo().expect("undo");
        assert_eq!(doc.take().layers()[0].weight, 1.0);
        assert!(doc.set_layer(0, LayerChange::Weight(1.5)).is_err());
        assert!(doc
            .set_layer(0, LayerChange::Rename("layer 2".into()))
            .is_err());
        doc.set_layer(0, LayerChange::Muted(true)).expect("mute");
        assert!(doc.take().layers()[0].muted);
        assert_eq!(doc.remove_layer(2).expect("remove"), "layer 2");
        assert_eq!(doc.target(), Some(1));
        doc.undo().expect("undo");
        assert_eq!(doc.take().layers().len(), 3);
    }

    #[test]
    fn flattening_a_layer_bakes_it_and_undo_brings_it_back() {
        let mut doc = Document::new(demo_take(&RestTargets::default()));
        doc.add_layer(LayerMode::Additive).expect("add");
        let e = Effector::LeftHand;
        let offset = crate::core::Track::constant(
            1.0,
            glam::DVec3::new(0.0, 0.1, 0.0),
            glam::DQuat::IDENTITY,
        )
        .expect("track")
        .into_keys();
        let mut keys = offset.clone();
        keys.push(crate::core::Key {
            t: 3.0,
            ..offset[0]
        });
        doc.set_track(e, crate::core::Track::new(keys).expect("track"))
            .expect("layer track");
        let before = doc.take().sample_effector(e, 2.0).expect("composed").0;
        assert!(
            (before
                - doc.take().sample_base(2.0)[e.index()]
                    .expect("base")
                    .0
                    .as_dvec3())
            .y > 0.09
        );
        doc.flatten_layer(0).expect("flatten");
        assert!(doc.take().layers().is_empty() && doc.target().is_none());
        let after = doc.take().sample_effector(e, 2.0).expect("flat").0;
        assert!((after - before).length() < 1e-3);
        doc.undo().expect("undo");
        assert_eq!(doc.take().layers().len(), 1);
    }
}
