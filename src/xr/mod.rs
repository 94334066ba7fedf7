//! OpenXR: session state machine, swapchains, frame loop; creates Vulkan through `gpu`.
//! Must not touch: editor documents directly (VR input becomes events for `app`), windows.
//! `view`, `grab` and `state` are pure (glam + std, no OpenXR types, no unsafe) so they are
//! tested without a runtime.

pub mod grab;
pub mod state;
pub mod view;

pub mod error;
pub mod input;
pub mod panel;
pub mod session;
pub mod system;

pub use error::{XrError, XrResult};
