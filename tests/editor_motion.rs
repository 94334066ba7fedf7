//! Foot cleanup (K), cycles (Y and its dialog) and the retarget offer in the real editor window
//! (under `Xvfb`, lavapipe), driven by `--script`: the saved takes are compared with what
//! `take cleanup`, `take cycle` and `take retarget` make of the same take, and the contact
//! marks are found in screenshots of the timeline and of the foot paths.

use std::path::{Path, PathBuf};

use airpuppet::core::{Effector, Key, Take, Track};
use airpuppet::io::take_file;
use glam::{DQuat, DVec3, Vec2, Vec3};

mod window_common;
use window_common::{Session, Shot};

mod rig_common;
use rig_common::{airpuppet, Gltf};

/// A foot of phase `offset` at time `t`: planted 0.6 s (sliding 3 cm/s, sunk 5 to 7 mm), then
/// swinging 12 cm high to the next plant; strides of 1.1 s.
fn foot(t: f64, offset: f64, x: f64) -> (DVec3, DQuat) {
    let (stride, stance) = (1.1, 0.6);
    let c = ((t - offset) / stride).floor();
    let tau = (t - offset) - c * stride;
    let z0 = c * stride;
    if tau < stance {
        let y = -0.005 - 0.002 * (std::f64::consts::PI * tau / stance).sin();
        (DVec3::new(x, y, z0 + 0.03 * tau), DQuat::IDENTITY)
    } else {
        let u = (tau - stance) / (stride - stance);
        let lift = (std::f64::consts::PI * u).sin();
        let z = z0 + 0.03 * stance + (stride - 0.03 * stance) * u * u * (3.0 - 2.0 * u);
        (
            DVec3::new(x, -0.005 + 0.12 * lift, z),
            DQuat::from_rotation_x(0.3 * lift),
        )
    }
}

/// A 4 s walk at 1 m/s, 120 Hz keys: feet, root, hands and head.
fn walk() -> Take {
    let mut take = Take::new("walk");
    let track = |f: &dyn Fn(f64) -> (DVec3, DQuat)| {
        Track::new(
            (0..=480)
                .map(|i| {
                    let t = i as f64 / 120.0;
                    let (p, q) = f(t);
                    Key::new(t, p, q)
                })
                .collect(),
        )
        .expect("track")
    };
    take.set_track(Effector::LeftFoot, track(&|t| foot(t, 0.0, 0.1)));
    take.set_track(Effector::RightFoot, track(&|t| foot(t, 0.55, -0.1)));
    take.set_track(
        Effector::Root,
        track(&|t| (DVec3::new(0.0, 0.95, t), DQuat::IDENTITY)),
    );
    for (e, x) in [(Effector::LeftHand, 0.3), (Effector::RightHand, -0.3)] {
        take.set_track(
            e,
            track(&|t| {
                (
                    DVec3::new(x, 1.0, t + 0.1 * (6.0 * t).sin()),
                    DQuat::IDENTITY,
                )
            }),
        );
    }
    take.set_track(
        Effector::Head,
        track(&|t| (DVec3::new(0.0, 1.6, t + 0.3), DQuat::IDENTITY)),
    );
    take
}

fn keys(take: &Take, e: Effector) -> &[Key] {
    take.track(e)
        .unwrap_or_else(|| panic!("no {e} track"))
        .keys()
}

fn run_cli(args: &[&str]) {
    let (code, _, stderr) = airpuppet(args);
    assert_eq!(code, 0, "airpuppet {args:?}: {stderr}");
}

fn p(path: &Path) -> &str {
    path.to_str().expect("utf-8 path")
}

/// The walk saved in the session's folder.
fn walk_file(s: &Session) -> PathBuf {
    let path = s.path("walk.take.json");
    take_file::save(&path, &walk()).expect("save the walk");
    path
}

/// The editor on the walk (saved in the session's folder) with the mouse as the hand source,
/// running `script`: the walk's file, the take saved on exit and stderr.
fn edit_the_walk(d: &str, s: &Session, script: &str) -> (PathBuf, Take, String) {
    let take = walk_file(s);
    let saved = s.path("saved.take.json");
    let stderr = s.edit_saving(d, (&take, &[]), &saved, script);
    let ours = take_file::load(&saved).unwrap_or_else(|e| panic!("saved take: {e}\n{stderr}"));
    (take, ours, stderr)
}

/// `airpuppet ARGS --out FILE` (a file of the session's), asserted to succeed: the take it
/// wrote.
fn cli_take(s: &Session, args: &[&str]) -> Take {
    let cli = s.path("cli.take.json");
    run_cli(&[args, &["--out", p(&cli)]].concat());
    take_file::load(&cli).expect("cli take")
}

#[test]
fn k_then_save_pins_the_feet_as_take_cleanup_does_and_marks_the_contacts() {
    let (d, s) = need_session!();
    let shot = s.path("shot.png");
    let script = format!("0.5 key k\n1.0 screenshot {}\n1.5 quit\n", shot.display());
    let (take, ours, stderr) = edit_the_walk(&d, &s, &script);
    assert!(stderr.contains("cleaned feet over the take"), "{stderr}");
    let theirs = cli_take(&s, &["take", "cleanup", p(&take), "--feet"]);
    let original = walk();
    for e in [Effector::LeftFoot, Effector::RightFoot] {
        assert_eq!(keys(&ours, e), keys(&theirs, e), "{e}");
        assert_ne!(keys(&ours, e), keys(&original, e), "{e} was cleaned");
    }
    for e in [Effector::Root, Effector::LeftHand, Effector::Head] {
        assert_eq!(keys(&ours, e), keys(&original, e), "{e}");
    }
    // The contacts are marked under the feet's lanes.
    let img = Shot::load(&shot);
    let bar = airpuppet::app::motion_ui::CONTACT_BAR;
    let marked = (img.h / 2..img.h)
        .flat_map(|y| (0..img.w).map(move |x| (x, y)))
        .filter(|&(x, y)| img.is(x, y, bar))
        .count();
    assert!(marked > 100, "contact bars in the timeline: {marked} px");
}

/// The window's size (the editor opens at 1280 x 720).
const W: u32 = 1280;
const H: u32 = 720;

/// The editor's camera on `take`: the default orbit around the take's centre (at least 0.5 m
/// up).
fn camera(take: &Take) -> airpuppet::core::camera::OrbitCamera {
    let c = airpuppet::gpu::take_scene::take_centre(take).expect("centre");
    airpuppet::core::camera::OrbitCamera {
        target: Vec3::new(c.x, c.y.max(0.5), c.z),
        ..Default::default()
    }
}

#[test]
fn k_marks_the_contacts_on_the_foot_paths() {
    let (d, s) = need_session!();
    let take = walk_file(&s);
    let (before, after) = (s.path("before.png"), s.path("after.png"));
    s.run(
        &d,
        &[p(&take), "--source", "mouse"],
        &format!(
            "0.4 screenshot {}\n0.6 key k\n1.1 screenshot {}\n1.5 quit\n",
            before.display(),
            after.display()
        ),
    );
    // The contacts K finds (as `take cleanup` does), projected where they are in the open 3D
    // view (clear of the side panel and the timeline), apart from each other.
    let cleaned = airpuppet::core::cleanup::cleanup(&walk(), &Default::default()).expect("cleanup");
    let cam = camera(&walk());
    let mut seen: Vec<Vec2> = Vec::new();
    for c in &cleaned.contacts {
        let Some(px) = cam.world_to_pixel(c.position.as_vec3(), W, H) else {
            continue;
        };
        let open = px.x > 20.0 && px.x < W as f32 * 0.78 && px.y > 60.0 && px.y < H as f32 * 0.69;
        if open && seen.iter().all(|q| q.distance(px) > 12.0) {
            seen.push(px);
        }
    }
    assert!(seen.len() >= 3, "contacts on screen: {seen:?}");
    // The foot paths' marks are the timeline bars' green.
    let bar = airpuppet::app::motion_ui::CONTACT_BAR;
    let mark = airpuppet::gpu::scene::CONTACT_MARK.map(|c| (c * 255.0).round() as u8);
    assert_eq!(mark, [bar.r(), bar.g(), bar.b()]);
    let (before, after) = (Shot::load(&before), Shot::load(&after));
    let marked = |shot: &Shot, px: Vec2| {
        let (x, y) = (px.x as i64, px.y as i64);
        (-2..=2).any(|dy| (-2..=2).any(|dx| shot.is((x + dx) as usize, (y + dy) as usize, bar)))
    };
    let on = seen.iter().filter(|&&px| marked(&after, px)).count();
    assert!(
        on * 10 >= seen.len() * 8,
        "marks at {on} of {} contacts: {seen:?}",
        seen.len()
    );
    assert!(
        seen.iter().all(|&px| !marked(&before, px)),
        "no marks before K"
    );
}

/// `n` presses of Right (0.1 s each) from 0, as the session adds them.
fn stepped(n: usize, from: f64, by: f64) -> f64 {
    (0..n).fold(from, |t, _| t + by)
}

#[test]
fn y_with_a_segment_and_the_dialogs_ok_saves_the_cycle_take_cycle_makes() {
    let (d, s) = need_session!();
    // Segment from 0.5 s (five Right) to 2.7 s (two Shift+Right, two Right); Y, repeat 2
    // (Up), OK (Enter).
    let script = "0.3 key right\n0.32 key right\n0.34 key right\n0.36 key right\n0.38 key right\n\
                  0.45 key 1\n0.5 key shift+right\n0.52 key shift+right\n0.54 key right\n\
                  0.56 key right\n0.6 key 2\n0.7 key y\n0.8 key up\n0.9 key enter\n1.4 quit\n";
    let (take, ours, stderr) = edit_the_walk(&d, &s, script);
    assert!(stderr.contains("loop on"), "{stderr}");
    let start = stepped(5, 0.0, 0.1);
    let end = stepped(2, stepped(2, start, 1.0), 0.1);
    let (start_s, end_s) = (start.to_string(), end.to_string());
    let cycle = [
        "take",
        "cycle",
        p(&take),
        "--start",
        &start_s,
        "--end",
        &end_s,
    ];
    let theirs = cli_take(&s, &[&cycle[..], &["--repeat", "2"]].concat());
    assert!((ours.duration() - 2.0 * (end - start)).abs() < 1e-9);
    for e in Effector::ALL {
        assert_eq!(keys(&ours, e), keys(&theirs, e), "{e}");
    }
    // It wraps: the head one repetition on is where it started plus the root's travel.
    let head = ours.track(Effector::Head).expect("head");
    let travel = (end - start) * 1.0;
    let (a, b) = (head.sample(0.0).0, head.sample(end - start).0);
    assert!((b - a - DVec3::new(0.0, 0.0, travel)).length() < 1e-3);
}

#[test]
fn the_retarget_button_saves_what_take_retarget_makes() {
    let (d, s) = need_session!();
    let humanoid = Gltf::builtin().write(s.dir.path(), "humanoid");
    let mut tall = Gltf::builtin();
    tall.scale_about(1.25, Vec3::ZERO);
    let tall = tall.write(s.dir.path(), "tall");
    // The walk as acted on the humanoid: it remembers that body.
    let plain = walk_file(&s);
    let acted = s.path("acted.take.json");
    run_cli(&[
        "take",
        "retarget",
        p(&plain),
        "--from",
        p(&humanoid),
        "--to",
        p(&humanoid),
        "--out",
        p(&acted),
    ]);
    let saved = s.path("saved.take.json");
    let shot = s.path("shot.png");
    let (x, y) = RETARGET_BUTTON;
    let stderr = s.edit_saving(
        &d,
        (&acted, &["--rig", p(&tall)]),
        &saved,
        &format!(
            "0.6 screenshot {}\n0.8 mouse-move {x} {y}\n0.9 mouse-down left\n1.0 mouse-up left\n1.5 quit\n",
            shot.display()
        ),
    );
    assert!(
        stderr.contains("this take was acted on humanoid"),
        "{stderr}"
    );
    // The offer is on screen: its note in the side panel's colour.
    let img = Shot::load(&shot);
    let note = (0..img.h)
        .flat_map(|y| (img.w * 3 / 4..img.w).map(move |x| (x, y)))
        .filter(|&(x, y)| img.is(x, y, airpuppet::app::motion_ui::OFFER_NOTE))
        .count();
    assert!(note > 50, "the retarget note: {note} px");
    assert!(
        stderr.contains("retargeted from humanoid to tall"),
        "{stderr}"
    );
    let theirs = cli_take(
        &s,
        &[
            "take",
            "retarget",
            p(&acted),
            "--from",
            p(&humanoid),
            "--to",
            p(&tall),
        ],
    );
    let ours = take_file::load(&saved).expect("saved take");
    for e in Effector::ALL {
        assert_eq!(keys(&ours, e), keys(&theirs, e), "{e}");
    }
    assert_eq!(ours.body, theirs.body);
    assert_eq!(ours.body.as_ref().map(|b| b.name.as_str()), Some("tall"));
}

/// The "Retarget to this rig" button in the side panel's file section, window pixels.
const RETARGET_BUTTON: (u32, u32) = (1100, 162);
