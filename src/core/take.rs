//! A take: one validated base track per recorded effector, its layers bottom to top
//! (DESIGN §3.8), and its name; evaluation of the composition, at random times or with a
//! forward cursor. Pure data; files live in `io`.

use std::collections::BTreeMap;
use std::sync::Arc;

use glam::{DQuat, DVec3, Quat, Vec3};

use super::layer::{envelope, Layer, LayerError, LayerMode};
use super::retarget::Body;
use super::{Effector, Track, TrackCursor};

/// The unit of work. Tracks are shared (`Arc`) so that undo snapshots of a take
/// cost only the tracks an edit changed.
///
/// Invariants kept by every method: layer names are unique and not empty, weights are in
/// [0, 1], fades >= 0, and a layer track exists only where the base has a track for the same
/// effector (layers edited through [`Take::layer_mut`] are the caller's to keep so; evaluation
/// never produces NaN whatever they hold).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Take {
    /// Free-form name shown in the editor (the file stem by default).
    pub name: String,
    tracks: BTreeMap<Effector, Arc<Track>>,
    /// The body the take was acted on, when known (`core::retarget`); `None` for takes that do
    /// not say.
    pub body: Option<Body>,
    /// Bottom to top.
    layers: Vec<Layer>,
}

/// Where every effector is at one instant, in scene space (f32, as IK and the GPU
/// take it): `None` for an effector without a track. Indexed by [`Effector::index`].
pub type EffectorTargets = [Option<(Vec3, Quat)>; 6];

fn to_target((p, q): (DVec3, DQuat)) -> (Vec3, Quat) {
    (p.as_vec3(), q.as_quat())
}

impl Take {
    pub fn new(name: impl Into<String>) -> Take {
        Take {
            name: name.into(),
            ..Take::default()
        }
    }

    /// The base track of `e`.
    pub fn track(&self, e: Effector) -> Option<&Track> {
        self.tracks.get(&e).map(|t| &**t)
    }

    /// The shared handle of a base track (cheap to clone).
    pub fn track_arc(&self, e: Effector) -> Option<&Arc<Track>> {
        self.tracks.get(&e)
    }

    pub fn set_track(&mut self, e: Effector, track: Track) {
        self.tracks.insert(e, Arc::new(track));
    }

    pub fn set_track_arc(&mut self, e: Effector, track: Arc<Track>) {
        self.tracks.insert(e, track);
    }

    /// Removes the base track of `e`, and with it every layer's track for `e` (a layer track
    /// needs a base track).
    pub fn remove_track(&mut self, e: Effector) -> Option<Arc<Track>> {
        let old = self.tracks.remove(&e);
        if old.is_some() {
            for l in &mut self.layers {
                l.remove_track(e);
            }
        }
        old
    }

    /// The recorded effectors with their base tracks, in Tab order.
    pub fn tracks(&self) -> impl Iterator<Item = (Effector, &Track)> {
        self.tracks.iter().map(|(e, t)| (*e, &**t))
    }

    /// The effectors with a base track.
    pub fn effectors(&self) -> Vec<Effector> {
        self.tracks.keys().copied().collect()
    }

    /// True when the take has no base track (and so no layer track).
    pub fn is_empty(&self) -> bool {
        self.tracks.is_empty()
    }

    /// The time of the last key of any track, base or layer (0 for an empty take).
    pub fn duration(&self) -> f64 {
        let layer_ends = self
            .layers
            .iter()
            .flat_map(|l| l.tracks().map(|(_, t)| t.end_time()));
        self.tracks
            .values()
            .map(|t| t.end_time())
            .chain(layer_ends)
            .fold(0.0, f64::max)
    }

    // ----- layers -----

    /// The layers, bottom to top.
    pub fn layers(&self) -> &[Layer] {
        &self.layers
    }

    /// A layer to edit in place (name, mode, weight, fade, mute, solo, tracks). The checked
    /// edits are [`Take::rename_layer`], [`Layer::set_weight`], [`Layer::set_fade`] and
    /// [`Take::set_track_in`].
    pub fn layer_mut(&mut self, i: usize) -> Option<&mut Layer> {
        self.layers.get_mut(i)
    }

    /// Inserts `l` at position `at` (0 = just above the base; `layers().len()` = on top).
    /// Refused: an empty or duplicate name, a weight outside [0, 1], a fade < 0, a track for an
    /// effector without a base track, `at` past the top.
    pub fn insert_layer(&mut self, at: usize, l: Layer) -> Result<(), LayerError> {
        if at > self.layers.len() {
            return Err(LayerError::NoLayer {
                index: at,
                count: self.layers.len(),
            });
        }
        l.check()?;
        if self.layer_index(&l.name).is_some() {
            return Err(LayerError::DuplicateName(l.name));
        }
        let orphan = l
            .tracks()
            .map(|(e, _)| e)
            .find(|&e| self.track(e).is_none());
        if let Some(effector) = orphan {
            return Err(LayerError::NoBaseTrack {
                layer: l.name,
                effector,
            });
        }
        self.layers.insert(at, l);
        Ok(())
    }

    /// Removes and returns layer `i`.
    pub fn remove_layer(&mut self, i: usize) -> Option<Layer> {
        (i < self.layers.len()).then(|| self.layers.remove(i))
    }

    /// Renames layer `i`; refused when the name is empty or taken by another layer.
    pub fn rename_layer(&mut self, i: usize, name: impl Into<String>) -> Result<(), LayerError> {
        let name = name.into();
        let count = self.layers.len();
        if name.trim().is_empty() {
            return Err(LayerError::EmptyName);
        }
        if self.layer_index(&name).is_some_and(|j| j != i) {
            return Err(LayerError::DuplicateName(name));
        }
        let l = self
            .layers
            .get_mut(i)
            .ok_or(LayerError::NoLayer { index: i, count })?;
        l.name = name;
        Ok(())
    }

    /// The index of the layer named `name` (exact match).
    pub fn layer_index(&self, name: &str) -> Option<usize> {
        self.layers.iter().position(|l| l.name == name)
    }

    /// The track of `e` in `layer` (`None` = the base).
    pub fn track_in(&self, layer: Option<usize>, e: Effector) -> Option<&Track> {
        self.track_arc_in(layer, e).map(|t| &**t)
    }

    pub fn track_arc_in(&self, layer: Option<usize>, e: Effector) -> Option<&Arc<Track>> {
        match layer {
            None => self.track_arc(e),
            Some(i) => self.layers.get(i)?.track_arc(e),
        }
    }

    /// Sets the track of `e` in `layer` (`None` = the base). A layer track needs a base track
    /// for `e`.
    pub fn set_track_in(
        &mut self,
        layer: Option<usize>,
        e: Effector,
        t: Track,
    ) -> Result<(), LayerError> {
        self.set_track_arc_in(layer, e, Arc::new(t))
    }

    pub fn set_track_arc_in(
        &mut self,
        layer: Option<usize>,
        e: Effector,
        t: Arc<Track>,
    ) -> Result<(), LayerError> {
        let Some(i) = layer else {
            self.set_track_arc(e, t);
            return Ok(());
        };
        let has_base = self.tracks.contains_key(&e);
        let count = self.layers.len();
        let l = self
            .layers
            .get_mut(i)
            .ok_or(LayerError::NoLayer { index: i, count })?;
        if !has_base {
            return Err(LayerError::NoBaseTrack {
                layer: l.name.clone(),
                effector: e,
            });
        }
        l.set_track_arc(e, t);
        Ok(())
    }

    /// Removes the track of `e` from `layer` (`None` = the base, which removes the layer
    /// tracks of `e` too, see [`Take::remove_track`]).
    pub fn remove_track_in(&mut self, layer: Option<usize>, e: Effector) -> Option<Arc<Track>> {
        match layer {
            None => self.remove_track(e),
            Some(i) => self.layers.get_mut(i)?.remove_track(e),
        }
    }

    /// Checks what [`Take::layer_mut`] could have broken: every layer's name, weight and fade,
    /// unique names, and a base track under every layer track. The error names the first
    /// offending layer's index.
    pub fn check_layers(&self) -> Result<(), (usize, LayerError)> {
        for (i, l) in self.layers.iter().enumerate() {
            l.check().map_err(|e| (i, e))?;
            if self.layers[..i].iter().any(|o| o.name == l.name) {
                return Err((i, LayerError::DuplicateName(l.name.clone())));
            }
            if let Some(effector) = l
                .tracks()
                .map(|(e, _)| e)
                .find(|&e| self.track(e).is_none())
            {
                let layer = l.name.clone();
                return Err((i, LayerError::NoBaseTrack { layer, effector }));
            }
        }
        Ok(())
    }

    /// True when any layer is solo.
    pub fn any_solo(&self) -> bool {
        self.layers.iter().any(|l| l.solo)
    }

    /// Whether layer `i` plays: not muted and, when any layer is solo (muted or not), solo
    /// itself. False for a layer that does not exist.
    pub fn is_active(&self, layer: usize) -> bool {
        self.layers
            .get(layer)
            .is_some_and(|l| layer_plays(l, self.any_solo()))
    }

    // ----- evaluation -----

    /// The composition of the base and every active layer at `t` (§3.8), every effector with
    /// a base track: what rendering, IK, playback and export see. O(layers · log n).
    pub fn sample(&self, t: f64) -> EffectorTargets {
        let mut out = [None; 6];
        for &e in self.tracks.keys() {
            out[e.index()] = self.sample_effector(e, t).map(to_target);
        }
        out
    }

    /// The base tracks only at `t`.
    pub fn sample_base(&self, t: f64) -> EffectorTargets {
        let mut out = [None; 6];
        for (e, track) in &self.tracks {
            out[e.index()] = Some(to_target(track.sample(t)));
        }
        out
    }

    /// The composition for one effector at full precision; `None` without a base track.
    pub fn sample_effector(&self, e: Effector, t: f64) -> Option<(DVec3, DQuat)> {
        self.sample_below(e, self.layers.len(), t)
    }

    /// The base and the active layers strictly below `layer` for `e` at `t`: the motion an
    /// additive recording into `layer` adds to. `layer >= layers().len()` gives the whole
    /// composition; `None` without a base track.
    pub fn sample_below(&self, e: Effector, layer: usize, t: f64) -> Option<(DVec3, DQuat)> {
        let base = self.track(e)?.sample(t);
        let solo = self.any_solo();
        Some(
            self.layers
                .iter()
                .take(layer)
                .fold(base, |below, l| match l.track(e) {
                    Some(track) if layer_plays(l, solo) => {
                        let k = envelope(track, l.effective_weight(), l.effective_fade(), t);
                        if k > 0.0 {
                            l.mode.apply(below, track.sample(t), k)
                        } else {
                            below
                        }
                    }
                    _ => below,
                }),
        )
    }
}

fn layer_plays(l: &Layer, any_solo: bool) -> bool {
    !l.muted && (!any_solo || l.solo)
}

/// Forward playback of a whole take's composition: one cursor per (layer, effector) track, so
/// each step costs amortised O(1) per track. Layers added or removed between calls are fine
/// (a cursor that no longer matches its track falls back to a binary search once).
#[derive(Clone, Debug, Default)]
pub struct TakeCursor {
    cursors: [TrackCursor; 6],
    layers: Vec<[TrackCursor; 6]>,
}

impl TakeCursor {
    pub fn new() -> TakeCursor {
        TakeCursor::default()
    }

    /// Same result as [`Take::sample`].
    pub fn sample(&mut self, take: &Take, t: f64) -> EffectorTargets {
        let mut out = [None; 6];
        let solo = take.any_solo();
        for (&e, base) in &take.tracks {
            out[e.index()] = Some(to_target(self.compose(take, e, base, solo, t)));
        }
        out
    }

    /// Same result as [`Take::sample_effector`].
    pub fn sample_effector(&mut self, take: &Take, e: Effector, t: f64) -> Option<(DVec3, DQuat)> {
        let base = take.track(e)?;
        Some(self.compose(take, e, base, take.any_solo(), t))
    }

    fn compose(
        &mut self,
        take: &Take,
        e: Effector,
        base: &Track,
        solo: bool,
        t: f64,
    ) -> (DVec3, DQuat) {
        let i = e.index();
        if take.layers.is_empty() {
            return self.cursors[i].sample(base, t);
        }
        if self.layers.len() < take.layers.len() {
            self.layers.resize(take.layers.len(), Default::default());
        }
        // Each layer's strength on `e` at `t` (0 where it does not play or has no track).
        let strength = |l: &Layer| match l.track(e).filter(|_| layer_plays(l, solo)) {
            Some(track) => envelope(track, l.effective_weight(), l.effective_fade(), t),
            None => 0.0,
        };
        // An override at full strength replaces everything below it: start from the topmost.
        // The strengths found on the way down are those of the layers composed above it.
        const KEPT: usize = 16;
        let mut strengths = [0.0; KEPT];
        let mut above = 0;
        for (j, l) in take.layers.iter().enumerate().rev() {
            let k = strength(l);
            if let Some(s) = strengths.get_mut(j) {
                *s = k;
            }
            if l.mode == LayerMode::Override && k >= 1.0 {
                above = j + 1;
                break;
            }
        }
        let mut pose = match above.checked_sub(1) {
            Some(j) => match take.layers[j].track(e) {
                Some(track) => self.layers[j][i].sample(track, t),
                None => self.cursors[i].sample(base, t),
            },
            None => self.cursors[i].sample(base, t),
        };
        for (j, (l, cursors)) in take
            .layers
            .iter()
            .zip(&mut self.layers)
            .enumerate()
            .skip(above)
        {
            let k = strengths.get(j).copied().unwrap_or_else(|| strength(l));
            if k > 0.0 {
                if let Some(track) = l.track(e) {
                    pose = l.mode.apply(pose, cursors[i].sample(track, t), k);
                }
            }
        }
        pose
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::layer::LayerMode;
    use crate::core::Key;

    fn line(t0: f64, t1: f64, p0: DVec3, p1: DVec3) -> Track {
        Track::new(vec![
            Key::new(t0, p0, DQuat::IDENTITY),
            Key::new(t1, p1, DQuat::IDENTITY),
        ])
        .expect("keys")
    }

    fn take_with_base() -> Take {
        let mut take = Take::new("t");
        take.set_track(
            Effector::LeftHand,
            line(0.0, 4.0, DVec3::ZERO, DVec3::new(4.0, 0.0, 0.0)),
        );
        take
    }

    #[test]
    fn layer_edits_keep_the_invariants() {
        let mut take = take_with_base();
        let mut l = Layer::new("up", LayerMode::Additive);
        l.set_track(Effector::Head, line(0.0, 1.0, DVec3::ZERO, DVec3::Y));
        assert!(matches!(
            take.insert_layer(0, l.clone()),
            Err(LayerError::NoBaseTrack {
                effector: Effector::Head,
                ..
            })
        ));
        l.remove_track(Effector::Head);
        take.insert_layer(0, l.clone()).expect("insert");
        assert_eq!(
            take.insert_layer(1, l.clone()),
            Err(LayerError::DuplicateName("up".into()))
        );
        assert!(take
            .insert_layer(3, Layer::new("x", LayerMode::Additive))
            .is_err());
        take.insert_layer(0, Layer::new("low", LayerMode::Override))
            .expect("insert");
        assert_eq!(take.layer_index("up"), Some(1));
        assert_eq!(
            take.rename_layer(0, "up"),
            Err(LayerError::DuplicateName("up".into()))
        );
        take.rename_layer(0, "low2").expect("rename");
        assert!(take
            .set_track_in(
                Some(1),
                Effector::Root,
                line(0.0, 1.0, DVec3::ZERO, DVec3::Y)
            )
            .is_err());
        take.set_track_in(
            Some(1),
            Effector::LeftHand,
            line(1.0, 2.0, DVec3::Y, DVec3::Y),
        )
        .expect("layer track");
        assert_eq!(take.duration(), 4.0);
        take.set_track_in(
            Some(1),
            Effector::LeftHand,
            line(1.0, 6.0, DVec3::Y, DVec3::Y),
        )
        .expect("layer track");
        assert_eq!(take.duration(), 6.0, "a layer track extends the take");
        take.remove_track(Effector::LeftHand);
        assert!(
            take.layers()[1].is_empty(),
            "layer tracks go with the base track"
        );
        assert_eq!(take.remove_layer(0).map(|l| l.name), Some("low2".into()));
        assert!(take.remove_layer(5).is_none());
    }

    #[test]
    fn mute_and_solo_decide_which_layers_play() {
        let mut take = take_with_base();
        for name in ["a", "b", "c"] {
            let mut l = Layer::new(name, LayerMode::Additive);
            l.fade = 0.0;
            l.set_track(Effector::LeftHand, line(0.0, 4.0, DVec3::Y, DVec3::Y));
            let n = take.layers().len();
            take.insert_layer(n, l).expect("insert");
        }
        let y = |take: &Take| take.sample_effector(Effector::LeftHand, 2.0).map(|p| p.0.y);
        assert_eq!(y(&take), Some(3.0));
        take.layer_mut(1).expect("b").muted = true;
        assert_eq!(y(&take), Some(2.0));
        take.layer_mut(2).expect("c").solo = true;
        assert_eq!(y(&take), Some(1.0));
        assert!(!take.is_active(0) && !take.is_active(1) && take.is_active(2));
        // A muted solo layer still silences the others.
        take.layer_mut(2).expect("c").muted = true;
        assert_eq!(y(&take), Some(0.0));
        assert_eq!(
            take.sample_below(Effector::LeftHand, 0, 2.0).map(|p| p.0.y),
            Some(0.0)
        );
        assert_eq!(take.sample_base(2.0)[0].map(|p| p.0.y), Some(0.0));
        assert_eq!(take.sample_effector(Effector::Head, 2.0), None);
    }

    #[test]
    fn the_cursor_agrees_with_random_access_and_survives_layer_changes() {
        let mut take = take_with_base();
        let mut l = Layer::new("o", LayerMode::Override);
        l.set_track(
            Effector::LeftHand,
            line(1.0, 3.0, DVec3::Z, DVec3::new(0.0, 1.0, 1.0)),
        );
        take.insert_layer(0, l).expect("insert");
        let mut c = TakeCursor::new();
        for i in 0..100 {
            let t = i as f64 * 0.05;
            assert_eq!(c.sample(&take, t), take.sample(t), "t = {t}");
        }
        take.remove_layer(0);
        take.insert_layer(0, Layer::new("empty", LayerMode::Additive))
            .expect("insert");
        for t in [4.0, 0.5, 2.0] {
            assert_eq!(c.sample(&take, t), take.sample(t), "t = {t}");
        }
    }
}
