//! The timeline's dopesheet in the real editor window (under `Xvfb`), driven by `--script`
//! mouse and key events: its lanes and key ticks found in screenshots where the time -> x
//! mapping of the timeline puts them, Ctrl+wheel zoom, a dragged segment marker used by the
//! next overwrite, box selection, dragging keys in time, Delete and undo, checked on the
//! saved takes.

use airpuppet::app::dopesheet::{self, TimeAxis, LANE_EVEN, LANE_ODD, LANE_SELECTED, RULER_BG};
use airpuppet::core::keys::MIN_GAP;
use airpuppet::core::{Effector, Take, Track};
use airpuppet::io::take_file;

mod window_common;
use window_common::{demo, track, Session, Shot};

/// Where the dopesheet is in a screenshot.
#[derive(Debug)]
struct Layout {
    /// Rows of the ruler, half-open.
    ruler: (usize, usize),
    /// Rows of each lane, half-open, in Tab order of the effectors with a track.
    lanes: Vec<(usize, usize)>,
    axis: TimeAxis,
}

impl Layout {
    fn mid(&self, lane: usize) -> f32 {
        let (a, b) = self.lanes[lane];
        (a + b) as f32 / 2.0
    }
}

/// Finds the ruler and the lanes by their background colours, down a column inside the lane
/// names (where nothing else is drawn), and the lanes' extent along the middle of the first.
fn layout(shot: &Shot, duration: f64) -> Layout {
    let x = (dopesheet::NAME_W - 4.0) as usize;
    let kind = |y: usize| {
        if shot.is(x, y, RULER_BG) {
            Some(0)
        } else if [LANE_EVEN, LANE_ODD, LANE_SELECTED]
            .iter()
            .any(|c| shot.is(x, y, *c))
        {
            Some(1)
        } else {
            None
        }
    };
    let mut runs: Vec<(u8, usize, usize)> = Vec::new();
    for y in shot.h / 3..shot.h {
        let Some(k) = kind(y) else { continue };
        match runs.last_mut() {
            Some(r) if r.0 == k && r.2 == y => r.2 = y + 1,
            _ => runs.push((k, y, y + 1)),
        }
    }
    let ruler = runs
        .iter()
        .find(|r| r.0 == 0 && r.2 - r.1 >= dopesheet::RULER_H as usize - 1)
        .map(|r| (r.1, r.2))
        .expect("the ruler in the screenshot");
    // The lanes under the ruler, split every LANE_H rows.
    let lanes_run = runs
        .iter()
        .find(|r| r.0 == 1 && r.1 >= ruler.1 && r.1 <= ruler.1 + 1)
        .expect("lanes under the ruler");
    let h = dopesheet::LANE_H as usize;
    let lanes: Vec<(usize, usize)> = (lanes_run.1..lanes_run.2)
        .step_by(h)
        .filter(|y| y + h <= lanes_run.2 + 1)
        .map(|y| (y, y + h))
        .collect();
    let y = (lanes[0].0 + lanes[0].1) / 2;
    let lane_colour = |x: usize| {
        [LANE_EVEN, LANE_ODD, LANE_SELECTED]
            .iter()
            .any(|c| shot.is(x, y, *c))
    };
    let left = (0..shot.w).find(|&x| lane_colour(x)).expect("lane start");
    let right = (0..shot.w)
        .rev()
        .find(|&x| lane_colour(x))
        .expect("lane end")
        + 1;
    let (t0, t1) = dopesheet::fit(duration);
    Layout {
        ruler,
        lanes,
        axis: TimeAxis {
            t0,
            t1,
            left: left as f32 + dopesheet::NAME_W,
            width: (right - left) as f32 - dopesheet::NAME_W,
        },
    }
}

/// The geometry of the dopesheet of a fresh window, from a screenshot.
fn geometry(d: &str, s: &Session) -> (Layout, Shot) {
    let take = s.demo_copy("look");
    let shot = s.path("look.png");
    let end = s.path("look-end.take.json");
    let script = format!("0.8 screenshot {}\n1.2 quit\n", shot.display());
    s.edit_saving(d, (&take, &[]), &end, &script);
    let img = Shot::load(&shot);
    (layout(&img, demo().duration()), img)
}

fn key_tick(shot: &Shot, x: usize, y: usize) -> bool {
    (x.saturating_sub(1)..=x + 1).any(|x| {
        let [r, g, b] = shot.px(x, y);
        r > 170 && g > 170 && b > 170 && r.abs_diff(b) < 30
    })
}

#[test]
fn every_lane_shows_its_key_ticks_where_the_time_axis_puts_them() {
    let (d, s) = need_session!();
    let (lay, shot) = geometry(&d, &s);
    let take = demo();
    let effectors: Vec<Effector> = Effector::ALL
        .into_iter()
        .filter(|e| take.track(*e).is_some())
        .collect();
    assert_eq!(lay.lanes.len(), effectors.len(), "{lay:?}");
    let playhead = lay.axis.x_of(0.0);
    for (i, e) in effectors.iter().enumerate() {
        let y = lay.mid(i) as usize;
        let keys = track(&take, *e).keys();
        let mut checked = 0;
        for k in keys {
            let x = lay.axis.x_of(k.t);
            if (x - playhead).abs() < 3.0 {
                continue;
            }
            assert!(
                key_tick(&shot, x.round() as usize, y),
                "{e}: no tick for the key at {} s (x {x})",
                k.t
            );
            checked += 1;
        }
        assert!(checked > keys.len() / 2, "{e}: {checked} keys checked");
        // Between two keys far apart there is no tick.
        let gaps = keys
            .windows(2)
            .filter(|w| lay.axis.x_of(w[1].t) - lay.axis.x_of(w[0].t) > 12.0)
            .count();
        let empty = keys
            .windows(2)
            .filter(|w| lay.axis.x_of(w[1].t) - lay.axis.x_of(w[0].t) > 12.0)
            .filter(|w| {
                let x = lay.axis.x_of((w[0].t + w[1].t) / 2.0).round() as usize;
                !key_tick(&shot, x, y)
            })
            .count();
        assert_eq!(empty, gaps, "{e}: ticks only at keys");
    }
}

#[test]
fn ctrl_wheel_over_the_timeline_zooms_the_time_axis() {
    let (d, s) = need_session!();
    let (lay, _) = geometry(&d, &s);
    let take = s.demo_copy("zoom");
    let (a, b) = (s.path("a.png"), s.path("b.png"));
    let (x, y) = (lay.axis.x_of(4.0), lay.mid(1));
    s.edit_saving(
        &d,
        (&take, &[]),
        &s.path("zoom-end.take.json"),
        &format!(
            "0.5 mouse-move {x} {y}\n0.8 screenshot {}\n1.0 keydown ctrl\n1.1 scroll 3\n1.2 keyup ctrl\n1.6 screenshot {}\n1.9 quit\n",
            a.display(),
            b.display()
        ),
    );
    let (a, b) = (Shot::load(&a), Shot::load(&b));
    let ruler_differs = (lay.ruler.0..lay.ruler.1)
        .flat_map(|y| (lay.axis.left as usize..a.w).map(move |x| (x, y)))
        .filter(|&(x, y)| a.px(x, y) != b.px(x, y))
        .count();
    assert!(
        ruler_differs > 50,
        "the ruler's labels changed: {ruler_differs} px"
    );
    // Zoomed in, fewer keys fit: fewer tick columns in the right hand's lane.
    let columns = |img: &Shot| {
        let y = lay.mid(1) as usize;
        (lay.axis.left as usize..a.w - 1)
            .filter(|&x| key_tick(img, x, y) && !key_tick(img, x - 1, y))
            .count()
    };
    let (before, after) = (columns(&a), columns(&b));
    assert!(
        after * 3 < before * 2,
        "zoomed in: {after} tick groups after, {before} before"
    );
}

#[test]
fn a_dragged_segment_marker_sets_the_segment_of_the_next_overwrite() {
    let (d, s) = need_session!();
    let (lay, _) = geometry(&d, &s);
    let take = s.demo_copy("seg");
    let end = s.path("seg-end.take.json");
    let x = |t: f64| lay.axis.x_of(t);
    let y = lay.mid(3);
    // Segment 0.5 s .. 1.5 s by keys, the playhead back to 0, then both markers dragged to
    // 1.0 s and 2.5 s; the right hand recorded (held still by the mouse) into it.
    let mut script = String::from("0.4 key right\n0.42 key right\n0.44 key right\n0.46 key right\n0.48 key right\n0.5 key 1\n0.55 key shift+right\n0.6 key 2\n0.65 key home\n");
    script += &format!(
        "0.8 mouse-move {} {y}\n0.85 mouse-down left\n0.9 mouse-move {} {y}\n0.95 mouse-move {} {y}\n1.0 mouse-up left\n",
        x(0.5),
        x(0.8),
        x(1.0)
    );
    script += &format!(
        "1.2 mouse-move {} {y}\n1.25 mouse-down left\n1.3 mouse-move {} {y}\n1.35 mouse-move {} {y}\n1.4 mouse-up left\n",
        x(1.5),
        x(2.0),
        x(2.5)
    );
    script += "1.6 key tab\n1.65 key tab\n1.8 key r\n4.0 key f\n4.3 quit\n";
    s.edit_saving(&d, (&take, &[]), &end, &script);
    let base = demo();
    let before = track(&base, Effector::RightHand);
    let saved = take_file::load(&end).expect("saved");
    let after = track(&saved, Effector::RightHand);
    let outside = |t: &Track, a: f64, b: f64| -> Vec<airpuppet::core::Key> {
        t.keys()
            .iter()
            .filter(|k| k.t < a - 1e-6 || k.t > b + 1e-6)
            .copied()
            .collect()
    };
    assert_eq!(
        outside(after, 1.0, 2.5),
        outside(before, 1.0, 2.5),
        "only the dragged segment [1.0, 2.5] was overwritten"
    );
    let inside: Vec<_> = after
        .keys()
        .iter()
        .filter(|k| k.t >= 1.0 - 1e-6 && k.t <= 2.5 + 1e-6)
        .collect();
    assert!(inside.len() >= 2, "{} keys inside", inside.len());
    assert!(
        (inside[0].t - 1.0).abs() < 1e-6,
        "starts at {}",
        inside[0].t
    );
    assert!(
        (inside[inside.len() - 1].t - 2.5).abs() < 0.02,
        "ends at {}",
        inside[inside.len() - 1].t
    );
    // The mouse did not move the effector: the overwrite holds still.
    assert!(inside
        .iter()
        .all(|k| (k.pos - inside[0].pos).length() < 1e-6));
}

/// The right hand's keys whose ticks a box from `t_a` to `t_b` covers, and a press position
/// on an empty stretch of the lane near each end.
fn box_around(keys: &Track, axis: &TimeAxis, t_a: f64, t_b: f64) -> (f32, f32, Vec<usize>) {
    let clear = |x: f32| keys.keys().iter().all(|k| (axis.x_of(k.t) - x).abs() > 6.0);
    let find = |t: f64| {
        let x0 = axis.x_of(t);
        (0..40)
            .flat_map(|i| [x0 + i as f32, x0 - i as f32])
            .find(|x| clear(*x))
            .expect("an empty stretch of lane")
    };
    let (xa, xb) = (find(t_a), find(t_b));
    let (ta, tb) = (axis.t_of(xa), axis.t_of(xb));
    let idx = (0..keys.len())
        .filter(|&i| keys.keys()[i].t >= ta && keys.keys()[i].t <= tb)
        .collect();
    (xa, xb, idx)
}

#[test]
fn box_selected_keys_move_by_the_drag_delete_and_undo() {
    let (d, s) = need_session!();
    let (lay, _) = geometry(&d, &s);
    let base = demo();
    let rh = track(&base, Effector::RightHand);
    let (xa, xb, idx) = box_around(rh, &lay.axis, 2.0, 3.0);
    assert!(idx.len() >= 3, "{} keys in the box", idx.len());
    let y = lay.mid(1);
    let box_script = format!(
        "0.8 mouse-move {xa} {}\n0.85 mouse-down left\n0.9 mouse-move {} {}\n0.95 mouse-move {xb} {}\n1.0 mouse-up left\n",
        y - 5.0,
        (xa + xb) / 2.0,
        y,
        y + 5.0
    );
    // Drag the middle selected key right by less than the room before the next key.
    let last = *idx.last().expect("selected");
    let room = rh.keys()[last + 1].t - rh.keys()[last].t - MIN_GAP;
    let dx = (room / lay.axis.per_point() * 0.6).min(10.0) as f32;
    let grab = lay.axis.x_of(rh.keys()[idx[idx.len() / 2]].t);
    // The box, then an edit, Shift+S (the edited take), Ctrl+Z (saved on exit).
    let edit = |name: &str, then: &str| -> (Take, Take) {
        let at = s.demo_copy(name);
        let undone = s.path(&format!("{name}-undone.take.json"));
        s.edit_saving(
            &d,
            (&at, &[]),
            &undone,
            &format!("{box_script}{then}1.7 key shift+s\n2.0 key ctrl+z\n2.3 quit\n"),
        );
        let edited = take_file::load(&at).expect("saved after the edit");
        (edited, take_file::load(&undone).expect("undone"))
    };
    let (moved, back) = edit(
        "moved",
        &format!(
            "1.2 mouse-move {grab} {y}\n1.25 mouse-down left\n1.3 mouse-move {} {y}\n1.35 mouse-move {} {y}\n1.4 mouse-up left\n",
            grab + dx / 2.0,
            grab + dx
        ),
    );
    let dt = dx as f64 * lay.axis.per_point();
    let m = track(&moved, Effector::RightHand);
    assert_eq!(m.len(), rh.len());
    for (i, (a, b)) in rh.keys().iter().zip(m.keys()).enumerate() {
        if idx.contains(&i) {
            assert!(
                (b.t - a.t - dt).abs() < 2e-4,
                "key {i} moved by {} s, the drag by {dt} s",
                b.t - a.t
            );
            assert_eq!((a.pos, a.rot), (b.pos, b.rot));
        } else {
            assert_eq!(a, b, "key {i} not selected, untouched");
        }
    }
    for e in Effector::ALL {
        if e != Effector::RightHand {
            assert_eq!(moved.track(e), base.track(e), "{e} untouched");
        }
    }
    assert_eq!(back.track(Effector::RightHand), Some(rh), "Ctrl+Z restores");
    // The same box, then Delete.
    let (deleted, back) = edit("deleted", "1.3 key delete\n");
    let kept: Vec<_> = rh
        .keys()
        .iter()
        .enumerate()
        .filter(|(i, _)| !idx.contains(i))
        .map(|(_, k)| *k)
        .collect();
    assert_eq!(track(&deleted, Effector::RightHand).keys(), kept.as_slice());
    assert_eq!(back.track(Effector::RightHand), Some(rh), "Ctrl+Z restores");
}
