//! The runtime's global state: every live handle of every type, behind one mutex, plus
//! handle lookup and violation bookkeeping. It must not implement OpenXR calls or touch
//! Vulkan; the modules that own each object type do that.

use std::collections::HashMap;
use std::sync::{LazyLock, Mutex, MutexGuard};

use openxr_sys as xr;

use crate::hand::HandTracker;
use crate::input::{Action, ActionSet};
use crate::instance::Instance;
use crate::session::Session;
use crate::space::Space;
use crate::swapchain::Swapchain;
use crate::util::{viol, Res};

pub struct Runtime {
    next_handle: u64,
    pub instances: HashMap<u64, Instance>,
    pub sessions: HashMap<u64, Session>,
    pub swapchains: HashMap<u64, Swapchain>,
    pub spaces: HashMap<u64, Space>,
    pub action_sets: HashMap<u64, ActionSet>,
    pub actions: HashMap<u64, Action>,
    pub hand_trackers: HashMap<u64, HandTracker>,
}

static STATE: LazyLock<Mutex<Runtime>> = LazyLock::new(|| {
    Mutex::new(Runtime {
        next_handle: 0x1000,
        instances: HashMap::new(),
        sessions: HashMap::new(),
        swapchains: HashMap::new(),
        spaces: HashMap::new(),
        action_sets: HashMap::new(),
        actions: HashMap::new(),
        hand_trackers: HashMap::new(),
    })
});

/// Locks the global state. A panic while it was held (already reported as
/// XR_ERROR_RUNTIME_FAILURE) does not make the runtime unusable.
pub fn lock() -> MutexGuard<'static, Runtime> {
    STATE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Prints a violation and records it in every live instance (there is normally one; a
/// violation detected before the handle is known cannot be attributed more precisely).
pub fn report_violation(msg: &str) {
    eprintln!("xr-headless: violation: {msg}");
    let mut rt = lock();
    for inst in rt.instances.values_mut() {
        inst.violations.push(msg.to_owned());
    }
}

fn invalid(kind: &str, h: u64) -> crate::util::Error {
    viol(
        xr::Result::ERROR_HANDLE_INVALID,
        format!("{kind} handle {h:#x} is not a live handle of that type"),
    )
}

impl Runtime {
    /// A fresh handle value; values are never reused, so a stale handle is always invalid.
    pub fn new_handle(&mut self) -> u64 {
        self.next_handle += 1;
        self.next_handle
    }

    /// Records a violation that does not fail the call (the call still succeeds).
    pub fn violation(&mut self, instance: u64, msg: String) {
        eprintln!("xr-headless: violation: {msg}");
        if let Some(inst) = self.instances.get_mut(&instance) {
            inst.violations.push(msg);
        }
    }

    pub fn instance(&mut self, h: xr::Instance) -> Res<&mut Instance> {
        let raw = xr::Handle::into_raw(h);
        self.instances
            .get_mut(&raw)
            .ok_or_else(|| invalid("XrInstance", raw))
    }

    pub fn session(&mut self, h: xr::Session) -> Res<&mut Session> {
        let raw = xr::Handle::into_raw(h);
        self.sessions
            .get_mut(&raw)
            .ok_or_else(|| invalid("XrSession", raw))
    }

    /// A session that must not be lost: XR_ERROR_SESSION_LOST after LOSS_PENDING.
    pub fn live_session(&mut self, h: xr::Session) -> Res<&mut Session> {
        let s = self.session(h)?;
        if s.lost {
            return Err(crate::util::quiet(xr::Result::ERROR_SESSION_LOST));
        }
        Ok(s)
    }

    pub fn swapchain(&mut self, h: xr::Swapchain) -> Res<&mut Swapchain> {
        let raw = xr::Handle::into_raw(h);
        self.swapchains
            .get_mut(&raw)
            .ok_or_else(|| invalid("XrSwapchain", raw))
    }

    pub fn space(&mut self, h: xr::Space) -> Res<&mut Space> {
        let raw = xr::Handle::into_raw(h);
        self.spaces
            .get_mut(&raw)
            .ok_or_else(|| invalid("XrSpace", raw))
    }

    pub fn action_set(&mut self, h: xr::ActionSet) -> Res<&mut ActionSet> {
        let raw = xr::Handle::into_raw(h);
        self.action_sets
            .get_mut(&raw)
            .ok_or_else(|| invalid("XrActionSet", raw))
    }

    pub fn action(&mut self, h: xr::Action) -> Res<&mut Action> {
        let raw = xr::Handle::into_raw(h);
        self.actions
            .get_mut(&raw)
            .ok_or_else(|| invalid("XrAction", raw))
    }

    pub fn hand_tracker(&mut self, h: xr::HandTrackerEXT) -> Res<&mut HandTracker> {
        let raw = xr::Handle::into_raw(h);
        self.hand_trackers
            .get_mut(&raw)
            .ok_or_else(|| invalid("XrHandTrackerEXT", raw))
    }
}
