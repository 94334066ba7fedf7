//! The OpenXR session on the renderer's device: reference space (stage, else local), one
//! swapchain per eye wrapped as render targets, the explicit state machine driven by the
//! runtime's events, and the frame loop's steps (wait -> begin -> locate -> render both eyes
//! -> end at the predicted display time; no layers when the runtime says not to render).
//! Must not touch the editor: the caller gives the scene as a `FrameInput`.

use std::sync::Arc;
use std::time::{Duration, Instant};

use ash::vk;
use ash::vk::Handle as _;
use glam::Vec3;
use openxr as xr;

use super::error::{XrError, XrResult};
use super::grab::VrEvent;
use super::input::{HandState, XrInput};
use super::panel::Panel;
use super::state::{Lifecycle, SessionState, Step};
use super::system::{vk_handle, XrSystem};
use super::view::{Depth, Fov, Placement, Pose};
use crate::gpu::device::Device;
use crate::gpu::external::{drawing_format, ExternalTarget, FrameRecorder};
use crate::gpu::renderer::Renderer;
use crate::gpu::ui::{UiFrame, UiPass};
use crate::gpu::{EyeView, FrameInput, RenderOptions};

/// Swapchain formats in order of preference (the runtime's list decides).
const FORMATS: [vk::Format; 4] = [
    vk::Format::R8G8B8A8_SRGB,
    vk::Format::B8G8R8A8_SRGB,
    vk::Format::R8G8B8A8_UNORM,
    vk::Format::B8G8R8A8_UNORM,
];
/// Near clip plane, metres (far is infinite).
const NEAR: f32 = 0.05;
const FRAMES_IN_FLIGHT: usize = 2;

/// One eye this frame, in stage space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eye {
    pub pose: Pose,
    pub fov: Fov,
}

/// What one frame of the loop knows before drawing.
pub struct XrFrame {
    pub state: xr::FrameState,
    /// The predicted display time in seconds (the hands' clock).
    pub time: f64,
    /// `None` when the runtime could not locate the views (nothing is drawn).
    pub eyes: Option<[Eye; 2]>,
    pub hands: [HandState; 2],
    pub events: Vec<VrEvent>,
    started: Instant,
    waited: Duration,
}

impl XrFrame {
    /// The head (mid-point of the eyes) in stage space.
    pub fn head(&self) -> Option<Vec3> {
        self.eyes
            .map(|e| (e[0].pose.position + e[1].pose.position) * 0.5)
    }
}

/// CPU time per frame spent in this program (from the end of xrWaitFrame to the end of
/// xrEndFrame, without the time blocked waiting for the GPU or a swapchain image).
#[derive(Clone, Debug, Default)]
pub struct FrameTimes {
    pub cpu_ms: Vec<f64>,
}

/// Frames left out of the steady-state figures: the first ones create pipelines, upload
/// the panel's font atlas and fill caches.
pub const WARM_UP_FRAMES: usize = 10;

impl FrameTimes {
    /// (mean, p99, max) in milliseconds over every frame.
    pub fn stats(&self) -> Option<(f64, f64, f64)> {
        Self::stats_of(&self.cpu_ms)
    }

    /// The summary's words: steady-state figures after [`WARM_UP_FRAMES`] (when there are
    /// enough frames), and the slowest warm-up frame.
    pub fn describe(&self) -> Option<String> {
        if self.cpu_ms.len() > 2 * WARM_UP_FRAMES {
            let (warm, steady) = self.cpu_ms.split_at(WARM_UP_FRAMES);
            let (mean, p99, max) = Self::stats_of(steady)?;
            let first = warm.iter().copied().fold(0.0, f64::max);
            Some(format!(
                "frame CPU time {mean:.2} ms mean, {p99:.2} ms p99, {max:.2} ms max \
                 (after {WARM_UP_FRAMES} warm-up frames, the slowest of which took {first:.1} ms)"
            ))
        } else {
            let (mean, p99, max) = self.stats()?;
            Some(format!(
                "frame CPU time {mean:.2} ms mean, {p99:.2} ms p99, {max:.2} ms max"
            ))
        }
    }

    fn stats_of(ms: &[f64]) -> Option<(f64, f64, f64)> {
        if ms.is_empty() {
            return None;
        }
        let mut v = ms.to_vec();
        v.sort_by(f64::total_cmp);
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let p99 = v[((v.len() as f64 * 0.99).ceil() as usize).clamp(1, v.len()) - 1];
        Some((mean, p99, v[v.len() - 1]))
    }
}

pub struct XrSession {
    // Dropped top to bottom: our views before the runtime's swapchains, every OpenXR handle
    // before the Vulkan device (held by `Arc` and by the caller).
    ui: Option<UiPass>,
    panel_target: ExternalTarget,
    panel_swapchain: xr::Swapchain<xr::Vulkan>,
    targets: Vec<ExternalTarget>,
    swapchains: Vec<xr::Swapchain<xr::Vulkan>>,
    recorder: FrameRecorder,
    pub renderer: Renderer,
    input: XrInput,
    space: xr::Space,
    /// `true` for a stage space; a local space has its origin at the head.
    stage: bool,
    stream: xr::FrameStream<xr::Vulkan>,
    waiter: xr::FrameWaiter,
    session: xr::Session<xr::Vulkan>,
    device: Arc<Device>,
    lifecycle: Lifecycle,
    events: xr::EventDataBuffer,
    blend_mode: xr::EnvironmentBlendMode,
    extents: Vec<vk::Extent2D>,
    format: vk::Format,
    /// What the panel's UI pass is made with, when first needed.
    options: RenderOptions,
    /// The in-headset timeline panel's place and size.
    pub panel: Panel,
    /// Frames ended with `xrEndFrame` (with or without layers).
    pub frames_submitted: u64,
    /// Frames whose layers included the panel.
    pub panel_frames: u64,
    pub times: FrameTimes,
    exit_requested: bool,
    pub profiles: Vec<&'static str>,
    pub hand_tracking: bool,
}

impl XrSession {
    /// The session on `device` (made through [`XrSystem::create_vulkan_device`]), its eye and
    /// panel targets and the renderer, with the caches `options` turn on.
    pub fn new(
        sys: &XrSystem,
        device: &Arc<Device>,
        options: &RenderOptions,
    ) -> XrResult<XrSession> {
        let instance = device.instance();
        let info = xr::vulkan::SessionCreateInfo {
            instance: vk_handle(instance.raw().handle()),
            physical_device: vk_handle(device.physical().raw),
            device: vk_handle(device.raw().handle()),
            queue_family_index: device.physical().queue_family,
            queue_index: 0,
        };
        // SAFETY: the handles are live and were created through this runtime for this system.
        let (session, waiter, stream) =
            unsafe { sys.instance.create_session::<xr::Vulkan>(sys.system, &info) }
                .map_err(XrError::call("xrCreateSession"))?;
        let spaces = session
            .enumerate_reference_spaces()
            .map_err(XrError::call("xrEnumerateReferenceSpaces"))?;
        let stage = spaces.contains(&xr::ReferenceSpaceType::STAGE);
        let space = session
            .create_reference_space(
                if stage {
                    xr::ReferenceSpaceType::STAGE
                } else {
                    xr::ReferenceSpaceType::LOCAL
                },
                xr::Posef::IDENTITY,
            )
            .map_err(XrError::call("xrCreateReferenceSpace"))?;
        let offered = session
            .enumerate_swapchain_formats()
            .map_err(XrError::call("xrEnumerateSwapchainFormats"))?;
        let format = FORMATS
            .into_iter()
            .find(|f| offered.contains(&(f.as_raw() as u32)))
            .ok_or_else(|| XrError::Unsupported {
                runtime: sys.runtime.clone(),
                what: "none of its swapchain formats is an 8-bit RGBA/BGRA colour format".into(),
            })?;
        let samples = device.physical().samples;
        let mut swapchains = Vec::new();
        let mut targets = Vec::new();
        let mut extents = Vec::new();
        for (i, v) in sys.views.iter().enumerate() {
            let extent = vk::Extent2D {
                width: v
                    .recommended_image_rect_width
                    .clamp(1, v.max_image_rect_width.max(1)),
                height: v
                    .recommended_image_rect_height
                    .clamp(1, v.max_image_rect_height.max(1)),
            };
            let (sc, images) = colour_swapchain(&session, format, extent, &format!("eye {i}"))?;
            targets.push(ExternalTarget::new(
                device,
                &images,
                format,
                extent,
                samples,
                true,
                &format!("eye {i}"),
            )?);
            swapchains.push(sc);
            extents.push(extent);
        }
        let panel = Panel::beside_user();
        let panel_extent = vk::Extent2D {
            width: panel.pixels.0,
            height: panel.pixels.1,
        };
        let (panel_swapchain, panel_images) =
            colour_swapchain(&session, format, panel_extent, "panel")?;
        let panel_target = ExternalTarget::new(
            device,
            &panel_images,
            format,
            panel_extent,
            vk::SampleCountFlags::TYPE_1,
            false,
            "panel",
        )?;
        let drawn = drawing_format(format);
        let renderer = Renderer::new(device, drawn, samples, FRAMES_IN_FLIGHT * 2, options)?;
        let recorder = FrameRecorder::new(device, FRAMES_IN_FLIGHT)?;
        let input = XrInput::new(&sys.instance, &session, sys.hand_tracking)?;
        let profiles = input.profiles.clone();
        Ok(XrSession {
            ui: None,
            panel_target,
            panel_swapchain,
            targets,
            swapchains,
            recorder,
            renderer,
            input,
            space,
            stage,
            stream,
            waiter,
            session,
            device: device.clone(),
            lifecycle: Lifecycle::new(),
            events: xr::EventDataBuffer::new(),
            blend_mode: sys.blend_mode,
            extents,
            format,
            options: options.clone(),
            panel,
            frames_submitted: 0,
            panel_frames: 0,
            times: FrameTimes::default(),
            exit_requested: false,
            profiles,
            hand_tracking: sys.hand_tracking,
        })
    }

    /// Where the stage lies in the scene: the user in front of the character, facing it
    /// (a local space's origin is at head height, so the floor is lowered by a standing
    /// eye height).
    pub fn placement(&self) -> Placement {
        let mut p = Placement::default();
        if !self.stage {
            p.offset.y += 1.6;
        }
        p
    }

    pub fn lifecycle(&self) -> &Lifecycle {
        &self.lifecycle
    }

    /// Drains the runtime's events and follows the state machine (begin at READY, end at
    /// STOPPING). Returns `false` once the session is over (EXITING, loss).
    pub fn poll(&mut self, instance: &xr::Instance) -> XrResult<bool> {
        loop {
            let event = instance
                .poll_event(&mut self.events)
                .map_err(XrError::call("xrPollEvent"))?;
            let Some(event) = event else { break };
            let step = match event {
                xr::Event::SessionStateChanged(e) => {
                    let s = SessionState::from_raw(e.state().into_raw());
                    tracing::info!("OpenXR session state {}", s.name());
                    self.lifecycle.on_state(s)
                }
                xr::Event::InstanceLossPending(_) => self.lifecycle.on_instance_loss(),
                xr::Event::InteractionProfileChanged(_) => {
                    tracing::info!("OpenXR interaction profile changed");
                    Step::None
                }
                _ => Step::None,
            };
            match step {
                Step::Begin => {
                    self.session
                        .begin(xr::ViewConfigurationType::PRIMARY_STEREO)
                        .map_err(XrError::call("xrBeginSession"))?;
                }
                Step::End => {
                    self.session.end().map_err(XrError::call("xrEndSession"))?;
                }
                Step::Exit { .. } | Step::None => {}
            }
        }
        Ok(!self.lifecycle.should_exit())
    }

    /// Asks the runtime to end the session (once); the loop goes on until EXITING.
    pub fn request_exit(&mut self) -> XrResult<()> {
        if self.exit_requested {
            return Ok(());
        }
        self.exit_requested = true;
        if self.lifecycle.request_exit() {
            self.session
                .request_exit()
                .map_err(XrError::call("xrRequestExitSession"))?;
        }
        Ok(())
    }

    /// Whether frames must be run now (between begin and end of the session).
    pub fn running(&self) -> bool {
        self.lifecycle.running()
    }

    /// Waits for the next frame, begins it and locates the views and hands at its predicted
    /// display time.
    pub fn begin_frame(&mut self) -> XrResult<XrFrame> {
        let state = self.waiter.wait().map_err(XrError::call("xrWaitFrame"))?;
        let started = Instant::now();
        self.stream.begin().map_err(XrError::call("xrBeginFrame"))?;
        let time = state.predicted_display_time;
        let mut eyes = None;
        let mut hands = super::grab::HANDS.map(HandState::untracked);
        let mut events = Vec::new();
        if state.should_render {
            let (flags, views) = self
                .session
                .locate_views(xr::ViewConfigurationType::PRIMARY_STEREO, time, &self.space)
                .map_err(XrError::call("xrLocateViews"))?;
            let valid = xr::ViewStateFlags::POSITION_VALID | xr::ViewStateFlags::ORIENTATION_VALID;
            if flags.contains(valid) && views.len() == 2 {
                let eye = |v: &xr::View| {
                    let o = v.pose.orientation;
                    let p = v.pose.position;
                    Pose::from_xr([o.x, o.y, o.z, o.w], [p.x, p.y, p.z]).map(|pose| Eye {
                        pose,
                        fov: Fov {
                            angle_left: v.fov.angle_left,
                            angle_right: v.fov.angle_right,
                            angle_up: v.fov.angle_up,
                            angle_down: v.fov.angle_down,
                        },
                    })
                };
                if let (Some(l), Some(r)) = (eye(&views[0]), eye(&views[1])) {
                    eyes = Some([l, r]);
                }
            }
        }
        if self.lifecycle.states().last() == Some(&SessionState::Focused) {
            let (h, e) = self.input.sample(&self.session, &self.space, time)?;
            hands = h;
            events = e;
        }
        Ok(XrFrame {
            state,
            time: time.as_nanos() as f64 * 1e-9,
            eyes,
            hands,
            events,
            started,
            waited: Duration::ZERO,
        })
    }

    /// Renders `scene` into both eyes (when the frame should be drawn) and `panel` (egui's
    /// frame) into the panel quad, and ends the frame with the projection layer and the quad
    /// at the predicted display time; without eyes or a scene, ends it with no layers.
    pub fn end_frame(
        &mut self,
        mut frame: XrFrame,
        scene: Option<&FrameInput<'_>>,
        mut panel: Option<&mut UiFrame<'_>>,
    ) -> XrResult<()> {
        let time = frame.state.predicted_display_time;
        // egui's texture changes apply even to a frame that is not drawn.
        if let Some(ui) = panel.as_deref_mut() {
            if self.ui.is_none() {
                self.ui = Some(UiPass::new(
                    &self.device,
                    drawing_format(self.format),
                    FRAMES_IN_FLIGHT,
                    &self.options,
                )?);
            }
            if let Some(pass) = self.ui.as_mut() {
                pass.update_textures(ui.textures)?;
            }
        }
        let (Some(eyes), Some(scene), true) = (frame.eyes, scene, frame.state.should_render) else {
            self.stream
                .end(time, self.blend_mode, &[])
                .map_err(XrError::call("xrEndFrame"))?;
            self.frames_submitted += 1;
            self.record_time(&frame);
            return Ok(());
        };
        let placement = self.placement();
        let mut indices = [0u32; 2];
        for (i, sc) in self.swapchains.iter_mut().enumerate() {
            indices[i] = sc
                .acquire_image()
                .map_err(XrError::call("xrAcquireSwapchainImage"))?;
            let w = Instant::now();
            sc.wait_image(xr::Duration::INFINITE)
                .map_err(XrError::call("xrWaitSwapchainImage"))?;
            frame.waited += w.elapsed();
        }
        let mut panel_index = None;
        if let Some(ui) = panel {
            let i = self
                .panel_swapchain
                .acquire_image()
                .map_err(XrError::call("xrAcquireSwapchainImage (panel)"))?;
            let w = Instant::now();
            self.panel_swapchain
                .wait_image(xr::Duration::INFINITE)
                .map_err(XrError::call("xrWaitSwapchainImage (panel)"))?;
            frame.waited += w.elapsed();
            panel_index = Some((i, ui));
        }
        let w = Instant::now();
        let (slot, cmd) = self.recorder.begin()?;
        frame.waited += w.elapsed();
        let mut recorded = Ok(());
        for (i, eye) in eyes.iter().enumerate() {
            let input = FrameInput {
                eye: Some(eye_view(&placement, &eye.pose, &eye.fov)),
                ..*scene
            };
            recorded = self.targets[i].record_scene(
                cmd,
                &mut self.renderer,
                slot * 2 + i,
                indices[i] as usize,
                &input,
            );
            if recorded.is_err() {
                break;
            }
        }
        let with_panel = panel_index.is_some();
        if let (Some((i, ui)), Some(pass), Ok(())) = (panel_index, self.ui.as_mut(), &recorded) {
            recorded = self
                .panel_target
                .record_ui(cmd, pass, i as usize, [0.0; 4], ui);
        }
        // Submit even after a failed recording so the images can be released in order.
        let submitted = self.recorder.submit();
        for sc in &mut self.swapchains {
            sc.release_image()
                .map_err(XrError::call("xrReleaseSwapchainImage"))?;
        }
        if with_panel {
            self.panel_swapchain
                .release_image()
                .map_err(XrError::call("xrReleaseSwapchainImage (panel)"))?;
        }
        recorded?;
        submitted?;
        let views: Vec<xr::CompositionLayerProjectionView<'_, xr::Vulkan>> = eyes
            .iter()
            .enumerate()
            .map(|(i, eye)| {
                let e = self.extents[i];
                xr::CompositionLayerProjectionView::new()
                    .pose(posef(&eye.pose))
                    .fov(xr::Fovf {
                        angle_left: eye.fov.angle_left,
                        angle_right: eye.fov.angle_right,
                        angle_up: eye.fov.angle_up,
                        angle_down: eye.fov.angle_down,
                    })
                    .sub_image(
                        xr::SwapchainSubImage::new()
                            .swapchain(&self.swapchains[i])
                            .image_array_index(0)
                            .image_rect(xr::Rect2Di {
                                offset: xr::Offset2Di { x: 0, y: 0 },
                                extent: xr::Extent2Di {
                                    width: e.width as i32,
                                    height: e.height as i32,
                                },
                            }),
                    )
            })
            .collect();
        let layer = xr::CompositionLayerProjection::new()
            .space(&self.space)
            .views(&views);
        let p = self.panel;
        let quad = xr::CompositionLayerQuad::new()
            .space(&self.space)
            .layer_flags(xr::CompositionLayerFlags::BLEND_TEXTURE_SOURCE_ALPHA)
            .eye_visibility(xr::EyeVisibility::BOTH)
            .pose(posef(&p.pose))
            .size(xr::Extent2Df {
                width: p.size.x,
                height: p.size.y,
            })
            .sub_image(
                xr::SwapchainSubImage::new()
                    .swapchain(&self.panel_swapchain)
                    .image_array_index(0)
                    .image_rect(xr::Rect2Di {
                        offset: xr::Offset2Di { x: 0, y: 0 },
                        extent: xr::Extent2Di {
                            width: p.pixels.0 as i32,
                            height: p.pixels.1 as i32,
                        },
                    }),
            );
        let mut layers: Vec<&xr::CompositionLayerBase<'_, xr::Vulkan>> = vec![&layer];
        if with_panel {
            layers.push(&quad);
            self.panel_frames += 1;
        }
        self.stream
            .end(time, self.blend_mode, &layers)
            .map_err(XrError::call("xrEndFrame"))?;
        self.frames_submitted += 1;
        self.record_time(&frame);
        Ok(())
    }

    fn record_time(&mut self, frame: &XrFrame) {
        let cpu = frame.started.elapsed().saturating_sub(frame.waited);
        self.times.cpu_ms.push(cpu.as_secs_f64() * 1e3);
    }

    /// The Vulkan device the session renders with.
    pub fn device(&self) -> &Arc<Device> {
        &self.device
    }
}

/// A single-sample colour swapchain of `extent` and its images.
fn colour_swapchain(
    session: &xr::Session<xr::Vulkan>,
    format: vk::Format,
    extent: vk::Extent2D,
    what: &str,
) -> XrResult<(xr::Swapchain<xr::Vulkan>, Vec<vk::Image>)> {
    let sc = session
        .create_swapchain(&xr::SwapchainCreateInfo {
            create_flags: xr::SwapchainCreateFlags::EMPTY,
            // sRGB images are drawn through a UNORM staging image and copied in.
            usage_flags: xr::SwapchainUsageFlags::COLOR_ATTACHMENT
                | xr::SwapchainUsageFlags::TRANSFER_DST,
            format: format.as_raw() as u32,
            sample_count: 1,
            width: extent.width,
            height: extent.height,
            face_count: 1,
            array_size: 1,
            mip_count: 1,
        })
        .map_err(XrError::call(format!("xrCreateSwapchain ({what})")))?;
    let images = sc
        .enumerate_images()
        .map_err(XrError::call(format!(
            "xrEnumerateSwapchainImages ({what})"
        )))?
        .into_iter()
        .map(vk::Image::from_raw)
        .collect();
    Ok((sc, images))
}

/// The renderer's view for an eye at `pose` (stage space) seeing `fov`, with the scene placed
/// by `placement` (near plane [`NEAR`], far plane at infinity, standard depth).
pub fn eye_view(placement: &Placement, pose: &Pose, fov: &Fov) -> EyeView {
    EyeView {
        clip_from_world: placement.clip_from_scene(pose, fov, NEAR, None, Depth::Standard),
        eye: placement.eye_in_scene(pose),
        right: placement.pose_to_scene(pose).orientation * Vec3::X,
    }
}

fn posef(p: &Pose) -> xr::Posef {
    xr::Posef {
        orientation: xr::Quaternionf {
            x: p.orientation.x,
            y: p.orientation.y,
            z: p.orientation.z,
            w: p.orientation.w,
        },
        position: xr::Vector3f {
            x: p.position.x,
            y: p.position.y,
            z: p.position.z,
        },
    }
}

impl Drop for XrSession {
    fn drop(&mut self) {
        // The runtime's images must be idle before the swapchains go.
        let _ = self.device.wait_idle();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_time_statistics() {
        assert_eq!(FrameTimes::default().stats(), None);
        let t = FrameTimes {
            cpu_ms: (1..=200).rev().map(|i| i as f64 * 0.01).collect(),
        };
        let (mean, p99, max) = t.stats().unwrap();
        assert!((mean - 1.005).abs() < 1e-9, "{mean}");
        // 99 % of 200 samples are at or under the 198th smallest.
        assert!((p99 - 1.98).abs() < 1e-9, "{p99}");
        assert!((max - 2.0).abs() < 1e-9);
        let one = FrameTimes { cpu_ms: vec![3.0] };
        assert_eq!(one.stats(), Some((3.0, 3.0, 3.0)));
    }
}
