//! Shader modules from the SPIR-V that `build.rs` compiled from `shaders/` with naga. Must not
//! compile shaders at run time.

use std::io::Cursor;
use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::error::{vk_err, GpuError, GpuResult};

macro_rules! spirv {
    ($name:literal) => {
        include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv"))
    };
}

pub const MESH_VERT: &[u8] = spirv!("mesh.vert");
pub const MESH_FRAG: &[u8] = spirv!("mesh.frag");
/// `mesh.frag` with alpha testing (MASK materials).
pub const MESH_MASKED_FRAG: &[u8] = spirv!("mesh.frag.MASKED");
pub const GRID_VERT: &[u8] = spirv!("grid.vert");
pub const GRID_FRAG: &[u8] = spirv!("grid.frag");
pub const LINE_VERT: &[u8] = spirv!("line.vert");
pub const LINE_FRAG: &[u8] = spirv!("line.frag");
pub const PATH_VERT: &[u8] = spirv!("path.vert");
pub const PATH_FRAG: &[u8] = spirv!("path.frag");
pub const COMPOSITE_VERT: &[u8] = spirv!("composite.vert");
pub const COMPOSITE_FRAG: &[u8] = spirv!("composite.frag");

pub struct ShaderModule {
    device: Arc<Device>,
    pub(crate) raw: vk::ShaderModule,
}

impl ShaderModule {
    pub fn new(device: &Arc<Device>, spirv: &[u8], name: &str) -> GpuResult<ShaderModule> {
        let words = ash::util::read_spv(&mut Cursor::new(spirv))
            .map_err(|e| GpuError::Invalid(format!("shader {name}: bad SPIR-V: {e}")))?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: valid SPIR-V words produced and validated by naga at build time.
        let raw = unsafe { device.raw.create_shader_module(&info, None) }
            .map_err(vk_err(format!("vkCreateShaderModule ({name})")))?;
        Ok(ShaderModule {
            device: device.clone(),
            raw,
        })
    }
}

impl Drop for ShaderModule {
    fn drop(&mut self) {
        // SAFETY: modules are only needed while pipelines are created.
        unsafe { self.device.raw.destroy_shader_module(self.raw, None) };
    }
}
