//! Errors of training and applying a recogniser.

use crate::features::FeatureError;
use crate::learn::LearnError;

/// What can go wrong when training or applying an [`super::ActionRecognizer`].
#[derive(Debug, thiserror::Error)]
pub enum RecognitionError {
    /// Inputs the recogniser cannot use (the message names the video or frame).
    #[error("{0}")]
    Invalid(String),
    /// A feature stage failed.
    #[error(transparent)]
    Feature(#[from] FeatureError),
    /// A learning stage or a model file failed.
    #[error(transparent)]
    Learn(#[from] LearnError),
    /// The caller cancelled through its [`crate::progress::Progress`].
    #[error("cancelled")]
    Cancelled,
}
