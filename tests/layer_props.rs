//! Property tests of layers (DESIGN §3.8) against a naive composition written here from the
//! specification: random bases and layers (both modes, weights, fades, mute and solo) sampled
//! at random times, by random access and by the forward cursor; and flatten, within 1 mm and
//! 0.5° of the composition everywhere with the base keys outside every span bit-identical.

use airpuppet::core::layer::{flatten, Layer, LayerMode};
use airpuppet::core::take::TakeCursor;
use airpuppet::core::{Effector, Key, Take, Track};
use glam::{DQuat, DVec3, DVec4};
use proptest::prelude::*;

const EFFECTORS: [Effector; 2] = [Effector::LeftHand, Effector::Head];

// ---------- generators ----------

fn arb_quat() -> impl Strategy<Value = DQuat> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("non-degenerate", |(x, y, z, w)| {
            x * x + y * y + z * z + w * w > 0.05
        })
        .prop_map(|(x, y, z, w)| DQuat::from_xyzw(x, y, z, w).normalize())
}

/// 1 to `max` keys from `t0`, gaps 0.02 .. 0.4 s, positions within `amp` m.
fn arb_track(max: usize, amp: f64) -> impl Strategy<Value = Track> {
    (
        -0.5f64..2.0,
        prop::collection::vec(
            (0.02f64..0.4, -amp..amp, -amp..amp, -amp..amp, arb_quat()),
            1..max,
        ),
    )
        .prop_map(|(t0, v)| {
            let mut t = t0;
            let keys = v
                .into_iter()
                .enumerate()
                .map(|(i, (g, x, y, z, q))| {
                    if i > 0 {
                        t += g;
                    }
                    Key::new(t, DVec3::new(x, y, z), q)
                })
                .collect();
            Track::new(keys).unwrap()
        })
}

/// A fade, sometimes exactly 0.
fn arb_fade() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), 0.0f64..0.6]
}

/// A weight, sometimes exactly 0 or 1.
fn arb_weight() -> impl Strategy<Value = f64> {
    prop_oneof![Just(1.0), Just(0.0), 0.0f64..=1.0]
}

fn arb_layer(i: usize) -> impl Strategy<Value = Layer> {
    (
        prop::bool::ANY,
        arb_weight(),
        arb_fade(),
        prop::bool::weighted(0.2),
        prop::bool::weighted(0.15),
        prop::option::of(arb_track(12, 0.3)),
        prop::option::of(arb_track(12, 0.3)),
    )
        .prop_map(move |(add, weight, fade, muted, solo, a, b)| {
            let mode = if add {
                LayerMode::Additive
            } else {
                LayerMode::Override
            };
            let mut l = Layer::new(format!("layer {i}"), mode);
            l.weight = weight;
            l.fade = fade;
            l.muted = muted;
            l.solo = solo;
            for (e, t) in EFFECTORS.into_iter().zip([a, b]) {
                if let Some(t) = t {
                    l.set_track(e, t);
                }
            }
            l
        })
}

fn arb_take(max_layers: usize) -> impl Strategy<Value = Take> {
    (
        arb_track(20, 1.0),
        arb_track(20, 1.0),
        prop::collection::vec(0usize..1, 0..=max_layers),
    )
        .prop_flat_map(|(a, b, n)| {
            let layers: Vec<_> = (0..n.len()).map(arb_layer).collect();
            (Just(a), Just(b), layers)
        })
        .prop_map(|(a, b, layers)| {
            let mut take = Take::new("p");
            take.set_track(EFFECTORS[0], a);
            take.set_track(EFFECTORS[1], b);
            for (i, l) in layers.into_iter().enumerate() {
                take.insert_layer(i, l).unwrap();
            }
            take
        })
}

// ---------- the naive composition, from §3.8 ----------

fn naive_envelope(track: &Track, w: f64, f: f64, t: f64) -> f64 {
    let (a, b) = (track.keys()[0].t, track.keys()[track.len() - 1].t);
    if t < a || t > b {
        return 0.0;
    }
    let r = if f == 0.0 {
        1.0
    } else {
        ((t - a) / f).min((b - t) / f).min(1.0)
    };
    w * r * r * (3.0 - 2.0 * r)
}

/// Base, then each layer below `upto` that plays, bottom up.
fn naive(take: &Take, e: Effector, t: f64, upto: usize) -> (DVec3, DQuat) {
    let (mut p, mut q) = take.track(e).unwrap().sample(t);
    let any_solo = take.layers().iter().any(|l| l.solo);
    for l in take.layers().iter().take(upto) {
        if l.muted || (any_solo && !l.solo) {
            continue;
        }
        let Some(track) = l.track(e) else { continue };
        let k = naive_envelope(track, l.weight, l.fade, t);
        let (vp, vq) = track.sample(t);
        match l.mode {
            LayerMode::Additive => {
                p += k * vp;
                q = DQuat::IDENTITY.slerp(vq, k) * q;
            }
            LayerMode::Override => {
                p += k * (vp - p);
                q = q.slerp(vq, k);
            }
        }
    }
    (p, q)
}

/// Whether a partial override not in `chosen` blends, at `t`, between rotations within 1° of
/// half a turn apart (the motion below it and its own): a slerp's shorter arc is ill-defined
/// there, so a motion below that changed within the flattening's tolerance may take the other
/// side.
fn near_the_antipode(take: &Take, e: Effector, t: f64, chosen: &[usize]) -> bool {
    take.layers().iter().enumerate().any(|(i, l)| {
        let Some(track) = l.track(e) else {
            return false;
        };
        let k = naive_envelope(track, l.weight, l.fade, t);
        let partial = l.mode == LayerMode::Override && k > 0.0 && k < 1.0;
        let below = naive(take, e, t, i).1;
        partial
            && !chosen.contains(&i)
            && below.angle_between(track.sample(t).1).to_degrees() > 179.0
    })
}

/// Positions within 1 nm, rotations within 1e-9 as quaternions (either sign).
fn close(a: (DVec3, DQuat), b: (DVec3, DQuat)) -> bool {
    let (qa, qb) = (DVec4::from(a.1), DVec4::from(b.1));
    a.0.distance(b.0) < 1e-9 && (qa - qb).length().min((qa + qb).length()) < 1e-9
}

/// Times over the take and a little beyond, sorted, plus every key time of every track.
fn probe_times(take: &Take, random: &[f64]) -> Vec<f64> {
    let d = take.duration() + 1.0;
    let mut ts: Vec<f64> = random.iter().map(|u| -1.0 + u * (d + 1.0)).collect();
    for (_, t) in take.tracks() {
        ts.extend(t.keys().iter().map(|k| k.t));
    }
    for l in take.layers() {
        for (_, t) in l.tracks() {
            ts.extend(t.keys().iter().map(|k| k.t));
        }
    }
    ts.sort_by(f64::total_cmp);
    ts
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn composition_matches_the_naive_one(
        take in arb_take(4),
        random in prop::collection::vec(0.0f64..1.0, 40),
        below in 0usize..5,
    ) {
        let mut cursor = TakeCursor::new();
        for t in probe_times(&take, &random) {
            let targets = take.sample(t);
            let forward = cursor.sample(&take, t);
            for e in EFFECTORS {
                let want = naive(&take, e, t, usize::MAX);
                let got = take.sample_effector(e, t).unwrap();
                prop_assert!(close(got, want), "{e} at {t}: {got:?} vs {want:?}");
                let f = cursor.sample_effector(&take, e, t).unwrap();
                prop_assert!(close(f, want), "cursor, {e} at {t}");
                prop_assert_eq!(targets[e.index()], Some((got.0.as_vec3(), got.1.as_quat())));
                prop_assert_eq!(forward[e.index()], targets[e.index()]);
                let b = take.sample_below(e, below, t).unwrap();
                prop_assert!(close(b, naive(&take, e, t, below)), "below {below}, {e} at {t}");
                prop_assert!(got.0.is_finite() && got.1.is_finite());
            }
            let base = take.sample_base(t);
            for e in EFFECTORS {
                let (p, q) = take.track(e).unwrap().sample(t);
                prop_assert_eq!(base[e.index()], Some((p.as_vec3(), q.as_quat())));
            }
        }
    }

    #[test]
    fn flatten_keeps_the_composition_and_the_keys_outside_the_spans(
        take in arb_take(3),
        random in prop::collection::vec(0.0f64..1.0, 300),
        upto in 1usize..4,
    ) {
        // Every layer that plays, or (without solo) those that play among the bottom `upto`:
        // either way the composition stays.
        let active: Vec<usize> = (0..take.layers().len()).filter(|&i| take.is_active(i)).collect();
        let chosen: Vec<usize> = if take.any_solo() {
            active
        } else {
            active.into_iter().filter(|&i| i < upto).collect()
        };
        let flat = flatten(&take, &chosen).unwrap();
        prop_assert_eq!(flat.layers().len(), take.layers().len() - chosen.len());
        let mut times = probe_times(&take, &random);
        let d = take.duration();
        times.extend((0..=2000).map(|i| -0.5 + i as f64 * (d + 1.0) / 2000.0));
        for e in EFFECTORS {
            for &t in &times {
                let (p0, q0) = naive(&take, e, t, usize::MAX);
                let (p1, q1) = flat.sample_effector(e, t).unwrap();
                // Where the composition itself jumps (a layer without fade starting or ending, a
                // partial slerp whose shorter arc changes sides), no curve can follow within a
                // few nanoseconds of the jump.
                let (a, b) = (naive(&take, e, t - 1e-8, usize::MAX), naive(&take, e, t + 1e-8, usize::MAX));
                if a.0.distance(b.0) > 1e-4 || a.1.angle_between(b.1) > 1e-3 {
                    continue;
                }
                // Nor where a partial override left above the flattened layers blends from a
                // rotation all but half a turn from its own: there the shorter arc changes sides
                // for a change of the motion below far smaller than the flattening's tolerance.
                if near_the_antipode(&take, e, t, &chosen) {
                    continue;
                }
                prop_assert!(p0.distance(p1) < 1e-3, "{e} at {t}: {p0} vs {p1}");
                let deg = q0.angle_between(q1).to_degrees();
                prop_assert!(deg < 0.5, "{e} at {t}: {deg}°");
            }
            let spans: Vec<(f64, f64)> = chosen
                .iter()
                .filter_map(|&i| take.layers()[i].track(e))
                .map(|t| (t.keys()[0].t, t.keys()[t.len() - 1].t))
                .collect();
            let after = flat.track(e).unwrap().keys();
            for k in take.track(e).unwrap().keys() {
                if spans.iter().all(|&(a, b)| k.t < a || k.t > b) {
                    prop_assert!(
                        after.iter().any(|x| x.t.to_bits() == k.t.to_bits()
                            && x.pos.to_array().map(f64::to_bits) == k.pos.to_array().map(f64::to_bits)
                            && x.rot.to_array().map(f64::to_bits) == k.rot.to_array().map(f64::to_bits)),
                        "{e}: the key at {} changed", k.t
                    );
                }
            }
        }
    }
}
