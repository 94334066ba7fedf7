//! Flattening (baking) layers into the base tracks (DESIGN §3.8): the composition over the
//! chosen layers becomes the base, those layers are removed. Pure maths on core types; must not
//! touch files, clocks or threads.
//!
//! Per effector, the base keys outside every chosen layer track's span are copied bit for bit;
//! inside the spans, keys are placed at every base and layer key time and at the fade knots and
//! carry the composed value. The result is then checked against the composition at 1/3 and 2/3
//! of every interval whose curve changed (two points catch any cubic error, whatever its
//! symmetry), and a key is inserted wherever it strays by more than [`FLATTEN_TOLERANCE_M`] or
//! [`FLATTEN_TOLERANCE_DEG`], until none does — a tenth of the 1 mm / 0.5° the specification
//! allows anywhere.

use glam::{DQuat, DVec3};

use super::{envelope, LayerError, LayerMode};
use crate::core::track::MIN_KEY_GAP;
use crate::core::{Key, Take, Track, TrackCursor, TrackError};

/// Largest position error accepted at a check point, metres.
pub const FLATTEN_TOLERANCE_M: f64 = 1e-4;
/// Largest rotation error accepted at a check point, degrees.
pub const FLATTEN_TOLERANCE_DEG: f64 = 0.05;
/// Where a layer with no fade starts or ends, the composition jumps; a key this far outside
/// the span (seconds) holds the motion below up to the jump.
const EDGE: f64 = 1e-9;
/// Intervals shorter than this are not checked or split further (seconds). The composition
/// itself can jump (at the ends of a layer without fade, or where a partial slerp's shorter arc
/// changes sides as two rotations pass half a turn apart); such a jump is left inside an
/// interval this short.
const MIN_CHECKED: f64 = 3e-9;
/// Refinement passes at most (each splits every interval still off in three: 0.4 s comes down
/// to `MIN_CHECKED` in 17).
const MAX_PASSES: usize = 40;

/// Flattens the layers `layers` (indices, any order; duplicates ignored) into the base.
///
/// The chosen layers are composed onto the base bottom to top, as if the layers not chosen were
/// absent; the layers not chosen stay, in their order, above the new base. Flattening the
/// bottom-most active layers (all of them, or any run from the bottom) therefore leaves the
/// composition as it was, within 1 mm and 0.5°; with a layer not chosen lying between chosen
/// ones it now acts after them. Refused: an index past the top, and a chosen layer that does
/// not play (muted, or silenced by another layer's solo), since baking it would change the
/// take. When the last solo layers are flattened, the layers their solo was silencing are
/// muted, so that the take plays as before.
pub fn flatten(take: &Take, layers: &[usize]) -> Result<Take, LayerError> {
    let count = take.layers().len();
    let mut chosen = layers.to_vec();
    chosen.sort_unstable();
    chosen.dedup();
    if let Some(&index) = chosen.iter().find(|&&i| i >= count) {
        return Err(LayerError::NoLayer { index, count });
    }
    let solo = take.any_solo();
    for &i in &chosen {
        let l = &take.layers()[i];
        if !take.is_active(i) {
            let why = if l.muted {
                "muted"
            } else {
                "silenced by another layer's solo"
            };
            return Err(LayerError::Inactive {
                layer: l.name.clone(),
                why,
            });
        }
    }
    let mut out = take.clone();
    for (e, base) in take.tracks() {
        let parts: Vec<Part> = chosen
            .iter()
            .filter_map(|&i| Part::of(&take.layers()[i], e))
            .collect();
        if parts.is_empty() {
            continue;
        }
        let track = bake(base, &parts).map_err(|(t, source)| LayerError::Flattened {
            effector: e,
            t,
            source,
        })?;
        out.set_track(e, track);
    }
    for &i in chosen.iter().rev() {
        out.remove_layer(i);
    }
    if solo && !out.any_solo() {
        for i in 0..out.layers().len() {
            if let Some(l) = out.layer_mut(i) {
                l.muted = true;
            }
        }
    }
    Ok(out)
}

/// One chosen layer's track for the effector being flattened.
struct Part<'a> {
    mode: LayerMode,
    weight: f64,
    fade: f64,
    track: &'a Track,
}

impl Part<'_> {
    /// `None` when the layer has no track for `e` or its envelope is 0 everywhere.
    fn of(l: &super::Layer, e: crate::core::Effector) -> Option<Part<'_>> {
        let track = l.track(e)?;
        let (weight, fade) = (l.effective_weight(), l.effective_fade());
        let silent = weight <= 0.0 || (fade > 0.0 && track.start_time() >= track.end_time());
        (!silent).then_some(Part {
            mode: l.mode,
            weight,
            fade,
            track,
        })
    }

    fn span(&self) -> (f64, f64) {
        (self.track.start_time(), self.track.end_time())
    }
}

/// The composition of a base track and the chosen layer tracks, evaluated forward.
struct Composer<'a> {
    base: &'a Track,
    parts: &'a [Part<'a>],
    cursors: Vec<TrackCursor>,
}

impl<'a> Composer<'a> {
    fn new(base: &'a Track, parts: &'a [Part<'a>]) -> Composer<'a> {
        Composer {
            base,
            parts,
            cursors: vec![TrackCursor::default(); parts.len() + 1],
        }
    }

    fn at(&mut self, t: f64) -> (DVec3, DQuat) {
        let (first, rest) = self.cursors.split_at_mut(1);
        let mut pose = first[0].sample(self.base, t);
        for (p, c) in self.parts.iter().zip(rest) {
            let k = envelope(p.track, p.weight, p.fade, t);
            if k > 0.0 {
                pose = p.mode.apply(pose, c.sample(p.track, t), k);
            }
        }
        pose
    }
}

/// The spans of `parts`, merged where they overlap, in time order.
fn merged_spans(parts: &[Part]) -> Vec<(f64, f64)> {
    let mut spans: Vec<(f64, f64)> = parts.iter().map(Part::span).collect();
    spans.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(spans.len());
    for (a, b) in spans {
        match out.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

/// Merges two sorted lists of times, keeping one of equal times.
fn merge_times(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        let t = if j >= b.len() || (i < a.len() && a[i] <= b[j]) {
            i += 1;
            a[i - 1]
        } else {
            j += 1;
            b[j - 1]
        };
        if out.last().is_none_or(|&l| t > l) {
            out.push(t);
        }
    }
    out
}

/// The times inside the spans where the flattened track gets a composed key: every base and
/// layer key time there, each span's ends and fade knots, and just outside the ends of layers
/// without a fade.
fn composed_times(base: &Track, parts: &[Part], spans: &[(f64, f64)]) -> Vec<f64> {
    let inside = |t: f64| spans.iter().any(|&(a, b)| t >= a && t <= b);
    let base_inside: Vec<f64> = base
        .keys()
        .iter()
        .map(|k| k.t)
        .filter(|&t| inside(t))
        .collect();
    let mut extra = Vec::with_capacity(parts.len() * 4);
    for p in parts {
        let (a, b) = p.span();
        extra.extend([a, b]);
        if p.fade > 0.0 {
            extra.extend(
                [a + p.fade, b - p.fade]
                    .into_iter()
                    .filter(|&t| t > a && t < b),
            );
        } else {
            extra.extend([a - EDGE, b + EDGE]);
        }
    }
    extra.sort_by(f64::total_cmp);
    let mut times = merge_times(&base_inside, &extra);
    for p in parts {
        let keys: Vec<f64> = p.track.keys().iter().map(|k| k.t).collect();
        times = merge_times(&times, &keys);
    }
    times
}

/// The flattened track of one effector; on failure, the time of the offending key.
fn bake(base: &Track, parts: &[Part]) -> Result<Track, (f64, TrackError)> {
    let spans = merged_spans(parts);
    let times = composed_times(base, parts, &spans);
    let mut composer = Composer::new(base, parts);
    // Base keys outside every span, copied, merged with the composed keys in time order.
    let outside = |t: f64| !spans.iter().any(|&(a, b)| t >= a && t <= b);
    let mut keys: Vec<Key> = Vec::with_capacity(base.len() + times.len());
    let mut changed: Vec<bool> = Vec::with_capacity(keys.capacity());
    // A composed key closer than MIN_KEY_GAP to the key before it is left out.
    let mut compose = |t: f64, keys: &mut Vec<Key>, changed: &mut Vec<bool>| {
        if keys.last().is_none_or(|l| t - l.t >= MIN_KEY_GAP) {
            let (pos, rot) = composer.at(t);
            keys.push(Key::new(t, pos, rot));
            changed.push(true);
        }
    };
    let mut next = 0;
    for k in base.keys().iter().filter(|k| outside(k.t)) {
        while next < times.len() && times[next] < k.t {
            compose(times[next], &mut keys, &mut changed);
            next += 1;
        }
        // The base key stays; composed keys too close to it go.
        while keys.last().is_some_and(|l| k.t - l.t < MIN_KEY_GAP) {
            keys.pop();
            changed.pop();
        }
        keys.push(*k);
        changed.push(false);
    }
    for &t in &times[next..] {
        compose(t, &mut keys, &mut changed);
    }
    let mut track = build(keys)?;
    for _ in 0..MAX_PASSES {
        let inserts = strays(&track, &changed, base, parts);
        if inserts.is_empty() {
            break;
        }
        let (keys, now_changed) = insert(track.into_keys(), inserts);
        changed = now_changed;
        track = build(keys)?;
    }
    Ok(track)
}

fn build(keys: Vec<Key>) -> Result<Track, (f64, TrackError)> {
    let times: Vec<f64> = keys.iter().map(|k| k.t).collect();
    Track::new(keys).map_err(|e| {
        let t = e.index().and_then(|i| times.get(i)).copied().unwrap_or(0.0);
        (t, e)
    })
}

/// The check points where `track` strays from the composition, with the composed keys to
/// insert there (in time order). Only intervals whose curve depends on a changed key
/// (`changed[i]`: keys `i - 1 ..= i + 2` decide the curve between keys `i` and `i + 1`) are
/// checked.
fn strays(track: &Track, changed: &[bool], base: &Track, parts: &[Part]) -> Vec<Key> {
    let keys = track.keys();
    let n = keys.len();
    let tol_rot = FLATTEN_TOLERANCE_DEG.to_radians();
    let mut composer = Composer::new(base, parts);
    let mut cursor = TrackCursor::default();
    let mut out = Vec::new();
    for i in 0..n.saturating_sub(1) {
        let lo = i.saturating_sub(1);
        let hi = (i + 3).min(n);
        if !changed[lo..hi].iter().any(|&c| c) {
            continue;
        }
        let (t0, t1) = (keys[i].t, keys[i + 1].t);
        let h = t1 - t0;
        if h < MIN_CHECKED {
            continue;
        }
        for s in [1.0 / 3.0, 2.0 / 3.0] {
            let t = t0 + s * h;
            let (p, q) = composer.at(t);
            let (ap, aq) = cursor.sample(track, t);
            if p.distance(ap) > FLATTEN_TOLERANCE_M || q.angle_between(aq) > tol_rot {
                out.push(Key::new(t, p, q));
            }
        }
    }
    out
}

/// `keys` with `inserts` (sorted, at times strictly between existing keys) merged in; the
/// second list marks the inserted keys.
fn insert(keys: Vec<Key>, inserts: Vec<Key>) -> (Vec<Key>, Vec<bool>) {
    let mut out = Vec::with_capacity(keys.len() + inserts.len());
    let mut changed = Vec::with_capacity(out.capacity());
    let mut new = inserts.into_iter().peekable();
    for k in keys {
        while let Some(x) = new.next_if(|x| x.t < k.t) {
            out.push(x);
            changed.push(true);
        }
        // An insert at a key's own time cannot happen (check points lie inside intervals).
        while new.next_if(|x| x.t == k.t).is_some() {}
        out.push(k);
        changed.push(false);
    }
    for x in new {
        out.push(x);
        changed.push(true);
    }
    (out, changed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::layer::Layer;
    use crate::core::Effector;

    fn wave(n: usize, dt: f64, t0: f64, amp: f64) -> Track {
        Track::new(
            (0..n)
                .map(|i| {
                    let t = t0 + i as f64 * dt;
                    Key::new(
                        t,
                        DVec3::new((t * 2.0).sin() * amp, 1.0 + (t * 3.1).cos() * amp, t * 0.1),
                        DQuat::from_rotation_y((t * 1.7).sin()),
                    )
                })
                .collect(),
        )
        .expect("keys")
    }

    #[test]
    fn flattening_everything_reproduces_the_composition_and_keeps_outside_keys() {
        let mut take = Take::new("t");
        take.set_track(Effector::LeftHand, wave(101, 0.1, 0.0, 0.5));
        for (name, mode, t0, fade) in [
            ("add", LayerMode::Additive, 2.0, 0.3),
            ("over", LayerMode::Override, 5.05, 0.0),
        ] {
            let mut l = Layer::new(name, mode);
            l.fade = fade;
            l.weight = 0.8;
            l.set_track(Effector::LeftHand, wave(23, 0.07, t0, 0.2));
            let n = take.layers().len();
            take.insert_layer(n, l).expect("layer");
        }
        let flat = flatten(&take, &[1, 0]).expect("flatten");
        assert!(flat.layers().is_empty());
        for i in 0..4000 {
            let t = -0.5 + i as f64 * 0.003;
            let (p0, q0) = take.sample_effector(Effector::LeftHand, t).expect("before");
            let (p1, q1) = flat.sample_effector(Effector::LeftHand, t).expect("after");
            assert!(p0.distance(p1) < 1e-3, "t {t}: {p0} vs {p1}");
            assert!(q0.angle_between(q1).to_degrees() < 0.5, "t {t}");
        }
        let spans = [(2.0, 2.0 + 22.0 * 0.07), (5.05, 5.05 + 22.0 * 0.07)];
        let before = take.track(Effector::LeftHand).expect("base").keys();
        let after = flat.track(Effector::LeftHand).expect("base").keys();
        for k in before {
            if spans.iter().all(|&(a, b)| k.t < a || k.t > b) {
                assert!(after.contains(k), "key at {} changed", k.t);
            }
        }
    }

    #[test]
    fn a_jump_in_the_composition_is_kept_within_nanoseconds() {
        // Half an override from a still base to a layer turning through half a turn away from
        // it: the shorter arc changes sides, and the composition jumps.
        let mut take = Take::new("t");
        take.set_track(
            Effector::Head,
            Track::new(vec![
                Key::new(0.0, DVec3::ZERO, DQuat::IDENTITY),
                Key::new(2.0, DVec3::ZERO, DQuat::IDENTITY),
            ])
            .expect("base"),
        );
        let mut l = Layer::new("turn", LayerMode::Override);
        l.weight = 0.5;
        l.set_track(
            Effector::Head,
            Track::new(vec![
                Key::new(0.0, DVec3::ZERO, DQuat::from_rotation_y(2.5)),
                Key::new(2.0, DVec3::ZERO, DQuat::from_rotation_y(4.0)),
            ])
            .expect("layer"),
        );
        take.insert_layer(0, l).expect("layer");
        let jump = (std::f64::consts::PI - 2.5) / 1.5 * 2.0;
        let before = take
            .sample_effector(Effector::Head, jump - 1e-6)
            .expect("t")
            .1;
        let after = take
            .sample_effector(Effector::Head, jump + 1e-6)
            .expect("t")
            .1;
        assert!(
            before.angle_between(after).to_degrees() > 80.0,
            "the composition jumps"
        );
        let flat = flatten(&take, &[0]).expect("flatten");
        let keys = flat.track(Effector::Head).expect("head").keys();
        let i = keys.partition_point(|k| k.t <= jump);
        assert!(
            keys[i].t - keys[i - 1].t < 1e-8,
            "{} .. {}",
            keys[i - 1].t,
            keys[i].t
        );
        for j in 0..=2000 {
            let t = jump - 0.01 + j as f64 * 1e-5;
            if (t - jump).abs() < 1e-8 {
                continue;
            }
            let q0 = take.sample_effector(Effector::Head, t).expect("t").1;
            let q1 = flat.sample_effector(Effector::Head, t).expect("t").1;
            assert!(q0.angle_between(q1).to_degrees() < 0.5, "t {t}");
        }
        assert!(keys.len() < 200, "{} keys", keys.len());
    }

    #[test]
    fn inactive_or_missing_layers_are_refused() {
        let mut take = Take::new("t");
        take.set_track(Effector::Head, wave(10, 0.1, 0.0, 0.1));
        let mut l = Layer::new("m", LayerMode::Additive);
        l.muted = true;
        take.insert_layer(0, l).expect("layer");
        assert!(matches!(
            flatten(&take, &[0]),
            Err(LayerError::Inactive { why: "muted", .. })
        ));
        assert!(matches!(
            flatten(&take, &[3]),
            Err(LayerError::NoLayer { index: 3, .. })
        ));
        let mut s = Layer::new("s", LayerMode::Additive);
        s.solo = true;
        take.insert_layer(1, s).expect("layer");
        take.insert_layer(2, Layer::new("quiet", LayerMode::Additive))
            .expect("layer");
        assert!(matches!(
            flatten(&take, &[2]),
            Err(LayerError::Inactive {
                why: "silenced by another layer's solo",
                ..
            })
        ));
        // Flattening the solo layer mutes the layers it was silencing.
        let flat = flatten(&take, &[1]).expect("flatten");
        assert_eq!(flat.layers().len(), 2);
        assert!(flat.layers().iter().all(|l| l.muted));
    }
}
