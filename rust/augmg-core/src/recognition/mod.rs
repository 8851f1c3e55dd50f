//! Frame-wise action recognition. From video (thesis ch. 4, §6.1): the feature pass, the word
//! vocabulary, window and grouping histograms, PCA, RBF SVMs and window smoothing, trained and
//! applied as one model ([`ActionRecognizer`]). From 2D joint tracks (beyond the thesis):
//! body-relative window features and RBF SVMs ([`PoseRecognizer`]), trainable from mocap seen
//! by virtual cameras. Confusion matrices evaluate both.

mod confusion;
mod error;
mod joint_track;
mod mocap_variants;
mod params;
mod pose_features;
mod pose_params;
mod pose_recognizer;
mod recognizer;

pub use confusion::ConfusionCounts;
pub use error::RecognitionError;
pub use joint_track::{
    estimate_joint_track, mocap_joints, project_orthographic, JointTrack, TRACK_JOINTS,
};
pub use params::{RecognizerParams, SettingError, SettingValue, Settings};
pub use pose_features::{feature_dim, window_features};
pub use pose_params::PoseParams;
pub use pose_recognizer::{LabelledTracks, PoseRecognizer, POSE_RECOGNIZER_VERSION};
pub use recognizer::{ActionRecognizer, Recognition, RECOGNIZER_VERSION};
