//! The command table and xrGetInstanceProcAddr: every command's name, parameters,
//! implementing function and the extension it needs, the exported entry points and
//! argument structures made from the table, and the lookup by name. Every command other
//! than the loader negotiation is reached through here. It must not implement any command
//! but xrGetInstanceProcAddr.

use std::ffi::c_char;

use openxr_sys as xr;
use openxr_sys::pfn;
use openxr_sys::platform::{VkDevice, VkInstance, VkPhysicalDevice, VkResult};

use crate::instance::Exts;
use crate::state::lock;
use crate::util::{bail, c_str, output, quiet, Res};
use crate::{frame, hand, input, instance, session, space, swapchain, system, vulkan};
use args::GetInstanceProcAddr;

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

/// The command table. Each row names a command (without its `xr` prefix, which is also the
/// name of its `PFN_xr…` type), whether its function runs with the global state locked
/// (`lock`: it takes `&mut Runtime`) or takes the lock itself (`free`), the function, what
/// the command needs, and its parameters. For every row the macro defines the arguments as
/// a structure of that name (in `args`), the exported function the loader calls (in
/// `entry`, checked against the registry's `PFN_xr…` type), which runs the command under
/// the panic guard ([`crate::util::guard`]), and the row of `lookup`.
///
/// A command's function is an `unsafe fn` taking its arguments structure (`a`): it may
/// rely on what the specification asks of the application's pointers (NULL or valid).
macro_rules! commands {
    ($($lock:ident $command:ident => $f:path, $req:ident, ($($arg:ident: $ty:ty),* $(,)?);)*) => {
        /// The arguments of each command, as the application passed them (one field a
        /// parameter, named as in the table).
        pub mod args {
            use super::*;
            $(
                #[derive(Clone, Copy)]
                pub struct $command {
                    $(pub $arg: $ty,)*
                }
            )*
        }

        /// The functions the loader calls.
        pub mod entry {
            use super::*;
            $(
                #[allow(non_snake_case)]
                pub unsafe extern "system" fn $command($($arg: $ty),*) -> xr::Result {
                    let a = args::$command { $($arg),* };
                    run!($lock, concat!("xr", stringify!($command)), $f, a)
                }
            )*
        }

        fn lookup(name: &str) -> Option<(pfn::VoidFunction, Req)> {
            match name.strip_prefix("xr")? {
                $(stringify!($command) => Some((fp!(pfn::$command, entry::$command), Req::$req)),)*
                _ => None,
            }
        }
    };
}

/// Runs a command's function from its exported entry point.
macro_rules! run {
    (lock, $name:expr, $f:path, $args:expr) => {
        // SAFETY: the arguments are the application's, as the loader passed them.
        crate::util::locked($name, |rt| unsafe { $f(rt, $args) })
    };
    (free, $name:expr, $f:path, $args:expr) => {
        // SAFETY: the arguments are the application's, as the loader passed them.
        crate::util::guard($name, || unsafe { $f($args) })
    };
}

commands! {
    free GetInstanceProcAddr => crate::dispatch::get_instance_proc_addr, Core,
        (instance: xr::Instance, name: *const c_char, function: *mut Option<pfn::VoidFunction>);
    free EnumerateApiLayerProperties => instance::enumerate_api_layer_properties, Global,
        (capacity: u32, count_out: *mut u32, props: *mut xr::ApiLayerProperties);
    free EnumerateInstanceExtensionProperties => instance::extension_properties, Global,
        (layer_name: *const c_char, capacity: u32, count_out: *mut u32,
         props: *mut xr::ExtensionProperties);
    free CreateInstance => instance::create_instance, Global,
        (info: *const xr::InstanceCreateInfo, out: *mut xr::Instance);
    lock DestroyInstance => instance::destroy_instance, Core,
        (instance: xr::Instance);
    lock GetInstanceProperties => instance::get_instance_properties, Core,
        (instance: xr::Instance, props: *mut xr::InstanceProperties);
    lock PollEvent => instance::poll_event, Core,
        (instance: xr::Instance, data: *mut xr::EventDataBuffer);
    lock ResultToString => instance::result_to_string, Core,
        (instance: xr::Instance, value: xr::Result, buffer: *mut c_char);
    lock StructureTypeToString => instance::structure_type_to_string, Core,
        (instance: xr::Instance, value: xr::StructureType, buffer: *mut c_char);
    lock StringToPath => instance::string_to_path, Core,
        (instance: xr::Instance, s: *const c_char, out: *mut xr::Path);
    lock PathToString => instance::path_to_string, Core,
        (instance: xr::Instance, path: xr::Path, capacity: u32, count_out: *mut u32,
         buffer: *mut c_char);
    lock GetSystem => system::get_system, Core,
        (instance: xr::Instance, info: *const xr::SystemGetInfo, out: *mut xr::SystemId);
    lock GetSystemProperties => system::get_system_properties, Core,
        (instance: xr::Instance, system: xr::SystemId, props: *mut xr::SystemProperties);
    lock EnumerateViewConfigurations => system::view_configurations, Core,
        (instance: xr::Instance, system: xr::SystemId, capacity: u32, count_out: *mut u32,
         out: *mut xr::ViewConfigurationType);
    lock GetViewConfigurationProperties => system::view_properties, Core,
        (instance: xr::Instance, system: xr::SystemId, ty: xr::ViewConfigurationType,
         props: *mut xr::ViewConfigurationProperties);
    lock EnumerateViewConfigurationViews => system::configuration_views, Core,
        (instance: xr::Instance, system: xr::SystemId, ty: xr::ViewConfigurationType, capacity: u32,
         count_out: *mut u32, views: *mut xr::ViewConfigurationView);
    lock EnumerateEnvironmentBlendModes => system::blend_modes, Core,
        (instance: xr::Instance, system: xr::SystemId, ty: xr::ViewConfigurationType, capacity: u32,
         count_out: *mut u32, out: *mut xr::EnvironmentBlendMode);
    lock CreateSession => session::create_session, Core,
        (instance: xr::Instance, info: *const xr::SessionCreateInfo, out: *mut xr::Session);
    lock DestroySession => session::destroy_session, Core,
        (session: xr::Session);
    lock BeginSession => session::begin_session, Core,
        (session: xr::Session, info: *const xr::SessionBeginInfo);
    lock EndSession => session::end_session, Core,
        (session: xr::Session);
    lock RequestExitSession => session::request_exit_session, Core,
        (session: xr::Session);
    free WaitFrame => frame::wait_frame, Core,
        (session: xr::Session, info: *const xr::FrameWaitInfo, state: *mut xr::FrameState);
    lock BeginFrame => frame::begin_frame, Core,
        (session: xr::Session, info: *const xr::FrameBeginInfo);
    lock EndFrame => frame::end_frame, Core,
        (session: xr::Session, info: *const xr::FrameEndInfo);
    lock EnumerateReferenceSpaces => space::enumerate_reference_spaces, Core,
        (session: xr::Session, capacity: u32, count_out: *mut u32,
         out: *mut xr::ReferenceSpaceType);
    lock CreateReferenceSpace => space::create_reference_space, Core,
        (session: xr::Session, info: *const xr::ReferenceSpaceCreateInfo, out: *mut xr::Space);
    lock GetReferenceSpaceBoundsRect => space::reference_space_bounds, Core,
        (session: xr::Session, ty: xr::ReferenceSpaceType, bounds: *mut xr::Extent2Df);
    lock CreateActionSpace => space::create_action_space, Core,
        (session: xr::Session, info: *const xr::ActionSpaceCreateInfo, out: *mut xr::Space);
    lock LocateSpace => space::locate_space, Core,
        (space: xr::Space, base: xr::Space, time: xr::Time, location: *mut xr::SpaceLocation);
    lock LocateViews => space::locate_views, Core,
        (session: xr::Session, info: *const xr::ViewLocateInfo, state: *mut xr::ViewState,
         capacity: u32, count_out: *mut u32, views: *mut xr::View);
    lock DestroySpace => space::destroy_space, Core,
        (space: xr::Space);
    lock EnumerateSwapchainFormats => swapchain::enumerate_swapchain_formats, Core,
        (session: xr::Session, capacity: u32, count_out: *mut u32, formats: *mut i64);
    lock CreateSwapchain => swapchain::create_swapchain, Core,
        (session: xr::Session, info: *const xr::SwapchainCreateInfo, out: *mut xr::Swapchain);
    lock DestroySwapchain => swapchain::destroy_swapchain, Core,
        (swapchain: xr::Swapchain);
    lock EnumerateSwapchainImages => swapchain::enumerate_swapchain_images, Core,
        (swapchain: xr::Swapchain, capacity: u32, count_out: *mut u32,
         images: *mut xr::SwapchainImageBaseHeader);
    lock AcquireSwapchainImage => swapchain::acquire_swapchain_image, Core,
        (swapchain: xr::Swapchain, info: *const xr::SwapchainImageAcquireInfo, index: *mut u32);
    lock WaitSwapchainImage => swapchain::wait_swapchain_image, Core,
        (swapchain: xr::Swapchain, info: *const xr::SwapchainImageWaitInfo);
    lock ReleaseSwapchainImage => swapchain::release_swapchain_image, Core,
        (swapchain: xr::Swapchain, info: *const xr::SwapchainImageReleaseInfo);
    lock CreateActionSet => input::actions::create_action_set, Core,
        (instance: xr::Instance, info: *const xr::ActionSetCreateInfo, out: *mut xr::ActionSet);
    lock DestroyActionSet => input::actions::destroy_action_set, Core,
        (set: xr::ActionSet);
    lock CreateAction => input::actions::create_action, Core,
        (set: xr::ActionSet, info: *const xr::ActionCreateInfo, out: *mut xr::Action);
    lock DestroyAction => input::actions::destroy_action, Core,
        (action: xr::Action);
    lock SuggestInteractionProfileBindings => input::bindings::suggest_bindings, Core,
        (instance: xr::Instance, info: *const xr::InteractionProfileSuggestedBinding);
    lock AttachSessionActionSets => input::bindings::attach_session_action_sets, Core,
        (session: xr::Session, info: *const xr::SessionActionSetsAttachInfo);
    lock GetCurrentInteractionProfile => input::bindings::current_profile, Core,
        (session: xr::Session, top: xr::Path, out: *mut xr::InteractionProfileState);
    lock SyncActions => input::sync::sync_actions, Core,
        (session: xr::Session, info: *const xr::ActionsSyncInfo);
    lock GetActionStateBoolean => input::sync::get_action_state, Core,
        (session: xr::Session, info: *const xr::ActionStateGetInfo,
         state: *mut xr::ActionStateBoolean);
    lock GetActionStateFloat => input::sync::get_action_state, Core,
        (session: xr::Session, info: *const xr::ActionStateGetInfo,
         state: *mut xr::ActionStateFloat);
    lock GetActionStateVector2f => input::sync::get_action_state, Core,
        (session: xr::Session, info: *const xr::ActionStateGetInfo,
         state: *mut xr::ActionStateVector2f);
    lock GetActionStatePose => input::sync::get_action_state, Core,
        (session: xr::Session, info: *const xr::ActionStateGetInfo,
         state: *mut xr::ActionStatePose);
    lock ApplyHapticFeedback => input::sync::apply_haptic_feedback, Core,
        (session: xr::Session, info: *const xr::HapticActionInfo,
         feedback: *const xr::HapticBaseHeader);
    lock StopHapticFeedback => input::sync::stop_haptic_feedback, Core,
        (session: xr::Session, info: *const xr::HapticActionInfo);
    lock EnumerateBoundSourcesForAction => input::bindings::bound_sources, Core,
        (session: xr::Session, info: *const xr::BoundSourcesForActionEnumerateInfo, capacity: u32,
         count_out: *mut u32, sources: *mut xr::Path);
    lock GetInputSourceLocalizedName => input::bindings::source_localized_name, Core,
        (session: xr::Session, info: *const xr::InputSourceLocalizedNameGetInfo, capacity: u32,
         count_out: *mut u32, buffer: *mut c_char);
    lock GetVulkanGraphicsRequirements2KHR => vulkan::graphics_requirements, Vulkan2,
        (instance: xr::Instance, system: xr::SystemId, req: *mut xr::GraphicsRequirementsVulkanKHR);
    lock CreateVulkanInstanceKHR => vulkan::create_vulkan_instance, Vulkan2,
        (instance: xr::Instance, info: *const xr::VulkanInstanceCreateInfoKHR, out: *mut VkInstance,
         vk_result: *mut VkResult);
    lock GetVulkanGraphicsDevice2KHR => vulkan::get_vulkan_graphics_device2, Vulkan2,
        (instance: xr::Instance, info: *const xr::VulkanGraphicsDeviceGetInfoKHR,
         out: *mut VkPhysicalDevice);
    lock CreateVulkanDeviceKHR => vulkan::create_vulkan_device, Vulkan2,
        (instance: xr::Instance, info: *const xr::VulkanDeviceCreateInfoKHR, out: *mut VkDevice,
         vk_result: *mut VkResult);
    lock ConvertTimespecTimeToTimeKHR => instance::timespec_to_time, Timespec,
        (instance: xr::Instance, ts: *const libc::timespec, out: *mut xr::Time);
    lock ConvertTimeToTimespecTimeKHR => instance::time_to_timespec, Timespec,
        (instance: xr::Instance, time: xr::Time, out: *mut libc::timespec);
    lock CreateHandTrackerEXT => hand::create_hand_tracker, Hands,
        (session: xr::Session, info: *const xr::HandTrackerCreateInfoEXT,
         out: *mut xr::HandTrackerEXT);
    lock DestroyHandTrackerEXT => hand::destroy_hand_tracker, Hands,
        (tracker: xr::HandTrackerEXT);
    lock LocateHandJointsEXT => hand::locate_hand_joints, Hands,
        (tracker: xr::HandTrackerEXT, info: *const xr::HandJointsLocateInfoEXT,
         locations: *mut xr::HandJointLocationsEXT);
}

fn enabled(req: Req, ext: Exts) -> bool {
    match req {
        Req::Global | Req::Core => true,
        Req::Vulkan2 => ext.vulkan2,
        Req::Timespec => ext.timespec,
        Req::Hands => ext.hands,
    }
}

/// xrGetInstanceProcAddr.
pub unsafe fn get_instance_proc_addr(a: GetInstanceProcAddr) -> Res {
    let function = output(a.function, "function")?;
    // SAFETY: checked non-null; cleared first so that every failure leaves NULL.
    unsafe { *function = None };
    // SAFETY: the caller passes a NUL-terminated name.
    let name = unsafe { c_str(a.name, "name")? };
    let found = lookup(&name);
    if xr::Handle::into_raw(a.instance) == 0 {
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
    let ext = lock().instance(a.instance)?.ext;
    match found {
        Some((f, req)) if enabled(req, ext) => {
            // SAFETY: checked non-null.
            unsafe { *function = Some(f) };
            Ok(xr::Result::SUCCESS)
        }
        _ => Err(quiet(xr::Result::ERROR_FUNCTION_UNSUPPORTED)),
    }
}
