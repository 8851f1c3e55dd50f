//! Containers decoded outside this crate: the caller supplies an [`ExternalDecoder`] (the
//! Python bindings wrap PyAV, whose wheels carry FFmpeg's libraries for every platform) and
//! the shared pipeline orders, times, resamples and fits its frames like any backend's.

use std::path::{Path, PathBuf};

use super::error::VideoError;
use super::frames::SourceKind;
use super::source::{Declared, FrameReader, RawFrame, StreamInfo};

/// What an outside decoder knows about its stream once opened.
#[derive(Clone, Debug)]
pub struct ExternalStream {
    /// Codec name (`h264`, ...).
    pub codec: String,
    /// Native picture size.
    pub width: u32,
    pub height: u32,
    /// Nominal frame rate; 0 when the container gives none.
    pub fps: f64,
    /// Frames the container declares (0: none); `estimated` when from a duration.
    pub declared_frames: usize,
    pub estimated: bool,
    /// The decoder's name, reported in [`super::SourceInfo::backend`].
    pub backend: &'static str,
}

/// A container decoder outside this crate: yields frames in decoder output order, gray
/// (1 channel) or RGB (3) as asked when opened, packed rows.
pub trait ExternalDecoder: Send {
    /// Stream facts known after opening.
    fn stream(&self) -> &ExternalStream;
    /// Asks for frames scaled to `size` (swscale's area filter) before the first frame.
    fn scale_to(&mut self, size: (u32, u32));
    /// The next frame's presentation time in seconds (if known) and pixels, `None` at the
    /// end of the stream; an error is a message (the pipeline adds the file and frame).
    #[allow(clippy::type_complexity)]
    fn next_frame(&mut self) -> Result<Option<(Option<f64>, Vec<u8>)>, String>;
}

/// An opened [`ExternalDecoder`], or why it could not open.
pub type Opened = Result<Box<dyn ExternalDecoder>, String>;

/// Opens an [`ExternalDecoder`] on a container path for frames of `channels` channels.
pub type ExternalOpener<'a> = &'a (dyn Fn(&Path, usize) -> Opened + Sync);

/// An [`ExternalDecoder`] as a pipeline backend: checks each frame's size and, at the end,
/// the declared frame count.
pub(crate) struct ExternalReader {
    path: PathBuf,
    decoder: Box<dyn ExternalDecoder>,
    info: StreamInfo,
    channels: usize,
    size: (u32, u32),
    frames_out: usize,
}

impl ExternalReader {
    pub(crate) fn open(
        path: &Path,
        channels: usize,
        open: ExternalOpener<'_>,
    ) -> Result<Self, VideoError> {
        let decoder = open(path, channels).map_err(|m| VideoError::open(path, m))?;
        let s = decoder.stream().clone();
        if s.width == 0 || s.height == 0 {
            return Err(VideoError::open(
                path,
                "the video stream has no picture size",
            ));
        }
        Ok(ExternalReader {
            path: path.to_path_buf(),
            decoder,
            channels,
            size: (s.width, s.height),
            frames_out: 0,
            info: StreamInfo {
                kind: SourceKind::Container,
                codec: s.codec,
                width: s.width,
                height: s.height,
                fps: if s.fps.is_finite() && s.fps > 0.0 {
                    s.fps
                } else {
                    0.0
                },
                backend: s.backend,
            },
        })
    }
}

impl FrameReader for ExternalReader {
    fn info(&self) -> &StreamInfo {
        &self.info
    }

    fn scale_to(&mut self, size: (u32, u32)) {
        if self.frames_out == 0 && size != self.size {
            self.decoder.scale_to(size);
            self.size = size;
        }
    }

    fn next_frame(&mut self) -> Result<Option<RawFrame>, VideoError> {
        let frame = self.frames_out;
        let Some((time, data)) = self
            .decoder
            .next_frame()
            .map_err(|m| VideoError::decode(&self.path, frame, m))?
        else {
            return Ok(None);
        };
        let (width, height) = self.size;
        let expected = width as usize * height as usize * self.channels;
        if data.len() != expected {
            return Err(VideoError::decode(
                &self.path,
                frame,
                format!(
                    "the decoder gave {} bytes for a {width}x{height} frame of {} channels",
                    data.len(),
                    self.channels
                ),
            ));
        }
        self.frames_out += 1;
        Ok(Some(RawFrame {
            time,
            width,
            height,
            data,
        }))
    }

    fn finish(&mut self, decoded: usize) -> Result<(), VideoError> {
        let s = self.decoder.stream();
        Declared {
            frames: s.declared_frames,
            estimated: s.estimated,
        }
        .check(&self.path, decoded, 0)
    }
}
