//! Physical device choice: discrete > integrated > virtual > CPU, filtered by a substring of
//! the device name (`RenderOptions::device_filter`); needs Vulkan 1.3, dynamic rendering and a
//! graphics queue (that can present, when a surface is given). Must not create anything.

use ash::vk;

use super::error::{vk_err, GpuError, GpuResult};
use super::instance::Instance;
use super::options::RenderOptions;
use super::surface::Surface;

/// The chosen device and what the renderer needs to know about it.
#[derive(Clone, Debug)]
pub struct PhysicalDevice {
    pub raw: vk::PhysicalDevice,
    pub name: String,
    pub kind: vk::PhysicalDeviceType,
    pub queue_family: u32,
    /// Samples per pixel of colour and depth attachments (see `msaa_samples`).
    pub samples: vk::SampleCountFlags,
    pub limits: vk::PhysicalDeviceLimits,
}

fn rank(kind: vk::PhysicalDeviceType) -> u32 {
    match kind {
        vk::PhysicalDeviceType::DISCRETE_GPU => 4,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 3,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 1,
        _ => 0,
    }
}

/// Samples per pixel: `wanted` (1, 2 or 4) or fewer as supported; `None`: 4 (or 2) on GPUs and
/// 1 on CPU devices, where multisampling costs the most and paths are anti-aliased analytically
/// anyway.
fn msaa_samples(
    supported: vk::SampleCountFlags,
    kind: vk::PhysicalDeviceType,
    wanted: Option<u32>,
) -> vk::SampleCountFlags {
    let wanted = match wanted {
        Some(n) => n,
        None if kind == vk::PhysicalDeviceType::CPU => 1,
        None => 4,
    };
    [
        (4, vk::SampleCountFlags::TYPE_4),
        (2, vk::SampleCountFlags::TYPE_2),
    ]
    .into_iter()
    .find(|&(n, s)| n <= wanted && supported.contains(s))
    .map_or(vk::SampleCountFlags::TYPE_1, |(_, s)| s)
}

/// Picks the best device; `options.device_filter` keeps only names containing it
/// (case-insensitive); `options.msaa` is the sample count wanted.
pub fn choose(
    instance: &Instance,
    surface: Option<&Surface>,
    options: &RenderOptions,
) -> GpuResult<PhysicalDevice> {
    // SAFETY: a valid instance.
    let devices = unsafe { instance.raw.enumerate_physical_devices() }.map_err(|r| match r {
        vk::Result::ERROR_INITIALIZATION_FAILED => {
            GpuError::NoDevice("the Vulkan driver failed to initialise".into())
        }
        r => vk_err("vkEnumeratePhysicalDevices")(r),
    })?;
    if devices.is_empty() {
        return Err(GpuError::NoDevice(
            "the Vulkan loader lists no physical device".into(),
        ));
    }
    let filter = options
        .device_filter
        .as_deref()
        .map(str::to_lowercase)
        .filter(|f| !f.is_empty());
    let mut rejected: Vec<String> = Vec::new();
    let mut best: Option<(u32, PhysicalDevice)> = None;
    let mut queue_missing = false;
    for pd in devices {
        if let Some(f) = &filter {
            let name = device_name(instance, pd);
            if !name.to_lowercase().contains(f.as_str()) {
                rejected.push(format!("{name} (does not match AIRPUPPET_GPU)"));
                continue;
            }
        }
        match describe(instance, pd, surface, options.msaa)? {
            Ok(candidate) => {
                let score = rank(candidate.kind);
                if best.as_ref().is_none_or(|(s, _)| score > *s) {
                    best = Some((score, candidate));
                }
            }
            Err(Unsuitable { why, no_queue }) => {
                queue_missing |= no_queue;
                rejected.push(why);
            }
        }
    }
    match best {
        Some((_, pd)) => Ok(pd),
        None if queue_missing => Err(GpuError::NoQueue(rejected.join(", "))),
        None => Err(GpuError::NoDevice(format!(
            "no device meets the needs: {}",
            rejected.join(", ")
        ))),
    }
}

/// Why a physical device cannot be used: `NAME (reason)`.
#[derive(Clone, Debug)]
pub struct Unsuitable {
    pub why: String,
    /// The reason is a missing graphics (or presenting) queue.
    pub no_queue: bool,
}

fn device_name(instance: &Instance, pd: vk::PhysicalDevice) -> String {
    // SAFETY: `pd` comes from this instance.
    let props = unsafe { instance.raw.get_physical_device_properties(pd) };
    props
        .device_name_as_c_str()
        .map(|c| c.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// What the renderer needs to know about `pd`, or why it cannot be used (Vulkan 1.3, dynamic
/// rendering, a graphics queue that can present to `surface` when given), with `msaa` samples
/// per pixel wanted (see [`RenderOptions::msaa`]). Also used for the device an OpenXR runtime
/// names.
pub fn describe(
    instance: &Instance,
    pd: vk::PhysicalDevice,
    surface: Option<&Surface>,
    msaa: Option<u32>,
) -> GpuResult<Result<PhysicalDevice, Unsuitable>> {
    let unsuitable = |why: String| {
        Ok(Err(Unsuitable {
            why,
            no_queue: false,
        }))
    };
    // SAFETY: `pd` comes from this instance.
    let props = unsafe { instance.raw.get_physical_device_properties(pd) };
    let name = device_name(instance, pd);
    if props.api_version < vk::API_VERSION_1_3 {
        return unsuitable(format!("{name} (Vulkan 1.3 needed)"));
    }
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
    let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
    // SAFETY: valid device and chained structure.
    unsafe { instance.raw.get_physical_device_features2(pd, &mut f2) };
    if f13.dynamic_rendering == vk::FALSE {
        return unsuitable(format!("{name} (no dynamic rendering)"));
    }
    if surface.is_some() {
        // SAFETY: valid device.
        let exts = unsafe { instance.raw.enumerate_device_extension_properties(pd) }
            .map_err(vk_err("vkEnumerateDeviceExtensionProperties"))?;
        if !exts
            .iter()
            .any(|e| e.extension_name_as_c_str().ok() == Some(ash::khr::swapchain::NAME))
        {
            return unsuitable(format!("{name} (no VK_KHR_swapchain)"));
        }
    }
    // SAFETY: valid device.
    let families = unsafe { instance.raw.get_physical_device_queue_family_properties(pd) };
    let mut family = None;
    for (i, fam) in families.iter().enumerate() {
        let i = i as u32;
        if !fam.queue_flags.contains(vk::QueueFlags::GRAPHICS) {
            continue;
        }
        if let Some(s) = surface {
            if !s.supports(pd, i)? {
                continue;
            }
        }
        family = Some(i);
        break;
    }
    let Some(queue_family) = family else {
        return Ok(Err(Unsuitable {
            why: format!(
                "{name} (no graphics queue{})",
                if surface.is_some() {
                    " that can present"
                } else {
                    ""
                }
            ),
            no_queue: true,
        }));
    };
    let both =
        props.limits.framebuffer_color_sample_counts & props.limits.framebuffer_depth_sample_counts;
    Ok(Ok(PhysicalDevice {
        raw: pd,
        name,
        kind: props.device_type,
        queue_family,
        samples: msaa_samples(both, props.device_type, msaa),
        limits: props.limits,
    }))
}
