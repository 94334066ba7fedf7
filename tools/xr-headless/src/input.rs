//! The action system: action sets and actions, suggested bindings, attaching to a session,
//! the current interaction profile, xrSyncActions (sampling the motion script), action
//! states, haptics, bound sources and localized names. It must not locate spaces (it only
//! says which hand an active pose action follows) and must not touch Vulkan.

use std::collections::HashMap;
use std::ffi::c_char;

use openxr_sys as xr;

use crate::instance::{path_well_formed, Event, EventKind, Instance};
use crate::motion::{Hand, HandSample};
use crate::profiles::{self, Kind, Src};
use crate::state::{lock, Runtime};
use crate::util::{
    bail, check_type, fixed_str, guard, input, now_ns, output, quiet, two_call, two_call_str, Res,
};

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

fn valid_name(name: &str) -> bool {
    name.bytes()
        .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b"-_.".contains(&b))
}

/// Validates an action (set) name pair from fixed-size arrays.
fn names(name: &[c_char], localized: &[c_char], what: &str) -> Res<(String, String)> {
    let Some(n) = fixed_str(name) else {
        bail!(
            xr::Result::ERROR_NAME_INVALID,
            "{what} name is not NUL-terminated UTF-8"
        );
    };
    if n.is_empty() {
        bail!(xr::Result::ERROR_NAME_INVALID, "{what} name is empty");
    }
    if !valid_name(&n) {
        bail!(
            xr::Result::ERROR_PATH_FORMAT_INVALID,
            "{what} name {n:?} has characters other than a-z 0-9 - _ ."
        );
    }
    match fixed_str(localized) {
        Some(l) if !l.is_empty() => Ok((n, l)),
        _ => bail!(
            xr::Result::ERROR_LOCALIZED_NAME_INVALID,
            "{what} localized name is empty or invalid"
        ),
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

pub unsafe extern "system" fn create_action_set(
    instance: xr::Instance,
    info: *const xr::ActionSetCreateInfo,
    out: *mut xr::ActionSet,
) -> xr::Result {
    guard("xrCreateActionSet", || {
        let mut rt = lock();
        let raw = xr::Handle::into_raw(instance);
        rt.instance(instance)?;
        // SAFETY: application-provided input structure.
        let info = unsafe { input(info, "createInfo")? };
        check_type(
            info.ty,
            xr::StructureType::ACTION_SET_CREATE_INFO,
            "createInfo",
        )?;
        let out = output(out, "actionSet")?;
        let (name, localized) = names(
            &info.action_set_name,
            &info.localized_action_set_name,
            "action set",
        )?;
        for s in rt.action_sets.values().filter(|s| s.instance == raw) {
            if s.name == name {
                bail!(
                    xr::Result::ERROR_NAME_DUPLICATED,
                    "an action set is already named {name:?}"
                );
            }
            if s.localized == localized {
                bail!(
                    xr::Result::ERROR_LOCALIZED_NAME_DUPLICATED,
                    "an action set already has the localized name {localized:?}"
                );
            }
        }
        let h = rt.new_handle();
        rt.action_sets.insert(
            h,
            ActionSet {
                instance: raw,
                name,
                localized,
                attached: false,
                actions: Vec::new(),
            },
        );
        // SAFETY: checked non-null.
        unsafe { *out = xr::Handle::from_raw(h) };
        Ok(xr::Result::SUCCESS)
    })
}

/// Removes an action set and its actions.
pub fn destroy_set(rt: &mut Runtime, h: u64) {
    if let Some(set) = rt.action_sets.remove(&h) {
        for a in set.actions {
            rt.actions.remove(&a);
        }
    }
}

pub unsafe extern "system" fn destroy_action_set(set: xr::ActionSet) -> xr::Result {
    guard("xrDestroyActionSet", || {
        let mut rt = lock();
        rt.action_set(set)?;
        destroy_set(&mut rt, xr::Handle::into_raw(set));
        Ok(xr::Result::SUCCESS)
    })
}

pub unsafe extern "system" fn create_action(
    set: xr::ActionSet,
    info: *const xr::ActionCreateInfo,
    out: *mut xr::Action,
) -> xr::Result {
    guard("xrCreateAction", || {
        let mut rt = lock();
        let set_raw = xr::Handle::into_raw(set);
        let s = rt.action_set(set)?;
        let inst_raw = s.instance;
        let attached = s.attached;
        let existing = s.actions.clone();
        // SAFETY: application-provided input structure.
        let info = unsafe { input(info, "createInfo")? };
        check_type(info.ty, xr::StructureType::ACTION_CREATE_INFO, "createInfo")?;
        let out = output(out, "action")?;
        if attached {
            bail!(
                xr::Result::ERROR_ACTIONSETS_ALREADY_ATTACHED,
                "the action set is attached to a session; it can no longer get actions"
            );
        }
        let (name, localized) = names(&info.action_name, &info.localized_action_name, "action")?;
        if !matches!(
            info.action_type,
            xr::ActionType::BOOLEAN_INPUT
                | xr::ActionType::FLOAT_INPUT
                | xr::ActionType::VECTOR2F_INPUT
                | xr::ActionType::POSE_INPUT
                | xr::ActionType::VIBRATION_OUTPUT
        ) {
            bail!(
                xr::Result::ERROR_VALIDATION_FAILURE,
                "{} is not a valid XrActionType",
                info.action_type.into_raw()
            );
        }
        for a in existing.iter().filter_map(|a| rt.actions.get(a)) {
            if a.name == name {
                bail!(
                    xr::Result::ERROR_NAME_DUPLICATED,
                    "the set already has an action named {name:?}"
                );
            }
            if a.localized == localized {
                bail!(
                    xr::Result::ERROR_LOCALIZED_NAME_DUPLICATED,
                    "the set already has an action with the localized name {localized:?}"
                );
            }
        }
        if info.count_subaction_paths > 0 && info.subaction_paths.is_null() {
            bail!(
                xr::Result::ERROR_VALIDATION_FAILURE,
                "subactionPaths is NULL"
            );
        }
        let inst = &rt.instances[&inst_raw];
        let mut subs = Vec::new();
        for i in 0..info.count_subaction_paths as usize {
            // SAFETY: the array has countSubactionPaths entries.
            let p = unsafe { *info.subaction_paths.add(i) }.into_raw();
            let Some(n) = inst.paths.name(p) else {
                bail!(
                    xr::Result::ERROR_PATH_INVALID,
                    "subactionPaths[{i}] is not a valid XrPath"
                );
            };
            if !profiles::TOP_LEVEL.contains(&n) || subs.contains(&p) {
                bail!(
                    xr::Result::ERROR_PATH_UNSUPPORTED,
                    "subactionPaths[{i}] {n} is not a top-level user path (or is repeated)"
                );
            }
            subs.push(p);
        }
        let h = rt.new_handle();
        rt.actions.insert(
            h,
            Action {
                set: set_raw,
                name,
                localized,
                ty: info.action_type,
                subactions: subs,
            },
        );
        rt.action_sets
            .get_mut(&set_raw)
            .expect("checked")
            .actions
            .push(h);
        // SAFETY: checked non-null.
        unsafe { *out = xr::Handle::from_raw(h) };
        Ok(xr::Result::SUCCESS)
    })
}

pub unsafe extern "system" fn destroy_action(action: xr::Action) -> xr::Result {
    guard("xrDestroyAction", || {
        let mut rt = lock();
        let raw = xr::Handle::into_raw(action);
        let set = rt.action(action)?.set;
        rt.actions.remove(&raw);
        if let Some(s) = rt.action_sets.get_mut(&set) {
            s.actions.retain(|a| *a != raw);
        }
        Ok(xr::Result::SUCCESS)
    })
}

pub unsafe extern "system" fn suggest_interaction_profile_bindings(
    instance: xr::Instance,
    info: *const xr::InteractionProfileSuggestedBinding,
) -> xr::Result {
    guard("xrSuggestInteractionProfileBindings", || {
        let mut rt = lock();
        let raw = xr::Handle::into_raw(instance);
        rt.instance(instance)?;
        // SAFETY: application-provided input structure.
        let info = unsafe { input(info, "suggestedBindings")? };
        check_type(
            info.ty,
            xr::StructureType::INTERACTION_PROFILE_SUGGESTED_BINDING,
            "suggestedBindings",
        )?;
        let inst = &rt.instances[&raw];
        let pp = info.interaction_profile.into_raw();
        let Some(pname) = inst.paths.name(pp) else {
            bail!(
                xr::Result::ERROR_PATH_INVALID,
                "interactionProfile {pp} is not a valid XrPath"
            );
        };
        let Some(profile) = profiles::find(pname) else {
            bail!(
                xr::Result::ERROR_PATH_UNSUPPORTED,
                "{pname} is not an interaction profile this runtime knows"
            );
        };
        if info.count_suggested_bindings == 0 || info.suggested_bindings.is_null() {
            bail!(
                xr::Result::ERROR_VALIDATION_FAILURE,
                "countSuggestedBindings must be > 0 with an array"
            );
        }
        let mut out = Vec::new();
        let mut soft = Vec::new();
        for i in 0..info.count_suggested_bindings as usize {
            // SAFETY: the array has countSuggestedBindings entries.
            let b = unsafe { &*info.suggested_bindings.add(i) };
            let ah = xr::Handle::into_raw(b.action);
            let Some(action) = rt.actions.get(&ah) else {
                bail!(
                    xr::Result::ERROR_HANDLE_INVALID,
                    "suggestedBindings[{i}].action is not a live XrAction"
                );
            };
            let set = &rt.action_sets[&action.set];
            if set.instance != raw {
                bail!(
                    xr::Result::ERROR_HANDLE_INVALID,
                    "suggestedBindings[{i}].action belongs to another instance"
                );
            }
            if set.attached {
                bail!(
                    xr::Result::ERROR_ACTIONSETS_ALREADY_ATTACHED,
                    "suggestedBindings[{i}].action's set is already attached to a session"
                );
            }
            let bp = b.binding.into_raw();
            let Some(bname) = inst.paths.name(bp) else {
                bail!(
                    xr::Result::ERROR_PATH_INVALID,
                    "suggestedBindings[{i}].binding is not a valid XrPath"
                );
            };
            let kind = kind_of(action.ty);
            let resolved = match profiles::resolve(profile, bname, kind) {
                Ok(r) => r,
                Err(()) => bail!(
                    xr::Result::ERROR_PATH_UNSUPPORTED,
                    "{bname} is not a path of {pname}"
                ),
            };
            let Some((user, comp)) = resolved else {
                soft.push(format!(
                    "xrSuggestInteractionProfileBindings: {bname} cannot drive action {:?} of type {:?}; binding ignored",
                    action.name, action.ty
                ));
                continue;
            };
            if !action.subactions.is_empty()
                && !action
                    .subactions
                    .iter()
                    .any(|p| inst.paths.name(*p) == Some(user))
            {
                bail!(
                    xr::Result::ERROR_PATH_UNSUPPORTED,
                    "{bname} is for {user}, which is not a subaction path of action {:?}",
                    action.name
                );
            }
            out.push(Binding {
                action: ah,
                path: bp,
                user,
                comp,
            });
        }
        if rt
            .action_sets
            .values()
            .any(|s| s.instance == raw && s.attached)
        {
            bail!(
                xr::Result::ERROR_ACTIONSETS_ALREADY_ATTACHED,
                "action sets of this instance are already attached to a session"
            );
        }
        for m in soft {
            rt.violation(raw, m);
        }
        rt.instances
            .get_mut(&raw)
            .expect("live")
            .suggestions
            .insert(pp, out);
        Ok(xr::Result::SUCCESS)
    })
}

pub unsafe extern "system" fn attach_session_action_sets(
    session: xr::Session,
    info: *const xr::SessionActionSetsAttachInfo,
) -> xr::Result {
    guard("xrAttachSessionActionSets", || {
        let mut rt = lock();
        let sh = xr::Handle::into_raw(session);
        let s = rt.live_session(session)?;
        let inst_raw = s.instance;
        let already = s.attached.is_some();
        // SAFETY: application-provided input structure.
        let info = unsafe { input(info, "attachInfo")? };
        check_type(
            info.ty,
            xr::StructureType::SESSION_ACTION_SETS_ATTACH_INFO,
            "attachInfo",
        )?;
        if already {
            bail!(
                xr::Result::ERROR_ACTIONSETS_ALREADY_ATTACHED,
                "action sets are already attached to this session"
            );
        }
        if info.count_action_sets == 0 || info.action_sets.is_null() {
            bail!(
                xr::Result::ERROR_VALIDATION_FAILURE,
                "countActionSets must be > 0 with an array"
            );
        }
        let mut sets = Vec::new();
        for i in 0..info.count_action_sets as usize {
            // SAFETY: the array has countActionSets entries.
            let h = unsafe { *info.action_sets.add(i) };
            let set = rt.action_set(h)?;
            if set.instance != inst_raw {
                bail!(
                    xr::Result::ERROR_HANDLE_INVALID,
                    "actionSets[{i}] belongs to another instance"
                );
            }
            sets.push(xr::Handle::into_raw(h));
        }
        for h in &sets {
            rt.action_sets.get_mut(h).expect("checked").attached = true;
        }
        let inst = rt.instances.get_mut(&inst_raw).expect("live");
        let preference: Vec<String> = match &inst.cfg.profile {
            Some(p) => vec![p.clone()],
            None => profiles::PREFERENCE.iter().map(|p| p.to_string()).collect(),
        };
        let mut profile = 0;
        for p in preference {
            let id = inst.paths.intern(&p);
            if inst.suggestions.get(&id).is_some_and(|b| !b.is_empty()) {
                profile = id;
                break;
            }
        }
        if profile != 0 {
            inst.events.push_back(Event {
                session: sh,
                kind: EventKind::ProfileChanged,
                time: now_ns(),
            });
        }
        let s = rt.sessions.get_mut(&sh).expect("live");
        s.attached = Some(sets);
        s.profile = profile;
        Ok(xr::Result::SUCCESS)
    })
}

pub unsafe extern "system" fn get_current_interaction_profile(
    session: xr::Session,
    top: xr::Path,
    out: *mut xr::InteractionProfileState,
) -> xr::Result {
    guard("xrGetCurrentInteractionProfile", || {
        let mut rt = lock();
        let s = rt.live_session(session)?;
        let (inst_raw, attached, profile) = (s.instance, s.attached.is_some(), s.profile);
        let out = output(out, "interactionProfile")?;
        // SAFETY: checked non-null.
        check_type(
            unsafe { (*out).ty },
            xr::StructureType::INTERACTION_PROFILE_STATE,
            "interactionProfile",
        )?;
        let inst = &rt.instances[&inst_raw];
        let Some(name) = inst.paths.name(top.into_raw()) else {
            bail!(
                xr::Result::ERROR_PATH_INVALID,
                "topLevelUserPath is not a valid XrPath"
            );
        };
        if !profiles::TOP_LEVEL.contains(&name) {
            bail!(
                xr::Result::ERROR_PATH_UNSUPPORTED,
                "{name} is not a top-level user path"
            );
        }
        if !attached {
            bail!(
                xr::Result::ERROR_ACTIONSET_NOT_ATTACHED,
                "no action sets are attached to the session yet"
            );
        }
        let p = if name == profiles::LEFT || name == profiles::RIGHT {
            profile
        } else {
            0
        };
        // SAFETY: checked non-null.
        unsafe { (*out).interaction_profile = xr::Path::from_raw(p) };
        Ok(xr::Result::SUCCESS)
    })
}

/// The value a component reports for a sampled hand: (bool, float).
fn read(src: Src, h: &HandSample) -> (bool, f32) {
    let b = |v: bool| (v, if v { 1.0 } else { 0.0 });
    match src {
        Src::Trigger => (h.trigger >= 0.5, h.trigger),
        Src::TriggerClick => b(h.trigger >= 0.5),
        Src::TriggerTouch => b(h.trigger > 0.0),
        Src::Squeeze => (h.squeeze >= 0.5, h.squeeze),
        Src::SqueezeClick => b(h.squeeze >= 0.5),
        Src::A => b(h.a),
        Src::B => b(h.b),
        Src::Menu => b(h.menu),
        // An axis read as a boolean is pressed past half way.
        Src::ThumbstickX => (h.thumbstick[0] >= 0.5, h.thumbstick[0]),
        Src::ThumbstickY => (h.thumbstick[1] >= 0.5, h.thumbstick[1]),
        Src::Thumbstick | Src::Zero | Src::Pose | Src::Haptic => (false, 0.0),
    }
}

fn length(v: [f32; 2]) -> f32 {
    v[0].hypot(v[1])
}

/// The value a vector component reports for a sampled hand.
fn read_xy(src: Src, h: &HandSample) -> [f32; 2] {
    match src {
        Src::Thumbstick => h.thumbstick,
        _ => [0.0, 0.0],
    }
}

pub unsafe extern "system" fn sync_actions(
    session: xr::Session,
    info: *const xr::ActionsSyncInfo,
) -> xr::Result {
    guard("xrSyncActions", || {
        let mut rt = lock();
        let sh = xr::Handle::into_raw(session);
        let s = rt.live_session(session)?;
        let inst_raw = s.instance;
        let attached = s.attached.clone().unwrap_or_default();
        let focused = s.focused();
        let secs_now = s.secs(now_ns());
        let profile = s.profile;
        // SAFETY: application-provided input structure.
        let info = unsafe { input(info, "syncInfo")? };
        check_type(info.ty, xr::StructureType::ACTIONS_SYNC_INFO, "syncInfo")?;
        if info.count_active_action_sets > 0 && info.active_action_sets.is_null() {
            bail!(
                xr::Result::ERROR_VALIDATION_FAILURE,
                "activeActionSets is NULL"
            );
        }
        let inst = &rt.instances[&inst_raw];
        let mut active: Vec<(u64, u8)> = Vec::new();
        for i in 0..info.count_active_action_sets as usize {
            // SAFETY: the array has countActiveActionSets entries.
            let a = unsafe { &*info.active_action_sets.add(i) };
            let set = xr::Handle::into_raw(a.action_set);
            let Some(set_obj) = rt.action_sets.get(&set) else {
                bail!(
                    xr::Result::ERROR_HANDLE_INVALID,
                    "activeActionSets[{i}].actionSet is not a live XrActionSet"
                );
            };
            if !attached.contains(&set) {
                bail!(
                    xr::Result::ERROR_ACTIONSET_NOT_ATTACHED,
                    "activeActionSets[{i}].actionSet is not attached to the session"
                );
            }
            let sp = a.subaction_path.into_raw();
            if sp != 0 {
                let Some(name) = inst.paths.name(sp) else {
                    bail!(
                        xr::Result::ERROR_PATH_INVALID,
                        "activeActionSets[{i}].subactionPath is not a valid XrPath"
                    );
                };
                let declared = set_obj
                    .actions
                    .iter()
                    .filter_map(|a| rt.actions.get(a))
                    .any(|a| a.subactions.contains(&sp));
                if !declared {
                    bail!(
                        xr::Result::ERROR_PATH_UNSUPPORTED,
                        "activeActionSets[{i}].subactionPath {name} is not a subaction path of any action in the set"
                    );
                }
            }
            active.push((set, slot(inst, sp)));
        }
        let now = now_ns();
        let bindings = inst.suggestions.get(&profile).cloned().unwrap_or_default();
        let hands = [
            inst.motion.sample(Hand::Left, secs_now),
            inst.motion.sample(Hand::Right, secs_now),
        ];
        let mut fresh: HashMap<(u64, u8), InputState> = HashMap::new();
        for set in &attached {
            let Some(set_obj) = rt.action_sets.get(set) else {
                continue;
            };
            for &ah in &set_obj.actions {
                let Some(action) = rt.actions.get(&ah) else {
                    continue;
                };
                let kind = kind_of(action.ty);
                let mut per_hand = [InputState::default(); 2];
                for (hi, user) in [profiles::LEFT, profiles::RIGHT].iter().enumerate() {
                    let set_active = active
                        .iter()
                        .any(|(s, sl)| s == set && (*sl == 0 || *sl == hi as u8 + 1));
                    let bound: Vec<&Binding> = bindings
                        .iter()
                        .filter(|b| b.action == ah && b.user == *user)
                        .collect();
                    if !focused || !set_active || bound.is_empty() {
                        continue;
                    }
                    let mut st = InputState {
                        active: true,
                        ..Default::default()
                    };
                    for b in bound {
                        let (bv, fv) = read(b.comp.2, &hands[hi]);
                        st.b |= bv;
                        if fv.abs() > st.f.abs() {
                            st.f = fv;
                        }
                        let xy = read_xy(b.comp.2, &hands[hi]);
                        if length(xy) > length(st.xy) {
                            st.xy = xy;
                        }
                    }
                    if kind == Kind::Bool {
                        st.f = if st.b { 1.0 } else { 0.0 };
                    }
                    per_hand[hi] = st;
                }
                let mut all = InputState::default();
                for h in &per_hand {
                    if h.active {
                        all.active = true;
                        all.b |= h.b;
                        if h.f.abs() > all.f.abs() {
                            all.f = h.f;
                        }
                        if length(h.xy) > length(all.xy) {
                            all.xy = h.xy;
                        }
                    }
                }
                for (slot, mut st) in [(0u8, all), (1, per_hand[0]), (2, per_hand[1])] {
                    let prev = s_prev(&rt, sh, ah, slot);
                    if st.active {
                        let differs = prev.b != st.b || prev.f != st.f || prev.xy != st.xy;
                        st.changed = prev.active && differs;
                        st.last_change = if !prev.active || differs {
                            now
                        } else {
                            prev.last_change
                        };
                    }
                    fresh.insert((ah, slot), st);
                }
            }
        }
        rt.sessions.get_mut(&sh).expect("live").sync.states = fresh;
        Ok(if focused {
            xr::Result::SUCCESS
        } else {
            xr::Result::SESSION_NOT_FOCUSED
        })
    })
}

fn s_prev(rt: &Runtime, session: u64, action: u64, slot: u8) -> InputState {
    rt.sessions
        .get(&session)
        .and_then(|s| s.sync.states.get(&(action, slot)).copied())
        .unwrap_or_default()
}

/// Common checks of the xrGetActionState* calls; returns the state for the slot.
fn action_state(
    rt: &mut Runtime,
    session: xr::Session,
    info: *const xr::ActionStateGetInfo,
    want: xr::ActionType,
) -> Res<InputState> {
    let sh = xr::Handle::into_raw(session);
    let inst_raw = rt.live_session(session)?.instance;
    // SAFETY: application-provided input structure.
    let info = unsafe { input(info, "getInfo")? };
    check_type(info.ty, xr::StructureType::ACTION_STATE_GET_INFO, "getInfo")?;
    let ah = xr::Handle::into_raw(info.action);
    let action = rt.action(info.action)?;
    let set = action.set;
    if action.ty != want {
        bail!(
            xr::Result::ERROR_ACTION_TYPE_MISMATCH,
            "action {:?} is {:?}, not {want:?}",
            action.name,
            action.ty
        );
    }
    let action = &rt.actions[&ah];
    let slot = check_subaction(&rt.instances[&inst_raw], action, info.subaction_path)?;
    let attached = rt.sessions[&sh]
        .attached
        .as_ref()
        .is_some_and(|a| a.contains(&set));
    if !attached {
        bail!(
            xr::Result::ERROR_ACTIONSET_NOT_ATTACHED,
            "the action's set is not attached to this session"
        );
    }
    Ok(s_prev(rt, sh, ah, slot))
}

pub unsafe extern "system" fn get_action_state_boolean(
    session: xr::Session,
    info: *const xr::ActionStateGetInfo,
    state: *mut xr::ActionStateBoolean,
) -> xr::Result {
    guard("xrGetActionStateBoolean", || {
        let mut rt = lock();
        let st = action_state(&mut rt, session, info, xr::ActionType::BOOLEAN_INPUT)?;
        let state = output(state, "state")?;
        // SAFETY: checked non-null; the application owns the structure.
        let o = unsafe { &mut *state };
        check_type(o.ty, xr::StructureType::ACTION_STATE_BOOLEAN, "state")?;
        o.is_active = st.active.into();
        o.current_state = (st.active && st.b).into();
        o.changed_since_last_sync = st.changed.into();
        o.last_change_time = xr::Time::from_nanos(if st.active { st.last_change } else { 0 });
        Ok(xr::Result::SUCCESS)
    })
}

pub unsafe extern "system" fn get_action_state_float(
    session: xr::Session,
    info: *const xr::ActionStateGetInfo,
    state: *mut xr::ActionStateFloat,
) -> xr::Result {
    guard("xrGetActionStateFloat", || {
        let mut rt = lock();
        let st = action_state(&mut rt, session, info, xr::ActionType::FLOAT_INPUT)?;
        let state = output(state, "state")?;
        // SAFETY: checked non-null; the application owns the structure.
        let o = unsafe { &mut *state };
        check_type(o.ty, xr::StructureType::ACTION_STATE_FLOAT, "state")?;
        o.is_active = st.active.into();
        o.current_state = if st.active { st.f } else { 0.0 };
        o.changed_since_last_sync = st.changed.into();
        o.last_change_time = xr::Time::from_nanos(if st.active { st.last_change } else { 0 });
        Ok(xr::Result::SUCCESS)
    })
}

pub unsafe extern "system" fn get_action_state_vector2f(
    session: xr::Session,
    info: *const xr::ActionStateGetInfo,
    state: *mut xr::ActionStateVector2f,
) -> xr::Result {
    guard("xrGetActionStateVector2f", || {
        let mut rt = lock();
        let st = action_state(&mut rt, session, info, xr::ActionType::VECTOR2F_INPUT)?;
        let state = output(state, "state")?;
        // SAFETY: checked non-null; the application owns the structure.
        let o = unsafe { &mut *state };
        check_type(o.ty, xr::StructureType::ACTION_STATE_VECTOR2F, "state")?;
        o.is_active = st.active.into();
        let [x, y] = if st.active { st.xy } else { [0.0, 0.0] };
        o.current_state = xr::Vector2f { x, y };
        o.changed_since_last_sync = st.changed.into();
        o.last_change_time = xr::Time::from_nanos(if st.active { st.last_change } else { 0 });
        Ok(xr::Result::SUCCESS)
    })
}

pub unsafe extern "system" fn get_action_state_pose(
    session: xr::Session,
    info: *const xr::ActionStateGetInfo,
    state: *mut xr::ActionStatePose,
) -> xr::Result {
    guard("xrGetActionStatePose", || {
        let mut rt = lock();
        let st = action_state(&mut rt, session, info, xr::ActionType::POSE_INPUT)?;
        let state = output(state, "state")?;
        // SAFETY: checked non-null; the application owns the structure.
        let o = unsafe { &mut *state };
        check_type(o.ty, xr::StructureType::ACTION_STATE_POSE, "state")?;
        o.is_active = st.active.into();
        Ok(xr::Result::SUCCESS)
    })
}

/// Common checks of the haptic calls; returns whether the session is focused.
fn haptic(rt: &mut Runtime, session: xr::Session, info: *const xr::HapticActionInfo) -> Res<bool> {
    let sh = xr::Handle::into_raw(session);
    let s = rt.live_session(session)?;
    let (inst_raw, focused) = (s.instance, s.focused());
    // SAFETY: application-provided input structure.
    let info = unsafe { input(info, "hapticActionInfo")? };
    check_type(
        info.ty,
        xr::StructureType::HAPTIC_ACTION_INFO,
        "hapticActionInfo",
    )?;
    let ah = xr::Handle::into_raw(info.action);
    let action = rt.action(info.action)?;
    let set = action.set;
    if action.ty != xr::ActionType::VIBRATION_OUTPUT {
        bail!(
            xr::Result::ERROR_ACTION_TYPE_MISMATCH,
            "action {:?} is not VIBRATION_OUTPUT",
            action.name
        );
    }
    check_subaction(
        &rt.instances[&inst_raw],
        &rt.actions[&ah],
        info.subaction_path,
    )?;
    if !rt.sessions[&sh]
        .attached
        .as_ref()
        .is_some_and(|a| a.contains(&set))
    {
        bail!(
            xr::Result::ERROR_ACTIONSET_NOT_ATTACHED,
            "the action's set is not attached to this session"
        );
    }
    Ok(focused)
}

pub unsafe extern "system" fn apply_haptic_feedback(
    session: xr::Session,
    info: *const xr::HapticActionInfo,
    feedback: *const xr::HapticBaseHeader,
) -> xr::Result {
    guard("xrApplyHapticFeedback", || {
        let mut rt = lock();
        let focused = haptic(&mut rt, session, info)?;
        // SAFETY: application-provided input structure.
        let fb = unsafe { input(feedback, "hapticFeedback")? };
        check_type(fb.ty, xr::StructureType::HAPTIC_VIBRATION, "hapticFeedback")?;
        Ok(if focused {
            xr::Result::SUCCESS
        } else {
            xr::Result::SESSION_NOT_FOCUSED
        })
    })
}

pub unsafe extern "system" fn stop_haptic_feedback(
    session: xr::Session,
    info: *const xr::HapticActionInfo,
) -> xr::Result {
    guard("xrStopHapticFeedback", || {
        let mut rt = lock();
        let focused = haptic(&mut rt, session, info)?;
        Ok(if focused {
            xr::Result::SUCCESS
        } else {
            xr::Result::SESSION_NOT_FOCUSED
        })
    })
}

pub unsafe extern "system" fn enumerate_bound_sources_for_action(
    session: xr::Session,
    info: *const xr::BoundSourcesForActionEnumerateInfo,
    capacity: u32,
    count_out: *mut u32,
    sources: *mut xr::Path,
) -> xr::Result {
    guard("xrEnumerateBoundSourcesForAction", || {
        let mut rt = lock();
        let sh = xr::Handle::into_raw(session);
        let s = rt.live_session(session)?;
        let (inst_raw, profile) = (s.instance, s.profile);
        // SAFETY: application-provided input structure.
        let info = unsafe { input(info, "enumerateInfo")? };
        check_type(
            info.ty,
            xr::StructureType::BOUND_SOURCES_FOR_ACTION_ENUMERATE_INFO,
            "enumerateInfo",
        )?;
        let ah = xr::Handle::into_raw(info.action);
        let set = rt.action(info.action)?.set;
        if !rt.sessions[&sh]
            .attached
            .as_ref()
            .is_some_and(|a| a.contains(&set))
        {
            bail!(
                xr::Result::ERROR_ACTIONSET_NOT_ATTACHED,
                "the action's set is not attached to this session"
            );
        }
        let paths: Vec<xr::Path> = rt.instances[&inst_raw]
            .suggestions
            .get(&profile)
            .map(|b| {
                b.iter()
                    .filter(|b| b.action == ah)
                    .map(|b| xr::Path::from_raw(b.path))
                    .collect()
            })
            .unwrap_or_default();
        // SAFETY: the helper checks pointers and capacity.
        unsafe { two_call(&paths, capacity, count_out, sources, "sources") }
    })
}

pub unsafe extern "system" fn get_input_source_localized_name(
    session: xr::Session,
    info: *const xr::InputSourceLocalizedNameGetInfo,
    capacity: u32,
    count_out: *mut u32,
    buffer: *mut c_char,
) -> xr::Result {
    guard("xrGetInputSourceLocalizedName", || {
        let mut rt = lock();
        let s = rt.live_session(session)?;
        let (inst_raw, profile, attached) = (s.instance, s.profile, s.attached.is_some());
        // SAFETY: application-provided input structure.
        let info = unsafe { input(info, "getInfo")? };
        check_type(
            info.ty,
            xr::StructureType::INPUT_SOURCE_LOCALIZED_NAME_GET_INFO,
            "getInfo",
        )?;
        let which = info.which_components;
        if which.is_empty() {
            bail!(
                xr::Result::ERROR_VALIDATION_FAILURE,
                "whichComponents must not be 0"
            );
        }
        if !attached {
            bail!(
                xr::Result::ERROR_ACTIONSET_NOT_ATTACHED,
                "no action sets are attached to the session yet"
            );
        }
        let inst = &rt.instances[&inst_raw];
        let Some(path) = inst.paths.name(info.source_path.into_raw()) else {
            bail!(
                xr::Result::ERROR_PATH_INVALID,
                "sourcePath is not a valid XrPath"
            );
        };
        if !path_well_formed(path) {
            return Err(quiet(xr::Result::ERROR_PATH_INVALID));
        }
        let (user, rest) = profiles::TOP_LEVEL
            .iter()
            .find_map(|u| path.strip_prefix(u).map(|r| (*u, r)))
            .unwrap_or(("", path));
        let mut parts = Vec::new();
        if which.contains(xr::InputSourceLocalizedNameFlags::USER_PATH) {
            parts.push(match user {
                profiles::LEFT => "Left Hand".to_owned(),
                profiles::RIGHT => "Right Hand".to_owned(),
                u => profiles::component_name(u.trim_start_matches("/user")),
            });
        }
        if which.contains(xr::InputSourceLocalizedNameFlags::INTERACTION_PROFILE) {
            let name = inst
                .paths
                .name(profile)
                .and_then(profiles::find)
                .map_or("Unknown Controller", |p| p.name);
            parts.push(name.to_owned());
        }
        if which.contains(xr::InputSourceLocalizedNameFlags::COMPONENT) {
            parts.push(profiles::component_name(rest));
        }
        let text = parts
            .into_iter()
            .filter(|p| !p.is_empty())
            .collect::<Vec<_>>()
            .join(" ");
        // SAFETY: the two-call helper checks the pointers.
        unsafe { two_call_str(&text, capacity, count_out, buffer, "buffer") }
    })
}
