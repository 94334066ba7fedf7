//! XrSpace: reference spaces (VIEW, LOCAL, STAGE), action spaces, xrLocateSpace,
//! xrLocateViews and stage bounds, plus the fixed head and eye geometry. It must not
//! decide whether an action is active (the input module's last sync does) and must not
//! touch swapchains or frames.

use openxr_sys as xr;

use crate::motion::Hand;
use crate::state::{lock, Runtime};
use crate::system::check_view_config;
use crate::util::{
    bail, check_type, compose, find_in_out_chain, guard, input, invert, output, pose_valid, quiet,
    two_call, two_call_count, v3, Res, IDENTITY,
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

fn check_reference_type(t: xr::ReferenceSpaceType) -> Res<()> {
    if REFERENCE_SPACES.contains(&t) {
        return Ok(());
    }
    if t.into_raw() >= 1_000_000_000 {
        bail!(
            xr::Result::ERROR_REFERENCE_SPACE_UNSUPPORTED,
            "reference space type {t:?} is not supported"
        );
    }
    bail!(
        xr::Result::ERROR_VALIDATION_FAILURE,
        "{} is not a valid XrReferenceSpaceType",
        t.into_raw()
    )
}

/// The pose of a hand in STAGE at XrTime `t`, if its pose action is active and bound.
fn hand_pose(rt: &Runtime, session: u64, action: u64, subaction: u64, t: i64) -> Option<xr::Posef> {
    let s = rt.sessions.get(&session)?;
    let inst = rt.instances.get(&s.instance)?;
    let hand = crate::input::pose_hand(rt, session, action, subaction)?;
    Some(inst.motion.sample(hand, s.secs(t)).pose)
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

pub unsafe extern "system" fn enumerate_reference_spaces(
    session: xr::Session,
    capacity: u32,
    count_out: *mut u32,
    out: *mut xr::ReferenceSpaceType,
) -> xr::Result {
    guard("xrEnumerateReferenceSpaces", || {
        let mut rt = lock();
        rt.live_session(session)?;
        // SAFETY: the helper checks pointers and capacity.
        unsafe { two_call(&REFERENCE_SPACES, capacity, count_out, out, "spaces") }
    })
}

pub unsafe extern "system" fn create_reference_space(
    session: xr::Session,
    info: *const xr::ReferenceSpaceCreateInfo,
    out: *mut xr::Space,
) -> xr::Result {
    guard("xrCreateReferenceSpace", || {
        let mut rt = lock();
        let sh = xr::Handle::into_raw(session);
        rt.live_session(session)?;
        // SAFETY: application-provided input structure.
        let info = unsafe { input(info, "createInfo")? };
        check_type(
            info.ty,
            xr::StructureType::REFERENCE_SPACE_CREATE_INFO,
            "createInfo",
        )?;
        let out = output(out, "space")?;
        check_reference_type(info.reference_space_type)?;
        if !pose_valid(&info.pose_in_reference_space) {
            bail!(
                xr::Result::ERROR_POSE_INVALID,
                "createInfo.poseInReferenceSpace is not a valid pose"
            );
        }
        let h = rt.new_handle();
        rt.spaces.insert(
            h,
            Space {
                session: sh,
                kind: SpaceKind::Reference(info.reference_space_type),
                offset: info.pose_in_reference_space,
            },
        );
        // SAFETY: checked non-null.
        unsafe { *out = xr::Handle::from_raw(h) };
        Ok(xr::Result::SUCCESS)
    })
}

pub unsafe extern "system" fn create_action_space(
    session: xr::Session,
    info: *const xr::ActionSpaceCreateInfo,
    out: *mut xr::Space,
) -> xr::Result {
    guard("xrCreateActionSpace", || {
        let mut rt = lock();
        let sh = xr::Handle::into_raw(session);
        let inst_raw = rt.live_session(session)?.instance;
        // SAFETY: application-provided input structure.
        let info = unsafe { input(info, "createInfo")? };
        check_type(
            info.ty,
            xr::StructureType::ACTION_SPACE_CREATE_INFO,
            "createInfo",
        )?;
        let out = output(out, "space")?;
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
            let inst = &rt.instances[&inst_raw];
            if inst.paths.name(sub).is_none() {
                bail!(
                    xr::Result::ERROR_PATH_INVALID,
                    "subactionPath {sub} is not a valid XrPath"
                );
            }
            bail!(
                xr::Result::ERROR_PATH_UNSUPPORTED,
                "subactionPath {} is not one of the action's subaction paths",
                inst.paths.name(sub).unwrap_or("?")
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
        if !pose_valid(&info.pose_in_action_space) {
            bail!(
                xr::Result::ERROR_POSE_INVALID,
                "createInfo.poseInActionSpace is not a valid pose"
            );
        }
        let h = rt.new_handle();
        rt.spaces.insert(
            h,
            Space {
                session: sh,
                kind: SpaceKind::Action {
                    action: xr::Handle::into_raw(info.action),
                    subaction: sub,
                },
                offset: info.pose_in_action_space,
            },
        );
        // SAFETY: checked non-null.
        unsafe { *out = xr::Handle::from_raw(h) };
        Ok(xr::Result::SUCCESS)
    })
}

pub unsafe extern "system" fn destroy_space(space: xr::Space) -> xr::Result {
    guard("xrDestroySpace", || {
        let mut rt = lock();
        rt.space(space)?;
        rt.spaces.remove(&xr::Handle::into_raw(space));
        Ok(xr::Result::SUCCESS)
    })
}

pub unsafe extern "system" fn get_reference_space_bounds_rect(
    session: xr::Session,
    ty: xr::ReferenceSpaceType,
    bounds: *mut xr::Extent2Df,
) -> xr::Result {
    guard("xrGetReferenceSpaceBoundsRect", || {
        let mut rt = lock();
        rt.live_session(session)?;
        let bounds = output(bounds, "bounds")?;
        check_reference_type(ty)?;
        if ty == xr::ReferenceSpaceType::STAGE {
            // SAFETY: checked non-null.
            unsafe { *bounds = STAGE_BOUNDS };
            return Ok(xr::Result::SUCCESS);
        }
        // SAFETY: checked non-null.
        unsafe { *bounds = xr::Extent2Df::default() };
        Ok(xr::Result::SPACE_BOUNDS_UNAVAILABLE)
    })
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

pub unsafe extern "system" fn locate_space(
    space: xr::Space,
    base: xr::Space,
    time: xr::Time,
    location: *mut xr::SpaceLocation,
) -> xr::Result {
    guard("xrLocateSpace", || {
        let mut rt = lock();
        space_pair(&mut rt, space, base)?;
        let location = output(location, "location")?;
        // SAFETY: checked non-null; the application owns the structure.
        let loc = unsafe { &mut *location };
        check_type(loc.ty, xr::StructureType::SPACE_LOCATION, "location")?;
        let t = time.as_nanos();
        if t <= 0 {
            bail!(
                xr::Result::ERROR_TIME_INVALID,
                "time {t} is not a valid XrTime"
            );
        }
        let sp = &rt.spaces[&xr::Handle::into_raw(space)];
        let bs = &rt.spaces[&xr::Handle::into_raw(base)];
        match relative(&rt, sp, bs, t) {
            Some(p) => {
                loc.location_flags = all_location_flags();
                loc.pose = p;
            }
            None => {
                loc.location_flags = xr::SpaceLocationFlags::EMPTY;
                loc.pose = IDENTITY;
            }
        }
        // SAFETY: walking the application's output chain.
        let vel = unsafe { find_in_out_chain(loc.next, xr::StructureType::SPACE_VELOCITY) };
        if !vel.is_null() {
            // SAFETY: the chained structure has this type, as its `type` says.
            let v = unsafe { &mut *(vel as *mut xr::SpaceVelocity) };
            v.velocity_flags = xr::SpaceVelocityFlags::EMPTY;
            v.linear_velocity = v3(0.0, 0.0, 0.0);
            v.angular_velocity = v3(0.0, 0.0, 0.0);
        }
        Ok(xr::Result::SUCCESS)
    })
}

pub unsafe extern "system" fn locate_views(
    session: xr::Session,
    info: *const xr::ViewLocateInfo,
    state: *mut xr::ViewState,
    capacity: u32,
    count_out: *mut u32,
    views: *mut xr::View,
) -> xr::Result {
    guard("xrLocateViews", || {
        let mut rt = lock();
        let sh = xr::Handle::into_raw(session);
        rt.live_session(session)?;
        // SAFETY: application-provided input structure.
        let info = unsafe { input(info, "viewLocateInfo")? };
        check_type(
            info.ty,
            xr::StructureType::VIEW_LOCATE_INFO,
            "viewLocateInfo",
        )?;
        let state = output(state, "viewState")?;
        // SAFETY: checked non-null.
        check_type(
            unsafe { (*state).ty },
            xr::StructureType::VIEW_STATE,
            "viewState",
        )?;
        check_view_config(info.view_configuration_type)?;
        let t = info.display_time.as_nanos();
        if t <= 0 {
            bail!(
                xr::Result::ERROR_TIME_INVALID,
                "displayTime {t} is not a valid XrTime"
            );
        }
        if rt.space(info.space)?.session != sh {
            bail!(
                xr::Result::ERROR_VALIDATION_FAILURE,
                "viewLocateInfo.space belongs to another session"
            );
        }
        // SAFETY: the helper checks pointers and capacity.
        let fill = unsafe { two_call_count(2, capacity, count_out, "views")? };
        let base = &rt.spaces[&xr::Handle::into_raw(info.space)];
        let base_pose = pose_in_stage(&rt, base, t);
        // SAFETY: checked non-null.
        unsafe {
            (*state).view_state_flags = if base_pose.is_some() {
                xr::ViewStateFlags::ORIENTATION_VALID
                    | xr::ViewStateFlags::POSITION_VALID
                    | xr::ViewStateFlags::ORIENTATION_TRACKED
                    | xr::ViewStateFlags::POSITION_TRACKED
            } else {
                xr::ViewStateFlags::EMPTY
            };
        }
        if fill {
            let views = output(views, "views")?;
            for (i, fov) in FOV.iter().enumerate() {
                // SAFETY: i < 2 <= capacity.
                let v = unsafe { &mut *views.add(i) };
                check_type(v.ty, xr::StructureType::VIEW, &format!("views[{i}]"))?;
                let eye = xr::Posef {
                    orientation: IDENTITY.orientation,
                    position: v3(if i == 0 { -IPD / 2.0 } else { IPD / 2.0 }, 0.0, 0.0),
                };
                let eye_stage = compose(HEAD, eye);
                v.pose = match base_pose {
                    Some(b) => compose(invert(b), eye_stage),
                    None => IDENTITY,
                };
                v.fov = *fov;
            }
        }
        Ok(xr::Result::SUCCESS)
    })
}
