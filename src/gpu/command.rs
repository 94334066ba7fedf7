//! Command pools, command buffers and one-shot submissions (uploads, readbacks). Must not know
//! what is drawn.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::error::{vk_err, GpuResult};

pub struct CommandPool {
    device: Arc<Device>,
    pub(crate) raw: vk::CommandPool,
}

impl CommandPool {
    /// A pool on the graphics queue family whose buffers can be reset one by one.
    pub fn new(device: Arc<Device>, what: &str) -> GpuResult<CommandPool> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.physical.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid device.
        let raw = unsafe { device.raw.create_command_pool(&info, None) }
            .map_err(vk_err(format!("vkCreateCommandPool ({what})")))?;
        Ok(CommandPool { device, raw })
    }

    pub fn allocate(&self, count: u32) -> GpuResult<Vec<vk::CommandBuffer>> {
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.raw)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(count);
        // SAFETY: valid pool.
        unsafe { self.device.raw.allocate_command_buffers(&info) }
            .map_err(vk_err("vkAllocateCommandBuffers"))
    }
}

impl Drop for CommandPool {
    fn drop(&mut self) {
        // SAFETY: owners wait for the device to be idle before dropping their pools.
        unsafe { self.device.raw.destroy_command_pool(self.raw, None) };
    }
}

/// A fence, destroyed with its owner.
pub struct Fence {
    device: Arc<Device>,
    pub(crate) raw: vk::Fence,
}

impl Fence {
    pub fn new(device: Arc<Device>, signaled: bool) -> GpuResult<Fence> {
        let flags = if signaled {
            vk::FenceCreateFlags::SIGNALED
        } else {
            vk::FenceCreateFlags::empty()
        };
        // SAFETY: valid device.
        let raw = unsafe {
            device
                .raw
                .create_fence(&vk::FenceCreateInfo::default().flags(flags), None)
        }
        .map_err(vk_err("vkCreateFence"))?;
        Ok(Fence { device, raw })
    }

    /// Waits until signalled, then resets it.
    pub fn wait_and_reset(&self, what: &str) -> GpuResult<()> {
        self.device.wait_fence(self.raw, what)?;
        // SAFETY: the fence is signalled, so no submission uses it.
        unsafe { self.device.raw.reset_fences(&[self.raw]) }.map_err(vk_err("vkResetFences"))
    }

    pub fn wait(&self, what: &str) -> GpuResult<()> {
        self.device.wait_fence(self.raw, what)
    }
}

impl Drop for Fence {
    fn drop(&mut self) {
        // SAFETY: owners wait for the device to be idle first.
        unsafe { self.device.raw.destroy_fence(self.raw, None) };
    }
}

/// A binary semaphore, destroyed with its owner.
pub struct Semaphore {
    device: Arc<Device>,
    pub(crate) raw: vk::Semaphore,
}

impl Semaphore {
    pub fn new(device: Arc<Device>) -> GpuResult<Semaphore> {
        // SAFETY: valid device.
        let raw = unsafe {
            device
                .raw
                .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
        }
        .map_err(vk_err("vkCreateSemaphore"))?;
        Ok(Semaphore { device, raw })
    }
}

impl Drop for Semaphore {
    fn drop(&mut self) {
        // SAFETY: owners wait for the device to be idle first.
        unsafe { self.device.raw.destroy_semaphore(self.raw, None) };
    }
}

/// Records commands with `record`, submits them and waits for completion.
pub fn one_shot(
    device: &Arc<Device>,
    what: &str,
    record: impl FnOnce(vk::CommandBuffer),
) -> GpuResult<()> {
    let pool = CommandPool::new(device.clone(), what)?;
    let cmd = pool.allocate(1)?[0];
    let fence = Fence::new(device.clone(), false)?;
    let begin =
        vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
    // SAFETY: a fresh command buffer recorded and submitted once; we wait before the pool dies.
    unsafe {
        device
            .raw
            .begin_command_buffer(cmd, &begin)
            .map_err(vk_err(format!("vkBeginCommandBuffer ({what})")))?;
        record(cmd);
        device
            .raw
            .end_command_buffer(cmd)
            .map_err(vk_err(format!("vkEndCommandBuffer ({what})")))?;
    }
    let cmds = [cmd];
    let submit = vk::SubmitInfo::default().command_buffers(&cmds);
    device.submit(&[submit], fence.raw, what)?;
    fence.wait(what)
}
