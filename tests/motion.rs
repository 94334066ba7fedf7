//! Path drags, foot cleanup and cycles: the drag against a naive drag written here (property
//! tests), then `take drag | cleanup | cycle` through the real binary on a synthetic walk with
//! sliding, sinking feet, and the exports of a cycle (glTF and BVH) closing on the wrap.

mod cli_common;
use cli_common::{ok_line, refused, s, words};

use std::path::{Path, PathBuf};

use airpuppet::core::drag::{self, LiveDrag, Profile};
use airpuppet::core::{Effector, Key, Take, Track};
use airpuppet::io::take_file;
use glam::{DQuat, DVec3};
use proptest::prelude::*;

// ---------- the drag against a naive one ----------

/// DESIGN §3.9 written out key by key, on a copy of the keys.
fn naive_drag(track: &Track, t: f64, d: DVec3, w: f64, profile: Profile) -> (Vec<Key>, usize) {
    let mut keys = track.keys().to_vec();
    let mut nearest: Option<usize> = None;
    for (i, k) in keys.iter().enumerate() {
        let off = (k.t - t).abs();
        if off <= 1e-9 && nearest.is_none_or(|j| off < (keys[j].t - t).abs()) {
            nearest = Some(i);
        }
    }
    let picked = match nearest {
        Some(i) => i,
        None => {
            let (p, q) = track.sample(t);
            let i = keys.iter().filter(|k| k.t < t).count();
            keys.insert(i, Key::new(t, p, q));
            i
        }
    };
    for (i, k) in keys.iter_mut().enumerate() {
        let x = (k.t - t).abs() / w;
        let g = if i == picked {
            1.0
        } else if w > 0.0 && x < 1.0 {
            match profile {
                Profile::Smooth => (1.0 - x * x).powi(2),
                Profile::Linear => 1.0 - x,
                Profile::Constant => 1.0,
            }
        } else {
            continue;
        };
        k.pos += d * g;
    }
    (keys, picked)
}

fn arb_track() -> impl Strategy<Value = Track> {
    prop::collection::vec(
        (
            0.002f64..0.4,
            prop::array::uniform3(-3.0f64..3.0),
            prop::array::uniform3(-1.0f64..1.0),
            -3.0f64..3.0,
        ),
        1..80,
    )
    .prop_map(|v| {
        let mut t = 0.25;
        let keys = v
            .into_iter()
            .enumerate()
            .map(|(i, (gap, p, axis, angle))| {
                if i > 0 {
                    t += gap;
                }
                let axis = DVec3::from(axis).try_normalize().unwrap_or(DVec3::Y);
                Key::new(t, DVec3::from(p), DQuat::from_axis_angle(axis, angle))
            })
            .collect();
        Track::new(keys).unwrap()
    })
}

fn arb_profile() -> impl Strategy<Value = Profile> {
    prop::sample::select(Profile::ALL.to_vec())
}

/// A drag time: on a key, a hair off a key (within the tolerance), or anywhere in the span.
fn time_in(track: &Track, how: u8, pick: f64) -> f64 {
    let keys = track.keys();
    let i = ((pick * keys.len() as f64) as usize).min(keys.len() - 1);
    match how % 3 {
        0 => keys[i].t,
        1 => keys[i].t + 4e-10,
        _ => track.start_time() + pick * (track.end_time() - track.start_time()),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn a_drag_is_the_naive_drag_and_moves_the_picked_point_by_exactly_d(
        track in arb_track(),
        how in 0u8..3,
        pick in 0.0f64..1.0,
        d in prop::array::uniform3(-1.0f64..1.0),
        w in prop_oneof![Just(0.0), 0.0f64..2.0],
        profile in arb_profile(),
    ) {
        let d = DVec3::from(d);
        let t = time_in(&track, how, pick);
        let out = drag::drag(&track, t, d, w, profile).unwrap();
        let (want, picked) = naive_drag(&track, t, d, w, profile);
        prop_assert_eq!(out.len(), want.len());
        let inserted = want.len() > track.len();
        for (i, (got, want)) in out.keys().iter().zip(&want).enumerate() {
            prop_assert_eq!(got.t, want.t, "time of key {}", i);
            prop_assert_eq!(got.rot, want.rot, "rotation of key {}", i);
            prop_assert!((got.pos - want.pos).length() < 1e-12, "key {}: {} vs {}", i, got.pos, want.pos);
            let outside = i != picked && (got.t - t).abs() >= w;
            if outside {
                let orig = track.keys()[if inserted && i > picked { i - 1 } else { i }];
                prop_assert_eq!(*got, orig, "key {} outside the falloff is bit-identical", i);
            }
        }
        let before = if inserted { track.sample(t).0 } else { track.keys()[picked].pos };
        prop_assert_eq!(out.keys()[picked].pos, before + d);
        prop_assert_eq!(out.sample(out.keys()[picked].t).0, before + d);
        // Only the slopes near the moved keys were recomputed, and they are all right.
        prop_assert_eq!(&out, &Track::new(out.keys().to_vec()).unwrap());
    }

    #[test]
    fn a_live_drag_moved_many_times_ends_as_one_drag(
        track in arb_track(),
        pick in 0.0f64..1.0,
        moves in prop::collection::vec(prop::array::uniform3(-0.5f64..0.5), 1..6),
        w in 0.0f64..1.0,
        profile in arb_profile(),
    ) {
        let t = time_in(&track, 2, pick);
        let (live, mut work) = LiveDrag::begin(&track, t, w, profile).unwrap();
        for m in &moves {
            live.apply(&mut work, DVec3::from(*m)).unwrap();
        }
        let last = DVec3::from(*moves.last().unwrap());
        prop_assert_eq!(&work, &drag::drag(&track, t, last, w, profile).unwrap());
        // The span highlighted before the press is the span that moves (plus the new key).
        let highlighted = drag::DragSpan::of(&track, t, w).unwrap();
        let shift = usize::from(live.inserted());
        prop_assert_eq!(live.span(), highlighted.keys.start..highlighted.keys.end + shift);
        let moved: Vec<(usize, DVec3)> = live.moved(last).collect();
        prop_assert!(moved.iter().any(|&(i, _)| i == live.picked()));
        for (i, p) in moved {
            prop_assert_eq!(p, work.keys()[i].pos);
        }
        // Esc: the drag undone leaves the keys as they were.
        let mut restored = work;
        live.restore(&mut restored).unwrap();
        prop_assert_eq!(restored.keys().len(), track.len() + shift);
        let kept: Vec<Key> = restored
            .keys()
            .iter()
            .enumerate()
            .filter(|(i, _)| !(live.inserted() && *i == live.picked()))
            .map(|(_, k)| *k)
            .collect();
        prop_assert_eq!(kept.as_slice(), track.keys());
    }
}

// ---------- the binary ----------

/// [`refused`] of a command line built as owned strings.
fn refused_words(args: &[String], needles: &[&str], out: &Path) {
    let words: Vec<&str> = args.iter().map(String::as_str).collect();
    refused(&words, needles, Some(out));
}

fn saved(dir: &Path, name: &str, take: &Take) -> PathBuf {
    let p = dir.join(name);
    take_file::save(&p, take).unwrap();
    p
}

fn loaded(p: &Path) -> Take {
    take_file::load(p).unwrap()
}

/// A temporary folder holding the [`walk`] of `seconds` around [`plain_rest`] saved as
/// `walk.take.json`: the folder, the walk and its file.
fn walk_file(seconds: f64) -> (tempfile::TempDir, Take, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let take = walk(seconds, plain_rest());
    let input = saved(dir.path(), "walk.take.json", &take);
    (dir, take, input)
}

// ---------- a synthetic walk ----------

/// Stride period (s) of each foot: stance then swing.
const STRIDE: f64 = 1.1;
const STANCE: f64 = 0.6;
const SWING: f64 = STRIDE - STANCE;
/// How fast a planted foot slides forward (m/s) and how deep it sinks (m).
const SLIDE: f64 = 0.03;
const SINK: f64 = 0.005;

/// Minimum-jerk 0 → 1.
fn min_jerk(u: f64) -> f64 {
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

/// A foot at time `t` (phase `offset`), relative to its rest place with the ground at y = 0:
/// planted (sliding at SLIDE, sunk SINK to SINK + 2 mm) then swinging 12 cm high.
fn foot(t: f64, offset: f64) -> (DVec3, DQuat) {
    let c = ((t - offset) / STRIDE).floor();
    let tau = (t - offset) - c * STRIDE;
    let z0 = c * STRIDE;
    if tau < STANCE {
        let y = -SINK - 0.002 * (std::f64::consts::PI * tau / STANCE).sin();
        (DVec3::new(0.0, y, z0 + SLIDE * tau), DQuat::IDENTITY)
    } else {
        let u = (tau - STANCE) / SWING;
        let step = STRIDE - SLIDE * STANCE;
        let lift = (std::f64::consts::PI * u).sin();
        let p = DVec3::new(
            0.0,
            -SINK + 0.12 * lift,
            z0 + SLIDE * STANCE + step * min_jerk(u),
        );
        (p, DQuat::from_rotation_x(0.3 * lift))
    }
}

/// The stance phases of a foot that lie inside `[0, end]`.
fn stances(offset: f64, end: f64) -> Vec<(f64, f64)> {
    (-2..20)
        .map(|c| {
            (
                offset + c as f64 * STRIDE,
                offset + c as f64 * STRIDE + STANCE,
            )
        })
        .filter(|&(a, b)| a >= 0.0 && b <= end)
        .collect()
}

/// A walk at 1 m/s towards +Z, 120 Hz keys for `seconds`, around the given rest places
/// (effector order), with the ground at `rest[foot].y`.
fn walk(seconds: f64, rest: [DVec3; 6]) -> Take {
    let n = (seconds * 120.0).round() as usize;
    let times: Vec<f64> = (0..=n).map(|i| i as f64 / 120.0).collect();
    let w = 2.0 * std::f64::consts::PI / STRIDE;
    let mut take = Take::new("walk");
    for e in Effector::ALL {
        let r = rest[e.index()];
        let keys = times
            .iter()
            .map(|&t| {
                let (p, q) = match e {
                    Effector::LeftFoot => foot(t, 0.0),
                    Effector::RightFoot => foot(t, STRIDE / 2.0),
                    Effector::Root => (
                        DVec3::new(0.02 * (w * t).sin(), 0.01 * (2.0 * w * t).cos(), t),
                        DQuat::from_rotation_y(0.08 * (w * t).sin()),
                    ),
                    Effector::LeftHand | Effector::RightHand => {
                        let side = if e == Effector::LeftHand { 1.0 } else { -1.0 };
                        let swing = side * (w * t).sin();
                        (
                            DVec3::new(0.0, 0.03 * swing.abs(), t + 0.2 * swing),
                            DQuat::from_rotation_x(0.2 * swing),
                        )
                    }
                    Effector::Head => (DVec3::new(0.0, 0.0, t + 0.5), DQuat::IDENTITY),
                };
                Key::new(t, r + p, q)
            })
            .collect();
        take.set_track(e, Track::new(keys).unwrap());
    }
    take
}

/// Rest places for tests that need no rig: feet on the ground at y = 0.
fn plain_rest() -> [DVec3; 6] {
    [
        DVec3::new(0.5, 1.0, 0.0),
        DVec3::new(-0.5, 1.0, 0.0),
        DVec3::new(0.1, 0.0, 0.0),
        DVec3::new(-0.1, 0.0, 0.0),
        DVec3::new(0.0, 1.6, 0.3),
        DVec3::new(0.0, 0.95, 0.0),
    ]
}

/// `foot,start,end` rows printed by `take cleanup`.
fn contacts(csv: &str) -> Vec<(Effector, f64, f64)> {
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("foot,start,end"));
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            let e = Effector::from_name(v[0]).expect("a foot");
            (e, v[1].parse().unwrap(), v[2].parse().unwrap())
        })
        .collect()
}

/// `take cleanup --feet --ground 0 MORE` of the 6 s [`walk_file`]: the walk, the contacts
/// printed and the cleaned take.
fn cleaned_walk(more: &str) -> (Take, Vec<(Effector, f64, f64)>, Take) {
    let (dir, take, input) = walk_file(6.0);
    let out = dir.path().join("clean.take.json");
    let csv = ok_line(&format!(
        "take cleanup {} --feet --ground 0 {more} --out {}",
        s(&input),
        s(&out)
    ));
    (take, contacts(&csv), loaded(&out))
}

#[test]
fn cleanup_pins_sliding_sinking_feet_and_leaves_the_rest_alone() {
    let (take, found, clean) = cleaned_walk("");
    let blend = airpuppet::core::cleanup::DEFAULT_BLEND;

    for (e, offset) in [
        (Effector::LeftFoot, 0.0),
        (Effector::RightFoot, STRIDE / 2.0),
    ] {
        let before = take.track(e).unwrap();
        let after = clean.track(e).unwrap();
        let mine: Vec<(f64, f64)> = found
            .iter()
            .filter(|c| c.0 == e)
            .map(|c| (c.1, c.2))
            .collect();
        // Every stance inside the take is found once, about where it is.
        let plants = stances(offset, 6.0);
        assert!(plants.len() >= 4, "{e}: {plants:?}");
        for (a, b) in &plants {
            let hits: Vec<_> = mine
                .iter()
                .filter(|(s, t)| (s - a).abs() < 0.1 && (t - b).abs() < 0.1)
                .collect();
            assert_eq!(hits.len(), 1, "{e}: stance {a}..{b} in {mine:?}");
        }
        for &(a, b) in &mine {
            // The input slides and sinks here; the output holds still on the ground.
            assert!(
                before.position(b).distance(before.position(a)) > 0.01,
                "{e} {a}..{b}"
            );
            assert!(before.position((a + b) / 2.0).y < -0.004);
            let pin = after.position(a);
            for i in 0..=240 {
                let t = a + (b - a) * i as f64 / 240.0;
                let moved = after.position(t).distance(pin);
                assert!(moved < 1e-3, "{e} at {t}: moved {moved} m inside {a}..{b}");
            }
            assert!(pin.y >= 0.0);
        }
        // No sample below the ground, anywhere.
        for i in 0..=6000 {
            let y = after.position(i as f64 / 1000.0).y;
            assert!(y >= 0.0, "{e} at {} s: y = {y}", i as f64 / 1000.0);
        }
        // Keys away from every contact and its fades are the input's, bit for bit, except those
        // below the ground (the right foot's stance cut short by the take's start): raised.
        let away = |k: &&Key| {
            mine.iter()
                .all(|&(a, b)| k.t < a - blend - 1.0 / 60.0 || k.t > b + blend + 1.0 / 60.0)
        };
        let kept_before: Vec<&Key> = before.keys().iter().filter(away).collect();
        let kept_after: Vec<&Key> = after.keys().iter().filter(away).collect();
        assert!(
            kept_before.len() > 20,
            "{e}: {} keys away",
            kept_before.len()
        );
        assert_eq!(kept_before.len(), kept_after.len(), "{e}");
        for (k0, k1) in kept_before.iter().zip(&kept_after) {
            if k0.pos.y >= 0.0 {
                assert_eq!(k0, k1, "{e}");
            } else {
                let raised = DVec3::new(k0.pos.x, 0.0, k0.pos.z);
                assert_eq!((k1.t, k1.pos, k1.rot), (k0.t, raised, k0.rot), "{e}");
            }
        }
    }
    for e in [
        Effector::LeftHand,
        Effector::RightHand,
        Effector::Head,
        Effector::Root,
    ] {
        assert_eq!(take.track(e), clean.track(e), "{e} is untouched");
    }
}

#[test]
fn cleanup_over_a_range_cleans_only_the_contacts_found_there() {
    let (take, found, clean) = cleaned_walk("--range 2:4");
    assert!(!found.is_empty());
    assert!(
        found.iter().all(|c| c.1 >= 2.0 - 1e-9 && c.2 <= 4.0 + 1e-9),
        "{found:?}"
    );
    for e in [Effector::LeftFoot, Effector::RightFoot] {
        let outside = |t: &Take| -> Vec<Key> {
            let keys = t.track(e).unwrap().keys().iter();
            keys.filter(|k| k.t < 2.0 - 0.2 || k.t > 4.0 + 0.2)
                .copied()
                .collect()
        };
        assert_eq!(
            outside(&take),
            outside(&clean),
            "{e}: keys outside the range and its fades"
        );
    }
}

/// Speed of a track over `[t, t + h]`.
fn velocity(track: &Track, t: f64, h: f64) -> DVec3 {
    (track.position(t + h) - track.position(t)) / h
}

#[test]
fn a_cycle_wraps_continuously_with_the_root_motion_per_repetition() {
    let (dir, take, input) = walk_file(6.0);
    let (start, end, n) = (1.0, 3.1, 3);
    let cycle = format!("take cycle {} --start 1 --end 3.1 --repeat 3", s(&input));
    let out = dir.path().join("cycle.take.json");
    ok_line(&format!("{cycle} --out {}", s(&out)));
    let cyc = loaded(&out);
    let period = end - start;
    assert!(
        (cyc.duration() - n as f64 * period).abs() < 1e-9,
        "{}",
        cyc.duration()
    );
    let root = take.track(Effector::Root).unwrap();
    let travel = root.position(end) - root.position(start);
    let r = DVec3::new(travel.x, 0.0, travel.z);
    let cyc_root = cyc.track(Effector::Root).unwrap();
    for k in 0..n {
        let a = cyc_root.position(k as f64 * period);
        let b = cyc_root.position((k + 1) as f64 * period);
        assert!(
            (b - a - r).length() < 1e-9,
            "repetition {k}: {} vs {r}",
            b - a
        );
    }
    let h = 1.0 / 120.0;
    for (e, track) in cyc.tracks() {
        let acted = take.track(e).unwrap();
        let peak = (0..(period * 120.0) as usize)
            .map(|i| velocity(acted, start + i as f64 * h, h).length())
            .fold(0.0, f64::max);
        for k in 1..n {
            let w = k as f64 * period;
            let jump = track.position(w + 1e-7).distance(track.position(w - 1e-7));
            assert!(jump < 1e-3, "{e} wrap {k}: position jumps {jump} m");
            let dv = (velocity(track, w, h) - velocity(track, w - h, h)).length();
            assert!(
                dv < 0.25 * peak,
                "{e} wrap {k}: velocity jumps {dv} m/s (peak {peak})"
            );
        }
    }
    // Without the blend the feet jump at the wrap: the correction is what closes it.
    let raw = dir.path().join("raw.take.json");
    ok_line(&format!("{cycle} --blend 0 --out {}", s(&raw)));
    let raw = loaded(&raw);
    let lf = raw.track(Effector::LeftFoot).unwrap();
    let before = lf
        .keys()
        .iter()
        .rev()
        .find(|k| k.t < period - 1e-9)
        .unwrap()
        .pos;
    assert!(before.distance(lf.position(period)) > 0.05);
}

#[test]
fn an_in_place_cycle_loops_the_root() {
    let (dir, _, input) = walk_file(6.0);
    let out = dir.path().join("in_place.take.json");
    ok_line(&format!(
        "take cycle {} --start 1 --end 2.9 --repeat 2 --in-place --out {}",
        s(&input),
        s(&out)
    ));
    let cyc = loaded(&out);
    let root = cyc.track(Effector::Root).unwrap();
    let home = root.position(0.0);
    for t in [1.9, 3.8] {
        let p = root.position(t);
        assert!(p.distance(home) < 1e-3, "root at {t}: {p} vs {home}");
    }
    let far = (0..=380)
        .map(|i| root.position(i as f64 * 0.01).distance(home))
        .fold(0.0, f64::max);
    assert!(
        far < 0.1,
        "the root stays in place (strays {far} m; the walk covers 1.9 m)"
    );
    // The feet keep stepping: in place is a treadmill, not a freeze.
    let lf = cyc.track(Effector::LeftFoot).unwrap();
    let reach = (0..=190)
        .map(|i| lf.position(i as f64 * 0.01).z)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), z| {
            (lo.min(z), hi.max(z))
        });
    assert!(reach.1 - reach.0 > 0.5, "{reach:?}");
}

#[test]
fn bad_motion_arguments_are_refused_with_one_line_and_nothing_written() {
    let (dir, _, input) = walk_file(3.0);
    let i = s(&input);
    let out = dir.path().join("never.take.json");
    let o = s(&out);
    let drag = |extra: &[&str]| {
        let mut a = vec![
            "take",
            "drag",
            i,
            "--effector",
            "left_hand",
            "--time",
            "1",
            "--by",
        ];
        a.extend_from_slice(extra);
        a.extend_from_slice(&["--out", o]);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    refused_words(&drag(&["0.1,0,0", "--falloff", "-1"]), &["--falloff"], &out);
    for by in ["0.1,0", "1,2,3,4", "0.1,nan,0", "inf,0,0", "a,b,c", ""] {
        refused_words(&drag(&[by]), &["--by"], &out);
    }
    refused_words(
        &drag(&["0,0,0.1", "--profile", "cubic"]),
        &["--profile", "cubic"],
        &out,
    );
    for (effector, time, needle) in [("left_hand", "7", "--time"), ("tail", "1", "tail")] {
        let line =
            format!("take drag {i} --effector {effector} --time {time} --by 0,0,1 --out {o}");
        refused(&words(&line), &[needle], Some(&out));
    }

    let cycle = |extra: &[&str]| {
        let mut a = vec!["take", "cycle", i];
        a.extend_from_slice(extra);
        a.extend_from_slice(&["--out", o]);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    refused_words(&cycle(&["--start", "2", "--end", "1"]), &["--end"], &out);
    refused_words(
        &cycle(&["--start", "1", "--end", "2", "--repeat", "0"]),
        &["--repeat"],
        &out,
    );
    refused_words(
        &cycle(&["--start", "1", "--end", "9"]),
        &["--end", "outside"],
        &out,
    );
    refused_words(&cycle(&["--start", "-1", "--end", "2"]), &["--start"], &out);
    refused_words(
        &cycle(&["--start", "1", "--end", "2", "--blend", "-0.1"]),
        &["--blend"],
        &out,
    );

    let cleanup = |extra: &[&str]| {
        let mut a = vec!["take", "cleanup", i, "--feet"];
        a.extend_from_slice(extra);
        a.extend_from_slice(&["--out", o]);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    for flag in ["--speed", "--height", "--min-contact", "--blend"] {
        refused_words(&cleanup(&[flag, "-0.01"]), &[flag], &out);
    }
    refused_words(&cleanup(&["--range", "1:9"]), &["--range", "outside"], &out);
    refused_words(&cleanup(&["--range", "5:6"]), &["--range", "outside"], &out);
    refused_words(&cleanup(&["--range", "2:1"]), &["--range"], &out);

    let mut handless = Take::new("hands only");
    handless.set_track(
        Effector::LeftHand,
        walk(1.0, plain_rest())
            .track(Effector::LeftHand)
            .unwrap()
            .clone(),
    );
    let hands = saved(dir.path(), "hands.take.json", &handless);
    refused(
        &["take", "cleanup", s(&hands), "--feet", "--out", o],
        &["--feet", "foot"],
        Some(&out),
    );
}

#[test]
fn a_drag_through_the_binary_moves_the_point_and_nothing_far() {
    let (dir, take, input) = walk_file(3.0);
    let out = dir.path().join("dragged.take.json");
    ok_line(&format!(
        "take drag {} --effector right_hand --time 1.2345 --by 0.1,-0.05,0.02 --falloff 0.3 \
         --profile linear --out {}",
        s(&input),
        s(&out)
    ));
    let dragged = loaded(&out);
    let (before, after) = (
        take.track(Effector::RightHand).unwrap(),
        dragged.track(Effector::RightHand).unwrap(),
    );
    let moved = after.position(1.2345) - before.position(1.2345);
    assert!(
        (moved - DVec3::new(0.1, -0.05, 0.02)).length() < 1e-12,
        "{moved}"
    );
    assert_eq!(
        after.len(),
        before.len() + 1,
        "a key was inserted at 1.2345"
    );
    let far = |k: &&Key| (k.t - 1.2345).abs() >= 0.3;
    let a: Vec<&Key> = before.keys().iter().filter(far).collect();
    let b: Vec<&Key> = after.keys().iter().filter(far).collect();
    assert_eq!(a, b);
    for e in Effector::ALL
        .into_iter()
        .filter(|&e| e != Effector::RightHand)
    {
        assert_eq!(take.track(e), dragged.track(e));
    }
}

// ---------- exports of a cycle ----------

#[test]
fn a_cycle_exports_to_gltf_and_bvh_with_the_last_frame_on_the_wrap() {
    let dir = tempfile::tempdir().unwrap();
    let rig = airpuppet::io::gltf_rig::builtin_rig().expect("built-in rig");
    let rest = rig.rig.rest_targets().map(|(p, _)| p.as_dvec3());
    let take = walk(4.0, rest);
    let input = saved(dir.path(), "walk.take.json", &take);
    // 3 × 1.2 s is 3.5999999999999996 s: still 109 frames at 30 fps, the last on the wrap.
    let cycle = dir.path().join("cycle.take.json");
    ok_line(&format!(
        "take cycle {} --start 0.5 --end 1.7 --repeat 3 --out {}",
        s(&input),
        s(&cycle)
    ));
    let root = take.track(Effector::Root).unwrap();
    let travel = root.position(1.7) - root.position(0.5);
    let total = DVec3::new(travel.x, 0.0, travel.z) * 3.0;
    assert!(total.length() > 3.0, "the walk travels ({total})");

    let export = |format: &str, out: &Path| {
        ok_line(&format!(
            "take export {} --format {format} --fps 30 --out {}",
            s(&cycle),
            s(out)
        ))
    };
    let glb = dir.path().join("cycle.glb");
    export("gltf", &glb);
    let (doc, buffers, _) = gltf::import(&glb).expect("gltf crate loads the export");
    let anim = doc.animations().next().expect("an animation");
    let (mut moved, mut turned) = (0, 0);
    for ch in anim.channels() {
        let reader = ch.reader(|b| Some(&buffers[b.index()]));
        let input: Vec<f32> = reader.read_inputs().expect("inputs").collect();
        assert_eq!(input.len(), 109);
        assert!(
            (input[108] - 3.6).abs() < 1e-5,
            "last frame at {}",
            input[108]
        );
        let node = ch.target().node();
        let name = node.name().unwrap_or("?").to_string();
        match reader.read_outputs().expect("outputs") {
            gltf::animation::util::ReadOutputs::Translations(t) => {
                let v: Vec<glam::Vec3> = t.map(glam::Vec3::from).collect();
                let want = v[0].as_dvec3() + total;
                let err = (v[108].as_dvec3() - want).length();
                assert!(err < 1e-4, "{name}: last {} vs first + R {want}", v[108]);
                moved += 1;
            }
            gltf::animation::util::ReadOutputs::Rotations(r) => {
                let v: Vec<glam::Quat> = r.into_f32().map(glam::Quat::from_array).collect();
                let err = v[0].dot(v[108]).abs();
                assert!(
                    err > 1.0 - 1e-6,
                    "{name}: last rotation {} vs first {}",
                    v[108],
                    v[0]
                );
                turned += 1;
            }
            _ => {}
        }
    }
    assert!(
        moved >= 7 && turned > 10,
        "{moved} translations, {turned} rotations"
    );

    let bvh = dir.path().join("cycle.bvh");
    export("bvh", &bvh);
    let text = std::fs::read_to_string(&bvh).unwrap();
    let motion = text.split("MOTION").nth(1).expect("a MOTION section");
    let mut lines = motion.lines().filter(|l| !l.trim().is_empty());
    assert_eq!(lines.next().map(str::trim), Some("Frames: 109"));
    assert!(lines.next().unwrap().starts_with("Frame Time:"));
    let frames: Vec<Vec<f64>> = lines
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(frames.len(), 109);
    let (first, last) = (&frames[0], &frames[108]);
    // The hips' position channels (centimetres), then Euler angles (degrees) per joint.
    for axis in 0..3 {
        let want = first[axis] + total[axis] * 100.0;
        assert!(
            (last[axis] - want).abs() < 0.01,
            "axis {axis}: {} vs {want}",
            last[axis]
        );
    }
    for (i, (a, b)) in first.iter().zip(last).enumerate().skip(3) {
        let d = (a - b).rem_euclid(360.0);
        assert!(
            d.min(360.0 - d) < 0.01,
            "channel {i}: first {a} vs last {b}"
        );
    }
}

// ---------- layers ----------

/// `take` with one more layer on top, `name`, additive, holding offset keys `offset` every
/// 0.1 s over `[a, b]` for `e`.
fn with_layer(take: &Take, name: &str, e: Effector, (a, b): (f64, f64), offset: DVec3) -> Take {
    use airpuppet::core::layer::{Layer, LayerMode};
    let mut out = take.clone();
    let top = out.layers().len();
    out.insert_layer(top, Layer::new(name, LayerMode::Additive))
        .unwrap();
    let n = ((b - a) * 10.0).round() as usize;
    let keys = (0..=n)
        .map(|i| Key::new(a + i as f64 * 0.1, offset, DQuat::IDENTITY))
        .collect();
    out.set_track_in(Some(top), e, Track::new(keys).unwrap())
        .unwrap();
    out
}

#[test]
fn a_drag_on_an_additive_layer_moves_its_offsets_and_not_the_base() {
    let dir = tempfile::tempdir().unwrap();
    let take = with_layer(
        &walk(3.0, plain_rest()),
        "fix",
        Effector::RightHand,
        (0.5, 2.5),
        DVec3::ZERO,
    );
    let input = saved(dir.path(), "layered.take.json", &take);
    let out = dir.path().join("dragged.take.json");
    let drag = |layer: &str, by: &str| {
        format!(
            "take drag {} --layer {layer} --effector right_hand --time 1.5 --by {by}",
            s(&input)
        )
    };
    ok_line(&format!(
        "{} --falloff 0.3 --out {}",
        drag("fix", "0.1,0,-0.02"),
        s(&out)
    ));
    let dragged = loaded(&out);
    let d = DVec3::new(0.1, 0.0, -0.02);
    let (layer, before) = (
        dragged.track_in(Some(0), Effector::RightHand).unwrap(),
        take.track_in(Some(0), Effector::RightHand).unwrap(),
    );
    assert_eq!(layer.position(1.5), before.position(1.5) + d);
    assert_eq!(
        dragged.track(Effector::RightHand),
        take.track(Effector::RightHand),
        "the base is untouched"
    );
    // Far from the layer's fades the composition moves by the whole displacement.
    let (p0, _) = take.sample_effector(Effector::RightHand, 1.5).unwrap();
    let (p1, _) = dragged.sample_effector(Effector::RightHand, 1.5).unwrap();
    assert!((p1 - p0 - d).length() < 1e-12, "{}", p1 - p0);
    let never = out.with_extension("x");
    let line = format!("{} --out {}", drag("nope", "0.1,0,0"), s(&never));
    refused(&words(&line), &["nope"], Some(&never));
}

#[test]
fn cleanup_and_cycle_refuse_layers_that_play_over_their_tracks_unless_flattened() {
    let dir = tempfile::tempdir().unwrap();
    let walk = walk(3.0, plain_rest());
    let feet = with_layer(
        &walk,
        "lift",
        Effector::LeftFoot,
        (1.0, 2.0),
        DVec3::Y * 0.01,
    );
    let both = with_layer(
        &feet,
        "reach",
        Effector::LeftHand,
        (0.5, 1.5),
        DVec3::Z * 0.05,
    );
    let input = saved(dir.path(), "layered.take.json", &both);
    let i = s(&input);
    let out = dir.path().join("out.take.json");
    let o = s(&out);
    // Cleanup touches the feet: only the layer on a foot is in the way.
    refused(
        &["take", "cleanup", i, "--feet", "--ground", "0", "--out", o],
        &["\"lift\"", "--flatten"],
        Some(&out),
    );
    let err =
        String::from_utf8(cli_common::run(&["take", "cleanup", i, "--feet", "--out", o]).stderr)
            .unwrap();
    assert!(!err.contains("reach"), "{err}");
    // A cycle re-times every track: both layers are.
    refused(
        &[
            "take", "cycle", i, "--start", "0.5", "--end", "2.5", "--out", o,
        ],
        &["\"lift\"", "\"reach\"", "--flatten"],
        Some(&out),
    );
    // A muted layer plays nothing and is not in the way.
    let mut muted = feet.clone();
    muted.layer_mut(0).unwrap().muted = true;
    let quiet = saved(dir.path(), "muted.take.json", &muted);
    ok_line(&format!(
        "take cleanup {} --feet --ground 0 --out {o}",
        s(&quiet)
    ));
    assert_eq!(loaded(&out).layers().len(), 1, "the muted layer is kept");

    // --flatten bakes the layers in the way into the base, then cleans the base.
    let flat = dir.path().join("flat.take.json");
    ok_line(&format!(
        "take cleanup {i} --feet --ground 0 --flatten --out {}",
        s(&flat)
    ));
    let cleaned = loaded(&flat);
    let names: Vec<&str> = cleaned.layers().iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["reach"], "only the layer on a foot was baked");
    let lf = cleaned.track(Effector::LeftFoot).unwrap();
    assert!((0..=3000).all(|k| lf.position(k as f64 / 1000.0).y >= 0.0));
    let cyc = dir.path().join("cyc.take.json");
    ok_line(&format!(
        "take cycle {i} --start 0.5 --end 2.5 --flatten --out {}",
        s(&cyc)
    ));
    let cycled = loaded(&cyc);
    assert!(cycled.layers().is_empty());
    // The baked lift is in the cycle: 1 cm up at 1.5 s of the take, 1.0 s into the loop.
    let (lifted, _) = feet.sample_effector(Effector::LeftFoot, 1.5).unwrap();
    let got = cycled.track(Effector::LeftFoot).unwrap().position(1.0);
    assert!((got - lifted).length() < 1e-3, "{got} vs {lifted}");
}
