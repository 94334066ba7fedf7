//! Action sets and actions: creation (names, localized names, action types, subaction
//! paths) and destruction. It must not read bindings or action states.

use std::ffi::c_char;

use openxr_sys as xr;
use xr::Handle as _;

use super::{Action, ActionSet};
use crate::dispatch::args::{CreateAction, CreateActionSet, DestroyAction, DestroyActionSet};
use crate::profiles;
use crate::state::Runtime;
use crate::util::{bail, fixed_str, hand_out, input_array, output, typed_input, Res};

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

/// Checks a new `what` (an action set of an instance, an action of a set) has a name and a
/// localized name none of its siblings has, looking at them in order:
/// XR_ERROR_NAME_DUPLICATED, XR_ERROR_LOCALIZED_NAME_DUPLICATED.
fn check_unique<'a>(
    siblings: impl Iterator<Item = (&'a str, &'a str)>,
    (name, localized): (&str, &str),
    what: &str,
) -> Res<()> {
    for (n, l) in siblings {
        if n == name {
            bail!(
                xr::Result::ERROR_NAME_DUPLICATED,
                "another {what} is named {name:?}"
            );
        }
        if l == localized {
            bail!(
                xr::Result::ERROR_LOCALIZED_NAME_DUPLICATED,
                "another {what} has the localized name {localized:?}"
            );
        }
    }
    Ok(())
}

/// xrCreateActionSet.
pub unsafe fn create_action_set(rt: &mut Runtime, a: CreateActionSet) -> Res {
    let raw = a.instance.into_raw();
    rt.instance(a.instance)?;
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "createInfo")? };
    let out = output(a.out, "actionSet")?;
    let (name, localized) = names(
        &info.action_set_name,
        &info.localized_action_set_name,
        "action set",
    )?;
    let siblings = rt.action_sets.values().filter(|s| s.instance == raw);
    let taken = siblings.map(|s| (s.name.as_str(), s.localized.as_str()));
    check_unique(taken, (&name, &localized), "action set of the instance")?;
    let h = rt.new_handle();
    let set = ActionSet {
        instance: raw,
        name,
        localized,
        attached: false,
        actions: Vec::new(),
    };
    rt.action_sets.insert(h, set);
    hand_out(out, h)
}

/// Removes an action set and its actions.
pub fn destroy_set(rt: &mut Runtime, h: u64) {
    if let Some(set) = rt.action_sets.remove(&h) {
        for a in set.actions {
            rt.actions.remove(&a);
        }
    }
}

/// xrDestroyActionSet.
pub unsafe fn destroy_action_set(rt: &mut Runtime, a: DestroyActionSet) -> Res {
    rt.action_set(a.set)?;
    destroy_set(rt, a.set.into_raw());
    Ok(xr::Result::SUCCESS)
}

/// The subaction paths of a new action: distinct top-level user paths.
fn subaction_paths(rt: &Runtime, instance: u64, info: &xr::ActionCreateInfo) -> Res<Vec<u64>> {
    let (paths, count) = (info.subaction_paths, info.count_subaction_paths);
    // SAFETY: the application's array of countSubactionPaths paths.
    let paths = unsafe { input_array(paths, count, "subactionPaths")? };
    let inst = &rt.instances[&instance];
    let mut subs = Vec::new();
    for (i, p) in paths.iter().enumerate() {
        let p = p.into_raw();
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
    Ok(subs)
}

/// xrCreateAction.
pub unsafe fn create_action(rt: &mut Runtime, a: CreateAction) -> Res {
    let set_raw = a.set.into_raw();
    let s = rt.action_set(a.set)?;
    let (inst_raw, attached, existing) = (s.instance, s.attached, s.actions.clone());
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "createInfo")? };
    let out = output(a.out, "action")?;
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
    let siblings = existing.iter().filter_map(|a| rt.actions.get(a));
    let taken = siblings.map(|a| (a.name.as_str(), a.localized.as_str()));
    check_unique(taken, (&name, &localized), "action of the set")?;
    let subactions = subaction_paths(rt, inst_raw, info)?;
    let h = rt.new_handle();
    let action = Action {
        set: set_raw,
        name,
        localized,
        ty: info.action_type,
        subactions,
    };
    rt.actions.insert(h, action);
    if let Some(s) = rt.action_sets.get_mut(&set_raw) {
        s.actions.push(h);
    }
    hand_out(out, h)
}

/// xrDestroyAction.
pub unsafe fn destroy_action(rt: &mut Runtime, a: DestroyAction) -> Res {
    let set = rt.action(a.action)?.set;
    let raw = a.action.into_raw();
    rt.actions.remove(&raw);
    if let Some(s) = rt.action_sets.get_mut(&set) {
        s.actions.retain(|a| *a != raw);
    }
    Ok(xr::Result::SUCCESS)
}
