//! Trajectory paths on the GPU: the points buffer with every path at each level of detail
//! (re-uploaded only when the take's generation changes, unchanged paths keep their levels),
//! and the recording of the path strips and their markers (the contact marks in `contacts`).
//! Must not know the layer cache.

use ash::vk;
use glam::Mat4;
use gpu_allocator::MemoryLocation;

use super::super::buffer::Buffer;
use super::super::device::Device;
use super::super::error::{GpuError, GpuResult};
use super::super::lod;
use super::super::pipeline::{PATH_BINDINGS, PATH_POINT_BYTES, PUSH_STAGES};
use super::super::scene::{self, FrameInput, Trajectories};
use super::draw::{LinePush, PathPush, MODE_DISC, MODE_DOTS};
use super::{FrameUniforms, Renderer, FADED_HALF_WIDTH, PATH_HALF_WIDTH};

/// Marker lists longer than this are not drawn as dots (a long dense recording would cover its
/// path with them).
const MAX_DOTS: u32 = 5000;
/// Key dots and time ticks (linear RGB, opacity).
const KEY_DOT_COLOUR: [f32; 4] = [0.92, 0.92, 0.95, 1.0];
const TICK_COLOUR: [f32; 4] = [0.35, 0.35, 0.4, 1.0];

/// Which paths [`Renderer::draw_paths`] draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum PathsDrawn {
    All,
    /// All but the live one ([`PathBuffer::live`]): the cached layer's.
    Cached,
    /// The live one only, drawn over the cached layer each frame.
    Live,
}

/// One level of detail of a path in the points buffer.
#[derive(Clone, Copy, Debug)]
struct LevelRange {
    /// Distance to the full path, metres.
    tolerance: f32,
    first: u32,
    count: u32,
}

/// Where a path's points (at every level of detail) and keys live in the points buffer.
#[derive(Clone, Debug)]
struct PathRange {
    effector: crate::core::Effector,
    /// Full detail first, then coarser.
    levels: Vec<LevelRange>,
    tolerances: Vec<f32>,
    bounds: Option<lod::Bounds>,
    keys_first: u32,
    keys_count: u32,
    /// The faint path of the motion below the selected layer.
    below: bool,
    /// The whole-second ticks, then the tenths (see `TrajectoryPath`).
    seconds_first: u32,
    seconds_count: u32,
    tenths_first: u32,
    tenths_count: u32,
}

/// The points buffer and where each path lies in it.
pub(super) struct PathBuffer {
    pub(super) points: Buffer,
    ranges: Vec<PathRange>,
    /// Per path of the last upload: its points and their levels of detail.
    levels: Vec<(crate::core::Effector, Vec<[f32; 4]>, Vec<lod::Level>)>,
    /// The take generation uploaded, and the effector and layer of its path below.
    pub(super) generation: Option<(u64, Option<(crate::core::Effector, usize)>)>,
    /// The path uploaded as changing from frame to frame ([`Trajectories::live`]).
    pub(super) live: Option<crate::core::Effector>,
    /// Incremented on every upload that changed a path other than the live one (or which one
    /// is live): the cached layer, which holds the others, depends on it.
    pub(super) rest_version: u64,
    /// Incremented on every points upload (descriptor sets compare with it).
    pub(super) version: u64,
    pub(super) uploads: u64,
}

impl PathBuffer {
    pub(super) fn new(device: &std::sync::Arc<Device>) -> GpuResult<PathBuffer> {
        Ok(PathBuffer {
            points: Buffer::new(
                device,
                16,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::GpuOnly,
                "trajectory points (empty)",
            )?,
            ranges: Vec::new(),
            levels: Vec::new(),
            generation: None,
            live: None,
            rest_version: 0,
            version: 1,
            uploads: 0,
        })
    }

    /// Whether `trajectories` are the ones uploaded.
    pub(super) fn holds(&self, trajectories: &Trajectories) -> bool {
        self.generation == Some((trajectories.generation, trajectories.below_of()))
    }

    /// The full-detail points of `effector`'s path (not the path below) that cover
    /// `[start, end]`: from the last at or before `start` to the first at or after `end`, as
    /// their first index in the points buffer and their count (none when the path does not
    /// reach the span).
    pub(super) fn span(
        &self,
        effector: crate::core::Effector,
        start: f64,
        end: f64,
    ) -> Option<(u32, u32)> {
        if !(start.is_finite() && end.is_finite()) || end < start {
            return None;
        }
        // `ranges` and `levels` are pushed together, one entry per path.
        let i = self
            .ranges
            .iter()
            .position(|r| !r.below && r.effector == effector)?;
        let (points, full) = (&self.levels.get(i)?.1, self.ranges[i].levels.first()?);
        let t = |p: &[f32; 4]| p[3] as f64;
        if points.len() < 2 || t(points.last()?) < start || t(&points[0]) > end {
            return None;
        }
        let a = points.partition_point(|p| t(p) <= start).saturating_sub(1);
        let b = points.partition_point(|p| t(p) < end).min(points.len() - 1);
        (b > a).then_some((full.first + a as u32, (b - a + 1) as u32))
    }

    /// Whether `effector` has a path (not the path below) in the points buffer.
    pub(super) fn has_path(&self, effector: crate::core::Effector) -> bool {
        self.ranges
            .iter()
            .any(|r| !r.below && r.effector == effector)
    }
}

impl Renderer {
    /// The frame's trajectories when they are the ones in the points buffer.
    fn uploaded<'a>(&self, input: &FrameInput<'a>) -> Option<&'a Trajectories> {
        input.trajectories.filter(|tr| self.paths.holds(tr))
    }

    /// Replaces the trajectory points when `trajectories.generation` differs from the last
    /// upload (waits for the device to be idle first, since in-flight frames read them).
    pub(super) fn sync_trajectories(
        &mut self,
        trajectories: Option<&Trajectories>,
    ) -> GpuResult<()> {
        let Some(tr) = trajectories else {
            return Ok(());
        };
        if self.paths.holds(tr) {
            return Ok(());
        }
        // Two points of padding at both ends: the path pipeline's vertex bindings start up to
        // 24 bytes before a level's first point and read 16 bytes past its last.
        const PAD: [[f32; 4]; 2] = [[0.0; 4]; 2];
        let mut data: Vec<[f32; 4]> = Vec::with_capacity(tr.point_count() * 4);
        data.extend_from_slice(&PAD);
        let mut paths = Vec::new();
        // A path equal to one of the last upload (a recording in progress changes one) keeps
        // its levels of detail.
        let mut previous = std::mem::take(&mut self.paths.levels);
        let below = tr.below.as_ref().map(|(_, _, p)| p);
        let mut rest_changed = tr.live != self.paths.live
            || previous.len() != tr.paths.len() + usize::from(below.is_some());
        for (p, is_below) in tr
            .paths
            .iter()
            .map(|p| (p, false))
            .chain(below.map(|p| (p, true)))
        {
            let levels_of_p = match previous
                .iter()
                .position(|(e, points, _)| *e == p.effector && *points == p.points)
            {
                Some(i) => previous.swap_remove(i).2,
                None => {
                    rest_changed |= is_below || tr.live != Some(p.effector);
                    lod::levels(&p.points)
                }
            };
            let mut levels = Vec::new();
            for level in &levels_of_p {
                levels.push(LevelRange {
                    tolerance: level.tolerance,
                    first: data.len() as u32,
                    count: level.points.len() as u32,
                });
                data.extend_from_slice(&level.points);
            }
            self.paths
                .levels
                .push((p.effector, p.points.clone(), levels_of_p));
            let keys_first = data.len() as u32;
            data.extend_from_slice(&p.keys);
            let seconds_first = data.len() as u32;
            data.extend_from_slice(&p.seconds);
            let tenths_first = data.len() as u32;
            data.extend_from_slice(&p.tenths);
            paths.push(PathRange {
                effector: p.effector,
                tolerances: levels.iter().map(|l| l.tolerance).collect(),
                levels,
                bounds: lod::Bounds::of(&p.points),
                keys_first,
                keys_count: p.keys.len() as u32,
                below: is_below,
                seconds_first,
                seconds_count: p.seconds.len() as u32,
                tenths_first,
                tenths_count: p.tenths.len() as u32,
            });
        }
        data.extend_from_slice(&PAD);
        if data.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(GpuError::Invalid("a trajectory point is not finite".into()));
        }
        let buffer = Buffer::with_data(
            &self.device,
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::VERTEX_BUFFER,
            bytemuck::cast_slice(&data),
            "trajectory points",
        )?;
        self.device.wait_idle()?;
        self.paths.points = buffer;
        self.paths.ranges = paths;
        self.paths.generation = Some((tr.generation, tr.below_of()));
        self.paths.live = tr.live;
        if rest_changed {
            self.paths.rest_version += 1;
        }
        self.paths.version += 1;
        self.paths.uploads += 1;
        Ok(())
    }

    /// Records the path strips. Full paths: every path
    /// in inspection mode, else only the selected one; the others, and the path of the motion
    /// below the selected layer, are drawn faded underneath.
    /// Each path is drawn at the coarsest level of detail that stays within
    /// [`lod::MAX_ERROR_PX`] of the full path through this frame's `clip_from_world`.
    ///
    /// # Safety
    /// `cmd` is recording inside a pass begun by [`Renderer::begin_pass`].
    pub(super) unsafe fn draw_paths(
        &self,
        cmd: vk::CommandBuffer,
        input: &FrameInput<'_>,
        frame: &FrameUniforms,
        which: PathsDrawn,
    ) {
        let Some(tr) = self.uploaded(input) else {
            return;
        };
        let is_live = |r: &PathRange| !r.below && self.paths.live == Some(r.effector);
        // The others first, then the live path over them (so that a frame drawn directly and
        // one drawn from the cached layer of the others look the same).
        let parts: &[bool] = match which {
            PathsDrawn::All => &[false, true],
            PathsDrawn::Cached => &[false],
            PathsDrawn::Live => &[true],
        };
        if !self
            .paths
            .ranges
            .iter()
            .any(|r| parts.contains(&is_live(r)))
        {
            return;
        }
        let d = &self.device.raw;
        let view = &input.view;
        let duration = tr.duration.max(1e-6) as f32;
        let (seg_on, seg_start, seg_end) = match view.segment {
            Some((s, e)) => (1.0, s as f32, if e < 0.0 { -1.0 } else { e as f32 }),
            None => (0.0, 0.0, -1.0),
        };
        let full = |e| view.inspect || view.selected == Some(e);
        let bg = input.background;
        let clip_from_world = Mat4::from_cols_array(&frame.clip_from_world);
        let (width, height) = (frame.viewport[0], frame.viewport[1]);
        let push_path = |r: &PathRange, faded: bool| {
            let ppm = r
                .bounds
                .and_then(|b| lod::pixels_per_metre(clip_from_world, width, height, &b));
            let Some(level) = r.levels.get(lod::choose(&r.tolerances, ppm)) else {
                return;
            };
            if level.count < 2 {
                return;
            }
            let highlighted = !faded && (view.inspect || view.selected == Some(r.effector));
            // A path drag's span replaces the segment's highlight on its path.
            let dragged = view
                .drag_span
                .filter(|d| !faded && d.0 == r.effector)
                .map(|(_, a, b)| (a as f32, b as f32));
            let (colour, on, times) = match dragged {
                Some((a, b)) => (scene::DRAG_HIGHLIGHT, 1.0, (a, b)),
                None => (
                    scene::SEGMENT_HIGHLIGHT,
                    if highlighted { seg_on } else { 0.0 },
                    (seg_start, seg_end),
                ),
            };
            // Faded paths are mixed towards the background rather than made transparent, so
            // that overlapping segments do not darken; the mix is linear in the colour, so the
            // gradient's ends and the highlight are mixed here.
            let fade = if faded { scene::FADE } else { 0.0 };
            let mixed = |c: [f32; 3], a: f32| {
                let m = |i: usize| c[i] + (bg[i] - c[i]) * fade;
                [m(0), m(1), m(2), a]
            };
            let push = PathPush {
                colour0: mixed(scene::PATH_START, 1.0),
                colour1: mixed(scene::PATH_END, 0.0),
                highlight: mixed(colour, on),
                times: [1.0 / duration, times.0, times.1, 0.0],
                shape: [
                    if faded {
                        FADED_HALF_WIDTH
                    } else {
                        PATH_HALF_WIDTH
                    },
                    0.0,
                    0.0,
                    0.0,
                ],
                params: [level.first, level.count, 0, 0],
            };
            // SAFETY: recording (caller); the level lies in the points buffer.
            unsafe { self.draw_strip(cmd, &push, level.first, level.count) };
        };
        d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipelines.path);
        // Faded paths under full ones.
        let faded = |r: &PathRange| r.below || !full(r.effector);
        for &live in parts {
            for fade in [true, false] {
                for r in self
                    .paths
                    .ranges
                    .iter()
                    .filter(|r| is_live(r) == live && faded(r) == fade)
                {
                    push_path(r, fade);
                }
            }
        }
    }

    /// Records the strip of the `count` points from `first` in the points buffer with `push`
    /// (path pipeline bound).
    ///
    /// # Safety
    /// `cmd` is recording inside a pass begun by [`Renderer::begin_pass`]; the points lie within
    /// one path's level, which has two points of padding or other points on each side in the
    /// buffer, so every binding's reads stay inside it.
    pub(super) unsafe fn draw_strip(
        &self,
        cmd: vk::CommandBuffer,
        push: &PathPush,
        first: u32,
        count: u32,
    ) {
        let d = &self.device.raw;
        let at = first as u64 * PATH_POINT_BYTES;
        let offsets: [u64; PATH_BINDINGS as usize] =
            std::array::from_fn(|b| at + b as u64 * PATH_POINT_BYTES / 2 - 3 * 8);
        let buffers = [self.paths.points.raw; PATH_BINDINGS as usize];
        d.cmd_bind_vertex_buffers(cmd, 0, &buffers, &offsets);
        d.cmd_push_constants(
            cmd,
            self.pipelines.layout,
            PUSH_STAGES,
            0,
            bytemuck::bytes_of(push),
        );
        d.cmd_draw(cmd, 2 * count, 1, 0, 0);
    }

    /// The markers of the full paths (line pipeline bound): the foot contacts' spans (on faded
    /// paths too), a dot per key in inspection mode (when asked) and on the selected path, the
    /// selected path's time ticks (every 0.1 s, larger on whole seconds), the contacts' discs,
    /// and the playhead's point over them all.
    ///
    /// # Safety
    /// `cmd` is recording inside a pass begun by [`Renderer::begin_pass`].
    pub(super) unsafe fn draw_path_markers(&self, cmd: vk::CommandBuffer, input: &FrameInput<'_>) {
        let Some(tr) = self.uploaded(input) else {
            return;
        };
        let d = &self.device.raw;
        let (layout, stages) = (self.pipelines.layout, PUSH_STAGES);
        let view = &input.view;
        let full = |e| view.inspect || view.selected == Some(e);
        self.draw_contact_spans(cmd, input);
        for r in self
            .paths
            .ranges
            .iter()
            .filter(|r| !r.below && full(r.effector))
        {
            let selected = view.key_dots && view.selected == Some(r.effector);
            let dots = |first: u32, count: u32, colour: [f32; 4], radius: f32| {
                if count == 0 || count > MAX_DOTS {
                    return;
                }
                let push = LinePush {
                    colour,
                    shape: [radius, 0.0, 0.0, 0.0],
                    params: [first, MODE_DOTS, count, 0],
                    ..LinePush::default()
                };
                // SAFETY: recording inside the pass (caller); the dots lie in the points buffer.
                unsafe {
                    d.cmd_push_constants(cmd, layout, stages, 0, bytemuck::bytes_of(&push));
                    d.cmd_draw(cmd, 6 * count, 1, 0, 0);
                }
            };
            if (view.key_dots && view.inspect) || selected {
                dots(r.keys_first, r.keys_count, KEY_DOT_COLOUR, 1.2);
            }
            // The ticks over the key dots: the timing is what a drag is judged by.
            if selected {
                dots(r.tenths_first, r.tenths_count, TICK_COLOUR, 1.0);
                dots(r.seconds_first, r.seconds_count, TICK_COLOUR, 2.6);
            }
        }
        self.draw_contact_discs(cmd, input);
        for r in self
            .paths
            .ranges
            .iter()
            .filter(|r| !r.below && full(r.effector))
        {
            if let Some(p) = tr.point_at(r.effector, view.time) {
                let push = LinePush {
                    colour: [1.0, 1.0, 1.0, 1.0],
                    point: p.extend(1.0).to_array(),
                    shape: [4.0, 1.5, 0.0, 0.0],
                    params: [0, MODE_DISC, 1, 0],
                };
                d.cmd_push_constants(cmd, layout, stages, 0, bytemuck::bytes_of(&push));
                d.cmd_draw(cmd, 6, 1, 0, 0);
            }
        }
    }
}
