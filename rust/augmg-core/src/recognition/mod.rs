//! Frame-wise action recognition from video (thesis ch. 4, §6.1): the feature pass, the word
//! vocabulary, window and grouping histograms, PCA, RBF SVMs and window smoothing, trained and
//! applied as one model ([`ActionRecognizer`]), plus confusion matrices to evaluate it.

mod confusion;
mod error;
mod params;
mod recognizer;

pub use confusion::ConfusionCounts;
pub use error::RecognitionError;
pub use params::{RecognizerParams, SettingError, SettingValue};
pub use recognizer::{ActionRecognizer, Recognition, RECOGNIZER_VERSION};
