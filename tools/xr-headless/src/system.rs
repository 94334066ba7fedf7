//! The one system the runtime offers (a head-mounted display with two views): xrGetSystem,
//! system properties, view configurations and environment blend modes. It must not create
//! or change sessions.

use openxr_sys as xr;

use crate::config::MAX_IMAGE_SIZE;
use crate::dispatch::args::{
    EnumerateEnvironmentBlendModes, EnumerateViewConfigurationViews, EnumerateViewConfigurations,
    GetSystem, GetSystemProperties, GetViewConfigurationProperties,
};
use crate::instance::Instance;
use crate::state::Runtime;
use crate::util::{
    bail, check_enum, find_in_out_chain, output, quiet, two_call, two_call_typed, typed_input,
    typed_output, write_fixed, Res,
};

pub const SYSTEM_ID: u64 = 1;
pub const MAX_LAYERS: u32 = 16;
pub const SYSTEM_NAME: &str = "airpuppet headless HMD";
/// The one view configuration.
const STEREO: xr::ViewConfigurationType = xr::ViewConfigurationType::PRIMARY_STEREO;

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
    let stereo = ty == STEREO;
    let known = ty == xr::ViewConfigurationType::PRIMARY_MONO || ty.into_raw() >= 1_000_000_000;
    let unsupported = (
        xr::Result::ERROR_VIEW_CONFIGURATION_TYPE_UNSUPPORTED,
        format!("view configuration {ty:?} is not supported (only PRIMARY_STEREO)"),
    );
    let name = "XrViewConfigurationType";
    check_enum(ty.into_raw(), (stereo, known), unsupported, name)
}

/// xrGetSystem.
pub unsafe fn get_system(rt: &mut Runtime, a: GetSystem) -> Res {
    let inst = rt.instance(a.instance)?;
    // SAFETY: application-provided input structure.
    let info = unsafe { typed_input(a.info, "getInfo")? };
    let out = output(a.out, "systemId")?;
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
}

/// xrGetSystemProperties.
pub unsafe fn get_system_properties(rt: &mut Runtime, a: GetSystemProperties) -> Res {
    let inst = rt.instance(a.instance)?;
    check_system(inst, a.system)?;
    // SAFETY: the application's structure.
    let p = unsafe { typed_output(a.props, "properties")? };
    p.system_id = a.system;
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

/// xrEnumerateViewConfigurations.
pub unsafe fn view_configurations(rt: &mut Runtime, a: EnumerateViewConfigurations) -> Res {
    check_system(rt.instance(a.instance)?, a.system)?;
    let (out, what) = (a.out, "viewConfigurationTypes");
    // SAFETY: the helper checks pointers and capacity.
    unsafe { two_call(&[STEREO], a.capacity, a.count_out, out, what) }
}

/// xrGetViewConfigurationProperties.
pub unsafe fn view_properties(rt: &mut Runtime, a: GetViewConfigurationProperties) -> Res {
    check_view_query(rt, a.instance, a.system, a.ty)?;
    // SAFETY: the application's structure.
    let p = unsafe { typed_output(a.props, "configurationProperties")? };
    p.view_configuration_type = a.ty;
    p.fov_mutable = xr::TRUE;
    Ok(xr::Result::SUCCESS)
}

/// xrEnumerateViewConfigurationViews.
pub unsafe fn configuration_views(rt: &mut Runtime, a: EnumerateViewConfigurationViews) -> Res {
    let cfg = &check_view_query(rt, a.instance, a.system, a.ty)?.cfg;
    // SAFETY: the helper checks pointers and capacity.
    unsafe {
        two_call_typed(2, a.capacity, a.count_out, a.views, "views", |_, v| {
            v.recommended_image_rect_width = cfg.width;
            v.recommended_image_rect_height = cfg.height;
            v.max_image_rect_width = MAX_IMAGE_SIZE;
            v.max_image_rect_height = MAX_IMAGE_SIZE;
            v.recommended_swapchain_sample_count = 1;
            v.max_swapchain_sample_count = 1;
        })
    }
}

/// xrEnumerateEnvironmentBlendModes.
pub unsafe fn blend_modes(rt: &mut Runtime, a: EnumerateEnvironmentBlendModes) -> Res {
    check_view_query(rt, a.instance, a.system, a.ty)?;
    let opaque = xr::EnvironmentBlendMode::OPAQUE;
    // SAFETY: the helper checks pointers and capacity.
    unsafe {
        two_call(
            &[opaque],
            a.capacity,
            a.count_out,
            a.out,
            "environmentBlendModes",
        )
    }
}
