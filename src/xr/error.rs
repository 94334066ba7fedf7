//! The VR session's error type: what is missing (loader, runtime, headset, extension) or which
//! OpenXR / Vulkan call failed. Owns no state.

use crate::gpu::GpuError;

#[derive(Debug, thiserror::Error)]
pub enum XrError {
    /// `libopenxr_loader.so.1` could not be opened.
    #[error("no OpenXR loader could be loaded ({0}); install one (Debian: `apt-get install libopenxr-loader1`) and an OpenXR runtime such as Monado or SteamVR")]
    NoLoader(String),
    /// The loader works but no runtime answers.
    #[error("no OpenXR runtime is installed or active (the loader: {0}); install one such as Monado or SteamVR and make it the active runtime")]
    NoRuntime(String),
    /// The runtime is there but no headset is connected.
    #[error("the OpenXR runtime {runtime} reports no headset ({result}); connect one and start the runtime's service")]
    NoHeadset { runtime: String, result: String },
    /// The runtime lacks what the session needs (an extension, Vulkan 1.3, a stereo view).
    #[error("the OpenXR runtime {runtime} cannot run this session: {what}")]
    Unsupported { runtime: String, what: String },
    /// An OpenXR call failed.
    #[error("{what}: {result}")]
    Call { what: String, result: String },
    /// The session was lost (headset unplugged, runtime restarted).
    #[error("the OpenXR session was lost ({0})")]
    Lost(String),
    #[error(transparent)]
    Gpu(#[from] GpuError),
}

impl XrError {
    /// `result.map_err(XrError::call("xrCreateSession"))`.
    pub fn call(what: impl Into<String>) -> impl FnOnce(openxr::sys::Result) -> XrError {
        let what = what.into();
        move |r| {
            if r == openxr::sys::Result::ERROR_SESSION_LOST
                || r == openxr::sys::Result::ERROR_INSTANCE_LOST
            {
                XrError::Lost(format!("{what}: {r}"))
            } else {
                XrError::Call {
                    what,
                    result: format!("{r:?}"),
                }
            }
        }
    }

    /// No loader, runtime or headset: the "nothing to run on" cases (exit code 1, one line).
    pub fn is_missing(&self) -> bool {
        matches!(
            self,
            XrError::NoLoader(_) | XrError::NoRuntime(_) | XrError::NoHeadset { .. }
        )
    }
}

pub type XrResult<T> = Result<T, XrError>;
