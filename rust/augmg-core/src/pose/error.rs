//! Errors of the pose stages: model loading and inference, keypoint files, inputs.

use std::path::PathBuf;

/// What can go wrong when estimating, reading or matching poses; messages name the file.
#[derive(Debug, thiserror::Error)]
pub enum PoseError {
    /// A file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The pose network could not be loaded, optimised or run.
    #[error("{}: pose model: {message}", path.display())]
    Model { path: PathBuf, message: String },
    /// A keypoint file whose content is not one of the supported formats.
    #[error("{}: {message}", path.display())]
    Format { path: PathBuf, message: String },
    /// Inputs the stage cannot use (the message says which).
    #[error("invalid input: {0}")]
    Invalid(String),
}

impl PoseError {
    /// A format error for `path`.
    pub(crate) fn format(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        PoseError::Format {
            path: path.into(),
            message: message.into(),
        }
    }
}
