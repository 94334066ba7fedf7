//! The descriptor set layout, pipeline layout and graphics pipelines (dynamic rendering) of the
//! scene: lit, textured skinned meshes (opaque; blended for BLEND materials and ghosts), ground
//! grid, screen-space paths and markers.
//! Must not record draws.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::error::{vk_err, GpuResult};
use super::shader::{self, ShaderModule};

/// Bytes of push constants shared by every pipeline (the guaranteed minimum).
pub const PUSH_BYTES: u32 = 128;
/// The stages every pipeline's push constants are visible to.
pub const PUSH_STAGES: vk::ShaderStageFlags = vk::ShaderStageFlags::from_raw(
    vk::ShaderStageFlags::VERTEX.as_raw() | vk::ShaderStageFlags::FRAGMENT.as_raw(),
);

/// One vertex of a (skinned) mesh as the vertex shader reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MeshVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub joints: [u16; 4],
    pub weights: [f32; 4],
    pub uv: [f32; 2],
    /// Linear RGBA vertex colour.
    pub colour: [f32; 4],
}

/// Vertex bindings of the path pipeline: one buffer of path points `[x, y, z, t]` bound at
/// [`PATH_BINDINGS`] offsets 8 bytes apart, read with a stride of 8 bytes (half a point), so
/// that strip vertex `v` (point `v / 2`, two vertices per point) finds the previous, its own
/// and the next point in fixed attributes: binding `b` starts at `first point + 8 (b - 3)`
/// bytes, and vertex `v` reads the 16 bytes from there + `8 v`. Even vertices use bindings
/// 1, 3, 5; odd ones 0, 2, 4 (see `path.vert`). Vertex fetch is much cheaper than storage
/// buffer reads on a CPU device.
pub const PATH_BINDINGS: u32 = 6;
/// Bytes of a path point.
pub const PATH_POINT_BYTES: u64 = 16;

/// What the vertex shader reads from vertex buffers.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Input {
    None,
    Mesh,
    Path,
}

/// How a pipeline treats colour blending and depth.
#[derive(Clone, Copy)]
struct Fixed {
    blend: bool,
    depth_test: bool,
    depth_write: bool,
    compare: vk::CompareOp,
    /// Blending of premultiplied colour (source factor one).
    premultiplied: bool,
    cull: vk::CullModeFlags,
    input: Input,
    strip: bool,
    /// The cull mode is set per draw (`vkCmdSetCullMode`).
    dynamic_cull: bool,
}

pub struct Pipelines {
    device: Arc<Device>,
    pub(crate) set_layout: vk::DescriptorSetLayout,
    pub(crate) layout: vk::PipelineLayout,
    pub(crate) mesh: vk::Pipeline,
    /// Opaque meshes with alpha-tested (MASK) materials: the only mesh shader that discards.
    pub(crate) mesh_masked: vk::Pipeline,
    pub(crate) ghost: vk::Pipeline,
    pub(crate) grid: vk::Pipeline,
    /// Markers (discs, rings, key dots).
    pub(crate) line: vk::Pipeline,
    /// Paths: one triangle strip each.
    pub(crate) path: vk::Pipeline,
    /// Set 1: an image and a sampler: the cached paths layer (read by `composite`), or a
    /// material's base colour texture (read by the mesh pipelines).
    pub(crate) layer_set_layout: vk::DescriptorSetLayout,
    /// The cached paths layer (premultiplied) blended over what was drawn since the depth
    /// clear only: a full-screen triangle at depth 1, the clear value, tested GREATER.
    pub(crate) composite: vk::Pipeline,
}

impl Pipelines {
    pub fn new(
        device: &Arc<Device>,
        colour_format: vk::Format,
        depth_format: vk::Format,
        samples: vk::SampleCountFlags,
    ) -> GpuResult<Pipelines> {
        let stages = PUSH_STAGES;
        let bindings = [
            vk::DescriptorSetLayoutBinding::default()
                .binding(0)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .descriptor_count(1)
                .stage_flags(stages),
            vk::DescriptorSetLayoutBinding::default()
                .binding(1)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::VERTEX),
            vk::DescriptorSetLayoutBinding::default()
                .binding(2)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::VERTEX),
        ];
        let set_info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        // SAFETY: valid device.
        let set_layout = unsafe { device.raw.create_descriptor_set_layout(&set_info, None) }
            .map_err(vk_err("vkCreateDescriptorSetLayout"))?;
        let layer_bindings = [
            vk::DescriptorSetLayoutBinding::default()
                .binding(0)
                .descriptor_type(vk::DescriptorType::SAMPLED_IMAGE)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT),
            vk::DescriptorSetLayoutBinding::default()
                .binding(1)
                .descriptor_type(vk::DescriptorType::SAMPLER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT),
        ];
        let layer_info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&layer_bindings);
        // SAFETY: valid device.
        let layer_set_layout =
            match unsafe { device.raw.create_descriptor_set_layout(&layer_info, None) } {
                Ok(l) => l,
                Err(e) => {
                    // SAFETY: created above, unused.
                    unsafe { device.raw.destroy_descriptor_set_layout(set_layout, None) };
                    return Err(vk_err("vkCreateDescriptorSetLayout (layer)")(e));
                }
            };
        let mut p = Pipelines {
            device: device.clone(),
            set_layout,
            layer_set_layout,
            layout: vk::PipelineLayout::null(),
            mesh: vk::Pipeline::null(),
            mesh_masked: vk::Pipeline::null(),
            ghost: vk::Pipeline::null(),
            grid: vk::Pipeline::null(),
            line: vk::Pipeline::null(),
            path: vk::Pipeline::null(),
            composite: vk::Pipeline::null(),
        };
        let push = [vk::PushConstantRange {
            stage_flags: stages,
            offset: 0,
            size: PUSH_BYTES,
        }];
        let set_layouts = [set_layout, layer_set_layout];
        let layout_info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&set_layouts)
            .push_constant_ranges(&push);
        // SAFETY: valid device.
        p.layout = unsafe { device.raw.create_pipeline_layout(&layout_info, None) }
            .map_err(vk_err("vkCreatePipelineLayout"))?;

        let mesh_vs = ShaderModule::new(device, shader::MESH_VERT, "mesh.vert")?;
        let mesh_fs = ShaderModule::new(device, shader::MESH_FRAG, "mesh.frag")?;
        let masked_fs = ShaderModule::new(device, shader::MESH_MASKED_FRAG, "mesh.frag MASKED")?;
        let grid_vs = ShaderModule::new(device, shader::GRID_VERT, "grid.vert")?;
        let grid_fs = ShaderModule::new(device, shader::GRID_FRAG, "grid.frag")?;
        let line_vs = ShaderModule::new(device, shader::LINE_VERT, "line.vert")?;
        let line_fs = ShaderModule::new(device, shader::LINE_FRAG, "line.frag")?;
        let path_vs = ShaderModule::new(device, shader::PATH_VERT, "path.vert")?;
        let path_fs = ShaderModule::new(device, shader::PATH_FRAG, "path.frag")?;
        let composite_vs = ShaderModule::new(device, shader::COMPOSITE_VERT, "composite.vert")?;
        let composite_fs = ShaderModule::new(device, shader::COMPOSITE_FRAG, "composite.frag")?;
        let formats = (colour_format, depth_format, samples);
        let opaque = Fixed {
            blend: false,
            depth_test: true,
            depth_write: true,
            compare: vk::CompareOp::LESS_OR_EQUAL,
            premultiplied: false,
            cull: vk::CullModeFlags::NONE,
            input: Input::Mesh,
            strip: false,
            dynamic_cull: true,
        };
        p.mesh = p.build(&mesh_vs, &mesh_fs, opaque, formats, "mesh")?;
        p.mesh_masked = p.build(&mesh_vs, &masked_fs, opaque, formats, "mesh (masked)")?;
        p.ghost = p.build(
            &mesh_vs,
            &mesh_fs,
            Fixed {
                blend: true,
                depth_write: false,
                ..opaque
            },
            formats,
            "ghost",
        )?;
        let overlay = Fixed {
            blend: true,
            depth_test: true,
            depth_write: false,
            compare: vk::CompareOp::LESS_OR_EQUAL,
            premultiplied: false,
            cull: vk::CullModeFlags::NONE,
            input: Input::None,
            strip: false,
            dynamic_cull: false,
        };
        // The grid is drawn first and mixes itself with the clear colour.
        p.grid = p.build(
            &grid_vs,
            &grid_fs,
            Fixed {
                blend: false,
                depth_test: false,
                ..overlay
            },
            formats,
            "grid",
        )?;
        p.line = p.build(
            &line_vs,
            &line_fs,
            Fixed {
                depth_test: false,
                ..overlay
            },
            formats,
            "line",
        )?;
        let path = Fixed {
            depth_test: false,
            input: Input::Path,
            strip: true,
            ..overlay
        };
        p.path = p.build(&path_vs, &path_fs, path, formats, "path")?;
        p.composite = p.build(
            &composite_vs,
            &composite_fs,
            Fixed {
                compare: vk::CompareOp::GREATER,
                premultiplied: true,
                ..overlay
            },
            formats,
            "composite",
        )?;
        Ok(p)
    }

    fn build(
        &self,
        vs: &ShaderModule,
        fs: &ShaderModule,
        fixed: Fixed,
        (colour_format, depth_format, samples): (vk::Format, vk::Format, vk::SampleCountFlags),
        name: &str,
    ) -> GpuResult<vk::Pipeline> {
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vs.raw)
                .name(c"main"),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(fs.raw)
                .name(c"main"),
        ];
        let vertex_bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: std::mem::size_of::<MeshVertex>() as u32,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attrs = [
            vk::VertexInputAttributeDescription {
                location: 0,
                binding: 0,
                format: vk::Format::R32G32B32_SFLOAT,
                offset: 0,
            },
            vk::VertexInputAttributeDescription {
                location: 1,
                binding: 0,
                format: vk::Format::R32G32B32_SFLOAT,
                offset: 12,
            },
            vk::VertexInputAttributeDescription {
                location: 2,
                binding: 0,
                format: vk::Format::R16G16B16A16_UINT,
                offset: 24,
            },
            vk::VertexInputAttributeDescription {
                location: 3,
                binding: 0,
                format: vk::Format::R32G32B32A32_SFLOAT,
                offset: 32,
            },
            vk::VertexInputAttributeDescription {
                location: 4,
                binding: 0,
                format: vk::Format::R32G32_SFLOAT,
                offset: 48,
            },
            vk::VertexInputAttributeDescription {
                location: 5,
                binding: 0,
                format: vk::Format::R32G32B32A32_SFLOAT,
                offset: 56,
            },
        ];
        let path_bindings: Vec<_> = (0..PATH_BINDINGS)
            .map(|b| vk::VertexInputBindingDescription {
                binding: b,
                stride: (PATH_POINT_BYTES / 2) as u32,
                input_rate: vk::VertexInputRate::VERTEX,
            })
            .collect();
        let path_attrs: Vec<_> = (0..PATH_BINDINGS)
            .map(|b| vk::VertexInputAttributeDescription {
                location: b,
                binding: b,
                format: vk::Format::R32G32B32A32_SFLOAT,
                offset: 0,
            })
            .collect();
        let vertex_input = match fixed.input {
            Input::Mesh => vk::PipelineVertexInputStateCreateInfo::default()
                .vertex_binding_descriptions(&vertex_bindings)
                .vertex_attribute_descriptions(&attrs),
            Input::Path => vk::PipelineVertexInputStateCreateInfo::default()
                .vertex_binding_descriptions(&path_bindings)
                .vertex_attribute_descriptions(&path_attrs),
            Input::None => vk::PipelineVertexInputStateCreateInfo::default(),
        };
        let assembly =
            vk::PipelineInputAssemblyStateCreateInfo::default().topology(if fixed.strip {
                vk::PrimitiveTopology::TRIANGLE_STRIP
            } else {
                vk::PrimitiveTopology::TRIANGLE_LIST
            });
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(fixed.cull)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        let multisample =
            vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(samples);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(fixed.depth_test)
            .depth_write_enable(fixed.depth_write)
            .depth_compare_op(fixed.compare);
        let attachment = vk::PipelineColorBlendAttachmentState::default()
            .blend_enable(fixed.blend)
            .src_color_blend_factor(if fixed.premultiplied {
                vk::BlendFactor::ONE
            } else {
                vk::BlendFactor::SRC_ALPHA
            })
            .dst_color_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
            .color_blend_op(vk::BlendOp::ADD)
            .src_alpha_blend_factor(vk::BlendFactor::ONE)
            .dst_alpha_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
            .alpha_blend_op(vk::BlendOp::ADD)
            .color_write_mask(vk::ColorComponentFlags::RGBA);
        let attachments = [attachment];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&attachments);
        let dynamic_states = [
            vk::DynamicState::VIEWPORT,
            vk::DynamicState::SCISSOR,
            vk::DynamicState::CULL_MODE,
        ];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default()
            .dynamic_states(&dynamic_states[..if fixed.dynamic_cull { 3 } else { 2 }]);
        let colour_formats = [colour_format];
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&colour_formats)
            .depth_attachment_format(depth_format);
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(self.layout)
            .push_next(&mut rendering);
        // SAFETY: every referenced object is alive during the call.
        let pipelines = unsafe {
            self.device
                .raw
                .create_graphics_pipelines(vk::PipelineCache::null(), &[info], None)
        }
        .map_err(|(_, r)| vk_err(format!("vkCreateGraphicsPipelines ({name})"))(r))?;
        Ok(pipelines[0])
    }
}

impl Drop for Pipelines {
    fn drop(&mut self) {
        // SAFETY: the renderer waits for the device to be idle before dropping its pipelines.
        unsafe {
            for p in [
                self.mesh,
                self.mesh_masked,
                self.ghost,
                self.grid,
                self.line,
                self.path,
                self.composite,
            ] {
                if p != vk::Pipeline::null() {
                    self.device.raw.destroy_pipeline(p, None);
                }
            }
            if self.layout != vk::PipelineLayout::null() {
                self.device.raw.destroy_pipeline_layout(self.layout, None);
            }
            self.device
                .raw
                .destroy_descriptor_set_layout(self.set_layout, None);
            self.device
                .raw
                .destroy_descriptor_set_layout(self.layer_set_layout, None);
        }
    }
}
