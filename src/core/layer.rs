//! Layers of a take (DESIGN §3.8): a named additive or override pass with a weight, a fade,
//! mute and solo, and one track per effector; the envelope and the one composition step every
//! evaluator shares; flattening into the base ([`flatten`]). Pure data and maths: must not
//! touch files, clocks, threads, GPU or window types.

use std::sync::Arc;

use glam::{DQuat, DVec3};

use super::{Effector, Track, TrackError};

mod flatten;

pub use flatten::{flatten, FLATTEN_TOLERANCE_DEG, FLATTEN_TOLERANCE_M};

/// Default weight of a new layer.
pub const DEFAULT_WEIGHT: f64 = 1.0;
/// Default fade of a new layer, seconds (each end of a layer track's span).
pub const DEFAULT_FADE: f64 = 0.2;

/// How a layer's track combines with the motion below it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LayerMode {
    /// The track holds offsets (`dp` metres, `dq` a rotation) added to the motion below:
    /// `p + k dp`, `slerp(1, dq, k) q`.
    Additive,
    /// The track holds absolute values blended over the motion below: `p + k (pl - p)`,
    /// `slerp(q, ql, k)`.
    Override,
}

impl LayerMode {
    /// The name used on the command line and in files (`additive`, `override`).
    pub fn name(self) -> &'static str {
        match self {
            LayerMode::Additive => "additive",
            LayerMode::Override => "override",
        }
    }

    /// Parses a name as written by [`LayerMode::name`].
    pub fn from_name(name: &str) -> Option<LayerMode> {
        [LayerMode::Additive, LayerMode::Override]
            .into_iter()
            .find(|m| m.name() == name)
    }

    /// One composition step of §3.8: the layer's value `v` at time t (an offset or an absolute
    /// pose, by mode) applied with strength `k` in [0, 1] to the motion below `(p, q)`.
    /// `k = 0` returns `(p, q)` unchanged, bit for bit.
    #[inline(always)]
    pub fn apply(self, (p, q): (DVec3, DQuat), (vp, vq): (DVec3, DQuat), k: f64) -> (DVec3, DQuat) {
        if k.is_nan() || k <= 0.0 {
            return (p, q);
        }
        match self {
            LayerMode::Additive if k >= 1.0 => (p + vp, vq * q),
            LayerMode::Additive => (p + vp * k, scaled(vq, k) * q),
            LayerMode::Override if k >= 1.0 => (vp, vq),
            // slerp(q, ql, k) = q (q⁻¹ ql)^k.
            LayerMode::Override => (p + (vp - p) * k, q * scaled(q.conjugate() * vq, k)),
        }
    }
}

/// `slerp(identity, q, k)` along the shorter arc: the rotation `q` with its angle scaled by
/// `k`, in one `atan2` and one `sin_cos` (series for small angles, [`super::trig`]; the same
/// function as glam's slerp, to rounding).
#[inline(always)]
fn scaled(q: DQuat, k: f64) -> DQuat {
    use super::trig::{atanc_of_square, sinc_cos_of_square, SMALL};
    let q = if q.w < 0.0 { -q } else { q };
    let v = DVec3::new(q.x, q.y, q.z);
    // A small angle (the common case: a layer's offset, a blend between close poses): with
    // r = |v| / w, the half-angle is a = r atan(r)/r and the new vector part v sin(k a) / |v|
    // = v k/w (atan(r)/r) (sin(k a)/(k a)), all from r² and (k a)²: one division, no root.
    let n2 = v.length_squared();
    if q.w > 0.0 && n2 <= (SMALL * SMALL) * (q.w * q.w) && (k * k) <= 1.0 {
        let iw = 1.0 / q.w;
        let r2 = n2 * (iw * iw);
        let atanc = atanc_of_square(r2);
        let (sinc, cos) = sinc_cos_of_square(k * k * r2 * atanc * atanc);
        let a = v * (k * iw * atanc * sinc);
        return DQuat::from_xyzw(a.x, a.y, a.z, cos);
    }
    let len = n2.sqrt();
    if len < 1e-12 {
        return DQuat::IDENTITY.lerp(q, k);
    }
    let (sin, cos) = super::trig::sin_cos(len.atan2(q.w) * k);
    let a = v * (sin / len);
    DQuat::from_xyzw(a.x, a.y, a.z, cos)
}

impl std::fmt::Display for LayerMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a layer edit (or a layer read from a file) is refused. Messages name the layer.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LayerError {
    #[error("a layer needs a name")]
    EmptyName,
    #[error("layer {0:?}: the take already has a layer of that name")]
    DuplicateName(String),
    #[error("layer {layer:?}: weight {weight} is outside [0, 1]")]
    Weight { layer: String, weight: f64 },
    #[error("layer {layer:?}: fade {fade} is not a number of seconds >= 0")]
    Fade { layer: String, fade: f64 },
    #[error("layer {layer:?}: a layer track for {effector} needs a base track for {effector}")]
    NoBaseTrack { layer: String, effector: Effector },
    #[error("no layer {index} (the take has {count})")]
    NoLayer { index: usize, count: usize },
    #[error("layer {layer:?} is {why}: it does not play, so flattening it would change the take")]
    Inactive { layer: String, why: &'static str },
    #[error("flattened {effector} at {t} s: {source}")]
    Flattened {
        effector: Effector,
        t: f64,
        source: TrackError,
    },
}

/// A named pass on top of the base tracks. Fields set directly are used as they are by
/// [`Take`](super::Take)'s checked edits; evaluation clamps the weight to [0, 1] and treats a
/// negative or non-finite fade as 0 (and a non-finite weight as 0), so nothing evaluates to
/// NaN whatever was set.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    /// Unique within a take; how the command line names it.
    pub name: String,
    pub mode: LayerMode,
    /// w in [0, 1] (default 1): the strength at full envelope.
    pub weight: f64,
    /// f >= 0 seconds (default 0.2): the smoothstep fade in and out at each end of every one of
    /// the layer's tracks.
    pub fade: f64,
    pub muted: bool,
    pub solo: bool,
    /// Indexed by [`Effector::index`]; shared (`Arc`) so undo snapshots stay cheap.
    tracks: [Option<Arc<Track>>; 6],
}

impl Layer {
    /// An empty layer: weight 1, fade 0.2 s, neither muted nor solo.
    pub fn new(name: impl Into<String>, mode: LayerMode) -> Layer {
        Layer {
            name: name.into(),
            mode,
            weight: DEFAULT_WEIGHT,
            fade: DEFAULT_FADE,
            muted: false,
            solo: false,
            tracks: Default::default(),
        }
    }

    pub fn track(&self, e: Effector) -> Option<&Track> {
        self.tracks[e.index()].as_deref()
    }

    /// The shared handle of a track (cheap to clone).
    pub fn track_arc(&self, e: Effector) -> Option<&Arc<Track>> {
        self.tracks[e.index()].as_ref()
    }

    /// Sets the layer's track for `e` (offsets for an additive layer, absolute values for an
    /// override). Inside a take, [`Take::set_track_in`](super::Take::set_track_in) also checks
    /// that the base has a track for `e`.
    pub fn set_track(&mut self, e: Effector, t: Track) {
        self.tracks[e.index()] = Some(Arc::new(t));
    }

    pub fn set_track_arc(&mut self, e: Effector, t: Arc<Track>) {
        self.tracks[e.index()] = Some(t);
    }

    pub fn remove_track(&mut self, e: Effector) -> Option<Arc<Track>> {
        self.tracks[e.index()].take()
    }

    /// The effectors with a track in this layer and their tracks, in Tab order.
    pub fn tracks(&self) -> impl Iterator<Item = (Effector, &Track)> {
        Effector::ALL
            .into_iter()
            .filter_map(|e| self.track(e).map(|t| (e, t)))
    }

    pub fn is_empty(&self) -> bool {
        self.tracks.iter().all(Option::is_none)
    }

    /// The weight as evaluation uses it: clamped to [0, 1], 0 when not a number.
    pub fn effective_weight(&self) -> f64 {
        if self.weight.is_nan() {
            0.0
        } else {
            self.weight.clamp(0.0, 1.0)
        }
    }

    /// The fade as evaluation uses it: 0 when negative or not finite.
    pub fn effective_fade(&self) -> f64 {
        if self.fade.is_finite() && self.fade > 0.0 {
            self.fade
        } else {
            0.0
        }
    }

    /// Checks the name, weight and fade (the tracks are valid by construction).
    pub fn check(&self) -> Result<(), LayerError> {
        if self.name.trim().is_empty() {
            return Err(LayerError::EmptyName);
        }
        if !(0.0..=1.0).contains(&self.weight) {
            return Err(LayerError::Weight {
                layer: self.name.clone(),
                weight: self.weight,
            });
        }
        if !(self.fade.is_finite() && self.fade >= 0.0) {
            return Err(LayerError::Fade {
                layer: self.name.clone(),
                fade: self.fade,
            });
        }
        Ok(())
    }

    /// Sets the weight after checking it is in [0, 1].
    pub fn set_weight(&mut self, w: f64) -> Result<(), LayerError> {
        let old = std::mem::replace(&mut self.weight, w);
        self.check().inspect_err(|_| self.weight = old)
    }

    /// Sets the fade after checking it is a number of seconds >= 0.
    pub fn set_fade(&mut self, f: f64) -> Result<(), LayerError> {
        let old = std::mem::replace(&mut self.fade, f);
        self.check().inspect_err(|_| self.fade = old)
    }

    /// The strength k = w · smoothstep(r) of this layer's track for `e` at `t` (§3.8); 0 outside
    /// the track's span and for an effector without a track in this layer. Mute and solo are
    /// the take's business ([`Take::is_active`](super::Take::is_active)).
    pub fn envelope(&self, e: Effector, t: f64) -> f64 {
        self.track(e).map_or(0.0, |track| {
            envelope(track, self.effective_weight(), self.effective_fade(), t)
        })
    }
}

/// The envelope of §3.8 for a track spanning [a, b]: 0 outside; inside,
/// r = min((t - a) / f, (b - t) / f, 1) (r = 1 when f = 0), k = w · r² (3 - 2r).
/// `w` in [0, 1] and `f >= 0` as [`Layer::effective_weight`] / [`Layer::effective_fade`] give.
#[inline(always)]
pub fn envelope(track: &Track, w: f64, f: f64, t: f64) -> f64 {
    let (a, b) = (track.start_time(), track.end_time());
    if !(t >= a && t <= b) {
        return 0.0;
    }
    // Past both fades (the common case), no division.
    if f == 0.0 || (t - a >= f && b - t >= f) {
        return w;
    }
    let r = ((t - a) / f).min((b - t) / f).min(1.0);
    w * r * r * (3.0 - 2.0 * r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::Key;

    fn span(a: f64, b: f64) -> Track {
        Track::new(vec![
            Key::new(a, DVec3::ZERO, DQuat::IDENTITY),
            Key::new(b, DVec3::ZERO, DQuat::IDENTITY),
        ])
        .expect("keys")
    }

    #[test]
    fn envelope_fades_in_and_out_with_smoothstep() {
        let t = span(1.0, 3.0);
        assert_eq!(envelope(&t, 1.0, 0.5, 0.99), 0.0);
        assert_eq!(envelope(&t, 1.0, 0.5, 1.0), 0.0);
        assert_eq!(envelope(&t, 1.0, 0.5, 1.25), 0.5);
        assert_eq!(envelope(&t, 0.5, 0.5, 2.0), 0.5);
        assert_eq!(envelope(&t, 1.0, 0.5, 2.75), 0.5);
        assert_eq!(envelope(&t, 1.0, 0.5, 3.0), 0.0);
        assert_eq!(envelope(&t, 1.0, 0.0, 1.0), 1.0);
        assert_eq!(envelope(&t, 1.0, 0.0, 3.0), 1.0);
        assert_eq!(envelope(&t, 1.0, 0.0, 3.0 + 1e-9), 0.0);
        // A fade longer than half the span never reaches the full weight.
        assert!(envelope(&t, 1.0, 4.0, 2.0) < 0.5);
        assert_eq!(envelope(&t, 1.0, 0.5, f64::NAN), 0.0);
    }

    #[test]
    fn settings_out_of_range_are_refused_and_clamped_when_set_directly() {
        let mut l = Layer::new("a", LayerMode::Additive);
        assert!(l.set_weight(1.5).is_err());
        assert_eq!(l.weight, 1.0);
        assert!(l.set_fade(-0.1).is_err());
        assert!(l.set_fade(f64::INFINITY).is_err());
        assert_eq!(l.fade, DEFAULT_FADE);
        l.weight = f64::NAN;
        l.fade = -3.0;
        assert_eq!((l.effective_weight(), l.effective_fade()), (0.0, 0.0));
        l.weight = 7.0;
        assert_eq!(l.effective_weight(), 1.0);
        assert_eq!(
            Layer::new(" ", LayerMode::Override).check(),
            Err(LayerError::EmptyName)
        );
    }

    #[test]
    fn apply_at_zero_is_the_identity_and_at_one_is_the_full_layer() {
        let below = (DVec3::new(1.0, 2.0, 3.0), DQuat::from_rotation_y(0.3));
        let v = (DVec3::new(0.1, 0.0, -0.2), DQuat::from_rotation_x(0.2));
        for m in [LayerMode::Additive, LayerMode::Override] {
            assert_eq!(m.apply(below, v, 0.0), below);
        }
        let (p, q) = LayerMode::Additive.apply(below, v, 1.0);
        assert_eq!(p, below.0 + v.0);
        assert!(q.angle_between(v.1 * below.1) < 1e-12);
        assert_eq!(LayerMode::Override.apply(below, v, 1.0), v);
        let (p, _) = LayerMode::Override.apply(below, v, 0.5);
        assert!((p - (below.0 + v.0) * 0.5).length() < 1e-12);
    }

    #[test]
    fn partial_rotations_are_glams_slerp() {
        let same = |a: DQuat, b: DQuat| (a - b).length().min((a + b).length()) < 1e-14;
        for i in 0..200 {
            let x = i as f64 * 0.37;
            let q = DQuat::from_euler(glam::EulerRot::YXZ, x.sin() * 3.0, x.cos() * 2.0, x * 0.1);
            let r = DQuat::from_rotation_z(x * 0.7) * DQuat::from_rotation_x(1.0 - x);
            let q = if i % 2 == 0 { q } else { -q };
            let k = (i as f64 * 0.61).fract();
            assert!(same(scaled(q, k), DQuat::IDENTITY.slerp(q, k)), "{i}");
            let (_, o) = LayerMode::Override.apply((DVec3::ZERO, r), (DVec3::ZERO, q), k);
            assert!(same(o, r.slerp(q, k)), "{i}");
        }
        assert_eq!(scaled(DQuat::IDENTITY, 0.3), DQuat::IDENTITY);
        // Small angles (the series' side of `trig::SMALL`, and just past it), either sign.
        for i in 0..400 {
            let angle = 0.45 * (i as f64 / 400.0).powi(3);
            let axis = glam::DVec3::new((i as f64).sin(), 1.0, (i as f64 * 0.3).cos()).normalize();
            let q = DQuat::from_axis_angle(axis, angle);
            let q = if i % 3 == 0 { -q } else { q };
            for k in [0.0, 0.25, 0.5, 0.9, 1.0] {
                assert!(
                    same(scaled(q, k), DQuat::IDENTITY.slerp(q, k)),
                    "{angle} {k}"
                );
            }
        }
    }
}
