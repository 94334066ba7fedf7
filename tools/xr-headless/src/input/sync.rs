//! Action states: xrSyncActions (sampling the motion script for every bound action of the
//! active sets), the xrGetActionState* queries and haptics (accepted and ignored). It must
//! not change bindings or the interaction profile.

use std::collections::HashMap;

use openxr_sys as xr;
use xr::Handle as _;

use super::{check_attached, check_subaction, kind_of, slot, Binding, InputState};
use crate::dispatch::args::{
    ApplyHapticFeedback, GetActionStateBoolean, GetActionStateFloat, GetActionStatePose,
    GetActionStateVector2f, StopHapticFeedback, SyncActions,
};
use crate::motion::{Hand, HandSample};
use crate::profiles::{self, Kind, Src};
use crate::state::Runtime;
use crate::util::{bail, input_array, now_ns, typed_input, typed_output, Res, Typed};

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

impl InputState {
    /// Combines another source into an active state: a boolean is the OR, a float (or
    /// vector) the value furthest from rest.
    fn merge(&mut self, b: bool, f: f32, xy: [f32; 2]) {
        self.active = true;
        self.b |= b;
        if f.abs() > self.f.abs() {
            self.f = f;
        }
        if length(xy) > length(self.xy) {
            self.xy = xy;
        }
    }

    /// Marks what changed since `prev`, the state of the previous xrSyncActions.
    fn since(mut self, prev: InputState, now: i64) -> InputState {
        if self.active {
            let differs = prev.b != self.b || prev.f != self.f || prev.xy != self.xy;
            self.changed = prev.active && differs;
            self.last_change = if !prev.active || differs {
                now
            } else {
                prev.last_change
            };
        }
        self
    }
}

/// The active action sets of an xrSyncActions call, each with its subaction slot.
fn active_sets(
    rt: &Runtime,
    inst: u64,
    attached: &[u64],
    info: &xr::ActionsSyncInfo,
) -> Res<Vec<(u64, u8)>> {
    let (sets, count) = (info.active_action_sets, info.count_active_action_sets);
    // SAFETY: the application's array of countActiveActionSets sets.
    let sets = unsafe { input_array(sets, count, "activeActionSets")? };
    let inst = &rt.instances[&inst];
    let mut active = Vec::new();
    for (i, a) in sets.iter().enumerate() {
        let set = a.action_set.into_raw();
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
    Ok(active)
}

/// One action's state for each hand, from the bindings of the current profile (`bound`:
/// whether the action's set is active for the hand).
fn sample_hands(
    kind: Kind,
    bindings: &[&Binding],
    hands: &[HandSample; 2],
    bound: impl Fn(usize) -> bool,
) -> [InputState; 2] {
    let mut per_hand = [InputState::default(); 2];
    for (hi, user) in [profiles::LEFT, profiles::RIGHT].iter().enumerate() {
        let mine = bindings.iter().filter(|b| b.user == *user);
        if !bound(hi) || mine.clone().next().is_none() {
            continue;
        }
        let st = &mut per_hand[hi];
        for b in mine {
            let (bv, fv) = read(b.comp.2, &hands[hi]);
            st.merge(bv, fv, read_xy(b.comp.2, &hands[hi]));
        }
        if kind == Kind::Bool {
            st.f = if st.b { 1.0 } else { 0.0 };
        }
    }
    per_hand
}

/// xrSyncActions.
pub unsafe fn sync_actions(rt: &mut Runtime, a: SyncActions) -> Res {
    let sh = a.session.into_raw();
    let s = rt.live_session(a.session)?;
    let inst_raw = s.instance;
    let attached = s.attached.clone().unwrap_or_default();
    let focused = s.focused();
    let secs_now = s.secs(now_ns());
    let profile = s.profile;
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "syncInfo")? };
    let active = active_sets(rt, inst_raw, &attached, info)?;
    let inst = &rt.instances[&inst_raw];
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
        // The set is active for hand `hi` when listed without a subaction path or
        // with that hand's.
        let set_active = |hi: usize| {
            active
                .iter()
                .any(|(s, sl)| s == set && (*sl == 0 || *sl == hi as u8 + 1))
        };
        for &ah in &set_obj.actions {
            let Some(action) = rt.actions.get(&ah) else {
                continue;
            };
            let mine: Vec<&Binding> = bindings.iter().filter(|b| b.action == ah).collect();
            let per_hand = sample_hands(kind_of(action.ty), &mine, &hands, |hi| {
                focused && set_active(hi)
            });
            let mut all = InputState::default();
            for h in per_hand.iter().filter(|h| h.active) {
                all.merge(h.b, h.f, h.xy);
            }
            for (slot, st) in [(0u8, all), (1, per_hand[0]), (2, per_hand[1])] {
                fresh.insert((ah, slot), st.since(s_prev(rt, sh, ah, slot), now));
            }
        }
    }
    rt.live_session(a.session)?.sync.states = fresh;
    Ok(if focused {
        xr::Result::SUCCESS
    } else {
        xr::Result::SESSION_NOT_FOCUSED
    })
}

fn s_prev(rt: &Runtime, session: u64, action: u64, slot: u8) -> InputState {
    rt.sessions
        .get(&session)
        .and_then(|s| s.sync.states.get(&(action, slot)).copied())
        .unwrap_or_default()
}

/// The checks xrGetActionState* and the haptic calls share, in order: the session, the
/// info structure (`what`), the action (of type `want`), its subaction path and that its
/// set is attached. Returns the session's handle, the action's and the subaction slot.
///
/// # Safety
/// `info` must be null or point to a readable `T`.
unsafe fn session_action<T: Typed>(
    rt: &mut Runtime,
    session: xr::Session,
    info: *const T,
    what: &str,
    fields: impl Fn(&T) -> (xr::Action, xr::Path),
    want: xr::ActionType,
) -> Res<(u64, u64, u8)> {
    let sh = session.into_raw();
    let inst_raw = rt.live_session(session)?.instance;
    // SAFETY: application-provided input structure.
    let (action, subaction) = fields(unsafe { typed_input(info, what)? });
    let a = rt.action(action)?;
    if a.ty != want {
        bail!(
            xr::Result::ERROR_ACTION_TYPE_MISMATCH,
            "action {:?} is {:?}, not {want:?}",
            a.name,
            a.ty
        );
    }
    let a = &rt.actions[&action.into_raw()];
    let slot = check_subaction(&rt.instances[&inst_raw], a, subaction)?;
    check_attached(&rt.sessions[&sh], a.set)?;
    Ok((sh, action.into_raw(), slot))
}

/// The arguments of the four xrGetActionState* calls, which differ only in their state
/// structure and the action type they ask for.
pub trait StateQuery {
    type State: Typed + Report;
    const WANT: xr::ActionType;
    fn parts(self) -> (xr::Session, *const xr::ActionStateGetInfo, *mut Self::State);
}

macro_rules! state_queries {
    ($($args:ident => $state:ty, $want:ident;)*) => {
        $(impl StateQuery for $args {
            type State = $state;
            const WANT: xr::ActionType = xr::ActionType::$want;
            fn parts(self) -> (xr::Session, *const xr::ActionStateGetInfo, *mut $state) {
                (self.session, self.info, self.state)
            }
        })*
    };
}

state_queries! {
    GetActionStateBoolean => xr::ActionStateBoolean, BOOLEAN_INPUT;
    GetActionStateFloat => xr::ActionStateFloat, FLOAT_INPUT;
    GetActionStateVector2f => xr::ActionStateVector2f, VECTOR2F_INPUT;
    GetActionStatePose => xr::ActionStatePose, POSE_INPUT;
}

/// An action state structure, filled from the last xrSyncActions. An inactive action
/// reports rest values and no change.
pub trait Report {
    fn report(&mut self, st: &InputState);
}

/// Implements [`Report`] for the states with a value: isActive, changedSinceLastSync and
/// lastChangeTime, then currentState from the state (`$st`).
macro_rules! report_value {
    ($($state:ty => |$st:ident| $value:expr;)*) => {
        $(impl Report for $state {
            fn report(&mut self, $st: &InputState) {
                self.is_active = $st.active.into();
                self.changed_since_last_sync = $st.changed.into();
                let when = if $st.active { $st.last_change } else { 0 };
                self.last_change_time = xr::Time::from_nanos(when);
                self.current_state = $value;
            }
        })*
    };
}

report_value! {
    xr::ActionStateBoolean => |st| (st.active && st.b).into();
    xr::ActionStateFloat => |st| if st.active { st.f } else { 0.0 };
    xr::ActionStateVector2f => |st| {
        let [x, y] = if st.active { st.xy } else { [0.0, 0.0] };
        xr::Vector2f { x, y }
    };
}

impl Report for xr::ActionStatePose {
    fn report(&mut self, st: &InputState) {
        self.is_active = st.active.into();
    }
}

/// xrGetActionStatePose.
/// xrGetActionStateVector2f.
/// xrGetActionStateFloat.
/// xrGetActionStateBoolean.
/// xrGetActionStateBoolean, …Float, …Vector2f and …Pose: the shared checks, then the
/// state structure (checked after them) is filled from the last xrSyncActions.
pub unsafe fn get_action_state<Q: StateQuery>(rt: &mut Runtime, q: Q) -> Res {
    let (session, info, state) = q.parts();
    let fields = |i: &xr::ActionStateGetInfo| (i.action, i.subaction_path);
    // SAFETY: the application's structure.
    let (sh, ah, slot) = unsafe { session_action(rt, session, info, "getInfo", fields, Q::WANT)? };
    let st = s_prev(rt, sh, ah, slot);
    // SAFETY: the application's structure.
    unsafe { typed_output(state, "state")? }.report(&st);
    Ok(xr::Result::SUCCESS)
}

/// The shared checks of the haptic calls; returns whether the session is focused.
///
/// # Safety
/// `info` must be null or point to a readable XrHapticActionInfo.
unsafe fn haptic(
    rt: &mut Runtime,
    session: xr::Session,
    info: *const xr::HapticActionInfo,
) -> Res<bool> {
    let fields = |i: &xr::HapticActionInfo| (i.action, i.subaction_path);
    let want = xr::ActionType::VIBRATION_OUTPUT;
    // SAFETY: the application's structure.
    let (sh, _, _) =
        unsafe { session_action(rt, session, info, "hapticActionInfo", fields, want)? };
    Ok(rt.sessions[&sh].focused())
}

fn focused_result(focused: bool) -> xr::Result {
    if focused {
        xr::Result::SUCCESS
    } else {
        xr::Result::SESSION_NOT_FOCUSED
    }
}

/// xrApplyHapticFeedback.
pub unsafe fn apply_haptic_feedback(rt: &mut Runtime, a: ApplyHapticFeedback) -> Res {
    // SAFETY: the application's structures.
    let focused = unsafe { haptic(rt, a.session, a.info)? };
    // SAFETY: application-provided input structure.
    let fb = unsafe { crate::util::input(a.feedback, "hapticFeedback")? };
    crate::util::check_type(fb.ty, xr::StructureType::HAPTIC_VIBRATION, "hapticFeedback")?;
    Ok(focused_result(focused))
}

/// xrStopHapticFeedback.
pub unsafe fn stop_haptic_feedback(rt: &mut Runtime, a: StopHapticFeedback) -> Res {
    // SAFETY: the application's structure.
    unsafe { haptic(rt, a.session, a.info) }.map(focused_result)
}
