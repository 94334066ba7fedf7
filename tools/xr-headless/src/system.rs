//! The one system the runtime offers (a head-mounted display with two views): xrGetSystem,
//! system properties, view configurations and environment blend modes. It must not create
//! or change sessions.

use openxr_sys as xr;

use crate::config::MAX_IMAGE_SIZE;
use crate::instance::Instance;
use crate::state::Runtime;
use crate::util::{
    bail, find_in_out_chain, locked, output, quiet, two_call, two_call_typed, typed_input,
    typed_output, write_fixed, Res,
};

pub const SYSTEM_ID: u64 = 1;
pub const MAX_LAYERS: u32 = 16;
pub const SYSTEM_NAME: &str = "airpuppet headless HMD";

/// Checks a system id was obtained from xrGetSystem on this instance.
pub fn check_system(inst: &Instance, id: xr::SystemId) -> Res<()> {
    if id.into_raw() != SYSTEM_ID || !inst.system_fetched {
        bail!(
            xr::Result::ERROR_SYSTEM_INVALID,
            "systemId {} was not returned by xrGetSystem",
            id.into_raw()
        );
    }
    Ok(())
}

/// Checks the view configuration is the one supported (PRIMARY_STEREO).
pub fn check_view_config(ty: xr::ViewConfigurationType) -> Res<()> {
    if ty == xr::ViewConfigurationType::PRIMARY_STEREO {
        return Ok(());
    }
    if ty == xr::ViewConfigurationType::PRIMARY_MONO || ty.into_raw() >= 1000000000 {
        bail!(
            xr::Result::ERROR_VIEW_CONFIGURATION_TYPE_UNSUPPORTED,
            "view configuration {ty:?} is not supported (only PRIMARY_STEREO)"
        );
    }
    bail!(
        xr::Result::ERROR_VALIDATION_FAILURE,
        "{} is not a valid XrViewConfigurationType",
        ty.into_raw()
    )
}

pub unsafe extern "system" fn get_system(
    instance: xr::Instance,
    info: *const xr::SystemGetInfo,
    out: *mut xr::SystemId,
) -> xr::Result {
    locked("xrGetSystem", |rt| {
        let inst = rt.instance(instance)?;
        // SAFETY: application-provided input structure.
        let info = unsafe { typed_input(info, "getInfo")? };
        let out = output(out, "systemId")?;
        match info.form_factor {
            xr::FormFactor::HEAD_MOUNTED_DISPLAY => {}
            xr::FormFactor::HANDHELD_DISPLAY => {
                return Err(quiet(xr::Result::ERROR_FORM_FACTOR_UNSUPPORTED))
            }
            f => bail!(
                xr::Result::ERROR_VALIDATION_FAILURE,
                "{} is not a valid XrFormFactor",
                f.into_raw()
            ),
        }
        if inst.cfg.no_hmd {
            return Err(quiet(xr::Result::ERROR_FORM_FACTOR_UNAVAILABLE));
        }
        inst.system_fetched = true;
        // SAFETY: checked non-null.
        unsafe { *out = xr::SystemId::from_raw(SYSTEM_ID) };
        Ok(xr::Result::SUCCESS)
    })
}

pub unsafe extern "system" fn get_system_properties(
    instance: xr::Instance,
    system: xr::SystemId,
    props: *mut xr::SystemProperties,
) -> xr::Result {
    locked("xrGetSystemProperties", |rt| {
        let inst = rt.instance(instance)?;
        check_system(inst, system)?;
        // SAFETY: the application's structure.
        let p = unsafe { typed_output(props, "properties")? };
        p.system_id = system;
        p.vendor_id = 0;
        write_fixed(&mut p.system_name, SYSTEM_NAME);
        p.graphics_properties = xr::SystemGraphicsProperties {
            max_swapchain_image_height: MAX_IMAGE_SIZE,
            max_swapchain_image_width: MAX_IMAGE_SIZE,
            max_layer_count: MAX_LAYERS,
        };
        p.tracking_properties = xr::SystemTrackingProperties {
            orientation_tracking: xr::TRUE,
            position_tracking: xr::TRUE,
        };
        if inst.ext.hands {
            // SAFETY: walking the application's output chain.
            let ht = unsafe {
                find_in_out_chain(
                    p.next,
                    xr::StructureType::SYSTEM_HAND_TRACKING_PROPERTIES_EXT,
                )
            };
            // SAFETY: the chained structure has this type, as its `type` says.
            if let Some(ht) = unsafe { (ht as *mut xr::SystemHandTrackingPropertiesEXT).as_mut() } {
                ht.supports_hand_tracking = xr::TRUE;
            }
        }
        Ok(xr::Result::SUCCESS)
    })
}

/// The instance and system of a view configuration query, and the configuration.
fn check_view_query(
    rt: &mut Runtime,
    instance: xr::Instance,
    system: xr::SystemId,
    ty: xr::ViewConfigurationType,
) -> Res<&mut Instance> {
    let inst = rt.instance(instance)?;
    check_system(inst, system)?;
    check_view_config(ty)?;
    Ok(inst)
}

pub unsafe extern "system" fn enumerate_view_configurations(
    instance: xr::Instance,
    system: xr::SystemId,
    capacity: u32,
    count_out: *mut u32,
    out: *mut xr::ViewConfigurationType,
) -> xr::Result {
    locked("xrEnumerateViewConfigurations", |rt| {
        check_system(rt.instance(instance)?, system)?;
        let types = [xr::ViewConfigurationType::PRIMARY_STEREO];
        // SAFETY: the helper checks pointers and capacity.
        unsafe { two_call(&types, capacity, count_out, out, "viewConfigurationTypes") }
    })
}

pub unsafe extern "system" fn get_view_configuration_properties(
    instance: xr::Instance,
    system: xr::SystemId,
    ty: xr::ViewConfigurationType,
    props: *mut xr::ViewConfigurationProperties,
) -> xr::Result {
    locked("xrGetViewConfigurationProperties", |rt| {
        check_view_query(rt, instance, system, ty)?;
        // SAFETY: the application's structure.
        let p = unsafe { typed_output(props, "configurationProperties")? };
        p.view_configuration_type = ty;
        p.fov_mutable = xr::TRUE;
        Ok(xr::Result::SUCCESS)
    })
}

pub unsafe extern "system" fn enumerate_view_configuration_views(
    instance: xr::Instance,
    system: xr::SystemId,
    ty: xr::ViewConfigurationType,
    capacity: u32,
    count_out: *mut u32,
    views: *mut xr::ViewConfigurationView,
) -> xr::Result {
    locked("xrEnumerateViewConfigurationViews", |rt| {
        let cfg = &check_view_query(rt, instance, system, ty)?.cfg;
        // SAFETY: the helper checks pointers and capacity.
        unsafe {
            two_call_typed(2, capacity, count_out, views, "views", |_, v| {
                v.recommended_image_rect_width = cfg.width;
                v.recommended_image_rect_height = cfg.height;
                v.max_image_rect_width = MAX_IMAGE_SIZE;
                v.max_image_rect_height = MAX_IMAGE_SIZE;
                v.recommended_swapchain_sample_count = 1;
                v.max_swapchain_sample_count = 1;
            })
        }
    })
}

pub unsafe extern "system" fn enumerate_environment_blend_modes(
    instance: xr::Instance,
    system: xr::SystemId,
    ty: xr::ViewConfigurationType,
    capacity: u32,
    count_out: *mut u32,
    out: *mut xr::EnvironmentBlendMode,
) -> xr::Result {
    locked("xrEnumerateEnvironmentBlendModes", |rt| {
        check_view_query(rt, instance, system, ty)?;
        let modes = [xr::EnvironmentBlendMode::OPAQUE];
        // SAFETY: the helper checks pointers and capacity.
        unsafe { two_call(&modes, capacity, count_out, out, "environmentBlendModes") }
    })
}
