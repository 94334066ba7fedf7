//! Frames in flight: per frame a command buffer, a fence and an image-acquired semaphore (the
//! render-finished semaphores belong to swapchain images, see `swapchain`). Must not record
//! draws.

use std::sync::Arc;

use ash::vk;

use super::command::{CommandPool, Fence, Semaphore};
use super::device::Device;
use super::error::GpuResult;

/// How many frames the CPU may record ahead of the GPU.
pub const FRAMES_IN_FLIGHT: usize = 2;

pub struct Frame {
    pub(crate) cmd: vk::CommandBuffer,
    /// Signalled when this frame's last submission completed (created signalled).
    pub(crate) done: Fence,
    /// Signalled when the swapchain image acquired for this frame is ready.
    pub(crate) acquired: Semaphore,
}

pub struct FramesInFlight {
    frames: Vec<Frame>,
    /// Owns the frames' command buffers; dropped after them.
    _pool: CommandPool,
    next: usize,
}

impl FramesInFlight {
    pub fn new(device: &Arc<Device>, count: usize) -> GpuResult<FramesInFlight> {
        let pool = CommandPool::new(device.clone(), "frames in flight")?;
        let cmds = pool.allocate(count.max(1) as u32)?;
        let mut frames = Vec::with_capacity(cmds.len());
        for cmd in cmds {
            frames.push(Frame {
                cmd,
                done: Fence::new(device.clone(), true)?,
                acquired: Semaphore::new(device.clone())?,
            });
        }
        Ok(FramesInFlight {
            frames,
            _pool: pool,
            next: 0,
        })
    }

    /// The index and resources of the frame to record next; call [`FramesInFlight::advance`]
    /// once it was submitted.
    pub fn current(&self) -> (usize, &Frame) {
        (self.next, &self.frames[self.next])
    }

    pub fn advance(&mut self) {
        self.next = (self.next + 1) % self.frames.len();
    }

    pub fn len(&self) -> usize {
        self.frames.len()
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }
}
