//! Drives the headless runtime through Debian's OpenXR loader the way an application does:
//! a whole session with Vulkan made through XR_KHR_vulkan_enable2 (validated by the
//! Khronos layer), stereo rendering into runtime swapchains and the dump it leaves, plus
//! the spec's error paths. It must not call the runtime library directly.

mod common;

use std::path::Path;

use common::*;
use openxr as xr;

const LEFT_COLOR: [f32; 4] = [1.0, 0.0, 0.0, 1.0];
const RIGHT_COLOR: [f32; 4] = [0.0, 0.5, 1.0, 1.0];
const QUAD_COLOR: [f32; 4] = [0.0, 1.0, 0.0, 1.0];
struct Outcome {
    frames: u32,
    rendered: u32,
    states: Vec<xr::SessionState>,
}

fn color_swapchain(
    session: &xr::Session<xr::Vulkan>,
    w: u32,
    h: u32,
) -> (xr::Swapchain<xr::Vulkan>, Vec<u64>) {
    swapchain_of(session, SRGB, w, h)
}

fn swapchain_of(
    session: &xr::Session<xr::Vulkan>,
    format: u32,
    w: u32,
    h: u32,
) -> (xr::Swapchain<xr::Vulkan>, Vec<u64>) {
    let sc = session
        .create_swapchain(&xr::SwapchainCreateInfo {
            // Cleared by transfer commands.
            usage_flags: xr::SwapchainUsageFlags::COLOR_ATTACHMENT
                | xr::SwapchainUsageFlags::TRANSFER_DST,
            ..swapchain_info(format, w, h)
        })
        .expect("xrCreateSwapchain");
    let images = sc.enumerate_images().expect("xrEnumerateSwapchainImages");
    (sc, images)
}

fn rect(w: u32, h: u32) -> xr::Rect2Di {
    xr::Rect2Di {
        offset: xr::Offset2Di { x: 0, y: 0 },
        extent: xr::Extent2Di {
            width: w as i32,
            height: h as i32,
        },
    }
}

/// The projection views of both eyes: as located, showing `rect` of each eye's swapchain
/// (array index 0).
fn eye_views<'a>(
    located: &[xr::View],
    eyes: &'a [(xr::Swapchain<xr::Vulkan>, Vec<u64>); 2],
    rect: xr::Rect2Di,
) -> [xr::CompositionLayerProjectionView<'a, xr::Vulkan>; 2] {
    [0, 1].map(|eye| {
        xr::CompositionLayerProjectionView::new()
            .pose(located[eye].pose)
            .fov(located[eye].fov)
            .sub_image(
                xr::SwapchainSubImage::new()
                    .swapchain(&eyes[eye].0)
                    .image_array_index(0)
                    .image_rect(rect),
            )
    })
}

/// The whole normal path: 30 frames, request exit, end, EXITING.
fn normal_session(h: &Harness) -> Outcome {
    let inst = instance(&h.entry, true).expect("xrCreateInstance");
    let props = inst.properties().expect("xrGetInstanceProperties");
    assert_eq!(props.runtime_name, "airpuppet headless");
    let system = inst
        .system(xr::FormFactor::HEAD_MOUNTED_DISPLAY)
        .expect("xrGetSystem");
    let blend = inst
        .enumerate_environment_blend_modes(system, xr::ViewConfigurationType::PRIMARY_STEREO)
        .expect("blend modes");
    assert_eq!(blend, vec![xr::EnvironmentBlendMode::OPAQUE]);
    let views = inst
        .enumerate_view_configuration_views(system, xr::ViewConfigurationType::PRIMARY_STEREO)
        .expect("views");
    assert_eq!(views.len(), 2);
    let (w, hgt) = (
        views[0].recommended_image_rect_width,
        views[0].recommended_image_rect_height,
    );
    assert_eq!((w, hgt), (320, 288));
    let gpu = Gpu::new(&inst, system);
    let mut out = Outcome {
        frames: 0,
        rendered: 0,
        states: Vec::new(),
    };
    {
        // SAFETY: the Vulkan objects were made through this instance and outlive the session.
        let (session, mut waiter, mut stream) =
            unsafe { inst.create_session::<xr::Vulkan>(system, &gpu.session_info()) }
                .expect("xrCreateSession");
        let stage = session
            .create_reference_space(xr::ReferenceSpaceType::STAGE, xr::Posef::IDENTITY)
            .expect("stage space");
        let formats = session.enumerate_swapchain_formats().expect("formats");
        assert_eq!(formats[0], SRGB, "R8G8B8A8_SRGB is the preferred format");
        let mut eyes = [
            color_swapchain(&session, w, hgt),
            color_swapchain(&session, w, hgt),
        ];
        let (mut quad, quad_images) = color_swapchain(&session, 64, 32);
        wait_for_state(&inst, &mut out.states, xr::SessionState::READY);
        session
            .begin(xr::ViewConfigurationType::PRIMARY_STEREO)
            .expect("xrBeginSession");
        for _ in 0..30 {
            poll_states(&inst, &mut out.states);
            let fs = waiter.wait().expect("xrWaitFrame");
            stream.begin().expect("xrBeginFrame");
            out.frames += 1;
            if !fs.should_render {
                stream
                    .end(
                        fs.predicted_display_time,
                        xr::EnvironmentBlendMode::OPAQUE,
                        &[],
                    )
                    .expect("xrEndFrame (no layers)");
                continue;
            }
            let (_, located) = session
                .locate_views(
                    xr::ViewConfigurationType::PRIMARY_STEREO,
                    fs.predicted_display_time,
                    &stage,
                )
                .expect("xrLocateViews");
            for (eye, color) in [LEFT_COLOR, RIGHT_COLOR].iter().enumerate() {
                let (sc, images) = &mut eyes[eye];
                let i = sc.acquire_image().expect("acquire");
                sc.wait_image(xr::Duration::INFINITE).expect("wait");
                gpu.clear(images[i as usize], *color);
                sc.release_image().expect("release");
            }
            let i = quad.acquire_image().expect("acquire quad");
            quad.wait_image(xr::Duration::INFINITE).expect("wait quad");
            gpu.clear(quad_images[i as usize], QUAD_COLOR);
            quad.release_image().expect("release quad");
            let proj_views = eye_views(&located, &eyes, rect(w, hgt));
            let proj = xr::CompositionLayerProjection::new()
                .space(&stage)
                .views(&proj_views);
            let quad_layer = xr::CompositionLayerQuad::new()
                .space(&stage)
                .eye_visibility(xr::EyeVisibility::BOTH)
                .pose(xr::Posef {
                    orientation: xr::Quaternionf::IDENTITY,
                    position: xr::Vector3f {
                        x: 0.0,
                        y: 1.5,
                        z: -1.0,
                    },
                })
                .size(xr::Extent2Df {
                    width: 0.5,
                    height: 0.25,
                })
                .sub_image(
                    xr::SwapchainSubImage::new()
                        .swapchain(&quad)
                        .image_rect(rect(64, 32)),
                );
            stream
                .end(
                    fs.predicted_display_time,
                    xr::EnvironmentBlendMode::OPAQUE,
                    &[&proj, &quad_layer],
                )
                .expect("xrEndFrame");
            out.rendered += 1;
        }
        session.request_exit().expect("xrRequestExitSession");
        wait_for_state(&inst, &mut out.states, xr::SessionState::STOPPING);
        session.end().expect("xrEndSession");
        wait_for_state(&inst, &mut out.states, xr::SessionState::EXITING);
        drop((eyes, quad, stage, waiter, stream, session));
    }
    gpu.destroy();
    drop(inst);
    out
}

fn assert_uniform(path: &Path, w: u32, h: u32, want: [u8; 4]) {
    let (pw, ph, px) = read_png(path);
    assert_eq!((pw, ph), (w, h), "{}", path.display());
    for p in px.chunks_exact(4) {
        for c in 0..4 {
            assert!(
                (p[c] as i32 - want[c] as i32).abs() <= 1,
                "{}: pixel {p:?}, want {want:?}",
                path.display()
            );
        }
    }
}

/// The states of a session that runs until it is FOCUSED, is asked to exit (down to
/// STOPPING) and is ended (IDLE, then EXITING).
fn normal_states() -> Vec<&'static str> {
    let up = ["IDLE", "READY", "SYNCHRONIZED", "VISIBLE", "FOCUSED"];
    let down = ["VISIBLE", "SYNCHRONIZED", "STOPPING", "IDLE", "EXITING"];
    [up, down].concat()
}

fn check_normal_dump(dump: &Path, out: &Outcome) {
    let json = read_json(&dump.join("session.json"));
    assert_eq!(json["frames_submitted"], 30);
    assert_eq!(json["layers"]["projection"], out.rendered);
    assert_eq!(json["layers"]["quad"], out.rendered);
    assert!(out.rendered >= 25, "rendered only {} frames", out.rendered);
    assert_eq!(strings(&json["states"]), normal_states());
    assert_eq!(json["violations"].as_array().unwrap().len(), 0, "{json}");
    assert_eq!(json["hand_tracking"], false);
    assert!(json["profile"].is_null());
    let polled: Vec<String> = out.states.iter().map(|s| format!("{s:?}")).collect();
    assert_eq!(polled, normal_states());
    assert_uniform(&dump.join("view0.png"), 320, 288, [255, 0, 0, 255]);
    assert_uniform(&dump.join("view1.png"), 320, 288, [0, 188, 255, 255]);
    assert_uniform(&dump.join("quad0.png"), 64, 32, [0, 255, 0, 255]);
}

#[test]
fn whole_session_renders_both_eyes_and_dumps_evidence() {
    let Some(h) = harness(&[]) else { return };
    let dump = h.path("dump");
    std::env::set_var("AIRPUPPET_XR_HEADLESS_DUMP", &dump);
    let out = normal_session(&h);
    assert_eq!(out.frames, 30);
    check_normal_dump(&dump, &out);
    let msgs = vk_messages();
    assert!(msgs.is_empty(), "Vulkan validation messages: {msgs:#?}");
}

#[test]
fn api_validation_layer_reports_nothing_on_the_normal_path() {
    let layer = Path::new("/usr/share/openxr/1/api_layers/explicit.d/XrApiLayer_core_validation.x86_64-linux-gnu.json");
    if !layer.exists() {
        println!("skipping: the OpenXR core validation layer is not installed (openxr-layer-corevalidation)");
        return;
    }
    let Some(h) = harness(&[]) else { return };
    let report = h.path("core_validation.txt");
    h.dump();
    std::env::set_var("XR_ENABLE_API_LAYERS", "XR_APILAYER_LUNARG_core_validation");
    std::env::set_var("XR_CORE_VALIDATION_EXPORT_TYPE", "text");
    std::env::set_var("XR_CORE_VALIDATION_FILE_NAME", &report);
    let out = normal_session(&h);
    check_normal_dump(&h.path("dump"), &out);
    let text = std::fs::read_to_string(&report).unwrap_or_default();
    let findings: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    assert!(findings.is_empty(), "core validation reported:\n{text}");
    assert!(vk_messages().is_empty(), "{:#?}", vk_messages());
}

#[test]
fn unorm_and_bgra_images_are_dumped_as_a_display_shows_them() {
    let Some(h) = harness(&[("AIRPUPPET_XR_HEADLESS_SIZE", "64x48")]) else {
        return;
    };
    h.dump();
    let mut live = Live::new(&h.entry, false);
    live.focus();
    let stage = live.stage.take().unwrap();
    const B8G8R8A8_UNORM: u32 = 44;
    const R8G8B8A8_UNORM: u32 = 37;
    let mut eyes = [
        swapchain_of(live.session(), B8G8R8A8_UNORM, 64, 48),
        swapchain_of(live.session(), R8G8B8A8_UNORM, 64, 48),
    ];
    let fs = live.waiter.as_mut().unwrap().wait().unwrap();
    assert!(fs.should_render);
    live.stream.as_mut().unwrap().begin().unwrap();
    let (_, located) = live
        .session()
        .locate_views(
            xr::ViewConfigurationType::PRIMARY_STEREO,
            fs.predicted_display_time,
            &stage,
        )
        .unwrap();
    assert!((located[1].pose.position.x - located[0].pose.position.x - 0.064).abs() < 1e-5);
    assert!((located[0].pose.position.y - 1.6).abs() < 1e-5);
    assert_eq!(located[0].fov.angle_left, -0.96);
    assert_eq!(located[1].fov.angle_right, 0.96);
    let gpu = live.gpu.as_ref().unwrap();
    for (sc, images) in eyes.iter_mut() {
        let i = sc.acquire_image().unwrap();
        sc.wait_image(xr::Duration::INFINITE).unwrap();
        gpu.clear(images[i as usize], RIGHT_COLOR);
        sc.release_image().unwrap();
    }
    let views = eye_views(&located, &eyes, rect(64, 48));
    let proj = xr::CompositionLayerProjection::new()
        .space(&stage)
        .views(&views);
    live.stream
        .as_mut()
        .unwrap()
        .end(
            fs.predicted_display_time,
            xr::EnvironmentBlendMode::OPAQUE,
            &[&proj],
        )
        .unwrap();
    live.exit();
    drop((eyes, stage));
    drop(live.close());
    assert_uniform(&h.path("dump/view0.png"), 64, 48, [0, 188, 255, 255]);
    assert_uniform(&h.path("dump/view1.png"), 64, 48, [0, 188, 255, 255]);
    assert!(!h.path("dump/quad0.png").exists());
    let json = read_json(&h.path("dump/session.json"));
    assert_eq!(json["layers"]["projection"], 1);
    assert_eq!(json["violations"].as_array().unwrap().len(), 0, "{json}");
    assert!(vk_messages().is_empty(), "{:#?}", vk_messages());
}
