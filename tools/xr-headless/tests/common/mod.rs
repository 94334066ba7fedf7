//! Test harness for the headless runtime: points the OpenXR loader at the built library,
//! serializes tests (the loader and the environment are process-wide), and sets up Vulkan
//! through OpenXR on lavapipe with the Khronos validation layer reporting into a list. It
//! must not reach into the runtime's internals; everything goes through the loader.
#![allow(dead_code)]

use std::ffi::{c_void, CStr};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use ash::vk;
use ash::vk::Handle as _;
use openxr as xr;

static LOCK: Mutex<()> = Mutex::new(());
static VK_MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// Environment variables a test may set; cleared before every test.
const VARS: [&str; 12] = [
    "AIRPUPPET_XR_HEADLESS_HANDS",
    "AIRPUPPET_XR_HEADLESS_NO_HMD",
    "AIRPUPPET_XR_HEADLESS_SIZE",
    "AIRPUPPET_XR_HEADLESS_RATE",
    "AIRPUPPET_XR_HEADLESS_EXIT_AFTER_FRAMES",
    "AIRPUPPET_XR_HEADLESS_LOSE_AFTER_FRAMES",
    "AIRPUPPET_XR_HEADLESS_PROFILE",
    "AIRPUPPET_XR_HEADLESS_MOTION",
    "AIRPUPPET_XR_HEADLESS_DUMP",
    "XR_ENABLE_API_LAYERS",
    "XR_CORE_VALIDATION_FILE_NAME",
    "XR_CORE_VALIDATION_EXPORT_TYPE",
];

pub struct Harness {
    _lock: MutexGuard<'static, ()>,
    pub dir: tempfile::TempDir,
    pub entry: xr::Entry,
}

impl Harness {
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// Writes `text` as the motion file and points the runtime at it.
    pub fn motion(&self, text: &str) {
        let path = self.path("motion.json");
        std::fs::write(&path, text).expect("motion file");
        std::env::set_var("AIRPUPPET_XR_HEADLESS_MOTION", &path);
    }

    /// Points the runtime's evidence at `dump` in the test's folder; returns that folder.
    pub fn dump(&self) -> PathBuf {
        let dir = self.path("dump");
        std::env::set_var("AIRPUPPET_XR_HEADLESS_DUMP", &dir);
        dir
    }
}

/// Sets up a test: `None` (with a printed notice) when the OpenXR loader is not installed.
pub fn harness(env: &[(&str, &str)]) -> Option<Harness> {
    let lock = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    for v in VARS {
        std::env::remove_var(v);
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let library = airpuppet_xr_headless::library_beside_current_exe()
        .expect("the runtime library next to the test binary");
    let manifest = airpuppet_xr_headless::write_manifest(dir.path(), &library).expect("manifest");
    std::env::set_var("XR_RUNTIME_JSON", &manifest);
    for (k, v) in env {
        std::env::set_var(k, v);
    }
    // SAFETY: loads the system OpenXR loader (Debian's libopenxr_loader.so.1).
    let entry = match unsafe { xr::Entry::load(&()) } {
        Ok(e) => e,
        Err(e) => {
            println!(
                "skipping: libopenxr_loader.so.1 cannot be loaded ({e}); install libopenxr-loader1"
            );
            return None;
        }
    };
    VK_MESSAGES.lock().unwrap().clear();
    Some(Harness {
        _lock: lock,
        dir,
        entry,
    })
}

pub fn instance(entry: &xr::Entry, hands: bool) -> xr::Result<xr::Instance> {
    let mut exts = xr::ExtensionSet::default();
    exts.khr_vulkan_enable2 = true;
    exts.khr_convert_timespec_time = true;
    exts.ext_hand_tracking = hands;
    entry.create_instance(
        &xr::ApplicationInfo {
            application_name: "xr-headless-test",
            application_version: 1,
            engine_name: "none",
            engine_version: 0,
            api_version: xr::Version::new(1, 0, 0),
        },
        &exts,
        &[],
        &(),
    )
}

unsafe extern "system" fn on_vk_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    _user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the validation layer passes valid callback data.
    let msg = unsafe { data.as_ref() }
        .filter(|d| !d.p_message.is_null())
        .map(|d| {
            unsafe { CStr::from_ptr(d.p_message) }
                .to_string_lossy()
                .into_owned()
        })
        .unwrap_or_default();
    if let Ok(mut m) = VK_MESSAGES.lock() {
        m.push(format!("{severity:?}: {msg}"));
    }
    vk::FALSE
}

/// Validation messages (warnings and errors) since the harness started.
pub fn vk_messages() -> Vec<String> {
    VK_MESSAGES.lock().unwrap().clone()
}

/// Vulkan created through XR_KHR_vulkan_enable2, as an application does.
pub struct Gpu {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    pub physical: vk::PhysicalDevice,
    pub device: ash::Device,
    pub family: u32,
    pub queue: vk::Queue,
    pool: vk::CommandPool,
    messenger: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
}

fn messenger_info() -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(on_vk_message))
}

impl Gpu {
    pub fn new(instance: &xr::Instance, system: xr::SystemId) -> Gpu {
        Gpu::with(instance, system, true)
    }

    /// `requirements`: whether to call xrGetVulkanGraphicsRequirements2KHR first, as the
    /// spec requires before xrCreateSession.
    pub fn with(instance: &xr::Instance, system: xr::SystemId, requirements: bool) -> Gpu {
        if requirements {
            let reqs = instance
                .graphics_requirements::<xr::Vulkan>(system)
                .expect("requirements");
            assert!(reqs.min_api_version_supported <= xr::Version::new(1, 0, 0));
            assert!(reqs.max_api_version_supported >= xr::Version::new(1, 0, 0));
        }
        // SAFETY: loads the system Vulkan loader.
        let entry = unsafe { ash::Entry::load() }.expect("libvulkan");
        // SAFETY: plain queries and object creation; objects are destroyed in `destroy`.
        unsafe {
            let layers = entry
                .enumerate_instance_layer_properties()
                .unwrap_or_default();
            let validation = c"VK_LAYER_KHRONOS_validation";
            let have_validation = layers
                .iter()
                .any(|l| l.layer_name_as_c_str() == Ok(validation));
            if !have_validation {
                println!("note: VK_LAYER_KHRONOS_validation not installed; Vulkan usage is not validated");
            }
            let layer_ptrs = if have_validation {
                vec![validation.as_ptr()]
            } else {
                vec![]
            };
            let ext_ptrs = [ash::ext::debug_utils::NAME.as_ptr()];
            let app = vk::ApplicationInfo::default()
                .application_name(c"xr-headless-test")
                .api_version(vk::make_api_version(0, 1, 0, 0));
            let mut dbg = messenger_info();
            let ci = vk::InstanceCreateInfo::default()
                .application_info(&app)
                .enabled_layer_names(&layer_ptrs)
                .enabled_extension_names(&ext_ptrs)
                .push_next(&mut dbg);
            let gipa: openxr::sys::platform::VkGetInstanceProcAddr =
                std::mem::transmute(entry.static_fn().get_instance_proc_addr);
            let raw = instance
                .create_vulkan_instance(system, gipa, &ci as *const _ as *const _)
                .expect("xrCreateVulkanInstanceKHR")
                .map_err(vk::Result::from_raw)
                .expect("vkCreateInstance");
            let vk_instance =
                ash::Instance::load(entry.static_fn(), vk::Instance::from_raw(raw as u64));
            let du = ash::ext::debug_utils::Instance::new(&entry, &vk_instance);
            let messenger = du
                .create_debug_utils_messenger(&messenger_info(), None)
                .expect("messenger");
            let physical = vk::PhysicalDevice::from_raw(
                instance
                    .vulkan_graphics_device(system, raw)
                    .expect("xrGetVulkanGraphicsDevice2KHR") as u64,
            );
            let family = vk_instance
                .get_physical_device_queue_family_properties(physical)
                .iter()
                .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS))
                .expect("graphics queue") as u32;
            let prio = [1.0];
            let qci = [vk::DeviceQueueCreateInfo::default()
                .queue_family_index(family)
                .queue_priorities(&prio)];
            let dci = vk::DeviceCreateInfo::default().queue_create_infos(&qci);
            let raw_dev = instance
                .create_vulkan_device(
                    system,
                    gipa,
                    physical.as_raw() as _,
                    &dci as *const _ as *const _,
                )
                .expect("xrCreateVulkanDeviceKHR")
                .map_err(vk::Result::from_raw)
                .expect("vkCreateDevice");
            let device =
                ash::Device::load(vk_instance.fp_v1_0(), vk::Device::from_raw(raw_dev as u64));
            let queue = device.get_device_queue(family, 0);
            let pool = device
                .create_command_pool(
                    &vk::CommandPoolCreateInfo::default()
                        .queue_family_index(family)
                        .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
                    None,
                )
                .expect("pool");
            Gpu {
                entry,
                instance: vk_instance,
                physical,
                device,
                family,
                queue,
                pool,
                messenger: Some((du, messenger)),
            }
        }
    }

    pub fn session_info(&self) -> xr::vulkan::SessionCreateInfo {
        xr::vulkan::SessionCreateInfo {
            instance: self.instance.handle().as_raw() as _,
            physical_device: self.physical.as_raw() as _,
            device: self.device.handle().as_raw() as _,
            queue_family_index: self.family,
            queue_index: 0,
        }
    }

    /// Clears a swapchain image (in COLOR_ATTACHMENT_OPTIMAL, as acquired) to `color`,
    /// leaving it in COLOR_ATTACHMENT_OPTIMAL for release, and waits for the GPU.
    pub fn clear(&self, image: u64, color: [f32; 4]) {
        let d = &self.device;
        let image = vk::Image::from_raw(image);
        let range = vk::ImageSubresourceRange {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            base_mip_level: 0,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        };
        // How the image is used on one side of a barrier: layout, access and stage.
        type Use = (vk::ImageLayout, vk::AccessFlags, vk::PipelineStageFlags);
        let attachment = |access| -> Use {
            let stage = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT;
            (vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL, access, stage)
        };
        let transfer: Use = (
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            vk::AccessFlags::TRANSFER_WRITE,
            vk::PipelineStageFlags::TRANSFER,
        );
        // SAFETY: a one-shot command buffer on the application's queue, waited for.
        unsafe {
            let cb = d
                .allocate_command_buffers(
                    &vk::CommandBufferAllocateInfo::default()
                        .command_pool(self.pool)
                        .level(vk::CommandBufferLevel::PRIMARY)
                        .command_buffer_count(1),
                )
                .unwrap()[0];
            d.begin_command_buffer(
                cb,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )
            .unwrap();
            let transition = |(old, src, from): Use, (new, dst, to): Use| {
                let b = vk::ImageMemoryBarrier::default()
                    .old_layout(old)
                    .new_layout(new)
                    .src_access_mask(src)
                    .dst_access_mask(dst)
                    .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                    .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                    .image(image)
                    .subresource_range(range);
                d.cmd_pipeline_barrier(cb, from, to, vk::DependencyFlags::empty(), &[], &[], &[b]);
            };
            transition(
                attachment(vk::AccessFlags::COLOR_ATTACHMENT_WRITE),
                transfer,
            );
            d.cmd_clear_color_image(
                cb,
                image,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &vk::ClearColorValue { float32: color },
                &[range],
            );
            let read_write =
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE | vk::AccessFlags::COLOR_ATTACHMENT_READ;
            transition(transfer, attachment(read_write));
            d.end_command_buffer(cb).unwrap();
            let fence = d
                .create_fence(&vk::FenceCreateInfo::default(), None)
                .unwrap();
            let cbs = [cb];
            d.queue_submit(
                self.queue,
                &[vk::SubmitInfo::default().command_buffers(&cbs)],
                fence,
            )
            .unwrap();
            d.wait_for_fences(&[fence], true, u64::MAX).unwrap();
            d.destroy_fence(fence, None);
            d.free_command_buffers(self.pool, &cbs);
        }
    }

    /// Destroys the device and instance (after every OpenXR session is gone).
    pub fn destroy(mut self) {
        // SAFETY: nothing uses these objects any more.
        unsafe {
            self.device.device_wait_idle().unwrap();
            self.device.destroy_command_pool(self.pool, None);
            self.device.destroy_device(None);
            if let Some((du, m)) = self.messenger.take() {
                du.destroy_debug_utils_messenger(m, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}

/// Polls every pending event; returns the session states seen, in order.
pub fn poll_states(instance: &xr::Instance, seen: &mut Vec<xr::SessionState>) {
    let mut buf = xr::EventDataBuffer::new();
    while let Some(ev) = instance.poll_event(&mut buf).expect("xrPollEvent") {
        if let xr::Event::SessionStateChanged(e) = ev {
            seen.push(e.state());
        }
    }
}

/// Polls until `state` was seen (at most `tries` polls, sleeping 1 ms between).
pub fn wait_for_state(
    instance: &xr::Instance,
    seen: &mut Vec<xr::SessionState>,
    state: xr::SessionState,
) {
    for _ in 0..1000 {
        poll_states(instance, seen);
        if seen.contains(&state) {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    panic!("never reached {state:?}; saw {seen:?}");
}

pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("session.json parses")
}

/// Decodes a PNG to (width, height, RGBA bytes).
pub fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut dec = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("png header");
    let mut buf = vec![0; dec.output_buffer_size().expect("size")];
    let info = dec.next_frame(&mut buf).expect("png data");
    assert_eq!(info.color_type, png::ColorType::Rgba);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// A session brought up the way an application does, with helpers to run empty frames.
pub struct Live {
    pub states: Vec<xr::SessionState>,
    pub stage: Option<xr::Space>,
    pub waiter: Option<xr::FrameWaiter>,
    pub stream: Option<xr::FrameStream<xr::Vulkan>>,
    pub session: Option<xr::Session<xr::Vulkan>>,
    pub gpu: Option<Gpu>,
    pub system: xr::SystemId,
    pub instance: xr::Instance,
}

impl Live {
    /// Instance, system, Vulkan, session and a STAGE space; polled up to READY (not begun).
    pub fn new(entry: &xr::Entry, hands: bool) -> Live {
        let instance = instance(entry, hands).expect("xrCreateInstance");
        let system = instance
            .system(xr::FormFactor::HEAD_MOUNTED_DISPLAY)
            .expect("xrGetSystem");
        let gpu = Gpu::new(&instance, system);
        // SAFETY: the Vulkan objects were made through this instance and outlive the session.
        let (session, waiter, stream) =
            unsafe { instance.create_session::<xr::Vulkan>(system, &gpu.session_info()) }
                .expect("xrCreateSession");
        let stage = session
            .create_reference_space(xr::ReferenceSpaceType::STAGE, xr::Posef::IDENTITY)
            .expect("stage");
        let mut live = Live {
            states: Vec::new(),
            stage: Some(stage),
            waiter: Some(waiter),
            stream: Some(stream),
            session: Some(session),
            gpu: Some(gpu),
            system,
            instance,
        };
        wait_for_state(&live.instance, &mut live.states, xr::SessionState::READY);
        live
    }

    pub fn session(&self) -> &xr::Session<xr::Vulkan> {
        self.session.as_ref().unwrap()
    }

    pub fn stage(&self) -> &xr::Space {
        self.stage.as_ref().unwrap()
    }

    pub fn raw(&self) -> xr::sys::Session {
        self.session().as_raw()
    }

    pub fn fp(&self) -> &xr::raw::Instance {
        self.instance.fp()
    }

    pub fn begin(&mut self) {
        self.session()
            .begin(xr::ViewConfigurationType::PRIMARY_STEREO)
            .expect("xrBeginSession");
    }

    /// Begins the session and runs empty frames until the application has seen FOCUSED.
    pub fn focus(&mut self) {
        self.begin();
        self.until_focused();
    }

    /// One frame with no layers; polls events first. Returns the frame state.
    pub fn empty_frame(&mut self) -> xr::FrameState {
        poll_states(&self.instance, &mut self.states);
        let fs = self.waiter.as_mut().unwrap().wait().expect("xrWaitFrame");
        let stream = self.stream.as_mut().unwrap();
        stream.begin().expect("xrBeginFrame");
        stream
            .end(
                fs.predicted_display_time,
                xr::EnvironmentBlendMode::OPAQUE,
                &[],
            )
            .expect("xrEndFrame");
        fs
    }

    /// Runs empty frames until the application has seen FOCUSED.
    pub fn until_focused(&mut self) {
        for _ in 0..20 {
            if self.states.last() == Some(&xr::SessionState::FOCUSED) {
                return;
            }
            self.empty_frame();
        }
        panic!("not FOCUSED after 20 frames: {:?}", self.states);
    }

    /// Requests exit, ends the session at STOPPING and waits for EXITING.
    pub fn exit(&mut self) {
        self.session().request_exit().expect("xrRequestExitSession");
        wait_for_state(&self.instance, &mut self.states, xr::SessionState::STOPPING);
        self.session().end().expect("xrEndSession");
        wait_for_state(&self.instance, &mut self.states, xr::SessionState::EXITING);
    }

    /// Destroys the session and its children, then Vulkan; returns the instance.
    pub fn close(mut self) -> xr::Instance {
        self.stage = None;
        self.waiter = None;
        self.stream = None;
        self.session = None;
        if let Some(gpu) = self.gpu.take() {
            gpu.destroy();
        }
        self.instance
    }
}

/// VK_FORMAT_R8G8B8A8_SRGB, the runtime's preferred swapchain format.
pub const SRGB: u32 = 43;

/// A single-sample, single-layer colour swapchain of `format` and `w` × `h`.
pub fn swapchain_info(format: u32, w: u32, h: u32) -> xr::SwapchainCreateInfo<xr::Vulkan> {
    xr::SwapchainCreateInfo {
        create_flags: xr::SwapchainCreateFlags::EMPTY,
        usage_flags: xr::SwapchainUsageFlags::COLOR_ATTACHMENT,
        format,
        sample_count: 1,
        width: w,
        height: h,
        face_count: 1,
        array_size: 1,
        mip_count: 1,
    }
}

/// What xrGetActionState* is asked about: `action` for every hand.
pub fn state_of(action: xr::sys::Action) -> xr::sys::ActionStateGetInfo {
    xr::sys::ActionStateGetInfo {
        ty: xr::sys::ActionStateGetInfo::TYPE,
        next: std::ptr::null(),
        action,
        subaction_path: xr::Path::NULL,
    }
}

/// An XrFrameState for xrWaitFrame to fill.
pub fn frame_state() -> xr::sys::FrameState {
    xr::sys::FrameState {
        ty: xr::sys::FrameState::TYPE,
        next: std::ptr::null_mut(),
        predicted_display_time: xr::Time::from_nanos(0),
        predicted_display_period: xr::Duration::from_nanos(0),
        should_render: false.into(),
    }
}

/// The strings of a JSON array (`session.json`'s states or violations).
pub fn strings(array: &serde_json::Value) -> Vec<String> {
    let items = array.as_array().expect("a JSON array");
    items
        .iter()
        .map(|v| v.as_str().expect("a string").to_owned())
        .collect()
}

/// An XrTime for "now", through XR_KHR_convert_timespec_time.
pub fn xr_now(instance: &xr::Instance) -> xr::Time {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid timespec; CLOCK_MONOTONIC is what the extension converts.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    let ext = instance
        .exts()
        .khr_convert_timespec_time
        .expect("timespec extension");
    let mut t = xr::Time::from_nanos(0);
    // SAFETY: valid pointers to a timespec and an XrTime.
    let r = unsafe { (ext.convert_timespec_time_to_time)(instance.as_raw(), &ts, &mut t) };
    assert_eq!(r, xr::sys::Result::SUCCESS);
    t
}
