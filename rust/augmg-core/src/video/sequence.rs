//! PNG/JPEG image sequences through the `image` crate.

use std::path::{Path, PathBuf};

use super::error::VideoError;
use super::frames::SourceKind;
use super::source::{FrameReader, RawFrame, StreamInfo};

/// BT.601 luma, as FFmpeg's swscale computes gray from RGB: (77 R + 150 G + 29 B + 128) >> 8.
pub(crate) fn rgb_to_gray(rgb: &[u8], gray: &mut [u8]) {
    for (g, p) in gray.iter_mut().zip(rgb.chunks_exact(3)) {
        *g = ((77 * p[0] as u32 + 150 * p[1] as u32 + 29 * p[2] as u32 + 128) >> 8) as u8;
    }
}

/// Reads images one by one, each a frame at `1 / fps` seconds.
pub(crate) struct SequenceReader {
    source: PathBuf,
    files: Vec<PathBuf>,
    next: usize,
    channels: usize,
    fps: f64,
    info: StreamInfo,
}

fn load(
    source: &Path,
    file: &Path,
    index: usize,
    channels: usize,
) -> Result<(u32, u32, Vec<u8>), VideoError> {
    let name = file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let img = image::ImageReader::open(file)
        .map_err(|e| VideoError::decode(source, index, format!("{name}: {e}")))?
        .with_guessed_format()
        .map_err(|e| VideoError::decode(source, index, format!("{name}: {e}")))?
        .decode()
        .map_err(|e| VideoError::decode(source, index, format!("{name}: {e}")))?;
    let (w, h) = (img.width(), img.height());
    let data = if channels == 1 && matches!(img.color(), image::ColorType::L8) {
        img.into_luma8().into_raw()
    } else {
        let rgb = img.into_rgb8().into_raw();
        if channels == 3 {
            rgb
        } else {
            let mut g = vec![0u8; w as usize * h as usize];
            rgb_to_gray(&rgb, &mut g);
            g
        }
    };
    Ok((w, h, data))
}

impl SequenceReader {
    /// Opens a sequence; reads the first image to learn the size.
    pub(crate) fn open(
        source: &Path,
        files: Vec<PathBuf>,
        channels: usize,
        fps: f64,
    ) -> Result<Self, VideoError> {
        let first = files
            .first()
            .ok_or_else(|| VideoError::open(source, "empty image sequence"))?;
        let dims = image::image_dimensions(first).map_err(|e| {
            VideoError::decode(
                source,
                0,
                format!(
                    "{}: {e}",
                    first.file_name().unwrap_or_default().to_string_lossy()
                ),
            )
        })?;
        let codec = match first
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("png") => "png",
            _ => "mjpeg",
        };
        Ok(SequenceReader {
            source: source.to_path_buf(),
            files,
            next: 0,
            channels,
            fps,
            info: StreamInfo {
                kind: SourceKind::ImageSequence,
                codec: codec.to_string(),
                width: dims.0,
                height: dims.1,
                fps,
                backend: "image",
            },
        })
    }
}

impl FrameReader for SequenceReader {
    fn info(&self) -> &StreamInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<RawFrame>, VideoError> {
        let Some(file) = self.files.get(self.next) else {
            return Ok(None);
        };
        let index = self.next;
        let (width, height, data) = load(&self.source, file, index, self.channels)?;
        if (width, height) != (self.info.width, self.info.height) {
            return Err(VideoError::decode(
                &self.source,
                index,
                format!(
                    "{}: size {width}x{height} differs from the first image's {}x{}",
                    file.display(),
                    self.info.width,
                    self.info.height
                ),
            ));
        }
        self.next += 1;
        Ok(Some(RawFrame {
            time: Some(index as f64 / self.fps),
            width,
            height,
            data,
        }))
    }

    fn finish(&mut self, _decoded: usize) -> Result<(), VideoError> {
        Ok(())
    }
}
