//! The action system's objects and the lookups its commands share: action sets and actions,
//! suggested bindings, the per-hand action states of the last xrSyncActions, subaction
//! slots and which hand an active pose action follows. The commands live in `actions`
//! (action sets and actions), `bindings` (suggested bindings, attaching, interaction
//! profiles, bound sources and their names) and `sync` (xrSyncActions, action states,
//! haptics). It must not locate spaces (it only says which hand an active pose action
//! follows) and must not touch Vulkan.

pub mod actions;
pub mod bindings;
pub mod sync;

use std::collections::HashMap;

use openxr_sys as xr;

use crate::instance::Instance;
use crate::motion::Hand;
use crate::profiles::{self, Kind};
use crate::session::Session;
use crate::state::Runtime;
use crate::util::{bail, Res};

pub use actions::destroy_set;

pub struct ActionSet {
    pub instance: u64,
    pub name: String,
    pub localized: String,
    pub attached: bool,
    pub actions: Vec<u64>,
}

pub struct Action {
    pub set: u64,
    pub name: String,
    pub localized: String,
    pub ty: xr::ActionType,
    pub subactions: Vec<u64>,
}

/// A suggested binding, resolved against its profile.
#[derive(Clone)]
pub struct Binding {
    pub action: u64,
    pub path: u64,
    pub user: &'static str,
    pub comp: &'static profiles::Comp,
}

/// Suggested bindings per interaction profile path id.
pub type Suggestions = HashMap<u64, Vec<Binding>>;

/// One action's state for one subaction slot, as of the last xrSyncActions.
#[derive(Clone, Copy, Default, Debug)]
pub struct InputState {
    pub active: bool,
    pub b: bool,
    pub f: f32,
    /// A vector action's value (thumbstick x, y).
    pub xy: [f32; 2],
    pub changed: bool,
    pub last_change: i64,
}

/// Slots: 0 = no subaction path (all hands), 1 = left hand, 2 = right hand.
#[derive(Default)]
pub struct SyncState {
    pub states: HashMap<(u64, u8), InputState>,
}

fn kind_of(t: xr::ActionType) -> Kind {
    match t {
        xr::ActionType::BOOLEAN_INPUT => Kind::Bool,
        xr::ActionType::FLOAT_INPUT => Kind::Float,
        xr::ActionType::VECTOR2F_INPUT => Kind::Vec2,
        xr::ActionType::POSE_INPUT => Kind::Pose,
        _ => Kind::Haptic,
    }
}

fn slot(inst: &Instance, path: u64) -> u8 {
    match inst.paths.name(path) {
        None => 0,
        Some(profiles::LEFT) => 1,
        Some(profiles::RIGHT) => 2,
        Some(_) => 3,
    }
}

/// Checks a subaction path argument for an action: XR_NULL_PATH or one of its paths.
fn check_subaction(inst: &Instance, action: &Action, path: xr::Path) -> Res<u8> {
    let p = path.into_raw();
    if p == 0 {
        return Ok(0);
    }
    let Some(name) = inst.paths.name(p) else {
        bail!(
            xr::Result::ERROR_PATH_INVALID,
            "subactionPath {p} is not a valid XrPath"
        );
    };
    if !action.subactions.contains(&p) {
        bail!(
            xr::Result::ERROR_PATH_UNSUPPORTED,
            "subactionPath {name} is not a subaction path of action {:?}",
            action.name
        );
    }
    Ok(slot(inst, p))
}

/// Checks the set of an action is attached to the session: XR_ERROR_ACTIONSET_NOT_ATTACHED.
fn check_attached(s: &Session, set: u64) -> Res<()> {
    if !s.attached.as_ref().is_some_and(|a| a.contains(&set)) {
        bail!(
            xr::Result::ERROR_ACTIONSET_NOT_ATTACHED,
            "the action's set is not attached to this session"
        );
    }
    Ok(())
}

/// Which hand an active pose action follows for a subaction slot (None: inactive).
pub fn pose_hand(rt: &Runtime, session: u64, action: u64, subaction: u64) -> Option<Hand> {
    let s = rt.sessions.get(&session)?;
    let inst = rt.instances.get(&s.instance)?;
    let active = |slot: u8| {
        s.sync
            .states
            .get(&(action, slot))
            .is_some_and(|st| st.active)
    };
    match slot(inst, subaction) {
        1 if active(1) => Some(Hand::Left),
        2 if active(2) => Some(Hand::Right),
        0 if active(1) => Some(Hand::Left),
        0 if active(2) => Some(Hand::Right),
        _ => None,
    }
}
