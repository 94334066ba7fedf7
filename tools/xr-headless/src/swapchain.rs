//! XrSwapchain: format enumeration, creation (VkImages on the application's device),
//! image enumeration as XrSwapchainImageVulkan2KHR, the acquire → wait → release order,
//! and destruction. It must not validate frames or write files; it only asks the dump
//! module to capture an image that the last submitted frame shows before the image is
//! reused or destroyed.

use std::collections::VecDeque;

use ash::vk;
use ash::vk::Handle as _;
use openxr_sys as xr;
use xr::Handle as _;

use crate::config::MAX_IMAGE_SIZE;
use crate::dispatch::args::{
    AcquireSwapchainImage, CreateSwapchain, DestroySwapchain, EnumerateSwapchainFormats,
    EnumerateSwapchainImages, ReleaseSwapchainImage, WaitSwapchainImage,
};
use crate::state::Runtime;
use crate::util::{
    bail, hand_out, optional_input, output, quiet, two_call, two_call_typed, typed_input, Res,
};
use crate::vulkan::{format_name, is_depth, Image, ImageSpec};

pub struct Swapchain {
    pub session: u64,
    pub format: vk::Format,
    pub width: u32,
    pub height: u32,
    /// Array layers the application addresses (arraySize).
    pub array_size: u32,
    pub depth: bool,
    pub is_static: bool,
    pub images: Vec<Image>,
    next: usize,
    /// Acquired and not yet released, oldest first.
    pub acquired: VecDeque<usize>,
    /// The acquired image that has been waited on (always the oldest acquired).
    waited: Option<usize>,
    pub last_released: Option<usize>,
    acquired_ever: bool,
}

/// xrEnumerateSwapchainFormats.
pub unsafe fn enumerate_swapchain_formats(rt: &mut Runtime, a: EnumerateSwapchainFormats) -> Res {
    let s = rt.live_session(a.session)?;
    let list: Vec<i64> = s.vk.formats.iter().map(|f| f.as_raw() as i64).collect();
    // SAFETY: the helper checks pointers and capacity.
    unsafe { two_call(&list, a.capacity, a.count_out, a.formats, "formats") }
}

fn usage_to_vk(u: xr::SwapchainUsageFlags) -> vk::ImageUsageFlags {
    let mut v = vk::ImageUsageFlags::empty();
    let map = [
        (
            xr::SwapchainUsageFlags::COLOR_ATTACHMENT,
            vk::ImageUsageFlags::COLOR_ATTACHMENT,
        ),
        (
            xr::SwapchainUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
        ),
        (
            xr::SwapchainUsageFlags::UNORDERED_ACCESS,
            vk::ImageUsageFlags::STORAGE,
        ),
        (
            xr::SwapchainUsageFlags::TRANSFER_SRC,
            vk::ImageUsageFlags::TRANSFER_SRC,
        ),
        (
            xr::SwapchainUsageFlags::TRANSFER_DST,
            vk::ImageUsageFlags::TRANSFER_DST,
        ),
        (
            xr::SwapchainUsageFlags::SAMPLED,
            vk::ImageUsageFlags::SAMPLED,
        ),
    ];
    for (x, k) in map {
        if u.contains(x) {
            v |= k;
        }
    }
    v
}

/// xrCreateSwapchain.
pub unsafe fn create_swapchain(rt: &mut Runtime, a: CreateSwapchain) -> Res {
    let s = rt.live_session(a.session)?;
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "createInfo")? };
    let out = output(a.out, "swapchain")?;
    let known_create =
        xr::SwapchainCreateFlags::PROTECTED_CONTENT | xr::SwapchainCreateFlags::STATIC_IMAGE;
    if !(info.create_flags & !known_create).is_empty() {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "createInfo.createFlags has unknown bits"
        );
    }
    if info
        .create_flags
        .contains(xr::SwapchainCreateFlags::PROTECTED_CONTENT)
    {
        return Err(quiet(xr::Result::ERROR_FEATURE_UNSUPPORTED));
    }
    let known_usage = xr::SwapchainUsageFlags::from_raw(0x7f);
    if !(info.usage_flags & !known_usage).is_empty() {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "createInfo.usageFlags has unknown bits"
        );
    }
    let format = vk::Format::from_raw(info.format as i32);
    if info.format > i32::MAX as i64 || info.format < 0 || !s.vk.formats.contains(&format) {
        bail!(
            xr::Result::ERROR_SWAPCHAIN_FORMAT_UNSUPPORTED,
            "format {} ({}) is not one xrEnumerateSwapchainFormats returned",
            info.format,
            format_name(info.format)
        );
    }
    if info.sample_count == 0
        || info.width == 0
        || info.height == 0
        || info.array_size == 0
        || info.mip_count == 0
    {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "sampleCount, width, height, arraySize and mipCount must all be at least 1"
        );
    }
    if info.face_count != 1 && info.face_count != 6 {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "faceCount must be 1 or 6, not {}",
            info.face_count
        );
    }
    if info.width > MAX_IMAGE_SIZE || info.height > MAX_IMAGE_SIZE {
        bail!(
            xr::Result::ERROR_VALIDATION_FAILURE,
            "{}x{} exceeds maxSwapchainImageWidth/Height {MAX_IMAGE_SIZE}",
            info.width,
            info.height
        );
    }
    if info.sample_count > 1 {
        return Err(quiet(xr::Result::ERROR_FEATURE_UNSUPPORTED));
    }
    let depth = is_depth(format);
    let mut usage = usage_to_vk(info.usage_flags);
    if !depth {
        // The runtime reads colour images back for the dump.
        usage |= vk::ImageUsageFlags::TRANSFER_SRC;
    }
    let mut flags = vk::ImageCreateFlags::empty();
    if info
        .usage_flags
        .contains(xr::SwapchainUsageFlags::MUTABLE_FORMAT)
    {
        flags |= vk::ImageCreateFlags::MUTABLE_FORMAT;
    }
    if info.face_count == 6 {
        flags |= vk::ImageCreateFlags::CUBE_COMPATIBLE;
    }
    let spec = ImageSpec {
        format,
        width: info.width,
        height: info.height,
        layers: info.array_size * info.face_count,
        mips: info.mip_count,
        usage,
        flags,
    };
    if !s.vk.image_supported(&spec) {
        return Err(quiet(xr::Result::ERROR_FEATURE_UNSUPPORTED));
    }
    let is_static = info
        .create_flags
        .contains(xr::SwapchainCreateFlags::STATIC_IMAGE);
    let count = if is_static { 1 } else { 3 };
    let images = match s.vk.create_images(count, &spec) {
        Ok(i) => i,
        Err(e) => {
            eprintln!("xr-headless: cannot create swapchain images: {e}");
            return Err(quiet(xr::Result::ERROR_RUNTIME_FAILURE));
        }
    };
    let h = rt.new_handle();
    rt.swapchains.insert(
        h,
        Swapchain {
            session: a.session.into_raw(),
            format,
            width: info.width,
            height: info.height,
            array_size: info.array_size,
            depth,
            is_static,
            images,
            next: 0,
            acquired: VecDeque::new(),
            waited: None,
            last_released: None,
            acquired_ever: false,
        },
    );
    hand_out(out, h)
}

/// A swapchain whose session is not lost (XR_ERROR_SESSION_LOST), and that session.
fn live_swapchain(rt: &mut Runtime, swapchain: xr::Swapchain) -> Res<(&mut Swapchain, u64)> {
    let session = rt.swapchain(swapchain)?.session;
    if rt.sessions.get(&session).is_some_and(|s| s.lost) {
        return Err(quiet(xr::Result::ERROR_SESSION_LOST));
    }
    Ok((rt.swapchain(swapchain)?, session))
}

/// xrDestroySwapchain.
pub unsafe fn destroy_swapchain(rt: &mut Runtime, a: DestroySwapchain) -> Res {
    let h = a.swapchain.into_raw();
    let session = rt.swapchain(a.swapchain)?.session;
    if let Some(s) = rt.sessions.get(&session) {
        s.vk.wait_idle();
    }
    crate::dump::capture_swapchain(rt, session, h, None);
    let sc = rt.swapchains.remove(&h).expect("checked");
    if let Some(s) = rt.sessions.get(&session) {
        s.vk.destroy_images(&sc.images);
    }
    Ok(xr::Result::SUCCESS)
}

/// xrEnumerateSwapchainImages.
pub unsafe fn enumerate_swapchain_images(rt: &mut Runtime, a: EnumerateSwapchainImages) -> Res {
    let sc = rt.swapchain(a.swapchain)?;
    // The runtime's swapchains are Vulkan's.
    let images = a.images as *mut xr::SwapchainImageVulkanKHR;
    // SAFETY: the helper checks pointers and capacity.
    unsafe {
        two_call_typed(
            sc.images.len(),
            a.capacity,
            a.count_out,
            images,
            "images",
            |i, img| {
                img.image = sc.images[i].image.as_raw();
            },
        )
    }
}

/// xrAcquireSwapchainImage.
pub unsafe fn acquire_swapchain_image(rt: &mut Runtime, a: AcquireSwapchainImage) -> Res {
    let (_, session) = live_swapchain(rt, a.swapchain)?;
    // SAFETY: optional application-provided input structure.
    unsafe { optional_input(a.info, "acquireInfo")? };
    let index = output(a.index, "index")?;
    let sc = rt.swapchain(a.swapchain)?;
    if sc.is_static && sc.acquired_ever {
        bail!(
            xr::Result::ERROR_CALL_ORDER_INVALID,
            "a static swapchain's image can be acquired only once"
        );
    }
    if sc.acquired.len() == sc.images.len() {
        bail!(
            xr::Result::ERROR_CALL_ORDER_INVALID,
            "every image of the swapchain is acquired and not released"
        );
    }
    let i = sc.next;
    sc.next = (sc.next + 1) % sc.images.len();
    sc.acquired.push_back(i);
    sc.acquired_ever = true;
    // The application may now overwrite image `i`; keep what the last frame showed.
    crate::dump::capture_swapchain(rt, session, a.swapchain.into_raw(), Some(i));
    // SAFETY: checked non-null.
    unsafe { *index = i as u32 };
    Ok(xr::Result::SUCCESS)
}

/// xrWaitSwapchainImage.
pub unsafe fn wait_swapchain_image(rt: &mut Runtime, a: WaitSwapchainImage) -> Res {
    let (sc, _) = live_swapchain(rt, a.swapchain)?;
    // SAFETY: application-provided input structure.
    unsafe { typed_input(a.info, "waitInfo")? };
    if sc.waited.is_some() {
        bail!(
            xr::Result::ERROR_CALL_ORDER_INVALID,
            "the waited image must be released before waiting on the next one"
        );
    }
    let Some(&oldest) = sc.acquired.front() else {
        bail!(
            xr::Result::ERROR_CALL_ORDER_INVALID,
            "no image has been acquired"
        );
    };
    sc.waited = Some(oldest);
    Ok(xr::Result::SUCCESS)
}

/// xrReleaseSwapchainImage.
pub unsafe fn release_swapchain_image(rt: &mut Runtime, a: ReleaseSwapchainImage) -> Res {
    let (sc, _) = live_swapchain(rt, a.swapchain)?;
    // SAFETY: optional application-provided input structure.
    unsafe { optional_input(a.info, "releaseInfo")? };
    let Some(i) = sc.waited.take() else {
        bail!(
            xr::Result::ERROR_CALL_ORDER_INVALID,
            "no image has been waited on"
        );
    };
    sc.acquired.pop_front();
    sc.last_released = Some(i);
    Ok(xr::Result::SUCCESS)
}
