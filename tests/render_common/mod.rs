//! What the offscreen rendering tests share: a headless renderer on whatever Vulkan device
//! exists (lavapipe without a GPU) with the environment's switches, validation required.

use airpuppet::gpu::offscreen::Headless;
use airpuppet::gpu::{RenderOptions, Validation};

/// A `w` x `h` headless renderer with the renderer's switches of the environment
/// (`AIRPUPPET_GPU`, `AIRPUPPET_MSAA`, …, as the binary reads them) and validation required.
pub fn headless(w: u32, h: u32) -> Headless {
    let opts = RenderOptions {
        validation: Validation::Required,
        ..airpuppet::app::switches::render_options()
    };
    match Headless::new(&opts, w, h) {
        Ok(h) => h,
        Err(e) => panic!("no Vulkan device for the rendering tests: {e}"),
    }
}
