//! How a character's meshes look: materials (base colour factor and texture, alpha mode,
//! sidedness, unlit), the decoded texture images they sample, samplers and the texture
//! transform, and per mesh its surface attributes (UVs, vertex colours, material). Plain data,
//! validated once by [`Appearance::validate`]; must not touch files, image formats or the GPU.

use std::sync::Arc;

use glam::{Mat3, Vec2, Vec3};

/// How a material's alpha is used (glTF `alphaMode`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum AlphaMode {
    /// Alpha is ignored: the surface is fully opaque.
    #[default]
    Opaque,
    /// Fragments whose alpha is below the cutoff are discarded, the rest are opaque.
    Mask { cutoff: f32 },
    /// Blended over what is behind, drawn after every opaque surface.
    Blend,
}

/// The glTF default `alphaCutoff`.
pub const DEFAULT_ALPHA_CUTOFF: f32 = 0.5;

/// Texel filtering.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Filter {
    Nearest,
    #[default]
    Linear,
}

/// Texture coordinate wrapping outside 0..1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    #[default]
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// How a texture is sampled (glTF sampler; its defaults when the file names none).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Sampler {
    pub mag: Filter,
    pub min: Filter,
    /// Filtering between mip levels (`None`: the base level only).
    pub mipmap: Option<Filter>,
    pub wrap_u: Wrap,
    pub wrap_v: Wrap,
}

impl Sampler {
    /// The glTF default: linear filtering with linear mipmaps, repeat.
    pub const DEFAULT: Sampler = Sampler {
        mag: Filter::Linear,
        min: Filter::Linear,
        mipmap: Some(Filter::Linear),
        wrap_u: Wrap::Repeat,
        wrap_v: Wrap::Repeat,
    };
}

/// `KHR_texture_transform`: `uv' = T(offset) · R(rotation) · S(scale) · uv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    pub offset: Vec2,
    /// Radians, counter-clockwise in UV space.
    pub rotation: f32,
    pub scale: Vec2,
}

impl Default for UvTransform {
    fn default() -> Self {
        UvTransform::IDENTITY
    }
}

impl UvTransform {
    pub const IDENTITY: UvTransform = UvTransform {
        offset: Vec2::ZERO,
        rotation: 0.0,
        scale: Vec2::ONE,
    };

    /// The transform as a 3×3 matrix on `(u, v, 1)` (the extension's definition).
    pub fn matrix(&self) -> Mat3 {
        let (s, c) = self.rotation.sin_cos();
        let t = Mat3::from_cols(
            Vec3::X,
            Vec3::Y,
            Vec3::new(self.offset.x, self.offset.y, 1.0),
        );
        // Columns (cos, sin) and (-sin, cos), as the extension's GLSL `mat3` writes them.
        let r = Mat3::from_cols(Vec3::new(c, s, 0.0), Vec3::new(-s, c, 0.0), Vec3::Z);
        let sc = Mat3::from_diagonal(Vec3::new(self.scale.x, self.scale.y, 1.0));
        t * r * sc
    }

    /// The transformed coordinates of `uv`.
    pub fn apply(&self, uv: Vec2) -> Vec2 {
        let p = self.matrix() * uv.extend(1.0);
        Vec2::new(p.x, p.y)
    }

    pub fn is_finite(&self) -> bool {
        self.offset.is_finite() && self.rotation.is_finite() && self.scale.is_finite()
    }
}

/// A material's base colour texture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into [`Appearance::images`].
    pub image: usize,
    pub sampler: Sampler,
    /// Which UV set the texture reads (`TEXCOORD_n`); the mesh surfaces hold that set.
    pub tex_coord: u32,
    pub transform: UvTransform,
}

/// One material, as the renderer and the exporter need it.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// Linear RGBA multiplier of the texture and vertex colours.
    pub base_colour: [f32; 4],
    /// `None`: no texture (or its image could not be read: drawn with the factor).
    pub base_texture: Option<TextureRef>,
    pub alpha: AlphaMode,
    /// Both faces drawn (else back faces are culled).
    pub double_sided: bool,
    /// `KHR_materials_unlit`: the base colour as it is, without lighting.
    pub unlit: bool,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            name: String::new(),
            base_colour: [1.0; 4],
            base_texture: None,
            alpha: AlphaMode::Opaque,
            double_sided: false,
            unlit: false,
        }
    }
}

/// The file format an image was stored in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    Png,
    Jpeg,
}

impl ImageFormat {
    /// The MIME type glTF names it by.
    pub fn mime(self) -> &'static str {
        match self {
            ImageFormat::Png => "image/png",
            ImageFormat::Jpeg => "image/jpeg",
        }
    }

    /// The usual file extension.
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Png => "png",
            ImageFormat::Jpeg => "jpg",
        }
    }
}

/// A decoded texture image: 8-bit RGBA, sRGB-encoded colour, rows top to bottom, with the
/// bytes it was decoded from (exports write them back unchanged).
#[derive(Clone, Debug, PartialEq)]
pub struct TextureImage {
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: Arc<Vec<u8>>,
    pub format: ImageFormat,
    pub encoded: Arc<Vec<u8>>,
}

/// Per mesh of a rig: its surface attributes beside the skinned geometry.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshSurface {
    /// Texture coordinates of the set the material's texture reads (empty: none).
    pub uvs: Vec<[f32; 2]>,
    /// Linear RGBA vertex colours (`COLOR_0`; empty: white).
    pub colours: Vec<[f32; 4]>,
    /// Index into [`Appearance::materials`] (`None`: the mesh's base colour alone).
    pub material: Option<usize>,
}

/// Why appearance data is inconsistent.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AppearanceError {
    #[error("mesh {mesh}: {what} has {got} entries for {vertices} vertices")]
    Length {
        mesh: usize,
        what: &'static str,
        got: usize,
        vertices: usize,
    },
    #[error("mesh {mesh}: {what} is not finite")]
    NonFinite { mesh: usize, what: &'static str },
    #[error("mesh {mesh} names material {material}, but there are {count}")]
    BadMaterial {
        mesh: usize,
        material: usize,
        count: usize,
    },
    #[error("material {material} names image {image}, but there are {count}")]
    BadImage {
        material: usize,
        image: usize,
        count: usize,
    },
    #[error("material {material}: {what} is not finite")]
    BadFactor { material: usize, what: &'static str },
    #[error("image {image}: {width}x{height} needs {needed} bytes, has {got}")]
    ImageSize {
        image: usize,
        width: u32,
        height: u32,
        needed: u64,
        got: usize,
    },
    #[error("{meshes} meshes but {surfaces} mesh surfaces")]
    MeshCount { meshes: usize, surfaces: usize },
}

/// Materials, images and one surface per mesh of a rig (empty: every mesh drawn with its
/// base colour only, as a rig without materials).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Appearance {
    pub materials: Vec<Material>,
    pub images: Vec<TextureImage>,
    pub meshes: Vec<MeshSurface>,
}

impl Appearance {
    /// Checks indices, lengths against `vertices` (per mesh) and finiteness. Vertex colours
    /// and factors are clamped to 0..1; a mask cutoff is clamped to 0..1.
    pub fn validate(&mut self, vertices: &[usize]) -> Result<(), AppearanceError> {
        if self.meshes.is_empty() && self.materials.is_empty() && self.images.is_empty() {
            return Ok(());
        }
        if self.meshes.len() != vertices.len() {
            return Err(AppearanceError::MeshCount {
                meshes: vertices.len(),
                surfaces: self.meshes.len(),
            });
        }
        for (image, im) in self.images.iter().enumerate() {
            let needed = im.width as u64 * im.height as u64 * 4;
            if needed == 0 || im.rgba.len() as u64 != needed {
                return Err(AppearanceError::ImageSize {
                    image,
                    width: im.width,
                    height: im.height,
                    needed,
                    got: im.rgba.len(),
                });
            }
        }
        let images = self.images.len();
        for (material, m) in self.materials.iter_mut().enumerate() {
            if !m.base_colour.iter().all(|c| c.is_finite()) {
                return Err(AppearanceError::BadFactor {
                    material,
                    what: "base colour factor",
                });
            }
            m.base_colour = m.base_colour.map(|c| c.clamp(0.0, 1.0));
            if let AlphaMode::Mask { cutoff } = &mut m.alpha {
                if !cutoff.is_finite() {
                    return Err(AppearanceError::BadFactor {
                        material,
                        what: "alpha cutoff",
                    });
                }
                *cutoff = cutoff.clamp(0.0, 1.0);
            }
            if let Some(t) = &m.base_texture {
                if t.image >= images {
                    return Err(AppearanceError::BadImage {
                        material,
                        image: t.image,
                        count: images,
                    });
                }
                if !t.transform.is_finite() {
                    return Err(AppearanceError::BadFactor {
                        material,
                        what: "texture transform",
                    });
                }
            }
        }
        let materials = self.materials.len();
        for (mesh, (s, &n)) in self.meshes.iter_mut().zip(vertices).enumerate() {
            for (what, got) in [("TEXCOORD", s.uvs.len()), ("COLOR_0", s.colours.len())] {
                if got != 0 && got != n {
                    return Err(AppearanceError::Length {
                        mesh,
                        what,
                        got,
                        vertices: n,
                    });
                }
            }
            if !s.uvs.iter().flatten().all(|v| v.is_finite()) {
                return Err(AppearanceError::NonFinite {
                    mesh,
                    what: "TEXCOORD",
                });
            }
            if !s.colours.iter().flatten().all(|v| v.is_finite()) {
                return Err(AppearanceError::NonFinite {
                    mesh,
                    what: "COLOR_0",
                });
            }
            for c in &mut s.colours {
                *c = c.map(|v| v.clamp(0.0, 1.0));
            }
            if let Some(m) = s.material {
                if m >= materials {
                    return Err(AppearanceError::BadMaterial {
                        mesh,
                        material: m,
                        count: materials,
                    });
                }
            }
        }
        Ok(())
    }

    /// The surface of mesh `i` (a default one when there are none).
    pub fn surface(&self, i: usize) -> Option<&MeshSurface> {
        self.meshes.get(i)
    }

    /// The material of mesh `i`, if it has one.
    pub fn material_of(&self, i: usize) -> Option<&Material> {
        self.meshes
            .get(i)
            .and_then(|s| s.material)
            .and_then(|m| self.materials.get(m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The transform equals translating, rotating and scaling one after the other, written out.
    #[test]
    fn uv_transform_is_translation_rotation_scale() {
        let t = UvTransform {
            offset: Vec2::new(0.25, -0.5),
            rotation: 0.7,
            scale: Vec2::new(2.0, 0.5),
        };
        for uv in [Vec2::ZERO, Vec2::new(1.0, 0.0), Vec2::new(0.3, 0.9)] {
            let scaled = uv * t.scale;
            let (s, c) = t.rotation.sin_cos();
            // The extension's rotation: x' = cos x - sin y, y' = sin x + cos y.
            let rotated = Vec2::new(c * scaled.x - s * scaled.y, s * scaled.x + c * scaled.y);
            let expected = rotated + t.offset;
            assert!((t.apply(uv) - expected).length() < 1e-6, "{uv}");
        }
        assert_eq!(
            UvTransform::IDENTITY.apply(Vec2::new(0.2, 0.4)),
            Vec2::new(0.2, 0.4)
        );
    }

    #[test]
    fn validation_refuses_bad_indices_lengths_and_non_finite_values() {
        let image = TextureImage {
            name: "i".into(),
            width: 2,
            height: 1,
            rgba: Arc::new(vec![255; 8]),
            format: ImageFormat::Png,
            encoded: Arc::new(Vec::new()),
        };
        let good = Appearance {
            materials: vec![Material {
                base_colour: [2.0, 0.5, -1.0, 1.0],
                base_texture: Some(TextureRef {
                    image: 0,
                    sampler: Sampler::DEFAULT,
                    tex_coord: 0,
                    transform: UvTransform::IDENTITY,
                }),
                alpha: AlphaMode::Mask { cutoff: 3.0 },
                ..Material::default()
            }],
            images: vec![image],
            meshes: vec![MeshSurface {
                uvs: vec![[0.0; 2]; 3],
                colours: Vec::new(),
                material: Some(0),
            }],
        };
        let mut a = good.clone();
        assert_eq!(a.validate(&[3]), Ok(()));
        assert_eq!(a.materials[0].base_colour, [1.0, 0.5, 0.0, 1.0]);
        assert_eq!(a.materials[0].alpha, AlphaMode::Mask { cutoff: 1.0 });
        let fails = |f: &dyn Fn(&mut Appearance), vertices: &[usize]| {
            let mut a = good.clone();
            f(&mut a);
            a.validate(vertices).is_err()
        };
        assert!(fails(&|_| {}, &[4]), "uv count differs from the vertices");
        assert!(fails(&|_| {}, &[3, 3]), "a mesh without a surface");
        assert!(fails(&|a| a.meshes[0].material = Some(1), &[3]));
        assert!(fails(
            &|a| a.materials[0].base_texture.as_mut().unwrap().image = 1,
            &[3]
        ));
        assert!(fails(&|a| a.meshes[0].uvs[1][0] = f32::NAN, &[3]));
        assert!(fails(
            &|a| a.materials[0].base_colour[0] = f32::INFINITY,
            &[3]
        ));
        assert!(fails(&|a| a.images[0].width = 3, &[3]));
        assert!(fails(
            &|a| a.materials[0]
                .base_texture
                .as_mut()
                .unwrap()
                .transform
                .rotation = f32::NAN,
            &[3]
        ));
        assert_eq!(Appearance::default().validate(&[5, 6]), Ok(()));
    }
}
