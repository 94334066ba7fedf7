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

/// The command table: each row names a command (without its `xr` prefix, which is also
/// the name of its `PFN_xr…` type), the function that implements it and what it needs.
macro_rules! commands {
    ($($command:ident => $f:path, $req:ident;)*) => {
        fn lookup(name: &str) -> Option<(pfn::VoidFunction, Req)> {
            match name.strip_prefix("xr")? {
                $(stringify!($command) => Some((fp!(pfn::$command, $f), Req::$req)),)*
                _ => None,
            }
        }
    };
}

commands! {
    GetInstanceProcAddr => self::get_instance_proc_addr, Core;
    EnumerateApiLayerProperties => instance::enumerate_api_layer_properties, Global;
    EnumerateInstanceExtensionProperties => instance::enumerate_instance_extension_properties, Global;
    CreateInstance => instance::create_instance, Global;
    DestroyInstance => instance::destroy_instance, Core;
    GetInstanceProperties => instance::get_instance_properties, Core;
    PollEvent => instance::poll_event, Core;
    ResultToString => instance::result_to_string, Core;
    StructureTypeToString => instance::structure_type_to_string, Core;
    StringToPath => instance::string_to_path, Core;
    PathToString => instance::path_to_string, Core;
    GetSystem => system::get_system, Core;
    GetSystemProperties => system::get_system_properties, Core;
    EnumerateViewConfigurations => system::enumerate_view_configurations, Core;
    GetViewConfigurationProperties => system::get_view_configuration_properties, Core;
    EnumerateViewConfigurationViews => system::enumerate_view_configuration_views, Core;
    EnumerateEnvironmentBlendModes => system::enumerate_environment_blend_modes, Core;
    CreateSession => session::create_session, Core;
    DestroySession => session::destroy_session, Core;
    BeginSession => session::begin_session, Core;
    EndSession => session::end_session, Core;
    RequestExitSession => session::request_exit_session, Core;
    WaitFrame => frame::wait_frame, Core;
    BeginFrame => frame::begin_frame, Core;
    EndFrame => frame::end_frame, Core;
    EnumerateReferenceSpaces => space::enumerate_reference_spaces, Core;
    CreateReferenceSpace => space::create_reference_space, Core;
    GetReferenceSpaceBoundsRect => space::get_reference_space_bounds_rect, Core;
    CreateActionSpace => space::create_action_space, Core;
    LocateSpace => space::locate_space, Core;
    LocateViews => space::locate_views, Core;
    DestroySpace => space::destroy_space, Core;
    EnumerateSwapchainFormats => swapchain::enumerate_swapchain_formats, Core;
    CreateSwapchain => swapchain::create_swapchain, Core;
    DestroySwapchain => swapchain::destroy_swapchain, Core;
    EnumerateSwapchainImages => swapchain::enumerate_swapchain_images, Core;
    AcquireSwapchainImage => swapchain::acquire_swapchain_image, Core;
    WaitSwapchainImage => swapchain::wait_swapchain_image, Core;
    ReleaseSwapchainImage => swapchain::release_swapchain_image, Core;
    CreateActionSet => input::actions::create_action_set, Core;
    DestroyActionSet => input::actions::destroy_action_set, Core;
    CreateAction => input::actions::create_action, Core;
    DestroyAction => input::actions::destroy_action, Core;
    SuggestInteractionProfileBindings => input::bindings::suggest_interaction_profile_bindings, Core;
    AttachSessionActionSets => input::bindings::attach_session_action_sets, Core;
    GetCurrentInteractionProfile => input::bindings::get_current_interaction_profile, Core;
    SyncActions => input::sync::sync_actions, Core;
    GetActionStateBoolean => input::sync::get_action_state_boolean, Core;
    GetActionStateFloat => input::sync::get_action_state_float, Core;
    GetActionStateVector2f => input::sync::get_action_state_vector2f, Core;
    GetActionStatePose => input::sync::get_action_state_pose, Core;
    ApplyHapticFeedback => input::sync::apply_haptic_feedback, Core;
    StopHapticFeedback => input::sync::stop_haptic_feedback, Core;
    EnumerateBoundSourcesForAction => input::bindings::enumerate_bound_sources_for_action, Core;
    GetInputSourceLocalizedName => input::bindings::get_input_source_localized_name, Core;
    GetVulkanGraphicsRequirements2KHR => vulkan::get_vulkan_graphics_requirements2, Vulkan2;
    CreateVulkanInstanceKHR => vulkan::create_vulkan_instance, Vulkan2;
    GetVulkanGraphicsDevice2KHR => vulkan::get_vulkan_graphics_device2, Vulkan2;
    CreateVulkanDeviceKHR => vulkan::create_vulkan_device, Vulkan2;
    ConvertTimespecTimeToTimeKHR => instance::convert_timespec_time_to_time, Timespec;
    ConvertTimeToTimespecTimeKHR => instance::convert_time_to_timespec_time, Timespec;
    CreateHandTrackerEXT => hand::create_hand_tracker, Hands;
    DestroyHandTrackerEXT => hand::destroy_hand_tracker, Hands;
    LocateHandJointsEXT => hand::locate_hand_joints, Hands;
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
