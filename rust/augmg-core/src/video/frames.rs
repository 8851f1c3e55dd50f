//! Decoded frames, decoding options and what is known about a source.

use std::path::PathBuf;

/// The working frame rate every stage decodes and models at (thesis: 20 fps).
pub const WORKING_FPS: f64 = 20.0;

/// The working frame size (width, height) in pixels (thesis: 160x120).
pub const WORKING_SIZE: (u32, u32) = (160, 120);

/// How a source frame is fitted into a working size of another aspect ratio.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Fit {
    /// Keep the aspect ratio: scale to fit inside and pad the rest with black, centred.
    #[default]
    Letterbox,
    /// Scale each axis on its own to fill the working size (distorts shapes).
    Stretch,
}

impl Fit {
    /// The names [`Fit::parse`] reads (any case).
    pub const NAMES: [(&'static str, Fit); 4] = [
        ("letterbox", Fit::Letterbox),
        ("fit", Fit::Letterbox),
        ("stretch", Fit::Stretch),
        ("fill", Fit::Stretch),
    ];

    /// Parses one of [`Fit::NAMES`].
    pub fn parse(name: &str) -> Option<Fit> {
        by_name(&Self::NAMES, name)
    }
}

/// The value `table` gives `name`, ASCII case ignored.
fn by_name<T: Copy>(table: &[(&str, T)], name: &str) -> Option<T> {
    table
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
        .map(|&(_, v)| v)
}

/// Which decoder reads containers (image sequences always go through the `image` crate).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Backend {
    /// Linked FFmpeg when built with the `ffmpeg` feature, else the `ffmpeg` program.
    #[default]
    Auto,
    /// The linked FFmpeg libraries (`ffmpeg` feature).
    Native,
    /// The `ffmpeg`/`ffprobe` programs as subprocesses (`AUGMG_FFMPEG`, else `PATH`).
    Cli,
    /// A decoder the caller supplies ([`super::ExternalDecoder`]; the Python bindings' PyAV).
    External,
}

impl Backend {
    /// The names [`Backend::parse`] reads (any case).
    pub const NAMES: [(&'static str, Backend); 8] = [
        ("auto", Backend::Auto),
        ("", Backend::Auto),
        ("native", Backend::Native),
        ("ffmpeg-next", Backend::Native),
        ("libav", Backend::Native),
        ("cli", Backend::Cli),
        ("subprocess", Backend::Cli),
        ("external", Backend::External),
    ];

    /// Parses one of [`Backend::NAMES`].
    pub fn parse(name: &str) -> Option<Backend> {
        by_name(&Self::NAMES, name)
    }
}

/// What `load_video` produces: size, rate, colour and fitting.
#[derive(Clone, Debug, PartialEq)]
pub struct DecodeOptions {
    /// Working size (width, height); `None` keeps the native size.
    pub size: Option<(u32, u32)>,
    /// Working rate in frames per second; `None` keeps every decoded frame.
    pub fps: Option<f64>,
    /// Gray (1 byte a pixel) or RGB (3 bytes a pixel, interleaved).
    pub gray: bool,
    /// How a frame of another aspect ratio is fitted into `size`.
    pub fit: Fit,
    /// Frame rate assumed for image sequences (FFmpeg's image2 default is 25).
    pub sequence_fps: f64,
    /// Container decoder.
    pub backend: Backend,
}

impl Default for DecodeOptions {
    fn default() -> Self {
        DecodeOptions {
            size: Some(WORKING_SIZE),
            fps: Some(WORKING_FPS),
            gray: true,
            fit: Fit::Letterbox,
            sequence_fps: 25.0,
            backend: Backend::Auto,
        }
    }
}

impl DecodeOptions {
    /// Every frame at native size and rate.
    pub fn native() -> Self {
        DecodeOptions {
            size: None,
            fps: None,
            ..Default::default()
        }
    }

    /// Bytes per pixel of the output.
    pub fn channels(&self) -> usize {
        if self.gray {
            1
        } else {
            3
        }
    }

    pub(crate) fn validate(&self) -> Result<(), super::VideoError> {
        if let Some((w, h)) = self.size {
            if w == 0 || h == 0 || w > 16384 || h > 16384 {
                return Err(super::VideoError::Invalid(format!(
                    "working size {w}x{h} must be between 1x1 and 16384x16384"
                )));
            }
        }
        if let Some(fps) = self.fps {
            if !(fps.is_finite() && fps > 0.0 && fps <= 10_000.0) {
                return Err(super::VideoError::Invalid(format!(
                    "working rate {fps} fps must be finite and in (0, 10000]"
                )));
            }
        }
        let s = self.sequence_fps;
        if !(s.is_finite() && s > 0.0 && s <= 10_000.0) {
            return Err(super::VideoError::Invalid(format!(
                "image-sequence rate {s} fps must be finite and in (0, 10000]"
            )));
        }
        Ok(())
    }
}

/// Kind of input.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SourceKind {
    /// A container file (MP4, WebM, AVI, ...) read by FFmpeg.
    Container,
    /// PNG/JPEG files: a directory or a printf pattern such as `frame_%04d.png`.
    ImageSequence,
}

/// What is known about a source after decoding it.
#[derive(Clone, Debug, PartialEq)]
pub struct SourceInfo {
    /// The path as given.
    pub path: PathBuf,
    /// Container or image sequence.
    pub kind: SourceKind,
    /// Decoder name (`h264`, `vp9`, `png`, ...).
    pub codec: String,
    /// Native frame width in pixels.
    pub width: u32,
    /// Native frame height in pixels.
    pub height: u32,
    /// Nominal native frame rate (container average rate, or `sequence_fps`).
    pub fps: f64,
    /// Frames decoded at the native rate (display order).
    pub frame_count: usize,
    /// Native duration in seconds: last frame time - first frame time + one frame.
    pub duration: f64,
    /// Which decoder ran: `"ffmpeg-next"`, `"ffmpeg-cli"` or `"image"`.
    pub backend: &'static str,
}

/// Where the source picture lies inside a working frame: working = offset + scale * source.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Horizontal scale, working pixels per source pixel.
    pub scale_x: f64,
    /// Vertical scale, working pixels per source pixel.
    pub scale_y: f64,
    /// Left edge of the picture in the working frame (letterbox padding), pixels.
    pub offset_x: u32,
    /// Top edge of the picture in the working frame, pixels.
    pub offset_y: u32,
    /// Width of the picture inside the working frame, pixels.
    pub content_width: u32,
    /// Height of the picture inside the working frame, pixels.
    pub content_height: u32,
}

/// Frames at a working size and rate, stored contiguously (frame, row, column, channel).
#[derive(Clone, Debug, PartialEq)]
pub struct Video {
    /// Frame width in pixels.
    pub width: u32,
    /// Frame height in pixels.
    pub height: u32,
    /// Bytes per pixel: 1 (gray) or 3 (RGB).
    pub channels: u32,
    /// Frame rate of `frames`.
    pub fps: f64,
    /// All frames, `frame_count * height * width * channels` bytes.
    pub frames: Vec<u8>,
    /// For each output frame, the display-order index of the source frame it shows.
    pub source_indices: Vec<usize>,
    /// For each output frame, that source frame's time in seconds from the first frame.
    pub source_times: Vec<f64>,
    /// Where the source picture lies in each frame.
    pub placement: Placement,
    /// The source.
    pub source: SourceInfo,
}

impl Video {
    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.source_indices.len()
    }

    /// Bytes in one frame.
    pub fn frame_len(&self) -> usize {
        self.width as usize * self.height as usize * self.channels as usize
    }

    /// Frame `index` as a slice of `height * width * channels` bytes.
    pub fn frame(&self, index: usize) -> &[u8] {
        let n = self.frame_len();
        &self.frames[index * n..(index + 1) * n]
    }
}

/// One RGB frame at native size, row-major (height, width, 3).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbFrame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `height * width * 3` bytes.
    pub data: Vec<u8>,
}
