//! The runtime's global state: every live handle of every type, behind one mutex, plus
//! handle lookup and violation bookkeeping. It must not implement OpenXR calls or touch
//! Vulkan; the modules that own each object type do that.

use std::collections::HashMap;
use std::sync::{LazyLock, Mutex, MutexGuard};

use openxr_sys as xr;
use xr::Handle as _;

use crate::hand::HandTracker;
use crate::input::{Action, ActionSet};
use crate::instance::Instance;
use crate::session::Session;
use crate::space::Space;
use crate::swapchain::Swapchain;
use crate::util::{viol, Res};

/// Defines `Runtime` with one table of live objects per handle type, and the lookup that
/// turns a handle from the application into its object (XR_ERROR_HANDLE_INVALID when it
/// is not a live handle of that type).
macro_rules! tables {
    ($($table:ident: $handle:ident => $object:ty, $lookup:ident;)*) => {
        pub struct Runtime {
            next_handle: u64,
            $(pub $table: HashMap<u64, $object>,)*
        }

        impl Runtime {
            fn new() -> Runtime {
                Runtime {
                    next_handle: 0x1000,
                    $($table: HashMap::new(),)*
                }
            }

            $(pub fn $lookup(&mut self, h: xr::$handle) -> Res<&mut $object> {
                let raw = h.into_raw();
                self.$table
                    .get_mut(&raw)
                    .ok_or_else(|| invalid(concat!("Xr", stringify!($handle)), raw))
            })*
        }
    };
}

tables! {
    instances: Instance => Instance, instance;
    sessions: Session => Session, session;
    swapchains: Swapchain => Swapchain, swapchain;
    spaces: Space => Space, space;
    action_sets: ActionSet => ActionSet, action_set;
    actions: Action => Action, action;
    hand_trackers: HandTrackerEXT => HandTracker, hand_tracker;
}

static STATE: LazyLock<Mutex<Runtime>> = LazyLock::new(|| Mutex::new(Runtime::new()));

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

/// The handles of the objects in `table` that `pred` picks (the children of an object).
pub fn owned<V>(table: &HashMap<u64, V>, pred: impl Fn(&V) -> bool) -> Vec<u64> {
    table
        .iter()
        .filter(|(_, v)| pred(v))
        .map(|(h, _)| *h)
        .collect()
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

    /// Records that `n` handles of type `kind` (`whose`: " of the session", or "") were
    /// still alive when `call` destroyed their parent; nothing when `n` is 0.
    pub fn leaked(&mut self, instance: u64, call: &str, whose: &str, n: usize, kind: &str) {
        if n > 0 {
            let msg = format!("{call}: {n} {kind} handle(s){whose} were not destroyed");
            self.violation(instance, msg);
        }
    }

    /// A session that must not be lost: XR_ERROR_SESSION_LOST after LOSS_PENDING.
    pub fn live_session(&mut self, h: xr::Session) -> Res<&mut Session> {
        let s = self.session(h)?;
        if s.lost {
            return Err(crate::util::quiet(xr::Result::ERROR_SESSION_LOST));
        }
        Ok(s)
    }

    /// A session already looked up, with its instance, both to change.
    pub fn instance_and_session(&mut self, session: u64) -> (&mut Instance, &mut Session) {
        let s = self.sessions.get_mut(&session).expect("a live session");
        let inst = self.instances.get_mut(&s.instance).expect("its instance");
        (inst, s)
    }
}
