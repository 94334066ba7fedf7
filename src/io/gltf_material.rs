//! Materials and base colour images of a glTF rig: the base colour factor and texture (its
//! sampler, `texCoord`, `KHR_texture_transform`), `alphaMode` / `alphaCutoff`, `doubleSided`,
//! `KHR_materials_unlit`; PNG and JPEG images from a GLB buffer view, a `data:` URI or a file
//! inside the model's folder, decoded within the limits against decompression bombs. An image
//! file that is missing is a warning (the material is drawn with its factor). Must not touch
//! the skeleton, the meshes' geometry or the GPU.

use std::path::PathBuf;
use std::sync::Arc;

use base64::Engine as _;
use glam::Vec2;
use gltf_json as json;
use json::validation::Checked;

use super::gltf_rig::ImportErrorKind;
use crate::core::material::{
    AlphaMode, Filter, ImageFormat, Material, Sampler, TextureImage, TextureRef, UvTransform, Wrap,
    DEFAULT_ALPHA_CUTOFF,
};

/// The largest image edge accepted, pixels (declared or decoded).
pub const MAX_IMAGE_EDGE: u32 = 8192;
/// The most bytes one image may take, encoded or decoded to RGBA.
pub const MAX_IMAGE_BYTES: u64 = 256 << 20;

type R<T> = Result<T, ImportErrorKind>;

/// What the materials of a file came to.
#[derive(Clone, Debug, Default)]
pub(crate) struct Materials {
    /// One per glTF material, in file order.
    pub materials: Vec<Material>,
    /// The images the base colour textures read, decoded.
    pub images: Vec<TextureImage>,
    /// One line per image that could not be found (drawn with the factor instead).
    pub warnings: Vec<String>,
}

/// Where an external image is: the path rules of the rig importer (`Err` for a URI that
/// leaves the model's folder or names no file).
pub(crate) type Resolve<'a> = &'a dyn Fn(&str, &str) -> R<PathBuf>;

/// The UV set (`TEXCOORD_n`) the base colour texture of material `material` reads.
pub(crate) fn uv_set(root: &json::Root, material: Option<usize>) -> u32 {
    material
        .and_then(|m| root.materials.get(m))
        .and_then(|m| m.pbr_metallic_roughness.base_color_texture.as_ref())
        .map_or(0, |t| {
            t.extensions
                .as_ref()
                .and_then(|e| e.texture_transform.as_ref())
                .and_then(|tt| tt.tex_coord)
                .unwrap_or(t.tex_coord)
        })
}

/// Reads every material, and decodes the images their base colour textures name. Every
/// image URI is checked against the path rules, used or not.
pub(crate) fn read_materials(
    root: &json::Root,
    buffers: &[Vec<u8>],
    resolve: Resolve<'_>,
) -> R<Materials> {
    for (i, img) in root.images.iter().enumerate() {
        if let Some(uri) = img.uri.as_deref().filter(|u| !u.starts_with("data:")) {
            match resolve(&image_what(root, i), uri) {
                Ok(_) | Err(ImportErrorKind::NotFound { .. }) => {}
                Err(e) => return Err(e),
            }
        }
    }
    let mut out = Materials::default();
    // glTF image index -> index in `out.images` (`None`: missing, warned about).
    let mut decoded: Vec<Option<Option<usize>>> = vec![None; root.images.len()];
    for (mi, m) in root.materials.iter().enumerate() {
        let pbr = &m.pbr_metallic_roughness;
        let alpha = match m.alpha_mode {
            Checked::Valid(json::material::AlphaMode::Mask) => AlphaMode::Mask {
                cutoff: m.alpha_cutoff.map_or(DEFAULT_ALPHA_CUTOFF, |c| c.0),
            },
            Checked::Valid(json::material::AlphaMode::Blend) => AlphaMode::Blend,
            _ => AlphaMode::Opaque,
        };
        let unlit = m.extensions.as_ref().is_some_and(|e| e.unlit.is_some());
        let base_texture = match &pbr.base_color_texture {
            None => None,
            Some(info) => {
                let ti = info.index.value();
                let texture = root.textures.get(ti).ok_or_else(|| {
                    ImportErrorKind::Invalid(format!(
                        "material {mi}: texture {ti} does not exist ({} textures)",
                        root.textures.len()
                    ))
                })?;
                let source = texture.source.value();
                let slot = decoded.get_mut(source).ok_or_else(|| {
                    ImportErrorKind::Invalid(format!(
                        "texture {ti}: image {source} does not exist ({} images)",
                        root.images.len()
                    ))
                })?;
                let image = match slot {
                    Some(done) => *done,
                    None => {
                        let got = read_image(root, buffers, resolve, source)?;
                        let index = match got {
                            Some(img) => {
                                out.images.push(img);
                                Some(out.images.len() - 1)
                            }
                            None => {
                                out.warnings.push(format!(
                                    "{} not found beside the model: material {mi} is drawn \
                                     with its base colour factor",
                                    image_what(root, source)
                                ));
                                None
                            }
                        };
                        *slot = Some(index);
                        index
                    }
                };
                let sampler = match texture.sampler {
                    None => Sampler::DEFAULT,
                    Some(s) => {
                        let s = root.samplers.get(s.value()).ok_or_else(|| {
                            ImportErrorKind::Invalid(format!(
                                "texture {ti}: sampler {} does not exist",
                                s.value()
                            ))
                        })?;
                        sampler_of(s)
                    }
                };
                let tt = info
                    .extensions
                    .as_ref()
                    .and_then(|e| e.texture_transform.as_ref());
                let transform = tt.map_or(UvTransform::IDENTITY, |t| UvTransform {
                    offset: Vec2::from(t.offset.0),
                    rotation: t.rotation.0,
                    scale: Vec2::from(t.scale.0),
                });
                image.map(|image| TextureRef {
                    image,
                    sampler,
                    tex_coord: uv_set(root, Some(mi)),
                    transform,
                })
            }
        };
        out.materials.push(Material {
            name: m.name.clone().unwrap_or_else(|| format!("material{mi}")),
            base_colour: pbr.base_color_factor.0,
            base_texture,
            alpha,
            double_sided: m.double_sided,
            unlit,
        });
    }
    Ok(out)
}

/// "image N" with its name or file, for messages.
fn image_what(root: &json::Root, i: usize) -> String {
    let img = root.images.get(i);
    match (
        img.and_then(|m| m.name.as_deref()),
        img.and_then(|m| m.uri.as_deref()),
    ) {
        (_, Some(uri)) if !uri.starts_with("data:") => format!("image {i} ({uri:?})"),
        (Some(name), _) => format!("image {i} ({name:?})"),
        _ => format!("image {i}"),
    }
}

fn sampler_of(s: &json::texture::Sampler) -> Sampler {
    use json::texture::{MagFilter as Mag, MinFilter as Min, WrappingMode as W};
    let wrap = |w: &Checked<W>| match w {
        Checked::Valid(W::ClampToEdge) => Wrap::ClampToEdge,
        Checked::Valid(W::MirroredRepeat) => Wrap::MirroredRepeat,
        _ => Wrap::Repeat,
    };
    let mag = match s.mag_filter {
        Some(Checked::Valid(Mag::Nearest)) => Filter::Nearest,
        _ => Filter::Linear,
    };
    let (min, mipmap) = match s.min_filter {
        Some(Checked::Valid(Min::Nearest)) => (Filter::Nearest, None),
        Some(Checked::Valid(Min::Linear)) => (Filter::Linear, None),
        Some(Checked::Valid(Min::NearestMipmapNearest)) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(Checked::Valid(Min::LinearMipmapNearest)) => (Filter::Linear, Some(Filter::Nearest)),
        Some(Checked::Valid(Min::NearestMipmapLinear)) => (Filter::Nearest, Some(Filter::Linear)),
        _ => (Filter::Linear, Some(Filter::Linear)),
    };
    Sampler {
        mag,
        min,
        mipmap,
        wrap_u: wrap(&s.wrap_s),
        wrap_v: wrap(&s.wrap_t),
    }
}

/// The encoded bytes of image `i` (`None`: an external file that is missing).
fn image_bytes(
    root: &json::Root,
    buffers: &[Vec<u8>],
    resolve: Resolve<'_>,
    i: usize,
) -> R<Option<Vec<u8>>> {
    let what = image_what(root, i);
    let img = &root.images[i];
    let too_large = |size: u64| ImportErrorKind::TooLarge {
        what: what.clone(),
        size,
        limit: MAX_IMAGE_BYTES,
    };
    if let Some(view) = img.buffer_view {
        let vi = view.value();
        let v = root.buffer_views.get(vi).ok_or_else(|| {
            ImportErrorKind::Invalid(format!("{what}: buffer view {vi} does not exist"))
        })?;
        let buffer = buffers
            .get(v.buffer.value())
            .ok_or_else(|| ImportErrorKind::Invalid(format!("buffer view {vi}: no such buffer")))?;
        let start = v.byte_offset.map_or(0, |o| o.0);
        let end = start
            .checked_add(v.byte_length.0)
            .filter(|&e| e <= buffer.len() as u64)
            .ok_or_else(|| {
                ImportErrorKind::Invalid(format!(
                    "{what}: buffer view {vi} runs past the end of its buffer"
                ))
            })?;
        if end - start > MAX_IMAGE_BYTES {
            return Err(too_large(end - start));
        }
        return Ok(Some(buffer[start as usize..end as usize].to_vec()));
    }
    let Some(uri) = img.uri.as_deref() else {
        return Err(ImportErrorKind::Invalid(format!(
            "{what} has neither a URI nor a buffer view"
        )));
    };
    if let Some(rest) = uri.strip_prefix("data:") {
        let comma = rest
            .find(',')
            .ok_or_else(|| ImportErrorKind::Invalid(format!("{what}: data URI without a comma")))?;
        let (head, payload) = (&rest[..comma], &rest[comma + 1..]);
        if !head.ends_with(";base64") {
            return Err(ImportErrorKind::Invalid(format!(
                "{what}: only base64 data URIs are supported"
            )));
        }
        let size = payload.len() as u64 / 4 * 3;
        if size > MAX_IMAGE_BYTES + 3 {
            return Err(too_large(size));
        }
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(payload)
            .map_err(|e| ImportErrorKind::Invalid(format!("{what}: data URI: {e}")))?;
        return Ok(Some(bytes));
    }
    let path = match resolve(&what, uri) {
        Ok(p) => p,
        Err(ImportErrorKind::NotFound { .. }) => return Ok(None),
        Err(e) => return Err(e),
    };
    let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    if size > MAX_IMAGE_BYTES {
        return Err(too_large(size));
    }
    std::fs::read(&path)
        .map(Some)
        .map_err(|e| ImportErrorKind::Io(format!("{what}: cannot read: {e}")))
}

/// Reads and decodes image `i` (`None`: its file is missing).
fn read_image(
    root: &json::Root,
    buffers: &[Vec<u8>],
    resolve: Resolve<'_>,
    i: usize,
) -> R<Option<TextureImage>> {
    let Some(bytes) = image_bytes(root, buffers, resolve, i)? else {
        return Ok(None);
    };
    let what = image_what(root, i);
    let name = root.images[i]
        .name
        .clone()
        .unwrap_or_else(|| format!("image{i}"));
    decode_image(&bytes, &name)
        .map(Some)
        .map_err(|e| ImportErrorKind::Invalid(format!("{what}: {e}")))
}

/// The format of encoded image bytes, from their signature.
pub fn sniff(bytes: &[u8]) -> Option<ImageFormat> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        Some(ImageFormat::Png)
    } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        Some(ImageFormat::Jpeg)
    } else {
        None
    }
}

/// Decodes PNG or JPEG bytes into RGBA8, refusing images over [`MAX_IMAGE_EDGE`] on a side
/// or [`MAX_IMAGE_BYTES`] decoded, before any pixel is decoded. The error is one line.
pub fn decode_image(bytes: &[u8], name: &str) -> Result<TextureImage, String> {
    let format = sniff(bytes).ok_or("not a PNG or JPEG image")?;
    let image_format = match format {
        ImageFormat::Png => image::ImageFormat::Png,
        ImageFormat::Jpeg => image::ImageFormat::Jpeg,
    };
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), image_format);
    // The declared size is checked below, before any pixel is decoded; the decoder's own
    // allocations are bounded too (the image and the decoder's working buffers).
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(2 * MAX_IMAGE_BYTES);
    reader.limits(limits);
    let one_line = |e: image::ImageError| {
        let s = e.to_string();
        s.split_whitespace().collect::<Vec<_>>().join(" ")
    };
    let decoder = reader.into_decoder().map_err(one_line)?;
    let (width, height) = image::ImageDecoder::dimensions(&decoder);
    check_size(width, height)?;
    let rgba = image::DynamicImage::from_decoder(decoder)
        .map_err(one_line)?
        .into_rgba8();
    if (rgba.width(), rgba.height()) != (width, height) {
        return Err("decoded size differs from the declared size".into());
    }
    Ok(TextureImage {
        name: name.to_string(),
        width,
        height,
        rgba: Arc::new(rgba.into_raw()),
        format,
        encoded: Arc::new(bytes.to_vec()),
    })
}

/// The decompression-bomb limits on a declared size.
fn check_size(width: u32, height: u32) -> Result<(), String> {
    if width == 0 || height == 0 {
        return Err(format!("{width}x{height} pixels is empty"));
    }
    if width > MAX_IMAGE_EDGE || height > MAX_IMAGE_EDGE {
        return Err(format!(
            "{width}x{height} pixels is over the limit of {MAX_IMAGE_EDGE}x{MAX_IMAGE_EDGE}"
        ));
    }
    let bytes = width as u64 * height as u64 * 4;
    if bytes > MAX_IMAGE_BYTES {
        return Err(format!(
            "{width}x{height} pixels needs {bytes} bytes decoded, over the limit of \
             {MAX_IMAGE_BYTES}"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(width: u32, height: u32, pixels: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(pixels).unwrap();
        w.finish().unwrap();
        out
    }

    #[test]
    fn png_decodes_to_its_pixels_and_truncation_is_an_error() {
        let pixels: Vec<u8> = (0..4 * 3 * 2).map(|i| (i * 10) as u8).collect();
        let bytes = png(3, 2, &pixels);
        let img = decode_image(&bytes, "p").unwrap();
        assert_eq!(
            (img.width, img.height, img.format),
            (3, 2, ImageFormat::Png)
        );
        assert_eq!(img.rgba.as_slice(), pixels.as_slice());
        assert_eq!(img.encoded.as_slice(), bytes.as_slice());
        let e = decode_image(&bytes[..bytes.len() - 20], "p").unwrap_err();
        assert!(!e.contains('\n'), "{e}");
        assert!(decode_image(b"GIF89a......", "g").is_err());
    }

    /// A PNG of 8193 x 1 pixels is refused by its declared size, before decoding.
    #[test]
    fn declared_sizes_over_the_limits_are_refused() {
        let wide = png(8193, 1, &vec![7; 8193 * 4]);
        assert!(wide.len() < 4096, "compresses well: a bomb in miniature");
        let e = decode_image(&wide, "wide").unwrap_err();
        assert!(e.contains("8192"), "{e}");
        assert!(decode_image(&png(8192, 1, &vec![7; 8192 * 4]), "ok").is_ok());
        assert!(check_size(8192, 8192).is_ok());
        assert!(check_size(8193, 1).unwrap_err().contains("8192"));
        assert!(check_size(0, 5).is_err());
    }
}
