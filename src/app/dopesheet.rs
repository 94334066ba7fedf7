//! The timeline as a dopesheet: a time ruler whose labels adapt to the zoom, one lane per
//! effector track (key ticks, the selected lane highlighted), the segment as a band and the
//! playhead across every lane; Ctrl+wheel zoom around the pointer, wheel and middle-drag pan,
//! Fit; the playhead and segment markers dragged directly; keys selected by click,
//! Shift+click and box, dragged in time and deleted. Builds widgets and returns [`Action`]s;
//! the view and the key selection are its own state. Must not edit the document itself.

use std::collections::{BTreeMap, BTreeSet};

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};

use super::editor::{Action, Editor};
use crate::core::Effector;
use crate::editor::document::{KeySelection, LaneId};
use crate::editor::Command;
use crate::gpu::ui::Backdrop;

/// Height of the time ruler, points.
pub const RULER_H: f32 = 18.0;
/// Height of one lane, points.
pub const LANE_H: f32 = 16.0;
/// Width of the lane names at the left, points.
pub const NAME_W: f32 = 92.0;
/// Background of even / odd lanes and of the selected lane (tests find the lanes by these).
pub const LANE_EVEN: Color32 = Color32::from_rgb(26, 30, 42);
pub const LANE_ODD: Color32 = Color32::from_rgb(31, 36, 50);
pub const LANE_SELECTED: Color32 = Color32::from_rgb(44, 52, 76);
/// Background of the ruler.
pub const RULER_BG: Color32 = Color32::from_rgb(18, 20, 27);
/// A key tick, and a selected one.
pub const KEY_TICK: Color32 = Color32::from_rgb(205, 205, 205);
pub const KEY_SELECTED: Color32 = Color32::from_rgb(255, 150, 40);
const SEGMENT: Color32 = Color32::from_rgb(255, 184, 26);
/// Frames per second of the ruler's frame labels.
pub const FPS: f64 = 30.0;
/// How close (points) the pointer must be to a key, the playhead or a marker to take it.
const PICK: f32 = 4.0;
/// Zoom factor per wheel notch with Ctrl.
const ZOOM_STEP: f64 = 0.8;
/// The shortest visible span, seconds.
const MIN_SPAN: f64 = 0.05;

/// Seconds <-> points across the lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeAxis {
    pub t0: f64,
    pub t1: f64,
    pub left: f32,
    pub width: f32,
}

impl TimeAxis {
    pub fn x_of(&self, t: f64) -> f32 {
        self.left + ((t - self.t0) / (self.t1 - self.t0).max(1e-9)) as f32 * self.width
    }

    pub fn t_of(&self, x: f32) -> f64 {
        self.t0 + ((x - self.left) / self.width.max(1.0)) as f64 * (self.t1 - self.t0)
    }

    /// The seconds one point spans.
    pub fn per_point(&self) -> f64 {
        (self.t1 - self.t0) / self.width.max(1.0) as f64
    }
}

/// The view fitting a take of `duration` seconds (a little margin at the end).
pub fn fit(duration: f64) -> (f64, f64) {
    (0.0, duration.max(1.0) * 1.02)
}

/// The label step of the ruler: the smallest "nice" step (seconds, or frames at [`FPS`])
/// whose labels are at least `min_points` apart.
pub fn label_step(per_point: f64, min_points: f32, frames: bool) -> f64 {
    const SECONDS: [f64; 19] = [
        0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 30.0, 60.0, 120.0, 300.0,
        600.0, 900.0, 1800.0, 3600.0,
    ];
    const FRAMES: [f64; 14] = [
        1.0, 2.0, 5.0, 10.0, 15.0, 30.0, 60.0, 150.0, 300.0, 900.0, 1800.0, 4500.0, 9000.0, 27000.0,
    ];
    let want = per_point * min_points as f64;
    if frames {
        FRAMES
            .iter()
            .map(|f| f / FPS)
            .find(|&s| s >= want)
            .unwrap_or(FRAMES[FRAMES.len() - 1] / FPS)
    } else {
        SECONDS
            .iter()
            .copied()
            .find(|&s| s >= want)
            .unwrap_or(SECONDS[SECONDS.len() - 1])
    }
}

/// A ruler label: `1.5 s`, `12 s`, `2:05`, or a frame number.
pub fn label(t: f64, step: f64, frames: bool) -> String {
    if frames {
        return format!("{}", (t * FPS).round() as i64);
    }
    if step < 0.1 {
        format!("{t:.2} s")
    } else if step < 1.0 {
        format!("{t:.1} s")
    } else if t >= 60.0 {
        let s = t.round() as i64;
        format!("{}:{:02}", s / 60, s % 60)
    } else {
        format!("{t:.0} s")
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Drag {
    Playhead,
    SegmentStart,
    SegmentEnd,
    /// Selected keys, grabbed at time `from`.
    Keys {
        from: f64,
    },
    /// A selection box from this point (`add`: Shift was held).
    Box {
        from: Pos2,
        add: bool,
    },
    Pan,
}

/// The dopesheet's own state: the visible time range, the selected keys, a drag.
#[derive(Debug, Default)]
pub struct Dopesheet {
    /// Visible time range; `None` fits the take.
    view: Option<(f64, f64)>,
    /// Ruler labels in frames at [`FPS`] instead of seconds.
    pub frames: bool,
    selection: BTreeMap<LaneId, BTreeSet<usize>>,
    /// The take version the selection belongs to.
    selection_of: u64,
    /// A key move was asked for: the next version keeps the selection (same indices).
    moved: bool,
    drag: Option<Drag>,
    /// The pointer's time in a drag (keys, markers).
    drag_t: f64,
    drag_box_to: Pos2,
}

impl Dopesheet {
    /// The visible range for a take of `duration` seconds.
    pub fn view(&self, duration: f64) -> (f64, f64) {
        self.view.unwrap_or_else(|| fit(duration))
    }

    pub fn fit(&mut self) {
        self.view = None;
    }

    /// The selected keys, as the session's commands take them.
    pub fn selection(&self) -> KeySelection {
        self.selection
            .iter()
            .filter(|(_, k)| !k.is_empty())
            .map(|(l, k)| (*l, k.iter().copied().collect()))
            .collect()
    }

    pub fn has_selection(&self) -> bool {
        self.selection.values().any(|k| !k.is_empty())
    }

    /// Zooms by `factor` (< 1 zooms in) around time `at`.
    pub fn zoom(&mut self, duration: f64, at: f64, factor: f64) {
        let (t0, t1) = self.view(duration);
        let span = ((t1 - t0) * factor).clamp(MIN_SPAN, fit(duration).1 * 20.0);
        let u = ((at - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let start = at - u * span;
        self.view = Some((start, start + span));
    }

    /// Moves the view by `dt` seconds.
    pub fn pan(&mut self, duration: f64, dt: f64) {
        let (t0, t1) = self.view(duration);
        self.view = Some((t0 + dt, t1 + dt));
    }

    /// Forgets a selection made on another version of the take (an undo, a new recording),
    /// keeping it across the key move it asked for itself.
    fn follow_version(&mut self, version: u64) {
        if version != self.selection_of {
            if !self.moved {
                self.selection.clear();
            }
            self.moved = false;
            self.selection_of = version;
        }
    }
}

/// The lanes drawn: each effector with a track, in Tab order, and under it (unless
/// `compact`) one lane per layer track of that effector, bottom layer first.
pub fn lanes(ed: &Editor, compact: bool) -> Vec<LaneId> {
    let take = ed.take();
    let mut out = Vec::new();
    for e in Effector::ALL {
        let layered = (0..take.layers().len()).filter(|&i| take.layers()[i].track(e).is_some());
        let layered: Vec<usize> = if compact {
            Vec::new()
        } else {
            layered.collect()
        };
        if take.track(e).is_some() || !layered.is_empty() {
            out.push(LaneId::base(e));
        }
        out.extend(layered.into_iter().map(|i| LaneId {
            effector: e,
            layer: Some(i),
        }));
    }
    out
}

/// Height of the dopesheet (ruler and lanes) for `lanes` lanes, points.
pub fn height(lanes: usize) -> f32 {
    RULER_H + LANE_H * lanes.max(1) as f32
}

/// The dopesheet: ruler and lanes in the width available. `compact` (the VR panel): no key
/// selection; a press on a lane selects it and scrubs. Lane and ruler backgrounds go to
/// `backdrops` when given (cleared by the renderer), else are painted.
pub fn show(
    ui: &mut egui::Ui,
    ed: &Editor,
    ds: &mut Dopesheet,
    out: &mut Vec<Action>,
    mut deferred: Option<&mut super::ui::Deferred>,
    compact: bool,
) {
    ds.follow_version(ed.take_version());
    let lanes = lanes(ed, compact);
    let duration = ed.take().duration().max(0.0);
    let width = ui.available_width().max(NAME_W + 50.0);
    let (rect, resp) = ui.allocate_exact_size(
        Vec2::new(width, height(lanes.len())),
        Sense::click_and_drag(),
    );
    let painter = ui.painter_at(rect);
    let (t0, t1) = ds.view(duration);
    let axis = TimeAxis {
        t0,
        t1,
        left: rect.left() + NAME_W,
        width: rect.width() - NAME_W,
    };
    let ruler = Rect::from_min_size(rect.min, Vec2::new(rect.width(), RULER_H));
    let lane_rect = |i: usize| {
        Rect::from_min_size(
            Pos2::new(rect.left(), rect.top() + RULER_H + LANE_H * i as f32),
            Vec2::new(rect.width(), LANE_H),
        )
    };
    // The selected effector's lane on the selected layer (its base lane when that layer has
    // no track for it).
    let selected_lane = ed.doc().selected.map(|effector| {
        let on_layer = LaneId {
            effector,
            layer: ed.doc().target(),
        };
        if lanes.contains(&on_layer) {
            on_layer
        } else {
            LaneId::base(effector)
        }
    });
    let mut fill = |r: Rect, c: Color32| match deferred.as_deref_mut() {
        Some(d) => d.backdrops.push(Backdrop { rect: r, colour: c }),
        None => {
            painter.rect_filled(r, 0.0, c);
        }
    };
    fill(ruler, RULER_BG);
    for (i, lane) in lanes.iter().enumerate() {
        let bg = if Some(*lane) == selected_lane {
            LANE_SELECTED
        } else if i % 2 == 0 {
            LANE_EVEN
        } else {
            LANE_ODD
        };
        fill(lane_rect(i), bg);
    }
    let lanes_area = Rect::from_min_max(
        Pos2::new(axis.left, ruler.bottom()),
        Pos2::new(rect.right(), rect.bottom()),
    );
    // The ruler and each lane clipped to themselves, so each is a panel of its own for the
    // renderer's cache (a lane's ticks are drawn again only when they change).
    draw_ruler(&painter.with_clip_rect(ruler), &axis, ruler, ds.frames);
    // The segment band across every lane.
    let (seg_start, seg_end) = (ed.doc().segment_start, ed.doc().segment_end);
    let marker_t = |which: Drag, t: f64| if ds.drag == Some(which) { ds.drag_t } else { t };
    if let Some(s) = seg_start {
        let s = marker_t(Drag::SegmentStart, s);
        let e = seg_end.map(|e| marker_t(Drag::SegmentEnd, e));
        let x0 = axis.x_of(s).max(lanes_area.left());
        let x1 = e.map_or(lanes_area.right(), |e| axis.x_of(e).min(lanes_area.right()));
        if x1 > x0 {
            let band = Rect::from_min_max(
                Pos2::new(x0, lanes_area.top()),
                Pos2::new(x1, lanes_area.bottom()),
            );
            painter.rect_filled(band, 0.0, Color32::from_rgba_unmultiplied(255, 184, 26, 40));
        }
        for t in std::iter::once(s).chain(e) {
            let x = axis.x_of(t);
            if (lanes_area.left()..=lanes_area.right()).contains(&x) {
                painter.line_segment(
                    [Pos2::new(x, ruler.top()), Pos2::new(x, lanes_area.bottom())],
                    Stroke::new(2.0, SEGMENT),
                );
            }
        }
    }
    // Lane names and key ticks.
    let dragging_keys = match ds.drag {
        Some(Drag::Keys { from }) => Some(ds.drag_t - from),
        _ => None,
    };
    for (i, lane) in lanes.iter().enumerate() {
        let r = lane_rect(i);
        let painter = painter.with_clip_rect(r);
        let bright = Some(*lane) == selected_lane;
        let (name, colour) = match lane
            .layer
            .and_then(|l| ed.take().layers().get(l).map(|x| (l, x)))
        {
            None => (
                lane.effector.name().to_string(),
                Color32::from_gray(if bright { 240 } else { 170 }),
            ),
            Some((l, layer)) => {
                let c = super::layer_ui::layer_colour(l);
                let c = if layer.muted {
                    c.gamma_multiply(0.35)
                } else {
                    c
                };
                (format!("  {}", layer.name), c)
            }
        };
        if let Some(l) = lane.layer {
            // The layer's colour as a bar at the lane's left edge.
            painter.rect_filled(
                Rect::from_min_size(r.min, Vec2::new(3.0, r.height())),
                0.0,
                super::layer_ui::layer_colour(l),
            );
        }
        painter.text(
            Pos2::new(r.left() + 6.0, r.center().y),
            egui::Align2::LEFT_CENTER,
            name,
            egui::FontId::proportional(11.0),
            colour,
        );
        let Some(track) = ed.take().track_in(lane.layer, lane.effector) else {
            continue;
        };
        let sel = ds.selection.get(lane);
        let ticks = tick_mesh(track.keys(), &axis, r, sel, dragging_keys);
        painter.add(egui::Shape::mesh(ticks));
    }
    let effectors: Vec<Effector> = lanes.iter().map(|l| l.effector).collect();
    super::motion_ui::dopesheet_marks(&painter, ed, &axis, &effectors, &lane_rect, ruler);
    // The playhead across the ruler and the lanes, and the box being dragged: they move every
    // frame, so they go over the (then cached) lanes when the renderer takes them.
    let mut over = Vec::new();
    let px = axis.x_of(ed.session.time());
    if (axis.left..=rect.right()).contains(&px) {
        over.push(egui::Shape::line_segment(
            [Pos2::new(px, rect.top()), Pos2::new(px, rect.bottom())],
            Stroke::new(2.0, Color32::WHITE),
        ));
    }
    if let Some(Drag::Box { from, .. }) = ds.drag {
        over.push(egui::Shape::rect_stroke(
            Rect::from_two_pos(from, ds.drag_box_to),
            0.0,
            Stroke::new(1.0, Color32::from_gray(230)),
            egui::StrokeKind::Inside,
        ));
    }
    match deferred {
        Some(d) => d
            .overlay
            .extend(over.into_iter().map(|shape| egui::epaint::ClippedShape {
                clip_rect: rect,
                shape,
            })),
        None => painter.extend(over),
    }
    interact(
        ui, ed, ds, out, &resp, &axis, ruler, lanes_area, &lanes, duration, compact,
    );
}

/// Ticks of the keys in view, one per pixel column at most, as one mesh; selected keys (moved
/// by `drag` while they are dragged) in their own colour on top.
fn tick_mesh(
    keys: &[crate::core::Key],
    axis: &TimeAxis,
    lane: Rect,
    selected: Option<&BTreeSet<usize>>,
    drag: Option<f64>,
) -> egui::Mesh {
    let mut mesh = egui::Mesh::default();
    let (top, bottom) = (lane.top() + 3.0, lane.bottom() - 3.0);
    let first = keys.partition_point(|k| k.t < axis.t0);
    let end = keys.partition_point(|k| k.t <= axis.t1);
    let per_px = axis.per_point();
    // Ticks less than a point apart (keys denser than the points across) are drawn as one
    // rectangle: no gap narrower than a point is lost, and far fewer triangles are drawn,
    // which software rasterisers pay for one by one.
    let mut run: Option<(f32, f32)> = None;
    let mut i = first;
    while i < end {
        let x = axis.x_of(keys[i].t);
        run = match run {
            Some((a, b)) if x - b < 2.0 => Some((a, x)),
            Some((a, b)) => {
                tick_run(&mut mesh, a, b, top, bottom);
                Some((x, x))
            }
            None => Some((x, x)),
        };
        // The next key at least one point to the right.
        i = first_at_or_after(keys, i + 1, end, keys[i].t + per_px);
    }
    if let Some((a, b)) = run {
        tick_run(&mut mesh, a, b, top, bottom);
    }
    let mut tick = |x: f32, colour: Color32, half: f32| {
        mesh.add_colored_rect(
            Rect::from_min_max(Pos2::new(x - half, top), Pos2::new(x + half, bottom)),
            colour,
        );
    };
    if let Some(sel) = selected {
        let dt = drag.unwrap_or(0.0);
        for &k in sel {
            if let Some(key) = keys.get(k) {
                let x = axis.x_of(key.t + dt);
                if (axis.left..=axis.left + axis.width).contains(&x) {
                    tick(x, KEY_SELECTED, 1.5);
                }
            }
        }
    }
    mesh
}

/// Key ticks at `a` to `b` (points), one point wide each, as one rectangle.
fn tick_run(mesh: &mut egui::Mesh, a: f32, b: f32, top: f32, bottom: f32) {
    mesh.add_colored_rect(
        Rect::from_min_max(Pos2::new(a - 0.5, top), Pos2::new(b + 0.5, bottom)),
        KEY_TICK,
    );
}

/// The first index in `from..end` whose key is at or after `t` (`end` if none): a galloping
/// search from `from`, since the next tick's key is usually a few keys on (a binary search over
/// the whole rest would touch a far cache line at every step, for every tick).
fn first_at_or_after(keys: &[crate::core::Key], from: usize, end: usize, t: f64) -> usize {
    let (mut lo, mut hi, mut step) = (from, from.min(end), 1);
    while hi < end && keys[hi].t < t {
        lo = hi + 1;
        hi = (hi + step).min(end);
        step *= 2;
    }
    lo + keys[lo..hi.max(lo)].partition_point(|k| k.t < t)
}

fn draw_ruler(painter: &egui::Painter, axis: &TimeAxis, ruler: Rect, frames: bool) {
    let step = label_step(axis.per_point(), 64.0, frames);
    let minor = step / 5.0;
    let first = (axis.t0.max(0.0) / minor).floor() as i64;
    let last = (axis.t1 / minor).ceil() as i64;
    for n in first..=last.min(first + 2000) {
        let t = n as f64 * minor;
        let x = axis.x_of(t);
        if x < axis.left || x > ruler.right() {
            continue;
        }
        let major = n % 5 == 0;
        let h = if major { 8.0 } else { 4.0 };
        painter.line_segment(
            [
                Pos2::new(x, ruler.bottom() - h),
                Pos2::new(x, ruler.bottom()),
            ],
            Stroke::new(1.0, Color32::from_gray(if major { 190 } else { 110 })),
        );
        if major {
            painter.text(
                Pos2::new(x + 3.0, ruler.top() + 1.0),
                egui::Align2::LEFT_TOP,
                label(t, step, frames),
                egui::FontId::monospace(10.0),
                Color32::from_gray(200),
            );
        }
    }
}

/// The nearest key of `lane` to `x` within [`PICK`] points.
fn key_at(ed: &Editor, lane: LaneId, axis: &TimeAxis, x: f32) -> Option<usize> {
    let track = ed.take().track_in(lane.layer, lane.effector)?;
    let keys = track.keys();
    let t = axis.t_of(x);
    let i = keys.partition_point(|k| k.t < t);
    [i.checked_sub(1), Some(i)]
        .into_iter()
        .flatten()
        .filter(|&k| k < keys.len())
        .map(|k| (k, (axis.x_of(keys[k].t) - x).abs()))
        .filter(|(_, d)| *d <= PICK)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
}

#[allow(clippy::too_many_arguments)]
fn interact(
    ui: &egui::Ui,
    ed: &Editor,
    ds: &mut Dopesheet,
    out: &mut Vec<Action>,
    resp: &egui::Response,
    axis: &TimeAxis,
    ruler: Rect,
    lanes_area: Rect,
    lanes: &[LaneId],
    duration: f64,
    compact: bool,
) {
    let (pointer, shift, wheel, middle_down, middle_delta) = ui.input(|i| {
        let mut wheel = (0.0f32, false);
        for e in &i.events {
            if let egui::Event::MouseWheel {
                delta, modifiers, ..
            } = e
            {
                wheel.0 += delta.y;
                wheel.1 |= modifiers.ctrl || modifiers.command;
            }
        }
        (
            i.pointer.interact_pos(),
            i.modifiers.shift,
            wheel,
            i.pointer.middle_down(),
            i.pointer.delta(),
        )
    });
    let lane_of = |y: f32| {
        let i = ((y - lanes_area.top()) / LANE_H).floor();
        (i >= 0.0)
            .then_some(i as usize)
            .and_then(|i| lanes.get(i).copied())
    };
    let hovered = resp.hovered() || resp.dragged();
    // Wheel: Ctrl zooms around the pointer, plain wheel pans.
    if hovered && wheel.0 != 0.0 {
        if let Some(p) = pointer {
            if wheel.1 {
                ds.zoom(duration, axis.t_of(p.x), ZOOM_STEP.powf(wheel.0 as f64));
            } else {
                let (t0, t1) = ds.view(duration);
                ds.pan(duration, -(wheel.0 as f64) * 0.1 * (t1 - t0));
            }
        }
    }
    // Middle-drag pans.
    if hovered && middle_down && middle_delta.x != 0.0 {
        ds.pan(duration, -(middle_delta.x as f64) * axis.per_point());
        ds.drag = Some(Drag::Pan);
    } else if ds.drag == Some(Drag::Pan) && !middle_down {
        ds.drag = None;
    }
    // A press starts a drag where the button went down, however little the pointer moves.
    let (pressed, origin, primary_down) = ui.input(|i| {
        (
            i.pointer.primary_pressed(),
            i.pointer.press_origin(),
            i.pointer.primary_down(),
        )
    });
    if let (true, Some(o), None) = (pressed, origin, ds.drag) {
        if resp.rect.contains(o) {
            ds.drag_t = axis.t_of(o.x).max(0.0);
            ds.drag_box_to = o;
            ds.drag = Some(press(
                ed, ds, axis, ruler, lanes_area, o, shift, compact, &lane_of,
            ));
        }
    }
    let Some(p) = pointer else {
        return;
    };
    let t = axis.t_of(p.x).clamp(0.0, duration);
    match ds.drag {
        Some(Drag::Playhead) => {
            out.push(Action::Edit(Command::SetTime(t)));
            if compact {
                if let Some(lane) = lane_of(p.y) {
                    if ed.doc().selected != Some(lane.effector) {
                        out.push(Action::Edit(Command::Select(lane.effector)));
                    }
                }
            }
        }
        Some(Drag::SegmentStart | Drag::SegmentEnd | Drag::Keys { .. }) => {
            ds.drag_t = axis.t_of(p.x).max(0.0)
        }
        Some(Drag::Box { .. }) => ds.drag_box_to = p,
        _ => {}
    }
    if primary_down || ds.drag.is_none() {
        return;
    }
    // Released: commit what the drag did.
    match ds.drag.take() {
        Some(Drag::SegmentStart) => out.push(Action::Edit(Command::SetSegment {
            start: Some(ds.drag_t),
            end: ed.doc().segment_end,
        })),
        Some(Drag::SegmentEnd) => out.push(Action::Edit(Command::SetSegment {
            start: ed.doc().segment_start,
            end: Some(ds.drag_t),
        })),
        Some(Drag::Keys { from }) => {
            let by = ds.drag_t - from;
            if by.abs() > axis.per_point() * 0.5 && ds.has_selection() {
                ds.moved = true;
                out.push(Action::Edit(Command::MoveKeys {
                    keys: ds.selection(),
                    by,
                }));
            }
        }
        Some(Drag::Box { from, add }) => {
            let r = Rect::from_two_pos(from, ds.drag_box_to);
            if !add {
                ds.selection.clear();
            }
            if r.width() < 2.0 && r.height() < 2.0 {
                // A click on a lane selects its effector and its layer.
                if let Some(lane) = lane_of(from.y) {
                    out.push(Action::Edit(Command::Select(lane.effector)));
                    out.push(Action::Edit(Command::SelectLayer(lane.layer)));
                }
            } else {
                let (ta, tb) = (axis.t_of(r.left()), axis.t_of(r.right()));
                for (i, lane) in lanes.iter().enumerate() {
                    let top = lanes_area.top() + LANE_H * i as f32;
                    if top + LANE_H < r.top() || top > r.bottom() {
                        continue;
                    }
                    if let Some(track) = ed.take().track_in(lane.layer, lane.effector) {
                        let keys = track.keys();
                        let a = keys.partition_point(|k| k.t < ta);
                        let b = keys.partition_point(|k| k.t <= tb);
                        ds.selection.entry(*lane).or_default().extend(a..b);
                    }
                }
                ds.selection_of = ed.take_version();
            }
        }
        Some(Drag::Pan) | Some(Drag::Playhead) | None => {}
    }
}

/// What a primary press at `p` starts.
#[allow(clippy::too_many_arguments)]
fn press(
    ed: &Editor,
    ds: &mut Dopesheet,
    axis: &TimeAxis,
    ruler: Rect,
    lanes_area: Rect,
    p: Pos2,
    shift: bool,
    compact: bool,
    lane_of: &dyn Fn(f32) -> Option<LaneId>,
) -> Drag {
    if compact || ruler.contains(p) || p.x < axis.left {
        return Drag::Playhead;
    }
    let near = |t: f64| (axis.x_of(t) - p.x).abs() <= PICK;
    if near(ed.session.time()) {
        return Drag::Playhead;
    }
    if let Some(s) = ed.doc().segment_start.filter(|s| near(*s)) {
        ds.drag_t = s;
        return Drag::SegmentStart;
    }
    if let Some(e) = ed.doc().segment_end.filter(|e| near(*e)) {
        ds.drag_t = e;
        return Drag::SegmentEnd;
    }
    if let Some(lane) = lane_of(p.y).filter(|_| lanes_area.contains(p)) {
        if let Some(k) = key_at(ed, lane, axis, p.x) {
            let set = ds.selection.entry(lane).or_default();
            let was = set.contains(&k);
            if shift {
                if was {
                    set.remove(&k);
                    return Drag::Box { from: p, add: true };
                }
                set.insert(k);
            } else if !was {
                ds.selection.clear();
                ds.selection.entry(lane).or_default().insert(k);
            }
            ds.selection_of = ed.take_version();
            return Drag::Keys {
                from: axis.t_of(p.x),
            };
        }
    }
    Drag::Box {
        from: p,
        add: shift,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_galloping_search_finds_what_a_binary_search_finds() {
        let keys: Vec<crate::core::Key> = (0..300)
            .map(|i| {
                let t = (i as f64 * 0.37).sin().abs() * 0.04 + i as f64 * 0.05;
                crate::core::Key::new(t, glam::DVec3::ZERO, glam::DQuat::IDENTITY)
            })
            .collect();
        for from in [0, 1, 7, 150, 299, 300] {
            for end in [from, (from + 5).min(300), 300] {
                for t in [-1.0, 0.0, 0.31, 2.5, 7.77, 14.9, 20.0] {
                    let want = from + keys[from..end].partition_point(|k| k.t < t);
                    assert_eq!(super::first_at_or_after(&keys, from, end, t), want);
                }
            }
        }
    }

    use super::*;

    #[test]
    fn the_axis_maps_both_ways_and_the_ruler_adapts_to_the_zoom() {
        let a = TimeAxis {
            t0: 2.0,
            t1: 6.0,
            left: 100.0,
            width: 400.0,
        };
        assert_eq!(a.x_of(2.0), 100.0);
        assert_eq!(a.x_of(6.0), 500.0);
        assert!((a.t_of(a.x_of(3.7)) - 3.7).abs() < 1e-6);
        // 4 s over 400 points: labels every 1 s; zoomed ten times, every 0.1 s.
        assert_eq!(label_step(a.per_point(), 64.0, false), 1.0);
        assert_eq!(label_step(a.per_point() / 10.0, 64.0, false), 0.1);
        // Frames at 30 fps: 64 points hold 19.2 frames -> labels every 30 frames.
        assert_eq!(label_step(a.per_point(), 64.0, true) * FPS, 30.0);
        assert_eq!(label(1.25, 0.05, false), "1.25 s");
        assert_eq!(label(125.0, 5.0, false), "2:05");
        assert_eq!(label(1.0, 1.0 / 30.0, true), "30");
    }

    #[test]
    fn zoom_keeps_the_time_under_the_pointer_and_fit_resets() {
        let mut ds = Dopesheet::default();
        let (t0, t1) = ds.view(10.0);
        assert_eq!((t0, t1), fit(10.0));
        let at = 4.0;
        let u = (at - t0) / (t1 - t0);
        ds.zoom(10.0, at, 0.5);
        let (a, b) = ds.view(10.0);
        assert!(((b - a) - (t1 - t0) * 0.5).abs() < 1e-9);
        assert!(
            ((at - a) / (b - a) - u).abs() < 1e-9,
            "the pointer's time stays put"
        );
        ds.pan(10.0, 1.0);
        assert!((ds.view(10.0).0 - (a + 1.0)).abs() < 1e-12);
        ds.fit();
        assert_eq!(ds.view(10.0), fit(10.0));
    }
}
