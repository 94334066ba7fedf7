//! Files: take files, plain-text logs, captures, glTF/BVH import and export -> core types.
//! Must not touch: GPU, windows, input devices.

pub mod atomic;
pub mod bone_map;
pub mod bvh;
pub mod gltf_bin;
pub mod gltf_export;
pub mod gltf_import;
pub mod gltf_material;
mod gltf_mesh;
pub mod gltf_rig;
pub mod gltf_rig_write;
pub mod humanoid_gen;
pub mod journal;
pub mod log;
pub mod take_file;
