//! The path drag in the real editor window (under `Xvfb`, Vulkan on lavapipe), driven by
//! `--script` mouse events on the demo take's selected path: the key at the pressed time moves
//! by the pointer's displacement in the plane through the point facing the camera, keys beyond
//! the falloff stay bit-identical, Ctrl+Z gives the take back, the wheel during the drag widens
//! the span that moves, Esc cancels; and the selected path's time ticks in a screenshot.

use airpuppet::core::camera::OrbitCamera;
use airpuppet::core::drag::DEFAULT_FALLOFF;
use airpuppet::core::{Effector, Take, Track};
use airpuppet::editor::path_drag::FALLOFF_STEP;
use airpuppet::io::take_file;
use glam::{Vec2, Vec3};

mod window_common;
use window_common::{demo, track, Shot};

/// The window's size (the editor opens at 1280 x 720) and the effector the first Tab selects.
const W: u32 = 1280;
const H: u32 = 720;
const E: Effector = Effector::LeftHand;

/// The editor's camera on the demo take: the default orbit around the take's centre (at
/// least 0.5 m up).
fn camera() -> OrbitCamera {
    let c = airpuppet::gpu::take_scene::take_centre(&demo()).expect("centre");
    OrbitCamera {
        target: Vec3::new(c.x, c.y.max(0.5), c.z),
        ..OrbitCamera::default()
    }
}

fn pixel(p: Vec3) -> Option<Vec2> {
    camera().world_to_pixel(p, W, H)
}

/// Where the ray through pixel `px` meets the plane through `point` facing the camera.
fn on_plane(px: Vec2, point: Vec3) -> Vec3 {
    let cam = camera();
    let inv = cam.clip_from_world(W, H).inverse();
    let ndc = Vec2::new(px.x / W as f32 * 2.0 - 1.0, px.y / H as f32 * 2.0 - 1.0);
    let near = inv.project_point3(ndc.extend(0.0));
    let far = inv.project_point3(ndc.extend(1.0));
    let dir = far - near;
    let normal = -cam.back();
    let s = (point - near).dot(normal) / dir.dot(normal);
    near + dir * s
}

/// Keys of the selected path (away from its ends) whose pixel lies in the open 3D view, at
/// least 40 px from every effector cube (drawn where the playhead starts). The demo dance
/// passes the same places again: which pass a press takes is read back from the editor.
fn clear_points(t: &Track, take: &Take) -> Vec<(f64, Vec2)> {
    let (a, b) = (t.start_time() + 0.8, t.end_time() - 0.8);
    let cubes: Vec<Vec2> = take
        .sample(0.0)
        .iter()
        .flatten()
        .filter_map(|(p, _)| pixel(*p))
        .collect();
    let open = |p: Vec2| {
        p.x > W as f32 * 0.1
            && p.x < W as f32 * 0.78
            && p.y > H as f32 * 0.12
            && p.y < H as f32 * 0.45
    };
    t.keys()
        .iter()
        .filter(|k| k.t > a && k.t < b)
        .filter_map(|k| pixel(k.pos.as_vec3()).map(|p| (k.t, p)))
        .filter(|&(_, p)| open(p))
        .filter(|&(_, p)| cubes.iter().all(|c| c.distance(p) > 40.0))
        .collect()
}

/// The drag times the editor reported (`dragging left_hand at T s`).
fn drag_times(stderr: &str) -> Vec<f64> {
    stderr
        .lines()
        .filter_map(|l| l.split("dragging left_hand at ").nth(1))
        .filter_map(|r| r.split(' ').next()?.parse().ok())
        .collect()
}

/// The demo take, its selected path ([`E`]'s track) and that path's [`clear_points`].
fn demo_points() -> (Take, Track, Vec<(f64, Vec2)>) {
    let original = demo();
    let before = track(&original, E).clone();
    let points = clear_points(&before, &original);
    (original, before, points)
}

/// A scripted left-drag from `from` through `to` (in steps), starting at script time `t0`;
/// `during` is put in after the first step. Returns the script and the time after it.
fn drag_script(t0: f64, from: Vec2, to: Vec2, during: &str, release: bool) -> (String, f64) {
    let mut s = format!(
        "{t0:.2} mouse-move {} {}\n{:.2} mouse-down left\n",
        from.x,
        from.y,
        t0 + 0.1
    );
    let mut t = t0 + 0.2;
    for i in 1..=4 {
        let p = from + (to - from) * (i as f32 / 4.0);
        s += &format!("{t:.2} mouse-move {} {}\n", p.x, p.y);
        t += 0.1;
        if i == 1 && !during.is_empty() {
            s += &format!("{t:.2} {during}\n");
            t += 0.1;
        }
    }
    if release {
        s += &format!("{t:.2} mouse-up left\n");
        t += 0.1;
    }
    (s, t + 0.2)
}

/// The key of `after` nearest `t` (the one the drag inserted or moved there).
fn key_near(after: &Track, t: f64) -> airpuppet::core::Key {
    *after
        .keys()
        .iter()
        .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
        .expect("keys")
}

#[test]
fn dragging_the_selected_path_moves_its_point_in_the_camera_plane_and_undo_restores() {
    let (d, s) = need_session!();
    let (original, before, points) = demo_points();
    let &(_, from) = points.first().expect("a clear point of the path on screen");
    let to = from + Vec2::new(40.0, -30.0);
    let take = s.demo_copy("drag");
    let end = s.path("drag-end.take.json");
    let (script, t) = drag_script(1.0, from, to, "", true);
    let script = format!(
        "0.5 key tab\n{script}{t:.2} key shift+s\n{:.2} key ctrl+z\n{:.2} quit\n",
        t + 0.3,
        t + 0.6
    );
    let stderr = s.edit_saving(&d, (&take, &[]), &end, &script);
    let times = drag_times(&stderr);
    let &[t_drag] = times.as_slice() else {
        panic!("one drag expected ({times:?}):\n{stderr}");
    };
    let pressed = pixel(before.position(t_drag).as_vec3()).expect("on screen");
    assert!(
        pressed.distance(from) < 3.0,
        "dragged at {pressed}, pressed at {from}"
    );
    // The expected displacement: the pointer's, in the plane through the point.
    let point = before.position(t_drag).as_vec3();
    let want = (on_plane(to, point) - on_plane(from, point)).as_dvec3();
    assert!(want.length() > 0.02, "{want}");
    let dragged = take_file::load(&take).expect("saved after the drag");
    let after = track(&dragged, E);
    let k = key_near(after, t_drag);
    assert!((k.t - t_drag).abs() < 6e-4, "{} vs {t_drag}", k.t);
    let moved = k.pos - before.position(k.t);
    assert!(
        (moved - want).length() < 0.004,
        "moved {moved}, pointer {want} ({stderr})"
    );
    // Keys beyond the falloff are bit-identical; the others moved less than the point.
    let mut inside = 0;
    for b in before.keys() {
        let gap = (b.t - k.t).abs();
        let a = after
            .keys()
            .iter()
            .find(|a| a.t == b.t)
            .expect("times kept");
        if gap >= DEFAULT_FALLOFF {
            assert_eq!(a, b, "a key {gap} s away moved");
        } else {
            inside += 1;
            assert!((a.pos - b.pos).length() <= moved.length() + 1e-9);
            assert_eq!(a.rot, b.rot, "rotations never change");
        }
    }
    assert!(inside > 2, "keys within the falloff: {inside}");
    // Other effectors untouched; Ctrl+Z gave the original back.
    for e in original.effectors().into_iter().filter(|&e| e != E) {
        assert_eq!(track(&dragged, e), track(&original, e));
    }
    let undone = take_file::load(&end).expect("saved on exit");
    assert_eq!(
        track(&undone, E).keys(),
        before.keys(),
        "undo: the original keys"
    );
}

#[test]
fn the_wheel_while_dragging_widens_the_span_and_escape_cancels() {
    let (d, s) = need_session!();
    let (_, before, points) = demo_points();
    let &(_, from1) = points.first().expect("a clear point");
    // A second point away from the first on screen.
    let &(_, from2) = points
        .iter()
        .find(|(_, p)| p.distance(from1) > 30.0)
        .expect("a second clear point");
    let take = s.demo_copy("wheel");
    let end = s.path("wheel-end.take.json");
    let (first, t) = drag_script(1.0, from1, from1 + Vec2::new(0.0, -40.0), "scroll 3", true);
    let (second, t2) = drag_script(t + 0.5, from2, from2 + Vec2::new(30.0, 0.0), "", false);
    let script = format!(
        "0.5 key tab\n{first}{t:.2} key shift+s\n{second}{t2:.2} key escape\n{:.2} mouse-up left\n{:.2} quit\n",
        t2 + 0.2,
        t2 + 0.5
    );
    let stderr = s.edit_saving(&d, (&take, &[]), &end, &script);
    let wide = DEFAULT_FALLOFF * FALLOFF_STEP.powi(3);
    assert!(
        stderr.contains(&format!("falloff {wide:.2} s")),
        "the status line shows W:\n{stderr}"
    );
    let times = drag_times(&stderr);
    assert_eq!(times.len(), 2, "{times:?}\n{stderr}");
    let dragged = take_file::load(&take).expect("saved after the first drag");
    let after = track(&dragged, E);
    let t_drag = key_near(after, times[0]).t;
    let changed = |lo: f64, hi: f64| {
        before
            .keys()
            .iter()
            .filter(|b| {
                let gap = (b.t - t_drag).abs();
                gap >= lo && gap < hi
            })
            .filter(|b| !after.keys().contains(b))
            .count()
    };
    assert!(
        changed(DEFAULT_FALLOFF + 0.05, wide - 0.05) > 0,
        "keys beyond the first W moved: the wheel widened the span"
    );
    assert_eq!(
        changed(wide, f64::INFINITY),
        0,
        "nothing beyond the wider W"
    );
    assert!(stderr.contains("cancelled"), "{stderr}");
    let last = take_file::load(&end).expect("saved on exit");
    assert_eq!(track(&last, E), after, "Esc: the second drag left no trace");
}

#[test]
fn the_selected_path_shows_its_time_ticks() {
    let (d, s) = need_session!();
    let original = demo();
    let t = track(&original, E);
    let take = s.demo_copy("ticks");
    let end = s.path("ticks-end.take.json");
    let plain = s.path("plain.png");
    let ticked = s.path("ticked.png");
    // The playhead at 0.5 s (its disc would cover the ticks at the start of each pass).
    let script = format!(
        "0.3 key right\n0.35 key right\n0.4 key right\n0.45 key right\n0.5 key right\n\
         0.9 screenshot {}\n1.2 key tab\n2.0 screenshot {}\n2.4 quit\n",
        plain.display(),
        ticked.display()
    );
    s.edit_saving(&d, (&take, &[]), &end, &script);
    let (plain, ticked) = (Shot::load(&plain), Shot::load(&ticked));
    // The 0.1 s ticks (not whole seconds) in the open view, where the shader draws them (more
    // than 6 px from the tick before) and apart from each other and from the playhead's disc.
    let head = pixel(t.position(0.5).as_vec3()).expect("playhead on screen");
    let mut seen: Vec<Vec2> = Vec::new();
    let tenths = (t.start_time() * 10.0).ceil() as i64..=(t.end_time() * 10.0).floor() as i64;
    for i in tenths.filter(|i| i % 10 != 0) {
        let at = |i: i64| pixel(t.position(i as f64 / 10.0).as_vec3());
        let (Some(p), Some(prev)) = (at(i), at(i - 1)) else {
            continue;
        };
        let open = p.x > 20.0 && p.x < W as f32 * 0.78 && p.y > 60.0 && p.y < H as f32 * 0.6;
        if open
            && p.distance(prev) > 7.0
            && p.distance(head) > 10.0
            && seen.iter().all(|q| q.distance(p) > 4.0)
        {
            seen.push(p);
        }
    }
    assert!(seen.len() >= 5, "ticks on screen: {seen:?}");
    let grey = |shot: &Shot, p: Vec2| {
        let [r, g, b] = shot.px(p.x as usize, p.y as usize);
        let (hi, lo) = (r.max(g).max(b), r.min(g).min(b));
        hi - lo < 30 && hi > 70
    };
    let differs = |p: Vec2| {
        let (x, y) = (p.x as usize, p.y as usize);
        let (a, b) = (ticked.px(x, y), plain.px(x, y));
        a.iter().zip(b).any(|(a, b)| a.abs_diff(b) > 20)
    };
    let on = seen
        .iter()
        .filter(|&&p| grey(&ticked, p) && differs(p))
        .count();
    assert!(
        on * 10 >= seen.len() * 7,
        "ticks drawn at {on} of {} tenths",
        seen.len()
    );
}
