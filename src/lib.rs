//! airpuppet: performance-animation editor. The library holds every layer; the binary only calls `cli::main`.
//!
//! Layers, from pure to outer (dependencies point downwards only):
//! `core` (pure maths and motion) <- `io` (files) / `input` (devices) <- `editor` (document, history)
//! <- `gpu` (Vulkan) / `xr` (OpenXR) <- `app` (windows, loops) <- `cli` (commands, exit codes).

// Motion code indexes parallel arrays (keys, slopes, gaps) by design.
#![allow(clippy::needless_range_loop)]

pub mod app;
pub mod cli;
pub mod core;
pub mod editor;
pub mod gpu;
pub mod input;
pub mod io;
pub mod xr;
