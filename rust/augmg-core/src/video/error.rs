//! Errors raised while opening or decoding video and image sequences.

use std::path::PathBuf;

/// Everything that can go wrong with video input; messages name the file and, where one is
/// known, the (0-based, display-order) frame index.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// The file is missing, unreadable, not a video, or has no video stream.
    #[error("{}: cannot open video (before frame 0): {message}", file.display())]
    Open { file: PathBuf, message: String },
    /// Demuxing or decoding failed at a frame.
    #[error("{}: frame {frame}: {message}", file.display())]
    Decode {
        file: PathBuf,
        frame: usize,
        message: String,
    },
    /// The stream ended before the frame count its container declares (a cut-off file).
    #[error(
        "{}: frame {frame}: truncated or corrupt: the stream ends after {frame} of the {expected} frames its container declares",
        file.display()
    )]
    Truncated {
        file: PathBuf,
        frame: usize,
        expected: usize,
    },
    /// A requested frame index past the end of the video.
    #[error("{}: frame {index}: out of range (the video has {count} frames)", file.display())]
    OutOfRange {
        file: PathBuf,
        index: usize,
        count: usize,
    },
    /// No decoder is available for containers (built without FFmpeg and no `ffmpeg` program).
    #[error("{}: no video backend: {message}", file.display())]
    Backend { file: PathBuf, message: String },
    /// Options that cannot describe a working size or rate.
    #[error("{0}")]
    Invalid(String),
}

impl VideoError {
    pub(crate) fn open(file: &std::path::Path, message: impl Into<String>) -> Self {
        VideoError::Open {
            file: file.to_path_buf(),
            message: message.into(),
        }
    }

    pub(crate) fn decode(file: &std::path::Path, frame: usize, message: impl Into<String>) -> Self {
        VideoError::Decode {
            file: file.to_path_buf(),
            frame,
            message: message.into(),
        }
    }

    /// The file this error is about, if any.
    pub fn file(&self) -> Option<&std::path::Path> {
        match self {
            VideoError::Open { file, .. }
            | VideoError::Decode { file, .. }
            | VideoError::Truncated { file, .. }
            | VideoError::OutOfRange { file, .. }
            | VideoError::Backend { file, .. } => Some(file),
            VideoError::Invalid(_) => None,
        }
    }

    /// The frame index this error is about, if any.
    pub fn frame(&self) -> Option<usize> {
        match self {
            VideoError::Decode { frame, .. } | VideoError::Truncated { frame, .. } => Some(*frame),
            VideoError::OutOfRange { index, .. } => Some(*index),
            VideoError::Open { .. } => Some(0),
            _ => None,
        }
    }
}
