//! XrSession: creation with an XrGraphicsBindingVulkan2KHR, destruction, xrBeginSession,
//! xrEndSession, xrRequestExitSession and the session state machine (which states are
//! queued as events, and when). The state the application has *seen* (the last
//! XrEventDataSessionStateChanged it polled) is what the state checks use. It must not
//! implement frame timing, swapchains or input; those modules call into it for state
//! changes.

use ash::vk;
use ash::vk::Handle as _;
use openxr_sys as xr;
use xr::Handle as _;

use crate::dispatch::args::{
    BeginSession, CreateSession, DestroySession, EndSession, RequestExitSession,
};
use crate::dump::Capture;
use crate::frame::FrameClock;
use crate::input::SyncState;
use crate::instance::{Event, EventKind, Instance};
use crate::state::{owned, Runtime};
use crate::system::{check_system, check_view_config};
use crate::util::{
    bail, check_no_flags, find_in_chain, hand_out, now_ns, output, quiet, state_name, typed_input,
    Res,
};
use crate::vulkan::{load_instance, SessionVk};

pub struct Session {
    pub instance: u64,
    pub vk: SessionVk,
    /// The state the application has been told about (last polled event).
    pub state: xr::SessionState,
    /// The last state queued (what `state` becomes once every event is polled).
    pub queued: xr::SessionState,
    /// Every state queued, in order, for session.json.
    pub states: Vec<String>,
    pub running: bool,
    pub exit_requested: bool,
    pub lost: bool,
    /// XrTime of xrBeginSession (0 before).
    pub begin_time: i64,
    pub frame: FrameClock,
    pub frames_since_begin: u64,
    pub frames_submitted: u64,
    pub projection_layers: u64,
    pub quad_layers: u64,
    pub capture: Capture,
    pub dumped: bool,
    pub attached: Option<Vec<u64>>,
    /// Current interaction profile path of the hands (0: none).
    pub profile: u64,
    pub hand_trackers_created: u32,
    pub sync: SyncState,
}

impl Session {
    /// Seconds since xrBeginSession at XrTime `t` (0 before the session began).
    pub fn secs(&self, t: i64) -> f64 {
        if self.begin_time == 0 {
            return 0.0;
        }
        ((t - self.begin_time) as f64 / 1e9).max(0.0)
    }

    pub fn focused(&self) -> bool {
        self.state == xr::SessionState::FOCUSED
    }
}

/// Queues a session state change event and logs the state.
pub fn queue_state(inst: &mut Instance, s: &mut Session, handle: u64, state: xr::SessionState) {
    inst.events.push_back(Event {
        session: handle,
        kind: EventKind::State(state),
        time: now_ns(),
    });
    s.queued = state;
    s.states.push(state_name(state));
}

/// Walks a running session down to STOPPING (FOCUSED → VISIBLE → SYNCHRONIZED → STOPPING),
/// as the runtime does when the application or the user asks to exit.
pub fn exit_chain(inst: &mut Instance, s: &mut Session, handle: u64) {
    s.exit_requested = true;
    loop {
        let next = match s.queued {
            xr::SessionState::FOCUSED => xr::SessionState::VISIBLE,
            xr::SessionState::VISIBLE => xr::SessionState::SYNCHRONIZED,
            xr::SessionState::READY => xr::SessionState::SYNCHRONIZED,
            xr::SessionState::SYNCHRONIZED => xr::SessionState::STOPPING,
            _ => return,
        };
        queue_state(inst, s, handle, next);
    }
}

/// The session becomes lost: LOSS_PENDING is queued and every later session call fails
/// with XR_ERROR_SESSION_LOST.
pub fn lose(inst: &mut Instance, s: &mut Session, handle: u64) {
    if !s.lost {
        queue_state(inst, s, handle, xr::SessionState::LOSS_PENDING);
        s.lost = true;
    }
}

/// The Vulkan objects of an XrGraphicsBindingVulkan2KHR, checked against what the
/// instance made through XR_KHR_vulkan_enable2. Bindings the runtime can use but did not
/// make itself are violations that do not fail the call; they are added to `soft`.
fn check_binding(
    inst: &Instance,
    b: &xr::GraphicsBindingVulkanKHR,
    soft: &mut Vec<&'static str>,
) -> Res<(ash::Instance, vk::PhysicalDevice, vk::Device)> {
    let vk_instance = b.instance as usize as u64;
    let physical = b.physical_device as usize as u64;
    let device = b.device as usize as u64;
    if vk_instance == 0 || physical == 0 || device == 0 {
        bail!(
            xr::Result::ERROR_GRAPHICS_DEVICE_INVALID,
            "the graphics binding has a NULL instance, physical device or device"
        );
    }
    if !inst.vk.instances.iter().any(|r| r.raw == vk_instance) {
        soft.push("xrCreateSession: the binding's VkInstance was not created with xrCreateVulkanInstanceKHR");
    }
    match inst.vk.physical {
        Some((p, _)) if p == physical => {}
        _ => bail!(
            xr::Result::ERROR_GRAPHICS_DEVICE_INVALID,
            "the binding's physicalDevice is not the one returned by xrGetVulkanGraphicsDevice2KHR"
        ),
    }
    let ash_instance = load_instance(&inst.vk, vk_instance)?;
    let pd = vk::PhysicalDevice::from_raw(physical);
    // SAFETY: the physical device belongs to the instance (checked above).
    let families = unsafe { ash_instance.get_physical_device_queue_family_properties(pd) };
    let Some(family) = families.get(b.queue_family_index as usize) else {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "queueFamilyIndex {} does not exist",
            b.queue_family_index
        );
    };
    if !family.queue_flags.contains(vk::QueueFlags::GRAPHICS) {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "queue family {} has no graphics capability",
            b.queue_family_index
        );
    }
    match inst.vk.devices.iter().find(|d| d.raw == device) {
        Some(d) => {
            let count = d
                .queues
                .iter()
                .filter(|(f, _)| *f == b.queue_family_index)
                .map(|(_, c)| *c)
                .sum::<u32>();
            if b.queue_index >= count {
                bail!(
                    xr::Result::ERROR_VALIDATION_FAILURE,
                    "queue {} of family {} was not created with the VkDevice ({} queue(s))",
                    b.queue_index,
                    b.queue_family_index,
                    count
                );
            }
            if d.physical != physical || d.instance != vk_instance {
                bail!(
                    xr::Result::ERROR_GRAPHICS_DEVICE_INVALID,
                    "the binding's device does not belong to its physical device/instance"
                );
            }
        }
        None => {
            soft.push("xrCreateSession: the binding's VkDevice was not created with xrCreateVulkanDeviceKHR");
            if b.queue_index != 0 {
                bail!(
                    xr::Result::ERROR_VALIDATION_FAILURE,
                    "queueIndex {} cannot be checked for a device the runtime did not create",
                    b.queue_index
                );
            }
        }
    }
    Ok((ash_instance, pd, vk::Device::from_raw(device)))
}

impl Session {
    fn new(instance: u64, vk: SessionVk) -> Session {
        Session {
            instance,
            vk,
            state: xr::SessionState::UNKNOWN,
            queued: xr::SessionState::UNKNOWN,
            states: Vec::new(),
            running: false,
            exit_requested: false,
            lost: false,
            begin_time: 0,
            frame: FrameClock::default(),
            frames_since_begin: 0,
            frames_submitted: 0,
            projection_layers: 0,
            quad_layers: 0,
            capture: Capture::default(),
            dumped: false,
            attached: None,
            profile: 0,
            hand_trackers_created: 0,
            sync: SyncState::default(),
        }
    }

    /// XR_ERROR_SESSION_NOT_RUNNING unless xrBeginSession began the session.
    pub fn require_running(&self) -> Res<()> {
        if !self.running {
            bail!(
                xr::Result::ERROR_SESSION_NOT_RUNNING,
                "the session is not running"
            );
        }
        Ok(())
    }
}

/// xrCreateSession.
pub unsafe fn create_session(rt: &mut Runtime, a: CreateSession) -> Res {
    let inst_raw = a.instance.into_raw();
    let inst = rt.instance(a.instance)?;
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "createInfo")? };
    let out = output(a.out, "session")?;
    check_no_flags(info.create_flags.into_raw(), "createInfo.createFlags")?;
    check_system(inst, info.system_id)?;
    if !inst.vk.requirements_queried {
        bail!(
            xr::Result::ERROR_GRAPHICS_REQUIREMENTS_CALL_MISSING,
            "xrGetVulkanGraphicsRequirements2KHR was not called before xrCreateSession"
        );
    }
    // SAFETY: walking the application's input chain.
    let binding =
        unsafe { find_in_chain(info.next, xr::StructureType::GRAPHICS_BINDING_VULKAN_KHR) };
    if binding.is_null() || !inst.ext.vulkan2 {
        bail!(
            xr::Result::ERROR_GRAPHICS_DEVICE_INVALID,
            "no XrGraphicsBindingVulkan2KHR in createInfo.next (and XR_KHR_vulkan_enable2 enabled)"
        );
    }
    // SAFETY: the chained structure has this type, as its `type` says.
    let b = unsafe { &*(binding as *const xr::GraphicsBindingVulkanKHR) };
    let mut soft = Vec::new();
    let (ash_instance, pd, device) = check_binding(inst, b, &mut soft)?;
    if rt.sessions.values().any(|s| s.instance == inst_raw) {
        return Err(quiet(xr::Result::ERROR_LIMIT_REACHED));
    }
    let (family, queue) = (b.queue_family_index, b.queue_index);
    // SAFETY: the device and queue were validated against the records above.
    let svk = match unsafe { SessionVk::new(ash_instance, pd, device, family, queue) } {
        Ok(v) => v,
        Err(e) => {
            eprintln!("xr-headless: cannot set up Vulkan for the session: {e}");
            return Err(quiet(xr::Result::ERROR_RUNTIME_FAILURE));
        }
    };
    for m in soft {
        rt.violation(inst_raw, m.to_owned());
    }
    let h = rt.new_handle();
    let mut s = Session::new(inst_raw, svk);
    let inst = rt.instances.get_mut(&inst_raw).expect("checked above");
    queue_state(inst, &mut s, h, xr::SessionState::IDLE);
    queue_state(inst, &mut s, h, xr::SessionState::READY);
    rt.sessions.insert(h, s);
    hand_out(out, h)
}

/// Tears a session down with its children (reporting children the application leaked).
pub fn destroy(rt: &mut Runtime, h: u64) {
    let Some(inst_raw) = rt.sessions.get(&h).map(|s| s.instance) else {
        return;
    };
    let dump = rt
        .instances
        .get(&inst_raw)
        .is_some_and(|i| i.cfg.dump.is_some());
    if dump && !rt.sessions[&h].dumped {
        crate::dump::write(rt, h);
    }
    let swapchains = owned(&rt.swapchains, |s| s.session == h);
    let spaces = owned(&rt.spaces, |s| s.session == h);
    let trackers = owned(&rt.hand_trackers, |t| t.session == h);
    for (n, kind) in [
        (swapchains.len(), "XrSwapchain"),
        (spaces.len(), "XrSpace"),
        (trackers.len(), "XrHandTrackerEXT"),
    ] {
        rt.leaked(inst_raw, "xrDestroySession", " of the session", n, kind);
    }
    if let Some(s) = rt.sessions.get(&h) {
        s.vk.wait_idle();
    }
    for sc in swapchains {
        if let Some(sc) = rt.swapchains.remove(&sc) {
            if let Some(s) = rt.sessions.get(&h) {
                s.vk.destroy_images(&sc.images);
            }
        }
    }
    for sp in spaces {
        rt.spaces.remove(&sp);
    }
    for t in trackers {
        rt.hand_trackers.remove(&t);
    }
    if let Some(s) = rt.sessions.remove(&h) {
        s.vk.destroy();
    }
    if let Some(inst) = rt.instances.get_mut(&inst_raw) {
        inst.events.retain(|e| e.session != h);
    }
}

/// xrDestroySession.
pub unsafe fn destroy_session(rt: &mut Runtime, a: DestroySession) -> Res {
    rt.session(a.session)?;
    destroy(rt, a.session.into_raw());
    Ok(xr::Result::SUCCESS)
}

/// xrBeginSession.
pub unsafe fn begin_session(rt: &mut Runtime, a: BeginSession) -> Res {
    let s = rt.live_session(a.session)?;
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "beginInfo")? };
    if s.running {
        bail!(
            xr::Result::ERROR_SESSION_RUNNING,
            "the session is already running"
        );
    }
    if s.state != xr::SessionState::READY {
        bail!(
            xr::Result::ERROR_SESSION_NOT_READY,
            "the session is {} (as last polled), not READY",
            state_name(s.state)
        );
    }
    check_view_config(info.primary_view_configuration_type)?;
    s.running = true;
    s.begin_time = now_ns();
    s.frame = FrameClock::default();
    s.frames_since_begin = 0;
    Ok(xr::Result::SUCCESS)
}

/// xrEndSession.
pub unsafe fn end_session(rt: &mut Runtime, a: EndSession) -> Res {
    let s = rt.live_session(a.session)?;
    s.require_running()?;
    if s.state != xr::SessionState::STOPPING {
        bail!(
            xr::Result::ERROR_SESSION_NOT_STOPPING,
            "the session is {} (as last polled), not STOPPING",
            state_name(s.state)
        );
    }
    let h = a.session.into_raw();
    let (inst, s) = rt.instance_and_session(h);
    s.running = false;
    s.frame = FrameClock::default();
    queue_state(inst, s, h, xr::SessionState::IDLE);
    let next = if s.exit_requested {
        xr::SessionState::EXITING
    } else {
        xr::SessionState::READY
    };
    queue_state(inst, s, h, next);
    if inst.cfg.dump.is_some() {
        crate::dump::write(rt, h);
    }
    Ok(xr::Result::SUCCESS)
}

/// xrRequestExitSession.
pub unsafe fn request_exit_session(rt: &mut Runtime, a: RequestExitSession) -> Res {
    rt.live_session(a.session)?.require_running()?;
    let h = a.session.into_raw();
    let (inst, s) = rt.instance_and_session(h);
    exit_chain(inst, s, h);
    Ok(xr::Result::SUCCESS)
}
