//! What the caller asks of the renderer (validation, which device, multisampling, the cached
//! layers and panels), as plain values filled once at the edge (`app`, `cli`: from the
//! environment switches of `docs/rendering.md`). Must not read the environment or create
//! anything.

use super::instance::Validation;

/// Choices handed to every renderer the front ends make: the window, offscreen (`render`,
/// tests, benches), the OpenXR eyes and panel, and the VR mirror window.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RenderOptions {
    /// The Khronos validation layer (default: on when installed in debug builds, off in
    /// release builds).
    pub validation: Validation,
    /// Use only devices whose name contains this text (case-insensitive; empty: any device).
    pub device_filter: Option<String>,
    /// Samples per pixel wanted (1, 2 or 4; the most the device supports up to it). `None`:
    /// 4 on GPUs, 1 on CPU devices, where multisampling costs the most and paths are
    /// anti-aliased analytically anyway.
    pub msaa: Option<u32>,
    /// Frames may start from a cached layer of the grid and paths (same pixels; default on).
    pub layer_cache: bool,
    /// The UI pass may reuse unchanged panels of earlier frames (same pixels; default on).
    pub ui_cache: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            validation: Validation::default(),
            device_filter: None,
            msaa: None,
            layer_cache: true,
            ui_cache: true,
        }
    }
}
