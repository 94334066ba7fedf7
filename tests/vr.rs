//! End-to-end tests of `airpuppet vr`: the real binary against the project's headless OpenXR
//! runtime (`tools/xr-headless`, found by the Khronos loader through `XR_RUNTIME_JSON`), with
//! the Vulkan validation layer on. Checked on the summary line, the runtime's record of the
//! session (`session.json`), the eye images it read back, the saved takes and exit codes.
//! Without the OpenXR loader (`libopenxr-loader1`), the runtime tests skip with a notice.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use airpuppet::core::{Effector, Key, Take};
use airpuppet::io::take_file;

mod take_common;
#[macro_use]
mod vr_common;

use take_common::right_hand_offsets_of_a_new_additive_layer;
use vr_common::*;

/// `vr: N frames submitted; states A B C …`
fn parse_summary(stdout: &str) -> (u64, Vec<String>) {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("vr: "))
        .unwrap_or_else(|| panic!("no summary line in {stdout:?}"));
    let frames = line
        .trim_start_matches("vr: ")
        .split_whitespace()
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no frame count in {line:?}"));
    let states = line
        .split("states ")
        .nth(1)
        .map(|s| {
            s.split(';')
                .next()
                .unwrap_or("")
                .split_whitespace()
                .map(str::to_owned)
                .collect()
        })
        .unwrap_or_default();
    (frames, states)
}

struct Png {
    w: u32,
    h: u32,
    rgba: Vec<u8>,
}

fn read_png(p: &Path) -> Png {
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())),
    ));
    let mut reader = decoder.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size().expect("png size")];
    let info = reader.next_frame(&mut buf).expect("png frame");
    assert_eq!(info.color_type, png::ColorType::Rgba, "{}", p.display());
    buf.truncate(info.buffer_size());
    Png {
        w: info.width,
        h: info.height,
        rgba: buf,
    }
}

impl Png {
    fn px(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * self.w + x) * 4) as usize;
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// How many pixels differ from the top-left corner's colour (the sky/background).
    fn not_background(&self) -> usize {
        let bg = self.px(0, 0);
        self.rgba
            .chunks_exact(4)
            .filter(|p| {
                p[..3]
                    .iter()
                    .zip(&bg[..3])
                    .any(|(a, b)| a.abs_diff(*b) > 12)
            })
            .count()
    }
}

#[test]
fn without_a_runtime_vr_says_so_in_one_line_and_exits_1() {
    let dir = tempfile::tempdir().expect("temp dir");
    let start = Instant::now();
    let mut child = Command::new(BIN)
        .arg("vr")
        .env("XR_RUNTIME_JSON", dir.path().join("no-such-runtime.json"))
        .env("HOME", dir.path())
        .env("XDG_CONFIG_HOME", dir.path())
        .env("XDG_CONFIG_DIRS", dir.path())
        .env_remove("XR_LOADER_DEBUG")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    // The specification's bound for giving up without a runtime: it must not wait for one.
    while child.try_wait().expect("wait").is_none() {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "`airpuppet vr` without a runtime was still running after 5 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().expect("output");
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert_eq!(err.lines().count(), 1, "one line expected: {err:?}");
    if loader_present() {
        assert!(err.contains("no OpenXR runtime"), "{err}");
    } else {
        assert!(err.contains("no OpenXR loader"), "{err}");
    }
    assert!(out.stdout.is_empty());
}

#[test]
fn a_session_submits_stereo_frames_and_ends_cleanly_on_exit_after() {
    need_runtime!();
    let h = Headless::new();
    let out = h.run(&["--exit-after", "2"]);
    let (stdout, _) = succeeded(&out);
    let (frames, states) = parse_summary(&stdout);
    assert!(frames >= 5, "only {frames} frames: {stdout}");
    // The whole lifecycle, in order, from the app's side.
    // (An exit request steps down through VISIBLE and SYNCHRONIZED to STOPPING.)
    let expected = [
        "IDLE",
        "READY",
        "SYNCHRONIZED",
        "VISIBLE",
        "FOCUSED",
        "VISIBLE",
        "SYNCHRONIZED",
        "STOPPING",
        "IDLE",
        "EXITING",
    ];
    assert_eq!(states, expected, "{stdout}");
    assert!(stdout.contains("frame CPU time"), "{stdout}");
    h.assert_xr_valid(&out);
    // The runtime's side agrees, and saw nothing against the specification.
    let s = h.session();
    assert_eq!(s["frames_submitted"].as_u64(), Some(frames), "{s}");
    assert_eq!(s["violations"].as_array().map(Vec::len), Some(0), "{s}");
    let projected = s["layers"]["projection"].as_u64().unwrap_or(0);
    assert!(projected > 0 && projected <= frames, "{s}");
    assert!(s["layers"]["quad"].as_u64().unwrap_or(0) > 0, "{s}");
    let seen: Vec<&str> = s["states"]
        .as_array()
        .expect("states")
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    assert_eq!(seen, expected, "{s}");

    // Both eyes show the scene, from two different places.
    let left = read_png(&h.path("dump/view0.png"));
    let right = read_png(&h.path("dump/view1.png"));
    assert_eq!((left.w, left.h), (right.w, right.h));
    for (name, eye) in [("left", &left), ("right", &right)] {
        let n = eye.not_background();
        assert!(
            n > (eye.w * eye.h / 50) as usize,
            "the {name} eye is almost only background ({n} other pixels)"
        );
    }
    // The sky is the editor's background colour, byte for byte as on the desktop (the sRGB
    // eye images get the display-referred values the renderer writes, not a lighter encoding).
    let bg = airpuppet::gpu::scene::BACKGROUND.map(|c| (c * 255.0).round() as i32);
    for eye in [&left, &right] {
        let p = eye.px(0, 0);
        for ch in 0..3 {
            assert!(
                (p[ch] as i32 - bg[ch]).abs() <= 2,
                "sky {p:?}, background {bg:?}"
            );
        }
    }
    let differing = left
        .rgba
        .chunks_exact(4)
        .zip(right.rgba.chunks_exact(4))
        .filter(|(a, b)| a[..3].iter().zip(&b[..3]).any(|(x, y)| x.abs_diff(*y) > 24))
        .count();
    assert!(
        differing > (left.w * left.h / 200) as usize,
        "the eyes are the same image: no parallax ({differing} pixels differ)"
    );
    // The panel was drawn: egui's timeline, not a transparent quad.
    let quad = read_png(&h.path("dump/quad0.png"));
    let opaque = quad.rgba.chunks_exact(4).filter(|p| p[3] > 200).count();
    assert!(
        opaque > (quad.w * quad.h / 2) as usize,
        "{opaque} opaque panel pixels"
    );
}

#[test]
fn the_runtime_ending_the_session_ends_vr_cleanly() {
    need_runtime!();
    let h = Headless::new().set("AIRPUPPET_XR_HEADLESS_EXIT_AFTER_FRAMES", "8");
    let out = h.run(&[]);
    let (stdout, _) = succeeded(&out);
    let frames = ended_cleanly(&stdout);
    assert!(frames >= 8, "{stdout}");
    assert_eq!(h.session()["frames_submitted"].as_u64(), Some(frames));
    h.assert_no_violations();
    h.assert_xr_valid(&out);
}

#[test]
fn a_lost_session_is_one_line_and_exit_1() {
    need_runtime!();
    let h = Headless::new().set("AIRPUPPET_XR_HEADLESS_LOSE_AFTER_FRAMES", "5");
    let out = h.run(&["--exit-after", "20"]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let last = ours(&err).last().copied().unwrap_or("");
    assert!(last.contains("lost"), "{err}");
    assert!(last.contains("LOSS_PENDING"), "{err}");
}

#[test]
fn no_headset_is_one_line_and_exit_1() {
    need_runtime!();
    let h = Headless::new().set("AIRPUPPET_XR_HEADLESS_NO_HMD", "1");
    let out = h.run(&[]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(ours(&err).len(), 1, "{err}");
    assert!(err.contains("no headset"), "{err}");
}

/// The summary's frame count, after asserting that the session stepped down to its end:
/// the states close with STOPPING, IDLE, EXITING.
fn ended_cleanly(stdout: &str) -> u64 {
    let (frames, states) = parse_summary(stdout);
    assert!(
        states.ends_with(&["STOPPING".into(), "IDLE".into(), "EXITING".into()]),
        "{stdout}"
    );
    frames
}

/// From `t0` on: grab the right-hand cube (trigger at +0.5 s), press A (record) at +0.7 s,
/// pull the hand 0.3 m along +X until +1.8 s, press A again (finish) at +2.0 s, let go at
/// +2.3 s. `key(t, dx, trigger, a)` is the motion key at time `t`, `dx` m along +X from the
/// cube, with the trigger at `trigger` and button A down or up.
fn pull(t0: f64, key: impl Fn(f64, f32, f32, bool) -> serde_json::Value) -> Vec<serde_json::Value> {
    [
        (0.0, 0.0, 0.0, false),
        (0.3, 0.0, 0.0, false),
        (0.5, 0.0, 1.0, false),
        (0.7, 0.0, 1.0, true),
        (0.8, 0.0, 1.0, false),
        (1.8, 0.3, 1.0, false),
        (2.0, 0.3, 1.0, true),
        (2.1, 0.3, 1.0, false),
        (2.3, 0.3, 0.0, false),
    ]
    .into_iter()
    .map(|(t, dx, trigger, a)| key(t0 + t, dx, trigger, a))
    .collect()
}

/// The pull from t = 0, the right controller at the demo take's right hand (no rotation).
fn grab_and_record_motion() -> Vec<serde_json::Value> {
    let [x, y, z] = right_hand_in_stage();
    pull(
        0.0,
        |t, dx, trigger, a| serde_json::json!({"t": t, "pos": [x + dx, y, z], "trigger": trigger, "a": a}),
    )
}

/// How far the keys reach along +X beyond the first one, metres.
fn reach_x(keys: &[Key]) -> f64 {
    keys.iter().map(|k| k.pos.x).fold(f64::MIN, f64::max) - keys[0].pos.x
}

fn assert_recorded_pull(h: &Headless, run: &Saved) {
    let stderr = &run.stderr;
    assert!(stderr.contains("grabbed right_hand"), "{stderr}");
    assert!(stderr.contains("recorded right_hand"), "{stderr}");
    let track = run
        .take
        .track(Effector::RightHand)
        .expect("right-hand track");
    let reach = reach_x(track.keys());
    assert!(
        (0.2..0.4).contains(&reach),
        "the recorded hand moved {reach} m along x, expected about 0.3"
    );
    h.assert_no_violations();
    h.assert_xr_valid(&run.out);
}

/// Runs the grab-and-record motion with hand tracking on or off (Touch controllers' buttons
/// either way) and checks the saved take.
fn grab_and_record(hand_tracking: bool) -> Headless {
    let h = Headless::new().with_right_motion(hand_tracking, grab_and_record_motion());
    let run = h.run_saving(&["--exit-after", "3"]);
    assert_recorded_pull(&h, &run);
    h
}

#[test]
fn controllers_grab_and_record_through_the_editor_pipeline() {
    need_runtime!();
    let h = grab_and_record(false);
    assert_eq!(
        h.session()["profile"].as_str(),
        Some("/interaction_profiles/oculus/touch_controller")
    );
    assert_eq!(h.session()["hand_tracking"].as_bool(), Some(false));
}

#[test]
fn tracked_hands_pinch_grab_and_record() {
    need_runtime!();
    let h = grab_and_record(true);
    assert_eq!(h.session()["hand_tracking"].as_bool(), Some(true));
}

/// A session with the mirror window on `DISPLAY`; none (after a notice: the test then skips)
/// without one.
fn mirrored() -> Option<Headless> {
    let Some(display) = std::env::var("DISPLAY").ok().filter(|d| !d.is_empty()) else {
        eprintln!("skipped: no DISPLAY for the mirror window (make test runs under xvfb-run)");
        return None;
    };
    Some(
        Headless::new()
            .set("AIRPUPPET_VR_MIRROR", "1")
            .set("DISPLAY", display),
    )
}

#[test]
fn the_mirror_window_shows_the_session_on_the_desktop() {
    need_runtime!();
    let Some(h) = mirrored() else {
        return;
    };
    let out = h.run(&["--exit-after", "2"]);
    // Exit 0 with AIRPUPPET_VALIDATION=1: no validation message from either swapchain.
    let (stdout, stderr) = succeeded(&out);
    let mirrored: u64 = stdout
        .split("mirror window ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no mirror frames in {stdout:?} ({stderr})"));
    assert!(mirrored > 0);
    h.assert_no_violations();
    h.assert_xr_valid(&out);
}

#[test]
fn the_panel_is_pressed_by_pointing_and_pulling_the_trigger() {
    need_runtime!();
    // The panel's Record button (first button row, egui's default fonts), in panel pixels.
    let h = press_panel_at(Headless::new(), 90.0, 23.0);
    let out = h.run(&["--exit-after", "1.6"]);
    let (_, stderr) = succeeded(&out);
    // Record with nothing selected replays the take from the start; the press grabbed nothing.
    assert!(stderr.contains("airpuppet: replay"), "{stderr}");
    assert!(!stderr.contains("grabbed"), "{stderr}");
    h.assert_xr_valid(&out);
}

#[test]
fn a_lost_session_continues_in_the_desktop_editor_when_there_is_a_display() {
    need_runtime!();
    let Some(h) = mirrored() else {
        return;
    };
    let h = h.set("AIRPUPPET_XR_HEADLESS_LOSE_AFTER_FRAMES", "5");
    // The desktop editor ran in the mirror's window until --exit-after, validation clean.
    let run = h.run_saving(&["--exit-after", "3"]);
    let (stdout, stderr) = (&run.stdout, &run.stderr);
    assert!(
        stderr.contains("session was lost") && stderr.contains("continuing in the desktop editor"),
        "{stderr}"
    );
    assert!(stdout.contains("LOSS_PENDING"), "{stdout}");
    // The document survived the loss: the take is saved whole.
    assert_eq!(run.take.tracks().count(), demo().tracks().count());
}

#[test]
fn devices_names_the_runtime_and_its_headset() {
    need_runtime!();
    let h = Headless::new();
    let out = h
        .command(&["devices", "--leap-url", "ws://127.0.0.1:9/v6.json"])
        .output()
        .expect("devices");
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}{}", text(&out.stderr));
    let line = stdout
        .lines()
        .find(|l| l.starts_with("openxr: the runtime answers"))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(line.contains("airpuppet headless"), "{line}");
    assert!(line.contains("headset airpuppet headless HMD"), "{line}");
    assert!(line.contains("hand tracking"), "{line}");
}

#[test]
fn unsaved_work_is_kept_when_the_session_ends() {
    need_runtime!();
    let h = Headless::new().with_right_motion(false, grab_and_record_motion());
    // No --save-on-exit: the recording is only in memory when the session ends.
    let out = h.run(&["--exit-after", "3"]);
    let (_, stderr) = succeeded(&out);
    let line = ours(&stderr)
        .into_iter()
        .find(|l| l.contains("unsaved changes written to"))
        .unwrap_or_else(|| panic!("{stderr}"));
    let path = line
        .split("written to ")
        .nth(1)
        .and_then(|r| r.split(" (open it").next())
        .expect("a path");
    assert!(
        Path::new(path).starts_with(h.path("state")),
        "{path} is not in XDG_STATE_HOME"
    );
    let kept = take_file::load(Path::new(path)).expect("the autosave loads");
    let track = kept.track(Effector::RightHand).expect("right-hand track");
    let reach = reach_x(track.keys());
    assert!((0.2..0.4).contains(&reach), "{reach}");
}

#[test]
fn ctrl_c_ends_the_session_cleanly() {
    need_runtime!();
    let h = Headless::new();
    let child = h
        .command(&["vr"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn airpuppet vr");
    // Let the session run, then interrupt as a terminal's Ctrl+C does.
    std::thread::sleep(Duration::from_millis(1500));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let out = child.wait_with_output().expect("output");
    let (stdout, _) = succeeded(&out);
    let frames = ended_cleanly(&stdout);
    assert!(frames > 0, "{stdout}");
    h.assert_no_violations();
}

/// A pinch held still with ±1 mm of hand-tracking noise records a path at least 3 times
/// steadier than the raw input: the headset's hands go through the jitter filter.
#[test]
fn a_still_pinch_with_tracking_noise_records_a_steady_path() {
    need_runtime!();
    const NOISE_MM: f64 = 1.0;
    let [x, y, z] = right_hand_in_stage();
    let key = |t: f64, pinch: f32, a: bool| serde_json::json!({"t": t, "pos": [x, y, z], "trigger": pinch, "a": a});
    let right = vec![
        key(0.0, 0.0, false),
        key(0.4, 0.0, false),
        key(0.6, 1.0, false),
        key(0.8, 1.0, true),
        key(0.9, 1.0, false),
        key(3.0, 1.0, false),
        key(3.1, 1.0, true),
        key(3.2, 1.0, false),
        key(3.4, 0.0, false),
    ];
    let h = Headless::new()
        .set("AIRPUPPET_XR_HEADLESS_HAND_NOISE_MM", NOISE_MM.to_string())
        .with_right_motion(true, right);
    // A precision far under the noise keeps every sample as a key.
    let run = h.run_saving(&["--exit-after", "4", "--precision", "0.00001"]);
    assert!(run.stderr.contains("recorded right_hand"), "{}", run.stderr);
    let keys = run.take.track(Effector::RightHand).expect("track").keys();
    // The hold after the filter settled (0.3 s in): RMS distance from the mean position.
    let rest: Vec<glam::DVec3> = keys.iter().filter(|k| k.t > 0.3).map(|k| k.pos).collect();
    // The headset runs at the rate the machine allows (fewer frames under load).
    assert!(rest.len() > 40, "{} keys at rest", rest.len());
    let mean = rest.iter().copied().sum::<glam::DVec3>() / rest.len() as f64;
    let rms = (rest.iter().map(|p| p.distance_squared(mean)).sum::<f64>() / rest.len() as f64)
        .sqrt()
        * 1000.0;
    // Uniform noise in ±a on each axis has an RMS distance of a from the true position.
    let raw = NOISE_MM;
    assert!(
        rms < raw / 3.0,
        "rest jitter {rms:.3} mm RMS, raw {raw:.3} mm: the hands are not filtered"
    );
    h.assert_xr_valid(&run.out);
}

/// A key of the right controller 30 cm in front of panel pixel `(x, y)`, pointing at it (its
/// -Z into the panel), at time `t` with the trigger at `trigger`.
fn at_panel(x: f32, y: f32) -> impl Fn(f64, f32) -> serde_json::Value {
    use airpuppet::xr::panel::Panel;
    use glam::Vec3;
    let panel = Panel::beside_user();
    let (pw, ph) = panel.pixels;
    let (u, v) = (x / pw as f32, y / ph as f32);
    let local = Vec3::new((u - 0.5) * panel.size.x, (0.5 - v) * panel.size.y, 0.0);
    let target = panel.pose.position + panel.pose.orientation * local;
    let hand = target + panel.pose.orientation * Vec3::new(0.0, 0.0, 0.3);
    let q = panel.pose.orientation;
    move |t, trigger| {
        serde_json::json!({"t": t, "pos": [hand.x, hand.y, hand.z],
            "rot": [q.x, q.y, q.z, q.w], "trigger": trigger})
    }
}

/// The right controller pointing at panel pixel `(x, y)`, the trigger pulled from 0.6 s to
/// 0.8 s and let go at 0.9 s.
fn panel_press(x: f32, y: f32) -> Vec<serde_json::Value> {
    let key = at_panel(x, y);
    vec![
        key(0.0, 0.0),
        key(0.5, 0.0),
        key(0.6, 1.0),
        key(0.8, 1.0),
        key(0.9, 0.0),
    ]
}

/// `h` with Touch controllers (no hand tracking) pressing panel pixel `(x, y)`.
fn press_panel_at(h: Headless, x: f32, y: f32) -> Headless {
    h.with_right_motion(false, panel_press(x, y))
}

#[test]
fn the_panels_clean_feet_button_cleans_as_take_cleanup_does() {
    need_runtime!();
    // The demo take, whose feet step on the floor, cleaned by the panel's "Clean feet" (second
    // button row) and by `take cleanup`.
    let demo = demo_path();
    let (x, y) = CLEAN_FEET_BUTTON;
    let h = press_panel_at(Headless::new(), x, y);
    let run = h.run_saving(&[demo.to_str().expect("utf-8 path"), "--exit-after", "1.6"]);
    assert!(
        run.stderr.contains("airpuppet: cleaned feet over the take"),
        "{}",
        run.stderr
    );
    let cli = h.path("cli.take.json");
    let done = h
        .command(&[
            "take",
            "cleanup",
            demo.to_str().expect("utf-8 path"),
            "--feet",
            "--out",
            cli.to_str().expect("utf-8 path"),
        ])
        .output()
        .expect("take cleanup");
    assert!(done.status.success(), "{}", text(&done.stderr));
    let theirs = take_file::load(&cli).expect("cli take");
    for e in [Effector::LeftFoot, Effector::RightFoot] {
        let keys = |t: &Take| t.track(e).expect("foot").keys().to_vec();
        assert_eq!(keys(&run.take), keys(&theirs), "{e}");
    }
    h.assert_xr_valid(&run.out);
}

/// The panel's "Clean feet" button (second button row, egui's default fonts), panel pixels.
const CLEAN_FEET_BUTTON: (f32, f32) = (55.0, 63.0);

/// The panel's "+ Layer" button (third row), in panel pixels.
const NEW_LAYER_BUTTON: (f32, f32) = (202.0, 96.0);

#[test]
fn a_recording_after_the_panels_new_layer_goes_into_an_additive_layer() {
    need_runtime!();
    // Point at "+ Layer" and pull the trigger, then grab the right hand, record a 0.3 m pull
    // along +X (A starts and finishes) and let go: the same pull as the grab-and-record tests.
    let [x, y, z] = right_hand_in_stage();
    let mut right = panel_press(NEW_LAYER_BUTTON.0, NEW_LAYER_BUTTON.1);
    right.extend(pull(1.2, |t, dx, trigger, a| {
        serde_json::json!({"t": t, "pos": [x + dx, y, z], "rot": [0.0, 0.0, 0.0, 1.0],
            "trigger": trigger, "a": a})
    }));
    let h = Headless::new().with_right_motion(false, right);
    let Saved {
        out, stderr, take, ..
    } = h.run_saving(&["--exit-after", "4"]);
    assert!(stderr.contains("new additive layer layer 1"), "{stderr}");
    assert!(stderr.contains("recorded right_hand"), "{stderr}");
    let offsets = right_hand_offsets_of_a_new_additive_layer(&take, &demo());
    let reach = reach_x(offsets.keys());
    assert!(
        (0.2..0.4).contains(&reach),
        "the offsets follow the 0.3 m pull: {reach} m"
    );
    h.assert_no_violations();
    h.assert_xr_valid(&out);
}
