//! Every command's checks of the pointers, structure types and handles it is given, through
//! the loader: a NULL or mistyped input structure and a mistyped output structure fail
//! with XR_ERROR_VALIDATION_FAILURE, a destroyed or made-up handle with
//! XR_ERROR_HANDLE_INVALID. It must not call the runtime library directly.

mod common;

use std::ptr;

use common::*;
use openxr as xr;
use xr::sys;
use xr::sys::Handle as _;

/// Zeroed memory larger than any structure: read as one, its `type` is XR_TYPE_UNKNOWN.
#[repr(C, align(8))]
struct Junk([u8; 4096]);

/// Asserts each `(call, result)` got `want`, naming every call that did not.
fn expect_all<S: std::fmt::Display>(want: sys::Result, got: &[(S, sys::Result)]) {
    let wrong: Vec<String> = got
        .iter()
        .filter(|(_, r)| *r != want)
        .map(|(call, r)| format!("{call}: {r:?}"))
        .collect();
    assert!(
        wrong.is_empty(),
        "want {want:?}, got:\n{}",
        wrong.join("\n")
    );
}

/// A session that has attached a set with a float and a pose action, a swapchain and a
/// hand tracker: everything the raw calls below need.
struct Scene {
    live: Live,
    set: xr::ActionSet,
    value: xr::Action<f32>,
    pose: xr::Action<xr::Posef>,
    swapchain: xr::Swapchain<xr::Vulkan>,
    tracker: xr::HandTracker,
}

fn scene(live: Live) -> Scene {
    let set = live.instance.create_action_set("set", "Set", 0).unwrap();
    let value = set.create_action::<f32>("value", "Value", &[]).unwrap();
    let pose = set.create_action::<xr::Posef>("pose", "Pose", &[]).unwrap();
    live.session().attach_action_sets(&[&set]).unwrap();
    let swapchain = live
        .session()
        .create_swapchain(&swapchain_info(SRGB, 8, 8))
        .unwrap();
    let tracker = live.session().create_hand_tracker(xr::Hand::LEFT).unwrap();
    Scene {
        live,
        set,
        value,
        pose,
        swapchain,
        tracker,
    }
}

#[test]
fn null_and_mistyped_structures_are_validation_failures() {
    let Some(h) = harness(&[]) else { return };
    let sc = scene(Live::new(&h.entry, true));
    let fp = *sc.live.fp();
    let exts = sc.live.instance.exts();
    let (vk, hands) = (
        exts.khr_vulkan_enable2.unwrap(),
        exts.ext_hand_tracking.unwrap(),
    );
    let (i, s, system) = (sc.live.instance.as_raw(), sc.live.raw(), sc.live.system);
    let (stage, chain, tracker) = (
        sc.live.stage().as_raw(),
        sc.swapchain.as_raw(),
        sc.tracker.as_raw(),
    );
    let set = sc.set.as_raw();
    let stereo = xr::ViewConfigurationType::PRIMARY_STEREO;
    let now = xr_now(&sc.live.instance);
    let get = state_of(sc.value.as_raw());
    let views = sys::ViewLocateInfo {
        ty: sys::ViewLocateInfo::TYPE,
        next: ptr::null(),
        view_configuration_type: stereo,
        display_time: now,
        space: stage,
    };
    let joints = sys::HandJointsLocateInfoEXT {
        ty: sys::HandJointsLocateInfoEXT::TYPE,
        next: ptr::null(),
        base_space: stage,
        time: now,
    };
    let mut junk = Junk([0; 4096]);
    let bad = junk.0.as_mut_ptr();
    let (mut handle, mut n, mut vk_result) = (0u64, 0u32, 0i32);
    let (out, count, vkr) = (
        ptr::addr_of_mut!(handle),
        ptr::addr_of_mut!(n),
        ptr::addr_of_mut!(vk_result),
    );
    let none: *mut u8 = ptr::null_mut();
    type Call<'a> = (&'static str, &'a dyn Fn(*mut u8) -> sys::Result);
    let mut got = Vec::new();
    // SAFETY: every pointer is NULL, points at a valid structure or output, or at zeroed
    // memory the runtime must reject without writing to it.
    unsafe {
        // Required input structures: NULL and mistyped ones fail.
        let inputs: [Call; 26] = [
            ("xrCreateActionSet", &|p| {
                (fp.create_action_set)(i, p.cast(), out.cast())
            }),
            ("xrCreateAction", &|p| {
                (fp.create_action)(set, p.cast(), out.cast())
            }),
            ("xrSuggestInteractionProfileBindings", &|p| {
                (fp.suggest_interaction_profile_bindings)(i, p.cast())
            }),
            ("xrAttachSessionActionSets", &|p| {
                (fp.attach_session_action_sets)(s, p.cast())
            }),
            ("xrSyncActions", &|p| (fp.sync_actions)(s, p.cast())),
            ("xrGetActionStateBoolean", &|p| {
                (fp.get_action_state_boolean)(s, p.cast(), bad.cast())
            }),
            ("xrGetActionStateFloat", &|p| {
                (fp.get_action_state_float)(s, p.cast(), bad.cast())
            }),
            ("xrGetActionStateVector2f", &|p| {
                (fp.get_action_state_vector2f)(s, p.cast(), bad.cast())
            }),
            ("xrGetActionStatePose", &|p| {
                (fp.get_action_state_pose)(s, p.cast(), bad.cast())
            }),
            ("xrApplyHapticFeedback", &|p| {
                (fp.apply_haptic_feedback)(s, p.cast(), bad.cast())
            }),
            ("xrStopHapticFeedback", &|p| {
                (fp.stop_haptic_feedback)(s, p.cast())
            }),
            ("xrEnumerateBoundSourcesForAction", &|p| {
                (fp.enumerate_bound_sources_for_action)(s, p.cast(), 0, count, none.cast())
            }),
            ("xrGetInputSourceLocalizedName", &|p| {
                (fp.get_input_source_localized_name)(s, p.cast(), 0, count, none.cast())
            }),
            ("xrCreateReferenceSpace", &|p| {
                (fp.create_reference_space)(s, p.cast(), out.cast())
            }),
            ("xrCreateActionSpace", &|p| {
                (fp.create_action_space)(s, p.cast(), out.cast())
            }),
            ("xrLocateViews", &|p| {
                (fp.locate_views)(s, p.cast(), bad.cast(), 0, count, none.cast())
            }),
            ("xrCreateHandTrackerEXT", &|p| {
                (hands.create_hand_tracker)(s, p.cast(), out.cast())
            }),
            ("xrLocateHandJointsEXT", &|p| {
                (hands.locate_hand_joints)(tracker, p.cast(), bad.cast())
            }),
            ("xrBeginSession", &|p| (fp.begin_session)(s, p.cast())),
            ("xrCreateSwapchain", &|p| {
                (fp.create_swapchain)(s, p.cast(), out.cast())
            }),
            ("xrWaitSwapchainImage", &|p| {
                (fp.wait_swapchain_image)(chain, p.cast())
            }),
            ("xrEndFrame", &|p| (fp.end_frame)(s, p.cast())),
            ("xrGetSystem", &|p| (fp.get_system)(i, p.cast(), out.cast())),
            ("xrGetVulkanGraphicsDevice2KHR", &|p| {
                (vk.get_vulkan_graphics_device2)(i, p.cast(), out.cast())
            }),
            ("xrCreateVulkanInstanceKHR", &|p| {
                (vk.create_vulkan_instance)(i, p.cast(), out.cast(), vkr)
            }),
            ("xrCreateVulkanDeviceKHR", &|p| {
                (vk.create_vulkan_device)(i, p.cast(), out.cast(), vkr)
            }),
        ];
        for (call, f) in inputs {
            got.push((format!("{call} with NULL"), f(none)));
            got.push((format!("{call} mistyped"), f(bad)));
        }
        // Optional input structures and the application's output structures: mistyped
        // ones fail.
        let mistyped: [Call; 16] = [
            ("xrAcquireSwapchainImage", &|p| {
                (fp.acquire_swapchain_image)(chain, p.cast(), count)
            }),
            ("xrReleaseSwapchainImage", &|p| {
                (fp.release_swapchain_image)(chain, p.cast())
            }),
            ("xrWaitFrame", &|p| (fp.wait_frame)(s, p.cast(), bad.cast())),
            ("xrBeginFrame", &|p| (fp.begin_frame)(s, p.cast())),
            ("xrGetActionStateFloat state", &|p| {
                (fp.get_action_state_float)(s, &get, p.cast())
            }),
            ("xrLocateViews viewState", &|p| {
                (fp.locate_views)(s, &views, p.cast(), 0, count, none.cast())
            }),
            ("xrLocateHandJointsEXT locations", &|p| {
                (hands.locate_hand_joints)(tracker, &joints, p.cast())
            }),
            ("xrWaitFrame frameState", &|p| {
                (fp.wait_frame)(s, ptr::null(), p.cast())
            }),
            ("xrGetCurrentInteractionProfile", &|p| {
                (fp.get_current_interaction_profile)(s, xr::Path::NULL, p.cast())
            }),
            ("xrLocateSpace", &|p| {
                (fp.locate_space)(stage, stage, now, p.cast())
            }),
            ("xrEnumerateSwapchainImages", &|p| {
                (fp.enumerate_swapchain_images)(chain, 3, count, p.cast())
            }),
            ("xrGetSystemProperties", &|p| {
                (fp.get_system_properties)(i, system, p.cast())
            }),
            ("xrGetViewConfigurationProperties", &|p| {
                (fp.get_view_configuration_properties)(i, system, stereo, p.cast())
            }),
            ("xrGetInstanceProperties", &|p| {
                (fp.get_instance_properties)(i, p.cast())
            }),
            ("xrPollEvent", &|p| (fp.poll_event)(i, p.cast())),
            ("xrGetVulkanGraphicsRequirements2KHR", &|p| {
                (vk.get_vulkan_graphics_requirements2)(i, system, p.cast())
            }),
        ];
        for (call, f) in mistyped {
            got.push((format!("{call} mistyped"), f(bad)));
        }
    }
    expect_all(sys::Result::ERROR_VALIDATION_FAILURE, &got);
    assert_eq!(handle, 0, "nothing was handed out");
    drop((sc.tracker, sc.swapchain, sc.pose, sc.value, sc.set));
    sc.live.close();
}

#[test]
fn destroyed_and_made_up_handles_are_invalid() {
    let Some(h) = harness(&[]) else { return };
    let sc = scene(Live::new(&h.entry, true));
    let fp = *sc.live.fp();
    let hands = sc.live.instance.exts().ext_hand_tracking.unwrap();
    let s = sc.live.raw();
    let now = xr_now(&sc.live.instance);
    let (set, value, pose) = (sc.set.as_raw(), sc.value.as_raw(), sc.pose.as_raw());
    let (chain, tracker) = (sc.swapchain.as_raw(), sc.tracker.as_raw());
    let space_info = sys::ActionSpaceCreateInfo {
        ty: sys::ActionSpaceCreateInfo::TYPE,
        next: ptr::null(),
        action: pose,
        subaction_path: xr::Path::NULL,
        pose_in_action_space: xr::Posef::IDENTITY,
    };
    let mut space = sys::Space::NULL;
    // SAFETY: a raw create and destroy with valid structures.
    unsafe {
        let r = (fp.create_action_space)(s, &space_info, &mut space);
        assert_eq!(r, sys::Result::SUCCESS);
        assert_eq!((fp.destroy_space)(space), sys::Result::SUCCESS);
    }
    drop((sc.tracker, sc.swapchain, sc.pose, sc.value, sc.set));
    let stage = sc.live.stage().as_raw();
    let made_up = sys::Session::from_raw(0x7777_0000);
    let get = state_of(value);
    let mut junk = Junk([0; 4096]);
    let bad = junk.0.as_mut_ptr();
    let mut n = 0u32;
    // SAFETY: the handles are stale or made up; the runtime must reject them before it
    // reads or writes through any other argument.
    let got = unsafe {
        [
            ("xrDestroySpace", (fp.destroy_space)(space)),
            (
                "xrLocateSpace",
                (fp.locate_space)(space, stage, now, bad.cast()),
            ),
            ("xrDestroyAction", (fp.destroy_action)(value)),
            ("xrDestroyActionSet", (fp.destroy_action_set)(set)),
            (
                "xrGetActionStateFloat",
                (fp.get_action_state_float)(s, &get, bad.cast()),
            ),
            ("xrDestroySwapchain", (fp.destroy_swapchain)(chain)),
            (
                "xrAcquireSwapchainImage",
                (fp.acquire_swapchain_image)(chain, ptr::null(), &mut n),
            ),
            (
                "xrEnumerateSwapchainImages",
                (fp.enumerate_swapchain_images)(chain, 0, &mut n, ptr::null_mut()),
            ),
            (
                "xrDestroyHandTrackerEXT",
                (hands.destroy_hand_tracker)(tracker),
            ),
            (
                "xrLocateHandJointsEXT",
                (hands.locate_hand_joints)(tracker, bad.cast(), bad.cast()),
            ),
            ("xrBeginSession", (fp.begin_session)(made_up, bad.cast())),
            ("xrDestroySession", (fp.destroy_session)(made_up)),
            ("xrSyncActions", (fp.sync_actions)(made_up, bad.cast())),
            (
                "xrEnumerateReferenceSpaces",
                (fp.enumerate_reference_spaces)(made_up, 0, &mut n, ptr::null_mut()),
            ),
        ]
    };
    expect_all(sys::Result::ERROR_HANDLE_INVALID, &got);
    sc.live.close();
}
