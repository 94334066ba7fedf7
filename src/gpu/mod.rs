//! Vulkan renderer through `ash`: instance, device, memory, targets, pipelines, meshes, lines.
//! Takes plain scene data ([`scene`]) and raw-window-handle types; must never import the editor,
//! `winit::window::Window` or any input/XR type.
//!
//! One file per Vulkan concept; every object is an RAII wrapper that keeps its parent alive
//! (an `Arc` of the [`device::Device`] or [`instance::Instance`]) and is destroyed after the
//! device is idle, in reverse order of creation.

pub mod buffer;
pub mod command;
pub mod cover;
pub mod device;
pub mod error;
pub mod external;
pub mod frame;
pub mod frames;
pub mod image;
pub mod instance;
pub mod lod;
pub mod offscreen;
pub mod options;
pub mod physical;
pub mod pipeline;
pub mod renderer;
pub mod scene;
pub mod shader;
pub mod stand_in;
pub mod surface;
pub mod swapchain;
pub mod take_scene;
pub mod texture;
pub mod ui;
pub mod window;

pub use error::GpuError;
pub use instance::Validation;
pub use offscreen::{Offscreen, RgbaImage};
pub use options::RenderOptions;
pub use renderer::{MaterialId, MeshData, Renderer};
pub use scene::{
    EffectorCube, EffectorState, EyeView, FrameInput, HandCursor, MeshId, Trajectories,
    TrajectoryView,
};
