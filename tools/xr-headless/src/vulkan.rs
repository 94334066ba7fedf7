//! XR_KHR_vulkan_enable2 (graphics requirements, VkInstance/VkDevice creation through the
//! runtime, physical device selection) and every Vulkan object the runtime itself makes on
//! the application's device: the session's command pool and fence, swapchain images and
//! their memory, one-shot layout transitions and image read-back. It must not decide
//! OpenXR state (swapchain order, frames); callers do.

use std::ffi::{c_void, CStr};
use std::sync::OnceLock;

use ash::vk;
use ash::vk::Handle as _;
use openxr_sys as xr;
use openxr_sys::platform::{
    VkDevice, VkGetInstanceProcAddr, VkInstance, VkPhysicalDevice, VkResult,
};
use xr::Handle as _;

use crate::dispatch::args::{
    CreateVulkanDeviceKHR, CreateVulkanInstanceKHR, GetVulkanGraphicsDevice2KHR,
    GetVulkanGraphicsRequirements2KHR,
};
use crate::instance::Instance;
use crate::state::Runtime;
use crate::system::check_system;
use crate::util::{bail, check_no_flags, output, quiet, typed_input, typed_output, Res, Typed};

/// A VkInstance made by xrCreateVulkanInstanceKHR, with the loader entry it came from.
pub struct VkInstanceRec {
    pub raw: u64,
    pub gipa: VkGetInstanceProcAddr,
}

/// A VkDevice made by xrCreateVulkanDeviceKHR and the queues it was created with.
pub struct VkDeviceRec {
    pub raw: u64,
    pub physical: u64,
    pub instance: u64,
    /// (queue family index, queue count) from VkDeviceCreateInfo.
    pub queues: Vec<(u32, u32)>,
}

/// Per-XrInstance Vulkan bookkeeping.
#[derive(Default)]
pub struct InstanceVk {
    pub requirements_queried: bool,
    pub instances: Vec<VkInstanceRec>,
    /// (physical device, its VkInstance) returned by xrGetVulkanGraphicsDevice2KHR.
    pub physical: Option<(u64, u64)>,
    pub devices: Vec<VkDeviceRec>,
}

pub const MIN_VK: xr::Version = xr::Version::new(1, 0, 0);
pub const MAX_VK: xr::Version = xr::Version::new(1, 3, 0);

/// Swapchain formats in the runtime's order of preference.
pub const CANDIDATE_FORMATS: [vk::Format; 7] = [
    vk::Format::R8G8B8A8_SRGB,
    vk::Format::B8G8R8A8_SRGB,
    vk::Format::R8G8B8A8_UNORM,
    vk::Format::B8G8R8A8_UNORM,
    vk::Format::D32_SFLOAT,
    vk::Format::D24_UNORM_S8_UINT,
    vk::Format::D16_UNORM,
];

pub fn is_depth(f: vk::Format) -> bool {
    matches!(
        f,
        vk::Format::D32_SFLOAT | vk::Format::D24_UNORM_S8_UINT | vk::Format::D16_UNORM
    )
}

pub fn aspect_of(f: vk::Format) -> vk::ImageAspectFlags {
    match f {
        vk::Format::D24_UNORM_S8_UINT => {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        }
        vk::Format::D32_SFLOAT | vk::Format::D16_UNORM => vk::ImageAspectFlags::DEPTH,
        _ => vk::ImageAspectFlags::COLOR,
    }
}

fn entry() -> Option<&'static ash::Entry> {
    static ENTRY: OnceLock<Option<ash::Entry>> = OnceLock::new();
    ENTRY
        .get_or_init(|| {
            // SAFETY: loads the system Vulkan loader, the same library the application uses.
            match unsafe { ash::Entry::load() } {
                Ok(e) => Some(e),
                Err(e) => {
                    eprintln!("xr-headless: cannot load libvulkan: {e}");
                    None
                }
            }
        })
        .as_ref()
}

/// Looks up a Vulkan command through an application-provided vkGetInstanceProcAddr.
///
/// # Safety
/// `gipa` must be a valid vkGetInstanceProcAddr and `instance` null or valid for it.
unsafe fn proc_addr(
    gipa: VkGetInstanceProcAddr,
    instance: VkInstance,
    name: &CStr,
) -> *const c_void {
    // SAFETY: forwarded from the caller.
    match unsafe { gipa(instance, name.as_ptr()) } {
        Some(f) => f as *const c_void,
        None => std::ptr::null(),
    }
}

/// An `ash::Instance` for a VkInstance, through the vkGetInstanceProcAddr it was made with
/// (falling back to the system loader for instances the runtime did not create).
pub fn load_instance(vkx: &InstanceVk, raw: u64) -> Res<ash::Instance> {
    let instance = vk::Instance::from_raw(raw);
    if let Some(rec) = vkx.instances.iter().find(|r| r.raw == raw) {
        let gipa = rec.gipa;
        // SAFETY: the instance was created through `gipa` and is alive.
        return Ok(unsafe {
            ash::Instance::load_with(
                |name| proc_addr(gipa, raw as usize as VkInstance, name),
                instance,
            )
        });
    }
    let Some(e) = entry() else {
        return Err(quiet(xr::Result::ERROR_RUNTIME_FAILURE));
    };
    // SAFETY: the application promises `raw` is a live VkInstance of the system loader.
    Ok(unsafe { ash::Instance::load(e.static_fn(), instance) })
}

/// xrGetVulkanGraphicsRequirements2KHR.
pub unsafe fn graphics_requirements(rt: &mut Runtime, a: GetVulkanGraphicsRequirements2KHR) -> Res {
    let inst = rt.instance(a.instance)?;
    check_system(inst, a.system)?;
    // SAFETY: the application's structure.
    let r = unsafe { typed_output(a.req, "graphicsRequirements")? };
    r.min_api_version_supported = MIN_VK;
    r.max_api_version_supported = MAX_VK;
    inst.vk.requirements_queried = true;
    Ok(xr::Result::SUCCESS)
}

/// The create infos of xrCreateVulkanInstanceKHR and xrCreateVulkanDeviceKHR, which share
/// these members.
trait CreateInfo: Typed {
    fn system(&self) -> xr::SystemId;
    fn flags(&self) -> u64;
    fn gipa(&self) -> Option<VkGetInstanceProcAddr>;
    fn vulkan_create_info(&self) -> *const c_void;
    fn vulkan_allocator(&self) -> *const vk::AllocationCallbacks<'static>;
}

macro_rules! create_info {
    ($($t:ty),*) => {
        $(impl CreateInfo for $t {
            fn system(&self) -> xr::SystemId {
                self.system_id
            }
            fn flags(&self) -> u64 {
                self.create_flags.into_raw()
            }
            fn gipa(&self) -> Option<VkGetInstanceProcAddr> {
                self.pfn_get_instance_proc_addr
            }
            fn vulkan_create_info(&self) -> *const c_void {
                self.vulkan_create_info
            }
            fn vulkan_allocator(&self) -> *const vk::AllocationCallbacks<'static> {
                self.vulkan_allocator as *const vk::AllocationCallbacks
            }
        })*
    };
}

create_info!(
    xr::VulkanInstanceCreateInfoKHR,
    xr::VulkanDeviceCreateInfoKHR
);

/// A Vulkan object created for the application through its own vkGetInstanceProcAddr,
/// and where to write it and the VkResult.
struct Creation<'a, T: CreateInfo, O> {
    info: &'a T,
    gipa: VkGetInstanceProcAddr,
    out: *mut O,
    vk_result: *mut VkResult,
}

/// The checks xrCreateVulkanInstanceKHR and xrCreateVulkanDeviceKHR share, in order: the
/// create info (`what_out` names the created object's output), the system, both outputs,
/// createFlags (0), pfnGetInstanceProcAddr and vulkanCreateInfo (not NULL).
///
/// # Safety
/// `info` must be null or point to a readable create info.
unsafe fn creation<'a, T: CreateInfo, O>(
    inst: &Instance,
    info: *const T,
    out: *mut O,
    what_out: &str,
    vk_result: *mut VkResult,
) -> Res<Creation<'a, T, O>> {
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(info, "createInfo")? };
    check_system(inst, info.system())?;
    let out = output(out, what_out)?;
    let vk_result = output(vk_result, "vulkanResult")?;
    check_no_flags(info.flags(), "createInfo.createFlags")?;
    let Some(gipa) = info.gipa() else {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "createInfo.pfnGetInstanceProcAddr is NULL"
        );
    };
    if info.vulkan_create_info().is_null() {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "createInfo.vulkanCreateInfo is NULL"
        );
    }
    Ok(Creation {
        info,
        gipa,
        out,
        vk_result,
    })
}

impl<T: CreateInfo, O> Creation<'_, T, O> {
    /// A Vulkan command of `instance` (null for a global command), looked up through the
    /// application's vkGetInstanceProcAddr.
    ///
    /// # Safety
    /// `F` must be the command's function pointer type.
    unsafe fn command<F: Copy>(&self, instance: VkInstance, name: &CStr) -> Res<F> {
        // SAFETY: the application's loader entry and an instance of it (or null).
        let f = unsafe { proc_addr(self.gipa, instance, name) };
        if f.is_null() {
            return Err(quiet(xr::Result::ERROR_RUNTIME_FAILURE));
        }
        assert_eq!(std::mem::size_of::<F>(), std::mem::size_of_val(&f));
        // SAFETY: the command has type `F` (the caller's promise); the sizes match.
        Ok(unsafe { std::mem::transmute_copy(&f) })
    }

    /// Hands the application the result and the object.
    fn finish(&self, r: vk::Result, object: O) -> Res {
        // SAFETY: both checked non-null; the application owns them.
        unsafe {
            *self.vk_result = r.as_raw();
            self.out.write(object);
        }
        Ok(xr::Result::SUCCESS)
    }
}

/// xrCreateVulkanInstanceKHR.
pub unsafe fn create_vulkan_instance(rt: &mut Runtime, a: CreateVulkanInstanceKHR) -> Res {
    let inst = rt.instance(a.instance)?;
    // SAFETY: the application's create info and outputs.
    let c = unsafe { creation(inst, a.info, a.out, "vulkanInstance", a.vk_result)? };
    // SAFETY: vkCreateInstance, a global command.
    let create: vk::PFN_vkCreateInstance =
        unsafe { c.command(std::ptr::null(), c"vkCreateInstance")? };
    let mut handle = vk::Instance::null();
    // SAFETY: the application's create info and allocator are passed through unchanged.
    let r = unsafe {
        create(
            c.info.vulkan_create_info() as *const vk::InstanceCreateInfo,
            c.info.vulkan_allocator(),
            &mut handle,
        )
    };
    if r == vk::Result::SUCCESS {
        inst.vk.instances.push(VkInstanceRec {
            raw: handle.as_raw(),
            gipa: c.gipa,
        });
    }
    c.finish(r, handle.as_raw() as usize as VkInstance)
}

fn graphics_family(instance: &ash::Instance, pd: vk::PhysicalDevice) -> Option<u32> {
    // SAFETY: `pd` belongs to `instance`.
    let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
    families
        .iter()
        .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS))
        .map(|i| i as u32)
}

/// The first physical device of `instance` with a graphics queue.
fn graphics_device(instance: &ash::Instance) -> Res<vk::PhysicalDevice> {
    // SAFETY: a live instance.
    let devices = match unsafe { instance.enumerate_physical_devices() } {
        Ok(d) => d,
        Err(e) => {
            eprintln!("xr-headless: vkEnumeratePhysicalDevices failed: {e}");
            return Err(quiet(xr::Result::ERROR_RUNTIME_FAILURE));
        }
    };
    let found = devices
        .into_iter()
        .find(|&pd| graphics_family(instance, pd).is_some());
    found.ok_or_else(|| {
        eprintln!("xr-headless: no Vulkan physical device with a graphics queue");
        quiet(xr::Result::ERROR_RUNTIME_FAILURE)
    })
}

/// xrGetVulkanGraphicsDevice2KHR.
pub unsafe fn get_vulkan_graphics_device2(rt: &mut Runtime, a: GetVulkanGraphicsDevice2KHR) -> Res {
    let inst = rt.instance(a.instance)?;
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "getInfo")? };
    check_system(inst, info.system_id)?;
    let out = output(a.out, "vulkanPhysicalDevice")?;
    if info.vulkan_instance.is_null() {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "getInfo.vulkanInstance is NULL"
        );
    }
    let raw = info.vulkan_instance as usize as u64;
    let ours = inst.vk.instances.iter().any(|r| r.raw == raw);
    let pd = graphics_device(&load_instance(&inst.vk, raw)?)?;
    inst.vk.physical = Some((pd.as_raw(), raw));
    // SAFETY: checked non-null.
    unsafe { *out = pd.as_raw() as usize as VkPhysicalDevice };
    if !ours {
        rt.violation(
            a.instance.into_raw(),
            "xrGetVulkanGraphicsDevice2KHR: vulkanInstance was not created with xrCreateVulkanInstanceKHR".into(),
        );
    }
    Ok(xr::Result::SUCCESS)
}

/// xrCreateVulkanDeviceKHR.
pub unsafe fn create_vulkan_device(rt: &mut Runtime, a: CreateVulkanDeviceKHR) -> Res {
    let inst = rt.instance(a.instance)?;
    // SAFETY: the application's create info and outputs.
    let c = unsafe { creation(inst, a.info, a.out, "vulkanDevice", a.vk_result)? };
    let pd = c.info.vulkan_physical_device as usize as u64;
    let Some((want, vk_inst)) = inst.vk.physical else {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "xrGetVulkanGraphicsDevice2KHR was not called before xrCreateVulkanDeviceKHR"
        );
    };
    if pd != want {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "createInfo.vulkanPhysicalDevice is not the device returned by xrGetVulkanGraphicsDevice2KHR"
        );
    }
    // SAFETY: vkCreateDevice, an instance-level command of the device's instance.
    let create: vk::PFN_vkCreateDevice =
        unsafe { c.command(vk_inst as usize as VkInstance, c"vkCreateDevice")? };
    let ci = c.info.vulkan_create_info() as *const vk::DeviceCreateInfo;
    // SAFETY: the application's VkDeviceCreateInfo; its queue array has the stated length.
    let queues: Vec<(u32, u32)> = unsafe {
        let ci = &*ci;
        (0..ci.queue_create_info_count as usize)
            .map(|i| {
                let q = &*ci.p_queue_create_infos.add(i);
                (q.queue_family_index, q.queue_count)
            })
            .collect()
    };
    let mut handle = vk::Device::null();
    // SAFETY: the application's create info and allocator are passed through unchanged.
    let r = unsafe {
        create(
            vk::PhysicalDevice::from_raw(pd),
            ci,
            c.info.vulkan_allocator(),
            &mut handle,
        )
    };
    if r == vk::Result::SUCCESS {
        inst.vk.devices.push(VkDeviceRec {
            raw: handle.as_raw(),
            physical: pd,
            instance: vk_inst,
            queues,
        });
    }
    c.finish(r, handle.as_raw() as usize as VkDevice)
}

// ---------------------------------------------------------------------------------------

/// The runtime's own Vulkan objects for one session, on the application's device.
pub struct SessionVk {
    pub instance: ash::Instance,
    pub device: ash::Device,
    pub physical: vk::PhysicalDevice,
    pub queue: vk::Queue,
    pool: vk::CommandPool,
    fence: vk::Fence,
    mem: vk::PhysicalDeviceMemoryProperties,
    /// Swapchain formats usable on this device, in preference order.
    pub formats: Vec<vk::Format>,
}

/// A swapchain image and its memory.
#[derive(Clone, Copy)]
pub struct Image {
    pub image: vk::Image,
    pub memory: vk::DeviceMemory,
}

/// What vkCreateImage needs for a swapchain.
pub struct ImageSpec {
    pub format: vk::Format,
    pub width: u32,
    pub height: u32,
    pub layers: u32,
    pub mips: u32,
    pub usage: vk::ImageUsageFlags,
    pub flags: vk::ImageCreateFlags,
}

impl SessionVk {
    /// # Safety
    /// `device` must be a live device of `physical`, created with queue family `family`
    /// holding more than `index` queues.
    pub unsafe fn new(
        instance: ash::Instance,
        physical: vk::PhysicalDevice,
        device: vk::Device,
        family: u32,
        index: u32,
    ) -> Result<SessionVk, vk::Result> {
        // SAFETY: per the function contract.
        unsafe {
            let dev = ash::Device::load(instance.fp_v1_0(), device);
            let queue = dev.get_device_queue(family, index);
            let pool = dev.create_command_pool(
                &vk::CommandPoolCreateInfo::default()
                    .queue_family_index(family)
                    .flags(
                        vk::CommandPoolCreateFlags::TRANSIENT
                            | vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER,
                    ),
                None,
            )?;
            let fence = match dev.create_fence(&vk::FenceCreateInfo::default(), None) {
                Ok(f) => f,
                Err(e) => {
                    dev.destroy_command_pool(pool, None);
                    return Err(e);
                }
            };
            let mem = instance.get_physical_device_memory_properties(physical);
            let formats = CANDIDATE_FORMATS
                .iter()
                .copied()
                .filter(|&f| {
                    let props = instance.get_physical_device_format_properties(physical, f);
                    let need = if is_depth(f) {
                        vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT
                    } else {
                        vk::FormatFeatureFlags::COLOR_ATTACHMENT
                            | vk::FormatFeatureFlags::TRANSFER_SRC
                    };
                    props.optimal_tiling_features.contains(need)
                })
                .collect();
            Ok(SessionVk {
                instance,
                device: dev,
                physical,
                queue,
                pool,
                fence,
                mem,
                formats,
            })
        }
    }

    fn memory_type(&self, bits: u32, want: vk::MemoryPropertyFlags) -> Option<u32> {
        (0..self.mem.memory_type_count).find(|&i| {
            bits & (1 << i) != 0
                && self.mem.memory_types[i as usize]
                    .property_flags
                    .contains(want)
        })
    }

    /// Allocates memory for `req` of the first memory type that has one of the `wanted`
    /// properties (in order of preference); `none` when no type has any.
    fn allocate(
        &self,
        req: vk::MemoryRequirements,
        wanted: &[vk::MemoryPropertyFlags],
        none: vk::Result,
    ) -> Result<vk::DeviceMemory, vk::Result> {
        let bits = req.memory_type_bits;
        let ty = wanted.iter().find_map(|&w| self.memory_type(bits, w));
        let info = vk::MemoryAllocateInfo::default()
            .allocation_size(req.size)
            .memory_type_index(ty.ok_or(none)?);
        // SAFETY: an allocation on the session's device, of a type it offers.
        unsafe { self.device.allocate_memory(&info, None) }
    }

    /// Records one pipeline barrier (`stages`: source and destination).
    ///
    /// # Safety
    /// `cb` must be in the recording state.
    unsafe fn barrier(
        &self,
        cb: vk::CommandBuffer,
        (src, dst): (vk::PipelineStageFlags, vk::PipelineStageFlags),
        buffers: &[vk::BufferMemoryBarrier],
        images: &[vk::ImageMemoryBarrier],
    ) {
        let (d, none) = (&self.device, vk::DependencyFlags::empty());
        // SAFETY: forwarded from the caller.
        unsafe { d.cmd_pipeline_barrier(cb, src, dst, none, &[], buffers, images) };
    }

    /// Records commands into a one-shot command buffer, submits it on the session's queue
    /// and waits for it.
    fn one_shot(&self, record: impl FnOnce(vk::CommandBuffer)) -> Result<(), vk::Result> {
        let d = &self.device;
        // SAFETY: the pool, queue and fence belong to this device; the command buffer is
        // freed after the fence says the GPU is done with it.
        unsafe {
            let cb = d.allocate_command_buffers(
                &vk::CommandBufferAllocateInfo::default()
                    .command_pool(self.pool)
                    .level(vk::CommandBufferLevel::PRIMARY)
                    .command_buffer_count(1),
            )?[0];
            let run = || -> Result<(), vk::Result> {
                d.begin_command_buffer(
                    cb,
                    &vk::CommandBufferBeginInfo::default()
                        .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )?;
                record(cb);
                d.end_command_buffer(cb)?;
                let cbs = [cb];
                let submit = vk::SubmitInfo::default().command_buffers(&cbs);
                d.queue_submit(self.queue, &[submit], self.fence)?;
                let waited = d.wait_for_fences(&[self.fence], true, 10_000_000_000);
                d.reset_fences(&[self.fence])?;
                waited
            };
            let r = run();
            d.free_command_buffers(self.pool, &[cb]);
            r
        }
    }

    /// Which image usages and formats the device allows for a swapchain.
    pub fn image_supported(&self, spec: &ImageSpec) -> bool {
        // SAFETY: a query on the session's physical device.
        let r = unsafe {
            self.instance.get_physical_device_image_format_properties(
                self.physical,
                spec.format,
                vk::ImageType::TYPE_2D,
                vk::ImageTiling::OPTIMAL,
                spec.usage,
                spec.flags,
            )
        };
        match r {
            Ok(p) => {
                p.max_extent.width >= spec.width
                    && p.max_extent.height >= spec.height
                    && p.max_array_layers >= spec.layers
                    && p.max_mip_levels >= spec.mips
            }
            Err(_) => false,
        }
    }

    /// Creates `count` device-local images and moves them to the attachment layout the
    /// application expects when it acquires one.
    pub fn create_images(&self, count: usize, spec: &ImageSpec) -> Result<Vec<Image>, vk::Result> {
        let mut images = Vec::with_capacity(count);
        let r = self.create_images_into(count, spec, &mut images);
        if let Err(e) = r {
            self.destroy_images(&images);
            return Err(e);
        }
        Ok(images)
    }

    fn create_images_into(
        &self,
        count: usize,
        spec: &ImageSpec,
        out: &mut Vec<Image>,
    ) -> Result<(), vk::Result> {
        let d = &self.device;
        for _ in 0..count {
            // SAFETY: plain object creation on the application's device; every object is
            // recorded in `out` so that it is destroyed on failure.
            unsafe {
                let image = d.create_image(
                    &vk::ImageCreateInfo::default()
                        .flags(spec.flags)
                        .image_type(vk::ImageType::TYPE_2D)
                        .format(spec.format)
                        .extent(vk::Extent3D {
                            width: spec.width,
                            height: spec.height,
                            depth: 1,
                        })
                        .mip_levels(spec.mips)
                        .array_layers(spec.layers)
                        .samples(vk::SampleCountFlags::TYPE_1)
                        .tiling(vk::ImageTiling::OPTIMAL)
                        .usage(spec.usage)
                        .sharing_mode(vk::SharingMode::EXCLUSIVE)
                        .initial_layout(vk::ImageLayout::UNDEFINED),
                    None,
                )?;
                let req = d.get_image_memory_requirements(image);
                let local = [
                    vk::MemoryPropertyFlags::DEVICE_LOCAL,
                    vk::MemoryPropertyFlags::empty(),
                ];
                let memory = self
                    .allocate(req, &local, vk::Result::ERROR_OUT_OF_DEVICE_MEMORY)
                    .inspect_err(|_| d.destroy_image(image, None))?;
                out.push(Image { image, memory });
                d.bind_image_memory(image, memory, 0)?;
            }
        }
        let depth = is_depth(spec.format);
        let layout = if depth {
            vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL
        } else {
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL
        };
        let range = vk::ImageSubresourceRange {
            aspect_mask: aspect_of(spec.format),
            base_mip_level: 0,
            level_count: vk::REMAINING_MIP_LEVELS,
            base_array_layer: 0,
            layer_count: vk::REMAINING_ARRAY_LAYERS,
        };
        let from = (vk::ImageLayout::UNDEFINED, vk::AccessFlags::empty());
        let to = (layout, ALL_MEMORY);
        let barriers: Vec<vk::ImageMemoryBarrier> = out
            .iter()
            .map(|img| image_barrier(img.image, range, from, to))
            .collect();
        let stages = (
            vk::PipelineStageFlags::TOP_OF_PIPE,
            vk::PipelineStageFlags::ALL_COMMANDS,
        );
        // SAFETY: recording into a command buffer in the recording state.
        self.one_shot(|cb| unsafe { self.barrier(cb, stages, &[], &barriers) })
    }

    pub fn destroy_images(&self, images: &[Image]) {
        for img in images {
            // SAFETY: the images are idle (callers wait for the device first).
            unsafe {
                self.device.destroy_image(img.image, None);
                self.device.free_memory(img.memory, None);
            }
        }
    }

    pub fn wait_idle(&self) {
        // SAFETY: the application must not use its queues concurrently with this call.
        if let Err(e) = unsafe { self.device.device_wait_idle() } {
            eprintln!("xr-headless: vkDeviceWaitIdle failed: {e}");
        }
    }

    /// Copies a rectangle of one layer of a colour swapchain image (in
    /// COLOR_ATTACHMENT_OPTIMAL) to the host, returning the image to that layout. The
    /// result is RGBA8 as an sRGB display shows it: BGRA is swizzled and UNORM content,
    /// which OpenXR treats as linear, is sRGB-encoded.
    pub fn read_back(
        &self,
        image: vk::Image,
        format: vk::Format,
        layer: u32,
        rect: vk::Rect2D,
    ) -> Result<Vec<u8>, vk::Result> {
        let d = &self.device;
        let (w, h) = (rect.extent.width, rect.extent.height);
        let size = w as u64 * h as u64 * 4;
        // SAFETY: a host-visible staging buffer on the application's device, destroyed
        // before returning; the copy is complete when one_shot returns.
        unsafe {
            let buffer = d.create_buffer(
                &vk::BufferCreateInfo::default()
                    .size(size)
                    .usage(vk::BufferUsageFlags::TRANSFER_DST)
                    .sharing_mode(vk::SharingMode::EXCLUSIVE),
                None,
            )?;
            let req = d.get_buffer_memory_requirements(buffer);
            let host =
                [vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT];
            let memory = self
                .allocate(req, &host, vk::Result::ERROR_OUT_OF_HOST_MEMORY)
                .inspect_err(|_| d.destroy_buffer(buffer, None))?;
            let result = (|| -> Result<Vec<u8>, vk::Result> {
                d.bind_buffer_memory(buffer, memory, 0)?;
                let range = vk::ImageSubresourceRange {
                    aspect_mask: vk::ImageAspectFlags::COLOR,
                    base_mip_level: 0,
                    level_count: 1,
                    base_array_layer: layer,
                    layer_count: 1,
                };
                self.one_shot(|cb| {
                    let attachment = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
                    let source = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
                    let to_src = image_barrier(
                        image,
                        range,
                        (attachment, vk::AccessFlags::MEMORY_WRITE),
                        (source, vk::AccessFlags::TRANSFER_READ),
                    );
                    let stages = (
                        vk::PipelineStageFlags::ALL_COMMANDS,
                        vk::PipelineStageFlags::TRANSFER,
                    );
                    self.barrier(cb, stages, &[], &[to_src]);
                    let region = vk::BufferImageCopy {
                        buffer_offset: 0,
                        buffer_row_length: 0,
                        buffer_image_height: 0,
                        image_subresource: vk::ImageSubresourceLayers {
                            aspect_mask: vk::ImageAspectFlags::COLOR,
                            mip_level: 0,
                            base_array_layer: layer,
                            layer_count: 1,
                        },
                        image_offset: vk::Offset3D {
                            x: rect.offset.x,
                            y: rect.offset.y,
                            z: 0,
                        },
                        image_extent: vk::Extent3D {
                            width: w,
                            height: h,
                            depth: 1,
                        },
                    };
                    d.cmd_copy_image_to_buffer(
                        cb,
                        image,
                        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                        buffer,
                        &[region],
                    );
                    let back = image_barrier(
                        image,
                        range,
                        (source, vk::AccessFlags::empty()),
                        (attachment, ALL_MEMORY),
                    );
                    let host = vk::BufferMemoryBarrier::default()
                        .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                        .dst_access_mask(vk::AccessFlags::HOST_READ)
                        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .buffer(buffer)
                        .offset(0)
                        .size(vk::WHOLE_SIZE);
                    let stages = (
                        vk::PipelineStageFlags::TRANSFER,
                        vk::PipelineStageFlags::ALL_COMMANDS | vk::PipelineStageFlags::HOST,
                    );
                    self.barrier(cb, stages, &[host], &[back]);
                })?;
                let ptr = d.map_memory(memory, 0, size, vk::MemoryMapFlags::empty())? as *const u8;
                let mut px = std::slice::from_raw_parts(ptr, size as usize).to_vec();
                d.unmap_memory(memory);
                to_display_rgba(&mut px, format);
                Ok(px)
            })();
            d.destroy_buffer(buffer, None);
            d.free_memory(memory, None);
            result
        }
    }

    /// Destroys the runtime's own objects (not the application's device).
    pub fn destroy(&self) {
        self.wait_idle();
        // SAFETY: the device is idle; these objects belong to the runtime.
        unsafe {
            self.device.destroy_fence(self.fence, None);
            self.device.destroy_command_pool(self.pool, None);
        }
    }
}

/// Every memory access, for barriers towards the application's use of an image.
const ALL_MEMORY: vk::AccessFlags = vk::AccessFlags::from_raw(
    vk::AccessFlags::MEMORY_READ.as_raw() | vk::AccessFlags::MEMORY_WRITE.as_raw(),
);

/// A layout transition of `image` (`from` and `to`: layout and access), on one queue family.
fn image_barrier(
    image: vk::Image,
    range: vk::ImageSubresourceRange,
    (old, src): (vk::ImageLayout, vk::AccessFlags),
    (new, dst): (vk::ImageLayout, vk::AccessFlags),
) -> vk::ImageMemoryBarrier<'static> {
    vk::ImageMemoryBarrier::default()
        .src_access_mask(src)
        .dst_access_mask(dst)
        .old_layout(old)
        .new_layout(new)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(range)
}

fn srgb_lut() -> &'static [u8; 256] {
    static LUT: OnceLock<[u8; 256]> = OnceLock::new();
    LUT.get_or_init(|| {
        let mut t = [0u8; 256];
        for (i, v) in t.iter_mut().enumerate() {
            let l = i as f64 / 255.0;
            let s = if l <= 0.003_130_8 {
                12.92 * l
            } else {
                1.055 * l.powf(1.0 / 2.4) - 0.055
            };
            *v = (s * 255.0).round().clamp(0.0, 255.0) as u8;
        }
        t
    })
}

/// Converts read-back bytes of `format` to sRGB-encoded RGBA8 in place.
pub fn to_display_rgba(px: &mut [u8], format: vk::Format) {
    let bgra = matches!(
        format,
        vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM
    );
    let unorm = matches!(
        format,
        vk::Format::R8G8B8A8_UNORM | vk::Format::B8G8R8A8_UNORM
    );
    let lut = srgb_lut();
    for p in px.chunks_exact_mut(4) {
        if bgra {
            p.swap(0, 2);
        }
        if unorm {
            for c in &mut p[..3] {
                *c = lut[*c as usize];
            }
        }
    }
}

/// Name of a Vulkan format for messages.
pub fn format_name(f: i64) -> String {
    format!("{:?}", vk::Format::from_raw(f as i32))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_conversion() {
        let mut px = vec![10, 20, 30, 40];
        to_display_rgba(&mut px, vk::Format::B8G8R8A8_SRGB);
        assert_eq!(px, vec![30, 20, 10, 40]);
        let mut px = vec![0, 128, 255, 128];
        to_display_rgba(&mut px, vk::Format::R8G8B8A8_UNORM);
        assert_eq!(px, vec![0, 188, 255, 128]);
        let mut px = vec![1, 2, 3, 4];
        to_display_rgba(&mut px, vk::Format::R8G8B8A8_SRGB);
        assert_eq!(px, vec![1, 2, 3, 4]);
    }
}
