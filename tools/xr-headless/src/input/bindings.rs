//! Interaction profiles and bindings: suggested bindings (validated against the core
//! profiles), attaching action sets to a session (which picks the current interaction
//! profile), the current profile, an action's bound sources and their localized names. It
//! must not sample the motion script or compute action states.

use openxr_sys as xr;
use xr::Handle as _;

use super::{check_attached, kind_of, Binding};
use crate::dispatch::args::{
    AttachSessionActionSets, EnumerateBoundSourcesForAction, GetCurrentInteractionProfile,
    GetInputSourceLocalizedName, SuggestInteractionProfileBindings,
};
use crate::instance::{path_well_formed, Event, EventKind};
use crate::profiles::{self, Profile};
use crate::state::Runtime;
use crate::util::{
    bail, now_ns, quiet, required_array, two_call, two_call_str, typed_input, typed_output, Res,
};

/// XR_ERROR_ACTIONSET_NOT_ATTACHED until the session has attached its action sets.
fn require_attached(attached: bool) -> Res<()> {
    if !attached {
        bail!(
            xr::Result::ERROR_ACTIONSET_NOT_ATTACHED,
            "no action sets are attached to the session yet"
        );
    }
    Ok(())
}

/// Resolves the `i`-th suggested binding of `profile` (named `pname`) for instance `raw`:
/// `None` when the path cannot drive the action (a violation that does not fail the call,
/// added to `soft`).
fn resolve_binding(
    rt: &Runtime,
    raw: u64,
    (profile, pname): (&Profile, &str),
    (i, b): (usize, &xr::ActionSuggestedBinding),
    soft: &mut Vec<String>,
) -> Res<Option<Binding>> {
    let inst = &rt.instances[&raw];
    let ah = b.action.into_raw();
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
    let Ok(resolved) = profiles::resolve(profile, bname, kind_of(action.ty)) else {
        bail!(
            xr::Result::ERROR_PATH_UNSUPPORTED,
            "{bname} is not a path of {pname}"
        );
    };
    let Some((user, comp)) = resolved else {
        soft.push(format!(
            "xrSuggestInteractionProfileBindings: {bname} cannot drive action {:?} of type {:?}; binding ignored",
            action.name, action.ty
        ));
        return Ok(None);
    };
    let subactions = &action.subactions;
    if !subactions.is_empty() && !subactions.iter().any(|p| inst.paths.name(*p) == Some(user)) {
        bail!(
            xr::Result::ERROR_PATH_UNSUPPORTED,
            "{bname} is for {user}, which is not a subaction path of action {:?}",
            action.name
        );
    }
    Ok(Some(Binding {
        action: ah,
        path: bp,
        user,
        comp,
    }))
}

/// xrSuggestInteractionProfileBindings.
pub unsafe fn suggest_bindings(rt: &mut Runtime, a: SuggestInteractionProfileBindings) -> Res {
    let raw = a.instance.into_raw();
    rt.instance(a.instance)?;
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "suggestedBindings")? };
    let pp = info.interaction_profile.into_raw();
    let Some(pname) = rt.instances[&raw].paths.name(pp) else {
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
    let (suggested, count) = (info.suggested_bindings, info.count_suggested_bindings);
    // SAFETY: the application's array of countSuggestedBindings bindings.
    let suggested = unsafe { required_array(suggested, count, "countSuggestedBindings")? };
    let mut out = Vec::new();
    let mut soft = Vec::new();
    for (i, b) in suggested.iter().enumerate() {
        let binding = resolve_binding(rt, raw, (profile, pname), (i, b), &mut soft)?;
        out.extend(binding);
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
    rt.instance(a.instance)?.suggestions.insert(pp, out);
    Ok(xr::Result::SUCCESS)
}

/// The interaction profile the runtime picks for an instance's suggestions (0: none).
fn pick_profile(inst: &mut crate::instance::Instance) -> u64 {
    let preference: Vec<String> = match &inst.cfg.profile {
        Some(p) => vec![p.clone()],
        None => profiles::PREFERENCE.iter().map(|p| p.to_string()).collect(),
    };
    for p in preference {
        let id = inst.paths.intern(&p);
        if inst.suggestions.get(&id).is_some_and(|b| !b.is_empty()) {
            return id;
        }
    }
    0
}

/// xrAttachSessionActionSets.
pub unsafe fn attach_session_action_sets(rt: &mut Runtime, a: AttachSessionActionSets) -> Res {
    let sh = a.session.into_raw();
    let s = rt.live_session(a.session)?;
    let (inst_raw, already) = (s.instance, s.attached.is_some());
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "attachInfo")? };
    if already {
        bail!(
            xr::Result::ERROR_ACTIONSETS_ALREADY_ATTACHED,
            "action sets are already attached to this session"
        );
    }
    // SAFETY: the application's array of countActionSets sets.
    let given =
        unsafe { required_array(info.action_sets, info.count_action_sets, "countActionSets")? };
    let mut sets = Vec::new();
    for (i, &h) in given.iter().enumerate() {
        if rt.action_set(h)?.instance != inst_raw {
            bail!(
                xr::Result::ERROR_HANDLE_INVALID,
                "actionSets[{i}] belongs to another instance"
            );
        }
        sets.push(h.into_raw());
    }
    for h in &sets {
        if let Some(set) = rt.action_sets.get_mut(h) {
            set.attached = true;
        }
    }
    let (inst, s) = rt.instance_and_session(sh);
    let profile = pick_profile(inst);
    if profile != 0 {
        inst.events.push_back(Event {
            session: sh,
            kind: EventKind::ProfileChanged,
            time: now_ns(),
        });
    }
    s.attached = Some(sets);
    s.profile = profile;
    Ok(xr::Result::SUCCESS)
}

/// xrGetCurrentInteractionProfile.
pub unsafe fn current_profile(rt: &mut Runtime, a: GetCurrentInteractionProfile) -> Res {
    let s = rt.live_session(a.session)?;
    let (inst_raw, attached, profile) = (s.instance, s.attached.is_some(), s.profile);
    // SAFETY: the application's structure.
    let out = unsafe { typed_output(a.out, "interactionProfile")? };
    let Some(name) = rt.instances[&inst_raw].paths.name(a.top.into_raw()) else {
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
    require_attached(attached)?;
    let hands = name == profiles::LEFT || name == profiles::RIGHT;
    out.interaction_profile = xr::Path::from_raw(if hands { profile } else { 0 });
    Ok(xr::Result::SUCCESS)
}

/// xrEnumerateBoundSourcesForAction.
pub unsafe fn bound_sources(rt: &mut Runtime, a: EnumerateBoundSourcesForAction) -> Res {
    let sh = a.session.into_raw();
    let s = rt.live_session(a.session)?;
    let (inst_raw, profile) = (s.instance, s.profile);
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "enumerateInfo")? };
    let set = rt.action(info.action)?.set;
    check_attached(&rt.sessions[&sh], set)?;
    let ah = info.action.into_raw();
    let bindings = rt.instances[&inst_raw].suggestions.get(&profile);
    let paths: Vec<xr::Path> = bindings
        .into_iter()
        .flatten()
        .filter(|b| b.action == ah)
        .map(|b| xr::Path::from_raw(b.path))
        .collect();
    // SAFETY: the helper checks pointers and capacity.
    unsafe { two_call(&paths, a.capacity, a.count_out, a.sources, "sources") }
}

/// The localized name of `path` (a top-level user path and a component) for the parts
/// `which` asks for, under interaction profile `profile`.
fn localized_name(
    path: &str,
    profile: Option<&str>,
    which: xr::InputSourceLocalizedNameFlags,
) -> String {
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
        let name = profile
            .and_then(profiles::find)
            .map_or("Unknown Controller", |p| p.name);
        parts.push(name.to_owned());
    }
    if which.contains(xr::InputSourceLocalizedNameFlags::COMPONENT) {
        parts.push(profiles::component_name(rest));
    }
    parts.retain(|p| !p.is_empty());
    parts.join(" ")
}

/// xrGetInputSourceLocalizedName.
pub unsafe fn source_localized_name(rt: &mut Runtime, a: GetInputSourceLocalizedName) -> Res {
    let s = rt.live_session(a.session)?;
    let (inst_raw, profile, attached) = (s.instance, s.profile, s.attached.is_some());
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "getInfo")? };
    if info.which_components.is_empty() {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "whichComponents must not be 0"
        );
    }
    require_attached(attached)?;
    let paths = &rt.instances[&inst_raw].paths;
    let Some(path) = paths.name(info.source_path.into_raw()) else {
        bail!(
            xr::Result::ERROR_PATH_INVALID,
            "sourcePath is not a valid XrPath"
        );
    };
    if !path_well_formed(path) {
        return Err(quiet(xr::Result::ERROR_PATH_INVALID));
    }
    let text = localized_name(path, paths.name(profile), info.which_components);
    // SAFETY: the two-call helper checks the pointers.
    unsafe { two_call_str(&text, a.capacity, a.count_out, a.buffer, "buffer") }
}
