//! The mesh-reading part of the glTF rig import: skinned triangle primitives of the chosen
//! skin as `SkinnedMesh` values (positions, normals — made from the faces when absent —,
//! joints, weights, indices, base colour factor) and beside each its surface (UVs, `COLOR_0`,
//! material). Must not touch the skeleton, the humanoid map, images or the GPU.

use glam::Vec3;
use gltf_json as json;
use json::validation::Checked;

use super::gltf_material::uv_set;
use super::gltf_rig::{invalid, ImportErrorKind, Importer, MAX_VERTICES, R};
use crate::core::material::MeshSurface;
use crate::core::skeleton::SkinnedMesh;

impl Importer<'_> {
    /// The skinned triangle primitives of skin `skin_index` (of `slots` joints), with their
    /// surfaces pushed to `surfaces` in the same order.
    pub(super) fn meshes(
        &self,
        root: &json::Root,
        buffers: &[Vec<u8>],
        skin_index: usize,
        slots: usize,
        surfaces: &mut Vec<MeshSurface>,
    ) -> R<Vec<SkinnedMesh>> {
        use json::accessor::Type as T;
        use json::mesh::Semantic as S;
        let mut out = Vec::new();
        let mut total = 0usize;
        for node in &root.nodes {
            let (Some(mesh_index), Some(skin)) = (node.mesh, node.skin) else {
                continue;
            };
            if skin.value() != skin_index {
                continue;
            }
            let mesh = root.meshes.get(mesh_index.value()).ok_or_else(|| {
                ImportErrorKind::Invalid(format!("mesh {} does not exist", mesh_index.value()))
            })?;
            for (pi, prim) in mesh.primitives.iter().enumerate() {
                if prim.mode != Checked::Valid(json::mesh::Mode::Triangles) {
                    continue;
                }
                let attr = |s: S| prim.attributes.get(&Checked::Valid(s)).map(|a| a.value());
                let (Some(p), Some(j), Some(w)) =
                    (attr(S::Positions), attr(S::Joints(0)), attr(S::Weights(0)))
                else {
                    continue;
                };
                let positions = self.read_floats(root, buffers, p, &[T::Vec3])?;
                let n = positions.len() / 3;
                total += n;
                if total > MAX_VERTICES {
                    return invalid(format!("more than {MAX_VERTICES} skinned vertices"));
                }
                let positions: Vec<Vec3> =
                    positions.chunks_exact(3).map(Vec3::from_slice).collect();
                let joints = self.read_uints(root, buffers, j, &[T::Vec4])?;
                let weights = self.read_floats(root, buffers, w, &[T::Vec4])?;
                let indices = match prim.indices {
                    Some(ix) => self.read_uints(root, buffers, ix.value(), &[T::Scalar])?,
                    None => (0..n as u32).collect(),
                };
                let name = format!(
                    "{}#{pi}",
                    mesh.name
                        .clone()
                        .unwrap_or_else(|| format!("mesh{}", mesh_index.value()))
                );
                if joints.len() / 4 != n || weights.len() / 4 != n {
                    return invalid(format!(
                        "{name}: JOINTS_0 / WEIGHTS_0 count differs from POSITION"
                    ));
                }
                let normals = match attr(S::Normals) {
                    Some(nrm) => {
                        let v = self.read_floats(root, buffers, nrm, &[T::Vec3])?;
                        if v.len() / 3 != n {
                            return invalid(format!("{name}: NORMAL count differs from POSITION"));
                        }
                        v.chunks_exact(3)
                            .map(|c| Vec3::from_slice(c).normalize_or_zero())
                            .collect()
                    }
                    None => face_normals(&positions, &indices),
                };
                let joints: Vec<[u16; 4]> = joints
                    .chunks_exact(4)
                    .map(|c| [c[0], c[1], c[2], c[3]].map(|x| u16::try_from(x).unwrap_or(u16::MAX)))
                    .collect();
                let weights: Vec<[f32; 4]> = weights
                    .chunks_exact(4)
                    .map(|c| [c[0], c[1], c[2], c[3]])
                    .collect();
                let base_colour = prim
                    .material
                    .and_then(|m| root.materials.get(m.value()))
                    .map(|m| m.pbr_metallic_roughness.base_color_factor.0);
                let mut indices = indices;
                indices.truncate(indices.len() / 3 * 3);
                let mut m = SkinnedMesh {
                    name,
                    positions,
                    normals,
                    joints,
                    weights,
                    indices,
                    base_colour,
                };
                m.validate(slots)
                    .map_err(|e| ImportErrorKind::Invalid(e.to_string()))?;
                surfaces.push(self.surface(root, buffers, prim, &m.name, n)?);
                out.push(m);
            }
        }
        Ok(out)
    }

    /// The UVs (of the set its material's texture reads), `COLOR_0` and material of a
    /// primitive of `n` vertices.
    fn surface(
        &self,
        root: &json::Root,
        buffers: &[Vec<u8>],
        prim: &json::mesh::Primitive,
        name: &str,
        n: usize,
    ) -> R<MeshSurface> {
        use json::accessor::Type as T;
        use json::mesh::Semantic as S;
        let material = prim.material.map(|m| m.value());
        let attr = |s: S| prim.attributes.get(&Checked::Valid(s)).map(|a| a.value());
        let set = uv_set(root, material);
        let uvs = match attr(S::TexCoords(set)) {
            Some(a) => {
                let v = self.read_floats(root, buffers, a, &[T::Vec2])?;
                if v.len() / 2 != n {
                    return invalid(format!(
                        "{name}: TEXCOORD_{set} count differs from POSITION"
                    ));
                }
                v.chunks_exact(2).map(|c| [c[0], c[1]]).collect()
            }
            None => Vec::new(),
        };
        let colours = match attr(S::Colors(0)) {
            Some(a) => {
                let v = self.read_floats(root, buffers, a, &[T::Vec3, T::Vec4])?;
                let dims = if v.len() == n * 3 { 3 } else { 4 };
                if v.len() != n * dims {
                    return invalid(format!("{name}: COLOR_0 count differs from POSITION"));
                }
                v.chunks_exact(dims)
                    .map(|c| [c[0], c[1], c[2], if dims == 4 { c[3] } else { 1.0 }])
                    .collect()
            }
            None => Vec::new(),
        };
        if let Some(m) = material.filter(|&m| m >= root.materials.len()) {
            return invalid(format!("{name}: material {m} does not exist"));
        }
        Ok(MeshSurface {
            uvs,
            colours,
            material,
        })
    }
}

/// Smooth normals from triangle faces (used when a primitive has none).
fn face_normals(positions: &[Vec3], indices: &[u32]) -> Vec<Vec3> {
    let mut n = vec![Vec3::ZERO; positions.len()];
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
        if a >= positions.len() || b >= positions.len() || c >= positions.len() {
            continue;
        }
        let f = (positions[b] - positions[a]).cross(positions[c] - positions[a]);
        n[a] += f;
        n[b] += f;
        n[c] += f;
    }
    n.into_iter().map(|v| v.normalize_or_zero()).collect()
}
