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

impl RecognitionError {
    /// The error of reading the model file `path`: what the bytes failed with, after the
    /// file's name (errors of opening it name it already).
    pub(crate) fn in_file(self, path: &std::path::Path) -> RecognitionError {
        match self {
            e @ RecognitionError::Learn(LearnError::Io { .. }) => e,
            e => RecognitionError::Invalid(format!("{}: {e}", path.display())),
        }
    }
}

/// One label list per input (`what` names the inputs: videos, tracks, clips).
pub(crate) fn check_label_lists(
    what: &str,
    inputs: usize,
    lists: usize,
) -> Result<(), RecognitionError> {
    if inputs == lists {
        Ok(())
    } else {
        Err(RecognitionError::Invalid(format!(
            "{inputs} {what} but {lists} label lists"
        )))
    }
}

/// Refuses a working rate no recogniser can run at (the saved model would keep it).
pub(crate) fn check_rate(fps: f64) -> Result<(), RecognitionError> {
    if fps > 0.0 && fps <= crate::motion::MAX_FPS {
        Ok(())
    } else {
        Err(RecognitionError::Invalid(format!(
            "fps must be more than 0 and at most {} frames per second, got {fps}",
            crate::motion::MAX_FPS
        )))
    }
}
