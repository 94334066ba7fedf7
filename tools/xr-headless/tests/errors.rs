//! The spec's error paths through the loader: call order, session state, system and
//! extension availability, graphics requirements, swapchain order and layer checks, the
//! two-call idiom, runtime-driven exit and loss, and the violations the runtime records.
//! It must not call the runtime library directly.

mod common;

use std::ptr;

use common::*;
use openxr as xr;
use xr::sys;
use xr::sys::Handle as _;

fn frame_end_info(
    time: xr::Time,
    layers: &[*const sys::CompositionLayerBaseHeader],
) -> sys::FrameEndInfo {
    sys::FrameEndInfo {
        ty: sys::FrameEndInfo::TYPE,
        next: ptr::null(),
        display_time: time,
        environment_blend_mode: xr::EnvironmentBlendMode::OPAQUE,
        layer_count: layers.len() as u32,
        layers: layers.as_ptr(),
    }
}

fn violations(path: &std::path::Path) -> Vec<String> {
    strings(&read_json(path)["violations"])
}

#[test]
fn begin_frame_without_wait_is_call_order_invalid() {
    let Some(h) = harness(&[]) else { return };
    h.dump();
    let mut live = Live::new(&h.entry, true);
    let fp = *live.fp();
    let s = live.raw();
    // SAFETY: raw calls with valid (or deliberately NULL-optional) arguments.
    unsafe {
        let mut fs = frame_state();
        assert_eq!(
            (fp.wait_frame)(s, ptr::null(), &mut fs),
            sys::Result::ERROR_SESSION_NOT_RUNNING
        );
        live.begin();
        assert_eq!(
            (fp.begin_frame)(s, ptr::null()),
            sys::Result::ERROR_CALL_ORDER_INVALID
        );
        let info = frame_end_info(xr::Time::from_nanos(1), &[]);
        assert_eq!(
            (fp.end_frame)(s, &info),
            sys::Result::ERROR_CALL_ORDER_INVALID
        );
        assert_eq!(
            (fp.wait_frame)(s, ptr::null(), &mut fs),
            sys::Result::SUCCESS
        );
        assert!(fs.predicted_display_time.as_nanos() > 0);
        assert!(
            fs.predicted_display_period.as_nanos() > 11_000_000,
            "90 Hz period"
        );
        assert!(!bool::from(fs.should_render), "READY does not render");
        assert_eq!((fp.begin_frame)(s, ptr::null()), sys::Result::SUCCESS);
        let first = fs.predicted_display_time;
        assert_eq!(
            (fp.wait_frame)(s, ptr::null(), &mut fs),
            sys::Result::SUCCESS
        );
        assert!(fs.predicted_display_time.as_nanos() > first.as_nanos());
        assert_eq!(
            (fp.begin_frame)(s, ptr::null()),
            sys::Result::FRAME_DISCARDED
        );
        let bad = sys::FrameEndInfo {
            ty: sys::StructureType::FRAME_STATE,
            ..frame_end_info(fs.predicted_display_time, &[])
        };
        assert_eq!(
            (fp.end_frame)(s, &bad),
            sys::Result::ERROR_VALIDATION_FAILURE
        );
        let info = frame_end_info(fs.predicted_display_time, &[]);
        assert_eq!((fp.end_frame)(s, &info), sys::Result::SUCCESS);
        assert_eq!(
            (fp.end_frame)(s, &info),
            sys::Result::ERROR_CALL_ORDER_INVALID
        );
    }
    live.exit();
    let inst = live.close();
    drop(inst);
    let v = violations(&h.path("dump/session.json"));
    assert!(v.iter().any(|m| m.starts_with("xrBeginFrame: ")), "{v:?}");
    assert!(v.iter().any(|m| m.contains("XR_TYPE_FRAME_STATE")), "{v:?}");
    assert!(v.iter().any(|m| m.starts_with("xrWaitFrame: ")), "{v:?}");
}

#[test]
fn begin_session_before_ready_is_session_not_ready() {
    let Some(h) = harness(&[]) else { return };
    let inst = instance(&h.entry, false).unwrap();
    let system = inst.system(xr::FormFactor::HEAD_MOUNTED_DISPLAY).unwrap();
    let gpu = Gpu::new(&inst, system);
    {
        // SAFETY: Vulkan made through this instance; it outlives the session.
        let (session, _w, _s) =
            unsafe { inst.create_session::<xr::Vulkan>(system, &gpu.session_info()) }.unwrap();
        let stereo = xr::ViewConfigurationType::PRIMARY_STEREO;
        let refused = |ty| session.begin(ty).unwrap_err();
        // READY is queued, but the application has not polled it yet.
        assert_eq!(refused(stereo), sys::Result::ERROR_SESSION_NOT_READY);
        assert_eq!(
            session.end().unwrap_err(),
            sys::Result::ERROR_SESSION_NOT_RUNNING
        );
        assert_eq!(
            session.request_exit().unwrap_err(),
            sys::Result::ERROR_SESSION_NOT_RUNNING
        );
        let mut states = Vec::new();
        wait_for_state(&inst, &mut states, xr::SessionState::READY);
        assert_eq!(states, [xr::SessionState::IDLE, xr::SessionState::READY]);
        assert_eq!(
            refused(xr::ViewConfigurationType::PRIMARY_MONO),
            sys::Result::ERROR_VIEW_CONFIGURATION_TYPE_UNSUPPORTED
        );
        session.begin(stereo).unwrap();
        assert_eq!(refused(stereo), sys::Result::ERROR_SESSION_RUNNING);
        assert_eq!(
            session.end().unwrap_err(),
            sys::Result::ERROR_SESSION_NOT_STOPPING
        );
        // A second session on the same instance is refused.
        // SAFETY: as above.
        let second = unsafe { inst.create_session::<xr::Vulkan>(system, &gpu.session_info()) };
        assert_eq!(second.err(), Some(sys::Result::ERROR_LIMIT_REACHED));
    }
    gpu.destroy();
}

#[test]
fn no_hmd_is_form_factor_unavailable() {
    let Some(h) = harness(&[("AIRPUPPET_XR_HEADLESS_NO_HMD", "1")]) else {
        return;
    };
    let inst = instance(&h.entry, true).unwrap();
    assert_eq!(
        inst.system(xr::FormFactor::HEAD_MOUNTED_DISPLAY)
            .unwrap_err(),
        sys::Result::ERROR_FORM_FACTOR_UNAVAILABLE
    );
    assert_eq!(
        inst.system(xr::FormFactor::HANDHELD_DISPLAY).unwrap_err(),
        sys::Result::ERROR_FORM_FACTOR_UNSUPPORTED
    );
}

#[test]
fn hands_off_removes_the_hand_tracking_extension() {
    let Some(h) = harness(&[]) else { return };
    let exts = h.entry.enumerate_extensions().unwrap();
    assert!(exts.khr_vulkan_enable2 && exts.khr_convert_timespec_time && exts.ext_hand_tracking);
    drop(h);
    let Some(h) = harness(&[("AIRPUPPET_XR_HEADLESS_HANDS", "0")]) else {
        return;
    };
    let exts = h.entry.enumerate_extensions().unwrap();
    assert!(exts.khr_vulkan_enable2);
    assert!(!exts.ext_hand_tracking);
    assert_eq!(
        instance(&h.entry, true).err(),
        Some(sys::Result::ERROR_EXTENSION_NOT_PRESENT)
    );
    let inst = instance(&h.entry, false).unwrap();
    assert!(inst.exts().ext_hand_tracking.is_none());
    let system = inst.system(xr::FormFactor::HEAD_MOUNTED_DISPLAY).unwrap();
    // Not enabled, so not exposed.
    let mut f = None;
    // SAFETY: valid name and output pointer.
    let r = unsafe {
        (inst.fp().get_instance_proc_addr)(
            inst.as_raw(),
            c"xrCreateHandTrackerEXT".as_ptr(),
            &mut f,
        )
    };
    assert_eq!(r, sys::Result::ERROR_FUNCTION_UNSUPPORTED);
    assert!(f.is_none());
    let props = inst.system_properties(system).unwrap();
    assert_eq!(props.system_name, "airpuppet headless HMD");
}

#[test]
fn session_without_graphics_requirements_is_refused() {
    let Some(h) = harness(&[]) else { return };
    let inst = instance(&h.entry, false).unwrap();
    let system = inst.system(xr::FormFactor::HEAD_MOUNTED_DISPLAY).unwrap();
    let gpu = Gpu::with(&inst, system, false);
    // SAFETY: Vulkan made through this instance.
    let r = unsafe { inst.create_session::<xr::Vulkan>(system, &gpu.session_info()) };
    assert_eq!(
        r.err(),
        Some(sys::Result::ERROR_GRAPHICS_REQUIREMENTS_CALL_MISSING)
    );
    let mut bad = gpu.session_info();
    inst.graphics_requirements::<xr::Vulkan>(system).unwrap();
    bad.queue_family_index = 99;
    // SAFETY: as above; the runtime must reject the bad queue family.
    let r = unsafe { inst.create_session::<xr::Vulkan>(system, &bad) };
    assert_eq!(r.err(), Some(sys::Result::ERROR_VALIDATION_FAILURE));
    let mut bad = gpu.session_info();
    bad.queue_index = 3;
    // SAFETY: as above.
    let r = unsafe { inst.create_session::<xr::Vulkan>(system, &bad) };
    assert_eq!(r.err(), Some(sys::Result::ERROR_VALIDATION_FAILURE));
    gpu.destroy();
}

#[test]
fn swapchain_order_and_layer_checks() {
    let Some(h) = harness(&[]) else { return };
    let mut live = Live::new(&h.entry, false);
    let session = live.session();
    let info = |format: u32, w: u32| swapchain_info(format, w, 16);
    assert_eq!(
        session.create_swapchain(&info(100, 16)).err(), // VK_FORMAT_BC1_RGB_UNORM_BLOCK? not offered
        Some(sys::Result::ERROR_SWAPCHAIN_FORMAT_UNSUPPORTED)
    );
    assert_eq!(
        session.create_swapchain(&info(43, 0)).err(),
        Some(sys::Result::ERROR_VALIDATION_FAILURE)
    );
    let sc = session.create_swapchain(&info(43, 16)).unwrap();
    assert_eq!(sc.enumerate_images().unwrap().len(), 3);
    let fp = *live.fp();
    let raw = sc.as_raw();
    let wait_info = sys::SwapchainImageWaitInfo {
        ty: sys::SwapchainImageWaitInfo::TYPE,
        next: ptr::null(),
        timeout: xr::Duration::INFINITE,
    };
    // SAFETY: raw swapchain calls with valid (or NULL optional) structures.
    unsafe {
        let wait = || (fp.wait_swapchain_image)(raw, &wait_info);
        let release = || (fp.release_swapchain_image)(raw, ptr::null());
        let acquire = || {
            let mut i = u32::MAX;
            let r = (fp.acquire_swapchain_image)(raw, ptr::null(), &mut i);
            (r, i)
        };
        assert_eq!(wait(), sys::Result::ERROR_CALL_ORDER_INVALID);
        assert_eq!(release(), sys::Result::ERROR_CALL_ORDER_INVALID);
        assert_eq!(acquire(), (sys::Result::SUCCESS, 0));
        assert_eq!(acquire(), (sys::Result::SUCCESS, 1));
        assert_eq!(acquire(), (sys::Result::SUCCESS, 2));
        assert_eq!(acquire().0, sys::Result::ERROR_CALL_ORDER_INVALID);
        assert_eq!(release(), sys::Result::ERROR_CALL_ORDER_INVALID);
        assert_eq!(wait(), sys::Result::SUCCESS);
        assert_eq!(wait(), sys::Result::ERROR_CALL_ORDER_INVALID);
        for _ in 0..2 {
            assert_eq!(release(), sys::Result::SUCCESS);
            assert_eq!(wait(), sys::Result::SUCCESS);
        }
        assert_eq!(release(), sys::Result::SUCCESS);
        assert_eq!(release(), sys::Result::ERROR_CALL_ORDER_INVALID);
        assert_eq!(acquire(), (sys::Result::SUCCESS, 0));
        assert_eq!(wait(), sys::Result::SUCCESS);
        assert_eq!(release(), sys::Result::SUCCESS);
    }
    let never = session.create_swapchain(&info(43, 16)).unwrap();

    live.begin();
    let s = live.raw();
    let view = |sc: &xr::Swapchain<xr::Vulkan>, w: i32| sys::CompositionLayerProjectionView {
        ty: sys::CompositionLayerProjectionView::TYPE,
        next: ptr::null(),
        pose: xr::Posef::IDENTITY,
        fov: xr::Fovf {
            angle_left: -0.5,
            angle_right: 0.5,
            angle_up: 0.5,
            angle_down: -0.5,
        },
        sub_image: sys::SwapchainSubImage {
            swapchain: sc.as_raw(),
            image_rect: xr::Rect2Di {
                offset: xr::Offset2Di { x: 0, y: 0 },
                extent: xr::Extent2Di {
                    width: w,
                    height: 16,
                },
            },
            image_array_index: 0,
        },
    };
    let stage = live.stage().as_raw();
    let end_with = |views: &[sys::CompositionLayerProjectionView]| -> sys::Result {
        let layer = sys::CompositionLayerProjection {
            ty: sys::CompositionLayerProjection::TYPE,
            next: ptr::null(),
            layer_flags: xr::CompositionLayerFlags::EMPTY,
            space: stage,
            view_count: views.len() as u32,
            views: views.as_ptr(),
        };
        // SAFETY: raw frame calls with valid structures.
        unsafe {
            let mut fs = frame_state();
            assert_eq!(
                (fp.wait_frame)(s, ptr::null(), &mut fs),
                sys::Result::SUCCESS
            );
            let b = (fp.begin_frame)(s, ptr::null());
            assert!(b == sys::Result::SUCCESS || b == sys::Result::FRAME_DISCARDED);
            let layers = [&layer as *const _ as *const sys::CompositionLayerBaseHeader];
            (fp.end_frame)(s, &frame_end_info(fs.predicted_display_time, &layers))
        }
    };
    assert_eq!(
        end_with(&[view(&sc, 16), view(&never, 16)]),
        sys::Result::ERROR_LAYER_INVALID
    );
    assert_eq!(
        end_with(&[view(&sc, 16), view(&sc, 17)]),
        sys::Result::ERROR_SWAPCHAIN_RECT_INVALID
    );
    assert_eq!(
        end_with(&[view(&sc, 16)]),
        sys::Result::ERROR_VALIDATION_FAILURE
    );
    assert_eq!(
        end_with(&[view(&sc, 16), view(&sc, 16)]),
        sys::Result::SUCCESS
    );
    drop((sc, never));
    live.exit();
    live.close();
}

#[test]
fn two_call_idiom_and_structure_types() {
    let Some(h) = harness(&[]) else { return };
    let inst = instance(&h.entry, false).unwrap();
    let system = inst.system(xr::FormFactor::HEAD_MOUNTED_DISPLAY).unwrap();
    let fp = inst.fp();
    let view = sys::ViewConfigurationView {
        ty: sys::ViewConfigurationView::TYPE,
        next: ptr::null_mut(),
        recommended_image_rect_width: 0,
        max_image_rect_width: 0,
        recommended_image_rect_height: 0,
        max_image_rect_height: 0,
        recommended_swapchain_sample_count: 0,
        max_swapchain_sample_count: 0,
    };
    let stereo = xr::ViewConfigurationType::PRIMARY_STEREO;
    // The result and the count written, the count starting at 0.
    let views = |system, capacity, buf: *mut sys::ViewConfigurationView| {
        let mut n = 0;
        // SAFETY: a raw call with a buffer of the stated capacity.
        let r = unsafe {
            let i = inst.as_raw();
            (fp.enumerate_view_configuration_views)(i, system, stereo, capacity, &mut n, buf)
        };
        (r, n)
    };
    assert_eq!(views(system, 0, ptr::null_mut()), (sys::Result::SUCCESS, 2));
    let mut buf = [view; 2];
    assert_eq!(
        views(system, 1, buf.as_mut_ptr()),
        (sys::Result::ERROR_SIZE_INSUFFICIENT, 2)
    );
    buf[1].ty = sys::StructureType::VIEW;
    assert_eq!(
        views(system, 2, buf.as_mut_ptr()).0,
        sys::Result::ERROR_VALIDATION_FAILURE
    );
    buf[1].ty = sys::ViewConfigurationView::TYPE;
    assert_eq!(views(system, 2, buf.as_mut_ptr()).0, sys::Result::SUCCESS);
    let made_up = sys::SystemId::from_raw(7);
    assert_eq!(
        views(made_up, 0, ptr::null_mut()).0,
        sys::Result::ERROR_SYSTEM_INVALID
    );
    assert_eq!(
        (
            buf[1].recommended_image_rect_width,
            buf[1].recommended_image_rect_height
        ),
        (320, 288)
    );
    assert_eq!(buf[1].recommended_swapchain_sample_count, 1);
    // SAFETY: a raw call with a buffer of the stated capacity.
    unsafe {
        let mut name = [0 as std::ffi::c_char; sys::MAX_RESULT_STRING_SIZE];
        assert_eq!(
            (fp.result_to_string)(
                inst.as_raw(),
                sys::Result::ERROR_CALL_ORDER_INVALID,
                name.as_mut_ptr()
            ),
            sys::Result::SUCCESS
        );
        let s = std::ffi::CStr::from_ptr(name.as_ptr()).to_str().unwrap();
        assert_eq!(s, "XR_ERROR_CALL_ORDER_INVALID");
    }
    let path = inst.string_to_path("/user/hand/left").unwrap();
    assert_eq!(inst.path_to_string(path).unwrap(), "/user/hand/left");
    assert_eq!(
        inst.string_to_path("/user/hand/").unwrap_err(),
        sys::Result::ERROR_PATH_FORMAT_INVALID
    );
    assert_eq!(
        inst.path_to_string(xr::Path::from_raw(12345)).unwrap_err(),
        sys::Result::ERROR_PATH_INVALID
    );
    let sets = inst.create_action_set("main", "Main", 0).unwrap();
    assert_eq!(
        inst.create_action_set("main", "Other", 0).err(),
        Some(sys::Result::ERROR_NAME_DUPLICATED)
    );
    assert_eq!(
        inst.create_action_set("Bad Name", "Bad", 0).err(),
        Some(sys::Result::ERROR_PATH_FORMAT_INVALID)
    );
    drop(sets);
}

#[test]
fn exit_after_frames_stops_the_session_like_a_user() {
    let Some(h) = harness(&[("AIRPUPPET_XR_HEADLESS_EXIT_AFTER_FRAMES", "6")]) else {
        return;
    };
    h.dump();
    let mut live = Live::new(&h.entry, false);
    live.begin();
    for _ in 0..6 {
        live.empty_frame();
    }
    wait_for_state(&live.instance, &mut live.states, xr::SessionState::STOPPING);
    live.session().end().unwrap();
    wait_for_state(&live.instance, &mut live.states, xr::SessionState::EXITING);
    use xr::SessionState as S;
    assert_eq!(
        live.states,
        [
            S::IDLE,
            S::READY,
            S::SYNCHRONIZED,
            S::VISIBLE,
            S::FOCUSED,
            S::VISIBLE,
            S::SYNCHRONIZED,
            S::STOPPING,
            S::IDLE,
            S::EXITING
        ]
    );
    live.close();
    let json = read_json(&h.path("dump/session.json"));
    assert_eq!(json["frames_submitted"], 6);
    assert_eq!(json["violations"].as_array().unwrap().len(), 0, "{json}");
}

#[test]
fn lose_after_frames_loses_the_session() {
    let Some(h) = harness(&[("AIRPUPPET_XR_HEADLESS_LOSE_AFTER_FRAMES", "3")]) else {
        return;
    };
    let mut live = Live::new(&h.entry, false);
    live.begin();
    live.empty_frame();
    live.empty_frame();
    let fs = live.waiter.as_mut().unwrap().wait().unwrap();
    let fp = *live.fp();
    // SAFETY: a raw end frame to see the success code.
    unsafe {
        assert_eq!(
            (fp.begin_frame)(live.raw(), ptr::null()),
            sys::Result::SUCCESS
        );
        let info = frame_end_info(fs.predicted_display_time, &[]);
        assert_eq!(
            (fp.end_frame)(live.raw(), &info),
            sys::Result::SESSION_LOSS_PENDING
        );
    }
    wait_for_state(
        &live.instance,
        &mut live.states,
        xr::SessionState::LOSS_PENDING,
    );
    assert_eq!(
        live.waiter.as_mut().unwrap().wait().unwrap_err(),
        sys::Result::ERROR_SESSION_LOST
    );
    assert_eq!(
        live.session()
            .create_reference_space(xr::ReferenceSpaceType::LOCAL, xr::Posef::IDENTITY)
            .err(),
        Some(sys::Result::ERROR_SESSION_LOST)
    );
    live.close();
}

#[test]
fn leaks_and_unpredicted_display_times_are_violations() {
    let Some(h) = harness(&[]) else { return };
    h.dump();
    let mut live = Live::new(&h.entry, false);
    let info = sys::SwapchainCreateInfo {
        ty: sys::SwapchainCreateInfo::TYPE,
        next: ptr::null(),
        create_flags: xr::SwapchainCreateFlags::EMPTY,
        usage_flags: xr::SwapchainUsageFlags::COLOR_ATTACHMENT,
        format: 43,
        sample_count: 1,
        width: 8,
        height: 8,
        face_count: 1,
        array_size: 1,
        mip_count: 1,
    };
    let mut leaked = sys::Swapchain::NULL;
    // SAFETY: a raw create whose handle is deliberately never destroyed.
    let r = unsafe { (live.fp().create_swapchain)(live.raw(), &info, &mut leaked) };
    assert_eq!(r, sys::Result::SUCCESS);
    live.begin();
    let fs = live.waiter.as_mut().unwrap().wait().unwrap();
    let stream = live.stream.as_mut().unwrap();
    stream.begin().unwrap();
    let off = xr::Time::from_nanos(fs.predicted_display_time.as_nanos() + 1);
    stream
        .end(off, xr::EnvironmentBlendMode::OPAQUE, &[])
        .unwrap();
    live.exit();
    let v = violations(&h.path("dump/session.json"));
    assert_eq!(v.len(), 1, "{v:?}");
    assert!(v[0].contains("not a predictedDisplayTime"), "{v:?}");
    // xrDestroySession takes the swapchain down and reports it; xrDestroyInstance adds
    // that to session.json.
    drop(live.close());
    let v = violations(&h.path("dump/session.json"));
    assert_eq!(v.len(), 2, "{v:?}");
    assert!(
        v[1].contains("1 XrSwapchain handle(s) of the session were not destroyed"),
        "{v:?}"
    );
}
