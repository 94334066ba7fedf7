//! xrGetInstanceProcAddr: the table from command names to the runtime's functions, and
//! which of them need an enabled extension. Every command other than the loader
//! negotiation is reached through here. It must not implement any command.

use std::ffi::c_char;

use openxr_sys as xr;
use openxr_sys::pfn;

use crate::instance::Exts;
use crate::state::lock;
use crate::util::{bail, c_str, guard, output, quiet};
use crate::{frame, hand, input, instance, session, space, swapchain, system, vulkan};

#[derive(Clone, Copy, PartialEq, Eq)]
enum Req {
    /// Callable without an instance (XR_NULL_HANDLE).
    Global,
    Core,
    Vulkan2,
    Timespec,
    Hands,
}

/// Casts a typed OpenXR function pointer to PFN_xrVoidFunction.
macro_rules! fp {
    ($ty:ty, $f:expr) => {{
        let f: $ty = $f;
        // SAFETY: all function pointers have the same size and ABI class; the loader casts
        // it back to `$ty`, the signature the registry gives the command.
        unsafe { std::mem::transmute::<$ty, pfn::VoidFunction>(f) }
    }};
}

fn lookup(name: &str) -> Option<(pfn::VoidFunction, Req)> {
    use Req::*;
    let e = match name {
        "xrGetInstanceProcAddr" => (fp!(pfn::GetInstanceProcAddr, get_instance_proc_addr), Core),
        "xrEnumerateApiLayerProperties" => (
            fp!(
                pfn::EnumerateApiLayerProperties,
                instance::enumerate_api_layer_properties
            ),
            Global,
        ),
        "xrEnumerateInstanceExtensionProperties" => (
            fp!(
                pfn::EnumerateInstanceExtensionProperties,
                instance::enumerate_instance_extension_properties
            ),
            Global,
        ),
        "xrCreateInstance" => (fp!(pfn::CreateInstance, instance::create_instance), Global),
        "xrDestroyInstance" => (fp!(pfn::DestroyInstance, instance::destroy_instance), Core),
        "xrGetInstanceProperties" => (
            fp!(
                pfn::GetInstanceProperties,
                instance::get_instance_properties
            ),
            Core,
        ),
        "xrPollEvent" => (fp!(pfn::PollEvent, instance::poll_event), Core),
        "xrResultToString" => (fp!(pfn::ResultToString, instance::result_to_string), Core),
        "xrStructureTypeToString" => (
            fp!(
                pfn::StructureTypeToString,
                instance::structure_type_to_string
            ),
            Core,
        ),
        "xrStringToPath" => (fp!(pfn::StringToPath, instance::string_to_path), Core),
        "xrPathToString" => (fp!(pfn::PathToString, instance::path_to_string), Core),
        "xrGetSystem" => (fp!(pfn::GetSystem, system::get_system), Core),
        "xrGetSystemProperties" => (
            fp!(pfn::GetSystemProperties, system::get_system_properties),
            Core,
        ),
        "xrEnumerateViewConfigurations" => (
            fp!(
                pfn::EnumerateViewConfigurations,
                system::enumerate_view_configurations
            ),
            Core,
        ),
        "xrGetViewConfigurationProperties" => (
            fp!(
                pfn::GetViewConfigurationProperties,
                system::get_view_configuration_properties
            ),
            Core,
        ),
        "xrEnumerateViewConfigurationViews" => (
            fp!(
                pfn::EnumerateViewConfigurationViews,
                system::enumerate_view_configuration_views
            ),
            Core,
        ),
        "xrEnumerateEnvironmentBlendModes" => (
            fp!(
                pfn::EnumerateEnvironmentBlendModes,
                system::enumerate_environment_blend_modes
            ),
            Core,
        ),
        "xrCreateSession" => (fp!(pfn::CreateSession, session::create_session), Core),
        "xrDestroySession" => (fp!(pfn::DestroySession, session::destroy_session), Core),
        "xrBeginSession" => (fp!(pfn::BeginSession, session::begin_session), Core),
        "xrEndSession" => (fp!(pfn::EndSession, session::end_session), Core),
        "xrRequestExitSession" => (
            fp!(pfn::RequestExitSession, session::request_exit_session),
            Core,
        ),
        "xrWaitFrame" => (fp!(pfn::WaitFrame, frame::wait_frame), Core),
        "xrBeginFrame" => (fp!(pfn::BeginFrame, frame::begin_frame), Core),
        "xrEndFrame" => (fp!(pfn::EndFrame, frame::end_frame), Core),
        "xrEnumerateReferenceSpaces" => (
            fp!(
                pfn::EnumerateReferenceSpaces,
                space::enumerate_reference_spaces
            ),
            Core,
        ),
        "xrCreateReferenceSpace" => (
            fp!(pfn::CreateReferenceSpace, space::create_reference_space),
            Core,
        ),
        "xrGetReferenceSpaceBoundsRect" => (
            fp!(
                pfn::GetReferenceSpaceBoundsRect,
                space::get_reference_space_bounds_rect
            ),
            Core,
        ),
        "xrCreateActionSpace" => (
            fp!(pfn::CreateActionSpace, space::create_action_space),
            Core,
        ),
        "xrLocateSpace" => (fp!(pfn::LocateSpace, space::locate_space), Core),
        "xrLocateViews" => (fp!(pfn::LocateViews, space::locate_views), Core),
        "xrDestroySpace" => (fp!(pfn::DestroySpace, space::destroy_space), Core),
        "xrEnumerateSwapchainFormats" => (
            fp!(
                pfn::EnumerateSwapchainFormats,
                swapchain::enumerate_swapchain_formats
            ),
            Core,
        ),
        "xrCreateSwapchain" => (fp!(pfn::CreateSwapchain, swapchain::create_swapchain), Core),
        "xrDestroySwapchain" => (
            fp!(pfn::DestroySwapchain, swapchain::destroy_swapchain),
            Core,
        ),
        "xrEnumerateSwapchainImages" => (
            fp!(
                pfn::EnumerateSwapchainImages,
                swapchain::enumerate_swapchain_images
            ),
            Core,
        ),
        "xrAcquireSwapchainImage" => (
            fp!(
                pfn::AcquireSwapchainImage,
                swapchain::acquire_swapchain_image
            ),
            Core,
        ),
        "xrWaitSwapchainImage" => (
            fp!(pfn::WaitSwapchainImage, swapchain::wait_swapchain_image),
            Core,
        ),
        "xrReleaseSwapchainImage" => (
            fp!(
                pfn::ReleaseSwapchainImage,
                swapchain::release_swapchain_image
            ),
            Core,
        ),
        "xrCreateActionSet" => (fp!(pfn::CreateActionSet, input::create_action_set), Core),
        "xrDestroyActionSet" => (fp!(pfn::DestroyActionSet, input::destroy_action_set), Core),
        "xrCreateAction" => (fp!(pfn::CreateAction, input::create_action), Core),
        "xrDestroyAction" => (fp!(pfn::DestroyAction, input::destroy_action), Core),
        "xrSuggestInteractionProfileBindings" => (
            fp!(
                pfn::SuggestInteractionProfileBindings,
                input::suggest_interaction_profile_bindings
            ),
            Core,
        ),
        "xrAttachSessionActionSets" => (
            fp!(
                pfn::AttachSessionActionSets,
                input::attach_session_action_sets
            ),
            Core,
        ),
        "xrGetCurrentInteractionProfile" => (
            fp!(
                pfn::GetCurrentInteractionProfile,
                input::get_current_interaction_profile
            ),
            Core,
        ),
        "xrSyncActions" => (fp!(pfn::SyncActions, input::sync_actions), Core),
        "xrGetActionStateBoolean" => (
            fp!(pfn::GetActionStateBoolean, input::get_action_state_boolean),
            Core,
        ),
        "xrGetActionStateFloat" => (
            fp!(pfn::GetActionStateFloat, input::get_action_state_float),
            Core,
        ),
        "xrGetActionStateVector2f" => (
            fp!(
                pfn::GetActionStateVector2f,
                input::get_action_state_vector2f
            ),
            Core,
        ),
        "xrGetActionStatePose" => (
            fp!(pfn::GetActionStatePose, input::get_action_state_pose),
            Core,
        ),
        "xrApplyHapticFeedback" => (
            fp!(pfn::ApplyHapticFeedback, input::apply_haptic_feedback),
            Core,
        ),
        "xrStopHapticFeedback" => (
            fp!(pfn::StopHapticFeedback, input::stop_haptic_feedback),
            Core,
        ),
        "xrEnumerateBoundSourcesForAction" => (
            fp!(
                pfn::EnumerateBoundSourcesForAction,
                input::enumerate_bound_sources_for_action
            ),
            Core,
        ),
        "xrGetInputSourceLocalizedName" => (
            fp!(
                pfn::GetInputSourceLocalizedName,
                input::get_input_source_localized_name
            ),
            Core,
        ),
        "xrGetVulkanGraphicsRequirements2KHR" => (
            fp!(
                pfn::GetVulkanGraphicsRequirements2KHR,
                vulkan::get_vulkan_graphics_requirements2
            ),
            Vulkan2,
        ),
        "xrCreateVulkanInstanceKHR" => (
            fp!(pfn::CreateVulkanInstanceKHR, vulkan::create_vulkan_instance),
            Vulkan2,
        ),
        "xrGetVulkanGraphicsDevice2KHR" => (
            fp!(
                pfn::GetVulkanGraphicsDevice2KHR,
                vulkan::get_vulkan_graphics_device2
            ),
            Vulkan2,
        ),
        "xrCreateVulkanDeviceKHR" => (
            fp!(pfn::CreateVulkanDeviceKHR, vulkan::create_vulkan_device),
            Vulkan2,
        ),
        "xrConvertTimespecTimeToTimeKHR" => (
            fp!(
                pfn::ConvertTimespecTimeToTimeKHR,
                instance::convert_timespec_time_to_time
            ),
            Timespec,
        ),
        "xrConvertTimeToTimespecTimeKHR" => (
            fp!(
                pfn::ConvertTimeToTimespecTimeKHR,
                instance::convert_time_to_timespec_time
            ),
            Timespec,
        ),
        "xrCreateHandTrackerEXT" => (
            fp!(pfn::CreateHandTrackerEXT, hand::create_hand_tracker),
            Hands,
        ),
        "xrDestroyHandTrackerEXT" => (
            fp!(pfn::DestroyHandTrackerEXT, hand::destroy_hand_tracker),
            Hands,
        ),
        "xrLocateHandJointsEXT" => (
            fp!(pfn::LocateHandJointsEXT, hand::locate_hand_joints),
            Hands,
        ),
        _ => return None,
    };
    Some(e)
}

fn enabled(req: Req, ext: Exts) -> bool {
    match req {
        Req::Global | Req::Core => true,
        Req::Vulkan2 => ext.vulkan2,
        Req::Timespec => ext.timespec,
        Req::Hands => ext.hands,
    }
}

pub unsafe extern "system" fn get_instance_proc_addr(
    instance: xr::Instance,
    name: *const c_char,
    function: *mut Option<pfn::VoidFunction>,
) -> xr::Result {
    guard("xrGetInstanceProcAddr", || {
        let function = output(function, "function")?;
        // SAFETY: checked non-null; cleared first so that every failure leaves NULL.
        unsafe { *function = None };
        // SAFETY: the caller passes a NUL-terminated name.
        let name = unsafe { c_str(name, "name")? };
        let found = lookup(&name);
        if xr::Handle::into_raw(instance) == 0 {
            return match found {
                Some((f, Req::Global)) => {
                    // SAFETY: checked non-null.
                    unsafe { *function = Some(f) };
                    Ok(xr::Result::SUCCESS)
                }
                _ => bail!(
                    xr::Result::ERROR_HANDLE_INVALID,
                    "{name} cannot be looked up with a NULL instance"
                ),
            };
        }
        let ext = lock().instance(instance)?.ext;
        match found {
            Some((f, req)) if enabled(req, ext) => {
                // SAFETY: checked non-null.
                unsafe { *function = Some(f) };
                Ok(xr::Result::SUCCESS)
            }
            _ => Err(quiet(xr::Result::ERROR_FUNCTION_UNSUPPORTED)),
        }
    })
}
