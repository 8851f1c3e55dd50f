//! Errors of the feature stages.

/// What can go wrong when extracting features.
#[derive(Debug, thiserror::Error)]
pub enum FeatureError {
    /// Input shapes or values the stage cannot use (the message says which).
    #[error("invalid input: {0}")]
    Invalid(String),
    /// An error of a learning step (k-means inside the vocabulary, model files).
    #[error(transparent)]
    Learn(#[from] crate::learn::LearnError),
}
