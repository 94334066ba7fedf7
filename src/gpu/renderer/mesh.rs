//! Meshes on the GPU: [`MeshData`] (plain arrays, validated before upload), the uploaded
//! vertex and index buffers with the bounds used to limit composites, and the effector cube.
//! Must not record draws or know the scene.

use ash::vk;
use glam::Vec3;

use super::super::buffer::Buffer;
use super::super::cover::{self, JointBox};
use super::super::error::{GpuError, GpuResult};
use super::super::pipeline::MeshVertex;
use super::super::scene::MeshId;
use super::material::MaterialId;
use super::Renderer;

/// Mesh data as plain arrays (all per-vertex arrays the same length). `joints` index the
/// skinning matrices given each frame; `weights` should sum to 1.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub joints: Vec<[u16; 4]>,
    pub weights: Vec<[f32; 4]>,
    pub indices: Vec<u32>,
    /// Linear RGBA, used when the mesh has no material.
    pub base_colour: [f32; 4],
    /// Texture coordinates (empty: all zero).
    pub uvs: Vec<[f32; 2]>,
    /// Linear RGBA vertex colours (empty: all white).
    pub colours: Vec<[f32; 4]>,
    /// The material drawn with (`None`: the base colour alone, double-sided).
    pub material: Option<MaterialId>,
}

impl MeshData {
    /// Checks lengths, index range and finiteness.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.positions.len();
        if n == 0 || self.indices.is_empty() {
            return Err("mesh has no vertices or no triangles".into());
        }
        if self.normals.len() != n || self.joints.len() != n || self.weights.len() != n {
            return Err(format!(
                "mesh arrays differ in length: {n} positions, {} normals, {} joints, {} weights",
                self.normals.len(),
                self.joints.len(),
                self.weights.len()
            ));
        }
        if self.indices.len() % 3 != 0 {
            return Err(format!(
                "mesh has {} indices, not a multiple of 3",
                self.indices.len()
            ));
        }
        if let Some(i) = self.indices.iter().find(|&&i| i as usize >= n) {
            return Err(format!("mesh index {i} is out of range ({n} vertices)"));
        }
        let finite = |a: &[f32]| a.iter().all(|v| v.is_finite());
        if !self.positions.iter().all(|p| finite(p))
            || !self.normals.iter().all(|p| finite(p))
            || !self.weights.iter().all(|p| finite(p))
        {
            return Err("mesh has a non-finite position, normal or weight".into());
        }
        for (what, len) in [("UVs", self.uvs.len()), ("colours", self.colours.len())] {
            if len != 0 && len != n {
                return Err(format!("mesh has {len} {what} for {n} vertices"));
            }
        }
        if !self.uvs.iter().all(|p| finite(p)) || !self.colours.iter().all(|p| finite(p)) {
            return Err("mesh has a non-finite UV or vertex colour".into());
        }
        Ok(())
    }

    /// The largest joint index used, plus one.
    pub fn joint_count(&self) -> usize {
        self.joints
            .iter()
            .zip(&self.weights)
            .flat_map(|(j, w)| {
                (0..4)
                    .filter(move |&k| w[k] != 0.0)
                    .map(move |k| j[k] as usize + 1)
            })
            .max()
            .unwrap_or(0)
    }
}

pub(super) struct GpuMesh {
    pub(super) vertices: Buffer,
    pub(super) indices: Buffer,
    pub(super) index_count: u32,
    pub(super) joint_count: usize,
    pub(super) colour: [f32; 4],
    pub(super) material: Option<MaterialId>,
    /// Bounds of the skinned mesh (`None`: it cannot be bounded, see `cover::joint_boxes`).
    pub(super) joint_boxes: Option<Vec<JointBox>>,
}

/// The unit cube the effectors are drawn with (rigid, white).
pub(super) fn cube_mesh() -> MeshData {
    let mut m = MeshData {
        base_colour: [1.0; 4],
        ..MeshData::default()
    };
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let n = Vec3::from_array({
                let mut a = [0.0; 3];
                a[axis] = sign;
                a
            });
            let u = Vec3::from_array({
                let mut a = [0.0; 3];
                a[(axis + 1) % 3] = 1.0;
                a
            });
            let v = n.cross(u);
            let base = m.positions.len() as u32;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                m.positions
                    .push((n * 0.5 + u * 0.5 * a + v * 0.5 * b).to_array());
                m.normals.push(n.to_array());
                m.joints.push([0; 4]);
                m.weights.push([1.0, 0.0, 0.0, 0.0]);
            }
            m.indices
                .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    m
}

impl Renderer {
    /// Uploads a mesh (validated first) into device-local buffers.
    pub fn upload_mesh(&mut self, data: &MeshData) -> GpuResult<MeshId> {
        data.validate().map_err(GpuError::Invalid)?;
        if self.material(data.material).is_none() {
            return Err(GpuError::Invalid("unknown material id".into()));
        }
        let vertices: Vec<MeshVertex> = (0..data.positions.len())
            .map(|i| MeshVertex {
                position: data.positions[i],
                normal: data.normals[i],
                joints: data.joints[i],
                weights: data.weights[i],
                uv: data.uvs.get(i).copied().unwrap_or([0.0; 2]),
                colour: data.colours.get(i).copied().unwrap_or([1.0; 4]),
            })
            .collect();
        let vb = Buffer::with_data(
            &self.device,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            bytemuck::cast_slice(&vertices),
            "mesh vertices",
        )?;
        let ib = Buffer::with_data(
            &self.device,
            vk::BufferUsageFlags::INDEX_BUFFER,
            bytemuck::cast_slice(&data.indices),
            "mesh indices",
        )?;
        self.meshes.push(GpuMesh {
            vertices: vb,
            indices: ib,
            index_count: data.indices.len() as u32,
            joint_count: data.joint_count(),
            colour: data.base_colour,
            material: data.material,
            joint_boxes: cover::joint_boxes(&data.positions, &data.joints, &data.weights),
        });
        Ok(MeshId(self.meshes.len() - 1))
    }

    pub(super) fn mesh(&self, id: MeshId) -> Option<&GpuMesh> {
        self.meshes.get(id.0)
    }
}
