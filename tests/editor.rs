//! End-to-end tests of the desktop editor: the real binary in a real X11 window (under `Xvfb`,
//! started here when `DISPLAY` is unset; skipped with a notice when neither exists), driven by
//! `--script` with a replay capture as the hand source, checked on the saved takes, the
//! screenshots, the crash journal and the exit codes.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use airpuppet::core::edit::{self, Segment, Smoothing};
use airpuppet::core::{Effector, Take, Track};
use airpuppet::io::take_file;

mod input_common;
mod take_common;
mod window_common;
use input_common::{frame, CapturedHand};
use take_common::right_hand_offsets_of_a_new_additive_layer;
use window_common::{demo, track, Session, Shot, BIN};

/// Hand speed of the capture along x, mm/s.
const SPEED_MM: f64 = 100.0;
/// Scene metres per second of that motion with the default mapping (gain 6).
const SPEED_SCENE: f64 = SPEED_MM * 6.0 / 1000.0;

/// A 120 Hz capture of `secs` seconds: the hand moves along +x at [`SPEED_MM`].
fn write_capture(dir: &Path, secs: f64) -> PathBuf {
    let n = (secs * 120.0) as u64;
    let lines: Vec<String> = (0..n)
        .map(|i| {
            let t = i as f64 / 120.0;
            frame(1_000_000 + (t * 1e6) as u64, -150.0 + SPEED_MM * t)
        })
        .collect();
    let p = dir.join("capture.jsonl");
    std::fs::write(&p, lines.join("\n") + "\n").expect("capture");
    p
}

/// Least-squares slope of x over t, and the largest spread of y and z.
fn line_fit(keys: &[airpuppet::core::Key]) -> (f64, f64) {
    let n = keys.len() as f64;
    let mt = keys.iter().map(|k| k.t).sum::<f64>() / n;
    let mx = keys.iter().map(|k| k.pos.x).sum::<f64>() / n;
    let cov: f64 = keys.iter().map(|k| (k.t - mt) * (k.pos.x - mx)).sum();
    let var: f64 = keys.iter().map(|k| (k.t - mt).powi(2)).sum();
    let spread = |f: fn(&airpuppet::core::Key) -> f64| {
        let lo = keys.iter().map(f).fold(f64::INFINITY, f64::min);
        let hi = keys.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        hi - lo
    };
    (
        cov / var.max(1e-12),
        spread(|k| k.pos.y).max(spread(|k| k.pos.z)),
    )
}

/// A 20 s take with keys every 50 ms on both hands and the head (dense enough for `retime`).
fn dense_take() -> Take {
    let mut take = Take::new("work");
    for (i, e) in [Effector::LeftHand, Effector::RightHand, Effector::Head]
        .into_iter()
        .enumerate()
    {
        let keys = (0..=400)
            .map(|k| {
                let t = k as f64 * 0.05;
                let p = glam::DVec3::new(
                    0.3 * (t * 1.3 + i as f64).sin() + if i == 0 { 0.3 } else { -0.3 },
                    1.0 + 0.2 * (t * 0.7).cos() + 0.3 * i as f64,
                    0.2 * (t * 0.9).sin(),
                );
                airpuppet::core::Key::new(t, p, glam::DQuat::IDENTITY)
            })
            .collect();
        take.set_track(e, Track::new(keys).expect("keys"));
    }
    take
}

/// The `replay:` source of a capture of [`write_capture`] written into the session.
fn sweep_source(s: &Session, secs: f64) -> String {
    input_common::replay(&write_capture(s.dir.path(), secs))
}

/// Runs the editor on `args` (a take to open, or none) with `source` as the hand source and
/// `script`, saving the take on exit to `out.take.json`; returns stderr and the saved take.
fn run_with_source(
    s: &Session,
    display: &str,
    args: &[&str],
    source: &str,
    script: &str,
) -> (String, Take) {
    let out_take = s.path("out.take.json");
    let saving = [
        "--source",
        source,
        "--save-on-exit",
        out_take.to_str().expect("utf-8"),
    ];
    let out = s.run(display, &[args, &saving].concat(), script);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let saved = take_file::load(&out_take).unwrap_or_else(|e| panic!("saved take: {e}\n{stderr}"));
    (stderr, saved)
}

/// [`run_with_source`] in a session of its own, a 12 s capture of [`write_capture`] as the
/// source and no take opened.
fn record_sweep(display: &str, script: &str) -> (String, Take) {
    let s = Session::new();
    run_with_source(&s, display, &[], &sweep_source(&s, 12.0), script)
}

fn same_keys(a: &Track, b: &Track) -> bool {
    a.keys() == b.keys()
}

#[test]
fn records_right_hand_from_a_replay_while_the_others_play() {
    let d = need_display!();
    let script = "0.3 key tab\n0.5 key tab\n1.0 key r\n3.0 key f\n3.3 quit\n";
    let (stderr, saved) = record_sweep(&d, script);
    assert!(stderr.contains("selected right_hand"), "{stderr}");
    assert!(stderr.contains("recorded right_hand"), "{stderr}");
    let base = demo();
    let rh = track(&saved, Effector::RightHand);
    let keys = rh.keys();
    assert!(keys.len() >= 2, "{} keys", keys.len());
    let dur = rh.end_time() - rh.start_time();
    assert!((1.5..=2.5).contains(&dur), "recorded {dur} s in 2 s");
    let (slope, spread) = line_fit(keys);
    assert!(
        (slope - SPEED_SCENE).abs() < 0.12 * SPEED_SCENE,
        "x follows the hand: {slope} m/s, expected {SPEED_SCENE}"
    );
    assert!(spread < 0.01, "y and z stay put: {spread}");
    // It starts where the effector was (the offset is kept), not at the hand.
    let at0 = track(&base, Effector::RightHand).sample(0.0).0;
    assert!(
        (keys[0].pos - at0).length() < 0.03,
        "first key {:?} vs rest {at0:?}",
        keys[0].pos
    );
    for e in Effector::ALL {
        if e != Effector::RightHand {
            assert!(
                same_keys(track(&saved, e), track(&base, e)),
                "{e} unchanged"
            );
        }
    }
}

#[test]
fn segment_rerecord_smoothing_methods_undo_redo() {
    let (d, s) = need_session!();
    let take = s.path("work.take.json");
    let base = dense_take();
    take_file::save(&take, &base).expect("base take");
    let script = "\
0.3 key tab
0.4 key tab
0.5 key shift+right
0.6 key shift+right
0.7 key 1
0.8 key shift+right
0.9 key shift+right
1.0 key 2
1.2 key r
# the recording stops by itself at the segment end (2 s later)
5.0 key shift+S
5.2 key o
5.4 key ctrl+z
5.5 key m
5.6 key o
5.8 key ctrl+z
5.9 key m
6.0 key o
6.2 key ctrl+z
6.4 key ctrl+shift+z
6.7 quit
";
    let open = [take.to_str().expect("utf-8")];
    let (stderr, final_take) = run_with_source(&s, &d, &open, &sweep_source(&s, 14.0), script);
    for m in [
        "segment start 2.000 s",
        "segment end 4.000 s",
        "segment end reached",
        "recorded right_hand",
        "smoothed the last overwrite (blend)",
        "smoothed the last overwrite (retime)",
        "smoothed the last overwrite (retime-local)",
        "undid smooth right_hand",
        "redid smooth right_hand",
    ] {
        assert!(stderr.contains(m), "missing {m:?} in:\n{stderr}");
    }
    assert!(!stderr.contains("error:"), "{stderr}");
    let old = track(&base, Effector::RightHand);
    let over_take = take_file::load(&take).expect("saved after the overwrite");
    let over = track(&over_take, Effector::RightHand);
    let seg = Segment::new(2.0, Some(4.0)).expect("segment");
    // Outside the segment the old keys are kept; inside, the new keys follow the hand.
    let outside = |t: &Track| -> Vec<airpuppet::core::Key> {
        t.keys()
            .iter()
            .filter(|k| !seg.contains(k.t))
            .copied()
            .collect()
    };
    assert_eq!(outside(over), outside(old));
    let inside: Vec<_> = over
        .keys()
        .iter()
        .filter(|k| seg.contains(k.t))
        .copied()
        .collect();
    assert!(inside.len() >= 2);
    assert!(
        (inside[0].t - 2.0).abs() < 1e-9,
        "new keys start at the segment start"
    );
    let (slope, _) = line_fit(&inside);
    assert!((slope - SPEED_SCENE).abs() < 0.12 * SPEED_SCENE, "{slope}");
    // Final state: retime-local applied (undone, then redone) to the overwrite.
    let splice = edit::splice_from_segment(over, seg).expect("splice");
    let expected = edit::smooth(
        over.clone(),
        splice,
        Smoothing::RetimeLocal {
            factor: 10.0,
            window: 0.5,
        },
        old,
    )
    .expect("retime-local");
    let got = track(&final_take, Effector::RightHand);
    assert_eq!(got.len(), expected.len());
    for (a, b) in got.keys().iter().zip(expected.keys()) {
        assert!((a.t - b.t).abs() < 1e-9 && (a.pos - b.pos).length() < 1e-9);
    }
    assert!(!same_keys(got, over), "the smoothing changed the track");
    for e in [Effector::LeftHand, Effector::Head] {
        assert!(same_keys(track(&final_take, e), track(&base, e)), "{e}");
    }
}

#[test]
fn copy_left_hand_paste_mirrored_on_right() {
    let (d, s) = need_session!();
    let script = "0.3 key tab\n0.4 key c\n0.5 key tab\n0.6 key v\n0.9 quit\n";
    let (_, saved) = run_with_source(&s, &d, &[], "mouse", script);
    let l = track(&saved, Effector::LeftHand);
    let r = track(&saved, Effector::RightHand);
    assert_eq!(l.len(), r.len());
    for (a, b) in l.keys().iter().zip(r.keys()) {
        assert_eq!(a.t, b.t);
        assert!((b.pos - glam::DVec3::new(-a.pos.x, a.pos.y, a.pos.z)).length() < 1e-12);
        let q = glam::DQuat::from_xyzw(a.rot.x, -a.rot.y, -a.rot.z, a.rot.w);
        assert!(b.rot.dot(q).abs() > 1.0 - 1e-12);
    }
    assert!(same_keys(l, track(&demo(), Effector::LeftHand)));
}

#[test]
fn screenshot_shows_the_timeline_and_the_trajectory() {
    let (d, s) = need_session!();
    let shot = s.path("shot.png");
    s.run(
        &d,
        &["--source", "mouse"],
        &format!("0.3 key tab\n1.0 screenshot {}\n1.5 quit\n", shot.display()),
    );
    let img = Shot::load(&shot);
    let (w, h) = (img.w, img.h);
    let px = |x: usize, y: usize| img.px(x, y);
    let fill = airpuppet::app::ui::TIMELINE_FILL;
    let panel = (h - 40..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| img.is(x, y, fill))
        .count();
    assert!(
        panel > w * 10,
        "timeline panel colour in the bottom band: {panel} px"
    );
    // The selected path: blue-dominant cyan..magenta, unlike the grid, the figure and the UI.
    let path = (60..h - 80)
        .flat_map(|y| (0..w * 3 / 4).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let [r, g, b] = px(x, y);
            b > 200 && b as i32 > r.min(g) as i32 + 60
        })
        .count();
    assert!(path > 150, "trajectory colour in the 3D area: {path} px");
}

#[test]
fn sigkill_while_recording_loses_at_most_half_a_second() {
    let (d, s) = need_session!();
    let src = sweep_source(&s, 20.0);
    let script = s.path("script.txt");
    std::fs::write(&script, "0.3 key tab\n0.5 key r\n").expect("script");
    let mut child = s
        .command(&d)
        .args(["edit", "--source", &src, "--script"])
        .arg(&script)
        .arg("--exit-after")
        .arg("30")
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    let jdir = s.path("state").join("airpuppet").join("journal");
    let start = Instant::now();
    let began = loop {
        let found = std::fs::read_dir(&jdir)
            .ok()
            .is_some_and(|mut r| r.next().is_some());
        if found {
            break Instant::now();
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "no journal appeared"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    std::thread::sleep(Duration::from_millis(2300));
    let _ = child.kill();
    let killed = Instant::now();
    let _ = child.wait();
    let recording = (killed - began).as_secs_f64();
    let out = s.command(&d).arg("recover").output().expect("recover");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let path = stdout.lines().next().expect("a recovered path");
    assert!(path.ends_with("demo.recovered.take.json"), "{path}");
    let rec = take_file::load(&s.dir.path().join(path)).expect("recovered take");
    let lh = track(&rec, Effector::LeftHand);
    let dur = lh.end_time() - lh.start_time();
    assert!(
        dur >= recording - 0.5,
        "recovered {dur:.3} s of a {recording:.3} s recording"
    );
    assert!(
        std::fs::read_dir(&jdir).expect("dir").next().is_none(),
        "journal removed"
    );
    let (slope, _) = line_fit(lh.keys());
    assert!((slope - SPEED_SCENE).abs() < 0.12 * SPEED_SCENE, "{slope}");
}

#[test]
fn without_a_display_says_so_in_one_line() {
    let s = Session::new();
    let out = Command::new(BIN)
        .current_dir(s.dir.path())
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("no display") && err.contains("airpuppet render"),
        "{err}"
    );
}

#[test]
fn malformed_script_is_bad_input_naming_the_line() {
    let s = Session::new();
    let p = s.path("bad.txt");
    std::fs::write(&p, "0.1 key tab\n\n0.2 key hyper+q\n").expect("script");
    let out = Command::new(BIN)
        .current_dir(s.dir.path())
        .env("DISPLAY", ":9999")
        .args(["edit", "--script"])
        .arg(&p)
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.txt:3:"), "{err}");
}

/// A replayed capture whose hand is lost mid-recording for 0.9 s and comes back 300 mm away
/// under a new id: the saved track holds through the loss and continues without a jump.
#[test]
fn a_hand_lost_mid_recording_holds_and_continues_without_a_jump() {
    let (d, s) = need_session!();
    let (lost, back) = (5.0, 5.9);
    let frames: Vec<(f64, Vec<CapturedHand>)> = input_common::tracker_times(0.0, 12.0)
        .into_iter()
        .map(|t| {
            let hands = if t < lost {
                vec![CapturedHand::right(
                    3,
                    [-150.0 + SPEED_MM * t, 250.0, -10.0],
                )]
            } else if t < back {
                Vec::new()
            } else {
                vec![CapturedHand::right(4, [150.0 + SPEED_MM * t, 250.0, -10.0])]
            };
            (t, hands)
        })
        .collect();
    let cap = s.path("lost.jsonl");
    input_common::write_hands_capture(&cap, &frames);
    let script = "0.3 key tab\n0.5 key tab\n1.0 key r\n8.0 key f\n8.3 quit\n";
    let (stderr, saved) = run_with_source(&s, &d, &[], &input_common::replay(&cap), script);
    assert!(stderr.contains("hand lost"), "{stderr}");
    assert!(stderr.contains("hand back"), "{stderr}");
    let keys = track(&saved, Effector::RightHand).keys();
    // The hold: the longest run of keys at one position.
    let mut best = (0.0, 0usize, 0usize);
    let mut i = 0;
    while i < keys.len() {
        let mut j = i;
        while j + 1 < keys.len() && keys[j + 1].pos == keys[i].pos {
            j += 1;
        }
        if keys[j].t - keys[i].t > best.0 {
            best = (keys[j].t - keys[i].t, i, j);
        }
        i = j + 1;
    }
    let (held, _, end) = best;
    assert!(
        (back - lost - 0.1..back - lost + 0.1).contains(&held),
        "the effector held {held} s for a {} s loss",
        back - lost
    );
    let rh = track(&saved, Effector::RightHand);
    let t_end = keys[end].t;
    let at = |t: f64| rh.sample(t).0;
    assert!(
        (at(t_end + 0.03) - at(t_end)).length() < 0.03,
        "no jump at the return: {} m",
        (at(t_end + 0.03) - at(t_end)).length()
    );
    let moved = at(t_end + 0.5).x - at(t_end).x;
    assert!(
        (moved - 0.5 * SPEED_SCENE).abs() < 0.1 * SPEED_SCENE,
        "continues with the hand: {moved} m in 0.5 s"
    );
}

#[test]
fn recording_into_an_additive_layer_keeps_the_base_and_adds_the_hand_as_offsets() {
    let d = need_display!();
    let script = "0.3 key tab\n0.5 key tab\n0.7 key l\n1.0 key r\n3.0 key f\n3.3 quit\n";
    let (stderr, saved) = record_sweep(&d, script);
    assert!(stderr.contains("new additive layer layer 1"), "{stderr}");
    let base = demo();
    let offsets = right_hand_offsets_of_a_new_additive_layer(&saved, &base);
    let (slope, _) = line_fit(offsets.keys());
    assert!(
        (slope - SPEED_SCENE).abs() < 0.15 * SPEED_SCENE,
        "the offsets follow the hand: {slope} m/s, expected {SPEED_SCENE}"
    );
    // What plays is the base plus the offsets, past the layer's fades.
    let (a, b) = (offsets.start_time(), offsets.end_time());
    let fade = saved.layers()[0].effective_fade();
    let base_rh = track(&base, Effector::RightHand);
    for i in 0..=10 {
        let t = a + fade + (b - a - 2.0 * fade) * i as f64 / 10.0;
        let composed = saved.sample_effector(Effector::RightHand, t).expect("rh").0;
        let want = base_rh.sample(t).0 + offsets.sample(t).0;
        assert!(
            (composed - want).length() < 1e-9,
            "at {t}: {composed:?} != base + offset {want:?}"
        );
    }
}

#[test]
fn layer_keys_mute_select_and_flatten_a_layer_into_the_base() {
    let (d, s) = need_session!();
    // An override layer recorded on the right hand, then muted with H.
    let script =
        "0.3 key tab\n0.5 key tab\n0.7 key shift+l\n1.0 key r\n2.5 key f\n2.7 key h\n3.0 quit\n";
    let (_, layered) = run_with_source(&s, &d, &[], &sweep_source(&s, 12.0), script);
    let first = s.path("out.take.json");
    let first_arg = first.to_str().expect("utf-8");
    let layer = &layered.layers()[0];
    assert_eq!(layer.mode, airpuppet::core::layer::LayerMode::Override);
    assert!(layer.muted, "H muted the selected layer");
    let base = demo();
    let rh = |t: &Take, at: f64| t.sample_effector(Effector::RightHand, at).expect("rh").0;
    let mid = {
        let l = layer.track(Effector::RightHand).expect("recorded");
        (l.start_time() + l.end_time()) / 2.0
    };
    assert!(
        (rh(&layered, mid) - rh(&base, mid)).length() < 1e-12,
        "a muted layer plays nothing"
    );
    // Opened again: ] selects the layer, H unmutes it, Ctrl+B bakes it into the base.
    let second = s.path("second.take.json");
    s.run(
        &d,
        &[first_arg, "--save-on-exit", second.to_str().expect("utf-8")],
        "0.3 key tab\n0.5 key tab\n0.7 key ]\n0.9 key h\n1.1 key ctrl+b\n1.4 quit\n",
    );
    let flat = take_file::load(&second).expect("saved take");
    assert!(flat.layers().is_empty(), "the layer was flattened");
    let mut unmuted = layered.clone();
    unmuted.layer_mut(0).expect("layer").muted = false;
    for i in 0..=20 {
        let t = mid * i as f64 / 10.0;
        assert!(
            (rh(&flat, t) - rh(&unmuted, t)).length() < 0.002,
            "at {t}: the flattened base plays what the layer composed"
        );
    }
    assert!(
        (rh(&flat, mid) - rh(&base, mid)).length() > 0.01,
        "the base now carries the override"
    );
}
