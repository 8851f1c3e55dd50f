//! Errors raised while reading, building or writing motions.

use std::path::PathBuf;

/// Everything that can go wrong with motion data; messages name the file and line.
#[derive(Debug, thiserror::Error)]
pub enum MotionError {
    /// Malformed BVH text at a given (1-based) line.
    #[error("{file}:{line}: {message}")]
    Bvh {
        file: String,
        line: usize,
        message: String,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Arrays or parameters that do not describe a valid motion.
    #[error("{0}")]
    Invalid(String),
}

impl MotionError {
    pub(crate) fn bvh(file: &str, line: usize, message: impl Into<String>) -> Self {
        MotionError::Bvh {
            file: file.to_string(),
            line,
            message: message.into(),
        }
    }
}
