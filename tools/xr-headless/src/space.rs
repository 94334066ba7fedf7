//! XrSpace: reference spaces (VIEW, LOCAL, STAGE), action spaces, xrLocateSpace,
//! xrLocateViews and stage bounds, plus the fixed head and eye geometry. It must not
//! decide whether an action is active (the input module's last sync does) and must not
//! touch swapchains or frames.

use openxr_sys as xr;
use xr::Handle as _;

use crate::dispatch::args::{
    CreateActionSpace, CreateReferenceSpace, DestroySpace, EnumerateReferenceSpaces,
    GetReferenceSpaceBoundsRect, LocateSpace, LocateViews,
};
use crate::motion::Hand;
use crate::state::Runtime;
use crate::system::check_view_config;
use crate::util::{
    bail, check_enum, check_pose, check_time, compose, fill_typed, find_in_out_chain, hand_out,
    invert, output, quiet, two_call, two_call_count, typed_input, typed_output, v3, Res, IDENTITY,
};

/// Head pose in STAGE: standing at the origin, eyes 1.6 m up, looking down -Z.
pub const HEAD: xr::Posef = xr::Posef {
    orientation: IDENTITY.orientation,
    position: xr::Vector3f {
        x: 0.0,
        y: 1.6,
        z: 0.0,
    },
};
pub const IPD: f32 = 0.064;
pub const STAGE_BOUNDS: xr::Extent2Df = xr::Extent2Df {
    width: 3.0,
    height: 3.0,
};

/// Field of view of each eye: asymmetric like a real headset, mirrored for the right eye.
pub const FOV: [xr::Fovf; 2] = [
    xr::Fovf {
        angle_left: -0.96,
        angle_right: 0.76,
        angle_up: 0.84,
        angle_down: -0.92,
    },
    xr::Fovf {
        angle_left: -0.76,
        angle_right: 0.96,
        angle_up: 0.84,
        angle_down: -0.92,
    },
];

pub enum SpaceKind {
    Reference(xr::ReferenceSpaceType),
    Action { action: u64, subaction: u64 },
}

pub struct Space {
    pub session: u64,
    pub kind: SpaceKind,
    pub offset: xr::Posef,
}

const REFERENCE_SPACES: [xr::ReferenceSpaceType; 3] = [
    xr::ReferenceSpaceType::VIEW,
    xr::ReferenceSpaceType::LOCAL,
    xr::ReferenceSpaceType::STAGE,
];

/// VIEW, LOCAL and STAGE are supported; extension types are not (unbounded, …).
fn check_reference_type(t: xr::ReferenceSpaceType) -> Res<()> {
    let supported = REFERENCE_SPACES.contains(&t);
    let unsupported = (
        xr::Result::ERROR_REFERENCE_SPACE_UNSUPPORTED,
        format!("reference space type {t:?} is not supported"),
    );
    let (raw, name) = (t.into_raw(), "XrReferenceSpaceType");
    check_enum(raw, (supported, raw >= 1_000_000_000), unsupported, name)
}

/// The pose of a hand in STAGE at XrTime `t`, if its pose action is active and bound.
fn hand_pose(rt: &Runtime, session: u64, action: u64, subaction: u64, t: i64) -> Option<xr::Posef> {
    let hand = crate::input::pose_hand(rt, session, action, subaction)?;
    motion_pose(rt, session, hand, t).map(|sample| sample.pose)
}

/// The pose of a space's origin in STAGE at XrTime `t` (`None`: not locatable now).
pub fn pose_in_stage(rt: &Runtime, space: &Space, t: i64) -> Option<xr::Posef> {
    let base = match space.kind {
        SpaceKind::Reference(xr::ReferenceSpaceType::STAGE) => IDENTITY,
        SpaceKind::Reference(xr::ReferenceSpaceType::LOCAL) => HEAD,
        SpaceKind::Reference(_) => HEAD,
        SpaceKind::Action { action, subaction } => {
            hand_pose(rt, space.session, action, subaction, t)?
        }
    };
    Some(compose(base, space.offset))
}

/// Pose of a hand from the motion script (for hand tracking, which needs no action).
pub fn motion_pose(
    rt: &Runtime,
    session: u64,
    hand: Hand,
    t: i64,
) -> Option<crate::motion::HandSample> {
    let s = rt.sessions.get(&session)?;
    let inst = rt.instances.get(&s.instance)?;
    Some(inst.motion.sample(hand, s.secs(t)))
}

/// What a located space reports for its velocity: nothing is valid.
pub const NO_VELOCITY: (xr::SpaceVelocityFlags, xr::Vector3f, xr::Vector3f) = (
    xr::SpaceVelocityFlags::EMPTY,
    xr::Vector3f {
        x: 0.0,
        y: 0.0,
        z: 0.0,
    },
    xr::Vector3f {
        x: 0.0,
        y: 0.0,
        z: 0.0,
    },
);

/// Checks a space the application passes along with `session` belongs to it
/// (XR_ERROR_VALIDATION_FAILURE) and returns the space's handle.
pub fn check_space(rt: &mut Runtime, space: xr::Space, session: u64, what: &str) -> Res<u64> {
    if rt.space(space)?.session != session {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "{what} belongs to another session"
        );
    }
    Ok(space.into_raw())
}

/// xrEnumerateReferenceSpaces.
pub unsafe fn enumerate_reference_spaces(rt: &mut Runtime, a: EnumerateReferenceSpaces) -> Res {
    rt.live_session(a.session)?;
    // SAFETY: the helper checks pointers and capacity.
    unsafe { two_call(&REFERENCE_SPACES, a.capacity, a.count_out, a.out, "spaces") }
}

/// xrCreateReferenceSpace.
pub unsafe fn create_reference_space(rt: &mut Runtime, a: CreateReferenceSpace) -> Res {
    rt.live_session(a.session)?;
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "createInfo")? };
    let out = output(a.out, "space")?;
    check_reference_type(info.reference_space_type)?;
    check_pose(
        &info.pose_in_reference_space,
        "createInfo.poseInReferenceSpace",
    )?;
    let h = rt.new_handle();
    let space = Space {
        session: a.session.into_raw(),
        kind: SpaceKind::Reference(info.reference_space_type),
        offset: info.pose_in_reference_space,
    };
    rt.spaces.insert(h, space);
    hand_out(out, h)
}

/// xrCreateActionSpace.
pub unsafe fn create_action_space(rt: &mut Runtime, a: CreateActionSpace) -> Res {
    let inst_raw = rt.live_session(a.session)?.instance;
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "createInfo")? };
    let out = output(a.out, "space")?;
    let action = rt.action(info.action)?;
    let set = action.set;
    if action.ty != xr::ActionType::POSE_INPUT {
        bail!(
            xr::Result::ERROR_ACTION_TYPE_MISMATCH,
            "createInfo.action is not a POSE_INPUT action"
        );
    }
    let sub = info.subaction_path.into_raw();
    if sub != 0 && !action.subactions.contains(&sub) {
        let Some(name) = rt.instances[&inst_raw].paths.name(sub) else {
            bail!(
                xr::Result::ERROR_PATH_INVALID,
                "subactionPath {sub} is not a valid XrPath"
            );
        };
        bail!(
            xr::Result::ERROR_PATH_UNSUPPORTED,
            "subactionPath {name} is not one of the action's subaction paths"
        );
    }
    if rt
        .action_sets
        .get(&set)
        .is_none_or(|s| s.instance != inst_raw)
    {
        bail!(
            xr::Result::ERROR_HANDLE_INVALID,
            "createInfo.action belongs to another instance"
        );
    }
    check_pose(&info.pose_in_action_space, "createInfo.poseInActionSpace")?;
    let h = rt.new_handle();
    let space = Space {
        session: a.session.into_raw(),
        kind: SpaceKind::Action {
            action: info.action.into_raw(),
            subaction: sub,
        },
        offset: info.pose_in_action_space,
    };
    rt.spaces.insert(h, space);
    hand_out(out, h)
}

/// xrDestroySpace.
pub unsafe fn destroy_space(rt: &mut Runtime, a: DestroySpace) -> Res {
    rt.space(a.space)?;
    rt.spaces.remove(&a.space.into_raw());
    Ok(xr::Result::SUCCESS)
}

/// xrGetReferenceSpaceBoundsRect.
pub unsafe fn reference_space_bounds(rt: &mut Runtime, a: GetReferenceSpaceBoundsRect) -> Res {
    rt.live_session(a.session)?;
    let bounds = output(a.bounds, "bounds")?;
    check_reference_type(a.ty)?;
    let (extent, code) = if a.ty == xr::ReferenceSpaceType::STAGE {
        (STAGE_BOUNDS, xr::Result::SUCCESS)
    } else {
        (
            xr::Extent2Df::default(),
            xr::Result::SPACE_BOUNDS_UNAVAILABLE,
        )
    };
    // SAFETY: checked non-null.
    unsafe { *bounds = extent };
    Ok(code)
}

/// Locates `space` relative to `base`: `Some(pose)` when both can be located.
fn relative(rt: &Runtime, space: &Space, base: &Space, t: i64) -> Option<xr::Posef> {
    let a = pose_in_stage(rt, space, t)?;
    let b = pose_in_stage(rt, base, t)?;
    Some(compose(invert(b), a))
}

pub fn all_location_flags() -> xr::SpaceLocationFlags {
    xr::SpaceLocationFlags::ORIENTATION_VALID
        | xr::SpaceLocationFlags::POSITION_VALID
        | xr::SpaceLocationFlags::ORIENTATION_TRACKED
        | xr::SpaceLocationFlags::POSITION_TRACKED
}

/// Looks up two spaces of the same, not lost, session.
fn space_pair(rt: &mut Runtime, space: xr::Space, base: xr::Space) -> Res<u64> {
    let s1 = rt.space(space)?.session;
    let s2 = rt.space(base)?.session;
    if s1 != s2 {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "space and baseSpace belong to different sessions"
        );
    }
    if rt.sessions.get(&s1).is_some_and(|s| s.lost) {
        return Err(quiet(xr::Result::ERROR_SESSION_LOST));
    }
    Ok(s1)
}

/// xrLocateSpace.
pub unsafe fn locate_space(rt: &mut Runtime, a: LocateSpace) -> Res {
    space_pair(rt, a.space, a.base)?;
    // SAFETY: the application's structure.
    let loc = unsafe { typed_output(a.location, "location")? };
    let t = check_time(a.time, "time")?;
    let (sp, bs) = (
        &rt.spaces[&a.space.into_raw()],
        &rt.spaces[&a.base.into_raw()],
    );
    let located = relative(rt, sp, bs, t);
    loc.location_flags = match located {
        Some(_) => all_location_flags(),
        None => xr::SpaceLocationFlags::EMPTY,
    };
    loc.pose = located.unwrap_or(IDENTITY);
    // SAFETY: walking the application's output chain.
    let vel = unsafe { find_in_out_chain(loc.next, xr::StructureType::SPACE_VELOCITY) };
    // SAFETY: the chained structure has this type, as its `type` says.
    if let Some(v) = unsafe { (vel as *mut xr::SpaceVelocity).as_mut() } {
        (v.velocity_flags, v.linear_velocity, v.angular_velocity) = NO_VELOCITY;
    }
    Ok(xr::Result::SUCCESS)
}

/// The pose of each eye in STAGE.
fn eye_in_stage(eye: usize) -> xr::Posef {
    let x = if eye == 0 { -IPD / 2.0 } else { IPD / 2.0 };
    let eye = xr::Posef {
        orientation: IDENTITY.orientation,
        position: v3(x, 0.0, 0.0),
    };
    compose(HEAD, eye)
}

/// xrLocateViews.
pub unsafe fn locate_views(rt: &mut Runtime, a: LocateViews) -> Res {
    rt.live_session(a.session)?;
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "viewLocateInfo")? };
    // SAFETY: the application's structure.
    let state = unsafe { typed_output(a.state, "viewState")? };
    check_view_config(info.view_configuration_type)?;
    let t = check_time(info.display_time, "displayTime")?;
    let base = check_space(rt, info.space, a.session.into_raw(), "viewLocateInfo.space")?;
    let base_pose = pose_in_stage(rt, &rt.spaces[&base], t);
    // SAFETY: the helper checks pointers and capacity.
    let fill = unsafe { two_call_count(2, a.capacity, a.count_out, "views")? };
    state.view_state_flags = if base_pose.is_some() {
        xr::ViewStateFlags::ORIENTATION_VALID
            | xr::ViewStateFlags::POSITION_VALID
            | xr::ViewStateFlags::ORIENTATION_TRACKED
            | xr::ViewStateFlags::POSITION_TRACKED
    } else {
        xr::ViewStateFlags::EMPTY
    };
    if fill {
        // SAFETY: the application's array has `capacity` (at least 2) views.
        unsafe {
            fill_typed(2, a.views, "views", |i, v| {
                v.pose = match base_pose {
                    Some(b) => compose(invert(b), eye_in_stage(i)),
                    None => IDENTITY,
                };
                v.fov = FOV[i];
            })?
        };
    }
    Ok(xr::Result::SUCCESS)
}
