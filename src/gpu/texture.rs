//! Sampled textures: 8-bit sRGB images with a full mip chain (made on the CPU, averaging in
//! linear light), uploaded once through a staging buffer and left in the shader-read layout,
//! and the samplers that read them. Must not know materials, meshes or what is drawn.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::buffer::Buffer;
use super::command::one_shot;
use super::device::Device;
use super::error::{vk_err, GpuError, GpuResult};
use super::image::{transition_range, Image};
use crate::core::material::{Filter, Sampler, Wrap};

/// The format of every texture: RGBA, sRGB-encoded colour (decoded to linear when sampled).
pub const TEXTURE_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;

/// The sRGB transfer function's decoding, for every byte value.
fn srgb_to_linear_table() -> [f32; 256] {
    std::array::from_fn(|i| {
        let c = i as f32 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    })
}

/// The byte encoding linear `v` (0..1) in sRGB.
fn linear_to_srgb(v: f32) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let c = if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (c * 255.0 + 0.5) as u8
}

/// Every level of the mip chain of an RGBA8 sRGB image, the image itself first, down to 1x1:
/// each texel of a level is the mean of the (up to) 2x2 texels above it, colour averaged in
/// linear light and alpha as it is.
pub fn mip_chain(width: u32, height: u32, rgba: &[u8]) -> Vec<(u32, u32, Vec<u8>)> {
    let table = srgb_to_linear_table();
    let mut levels = vec![(width, height, rgba.to_vec())];
    let (mut w, mut h) = (width, height);
    while w > 1 || h > 1 {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let Some((_, _, above)) = levels.last() else {
            break;
        };
        let mut next = vec![0u8; nw as usize * nh as usize * 4];
        for y in 0..nh {
            for x in 0..nw {
                let mut sum = [0.0f32; 4];
                let mut n = 0.0;
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let (sx, sy) = (2 * x + dx, 2 * y + dy);
                    if sx >= w || sy >= h {
                        continue;
                    }
                    let i = (sy as usize * w as usize + sx as usize) * 4;
                    for c in 0..3 {
                        sum[c] += table[above[i + c] as usize];
                    }
                    sum[3] += above[i + 3] as f32 / 255.0;
                    n += 1.0;
                }
                let o = (y as usize * nw as usize + x as usize) * 4;
                for c in 0..3 {
                    next[o + c] = linear_to_srgb(sum[c] / n);
                }
                next[o + 3] = ((sum[3] / n).clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
            }
        }
        levels.push((nw, nh, next));
        (w, h) = (nw, nh);
    }
    levels
}

/// Uploads an RGBA8 sRGB image (`width * height * 4` bytes) with its full mip chain; the
/// image is left in `SHADER_READ_ONLY_OPTIMAL`.
pub fn upload(
    device: &Arc<Device>,
    width: u32,
    height: u32,
    rgba: &[u8],
    name: &str,
) -> GpuResult<Image> {
    if width == 0 || height == 0 || rgba.len() != width as usize * height as usize * 4 {
        return Err(GpuError::Invalid(format!(
            "texture {name}: {} bytes for {width}x{height} pixels",
            rgba.len()
        )));
    }
    let levels = mip_chain(width, height, rgba);
    let image = Image::with_levels(
        device,
        vk::Extent2D { width, height },
        TEXTURE_FORMAT,
        vk::SampleCountFlags::TYPE_1,
        levels.len() as u32,
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        vk::ImageAspectFlags::COLOR,
        name,
    )?;
    let total: usize = levels.iter().map(|l| l.2.len()).sum();
    let mut staging = Buffer::new(
        device,
        total as u64,
        vk::BufferUsageFlags::TRANSFER_SRC,
        MemoryLocation::CpuToGpu,
        &format!("{name} (staging)"),
    )?;
    let mut regions = Vec::with_capacity(levels.len());
    let mut offset = 0usize;
    for (level, (w, h, bytes)) in levels.iter().enumerate() {
        staging.write(offset, bytes)?;
        regions.push(
            vk::BufferImageCopy::default()
                .buffer_offset(offset as u64)
                .image_subresource(vk::ImageSubresourceLayers {
                    aspect_mask: vk::ImageAspectFlags::COLOR,
                    mip_level: level as u32,
                    base_array_layer: 0,
                    layer_count: 1,
                })
                .image_extent(vk::Extent3D {
                    width: *w,
                    height: *h,
                    depth: 1,
                }),
        );
        offset += bytes.len();
    }
    let all = vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: levels.len() as u32,
        base_array_layer: 0,
        layer_count: 1,
    };
    let d = &device.raw;
    one_shot(device, &format!("uploading {name}"), |cmd| {
        let dst = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
        let transfer = (
            vk::PipelineStageFlags::TRANSFER,
            vk::AccessFlags::TRANSFER_WRITE,
        );
        let before = (
            vk::PipelineStageFlags::TOP_OF_PIPE,
            vk::AccessFlags::empty(),
        );
        transition_range(
            d,
            cmd,
            image.raw,
            all,
            vk::ImageLayout::UNDEFINED,
            dst,
            before,
            transfer,
        );
        // SAFETY: recording a fresh command buffer; the staging buffer holds every level at
        // the offsets of `regions`, the image is in the destination layout (barrier above),
        // and the one-shot waits for completion before the staging buffer drops.
        unsafe { d.cmd_copy_buffer_to_image(cmd, staging.raw, image.raw, dst, &regions) };
        let read = (
            vk::PipelineStageFlags::FRAGMENT_SHADER,
            vk::AccessFlags::SHADER_READ,
        );
        let shader = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;
        transition_range(d, cmd, image.raw, all, dst, shader, transfer, read);
    })?;
    Ok(image)
}

/// A sampler for `s` over `levels` mip levels (destroyed by the caller).
pub fn sampler(device: &Device, s: &Sampler, levels: u32) -> GpuResult<vk::Sampler> {
    let filter = |f: Filter| match f {
        Filter::Nearest => vk::Filter::NEAREST,
        Filter::Linear => vk::Filter::LINEAR,
    };
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
    };
    let (mipmap, max_lod) = match s.mipmap {
        None => (vk::SamplerMipmapMode::NEAREST, 0.0),
        Some(Filter::Nearest) => (vk::SamplerMipmapMode::NEAREST, levels as f32),
        Some(Filter::Linear) => (vk::SamplerMipmapMode::LINEAR, levels as f32),
    };
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(filter(s.mag))
        .min_filter(filter(s.min))
        .mipmap_mode(mipmap)
        .address_mode_u(wrap(s.wrap_u))
        .address_mode_v(wrap(s.wrap_v))
        .address_mode_w(vk::SamplerAddressMode::REPEAT)
        .min_lod(0.0)
        .max_lod(max_lod);
    // SAFETY: valid device and create info.
    unsafe { device.raw.create_sampler(&info, None) }.map_err(vk_err("vkCreateSampler (texture)"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each level against a naive average written here: halves, rounds down, ends at 1x1,
    /// averages colour in linear light.
    #[test]
    fn mip_chain_halves_to_one_texel_and_averages_in_linear_light() {
        let (w, h) = (5u32, 2u32);
        let mut rgba = Vec::new();
        for i in 0..w * h {
            let v = if i % 2 == 0 { 255 } else { 0 };
            rgba.extend_from_slice(&[v, v, 0, 255]);
        }
        let levels = mip_chain(w, h, &rgba);
        let sizes: Vec<(u32, u32)> = levels.iter().map(|l| (l.0, l.1)).collect();
        assert_eq!(sizes, vec![(5, 2), (2, 1), (1, 1)]);
        assert_eq!(levels[0].2, rgba);
        let decode = |b: u8| {
            let c = b as f64 / 255.0;
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        // Level 1, texel 0: the 2x2 block of (0,0) (1,0) (0,1) (1,1) of level 0.
        let block = [0usize, 1, 5, 6].map(|i| rgba[i * 4]);
        let mean = block.iter().map(|&b| decode(b)).sum::<f64>() / 4.0;
        let got = decode(levels[1].2[0]);
        assert!((got - mean).abs() < 0.01, "{got} vs {mean}");
        // Half black, half white is far brighter than byte 128 in sRGB.
        assert!(levels[1].2[0] > 180, "{}", levels[1].2[0]);
        assert!(levels.iter().all(|l| l.2.len() == (l.0 * l.1 * 4) as usize));
        assert!(levels.iter().all(|l| l.2.chunks(4).all(|p| p[3] == 255)));
        assert_eq!(linear_to_srgb(0.0), 0);
        assert_eq!(linear_to_srgb(1.0), 255);
    }
}
