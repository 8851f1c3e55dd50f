//! PNG files as 8-bit RGB (and, for writing, RGBA) pixels, through the `image` crate (the one PNG codec of the project).

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ExtendedColorType, ImageEncoder};

/// Why a PNG could not be read or written; messages name the file.
#[derive(Debug, thiserror::Error)]
pub enum PngError {
    /// The file could not be opened, created or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Not a PNG, a damaged one, or pixels that do not make an image.
    #[error("{}: {message}", path.display())]
    Invalid { path: PathBuf, message: String },
}

fn invalid(path: &Path, message: impl Into<String>) -> PngError {
    PngError::Invalid {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// An RGB picture: `height` rows of `width` pixels, 3 bytes each, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbPixels {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `width * height * 3` bytes (R, G, B).
    pub data: Vec<u8>,
}

/// Reads a PNG as RGB (alpha dropped, gray expanded, palettes applied, 16 bits cut to 8),
/// checking every chunk's CRC up to IEND.
pub fn read_rgb(path: &Path) -> Result<RgbPixels, PngError> {
    let bytes = crate::files::read(path, crate::files::PNG).map_err(|source| PngError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let unreadable = |e: png::DecodingError| invalid(path, format!("not a readable PNG: {e}"));
    let mut decoder = png::Decoder::new(std::io::Cursor::new(&bytes));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().map_err(unreadable)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| invalid(path, "image too large"))?;
    let mut buf = vec![0u8; size];
    let info = reader.next_frame(&mut buf).map_err(unreadable)?;
    reader.finish().map_err(unreadable)?;
    let channels = match info.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => return Err(invalid(path, "palette left unexpanded")),
    };
    let (w, h) = (info.width as usize, info.height as usize);
    let mut data = Vec::with_capacity(w * h * 3);
    for row in buf.chunks_exact(info.line_size).take(h) {
        for px in row[..w * channels].chunks_exact(channels) {
            match channels {
                1 | 2 => data.extend_from_slice(&[px[0]; 3]),
                _ => data.extend_from_slice(&px[..3]),
            }
        }
    }
    Ok(RgbPixels {
        width: info.width,
        height: info.height,
        data,
    })
}

/// Writes RGB pixels as an 8-bit RGB PNG: one IDAT chunk, filter type 0 on every row.
pub fn write_rgb(path: &Path, pixels: &RgbPixels) -> Result<(), PngError> {
    write(path, pixels.width, pixels.height, 3, &pixels.data)
}

/// Writes 8-bit pixels with `channels` bytes each (3: RGB, 4: RGBA), row-major, as a PNG:
/// one IDAT chunk, filter type 0 on every row (the file holds the pixels as they are).
pub fn write(
    path: &Path,
    width: u32,
    height: u32,
    channels: usize,
    data: &[u8],
) -> Result<(), PngError> {
    let (color, kind) = match channels {
        3 => (ExtendedColorType::Rgb8, "RGB"),
        4 => (ExtendedColorType::Rgba8, "RGBA"),
        n => {
            return Err(invalid(
                path,
                format!("{n} channels: PNG pixels need 3 (RGB) or 4 (RGBA)"),
            ))
        }
    };
    let expected = width as usize * height as usize * channels;
    if width == 0 || height == 0 || data.len() != expected {
        return Err(invalid(
            path,
            format!(
                "{} bytes do not make a non-empty {width}x{height} {kind} picture",
                data.len()
            ),
        ));
    }
    let io = |source| PngError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = File::create(path).map_err(io)?;
    let mut out = BufWriter::new(file);
    PngEncoder::new_with_quality(&mut out, CompressionType::Default, FilterType::NoFilter)
        .write_image(data, width, height, color)
        .map_err(|e| invalid(path, format!("cannot encode PNG: {e}")))?;
    std::io::Write::flush(&mut out).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact() {
        let dir = std::env::temp_dir().join(format!("augmg-png-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.png");
        let pixels = RgbPixels {
            width: 5,
            height: 3,
            data: (0..45).map(|i| (i * 37 % 256) as u8).collect(),
        };
        write_rgb(&path, &pixels).unwrap();
        assert_eq!(read_rgb(&path).unwrap(), pixels);
        std::fs::write(&path, b"not a png").unwrap();
        assert!(matches!(read_rgb(&path), Err(PngError::Invalid { .. })));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
