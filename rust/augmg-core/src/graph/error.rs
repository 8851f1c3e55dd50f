//! Errors of building, walking, saving and loading motion graphs.

use std::path::PathBuf;

use crate::motion::MotionError;

/// Everything that can go wrong with a motion graph or its clips.
#[derive(Debug, thiserror::Error)]
pub enum GraphError {
    /// A clip's motion data failed (BVH, resampling, ...).
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// A graph file could not be read or written (`source` says why).
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// Clips, options or a file that do not describe a valid graph.
    #[error("{0}")]
    Invalid(String),
    /// The caller cancelled the computation.
    #[error("cancelled")]
    Cancelled,
}
