//! GPU buffers with gpu-allocator memory: host-visible (mapped) buffers for per-frame data and
//! device-local buffers filled through a staging copy. Must not know what the data means.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::command::one_shot;
use super::device::Device;
use super::error::{alloc_err, vk_err, GpuError, GpuResult};

pub struct Buffer {
    device: Arc<Device>,
    pub(crate) raw: vk::Buffer,
    allocation: Option<Allocation>,
    pub(crate) size: u64,
}

impl Buffer {
    /// A buffer of `size` bytes (at least 16) in `location`.
    pub fn new(
        device: &Arc<Device>,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
        name: &str,
    ) -> GpuResult<Buffer> {
        let size = size.max(16);
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid device and create info.
        let raw = unsafe { device.raw.create_buffer(&info, None) }
            .map_err(vk_err(format!("vkCreateBuffer ({name})")))?;
        // SAFETY: `raw` was just created.
        let requirements = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        let allocation = device.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: unused buffer.
                unsafe { device.raw.destroy_buffer(raw, None) };
                return Err(alloc_err(format!("allocating {size} bytes for {name}"))(e));
            }
        };
        let buffer = Buffer {
            device: device.clone(),
            raw,
            allocation: Some(allocation),
            size,
        };
        if let Some(a) = &buffer.allocation {
            // SAFETY: memory from the allocator, bound once.
            unsafe { device.raw.bind_buffer_memory(raw, a.memory(), a.offset()) }
                .map_err(vk_err(format!("vkBindBufferMemory ({name})")))?;
        }
        Ok(buffer)
    }

    /// A device-local buffer holding `bytes`, copied through a staging buffer (waits).
    pub fn with_data(
        device: &Arc<Device>,
        usage: vk::BufferUsageFlags,
        bytes: &[u8],
        name: &str,
    ) -> GpuResult<Buffer> {
        let size = bytes.len() as u64;
        let buffer = Buffer::new(
            device,
            size,
            usage | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuOnly,
            name,
        )?;
        if bytes.is_empty() {
            return Ok(buffer);
        }
        let mut staging = Buffer::new(
            device,
            size,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
            &format!("{name} (staging)"),
        )?;
        staging.write(0, bytes)?;
        let region = vk::BufferCopy::default().size(size);
        one_shot(device, &format!("uploading {name}"), |cmd| {
            // SAFETY: both buffers are large enough; the one-shot waits for completion.
            unsafe {
                device
                    .raw
                    .cmd_copy_buffer(cmd, staging.raw, buffer.raw, &[region])
            };
        })?;
        Ok(buffer)
    }

    /// Writes `bytes` at `offset` into a host-visible buffer.
    pub fn write(&mut self, offset: usize, bytes: &[u8]) -> GpuResult<()> {
        let slice = self.mapped_mut()?;
        let end = offset
            .checked_add(bytes.len())
            .filter(|&e| e <= slice.len())
            .ok_or_else(|| {
                GpuError::Invalid(format!(
                    "write of {} bytes at {offset} overflows a buffer of {}",
                    bytes.len(),
                    slice.len()
                ))
            })?;
        slice[offset..end].copy_from_slice(bytes);
        Ok(())
    }

    /// The mapped bytes of a host-visible buffer.
    pub fn mapped_mut(&mut self) -> GpuResult<&mut [u8]> {
        self.allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| GpuError::Invalid("buffer memory is not host-visible".into()))
    }

    pub fn size(&self) -> u64 {
        self.size
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: owners wait for the device to be idle before dropping buffers in use.
        unsafe { self.device.raw.destroy_buffer(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            let _ = self.device.allocator().free(a);
        }
    }
}
