//! Pure motion core: effectors, tracks, curves, recorder, key reduction, edits, transforms.
//! Must not touch: files, clocks, threads, GPU, windows, XR or HID types (glam + std only).
#![forbid(unsafe_code)]

pub mod camera;
pub mod cleanup;
pub mod cycle;
pub mod demo;
pub mod drag;
pub mod edit;
pub mod effector;
pub mod euler;
pub mod filter;
pub mod hand;
pub mod history;
pub mod humanoid;
pub mod ik;
pub mod keys;
pub mod layer;
pub mod material;
pub mod pchip;
pub mod pose;
pub mod recorder;
pub mod reduce;
pub mod retarget;
pub mod rig;
pub mod skeleton;
pub mod take;
pub mod track;
pub mod transform;
pub mod trig;

pub use effector::Effector;
pub use layer::{Layer, LayerMode};
pub use take::Take;
pub use track::{Key, Track, TrackCursor, TrackError, POSITION_BOUND};
