//! Errors of training and applying a recogniser.

use crate::features::FeatureError;
use crate::learn::LearnError;
use crate::motion::MotionError;
use crate::pose::PoseError;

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
    /// A mocap clip could not be resampled.
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// A skeleton could not be mapped onto the body model, or a pose stage failed.
    #[error(transparent)]
    Pose(#[from] PoseError),
    /// The caller cancelled through its [`crate::progress::Progress`].
    #[error("cancelled")]
    Cancelled,
}
