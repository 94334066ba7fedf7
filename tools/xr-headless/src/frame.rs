//! The frame loop: xrWaitFrame (pacing to the configured refresh rate and predicting
//! display times), xrBeginFrame, xrEndFrame (validating the frame's composition layers and
//! recording what was submitted), and the state progression and exit/loss triggers that
//! submitted frames drive. It must not read pixels or write files (the dump module does)
//! and must not change swapchain image ownership.

use std::collections::VecDeque;

use openxr_sys as xr;
use xr::Handle as _;

use crate::dispatch::args::{BeginFrame, EndFrame, WaitFrame};
use crate::dump::ViewRef;
use crate::session::{exit_chain, lose, queue_state};
use crate::space::check_space;
use crate::state::{lock, Runtime};
use crate::system::MAX_LAYERS;
use crate::util::{
    bail, check_pose, check_time, check_type, input_array, now_ns, optional_input,
    structure_type_name, typed_input, typed_output, Res,
};

/// Frame timing and call-order state of a running session.
#[derive(Default)]
pub struct FrameClock {
    /// xrWaitFrame calls not yet followed by xrBeginFrame.
    pub waits: u32,
    /// A frame was begun and not yet ended.
    pub begun: bool,
    /// When the last xrWaitFrame woke up (0: never).
    pub last_wake: i64,
    pub last_predicted: i64,
    /// Recently predicted display times (xrEndFrame checks against them).
    pub predicted: VecDeque<i64>,
}

/// xrWaitFrame.
pub unsafe fn wait_frame(a: WaitFrame) -> Res {
    let (wake, predicted, period) = {
        let mut rt = lock();
        let s = rt.live_session(a.session)?;
        // SAFETY: optional application-provided input structure.
        unsafe { optional_input(a.info, "frameWaitInfo")? };
        // SAFETY: the application's structure.
        unsafe { typed_output(a.state, "frameState")? };
        s.require_running()?;
        let inst_raw = s.instance;
        let doubled = s.frame.waits > 0;
        let period = rt.instances[&inst_raw].cfg.period_ns();
        let s = rt.live_session(a.session)?;
        let now = now_ns();
        let wake = if s.frame.last_wake == 0 {
            now
        } else {
            (s.frame.last_wake + period).max(now)
        };
        let predicted = (wake + period).max(s.frame.last_predicted + 1);
        if doubled {
            rt.violation(
                inst_raw,
                "xrWaitFrame: called again before xrBeginFrame for the previous xrWaitFrame".into(),
            );
        }
        (wake, predicted, period)
    };
    let now = now_ns();
    if wake > now {
        std::thread::sleep(std::time::Duration::from_nanos((wake - now) as u64));
    }
    let mut rt = lock();
    let s = rt.live_session(a.session)?;
    if !s.running {
        return Err(crate::util::quiet(xr::Result::ERROR_SESSION_NOT_RUNNING));
    }
    s.frame.last_wake = wake;
    s.frame.last_predicted = predicted;
    s.frame.predicted.push_back(predicted);
    if s.frame.predicted.len() > 32 {
        s.frame.predicted.pop_front();
    }
    s.frame.waits += 1;
    let render = matches!(
        s.state,
        xr::SessionState::VISIBLE | xr::SessionState::FOCUSED
    );
    // SAFETY: checked above; the application owns the structure.
    let state = unsafe { &mut *a.state };
    state.predicted_display_time = xr::Time::from_nanos(predicted);
    state.predicted_display_period = xr::Duration::from_nanos(period);
    state.should_render = render.into();
    Ok(xr::Result::SUCCESS)
}

/// xrBeginFrame.
pub unsafe fn begin_frame(rt: &mut Runtime, a: BeginFrame) -> Res {
    let s = rt.live_session(a.session)?;
    // SAFETY: optional application-provided input structure.
    unsafe { optional_input(a.info, "frameBeginInfo")? };
    s.require_running()?;
    if s.frame.waits == 0 {
        bail!(
            xr::Result::ERROR_CALL_ORDER_INVALID,
            "xrBeginFrame without a preceding xrWaitFrame"
        );
    }
    s.frame.waits -= 1;
    if s.frame.begun {
        // The previous frame is discarded; the new one is begun.
        return Ok(xr::Result::FRAME_DISCARDED);
    }
    s.frame.begun = true;
    Ok(xr::Result::SUCCESS)
}

fn check_flags(flags: xr::CompositionLayerFlags, what: &str) -> Res<()> {
    let known = xr::CompositionLayerFlags::CORRECT_CHROMATIC_ABERRATION
        | xr::CompositionLayerFlags::BLEND_TEXTURE_SOURCE_ALPHA
        | xr::CompositionLayerFlags::UNPREMULTIPLIED_ALPHA;
    if !(flags & !known).is_empty() {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "{what}.layerFlags has unknown bits"
        );
    }
    Ok(())
}

/// What the layers of a frame submit, once every layer passed the checks.
#[derive(Default)]
struct Submitted {
    /// The views of the first projection layer and the first quad layer.
    projection: Option<Vec<ViewRef>>,
    quad: Option<ViewRef>,
    projection_layers: u64,
    quad_layers: u64,
    /// Swapchains that still hold an acquired image (violations that do not fail the call).
    stale: Vec<String>,
}

fn check_blend_mode(mode: xr::EnvironmentBlendMode) -> Res<()> {
    match mode {
        xr::EnvironmentBlendMode::OPAQUE => Ok(()),
        xr::EnvironmentBlendMode::ADDITIVE | xr::EnvironmentBlendMode::ALPHA_BLEND => bail!(
            xr::Result::ERROR_ENVIRONMENT_BLEND_MODE_UNSUPPORTED,
            "environmentBlendMode {mode:?} is not supported (only OPAQUE)"
        ),
        m => bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "{} is not a valid XrEnvironmentBlendMode",
            m.into_raw()
        ),
    }
}

/// The checks of the layers of one xrEndFrame of `session`, in the order the layers and
/// their members come; `what` names the structure checked ("layers[1].views[0]").
struct LayerCheck<'a> {
    rt: &'a mut Runtime,
    session: u64,
    out: Submitted,
}

impl LayerCheck<'_> {
    /// What every layer type starts with: its flags and its space.
    fn header(
        &mut self,
        flags: xr::CompositionLayerFlags,
        space: xr::Space,
        what: &str,
    ) -> Res<()> {
        check_flags(flags, what)?;
        check_space(self.rt, space, self.session, &format!("{what}.space"))?;
        Ok(())
    }

    /// A sub-image, and what it references. A swapchain that still holds an acquired,
    /// unreleased image is noted in `stale`.
    fn sub_image(&mut self, sub: &xr::SwapchainSubImage, what: &str) -> Res<ViewRef> {
        let sc = self.rt.swapchain(sub.swapchain)?;
        if sc.session != self.session {
            bail!(
                xr::Result::ERROR_VALIDATION_FAILURE,
                "{what}.swapchain belongs to another session"
            );
        }
        if sc.depth {
            bail!(
                xr::Result::ERROR_LAYER_INVALID,
                "{what}.swapchain has a depth format and cannot be a colour layer"
            );
        }
        let Some(image) = sc.last_released else {
            bail!(
                xr::Result::ERROR_LAYER_INVALID,
                "{what}.swapchain has no released image (acquire, wait and release one first)"
            );
        };
        if sub.image_array_index >= sc.array_size {
            bail!(
                xr::Result::ERROR_VALIDATION_FAILURE,
                "{what}.imageArrayIndex {} is not below the swapchain's arraySize {}",
                sub.image_array_index,
                sc.array_size
            );
        }
        let r = sub.image_rect;
        let inside = r.offset.x >= 0
            && r.offset.y >= 0
            && r.extent.width > 0
            && r.extent.height > 0
            && r.offset.x as i64 + r.extent.width as i64 <= sc.width as i64
            && r.offset.y as i64 + r.extent.height as i64 <= sc.height as i64;
        if !inside {
            bail!(
                xr::Result::ERROR_SWAPCHAIN_RECT_INVALID,
                "{what}.imageRect {{({}, {}), {}x{}}} is not inside the {}x{} image",
                r.offset.x,
                r.offset.y,
                r.extent.width,
                r.extent.height,
                sc.width,
                sc.height
            );
        }
        if !sc.acquired.is_empty() {
            self.out.stale.push(format!(
                "xrEndFrame: {what}.swapchain has an acquired image that was not released before xrEndFrame"
            ));
        }
        Ok(ViewRef {
            swapchain: sub.swapchain.into_raw(),
            image,
            layer: sub.image_array_index,
            rect: r,
            pixels: None,
        })
    }

    /// An XrCompositionLayerProjection with its two views.
    fn projection(&mut self, l: &xr::CompositionLayerProjection, what: &str) -> Res<()> {
        self.header(l.layer_flags, l.space, what)?;
        if l.view_count != 2 {
            bail!(
                xr::Result::ERROR_VALIDATION_FAILURE,
                "{what}.viewCount is {}, must be 2 for PRIMARY_STEREO",
                l.view_count
            );
        }
        // SAFETY: the application's array of viewCount (2) views.
        let views = unsafe { input_array(l.views, 2, &format!("{what}.views"))? };
        let mut refs = Vec::with_capacity(2);
        for (v, view) in views.iter().enumerate() {
            let vw = format!("{what}.views[{v}]");
            let ty = xr::StructureType::COMPOSITION_LAYER_PROJECTION_VIEW;
            check_type(view.ty, ty, &vw)?;
            check_pose(&view.pose, &format!("{vw}.pose"))?;
            refs.push(self.sub_image(&view.sub_image, &format!("{vw}.subImage"))?);
        }
        self.out.projection_layers += 1;
        self.out.projection.get_or_insert(refs);
        Ok(())
    }

    /// An XrCompositionLayerQuad.
    fn quad(&mut self, l: &xr::CompositionLayerQuad, what: &str) -> Res<()> {
        self.header(l.layer_flags, l.space, what)?;
        if !matches!(
            l.eye_visibility,
            xr::EyeVisibility::BOTH | xr::EyeVisibility::LEFT | xr::EyeVisibility::RIGHT
        ) {
            bail!(
                xr::Result::ERROR_VALIDATION_FAILURE,
                "{what}.eyeVisibility {} is not valid",
                l.eye_visibility.into_raw()
            );
        }
        check_pose(&l.pose, &format!("{what}.pose"))?;
        let r = self.sub_image(&l.sub_image, &format!("{what}.subImage"))?;
        self.out.quad_layers += 1;
        self.out.quad.get_or_insert(r);
        Ok(())
    }
}

/// Checks every layer of a frame, in order.
fn check_layers(rt: &mut Runtime, info: &xr::FrameEndInfo, session: u64) -> Res<Submitted> {
    if info.layer_count > MAX_LAYERS {
        bail!(
            xr::Result::ERROR_LAYER_LIMIT_EXCEEDED,
            "{} layers exceed maxLayerCount {MAX_LAYERS}",
            info.layer_count
        );
    }
    if info.layer_count > 0 && info.layers.is_null() {
        bail!(
            xr::Result::ERROR_LAYER_INVALID,
            "frameEndInfo.layers is NULL"
        );
    }
    // SAFETY: the application's array of layerCount layers (checked not NULL above).
    let layers = unsafe { input_array(info.layers, info.layer_count, "frameEndInfo.layers")? };
    let mut check = LayerCheck {
        rt,
        session,
        out: Submitted::default(),
    };
    for (i, &lp) in layers.iter().enumerate() {
        // SAFETY: each entry is NULL or a valid layer structure.
        let Some(base) = (unsafe { lp.as_ref() }) else {
            bail!(xr::Result::ERROR_LAYER_INVALID, "layers[{i}] is NULL");
        };
        let what = format!("layers[{i}]");
        match base.ty {
            // SAFETY: the type says this is an XrCompositionLayerProjection.
            xr::StructureType::COMPOSITION_LAYER_PROJECTION => check.projection(
                unsafe { &*(lp as *const xr::CompositionLayerProjection) },
                &what,
            )?,
            // SAFETY: the type says this is an XrCompositionLayerQuad.
            xr::StructureType::COMPOSITION_LAYER_QUAD => {
                check.quad(unsafe { &*(lp as *const xr::CompositionLayerQuad) }, &what)?
            }
            t => bail!(
                xr::Result::ERROR_LAYER_INVALID,
                "{what} has type {}, which this runtime does not composite",
                structure_type_name(t)
            ),
        }
    }
    Ok(check.out)
}

/// xrEndFrame.
pub unsafe fn end_frame(rt: &mut Runtime, a: EndFrame) -> Res {
    let h = a.session.into_raw();
    let s = rt.live_session(a.session)?;
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "frameEndInfo")? };
    s.require_running()?;
    if !s.frame.begun {
        bail!(
            xr::Result::ERROR_CALL_ORDER_INVALID,
            "xrEndFrame without a preceding xrBeginFrame"
        );
    }
    let display = check_time(info.display_time, "displayTime")?;
    let predicted_ok = s.frame.predicted.contains(&display);
    let inst_raw = s.instance;
    check_blend_mode(info.environment_blend_mode)?;
    let frame = check_layers(rt, info, h)?;
    // Accepted: record the frame.
    if !predicted_ok {
        rt.violation(
            inst_raw,
            format!("xrEndFrame: displayTime {display} is not a predictedDisplayTime returned by xrWaitFrame"),
        );
    }
    for m in frame.stale {
        rt.violation(inst_raw, m);
    }
    let (inst, s) = rt.instance_and_session(h);
    s.frame.begun = false;
    s.frames_submitted += 1;
    s.frames_since_begin += 1;
    inst.frames_total += 1;
    s.projection_layers += frame.projection_layers;
    s.quad_layers += frame.quad_layers;
    if let Some(p) = frame.projection {
        s.capture.views = p;
    }
    if let Some(q) = frame.quad {
        s.capture.quad = Some(q);
    }
    if !s.exit_requested {
        let next = match s.queued {
            xr::SessionState::READY => Some(xr::SessionState::SYNCHRONIZED),
            xr::SessionState::SYNCHRONIZED => Some(xr::SessionState::VISIBLE),
            xr::SessionState::VISIBLE => Some(xr::SessionState::FOCUSED),
            _ => None,
        };
        if let Some(next) = next {
            queue_state(inst, s, h, next);
        }
    }
    if inst.cfg.exit_after_frames == Some(s.frames_submitted) && !s.exit_requested {
        exit_chain(inst, s, h);
    }
    if inst.cfg.lose_after_frames == Some(s.frames_submitted) {
        lose(inst, s, h);
        return Ok(xr::Result::SESSION_LOSS_PENDING);
    }
    Ok(xr::Result::SUCCESS)
}
