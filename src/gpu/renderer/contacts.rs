//! Foot contacts marked on the paths (DESIGN §3.10): the span of a foot's path within each
//! contact redrawn in the contact colour and a disc at the pinned position, on full and faded
//! paths alike. Recorded in the markers pass, so never part of the cached layer; must not
//! upload anything.

use ash::vk;

use super::super::pipeline::PUSH_STAGES;
use super::super::scene::{self, FrameInput};
use super::draw::{LinePush, PathPush, MODE_DISC};
use super::{Renderer, FADED_HALF_WIDTH, PATH_HALF_WIDTH};

/// Radius and dark outline of a contact's disc, pixels (the playhead's is 4 and 1.5: the
/// contact's stays visible around it when they meet).
const DISC_RADIUS: f32 = 4.5;
const DISC_OUTLINE: f32 = 1.5;
/// `PathPush::params[2]`: the path shader draws only the highlighted span (`path.frag`).
const SPAN_ONLY: u32 = 1;

impl Renderer {
    /// Each contact's span of its foot's path in [`scene::CONTACT_MARK`], at the width of the
    /// path beneath (full or faded): the full-detail points around the span drawn as a strip
    /// whose pixels outside `[start, end]` are discarded, so the span ends where the contact
    /// does between points. Binds the path pipeline, and leaves the line pipeline bound.
    ///
    /// # Safety
    /// `cmd` is recording inside a pass begun by [`Renderer::begin_pass`], and the frame's
    /// trajectories are the ones in the points buffer.
    pub(super) unsafe fn draw_contact_spans(&self, cmd: vk::CommandBuffer, input: &FrameInput<'_>) {
        let d = &self.device.raw;
        let view = &input.view;
        let spans: Vec<(u32, u32, bool, [f32; 4])> = input
            .contacts
            .iter()
            .filter_map(|c| {
                let (first, count) = self.paths.span(c.effector, c.start, c.end)?;
                let full = view.inspect || view.selected == Some(c.effector);
                Some((first, count, full, [0.0, c.start as f32, c.end as f32, 0.0]))
            })
            .collect();
        if spans.is_empty() {
            return;
        }
        let [r, g, b] = scene::CONTACT_MARK;
        let colour = [r, g, b, 1.0];
        d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipelines.path);
        for (first, count, full, times) in spans {
            let push = PathPush {
                colour0: colour,
                colour1: colour,
                highlight: colour,
                times,
                shape: [
                    if full {
                        PATH_HALF_WIDTH
                    } else {
                        FADED_HALF_WIDTH
                    },
                    0.0,
                    0.0,
                    0.0,
                ],
                params: [first, count, SPAN_ONLY, 0],
            };
            // SAFETY: recording (caller); the span lies within a path's full level.
            unsafe { self.draw_strip(cmd, &push, first, count) };
        }
        d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipelines.line);
    }

    /// A disc in [`scene::CONTACT_MARK`] at each contact's pinned position, for the feet whose
    /// path is drawn (line pipeline bound).
    ///
    /// # Safety
    /// `cmd` is recording inside a pass begun by [`Renderer::begin_pass`].
    pub(super) unsafe fn draw_contact_discs(&self, cmd: vk::CommandBuffer, input: &FrameInput<'_>) {
        let d = &self.device.raw;
        let [r, g, b] = scene::CONTACT_MARK;
        for c in input.contacts {
            if !c.position.is_finite() || !self.paths.has_path(c.effector) {
                continue;
            }
            let push = LinePush {
                colour: [r, g, b, 1.0],
                point: c.position.extend(1.0).to_array(),
                shape: [DISC_RADIUS, DISC_OUTLINE, 0.0, 0.0],
                params: [0, MODE_DISC, 1, 0],
            };
            // SAFETY: recording inside the pass (caller); a disc reads only its push constants.
            unsafe {
                d.cmd_push_constants(
                    cmd,
                    self.pipelines.layout,
                    PUSH_STAGES,
                    0,
                    bytemuck::bytes_of(&push),
                );
                d.cmd_draw(cmd, 6, 1, 0, 0);
            }
        }
    }
}
