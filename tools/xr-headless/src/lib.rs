//! airpuppet's headless OpenXR runtime: the crate root, holding only the loader negotiation
//! entry point (`xrNegotiateLoaderRuntimeInterface`) and the module map. It must not hold
//! runtime state or implement OpenXR commands; every command is reached through
//! `xrGetInstanceProcAddr` (see `dispatch`).
//!
//! The library is built as a `cdylib` for the OpenXR loader (named by an
//! `XR_RUNTIME_JSON` manifest) and as an `rlib` so tests can find the library
//! ([`library_beside_current_exe`]), write the manifest ([`write_manifest`]) and name the
//! environment variables ([`env`]).

mod config;
mod dispatch;
mod dump;
mod frame;
mod hand;
mod input;
mod instance;
mod motion;
mod profiles;
mod session;
mod space;
mod state;
mod swapchain;
mod system;
mod util;
mod vulkan;

use openxr_sys as xr;

/// The environment variables that configure the runtime.
pub mod env {
    pub use crate::config::{
        ENV_DUMP as DUMP, ENV_EXIT_AFTER as EXIT_AFTER_FRAMES, ENV_HANDS as HANDS,
        ENV_LOSE_AFTER as LOSE_AFTER_FRAMES, ENV_MOTION as MOTION, ENV_NOISE_MM as HAND_NOISE_MM,
        ENV_NO_HMD as NO_HMD, ENV_PROFILE as PROFILE, ENV_RATE as RATE, ENV_SIZE as SIZE,
    };
}

/// The name the runtime reports in XrInstanceProperties.
pub const RUNTIME_NAME: &str = instance::RUNTIME_NAME;

/// File name of the runtime library cargo builds (`target/<profile>/` for this package,
/// `target/<profile>/deps/` when it is a dependency of the crate under test).
pub const LIBRARY_FILE: &str = "libairpuppet_xr_headless.so";

/// The runtime library built beside the running executable: a test binary in
/// `target/<profile>/deps/` finds it there or one level up.
pub fn library_beside_current_exe() -> Option<std::path::PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let dir = exe.parent()?;
    let found = [Some(dir), dir.parent()]
        .into_iter()
        .flatten()
        .map(|d| d.join(LIBRARY_FILE))
        .find(|p| p.is_file());
    found
}

/// Writes the loader manifest for `library` to `dir/airpuppet_xr_headless.json` and returns
/// its path, the value for `XR_RUNTIME_JSON`.
pub fn write_manifest(
    dir: &std::path::Path,
    library: &std::path::Path,
) -> std::io::Result<std::path::PathBuf> {
    let path = dir.join("airpuppet_xr_headless.json");
    std::fs::write(&path, manifest_json(library))?;
    Ok(path)
}

/// The loader manifest that points `XR_RUNTIME_JSON` at the library at `library_path`.
pub fn manifest_json(library_path: &std::path::Path) -> String {
    serde_json::json!({
        "file_format_version": "1.0.0",
        "runtime": {
            "name": RUNTIME_NAME,
            "library_path": library_path.to_string_lossy(),
        }
    })
    .to_string()
}

/// The loader's entry into the runtime (OpenXR loader runtime interface, version 1).
///
/// # Safety
/// Called by the OpenXR loader with valid `loaderInfo` and `runtimeRequest` structures.
#[no_mangle]
pub unsafe extern "system" fn xrNegotiateLoaderRuntimeInterface(
    loader_info: *const xr::NegotiateLoaderInfo,
    request: *mut xr::NegotiateRuntimeRequest,
) -> xr::Result {
    util::guard("xrNegotiateLoaderRuntimeInterface", || {
        // SAFETY: the loader passes valid structures (checked for null here).
        let (info, req) = match unsafe { (loader_info.as_ref(), request.as_mut()) } {
            (Some(i), Some(r)) => (i, r),
            _ => return Err(util::quiet(xr::Result::ERROR_INITIALIZATION_FAILED)),
        };
        let info_ok = info.struct_type == xr::NegotiateLoaderInfo::TYPE
            && info.struct_version == xr::NegotiateLoaderInfo::VERSION
            && info.struct_size == std::mem::size_of::<xr::NegotiateLoaderInfo>();
        let req_ok = req.struct_type == xr::NegotiateRuntimeRequest::TYPE
            && req.struct_version == xr::NegotiateRuntimeRequest::VERSION
            && req.struct_size == std::mem::size_of::<xr::NegotiateRuntimeRequest>();
        if !info_ok || !req_ok {
            return Err(util::quiet(xr::Result::ERROR_INITIALIZATION_FAILED));
        }
        let iface = xr::CURRENT_LOADER_RUNTIME_VERSION as u32;
        if info.min_interface_version > iface || info.max_interface_version < iface {
            return Err(util::quiet(xr::Result::ERROR_INITIALIZATION_FAILED));
        }
        let ours = instance::API_VERSION;
        let (min, max) = (info.min_api_version, info.max_api_version);
        let major_minor = |v: xr::Version| (v.major(), v.minor());
        if major_minor(min) > major_minor(ours) || major_minor(max) < major_minor(ours) {
            return Err(util::quiet(xr::Result::ERROR_INITIALIZATION_FAILED));
        }
        req.runtime_interface_version = iface;
        req.runtime_api_version =
            if major_minor(max) == major_minor(ours) && max.patch() < ours.patch() {
                max
            } else {
                ours
            };
        req.get_instance_proc_addr = Some(dispatch::entry::GetInstanceProcAddr);
        Ok(xr::Result::SUCCESS)
    })
}
