//! RGB8 pictures in memory and as PNG files (written atomically: temporary file, rename).
//! Must not draw.

use std::path::Path;

use crate::Failure;

/// An RGB8 picture, rows top to bottom.
pub struct Picture {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

impl Picture {
    pub fn blank(width: u32, height: u32) -> Picture {
        Picture {
            width,
            height,
            rgb: vec![255; width as usize * height as usize * 3],
        }
    }
}

/// The largest picture read (a screenshot is 1280x720).
const MAX_EDGE: u32 = 8192;

/// Reads a PNG as RGB8 (grey and alpha are converted; 16-bit samples are stripped).
pub fn read(path: &Path) -> Result<Picture, Failure> {
    let name = path.display();
    let file = std::fs::File::open(path).map_err(|e| Failure::bad(format!("{name}: {e}")))?;
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder
        .read_info()
        .map_err(|e| Failure::bad(format!("{name}: not a PNG: {e}")))?;
    let (w, h) = (reader.info().width, reader.info().height);
    if w > MAX_EDGE || h > MAX_EDGE {
        return Err(Failure::bad(format!(
            "{name}: {w}x{h} is larger than {MAX_EDGE} pixels on a side"
        )));
    }
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| Failure::bad(format!("{name}: image too large")))?;
    let mut buf = vec![0; size];
    let frame = reader
        .next_frame(&mut buf)
        .map_err(|e| Failure::bad(format!("{name}: corrupt PNG: {e}")))?;
    let channels = match frame.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => {
            return Err(Failure::bad(format!("{name}: palette left unexpanded")))
        }
    };
    let mut rgb = Vec::with_capacity(w as usize * h as usize * 3);
    for y in 0..h as usize {
        let row = &buf[y * frame.line_size..][..w as usize * channels];
        for px in row.chunks_exact(channels) {
            match channels {
                1 | 2 => rgb.extend_from_slice(&[px[0], px[0], px[0]]),
                _ => rgb.extend_from_slice(&px[..3]),
            }
        }
    }
    Ok(Picture {
        width: w,
        height: h,
        rgb,
    })
}

/// Writes an RGB8 PNG: to a temporary file beside `path`, then renamed over it.
pub fn write(path: &Path, p: &Picture) -> Result<(), Failure> {
    let name = path.display();
    let fail = |e: &dyn std::fmt::Display| Failure::other(format!("{name}: cannot write: {e}"));
    let tmp = path.with_extension("png.tmp");
    let result = (|| -> Result<(), Failure> {
        let file = std::fs::File::create(&tmp).map_err(|e| fail(&e))?;
        let mut w = std::io::BufWriter::new(file);
        {
            let mut enc = png::Encoder::new(&mut w, p.width, p.height);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut writer = enc.write_header().map_err(|e| fail(&e))?;
            writer.write_image_data(&p.rgb).map_err(|e| fail(&e))?;
            writer.finish().map_err(|e| fail(&e))?;
        }
        let file = w.into_inner().map_err(|e| fail(&e))?;
        file.sync_all().map_err(|e| fail(&e))?;
        drop(file);
        std::fs::rename(&tmp, path).map_err(|e| fail(&e))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
